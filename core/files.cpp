#include "core/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "core/error.h"

namespace fsd {

namespace {
const char* fileKind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a pipe";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}
}  // namespace

std::string readTextFile(const std::string& path) {
  // Only regular files: /dev/zero never ends and a pipe with no writer never opens.
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    throw Error(path + ": cannot open: " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    throw Error(path + ": expected a file, got " + fileKind(st.st_mode));
  }
  if (static_cast<unsigned long long>(st.st_size) > kMaxInputFileBytes) {
    throw Error(path + ": expected a file of at most " + std::to_string(kMaxInputFileBytes >> 20) +
                " MiB, got " + std::to_string(static_cast<unsigned long long>(st.st_size) >> 20) +
                " MiB");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open: " + std::strerror(errno));
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    bytes.append(buf, static_cast<std::size_t>(in.gcount()));
    // A file that grows while it is read is cut off at the cap, not followed.
    if (bytes.size() > kMaxInputFileBytes) {
      throw Error(path + ": expected a file of at most " +
                  std::to_string(kMaxInputFileBytes >> 20) + " MiB, got more");
    }
  }
  if (in.bad()) throw Error(path + ": cannot read: " + std::strerror(errno));
  return bytes;
}

void writeFileAtomic(const std::string& path, const std::string& bytes) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw Error(path + ": cannot write: folder " + dir.string() + " does not exist");
  }
  // The pid keeps two processes writing the same target from sharing a temporary.
  const fs::path tmp = dir / ("." + target.filename().string() + ".tmp" + std::to_string(getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(path + ": cannot write: " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp, ec);
      throw Error(path + ": cannot write: " + std::strerror(errno));
    }
  }
  // The bytes reach the disk before the rename makes them visible, so that a crash never leaves
  // a complete-looking name over a short file.
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd < 0 || ::fsync(fd) != 0) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    fs::remove(tmp, ec);
    throw Error(path + ": cannot write: " + why);
  }
  ::close(fd);
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw Error(path + ": cannot write: " + ec.message());
  }
}

std::string resolveRelativeTo(const std::string& file, const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  if (p.is_absolute()) return path;
  const fs::path base = fs::path(file).parent_path();
  return (base / p).lexically_normal().string();
}

}  // namespace fsd
