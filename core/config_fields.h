// A config struct's integer fields (counts and sizes) as one table of name, member and range,
// so that checking, reading and writing them cannot disagree. Include from .cpp files only: it
// pulls in nlohmann/json through core/json_reader.h.
#pragma once

#include <optional>
#include <string>

#include "core/config_problem.h"
#include "core/json_reader.h"

namespace fsd {

template <class C>
struct IntField {
  const char* name;
  int C::*member;
  int min, max;

  std::string range() const {
    return "an integer from " + std::to_string(min) + " to " + std::to_string(max);
  }
};

// The first field of `config` outside its range; `prefix` goes before the field's name
// ("diffusion/").
template <class C, std::size_t N>
std::optional<ConfigProblem> rangeProblem(const C& config, const IntField<C> (&fields)[N],
                                          const std::string& prefix = "") {
  for (const IntField<C>& f : fields) {
    const int v = config.*f.member;
    if (v < f.min || v > f.max) return ConfigProblem{prefix + f.name, f.range(), v, "", ""};
  }
  return std::nullopt;
}

// Every field optional: those present are range-checked and stored.
template <class C, std::size_t N>
void readIntFields(json::ObjectReader& r, C& config, const IntField<C> (&fields)[N]) {
  for (const IntField<C>& f : fields)
    if (const auto v = r.optionalInteger(f.name, f.min, f.max)) config.*f.member = int(*v);
}

template <class C, std::size_t N>
void writeIntFields(json::Json& out, const C& config, const IntField<C> (&fields)[N]) {
  for (const IntField<C>& f : fields) out[f.name] = config.*f.member;
}

// Fails at the field of `r`'s object the problem names (its name after `prefix`), or at the
// field it conflicts with when only that one is in the file: a conflict with a default is the
// file's other field. Returns when the problem is not about this object (another prefix).
void failAtProblem(const json::ObjectReader& r, const ConfigProblem& problem,
                   const std::string& prefix = "");

}  // namespace fsd
