#include "common/files.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <vector>

#include "common/cleanup.h"
#include "common/error.h"
#include "common/text.h"

namespace recoil::files {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kTmpPrefix = ".recoil-tmp-";
constexpr std::string_view kNewPrefix = ".recoil-new-";
constexpr std::string_view kStagePrefix = ".recoil-stage-";
constexpr std::string_view kTrashPrefix = ".recoil-trash-";
constexpr std::string_view kLockSuffix = ".lock";

[[noreturn]] void fail(const std::string& path, int err) {
  throw OutputError("cannot write " + in_quotes(path) + ": " + std::strerror(err));
}

// Writes all of `content` to `fd`; false with errno on failure.
bool write_all(int fd, std::string_view content) {
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  return true;
}

void write_in_place(const std::string& path, const std::string& content) {
  if (is_stdout(path)) {
    // The process's own stdout (also a socket, which cannot be opened again by name), after what
    // the program printed there before.
    std::fflush(stdout);
    if (!write_all(STDOUT_FILENO, content)) fail(path, errno);
    return;
  }
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) fail(path, errno);
  const bool ok = write_all(fd, content);
  const int err = errno;
  if (::close(fd) != 0 && ok) fail(path, errno);
  if (!ok) fail(path, err);
}

// The inputs noted so far (identities), shared by the threads of a run.
std::mutex g_inputs_mutex;
std::vector<std::string> g_inputs;

// Leftovers are looked for once per directory and process: a report writes hundreds of files.
void remove_leftovers_once(const std::string& dir) {
  static std::mutex m;
  static std::set<std::string> done;
  {
    std::lock_guard lock(m);
    if (!done.insert(identity(dir)).second) return;
  }
  remove_leftovers(dir);
}

// Opens `path` without following a link or blocking and takes its lock if no process holds it:
// the fd (to close after removing it), or -1 (held by a live run, or not ours to open).
int lock_if_free(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return -1;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

void discard_directory(const std::string& path) {
  std::error_code ec;
  const fs::path dir(path);
  const std::string name = dir.filename().string();
  fs::path victim = dir;
  if (name.starts_with(kStagePrefix)) {
    const fs::path trash = dir.parent_path() / (std::string(kTrashPrefix) + name.substr(kStagePrefix.size()));
    if (std::rename(dir.c_str(), trash.c_str()) == 0) victim = trash;
  }
  fs::remove_all(victim, ec);
}

struct OutputFiles::Pending {
  std::string requested, target;
  bool stream = false;
  std::string content;  ///< streams only: written at commit
  int fd = -1;          ///< the temporary file: unnamed (O_TMPFILE) until commit, or `named`
  std::string named;    ///< its name once it has one
  CleanupEntry entry;
};

OutputFiles::OutputFiles() = default;

OutputFiles::~OutputFiles() {
  for (auto& p : pending_) {
    if (!p->named.empty()) ::unlink(p->named.c_str());
    if (p->fd >= 0) ::close(p->fd);
  }
}

void OutputFiles::add(const std::string& requested, std::string_view content) {
  auto p = std::make_unique<Pending>();
  p->requested = requested;
  p->target = requested;
  struct stat st {};
  // A stream first, reached through any link: /dev/stdout is a link to /proc/self/fd/1, which
  // names a pipe ("pipe:[123]") that no path resolution can follow.
  if (is_stdout(requested) ||
      (::stat(requested.c_str(), &st) == 0 && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode)))) {
    p->stream = true;
    p->content = std::string(content);
    pending_.push_back(std::move(p));
    return;
  }
  if (::lstat(requested.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    std::error_code ec;
    const fs::path target = fs::weakly_canonical(requested, ec);
    if (ec) throw OutputError("cannot write " + in_quotes(requested) + ": cannot follow the link: " + ec.message());
    p->target = target.string();
  }
  mode_t mode = 0666;
  if (::stat(p->target.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw OutputError("cannot write " + in_quotes(requested) + ": it is a directory");
    if (!S_ISREG(st.st_mode))
      throw OutputError("cannot write " + in_quotes(requested) + ": it is not a regular file or a stream");
    mode = st.st_mode & 07777;
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    mode &= ~mask;
  }
  check_not_an_input(p->target, false, in_quotes(requested));
  const std::string parent = parent_dir(p->target);
  remove_leftovers_once(parent);
  p->fd = ::open(parent.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (p->fd < 0) {
    if (errno != EOPNOTSUPP && errno != EISDIR && errno != EINVAL) fail(requested, errno);
    // No unnamed files here (NFS, old kernels): a named one, locked from the start.
    LockedFile f = create_locked_file(parent, kTmpPrefix, "");
    if (f.fd < 0) fail(requested, errno);
    p->fd = f.fd;
    p->named = f.path;
    p->entry = CleanupEntry(p->named, "");
  }
  if (::fchmod(p->fd, mode) != 0 || !write_all(p->fd, content)) {
    const int err = errno;
    pending_.push_back(std::move(p));  // the destructor removes it
    fail(requested, err);
  }
  pending_.push_back(std::move(p));
  fault_point();
}

void OutputFiles::commit() {
  for (auto& p : pending_)
    if (p->stream) write_in_place(p->target, p->content);
  for (auto& p : pending_) {
    if (p->stream) continue;
    if (p->named.empty()) {
      // A name for the unnamed file, locked before it has one (so it is never taken for a leftover).
      if (::flock(p->fd, LOCK_EX) != 0) fail(p->requested, errno);
      const std::string proc = "/proc/self/fd/" + std::to_string(p->fd);
      static std::atomic<unsigned> counter{0};
      for (int attempt = 0; p->named.empty(); ++attempt) {
        const std::string name = parent_dir(p->target) + "/" + std::string(kTmpPrefix) + std::to_string(::getpid()) +
                                 "-" + std::to_string(counter++) + "-" +
                                 std::to_string(std::chrono::steady_clock::now().time_since_epoch().count() % 100000);
        if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, name.c_str(), AT_SYMLINK_FOLLOW) == 0) {
          p->named = name;
        } else if (errno != EEXIST || attempt > 100) {
          fail(p->requested, errno);
        }
      }
      p->entry = CleanupEntry(p->named, "");
    }
    fault_point();
    if (std::rename(p->named.c_str(), p->target.c_str()) != 0) fail(p->requested, errno);
    p->named.clear();
    p->entry = CleanupEntry();
    ::close(p->fd);
    p->fd = -1;
  }
  pending_.clear();
}

