// Small text helpers shared by every layer: trimming, "did you mean" suggestions and the
// round-trip number text used in messages and machine-readable files.
#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace recoil::text {

/// `s` without leading and trailing white space.
std::string_view trim(std::string_view s);

/// Calls f(line, line_no) for each line of `text`, numbered from 1, without its line end (LF or
/// CRLF), until f returns false.
template <class F>
void for_each_line(std::string_view text, F&& f) {
  int line_no = 0;
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (line.ends_with('\r')) line.remove_suffix(1);
    if (!f(line, line_no)) return;
  }
}

/// The cells of `s` between the separators, each trimmed; always at least one cell.
std::vector<std::string_view> split(std::string_view s, char sep);

/// Edit distance for "did you mean": insert/delete/substitute cost 2, a case-only change
/// or a neighbouring key on a QWERTY keyboard costs 1.
int typo_distance(std::string_view a, std::string_view b);

/// The candidate closest to `word` if it is a plausible typo (distance <= max(2, |word|)).
std::optional<std::string> nearest(std::string_view word, const std::vector<std::string>& candidates);

/// ", did you mean 'x'?" for the nearest candidate, or "" when none is close.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

/// How many characters of an input a message quotes, at most (docs/limits.md, "Echoes").
constexpr size_t kEchoChars = 24;

/// `s` as a message may show it: control characters (C0, DEL, C1), bidirectional overrides and
/// bytes that are not UTF-8 as "\x1b" or "\u202e", so that a message is valid UTF-8 and cannot
/// move a terminal's cursor or colour it. Idempotent: visible(visible(s)) == visible(s).
std::string visible(std::string_view s);

/// At most the first kEchoChars characters of `s`, visible(), and when cut "..." and the
/// length in characters: echo(a 5,000-character line) == "aaa...a... (5000 characters)".
/// Never cuts inside a UTF-8 sequence. Every piece of an input quoted in a message goes
/// through it (a cell, a header, a metadata value, a configuration key or value, an option value).
std::string echo(std::string_view s);

/// How many characters of a file name a message quotes, at most: a name is what the user must
/// find, so it is cut only past any real path (docs/limits.md, "Echoes").
constexpr size_t kPathChars = 256;
/// A file name as a message shows it: visible(), cut like echo() past kPathChars characters.
std::string echo_path(std::string_view s);
/// echo() with another bound: at most the first `chars` characters.
std::string echo_at_most(std::string_view s, size_t chars);

/// Shortest decimal text that reads back to the same double ("0.03", "1e-08", "8600").
std::string shortest(double v);

}  // namespace recoil::text
