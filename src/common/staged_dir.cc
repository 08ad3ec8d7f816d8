#include "common/staged_dir.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include "common/error.h"

namespace recoil::files {
namespace fs = std::filesystem;

StagedDirectory::StagedDirectory(std::string dir) : dir_(std::move(dir)) {
  while (dir_.size() > 1 && dir_.back() == '/') dir_.pop_back();
  const fs::path parent = fs::path(dir_).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec))
    throw OutputError("cannot write '" + dir_ + "': directory '" + parent.string() + "' does not exist");
  std::string pattern = dir_ + ".tmp-XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data()))
    throw OutputError("cannot create a directory beside '" + dir_ + "': " + std::strerror(errno));
  staging_ = buf.data();
  // mkdtemp makes it private (0700); the result is an ordinary directory.
  using fs::perms;
  fs::permissions(
      staging_, perms::owner_all | perms::group_read | perms::group_exec | perms::others_read | perms::others_exec, ec);
}

StagedDirectory::~StagedDirectory() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

std::string StagedDirectory::path(const std::string& name) const { return staging_ + "/" + name; }

void StagedDirectory::commit() {
  std::error_code ec;
  // Move an earlier result aside first, so that a failed rename leaves it in place.
  std::string old;
  if (fs::exists(dir_, ec)) {
    if (!fs::is_directory(dir_, ec)) throw OutputError("cannot write '" + dir_ + "': a file of that name exists");
    old = staging_ + ".old";
    fs::rename(dir_, old, ec);
    if (ec) throw OutputError("cannot replace '" + dir_ + "': " + ec.message());
  }
  fs::rename(staging_, dir_, ec);
  if (ec) {
    std::error_code ignored;
    if (!old.empty()) fs::rename(old, dir_, ignored);
    throw OutputError("cannot move the results into '" + dir_ + "': " + ec.message());
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace recoil::files