void write_atomic(const std::string& path, const std::string& content) {
  OutputFiles f;
  f.add(path, content);
  f.commit();
}

bool is_stdout(const std::string& path) {
  if (path == "-") return true;
  struct stat out {
  }, st{};
  return ::fstat(STDOUT_FILENO, &out) == 0 && ::stat(path.c_str(), &st) == 0 && st.st_dev == out.st_dev &&
         st.st_ino == out.st_ino && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode);
}

std::string in_quotes(const std::string& path) { return "'" + text::echo_path(path) + "'"; }

std::string parent_dir(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

std::string read_all(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + what + " '" + path + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string identity(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) p = fs::absolute(path, ec).lexically_normal();
  std::string s = p.string();
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  return s;
}

bool is_within(const std::string& path, const std::string& dir) {
  const std::string p = identity(path), d = identity(dir);
  return p == d || (p.size() > d.size() && p.compare(0, d.size(), d) == 0 && (d == "/" || p[d.size()] == '/'));
}

void note_input(const std::string& path) {
  const std::string id = identity(path);
  std::lock_guard lock(g_inputs_mutex);
  for (const auto& s : g_inputs)
    if (s == id) return;
  g_inputs.push_back(id);
}

void check_not_an_input(const std::string& output, bool whole_directory, const std::string& role) {
  std::vector<std::string> inputs;
  {
    std::lock_guard lock(g_inputs_mutex);
    inputs = g_inputs;
  }
  if (inputs.empty()) return;
  const std::string out = identity(output);
  for (const auto& in : inputs) {
    if (in == out)
      throw InputError("refusing to write " + in_quotes(output) + " (" + role +
                       "): this run reads it, and writing it would replace the input; name another output");
    if (whole_directory && is_within(in, out))
      throw InputError("refusing to write " + in_quotes(output) + " (" + role + "): this run reads " + in_quotes(in) +
                       ", which is inside it, and the directory is replaced whole; copy the input out of it or "
                       "name another output directory");
  }
}

LockedFile create_locked_file(const std::string& dir, std::string_view prefix, std::string_view suffix) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string pattern = dir + "/" + std::string(kNewPrefix) + "XXXXXX";
    std::vector<char> buf(pattern.begin(), pattern.end());
    buf.push_back('\0');
    const int fd = ::mkostemp(buf.data(), O_CLOEXEC);
    if (fd < 0) return {};
    const std::string fresh = buf.data();
    if (::flock(fd, LOCK_EX) != 0) {
      const int err = errno;
      ::unlink(fresh.c_str());
      ::close(fd);
      errno = err;
      return {};
    }
    LockedFile f;
    f.fd = fd;
    f.id = fresh.substr(fresh.size() - 6);
    f.path = dir + "/" + std::string(prefix) + f.id + std::string(suffix);
    if (::renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, f.path.c_str(), RENAME_NOREPLACE) == 0) return f;
    const int err = errno;
    if ((err == EINVAL || err == ENOSYS) && !fs::exists(f.path) && std::rename(fresh.c_str(), f.path.c_str()) == 0)
      return f;  // a file system without renameat2 flags
    ::unlink(fresh.c_str());
    ::close(fd);
    if (err != EEXIST) {
      errno = err;
      return {};
    }
  }
  errno = EEXIST;
  return {};
}

