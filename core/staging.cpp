#include "core/staging.h"

#include <fcntl.h>
#include <fnmatch.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "core/error.h"
#include "core/json_reader.h"

namespace fsd {
namespace fs = std::filesystem;

namespace {

// Reads only as far as the top-level "schema" string: a marker may be a trajectory of hundreds of
// megabytes, and the rule needs one field of it, not its whole tree in memory.
class SchemaFinder : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::string schema;

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t& s) override {
    if (depth_ == 1 && schema_next_) {
      schema = s;
      return false;  // found: stop reading
    }
    return value();
  }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override { return open(); }
  bool key(string_t& k) override {
    schema_next_ = depth_ == 1 && k == "schema";
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t) override { return open(); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override {
    return false;
  }

 private:
  bool value() {
    schema_next_ = false;
    return true;
  }
  bool open() {
    schema_next_ = false;
    return ++depth_ <= static_cast<int>(json::kMaxJsonDepth);
  }
  bool close() {
    --depth_;
    return true;
  }
  int depth_ = 0;
  bool schema_next_ = false;
};

std::string schemaOf(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  SchemaFinder finder;
  if (in) nlohmann::json::sax_parse(in, &finder);
  return finder.schema;
}

bool matchesAny(const std::vector<std::string>& patterns, const std::string& rel) {
  for (const std::string& p : patterns) {
    if (::fnmatch(p.c_str(), rel.c_str(), FNM_PATHNAME | FNM_PERIOD) == 0) return true;
  }
  return false;
}

// A folder some pattern's file lies in: `rel` matches the part of a pattern before one of its
// slashes ("dumps/00012" is a folder of "dumps/*/frames/*.png").
bool isFolderOfAny(const std::vector<std::string>& patterns, const std::string& rel) {
  for (const std::string& p : patterns) {
    for (std::size_t slash = p.find('/'); slash != std::string::npos;
         slash = p.find('/', slash + 1)) {
      if (::fnmatch(p.substr(0, slash).c_str(), rel.c_str(), FNM_PATHNAME | FNM_PERIOD) == 0)
        return true;
    }
  }
  return false;
}

// The pid in ".NAME.partial-PID" or ".NAME.partial-PID.old" (the aside copy of commit), or 0
// when `entry` is not a staging folder of NAME.
pid_t stagingPid(const std::string& entry, const std::string& name) {
  const std::string prefix = "." + name + ".partial-";
  if (entry.compare(0, prefix.size(), prefix) != 0) return 0;
  std::string digits = entry.substr(prefix.size());
  const std::string old = ".old";
  if (digits.size() > old.size() &&
      digits.compare(digits.size() - old.size(), old.size(), old) == 0) {
    digits.resize(digits.size() - old.size());
  }
  if (digits.empty() || digits.size() > 9 ||
      digits.find_first_not_of("0123456789") != std::string::npos) {
    return 0;
  }
  return static_cast<pid_t>(std::stol(digits));
}

// A killed run cannot clean up after itself; the next run for the same target does, for the
// processes that no longer exist. ESRCH only: a live process, or one of another user (EPERM),
// keeps its folder, so that a run still writing is never disturbed.
void removeStaleStaging(const fs::path& parent, const std::string& name) {
  std::error_code ec;
  std::vector<fs::path> stale;
  for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
    const pid_t pid = stagingPid(it->path().filename().string(), name);
    if (pid > 0 && pid != ::getpid() && ::kill(pid, 0) != 0 && errno == ESRCH) {
      stale.push_back(it->path());
    }
  }
  for (const fs::path& p : stale) fs::remove_all(p, ec);
}

// rename(2) that never replaces: a target that appeared meanwhile is EEXIST, not overwritten.
// A file system without RENAME_NOREPLACE falls back to rename(2), which still refuses a folder
// with anything in it (ENOTEMPTY) and replaces at most an empty one.
int renameNoReplace(const std::string& from, const std::string& to) {
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) return 0;
  if (errno != EINVAL && errno != ENOSYS) return errno;
  return ::rename(from.c_str(), to.c_str()) == 0 ? 0 : errno;
}

}  // namespace

