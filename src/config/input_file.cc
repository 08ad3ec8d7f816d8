#include "config/input_file.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/error.h"
#include "common/files.h"
#include "common/limits.h"
#include "common/text.h"

namespace recoil::config {
namespace {

// A whole cell as a double; from_chars does not take a leading '+'.
std::optional<double> parse_cell(std::string_view cell) {
  if (cell.starts_with('+')) cell.remove_prefix(1);
  double v = 0.0;
  const char* end = cell.data() + cell.size();
  auto [ptr, ec] = std::from_chars(cell.data(), end, v);
  if (ec != std::errc() || ptr != end || cell.empty()) return std::nullopt;
  return v;
}

}  // namespace

void ErrorList::throw_if_any() const {
  if (empty()) return;
  std::string text;
  for (const auto& line : lines_) text += (text.empty() ? "" : "\n") + line;
  if (more_) text += "\n... and " + std::to_string(more_) + " more problem" + (more_ == 1 ? "" : "s") + " not shown";
  throw InputError(text);
}

namespace {

// Why a file of this type is not read as input text, or nullptr for a regular file.
const char* refused_type(mode_t mode) {
  if (S_ISREG(mode)) return nullptr;
  if (S_ISDIR(mode)) return "is a directory, not a regular file";
  if (S_ISCHR(mode)) return "is a character device, not a regular file";
  if (S_ISBLK(mode)) return "is a block device, not a regular file";
  if (S_ISFIFO(mode)) return "is a FIFO, not a regular file";
  if (S_ISSOCK(mode)) return "is a socket, not a regular file";
  return "is not a regular file";
}

// The file opened for reading, or -1 with `why` set: the system's reason, or the type of a
// special file. O_NONBLOCK: opening a FIFO must not wait for a writer; the type is checked on
// the open file, so that it cannot change between the check and the read.
int open_regular(const std::string& path, std::string* why, struct stat& st) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (why) *why = std::strerror(errno);
    return -1;
  }
  const char* refused = ::fstat(fd, &st) != 0 ? std::strerror(errno) : refused_type(st.st_mode);
  if (!refused) {
    files::note_input(path);  // an input of this run: no output of it may replace it
    return fd;
  }
  if (why) *why = refused;
  ::close(fd);
  return -1;
}

// read(2) without EINTR.
ssize_t read_some(int fd, char* buf, size_t n) {
  for (;;) {
    const ssize_t got = ::read(fd, buf, n);
    if (got >= 0 || errno != EINTR) return got;
  }
}

}  // namespace

std::optional<std::string> read_text_file(const std::string& path, std::string* why, double max_bytes,
                                          std::string_view limit_name) {
  auto fail = [&](std::string reason) -> std::optional<std::string> {
    if (why) *why = std::move(reason);
    return std::nullopt;
  };
  struct stat st {};
  const int fd = open_regular(path, why, st);
  if (fd < 0) return std::nullopt;
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  const double limit = std::max(0.0, max_bytes);
  if (static_cast<double>(st.st_size) > limit)
    return fail(std::to_string(st.st_size) + " bytes, " + over_limit(limit_name, limit));
  std::string text;
  text.reserve(static_cast<size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    const ssize_t n = read_some(fd, buf, sizeof buf);
    if (n < 0) return fail(std::strerror(errno));
    if (n == 0) break;
    text.append(buf, static_cast<size_t>(n));
    // A file that grows while read (or a /proc file that reports size 0) stops here too.
    if (static_cast<double>(text.size()) > limit)
      return fail("more than " + text::shortest(limit) + " bytes, " + over_limit(limit_name, limit));
  }
  return text;
}

std::unique_ptr<LineReader> LineReader::open(const std::string& path, std::string* why, double max_line_length) {
  struct stat st {};
  const int fd = open_regular(path, why, st);
  if (fd < 0) return nullptr;
  return std::unique_ptr<LineReader>(new LineReader(fd, path, max_line_length));
}

