// Display formatting of report numbers: one function, so the HTML, the PDF and the tests
// that compare them with summary.json round the same way.
#pragma once
#include <optional>
#include <string>

#include "common/units.h"

namespace recoil::report {

/// A number with `sig` significant digits, no exponent for ordinary magnitudes ("5.861",
/// "0.03516", "649.5", "2.5e-09").
std::string format_number(double v, int sig = 4);

/// An SI value in the display unit of `d`, without the unit ("5.861" for 0.1023 rad).
std::string format_display(double si, units::Dim d, int sig = 4);

/// As format_display, "-" when absent.
std::string format_display(std::optional<double> si, units::Dim d, int sig = 4);

}  // namespace recoil::report
