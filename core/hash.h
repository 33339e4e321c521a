// SHA-256 (FIPS 180-4) of bytes, as lowercase hex: what a model file's provenance and an
// evaluation summary record of the data set and model files they were made from, so that a
// reader can tell two files apart without keeping them.
#pragma once

#include <string>

namespace fsd {

std::string sha256Hex(const std::string& bytes);
// The file's SHA-256 (readTextFile's checks: a regular file, at most 1 GiB).
std::string sha256File(const std::string& path);

}  // namespace fsd
