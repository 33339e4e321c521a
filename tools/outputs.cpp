#include "tools/outputs.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/error.h"
#include "tools/parse_args.h"

namespace fsd::tools {

namespace fs = std::filesystem;

void checkOutputFile(const std::string& path) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    throw Error(path + ": cannot write: folder " + dir.string() + " does not exist");
  }
  if (!fs::is_directory(dir, ec)) {
    throw Error(path + ": cannot write: " + dir.string() + " is not a folder");
  }
  if (fs::is_directory(target, ec)) throw Error(path + ": cannot write: it is a folder");
  if (::access(dir.c_str(), W_OK) != 0) {
    throw Error(path + ": cannot write: " + std::strerror(errno));
  }
}

OutputFiles::~OutputFiles() {
  for (const File& f : files_) {
    std::error_code ignored;
    fs::remove(f.temporary, ignored);
  }
}

std::string OutputFiles::add(const std::string& flag, const std::string& path) {
  std::error_code ec;
  for (const File& f : files_) {
    if (fs::absolute(f.path, ec).lexically_normal() == fs::absolute(path, ec).lexically_normal() ||
        fs::equivalent(f.path, path, ec)) {
      throw FlagError(flag + ": the same file as " + f.flag + " (" + printable(path, 200) + ")");
    }
  }
  checkOutputFile(path);
  const fs::path target(path);
  // The pid keeps two processes writing the same target apart, as writeFileAtomic does.
  const std::string temporary = (target.parent_path() / ("." + target.filename().string() +
                                                         ".part" + std::to_string(::getpid())))
                                    .string();
  files_.push_back({flag, path, temporary});
  return temporary;
}

void OutputFiles::commit() {
  for (File& f : files_) {
    std::error_code ec;
    fs::rename(f.temporary, f.path, ec);
    if (ec) throw Error(f.path + ": cannot write: " + ec.message());
    f.temporary.clear();
  }
  files_.clear();
}

}  // namespace fsd::tools
