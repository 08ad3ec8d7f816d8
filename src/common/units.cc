#include "common/units.h"
#include "common/text.h"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <numbers>

namespace recoil::units {
namespace {

struct InputUnit {
  std::string_view symbol;
  Dim dim;
  double to_si;
};

constexpr double kDeg = std::numbers::pi / 180.0;

// Every unit an input string may carry. The first entry of a dimension is its SI unit.
constexpr std::array kInputUnits{
    InputUnit{"-", Dim::None, 1.0},
    InputUnit{"%", Dim::None, 0.01},
    InputUnit{"m", Dim::Length, 1.0},
    InputUnit{"mm", Dim::Length, 1e-3},
    InputUnit{"cm", Dim::Length, 1e-2},
    InputUnit{"um", Dim::Length, 1e-6},
    InputUnit{"in", Dim::Length, 0.0254},
    InputUnit{"kg", Dim::Mass, 1.0},
    InputUnit{"g", Dim::Mass, 1e-3},
    InputUnit{"s", Dim::Time, 1.0},
    InputUnit{"ms", Dim::Time, 1e-3},
    InputUnit{"us", Dim::Time, 1e-6},
    InputUnit{"rad", Dim::Angle, 1.0},
    InputUnit{"deg", Dim::Angle, kDeg},
    InputUnit{"mrad", Dim::Angle, 1e-3},
    InputUnit{"N", Dim::Force, 1.0},
    InputUnit{"kN", Dim::Force, 1e3},
    InputUnit{"N m", Dim::Torque, 1.0},
    InputUnit{"Nm", Dim::Torque, 1.0},
    InputUnit{"N mm", Dim::Torque, 1e-3},
    InputUnit{"N/m", Dim::Stiffness, 1.0},
    InputUnit{"N/mm", Dim::Stiffness, 1e3},
    InputUnit{"kN/m", Dim::Stiffness, 1e3},
    InputUnit{"MN/m", Dim::Stiffness, 1e6},
    InputUnit{"N s/m", Dim::Damping, 1.0},
    InputUnit{"Ns/m", Dim::Damping, 1.0},
    InputUnit{"N m/rad", Dim::RotStiffness, 1.0},
    InputUnit{"Nm/rad", Dim::RotStiffness, 1.0},
    InputUnit{"N m/deg", Dim::RotStiffness, 1.0 / kDeg},
    InputUnit{"N m s/rad", Dim::RotDamping, 1.0},
    InputUnit{"Nms/rad", Dim::RotDamping, 1.0},
    InputUnit{"kg m^2", Dim::Inertia, 1.0},
    InputUnit{"kg m2", Dim::Inertia, 1.0},
    InputUnit{"g cm^2", Dim::Inertia, 1e-7},
    InputUnit{"m/s", Dim::Velocity, 1.0},
    InputUnit{"mm/s", Dim::Velocity, 1e-3},
    InputUnit{"rad/s", Dim::AngVelocity, 1.0},
    InputUnit{"deg/s", Dim::AngVelocity, kDeg},
    InputUnit{"m/s^2", Dim::Acceleration, 1.0},
    InputUnit{"m/s2", Dim::Acceleration, 1.0},
    InputUnit{"g", Dim::Acceleration, 9.80665},  // standard gravity (accelerometer data)
    InputUnit{"J", Dim::Energy, 1.0},
    InputUnit{"N s", Dim::Impulse, 1.0},
    InputUnit{"Ns", Dim::Impulse, 1.0},
    InputUnit{"W", Dim::Power, 1.0},
    InputUnit{"Pa", Dim::Pressure, 1.0},
    InputUnit{"kPa", Dim::Pressure, 1e3},
    InputUnit{"MPa", Dim::Pressure, 1e6},
    InputUnit{"bar", Dim::Pressure, 1e5},
    InputUnit{"Hz", Dim::Frequency, 1.0},
    InputUnit{"kHz", Dim::Frequency, 1e3},
    InputUnit{"m^2", Dim::Area, 1.0},
    InputUnit{"mm^2", Dim::Area, 1e-6},
    InputUnit{"cm^2", Dim::Area, 1e-4},
    InputUnit{"m^3", Dim::Volume, 1.0},
    InputUnit{"cm^3", Dim::Volume, 1e-6},
    InputUnit{"mm^3", Dim::Volume, 1e-9},
    InputUnit{"J/kg", Dim::SpecificEnergy, 1.0},
    InputUnit{"kJ/kg", Dim::SpecificEnergy, 1e3},
    InputUnit{"MJ/kg", Dim::SpecificEnergy, 1e6},
    InputUnit{"m^3/kg", Dim::SpecificVolume, 1.0},
    InputUnit{"cm^3/g", Dim::SpecificVolume, 1e-3},
    InputUnit{"kg/m^3", Dim::Density, 1.0},
    InputUnit{"g/cm^3", Dim::Density, 1e3},
};

// Display units: what a reader of a recoil report expects to see.
constexpr std::array kDisplay{
    Display{Dim::None, "-", 1.0},
    Display{Dim::Length, "mm", 1e3},
    Display{Dim::Mass, "g", 1e3},
    Display{Dim::Time, "ms", 1e3},
    Display{Dim::Angle, "deg", 1.0 / kDeg},
    Display{Dim::Force, "N", 1.0},
    Display{Dim::Torque, "N m", 1.0},
    Display{Dim::Stiffness, "N/m", 1.0},
    Display{Dim::Damping, "N s/m", 1.0},
    Display{Dim::RotStiffness, "N m/rad", 1.0},
    Display{Dim::RotDamping, "N m s/rad", 1.0},
    Display{Dim::Inertia, "kg m²", 1.0},
    Display{Dim::Velocity, "m/s", 1.0},
    Display{Dim::AngVelocity, "deg/s", 1.0 / kDeg},
    Display{Dim::Acceleration, "m/s²", 1.0},
    Display{Dim::Energy, "J", 1.0},
    Display{Dim::Impulse, "N s", 1.0},
    Display{Dim::Power, "W", 1.0},
    Display{Dim::Pressure, "MPa", 1e-6},
    Display{Dim::Frequency, "Hz", 1.0},
    Display{Dim::Area, "mm²", 1e6},
    Display{Dim::Volume, "cm³", 1e6},
    Display{Dim::SpecificEnergy, "MJ/kg", 1e-6},
    Display{Dim::SpecificVolume, "cm³/g", 1e3},
    Display{Dim::Density, "g/cm³", 1e-3},
};

// True if `text` is a number with no unit after it.
bool is_bare_number(std::string_view text) {
  text = text::trim(text);
  double value = 0.0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && ptr == text.data() + text.size();
}

}  // namespace

std::string_view si_symbol(Dim d) {
  for (const auto& u : kInputUnits)
    if (u.dim == d) return u.symbol;
  return "?";
}

std::vector<std::string_view> input_units(Dim d) {
  std::vector<std::string_view> out;
  for (const auto& u : kInputUnits)
    if (u.dim == d) out.push_back(u.symbol);
  return out;
}

std::optional<Parsed> parse_quantity(std::string_view text, std::string* why) {
  text = text::trim(text);
  double value = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr == begin) {
    if (why) *why = "expected a number followed by a unit, e.g. \"30 mm\"";
    return std::nullopt;
  }
  if (!std::isfinite(value)) {
    if (why) *why = "the number is not finite";
    return std::nullopt;
  }
  std::string_view unit = text::trim(std::string_view(ptr, static_cast<size_t>(end - ptr)));
  if (unit.empty()) return Parsed{value, Dim::None};
  for (const auto& u : kInputUnits)
    if (u.symbol == unit) return Parsed{value * u.to_si, u.dim};
  if (why) *why = "unknown unit '" + text::echo(unit) + "'";
  return std::nullopt;
}

