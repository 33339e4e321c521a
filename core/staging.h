// An output folder built out of sight: everything is written into a hidden sibling folder, which
// commit() renames into place. An error or an interruption leaves no half-written folder, and an
// existing folder is replaced only after the new one is complete.
//
// The one --force rule for every command that writes a folder (run dumps, data sets, evaluations):
// a new or empty target is always fine; a target with files in it needs force, and even then is
// replaced only when its marker file holds the kind's schema and everything else in it is
// something the kind's writer writes, so that a typo never deletes some other folder and
// --force never deletes a file the command did not write.
#pragma once

#include <string>
#include <vector>

namespace fsd {

// What a folder of one kind is, declared by the code that writes it.
struct FolderKind {
  std::string noun;    // names the kind in messages: "a run dump", "a data set folder"
  std::string marker;  // the file that makes a folder one of this kind: "trajectory.json"
  std::string schema;  // its top-level "schema": "fsdvln.trajectory/1"
  // Every name the writer may put in the folder, relative to it: a file ("metrics.json") or a
  // pattern in one folder ("frames/*.png"; `*` never matches a leading dot). The marker is
  // implied.
  std::vector<std::string> contents;
};

class StagingFolder {
 public:
  // Checks the rule and creates the staging folder; throws fsd::Error before any work when the
  // rule refuses. Removes the staging folders of earlier runs for the same target whose process
  // is gone (a killed run's `.NAME.partial-PID`).
  StagingFolder(std::string path, FolderKind kind, bool force);
  ~StagingFolder();  // removes the staging folder unless committed
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;

  // Where to write now (absolute).
  const std::string& staging() const { return staging_; }
  // The folder as the user named it, for messages.
  const std::string& path() const { return path_; }
  // Moves the staged folder into place. Without force, a target that appeared with something in
  // it since the constructor (another run writing there) is refused, never replaced; with force,
  // it is replaced only if it still passes the rule.
  void commit();
  bool committed() const { return committed_; }

 private:
  void checkReplaceable() const;

  std::string path_;
  FolderKind kind_;
  bool force_ = false;
  std::string target_;
  std::string staging_;
  bool committed_ = false;
};

}  // namespace fsd