void remove_leftovers(const std::string& dir) {
  std::error_code ec;
  std::vector<fs::path> entries;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().filename().string().starts_with(".recoil-")) entries.push_back(it->path());
  for (const fs::path& path : entries) {
    const std::string name = path.filename().string();
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0) continue;
    std::error_code e2;
    if (name.starts_with(kTrashPrefix) && S_ISDIR(st.st_mode)) {
      fs::remove_all(path, e2);
    } else if (name.starts_with(kStagePrefix) && name.ends_with(kLockSuffix) && S_ISREG(st.st_mode)) {
      // A staging directory's lock: free means its run is gone.
      const int fd = lock_if_free(path.string());
      if (fd < 0) continue;
      const std::string stage = path.string().substr(0, path.string().size() - kLockSuffix.size());
      if (::lstat(stage.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) discard_directory(stage);
      ::unlink(path.c_str());
      ::close(fd);
    } else if (name.starts_with(kStagePrefix) && S_ISDIR(st.st_mode)) {
      // A live staging directory has its lock from before it exists until after it is gone.
      struct stat lst {};
      if (::lstat((path.string() + std::string(kLockSuffix)).c_str(), &lst) != 0 && errno == ENOENT)
        discard_directory(path.string());
    } else if (name.starts_with(kTmpPrefix) && S_ISREG(st.st_mode)) {
      const int fd = lock_if_free(path.string());
      if (fd < 0) continue;
      ::unlink(path.c_str());
      ::close(fd);
    } else if (name.starts_with(kNewPrefix) && S_ISREG(st.st_mode)) {
      // Named for a few microseconds before it is locked and renamed: only an old one is left over.
      if (std::chrono::system_clock::now() - std::chrono::system_clock::from_time_t(st.st_mtime) <
          std::chrono::hours(1))
        continue;
      const int fd = lock_if_free(path.string());
      if (fd < 0) continue;
      ::unlink(path.c_str());
      ::close(fd);
    }
  }
}

std::optional<std::string> output_name_problem(std::string_view name) {
  constexpr size_t kMaxName = 64;
  auto plain = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); };
  std::string why;
  if (name.empty())
    why = "is empty";
  else if (name.size() > kMaxName)
    why = "is " + std::to_string(name.size()) + " characters long";
  else if (!plain(name.front()))
    why = name.front() >= 0x20 && name.front() < 0x7f ? "starts with '" + std::string(1, name.front()) + "'"
                                                      : "starts with a control or non-ASCII byte";
  else
    for (char c : name)
      if (!plain(c) && c != '.' && c != '_' && c != '-') {
        why = c >= 0x20 && c < 0x7f ? "contains '" + std::string(1, c) + "'" : "contains a control or non-ASCII byte";
        break;
      }
  if (why.empty()) return std::nullopt;
  return "names the output directory, so it must be 1 to 64 characters of A-Z a-z 0-9 . _ - starting with a "
         "letter or digit; it " +
         why;
}

}  // namespace recoil::files
