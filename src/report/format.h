// Display formatting of report numbers: one function, so the HTML, the PDF and the tests
// that compare them with summary.json round the same way.
#pragma once
#include <cctype>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/units.h"

namespace recoil::report {

/// A number with `sig` significant digits, no exponent for ordinary magnitudes ("5.861",
/// "0.03516", "649.5", "2.5e-09").
std::string format_number(double v, int sig = 4);

/// An SI value in the display unit of `d`, without the unit ("5.861" for 0.1023 rad).
std::string format_display(double si, units::Dim d, int sig = 4);

/// The display unit's symbol of `d` ("mm", "deg", "N m").
inline std::string unit_of(units::Dim d) { return std::string(units::display(d).symbol); }

/// As format_display, "-" when absent.
std::string format_display(std::optional<double> si, units::Dim d, int sig = 4);

/// Where the numbers are in a table cell's text, as (begin, length): "-1.032e+04", "0.03",
/// "27.3". Both writers keep each one on one line (a number never breaks inside a cell).
inline std::vector<std::pair<size_t, size_t>> number_runs(std::string_view s) {
  auto digit = [&](size_t i) { return i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])); };
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t i = 0; i < s.size();) {
    size_t j = i;
    if ((s[j] == '-' || s[j] == '+') && (digit(j + 1) || (j + 2 < s.size() && s[j + 1] == '.' && digit(j + 2)))) ++j;
    if (!digit(j) && !(s[j] == '.' && digit(j + 1))) {
      ++i;
      continue;
    }
    while (digit(j)) ++j;
    if (j < s.size() && s[j] == '.' && digit(j + 1))
      for (++j; digit(j);) ++j;
    if (j < s.size() && (s[j] == 'e' || s[j] == 'E')) {
      size_t k = j + 1;
      if (k < s.size() && (s[k] == '+' || s[k] == '-')) ++k;
      if (digit(k)) {
        for (j = k; digit(j);) ++j;
      }
    }
    out.emplace_back(i, j - i);
    i = j;
  }
  return out;
}

}  // namespace recoil::report
