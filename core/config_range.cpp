#include "core/config_range.h"

#include "core/error.h"
#include "core/text.h"

namespace fsd {

std::optional<RangeProblem> rangeProblem(const char* field, double value, double min, double max,
                                         const char* unit) {
  if (value >= min && value <= max) return std::nullopt;
  return RangeProblem{field, format("a number from %g to %g %s", min, max, unit), value};
}

void throwRangeProblem(const std::string& label, const RangeProblem& p) {
  throw Error(label + ": " + p.field + ": expected " + p.expected + ", got " +
              format("%g", p.value));
}

}  // namespace fsd
