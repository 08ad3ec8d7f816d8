#include "common/staged_dir.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "common/error.h"
#include "common/files.h"

namespace recoil::files {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kStagePrefix = ".recoil-stage-";

std::string parent_of(const std::string& dir) {
  const fs::path parent = fs::path(dir).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

bool process_alive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

// Staging directories of runs whose process is gone: ours by name and by marker.
void remove_stale_staging(const std::string& parent) {
  std::error_code ec;
  for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!name.starts_with(kStagePrefix)) continue;
    const long pid = std::strtol(name.c_str() + kStagePrefix.size(), nullptr, 10);
    if (process_alive(pid)) continue;
    std::error_code e2;
    if (!it->is_directory(e2) || it->is_symlink(e2) || !fs::exists(it->path() / kMarker, e2)) continue;
    fs::remove_all(it->path(), e2);
  }
}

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
  const std::string parent = parent_of(dir_);
  std::error_code ec;
  if (!fs::is_directory(parent, ec))
    throw OutputError("cannot write " + in_quotes(dir_) + ": directory " + in_quotes(parent) + " does not exist");
  check_replaceable(dir_);
  remove_stale_staging(parent);
  std::string pattern = parent + "/" + std::string(kStagePrefix) + std::to_string(::getpid()) + "-XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data()))
    throw OutputError("cannot create a directory beside " + in_quotes(dir_) + ": " + std::strerror(errno));
  staging_ = buf.data();
  // mkdtemp makes it private (0700); the result is an ordinary directory.
  using fs::perms;
  fs::permissions(
      staging_, perms::owner_all | perms::group_read | perms::group_exec | perms::others_read | perms::others_exec, ec);
  std::ofstream marker(fs::path(staging_) / kMarker);
  marker << "This directory was written by recoil; recoil replaces it whole when asked to write here again.\n";
  if (!marker.flush()) {
    fs::remove_all(staging_, ec);
    throw OutputError("cannot write " + in_quotes(staging_ + "/" + kMarker) + ": " + std::strerror(errno));
  }
}

StagedDirectory::~StagedDirectory() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

std::string StagedDirectory::path(const std::string& name) const { return staging_ + "/" + name; }

void StagedDirectory::commit() {
  check_replaceable(dir_);  // the path may have changed while we worked
  std::error_code ec;
  const bool exists = fs::symlink_status(dir_, ec).type() != fs::file_type::not_found;
  if (!exists) {
    if (rename2(staging_, dir_, RENAME_NOREPLACE) == 0) {
      committed_ = true;
      return;
    }
    if (errno == EINVAL || errno == ENOSYS) {  // no renameat2 here: a plain rename is atomic too
      if (std::rename(staging_.c_str(), dir_.c_str()) == 0) {
        committed_ = true;
        return;
      }
    }
    if (errno != EEXIST && errno != ENOTEMPTY)
      throw OutputError("cannot move the results into " + in_quotes(dir_) + ": " + std::strerror(errno));
    check_replaceable(dir_);  // another run put its result there first: replace it like ours
  }
  if (rename2(staging_, dir_, RENAME_EXCHANGE) == 0) {
    committed_ = true;
    fs::remove_all(staging_, ec);  // now holds the earlier result
    return;
  }
  if (errno != EINVAL && errno != ENOSYS)
    throw OutputError("cannot replace " + in_quotes(dir_) + ": " + std::strerror(errno));
  // A file system without RENAME_EXCHANGE: the earlier result aside, then the new one in.
  const std::string old = staging_ + ".old";
  if (std::rename(dir_.c_str(), old.c_str()) != 0)
    throw OutputError("cannot replace " + in_quotes(dir_) + ": " + std::strerror(errno));
  if (std::rename(staging_.c_str(), dir_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::rename(old.c_str(), dir_.c_str());
    throw OutputError("cannot move the results into " + in_quotes(dir_) + ": " + why);
  }
  committed_ = true;
  fs::remove_all(old, ec);
}

}  // namespace recoil::files
