// An output folder built out of sight: everything is written into a hidden sibling folder, which
// commit() renames into place. An error or an interruption leaves no half-written folder, and an
// existing folder is replaced only after the new one is complete.
//
// The one --force rule for every command that writes a folder (run dumps, data sets, evaluations):
// a new or empty target is always fine; a target with files in it needs force, and even then is
// replaced only when it holds `marker` (a run dump's trajectory.json, a data set's manifest.json),
// so that a typo never deletes some other folder.
#pragma once

#include <string>

namespace fsd {

class StagingFolder {
 public:
  // `noun` names the kind in messages ("a run dump", "a data set folder"). Checks the rule and
  // creates the staging folder; throws fsd::Error before any work when the rule refuses.
  StagingFolder(std::string path, std::string noun, std::string marker, bool force);
  ~StagingFolder();  // removes the staging folder unless committed
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  // Where to write now (absolute).
  const std::string& staging() const { return staging_; }
  // The folder as the user named it, for messages.
  const std::string& path() const { return path_; }
  // Moves the staged folder into place, replacing an earlier one of the same kind.
  void commit();
  bool committed() const { return committed_; }

 private:
  std::string path_;
  std::string target_;
  std::string staging_;
  bool committed_ = false;
};

}  // namespace fsd
