#include "common/text.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstdlib>

namespace recoil::text {
namespace {

char lower(char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); }

bool keyboard_neighbours(char a, char b) {
  static constexpr std::array<std::string_view, 4> kRows{"1234567890", "qwertyuiop", "asdfghjkl", "zxcvbnm"};
  auto locate = [](char ch, int& r, int& col) {
    for (r = 0; r < 4; ++r)
      if (auto p = kRows[r].find(ch); p != std::string_view::npos) {
        col = static_cast<int>(p);
        return true;
      }
    return false;
  };
  int ra = 0, ca = 0, rb = 0, cb = 0;
  if (!locate(lower(a), ra, ca) || !locate(lower(b), rb, cb)) return false;
  if (ra == rb) return std::abs(ca - cb) == 1;
  if (std::abs(ra - rb) != 1) return false;
  // Staggered rows: a key touches the two keys above it at the same and the next column.
  const int lower_col = ra > rb ? ca : cb, upper_col = ra > rb ? cb : ca;
  return upper_col == lower_col || upper_col == lower_col + 1;
}

}  // namespace

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> cells;
  for (size_t start = 0;;) {
    const size_t end = s.find(sep, start);
    cells.push_back(trim(s.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start)));
    if (end == std::string_view::npos) return cells;
    start = end + 1;
  }
}

int typo_distance(std::string_view a, std::string_view b) {
  // Weighted Levenshtein over one rolling row.
  std::vector<int> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = 2 * static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    int diagonal = row[0];
    row[0] = 2 * static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const char x = a[i - 1], y = b[j - 1];
      const int sub = x == y ? 0 : (lower(x) == lower(y) || keyboard_neighbours(x, y)) ? 1 : 2;
      const int next = std::min({row[j] + 2, row[j - 1] + 2, diagonal + sub});
      diagonal = row[j];
      row[j] = next;
    }
  }
  return row[b.size()];
}

std::optional<std::string> nearest(std::string_view word, const std::vector<std::string>& candidates) {
  const int limit = std::max<int>(2, static_cast<int>(word.size()));
  std::optional<std::string> best;
  int best_d = limit + 1;
  for (const auto& c : candidates) {
    // Each insertion or deletion costs 2, so the length difference bounds the distance from
    // below: a 100,000-character word costs nothing against short candidates.
    const long gap = std::labs(static_cast<long>(word.size()) - static_cast<long>(c.size()));
    if (2 * gap >= best_d) continue;
    if (const int d = typo_distance(word, c); d < best_d) best_d = d, best = c;
  }
  return best;
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const auto best = nearest(word, candidates);
  return best ? ", did you mean '" + *best + "'?" : "";
}

std::string shortest(double v) {
  std::array<char, 32> buf{};
  auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return ec == std::errc() ? std::string(buf.data(), end) : std::string("?");
}

std::string clip(std::string_view s, size_t n) {
  if (s.size() <= n) return std::string(s);
  size_t cut = n;  // not inside a UTF-8 sequence
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  return std::string(s.substr(0, cut)) + "... (" + std::to_string(s.size()) + " characters)";
}

}  // namespace recoil::text
