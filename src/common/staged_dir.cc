#include "common/staged_dir.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "common/files.h"

namespace recoil::files {
namespace fs = std::filesystem;
namespace {

// Atomic swap or move-into-place; -1 with errno when the file system cannot do it atomically.
int rename2(const std::string& from, const std::string& to, unsigned flags) {
  return ::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), flags);
}

}  // namespace

void check_replaceable(const std::string& dir) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  if (ec || st.type() == fs::file_type::not_found) return;
  if (st.type() == fs::file_type::symlink)
    throw InputError("refusing to write " + in_quotes(dir) +
                     ": it is a symbolic link; recoil replaces its output directory whole, so give the real path");
  if (st.type() != fs::file_type::directory)
    throw InputError("refusing to write " + in_quotes(dir) + ": it exists and is not a directory");
  if (fs::exists(fs::path(dir) / kMarker, ec)) return;
  if (fs::is_empty(dir, ec) && !ec) return;
  throw InputError("refusing to replace " + in_quotes(dir) + ": it is a directory that recoil did not write (no " +
                   std::string(kMarker) +
                   " inside) and it is not empty; name a new or empty directory, or move it away yourself");
}

StagedDirectory::StagedDirectory(std::string dir) : dir_(std::move(dir)) {
  while (dir_.size() > 1 && dir_.back() == '/') dir_.pop_back();
  if (dir_.empty() || dir_ == "." || dir_ == ".." || dir_ == "/" || fs::path(dir_).filename() == "." ||
      fs::path(dir_).filename() == "..")
    throw InputError("refusing to write " + in_quotes(dir_) + ": an output directory needs a name of its own");
  const std::string parent = parent_dir(dir_);
  std::error_code ec;
  if (!fs::is_directory(parent, ec))
    throw OutputError("cannot write " + in_quotes(dir_) + ": directory " + in_quotes(parent) + " does not exist");
  check_replaceable(dir_);
  check_not_an_input(dir_, true, "the output directory");
  remove_leftovers(parent);
  const LockedFile lock = create_locked_file(parent, ".recoil-stage-", ".lock");
  if (lock.fd < 0)
    throw OutputError("cannot create a directory beside " + in_quotes(dir_) + ": " + std::strerror(errno));
  lock_fd_ = lock.fd;
  lock_path_ = lock.path;
  staging_ = parent + "/.recoil-stage-" + lock.id;
  if (::mkdir(staging_.c_str(), 0777) != 0) {
    const int err = errno;
    release();
    throw OutputError("cannot create a directory beside " + in_quotes(dir_) + ": " + std::strerror(err));
  }
  cleanup_ = CleanupEntry(staging_, lock_path_);
  std::ofstream marker(fs::path(staging_) / kMarker);
  marker << "This directory was written by recoil; recoil replaces it whole when asked to write here again.\n";
  if (!marker.flush()) {
    const int err = errno;
    discard_directory(staging_);
    release();
    throw OutputError("cannot write " + in_quotes(staging_ + "/" + kMarker) + ": " + std::strerror(err));
  }
}

void StagedDirectory::release() {
  cleanup_ = CleanupEntry();
  if (!lock_path_.empty()) ::unlink(lock_path_.c_str());
  if (lock_fd_ >= 0) ::close(lock_fd_);
  lock_fd_ = -1;
  lock_path_.clear();
}

StagedDirectory::~StagedDirectory() {
  if (!committed_ && !staging_.empty()) discard_directory(staging_);
  release();
}

std::string StagedDirectory::path(const std::string& name) const { return staging_ + "/" + name; }

void StagedDirectory::commit() {
  check_replaceable(dir_);                                 // the path may have changed while we worked
  check_not_an_input(dir_, true, "the output directory");  // inputs read since the start
  fault_point();
  std::error_code ec;
  const bool exists = fs::symlink_status(dir_, ec).type() != fs::file_type::not_found;
  if (!exists) {
    if (rename2(staging_, dir_, RENAME_NOREPLACE) == 0) {
      committed_ = true;
      release();
      return;
    }
    if (errno == EINVAL || errno == ENOSYS) {  // no renameat2 here: a plain rename is atomic too
      if (std::rename(staging_.c_str(), dir_.c_str()) == 0) {
        committed_ = true;
        release();
        return;
      }
    }
    if (errno != EEXIST && errno != ENOTEMPTY)
      throw OutputError("cannot move the results into " + in_quotes(dir_) + ": " + std::strerror(errno));
    check_replaceable(dir_);  // another run put its result there first: replace it like ours
  }
  if (rename2(staging_, dir_, RENAME_EXCHANGE) == 0) {
    committed_ = true;
    fault_point();
    discard_directory(staging_);  // now holds the earlier result
    release();
    return;
  }
  if (errno != EINVAL && errno != ENOSYS)
    throw OutputError("cannot replace " + in_quotes(dir_) + ": " + std::strerror(errno));
  // A file system without RENAME_EXCHANGE: the earlier result aside, then the new one in.
  const std::string old = parent_dir(dir_) + "/.recoil-trash-" + fs::path(staging_).filename().string();
  if (std::rename(dir_.c_str(), old.c_str()) != 0)
    throw OutputError("cannot replace " + in_quotes(dir_) + ": " + std::strerror(errno));
  if (std::rename(staging_.c_str(), dir_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::rename(old.c_str(), dir_.c_str());
    throw OutputError("cannot move the results into " + in_quotes(dir_) + ": " + why);
  }
  committed_ = true;
  fs::remove_all(old, ec);
  release();
}

}  // namespace recoil::files
