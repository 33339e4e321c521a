// A number of a config outside its range, for configs whose ranges live with their type
// (docs/style.md: one validation range per value, in its owner): the component's constructor or
// validator throws it, and a file reader points at the field the file wrote instead. The
// number's counterpart of ConfigProblem (core/config_problem.h), which holds integers.
#pragma once

#include <optional>
#include <string>

namespace fsd {

struct RangeProblem {
  std::string field;     // the config's member ("contact_margin", "resolution_m")
  std::string expected;  // "a number from 0 to 1 metres"
  double value = 0;
};

// The problem when `value` is outside [min, max] (NaN is outside), or nullopt.
std::optional<RangeProblem> rangeProblem(const char* field, double value, double min, double max,
                                         const char* unit);
// Throws fsd::Error "LABEL: FIELD: expected EXPECTED, got VALUE".
[[noreturn]] void throwRangeProblem(const std::string& label, const RangeProblem& problem);

}  // namespace fsd
