#include "tools/parse_args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace fsd::tools {
namespace {

// The value as it was typed, made printable and cut (it may be a whole file's worth).
std::string shown(const std::string& text) {
  return printable(text, 200);
}

std::string inQuotes(const std::string& text) {
  return "'" + shown(text) + "'";
}

bool startsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// The whole of `text` as a number, or false.
bool wholeNumber(const std::string& text, double* v) {
  if (text.empty()) return false;
  char* stop = nullptr;
  *v = std::strtod(text.c_str(), &stop);
  return *stop == '\0';
}

bool wholeInteger(const std::string& text, long long* v) {
  if (text.empty()) return false;
  char* stop = nullptr;
  errno = 0;
  *v = std::strtoll(text.c_str(), &stop, 10);
  return *stop == '\0' && errno != ERANGE;
}

std::string notAFlag(std::string& value) {
  if (startsWith(value, "--") || value == "-h") {
    return "expected a value, got the flag " + inQuotes(value) + " (a value left out?)";
  }
  return "";
}

std::string finite(std::string& value) {
  double v = 0;
  // What is not a number at all is left to CLI11's conversion, which names the flag too.
  if (wholeNumber(value, &v) && !std::isfinite(v)) {
    return "expected a finite number, got " + shown(value);
  }
  return "";
}

std::string unsignedInteger(std::string& value) {
  const std::size_t first = value.find_first_not_of(" \t");
  const bool negative = first != std::string::npos && value[first] == '-';
  char* stop = nullptr;
  errno = 0;
  std::strtoull(value.c_str(), &stop, 10);
  // What is not an integer at all is left to CLI11's conversion, as for finite().
  if (negative || (*stop == '\0' && errno == ERANGE)) {
    return "expected an integer from 0 to " +
           std::to_string(std::numeric_limits<unsigned long long>::max()) + ", got " + shown(value);
  }
  return "";
}

std::string signedInteger(std::string& value) {
  char* stop = nullptr;
  errno = 0;
  std::strtoll(value.c_str(), &stop, 10);
  if (!value.empty() && *stop == '\0' && errno == ERANGE) {
    return "expected an integer from " + std::to_string(std::numeric_limits<long long>::min()) +
           " to " + std::to_string(std::numeric_limits<long long>::max()) + ", got " + shown(value);
  }
  return "";
}

void checkOptions(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_items_expected_max() == 0) continue;  // a flag such as --force takes no value
    if (opt->nonpositional()) opt->check(CLI::Validator(notAFlag, ""));
    // CLI11's own type names: FLOAT for floating point, UINT and INT for integers.
    const std::string type = opt->get_type_name();
    if (startsWith(type, "FLOAT")) opt->check(CLI::Validator(finite, ""));
    if (startsWith(type, "UINT")) opt->check(CLI::Validator(unsignedInteger, ""));
    if (startsWith(type, "INT")) opt->check(CLI::Validator(signedInteger, ""));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) checkOptions(*sub);
}

}  // namespace

std::vector<double> parseNumberList(const std::string& flag, const std::string& text,
                                    std::size_t count, const std::string& what, char sep) {
  std::vector<double> out;
  bool ok = !text.empty();
  std::size_t begin = 0;
  while (ok) {
    const std::size_t end = std::min(text.find(sep, begin), text.size());
    const std::string item = text.substr(begin, end - begin);
    char* stop = nullptr;
    const double v = item.empty() ? 0 : std::strtod(item.c_str(), &stop);
    ok = !item.empty() && *stop == '\0' && std::isfinite(v);
    if (ok) out.push_back(v);
    if (end == text.size()) break;
    begin = end + 1;
  }
  if (!ok || out.size() != count) {
    throw FlagError(flag + ": expected " + what + " (" + std::to_string(count) +
                    " numbers separated by '" + std::string(1, sep) + "'), got " + inQuotes(text));
  }
  return out;
}

sim::FilePose parsePose(const std::string& flag, const std::string& text) {
  const auto v = parseNumberList(flag, text, 4, "x,y,z,yaw_deg");
  sim::FilePose p;
  p.position = {v[0], v[1], v[2]};
  p.yaw_deg = worlds::wrapDeg(v[3]);
  return p;
}

CLI::Validator positiveNumber(const std::string& description) {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        double v = 0;
        if (wholeNumber(value, &v) && std::isfinite(v) && v > 0) return "";
        return "expected a finite number > 0, got " + shown(value);
      },
      description);
}

CLI::Validator integerFrom(long long lo, long long hi, const std::string& description) {
  return CLI::Validator(
      [lo, hi](std::string& value) -> std::string {
        long long v = 0;
        if (wholeInteger(value, &v) && v >= lo && v <= hi) return "";
        const std::string range = hi == std::numeric_limits<int>::max()
                                      ? ">= " + std::to_string(lo)
                                      : "from " + std::to_string(lo) + " to " + std::to_string(hi);
        return "expected an integer " + range + ", got " + shown(value);
      },
      description);
}

CLI::Validator oneOf(std::vector<std::string> words) {
  return CLI::Validator(
      [words = std::move(words)](std::string& value) -> std::string {
        std::string list;
        for (const std::string& w : words) {
          if (w == value) return "";
          list += (list.empty() ? "" : ", ") + w;
        }
        return "expected one of " + list + ", got \"" + printable(value, 200) + "\"";
      },
      "");
}

void checkEveryFlag(CLI::App& app) {
  checkOptions(app);
}

namespace detail {

void rethrowAsFlagError(const Error& e, const std::string& flag) {
  throw FlagError(flag + ": " + e.what());
}

void rethrowFieldAsFlag(const Error& e, std::initializer_list<FieldFlag> fields) {
  const std::string message = e.what();
  for (const FieldFlag& f : fields) {
    const std::string prefix = std::string(f.field) + ": ";
    if (startsWith(message, prefix))
      throw FlagError(f.flag + (": " + message.substr(prefix.size())));
  }
  throw;
}

}  // namespace detail
}  // namespace fsd::tools
