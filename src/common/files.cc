#include "common/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "common/error.h"

namespace recoil::files {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail(const std::string& path, int err) {
  throw OutputError("cannot write " + in_quotes(path) + ": " + std::strerror(err));
}

// Writes all of `content` to `fd`; false with errno on failure.
bool write_all(int fd, const std::string& content) {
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
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) fail(path, errno);
  const bool ok = write_all(fd, content);
  const int err = errno;
  if (::close(fd) != 0 && ok) fail(path, errno);
  if (!ok) fail(path, err);
}

}  // namespace

void write_atomic(const std::string& requested, const std::string& content) {
  std::string path = requested;
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    std::error_code ec;
    const fs::path target = fs::weakly_canonical(path, ec);
    if (ec) throw OutputError("cannot write " + in_quotes(requested) + ": cannot follow the link: " + ec.message());
    path = target.string();
  }
  mode_t mode = 0666;
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw OutputError("cannot write " + in_quotes(requested) + ": it is a directory");
    if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode)) return write_in_place(path, content);
    if (!S_ISREG(st.st_mode))
      throw OutputError("cannot write " + in_quotes(requested) + ": it is not a regular file or a stream");
    mode = st.st_mode & 07777;
  } else {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    mode &= ~mask;
  }
  const fs::path parent = fs::path(path).parent_path();
  std::string pattern = (parent.empty() ? std::string(".") : parent.string()) + "/.recoil-tmp-XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const int fd = ::mkstemp(buf.data());
  if (fd < 0) fail(requested, errno);
  const std::string tmp = buf.data();
  const bool ok = ::fchmod(fd, mode) == 0 && write_all(fd, content);
  int err = errno;
  const bool closed = ::close(fd) == 0;
  if (ok && !closed) err = errno;
  if (!ok || !closed) {
    ::unlink(tmp.c_str());
    fail(requested, err);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    err = errno;
    ::unlink(tmp.c_str());
    fail(requested, err);
  }
}

std::string in_quotes(const std::string& path) { return "'" + path + "'"; }

std::string read_all(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + what + " '" + path + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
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
    why = "starts with '" + std::string(1, name.front()) + "'";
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