LineReader::~LineReader() { ::close(fd_); }

bool LineReader::next(std::string& line) {
  line.clear();
  for (;;) {
    const size_t end = buf_.find('\n', pos_);
    const size_t stop = end == std::string::npos ? buf_.size() : end;
    line.append(buf_, pos_, stop - pos_);
    pos_ = stop;
    if (static_cast<double>(line.size()) > max_line_length_)
      throw InputError(path_ + ":" + std::to_string(line_no_ + 1) + ": more than " + text::shortest(max_line_length_) +
                       " characters, " + over_limit("max_line_length", max_line_length_));
    if (end != std::string::npos) {
      ++pos_;
      break;
    }
    buf_.resize(65536);
    const ssize_t n = read_some(fd_, buf_.data(), buf_.size());
    if (n < 0) throw InputError("cannot read '" + text::echo_path(path_) + "': " + std::strerror(errno));
    buf_.resize(static_cast<size_t>(n));
    pos_ = 0;
    if (n == 0) {
      if (line.empty()) return false;  // the end (a last line without its LF is still a line)
      break;
    }
  }
  ++line_no_;
  if (line.ends_with('\r')) line.pop_back();
  return true;
}

void add_in_line_order(std::vector<Problem> problems, ErrorList& errors) {
  std::stable_sort(problems.begin(), problems.end(),
                   [](const Problem& a, const Problem& b) { return a.line < b.line; });
  for (auto& p : problems) errors.add(std::move(p.text));
}

NumericCsv parse_numeric_csv(std::string_view text, const std::string& name, double max_line_length) {
  NumericCsv csv;
  // Past kMaxProblems, the text of a problem is not even built.
  auto room = [&csv] {
    if (csv.problems.size() < NumericCsv::kMaxProblems) return true;
    ++csv.more_problems;
    return false;
  };
  text::for_each_line(text, [&](std::string_view line, int line_no) {
    if (static_cast<double>(line.size()) > max_line_length) {
      if (room())
        csv.problems.push_back({line_no, name + ":" + std::to_string(line_no) + ": " + std::to_string(line.size()) +
                                             " characters, " + over_limit("max_line_length", max_line_length)});
      return true;
    }
    if (text::trim(line).empty()) return true;

    // Leading comment (metadata) lines, then the header.
    if (csv.header_line == 0) {
      if (line.starts_with('#')) {
        line.remove_prefix(1);
        if (line.starts_with(' ')) line.remove_prefix(1);
        csv.comments.emplace_back(line);
        return true;
      }
      for (auto cell : text::split(line, ',')) csv.header.emplace_back(cell);
      csv.header_line = line_no;
      return true;
    }

    const auto cells = text::split(line, ',');
    if (cells.size() != csv.header.size()) {
      if (room())
        csv.problems.push_back({line_no, name + ":" + std::to_string(line_no) + ": expected " +
                                             std::to_string(csv.header.size()) + " cells, got " +
                                             std::to_string(cells.size())});
      return true;
    }
    std::vector<double> row;
    for (size_t c = 0; c < cells.size(); ++c) {
      const auto v = parse_cell(cells[c]);
      if (v && std::isfinite(*v)) {
        row.push_back(*v);
        continue;
      }
      if (!room()) continue;
      const std::string where =
          name + ":" + std::to_string(line_no) + ":" + std::to_string(c + 1) + ": " + text::echo(csv.header[c]) + ": ";
      if (!v)
        csv.problems.push_back({line_no, where + "not a number, got \"" + text::echo(cells[c]) + "\""});
      else
        csv.problems.push_back({line_no, where + "must be finite, got " + text::echo(cells[c])});
    }
    if (row.size() != cells.size()) return true;
    csv.rows.push_back(std::move(row));
    csv.row_lines.push_back(line_no);
    return true;
  });
  if (csv.header_line == 0) csv.problems.push_back({0, name + ": no header line"});
  return csv;
}

}  // namespace recoil::config
