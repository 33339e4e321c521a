#include "tools/parse_args.h"

#include <cmath>
#include <cstdlib>

#include "core/error.h"

namespace fsd::tools {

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
    throw Error(flag + ": expected " + what + " (" + std::to_string(count) +
                " numbers separated by '" + std::string(1, sep) + "'), got '" + text + "'");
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

}  // namespace fsd::tools
