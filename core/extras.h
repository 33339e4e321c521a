// Unknown fields of a file, kept so that a round trip preserves them (DESIGN.md: unknown
// fields are kept and each gets a one-line warning). Stored as JSON text so that public
// headers need no JSON library.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace fsd {

struct Extras {
  std::vector<std::pair<std::string, std::string>> fields;  // key, compact JSON value
  bool empty() const { return fields.empty(); }
};

}  // namespace fsd
