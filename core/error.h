// The project's one error type and warning channel, shared by every module.
//
// An Error's message is the whole line after "fsdvln: error: ", e.g.
//   "city.json: /buildings/2/height: expected a positive number, got -3"
// so that the command line prints it unchanged (DESIGN.md, Errors).
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

namespace fsd {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Warnings (an unknown field kept, say) go through one sink so that the command line prints
// them as "fsdvln: warning: ..." and tests can capture them. The default sink writes to stderr.
using WarningSink = std::function<void(const std::string&)>;
void warn(const std::string& message);
// Replaces the sink and returns the previous one; pass nullptr to restore the default.
WarningSink setWarningSink(WarningSink sink);

}  // namespace fsd
