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
// them as "fsdvln: warning: ..." and tests can capture them. The default sink writes to stderr,
// each warning made printable (see below), and stops after kMaxWarningsShown so that a file
// with 100,000 unknown fields does not flood the terminal; warningsDropped() counts the rest.
using WarningSink = std::function<void(const std::string&)>;
void warn(const std::string& message);
// Replaces the sink and returns the previous one; pass nullptr to restore the default.
WarningSink setWarningSink(WarningSink sink);
inline constexpr std::size_t kMaxWarningsShown = 50;
std::size_t warningsDropped();

// One line a terminal shows as it is: control characters (a newline that would forge another
// "fsdvln: error:" line, escape codes) become \n, \t, \xHH, and text longer than `max_bytes`
// is cut in the middle, saying how much was left out. Every message is passed through it
// before it reaches stderr; text that came from a file goes through it where it is printed.
std::string printable(const std::string& text, std::size_t max_bytes = 2000);

}  // namespace fsd
