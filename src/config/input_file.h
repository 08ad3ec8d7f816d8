// Plumbing shared by every input file: reading text, numeric CSV, and collecting errors so
// that one InputError reports every problem at once, one line each.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/limits.h"

namespace recoil::config {

/// Problems found so far, each a full line such as "p64.toml:14: pistol.m_s: must be > 0, got
/// -0.2". Keeps the first kMaxLines; the rest are only counted, so that a file with 100,000
/// bad lines gives a screenful and "... and 99,990 more problems".
class ErrorList {
 public:
  static constexpr size_t kMaxLines = 10;

  void add(std::string line) {
    if (lines_.size() < kMaxLines)
      lines_.push_back(std::move(line));
    else
      ++more_;
  }
  /// Counts `n` problems without their text (once full(), building the text is wasted work).
  void count(size_t n = 1) { more_ += n; }
  bool full() const { return lines_.size() >= kMaxLines; }
  bool empty() const { return lines_.empty() && more_ == 0; }
  const std::vector<std::string>& lines() const { return lines_; }
  size_t more() const { return more_; }
  /// Throws recoil::InputError with one line per problem kept, then the count of the others;
  /// does nothing if there are none.
  void throw_if_any() const;

 private:
  std::vector<std::string> lines_;
  size_t more_ = 0;
};

/// The whole file, or nullopt with `why` set: the system's reason ("No such file or
/// directory"), "is a FIFO, not a regular file" (devices, FIFOs, sockets and directories are
/// refused without reading: /dev/zero never ends), or a size over `max_bytes` (then nothing is
/// read past the limit; `limit_name` names the [limits.run] key that raises it).
std::optional<std::string> read_text_file(const std::string& path, std::string* why,
                                          double max_bytes = RunLimits{}.max_input_bytes,
                                          std::string_view limit_name = "max_input_bytes");

/// The lines of an input file as they are needed (a samples.csv of millions of rows): opened
/// as read_text_file opens (devices, FIFOs, sockets, directories refused without blocking or
/// reading), and a line longer than `max_line_length` is an error, so that memory is one line.
class LineReader {
 public:
  /// nullptr with `why` set as read_text_file sets it.
  static std::unique_ptr<LineReader> open(const std::string& path, std::string* why,
                                          double max_line_length = RunLimits{}.max_line_length);
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;
  /// The next line without its end (LF or CRLF); false at the end of the file. Throws
  /// InputError "<path>:<line>: more than N characters, ..." for a line over the limit.
  bool next(std::string& line);
  /// The 1-based number of the line next() returned last.
  int line_no() const { return line_no_; }

 private:
  LineReader(int fd, std::string path, double max_line_length)
      : fd_(fd), path_(std::move(path)), max_line_length_(max_line_length) {}
  int fd_;
  std::string path_;
  double max_line_length_;
  std::string buf_;
  size_t pos_ = 0;
  int line_no_ = 0;
};

/// A problem in a line-oriented file: the full message and the line it is about (0: the file).
struct Problem {
  int line = 0;
  std::string text;  ///< "breech.csv:4:2: P_s: not a number, got \"x\""
};

/// Adds `problems` to `errors` in line order (stable, so equal lines keep their order).
void add_in_line_order(std::vector<Problem> problems, ErrorList& errors);

/// A CSV file of numbers: leading '#' lines, one header line, then rows of numbers. A line
/// longer than `max_line_length` is one problem and is not split; cells are quoted in
/// messages by their first few characters only (a file that is not ours is never echoed).
struct NumericCsv {
  std::vector<std::string> comments;      ///< leading '#' lines, without the '#' and one space
  std::vector<std::string> header;        ///< column names, trimmed
  int header_line = 0;                    ///< 1-based line of the header (0: no header)
  std::vector<std::vector<double>> rows;  ///< each as wide as the header
  std::vector<int> row_lines;             ///< 1-based line of each row
  /// "<name>:<line>:<column>: <column name>: <rule>, got <cell>"; bad rows are left out of rows.
  std::vector<Problem> problems;
  size_t more_problems = 0;  ///< problems past kMaxProblems, counted only (add them with ErrorList::count)
  static constexpr size_t kMaxProblems = 100;
};

/// Parses `text` (named `name` in messages); blank lines are skipped.
NumericCsv parse_numeric_csv(std::string_view text, const std::string& name,
                             double max_line_length = RunLimits{}.max_line_length);

}  // namespace recoil::config
