// Reading and writing whole files with the project's error conventions: a failure names the
// file; writes go to a temporary name in the same folder and are renamed, so that a reader
// never sees a half-written file and an error leaves nothing behind.
#pragma once

#include <string>

namespace fsd {

// Every input file we read is far smaller (the 30,000-episode train split is ~60 MB); a larger
// one is refused before it is read rather than allowed to take the machine's memory.
inline constexpr unsigned long long kMaxInputFileBytes = 1ULL << 30;

// A regular file's bytes; a directory, device, pipe or socket, or a file over
// kMaxInputFileBytes, is refused with a one-line fsd::Error naming the path.
std::string readTextFile(const std::string& path);
void writeFileAtomic(const std::string& path, const std::string& bytes);
// A path named inside a file is relative to that file (absolute paths stay as they are).
std::string resolveRelativeTo(const std::string& file, const std::string& path);

}  // namespace fsd
