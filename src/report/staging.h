// A report directory written aside and renamed into place (INTERFACE.md: "a report
// directory appears whole or not at all, and an earlier report at that path survives a
// failed run").
#pragma once
#include <string>

namespace recoil::report {

class StagingDir {
 public:
  /// Creates `<parent of final>/.<name>.tmp-<pid>`. Throws OutputError.
  explicit StagingDir(const std::string& final_path);
  ~StagingDir();  ///< removes the staging directory unless committed
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;

  const std::string& path() const { return tmp_; }
  /// Replaces the final directory by the staged one: the old one is renamed away first and
  /// removed only once the new one is in place. Throws OutputError.
  void commit();

 private:
  std::string final_, tmp_;
  bool committed_ = false;
};

}  // namespace recoil::report