std::optional<double> to_si(std::string_view text, Dim want, std::string* why) {
  auto p = parse_quantity(text, why);
  if (!p) return std::nullopt;
  // A bare number is SI; a unit (also "-" or "%") must be of the key's dimension.
  if (p->dim == want || is_bare_number(text)) return p->si;
  // A symbol of two dimensions ("g": gram or standard gravity) is read in the wanted one.
  const std::string_view t = text::trim(text);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec == std::errc())
    if (const auto f = unit_to_si(std::string_view(ptr, static_cast<size_t>(t.data() + t.size() - ptr)), want, nullptr))
      return value * *f;
  if (why)
    *why =
        "unit of the wrong dimension: expected " + std::string(si_symbol(want)) + " (or a unit of the same dimension)";
  return std::nullopt;
}

std::optional<double> unit_to_si(std::string_view symbol, Dim want, std::string* why) {
  symbol = text::trim(symbol);
  bool known = false;
  for (const auto& u : kInputUnits) {
    if (u.symbol != symbol) continue;
    if (u.dim == want) return u.to_si;
    known = true;
  }
  if (why)
    *why = known ? "unit '" + text::echo(symbol) + "' is not a unit of " + std::string(si_symbol(want))
                 : "unknown unit '" + text::echo(symbol) + "'";
  return std::nullopt;
}

const Display& display(Dim d) {
  for (const auto& row : kDisplay)
    if (row.dim == d) return row;
  return kDisplay[0];
}

std::string label(std::string_view name, Dim d) {
  std::string out(name);
  out += " (";
  out += display(d).symbol;
  out += ")";
  return out;
}

}  // namespace recoil::units
