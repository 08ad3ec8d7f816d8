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

/// Edit distance for "did you mean": insert/delete/substitute cost 2, a case-only change
/// or a neighbouring key on a QWERTY keyboard costs 1.
int typo_distance(std::string_view a, std::string_view b);

/// The candidate closest to `word` if it is a plausible typo (distance <= max(2, |word|)).
std::optional<std::string> nearest(std::string_view word, const std::vector<std::string>& candidates);

/// ", did you mean 'x'?" for the nearest candidate, or "" when none is close.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

/// At most `n` characters of `s` for an error message, "..." and its length when cut:
/// clip("root:$y$j9T$abc", 8) == "root:$y$... (15 characters)". Never echoes a whole input.
std::string clip(std::string_view s, size_t n);

/// Shortest decimal text that reads back to the same double ("0.03", "1e-08", "8600").
std::string shortest(double v);

}  // namespace recoil::text
