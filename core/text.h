// Numbers in text for people (summaries, progress lines, the fly loop, table cells): fixed
// decimals, so that the same value always reads the same.
#pragma once

#include <string>

namespace fsd {

// 12.345 -> "12.3" with the default one decimal.
std::string fixed(double value, int decimals = 1);

// printf into a std::string of any length, for table cells and report lines.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace fsd
