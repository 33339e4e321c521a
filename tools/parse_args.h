// The one way the command line refuses a bad flag value: one line naming the flag, exit 2
// (usage), before any input is read or output written. Three ways in, one way out:
//  - validators, checked by CLI11 while it parses (checkEveryFlag gives every option the rules
//    that hold for all of them; the others are given per flag);
//  - FlagError, thrown by the parsers of a flag's text (poses, lists, words) and by a callback
//    that finds flags that do not go together;
//  - asFlagError / fieldsAsFlags, which turn the error of a library's parser or of a config's
//    own check ("camera: fov_deg: expected ...") into a FlagError naming the flag ("--fov:
//    expected ..."), so that a range is written once, in the type that owns it.
// FlagError is a CLI::ParseError, so main prints all of them alike:
//   fsdvln: error: --fov: expected a number in (0, 180), got 500 (see --help)
#pragma once

#include <CLI/CLI.hpp>
#include <initializer_list>
#include <string>
#include <vector>

#include "core/error.h"
#include "sim/episode.h"

namespace fsd::tools {

class FlagError : public CLI::ParseError {
 public:
  explicit FlagError(std::string message)
      : CLI::ParseError("FlagError", std::move(message), CLI::ExitCodes::ValidationError) {}
};

// Exactly `count` finite numbers separated by `sep`; `what` names them in the message, e.g.
// "--start: expected x,y,z,yaw_deg (4 numbers separated by ','), got '1,2'".
std::vector<double> parseNumberList(const std::string& flag, const std::string& text,
                                    std::size_t count, const std::string& what, char sep = ',');
// x,y,z,yaw_deg -> a pose as files write it (yaw wrapped to (-180, 180]).
sim::FilePose parsePose(const std::string& flag, const std::string& text);

// Rules for CLI11's check(); `description` is what --help shows after the type (empty: nothing).
// A finite number > 0.
CLI::Validator positiveNumber(const std::string& description = "");
// A whole number from lo to hi.
CLI::Validator integerFrom(long long lo, long long hi, const std::string& description = "");
// One of `words`, as a library names them (kSplitNames...).
CLI::Validator oneOf(std::vector<std::string> words);

// Gives every option of `app` and its subcommands the rules that hold for all of them; main
// calls it once the command tree is built, so that a new subcommand cannot forget them:
//  - a value must not be a flag: CLI11 takes the word after an option as its value whatever it
//    is, so `--worlds --quiet` would read a file called "--quiet";
//  - a FLOAT is finite: CLI11 reads "nan", "inf" and "1e999", which no range check is written
//    for (NaN passes a `v < lo` test);
//  - a UINT (a seed) is not negative, and an integer fits in 64 bits: CLI11 wraps "-1" to
//    18446744073709551615 and reads a larger number as the type's maximum.
void checkEveryFlag(CLI::App& app);

// The field a config's own check names in its message, and the flag that sets it.
struct FieldFlag {
  const char* field;  // "camera: fov_deg", as in "camera: fov_deg: expected ..."
  const char* flag;   // "--fov"
};

namespace detail {
[[noreturn]] void rethrowAsFlagError(const Error& e, const std::string& flag);
[[noreturn]] void rethrowFieldAsFlag(const Error& e, std::initializer_list<FieldFlag> fields);
}  // namespace detail

// Runs `parse` (a library's reader of a flag's text, such as requireConvention); its fsd::Error
// becomes a FlagError "FLAG: message".
template <class F>
decltype(auto) asFlagError(const std::string& flag, F&& parse) {
  try {
    return parse();
  } catch (const Error& e) {
    detail::rethrowAsFlagError(e, flag);
  }
}

// Runs `check` (what validates a config built from flags: a constructor, validateX); an
// fsd::Error about one of `fields` becomes a FlagError naming its flag, any other error (about a
// file, say) passes unchanged.
template <class F>
decltype(auto) fieldsAsFlags(std::initializer_list<FieldFlag> fields, F&& check) {
  try {
    return check();
  } catch (const Error& e) {
    detail::rethrowFieldAsFlag(e, fields);
  }
}

}  // namespace fsd::tools
