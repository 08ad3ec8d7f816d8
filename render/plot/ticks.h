// Axis ticks at 1-2-5 steps and their labels, robust to awkward ranges (empty, a single
// point, zero width, 1e-9 spans, huge values, NaNs).
#pragma once
#include <limits>
#include <string>
#include <vector>

namespace recoil::plot {

/// Running min/max of the finite values added; NaN and infinities are ignored.
struct Extent {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (v - v != 0.0) return;  // NaN or infinite
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  bool empty() const { return lo > hi; }
};

/// Ticks of one axis; all values in display units.
struct Ticks {
  double lo = 0.0, hi = 1.0;        ///< axis range
  double step = 0.2;                ///< distance between ticks
  std::vector<double> values;       ///< tick positions, inside [lo, hi]
  std::vector<std::string> labels;  ///< one per value, see format_tick
};

/// Ticks for the range [lo, hi] with about `target` intervals. With `expand`, the range
/// grows to the outer ticks; otherwise it is kept and the ticks fall inside it.
/// A zero-width range (or one too narrow for its magnitude) is widened by 10 % of its value
/// (to [-1, 1] at zero); non-finite ends are ignored ([0, 1] when both are).
Ticks make_ticks(double lo, double hi, int target = 5, bool expand = true);

/// Label of a tick at `step` spacing: just enough digits for the step, never "-0" or float
/// noise; scientific ("1.5e-9") for magnitudes below 1e-3 or from 1e6.
std::string format_tick(double value, double step);

/// `value` with `decimals` digits after the point, never "-0" ("-0.00" becomes "0.00").
std::string format_fixed(double value, int decimals);

}  // namespace recoil::plot
