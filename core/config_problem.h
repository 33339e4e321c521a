// What is wrong with a config struct built in code or read from a file, for configs whose
// checks live with the type (docs/style.md: one validation range per value, in its owner).
#pragma once

#include <optional>
#include <string>

namespace fsd {

// The first impossible value, named by its field ("heads", "diffusion/sample_steps") with what
// it should be; `other` is the field it conflicts with (empty for a plain range), so that a
// file reader can point at whichever of the two the file set.
struct ConfigProblem {
  std::string field, expected;
  long long value = 0;
  std::string other, otherExpected;
};

// The problem when `divisorField` (heads) does not divide `multipleField` (dim), or nullopt.
std::optional<ConfigProblem> divisorProblem(const std::string& divisorField, int divisor,
                                            const std::string& multipleField, int multiple);

// Throws fsd::Error "LABEL: FIELD: expected EXPECTED, got VALUE".
[[noreturn]] void throwConfigProblem(const std::string& label, const ConfigProblem& problem);

}  // namespace fsd
