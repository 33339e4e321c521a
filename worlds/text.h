// Numbers in text for people (summaries, progress lines, the fly loop): fixed decimals, so that
// the same value always reads the same.
#pragma once

#include <string>

namespace fsd {

// 12.345 -> "12.3" with the default one decimal.
std::string fixed(double value, int decimals = 1);

}  // namespace fsd
