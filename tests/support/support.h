// What every test executable shares: a temporary folder of its own and the paths of the shipped
// data. Header-only, so that each module's test executable takes just what it includes.
#pragma once

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

namespace fsd::test {

// A fresh folder under the system's temporary folder, unique to this process and this object
// (pid + counter: CTest runs test executables in parallel), removed with everything in it when
// the object goes. The folder itself is created unless `create` is false (for tests of commands
// that must create their output folder).
class TempDir {
 public:
  explicit TempDir(const std::string& name, bool create = true) {
    static std::atomic<int> counter{0};
    path_ =
        std::filesystem::temp_directory_path() /
        ("fsdvln-test-" + name + "-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    if (create) std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string str() const { return path_.string(); }
  // A path inside the folder.
  std::string operator/(const std::string& rel) const { return (path_ / rel).string(); }

 private:
  std::filesystem::path path_;
};

// A file or folder of the source tree (shipped worlds, scenarios, episodes).
inline std::string sourcePath(const std::string& rel) {
  return std::string(FSDVLN_SOURCE_DIR) + "/" + rel;
}
// A shipped example world, by name ("downtown" -> worlds/examples/downtown.json).
inline std::string exampleWorld(const std::string& name) {
  return sourcePath("worlds/examples/" + name + ".json");
}
// A file's bytes ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every file below `dir`, relative path -> bytes: run dumps compared whole.
inline std::map<std::string, std::string> folderFiles(const std::filesystem::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file())
      files[std::filesystem::relative(e.path(), dir).string()] = slurp(e.path());
  }
  return files;
}

// The built `fsdvln` command.
inline std::string binaryPath() {
  return FSDVLN_BINARY;
}

}  // namespace fsd::test
