#include "report/format.h"

#include <cmath>
#include <cstdio>

namespace recoil::report {

std::string format_number(double v, int sig) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", sig, v);
  std::string s = buf;
  if (s == "-0") s = "0";
  return s;
}

std::string format_display(double si, units::Dim d, int sig) { return format_number(units::to_display(si, d), sig); }

std::string format_display(std::optional<double> si, units::Dim d, int sig) {
  return si ? format_display(*si, d, sig) : "-";
}

}  // namespace recoil::report
