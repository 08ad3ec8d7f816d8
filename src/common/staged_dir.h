// An output directory that appears whole or not at all, and that never costs the user a file.
//
// Files are written into a staging directory beside the final one; commit() swaps it into place
// with one atomic rename (renameat2 RENAME_EXCHANGE, or RENAME_NOREPLACE when nothing is there
// yet) and then removes what it swapped out. An earlier result survives a failed or killed run.
//
// Only our own directories are ever replaced: every directory we write carries a marker file
// (kMarker). An existing path that is not a real directory (a file, a device, a symbolic link),
// or a directory without the marker that is not empty, is refused (InputError, exit 2) before any
// work starts and again at commit. Staging directories left by killed runs (their process is
// gone) are removed by the next run into the same parent directory.
#pragma once
#include <string>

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
  std::string dir_, staging_;
  bool committed_ = false;
};

}  // namespace recoil::files
