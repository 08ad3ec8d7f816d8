#include "render/plot/ticks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace recoil::plot {
namespace {

// 10^e, exact for the integer exponents that occur; dividing by 10^-e instead of multiplying
// by an inexact 10^e keeps 3 * 0.1 at 0.3.
double scaled(double mantissa, int e) { return e >= 0 ? mantissa * std::pow(10.0, e) : mantissa / std::pow(10.0, -e); }

// Decimal exponent of the step and its leading digit (1, 2 or 5).
struct Step {
  int digit;
  int exponent;
  double value() const { return scaled(digit, exponent); }
};

Step nice_step(double span, int target) {
  const double raw = span / std::max(target, 1);
  int e = static_cast<int>(std::floor(std::log10(raw)));
  const double f = raw / std::pow(10.0, e);
  int digit = f < 1.5 ? 1 : f < 3.0 ? 2 : f < 7.0 ? 5 : 10;
  if (digit == 10) {
    digit = 1;
    ++e;
  }
  return {digit, e};
}

bool is_negative_zero_text(const std::string& s) {
  return s.size() > 1 && s[0] == '-' && s.find_first_not_of("0.", 1) == std::string::npos;
}

}  // namespace

std::string format_fixed(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 20), value);
  std::string s(buf);
  if (is_negative_zero_text(s)) s.erase(0, 1);
  return s;
}

std::string format_tick(double value, double step) {
  if (!std::isfinite(value)) return "";
  step = std::abs(step);
  const int step_exp = step > 0 ? static_cast<int>(std::floor(std::log10(step) + 1e-9)) : 0;
  // A tick within a millionth of a step of zero is zero (float residue of i * step).
  if (step > 0 && std::abs(value) < step * 1e-6) value = 0.0;
  const double mag = std::max(std::abs(value), step);
  const bool scientific = mag >= 1e6 || mag < 1e-3;
  if (value == 0.0 && scientific) return "0";
  if (!scientific) return format_fixed(value, std::max(0, -step_exp));

  // Scientific: mantissa digits down to the step, trailing zeros and exponent padding cut.
  const int value_exp = static_cast<int>(std::floor(std::log10(std::abs(value))));
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*e", std::clamp(value_exp - step_exp, 0, 15), value);
  std::string s(buf);
  const auto e_pos = s.find('e');
  std::string mantissa = s.substr(0, e_pos);
  if (mantissa.find('.') != std::string::npos) {
    mantissa.erase(mantissa.find_last_not_of('0') + 1);
    if (mantissa.back() == '.') mantissa.pop_back();
  }
  const int exponent = std::stoi(s.substr(e_pos + 1));
  return mantissa + "e" + std::to_string(exponent);
}

Ticks make_ticks(double lo, double hi, int target, bool expand) {
  // Ends: ignore non-finite ones; order them.
  if (!std::isfinite(lo) && !std::isfinite(hi)) lo = 0.0, hi = 1.0;
  if (!std::isfinite(lo)) lo = hi;
  if (!std::isfinite(hi)) hi = lo;
  if (lo > hi) std::swap(lo, hi);

  // Widen a range too narrow to label at its magnitude (a single point, a constant signal).
  const double mid = 0.5 * (lo + hi);
  if (hi - lo <= std::abs(mid) * 1e-12) {
    const double half = mid == 0.0 ? 1.0 : 0.1 * std::abs(mid);
    lo = mid - half;
    hi = mid + half;
  }

  const Step step = nice_step(hi - lo, target);
  const double h = step.value();
  const double eps = 1e-9;
  double i_lo = expand ? std::floor(lo / h + eps) : std::ceil(lo / h - eps);
  double i_hi = expand ? std::ceil(hi / h - eps) : std::floor(hi / h + eps);

  Ticks t;
  t.step = h;
  t.lo = expand ? scaled(i_lo * step.digit, step.exponent) : lo;
  t.hi = expand ? scaled(i_hi * step.digit, step.exponent) : hi;
  for (double i = i_lo; i <= i_hi; i += 1.0) {
    t.values.push_back(scaled(i * step.digit, step.exponent));
    t.labels.push_back(format_tick(t.values.back(), h));
  }
  return t;
}

}  // namespace recoil::plot
