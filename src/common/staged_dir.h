// An output directory that appears whole or not at all (INTERFACE.md, "No partial output"):
// files are written into a staging directory beside it, which commit() renames into place.
// An earlier directory at that path survives a failed run and is replaced only by commit().
#pragma once
#include <string>

namespace recoil::files {

class StagedDirectory {
 public:
  /// Creates "<dir>.tmp-XXXXXX" next to `dir`. Throws OutputError.
  explicit StagedDirectory(std::string dir);
  /// Removes the staging directory unless committed.
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  /// Path of `name` inside the staging directory.
  std::string path(const std::string& name) const;
  /// Replaces `dir` by the staging directory. Throws OutputError.
  void commit();

 private:
  std::string dir_, staging_;
  bool committed_ = false;
};

}  // namespace recoil::files
