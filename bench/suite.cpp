#include "bench/suite.h"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace fsd::bench {
namespace {
// Filled by static initialisers in any order, hence a function-local static; map nodes stay put,
// so findSuite's pointers stay valid.
std::map<std::string, Suite>& registry() {
  static std::map<std::string, Suite> r;
  return r;
}
}  // namespace

bool registerSuite(Suite suite) {
  const std::string name = suite.name;
  if (!registry().emplace(name, std::move(suite)).second) {
    throw std::logic_error("bench suite \"" + name + "\" registered twice");
  }
  return true;
}

std::vector<Suite> suites() {
  std::vector<Suite> out;
  for (const auto& [name, suite] : registry()) out.push_back(suite);
  std::stable_sort(out.begin(), out.end(),
                   [](const Suite& a, const Suite& b) { return a.order < b.order; });
  return out;
}

const Suite* findSuite(const std::string& name) {
  const auto it = registry().find(name);
  return it == registry().end() ? nullptr : &it->second;
}

}  // namespace fsd::bench
