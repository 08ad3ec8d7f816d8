// Plumbing shared by every input file: reading text, numeric CSV, and collecting errors so
// that one InputError reports every problem at once, one line each.
#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace recoil::config {

/// Problems found so far, each a full line such as "p64.toml:14: pistol.m_s: must be > 0, got
/// -0.2".
class ErrorList {
 public:
  void add(std::string line) { lines_.push_back(std::move(line)); }
  bool empty() const { return lines_.empty(); }
  const std::vector<std::string>& lines() const { return lines_; }
  /// Throws recoil::InputError with one line per problem; does nothing if there are none.
  void throw_if_any() const;

 private:
  std::vector<std::string> lines_;
};

/// The whole file, or nullopt with `why` set to the system's reason ("No such file or directory").
std::optional<std::string> read_text_file(const std::string& path, std::string* why);

/// A problem in a line-oriented file: the full message and the line it is about (0: the file).
struct Problem {
  int line = 0;
  std::string text;  ///< "breech.csv:4:2: P_s: not a number, got \"x\""
};

/// Adds `problems` to `errors` in line order (stable, so equal lines keep their order).
void add_in_line_order(std::vector<Problem> problems, ErrorList& errors);

/// A CSV file of numbers: leading '#' lines, one header line, then rows of numbers.
struct NumericCsv {
  std::vector<std::string> comments;      ///< leading '#' lines, without the '#' and one space
  std::vector<std::string> header;        ///< column names, trimmed
  int header_line = 0;                    ///< 1-based line of the header (0: no header)
  std::vector<std::vector<double>> rows;  ///< each as wide as the header
  std::vector<int> row_lines;             ///< 1-based line of each row
  /// "<name>:<line>:<column>: <column name>: <rule>, got <cell>"; bad rows are left out of rows.
  std::vector<Problem> problems;
};

/// Parses `text` (named `name` in messages); blank lines are skipped.
NumericCsv parse_numeric_csv(std::string_view text, const std::string& name);

}  // namespace recoil::config
