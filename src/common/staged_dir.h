// An output directory that appears whole or not at all, and that never costs the user a file.
//
// Files are written into a staging directory beside the final one; commit() swaps it into place
// with one atomic rename (renameat2 RENAME_EXCHANGE, or RENAME_NOREPLACE when nothing is there
// yet) and then removes what it swapped out. An earlier result survives a failed or killed run.
//
// Only our own directories are ever replaced: every directory we write carries a marker file
// (kMarker). An existing path that is not a real directory (a file, a device, a symbolic link),
// or a directory without the marker that is not empty, is refused (InputError, exit 2) before any
// work starts and again at commit. Nor is a directory that holds an input of the run (note_input).
//
// A staging directory is owned by a lock: the file <staging>.lock beside it, locked (flock) by
// the run from before the directory exists until after it is gone. Another run, in any PID
// namespace or on any host of a shared file system, removes a staging directory only when it
// can take that lock (its run is gone) or when the lock file is missing (a removal stopped half
// way); the removal renames it to a trash name first. SIGINT, SIGTERM and SIGHUP remove a run's
// own staging directory (cleanup.h).
#pragma once
#include <string>

#include "common/cleanup.h"

namespace recoil::files {

/// Name of the marker file inside every output directory recoil writes.
inline constexpr const char* kMarker = ".recoil-output";

/// Throws InputError unless `dir` is absent, an empty directory, or a directory carrying the
/// marker (one of ours). A symbolic link or a non-directory is refused.
void check_replaceable(const std::string& dir);

class StagedDirectory {
 public:
  /// Checks `dir` (check_replaceable), cleans stale staging directories in its parent and
  /// creates a fresh staging directory there. Throws InputError or OutputError.
  explicit StagedDirectory(std::string dir);
  /// Removes the staging directory unless committed.
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  /// Path of `name` inside the staging directory.
  std::string path(const std::string& name) const;
  /// Puts the staging directory in place of `dir` atomically. Throws InputError or OutputError.
  void commit();

 private:
  void release();
  std::string dir_, staging_, lock_path_;
  int lock_fd_ = -1;
  CleanupEntry cleanup_;
  bool committed_ = false;
};

}  // namespace recoil::files
