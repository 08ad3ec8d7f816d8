#include "report/staging.h"

#include <unistd.h>

#include <filesystem>
#include <system_error>

#include "common/error.h"

namespace recoil::report {
namespace fs = std::filesystem;

StagingDir::StagingDir(const std::string& final_path) : final_(final_path) {
  const fs::path f(final_path);
  const fs::path parent = f.has_parent_path() ? f.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw OutputError("cannot create '" + parent.string() + "': " + ec.message());
  tmp_ = (parent / ("." + f.filename().string() + ".tmp-" + std::to_string(::getpid()))).string();
  fs::remove_all(tmp_, ec);
  fs::create_directory(tmp_, ec);
  if (ec) throw OutputError("cannot create '" + tmp_ + "': " + ec.message());
}

StagingDir::~StagingDir() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(tmp_, ec);
}

void StagingDir::commit() {
  std::error_code ec;
  const std::string old = tmp_ + ".old";
  const bool had_old = fs::exists(final_, ec);
  if (had_old) {
    fs::rename(final_, old, ec);
    if (ec) throw OutputError("cannot replace '" + final_ + "': " + ec.message());
  }
  fs::rename(tmp_, final_, ec);
  if (ec) {
    std::error_code ec2;
    if (had_old) fs::rename(old, final_, ec2);  // put the earlier report back
    throw OutputError("cannot move the report into '" + final_ + "': " + ec.message());
  }
  committed_ = true;
  if (had_old) fs::remove_all(old, ec);
}

}  // namespace recoil::report
