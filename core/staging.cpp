#include "core/staging.h"

#include <unistd.h>

#include <filesystem>
#include <system_error>

#include "core/error.h"

namespace fsd {
namespace fs = std::filesystem;

StagingFolder::StagingFolder(std::string path, std::string noun, std::string marker, bool force)
    : path_(std::move(path)) {
  if (path_.empty()) throw Error("--out: expected a folder");
  std::error_code ec;
  // Absolute and normal, so that "." or "runs/" still name a folder with a parent and a name.
  fs::path target = fs::absolute(path_).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();
  target_ = target.string();
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target, ec)) {
      throw Error(path_ + ": expected a folder for " + noun + ", got a file");
    }
    if (!fs::is_empty(target, ec)) {
      if (!force) throw Error(path_ + ": already exists (use --force to replace it)");
      if (!fs::exists(target / marker, ec)) {
        throw Error(path_ + ": expected " + noun + " (with " + marker +
                    ") to replace, got a folder that is not one");
      }
    }
  }
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw Error(path_ + ": cannot write: folder " + parent.string() + " does not exist");
  }
  const std::string name =
      target.filename().empty() ? std::string("out") : target.filename().string();
  // The pid keeps two processes writing the same target from sharing a staging folder.
  staging_ = (parent / ("." + name + ".partial-" + std::to_string(getpid()))).string();
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec)) {
    throw Error(path_ + ": cannot write: " +
                (ec ? ec.message() : std::string("cannot create ") + staging_));
  }
}

StagingFolder::~StagingFolder() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void StagingFolder::commit() {
  std::error_code ec;
  if (fs::exists(target_, ec)) {
    // Renamed aside first, so that the old folder is gone only once the new one is in place.
    const std::string old = staging_ + ".old";
    fs::remove_all(old, ec);
    fs::rename(target_, old, ec);
    if (ec) throw Error(path_ + ": cannot replace: " + ec.message());
    fs::rename(staging_, target_, ec);
    if (ec) {
      std::error_code ignored;
      fs::rename(old, target_, ignored);
      throw Error(path_ + ": cannot write: " + ec.message());
    }
    fs::remove_all(old, ec);
  } else {
    fs::rename(staging_, target_, ec);
    if (ec) throw Error(path_ + ": cannot write: " + ec.message());
  }
  committed_ = true;
}

}  // namespace fsd
