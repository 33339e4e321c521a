#include "core/config_fields.h"

#include "core/error.h"

namespace fsd {

void throwConfigProblem(const std::string& label, const ConfigProblem& p) {
  throw Error(label + ": " + p.field + ": expected " + p.expected + ", got " +
              std::to_string(p.value));
}

std::optional<ConfigProblem> divisorProblem(const std::string& divisorField, int divisor,
                                            const std::string& multipleField, int multiple) {
  if (divisor != 0 && multiple % divisor == 0) return std::nullopt;
  return ConfigProblem{divisorField,
                       "a divisor of " + multipleField + " (" + std::to_string(multiple) + ")",
                       divisor, multipleField,
                       "a multiple of " + divisorField + " (" + std::to_string(divisor) + ")"};
}

void failAtProblem(const json::ObjectReader& r, const ConfigProblem& p, const std::string& prefix) {
  auto local = [&](const std::string& field) -> std::optional<std::string> {
    if (field.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
    const std::string rest = field.substr(prefix.size());
    if (rest.find('/') != std::string::npos) return std::nullopt;
    return rest;
  };
  const auto field = local(p.field);
  if (!field) return;
  const auto other = p.other.empty() ? std::nullopt : local(p.other);
  if (other && !r.has(*field) && r.has(*other)) r.failAt(*other, p.otherExpected);
  r.failAt(*field, p.expected);
}

}  // namespace fsd
