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

namespace {

// One character of `s` at `i`: its bytes and code point, or a single byte that is not UTF-8
// (cp < 0: a stray continuation byte, an overlong or truncated sequence, a surrogate).
struct Char {
  size_t bytes = 1;
  long cp = -1;
};
Char char_at(std::string_view s, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return {1, c};
  size_t n = 0;
  long cp = 0;
  if (c >= 0xC2 && c <= 0xDF)
    n = 2, cp = c & 0x1F;
  else if (c >= 0xE0 && c <= 0xEF)
    n = 3, cp = c & 0x0F;
  else if (c >= 0xF0 && c <= 0xF4)
    n = 4, cp = c & 0x07;
  else
    return {};
  if (i + n > s.size()) return {};
  for (size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return {};
    cp = cp << 6 | (byte(i + k) & 0x3F);
  }
  const bool overlong = (n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000);
  if (overlong || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return {};
  return {n, cp};
}

// Code points a terminal acts on: C0 and C1 controls, DEL, and the bidirectional controls
// that reorder what is shown (U+200E-200F, U+202A-202E, U+2066-2069).
bool acts_on_terminal(long cp) {
  return cp < 0x20 || (cp >= 0x7F && cp <= 0x9F) || cp == 0x200E || cp == 0x200F || (cp >= 0x202A && cp <= 0x202E) ||
         (cp >= 0x2066 && cp <= 0x2069);
}

// Appends the character at `i` in its visible form; returns its size in bytes.
size_t append_visible(std::string& out, std::string_view s, size_t i) {
  static constexpr char kHex[] = "0123456789abcdef";
  const Char ch = char_at(s, i);
  if (ch.cp < 0 || (ch.cp < 0x80 && acts_on_terminal(ch.cp))) {
    const auto b = static_cast<unsigned char>(s[i]);
    out += {'\\', 'x', kHex[b >> 4], kHex[b & 15]};
  } else if (acts_on_terminal(ch.cp)) {
    out += "\\u";
    for (int shift = 12; shift >= 0; shift -= 4) out += kHex[(ch.cp >> shift) & 15];
  } else {
    out.append(s.substr(i, ch.bytes));
  }
  return ch.bytes;
}

}  // namespace

std::string visible(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size();) i += append_visible(out, s, i);
  return out;
}

std::string echo(std::string_view s) { return echo_at_most(s, kEchoChars); }

std::string echo_path(std::string_view s) { return echo_at_most(s, kPathChars); }

std::string echo_at_most(std::string_view s, size_t chars) {
  std::string out;
  size_t i = 0, shown = 0;
  for (; i < s.size() && shown < chars; ++shown) i += append_visible(out, s, i);
  if (i == s.size()) return out;
  size_t total = shown;
  for (; i < s.size(); ++total) i += char_at(s, i).bytes;
  return out + "... (" + std::to_string(total) + " characters)";
}

}  // namespace recoil::text
