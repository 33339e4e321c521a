// SHA-256 (FIPS 180-4) of bytes and of files, as lower-case hex: what an evaluation's summary
// records of the model and the episode file it used, so that a result can be traced to exact
// inputs and a resumed run can tell that its inputs did not change. Our own, because no Debian
// package the project already depends on offers one.
#pragma once

#include <string>
#include <string_view>

namespace fsd {

// 64 lower-case hex digits.
std::string sha256Hex(std::string_view bytes);
// The file's digest, read in blocks (a model file is megabytes); a file that cannot be read is
// a one-line fsd::Error naming it.
std::string sha256File(const std::string& path);

}  // namespace fsd