StagingFolder::StagingFolder(std::string path, FolderKind kind, bool force)
    : path_(std::move(path)), kind_(std::move(kind)), force_(force) {
  if (path_.empty()) throw Error("--out: expected a folder");
  std::error_code ec;
  // Absolute and normal, so that "." or "runs/" still name a folder with a parent and a name.
  fs::path target = fs::absolute(path_).lexically_normal();
  if (target.filename().empty()) target = target.parent_path();
  target_ = target.string();
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target, ec)) {
      throw Error(path_ + ": expected a folder for " + kind_.noun + ", got a file");
    }
    if (!fs::is_empty(target, ec)) {
      if (!force_) throw Error(path_ + ": already exists (use --force to replace it)");
      checkReplaceable();
    }
  }
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw Error(path_ + ": cannot write: folder " + parent.string() + " does not exist");
  }
  const std::string name =
      target.filename().empty() ? std::string("out") : target.filename().string();
  removeStaleStaging(parent, name);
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

void StagingFolder::checkReplaceable() const {
  const fs::path target(target_);
  const fs::path marker = target / kind_.marker;
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(marker, ec))) {
    throw Error(path_ + ": expected " + kind_.noun + " (with " + kind_.marker +
                ") to replace, got a folder that is not one");
  }
  // The name alone proves nothing: any folder may hold a file called manifest.json.
  if (schemaOf(marker) != kind_.schema) {
    throw Error(path_ + ": expected " + kind_.noun + " (with " + kind_.marker + " of schema " +
                kind_.schema + ") to replace, got a folder whose " + kind_.marker + " is not one");
  }
  // Everything the writer did not write stays: the whole folder is refused instead.
  std::vector<std::string> unknown;
  for (fs::recursive_directory_iterator it(target, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string rel = it->path().lexically_relative(target).generic_string();
    const fs::file_status st = it->symlink_status(ec);
    bool known = false;
    if (fs::is_directory(st)) {
      known = isFolderOfAny(kind_.contents, rel);
      if (!known) {
        it.disable_recursion_pending();
        unknown.push_back(rel + "/");
        continue;
      }
    } else if (fs::is_regular_file(st)) {
      known = rel == kind_.marker || matchesAny(kind_.contents, rel);
    }
    if (!known) unknown.push_back(rel);
  }
  if (ec) throw Error(path_ + ": cannot read: " + ec.message());
  if (!unknown.empty()) {
    std::sort(unknown.begin(), unknown.end());
    const std::string more =
        unknown.size() > 1 ? " (and " + std::to_string(unknown.size() - 1) + " more)" : "";
    throw Error(path_ + ": expected " + kind_.noun + " to replace, got one with " +
                unknown.front() + more + ", which " + kind_.noun +
                " does not write; --force deletes only what the command writes: move it away");
  }
}

void StagingFolder::commit() {
  std::error_code ec;
  std::string old;
  if (fs::exists(fs::symlink_status(target_, ec))) {
    if (force_ && !fs::is_empty(target_, ec)) {
      // Checked again: the folder may have changed since the constructor looked.
      checkReplaceable();
      // Renamed aside first, so that the old folder is gone only once the new one is in place.
      old = staging_ + ".old";
      fs::remove_all(old, ec);
      fs::rename(target_, old, ec);
      if (ec) throw Error(path_ + ": cannot replace: " + ec.message());
    } else {
      // An empty folder holds nothing to lose; rmdir fails on one that is not empty.
      ::rmdir(target_.c_str());
    }
  }
  if (const int err = renameNoReplace(staging_, target_)) {
    if (!old.empty()) {
      std::error_code ignored;
      fs::rename(old, target_, ignored);
    }
    if (err == EEXIST || err == ENOTEMPTY || err == ENOTDIR) {
      throw Error(path_ +
                  ": already exists: another run wrote it while this one ran (use --force to "
                  "replace it)");
    }
    throw Error(path_ + ": cannot write: " + std::strerror(err));
  }
  if (!old.empty()) fs::remove_all(old, ec);
  committed_ = true;
}

}  // namespace fsd
