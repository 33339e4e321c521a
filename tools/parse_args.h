// Parsing the values of command-line flags shared by several subcommands: comma-separated
// numbers such as `--start x,y,z,yaw_deg` and `--size WxH`. Errors are fsd::Error naming the flag.
#pragma once

#include <string>
#include <vector>

#include "sim/episode.h"

namespace fsd::tools {

// Exactly `count` finite numbers separated by `sep`; `what` names them in the message, e.g.
// "--start: expected x,y,z,yaw_deg (4 numbers separated by ','), got '1,2'".
std::vector<double> parseNumberList(const std::string& flag, const std::string& text,
                                    std::size_t count, const std::string& what, char sep = ',');
// x,y,z,yaw_deg -> a pose as files write it (yaw wrapped to (-180, 180]).
sim::FilePose parsePose(const std::string& flag, const std::string& text);

}  // namespace fsd::tools
