// The output files of a command, all or none (DESIGN.md: no partial output). A single file is
// already atomic (writeFileAtomic); a command that writes several (world render's frame and
// depths) must not leave the first when a later one fails. Every path is checked before any
// work is done, so that a path that cannot be written fails fast, before a long computation.
#pragma once

#include <string>
#include <vector>

namespace fsd::tools {

// Throws fsd::Error "PATH: cannot write: ..." when PATH's folder does not exist, is not a
// folder or cannot be written to, or PATH is a folder.
void checkOutputFile(const std::string& path);

class OutputFiles {
 public:
  OutputFiles() = default;
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;
  // Removes the temporaries of files that were not committed.
  ~OutputFiles();

  // Checks `path` (checkOutputFile) and returns the hidden temporary name beside it to write
  // it to; `flag` names it when two flags give the same file.
  std::string add(const std::string& flag, const std::string& path);
  // Renames every temporary onto its path; call once everything was written.
  void commit();

 private:
  struct File {
    std::string flag, path, temporary;
  };
  std::vector<File> files_;
};

}  // namespace fsd::tools
