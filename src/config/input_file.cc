#include "config/input_file.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "common/error.h"
#include "common/text.h"

namespace recoil::config {
namespace {

std::vector<std::string_view> split(std::string_view line, char sep) {
  std::vector<std::string_view> cells;
  for (size_t start = 0;;) {
    const size_t end = line.find(sep, start);
    cells.push_back(text::trim(line.substr(start, end - start)));
    if (end == std::string_view::npos) return cells;
    start = end + 1;
  }
}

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
  if (lines_.empty()) return;
  std::string text;
  for (const auto& line : lines_) text += (text.empty() ? "" : "\n") + line;
  throw InputError(text);
}

std::optional<std::string> read_text_file(const std::string& path, std::string* why) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) {
    if (why) *why = std::strerror(errno);
    return std::nullopt;
  }
  std::string text;
  char buf[65536];
  size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f.get())) > 0) text.append(buf, n);
  if (std::ferror(f.get())) {
    if (why) *why = std::strerror(errno);
    return std::nullopt;
  }
  return text;
}

void add_in_line_order(std::vector<Problem> problems, ErrorList& errors) {
  std::stable_sort(problems.begin(), problems.end(),
                   [](const Problem& a, const Problem& b) { return a.line < b.line; });
  for (auto& p : problems) errors.add(std::move(p.text));
}

NumericCsv parse_numeric_csv(std::string_view text, const std::string& name) {
  NumericCsv csv;
  int line_no = 0;
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (line.ends_with('\r')) line.remove_suffix(1);
    if (text::trim(line).empty()) continue;

    // Leading comment (metadata) lines, then the header.
    if (csv.header_line == 0) {
      if (line.starts_with('#')) {
        line.remove_prefix(1);
        if (line.starts_with(' ')) line.remove_prefix(1);
        csv.comments.emplace_back(line);
        continue;
      }
      for (auto cell : split(line, ',')) csv.header.emplace_back(cell);
      csv.header_line = line_no;
      continue;
    }

    const auto cells = split(line, ',');
    if (cells.size() != csv.header.size()) {
      csv.problems.push_back({line_no, name + ":" + std::to_string(line_no) + ": expected " +
                                           std::to_string(csv.header.size()) + " cells, got " +
                                           std::to_string(cells.size())});
      continue;
    }
    std::vector<double> row;
    for (size_t c = 0; c < cells.size(); ++c) {
      const std::string where =
          name + ":" + std::to_string(line_no) + ":" + std::to_string(c + 1) + ": " + csv.header[c] + ": ";
      const auto v = parse_cell(cells[c]);
      if (!v)
        csv.problems.push_back({line_no, where + "not a number, got \"" + std::string(cells[c]) + "\""});
      else if (!std::isfinite(*v))
        csv.problems.push_back({line_no, where + "must be finite, got " + std::string(cells[c])});
      else
        row.push_back(*v);
    }
    if (row.size() != cells.size()) continue;
    csv.rows.push_back(std::move(row));
    csv.row_lines.push_back(line_no);
  }
  if (csv.header_line == 0) csv.problems.push_back({0, name + ": no header line"});
  return csv;
}

}  // namespace recoil::config
