// The message of the fsd::Error that `f` throws, or "" when it throws none: tests compare whole
// one-line messages.
#pragma once

#include <functional>
#include <string>

#include "core/error.h"

namespace fsd::test {

inline std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace fsd::test
