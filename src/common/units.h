// Units at the edges of the program (docs/architecture.md, "Units"): SI inside, always.
//  - input: strings such as "30 mm", "8.6 kN", "0.375 ms", "240 g" in a configuration;
//  - display: the one table from which axis labels, table headers and CSV headers are made.
#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace recoil::units {

/// Physical dimension of a quantity (what a unit may convert).
enum class Dim {
  None,            // dimensionless (-)
  Length,          // m
  Mass,            // kg
  Time,            // s
  Angle,           // rad
  Force,           // N
  Torque,          // N m
  Stiffness,       // N/m
  Damping,         // N s/m
  RotStiffness,    // N m/rad
  RotDamping,      // N m s/rad
  Inertia,         // kg m^2
  Velocity,        // m/s
  AngVelocity,     // rad/s
  Acceleration,    // m/s^2
  Energy,          // J
  Impulse,         // N s
  Power,           // W
  Pressure,        // Pa
  Frequency,       // Hz
  Area,            // m^2
  Volume,          // m^3
  SpecificEnergy,  // J/kg
  SpecificVolume,  // m^3/kg
  Density,         // kg/m^3
};

/// SI unit symbol of a dimension, e.g. "N/m".
std::string_view si_symbol(Dim d);

/// The unit symbols an input string of dimension `d` may carry, SI first (for the schema
/// and the configuration reference).
std::vector<std::string_view> input_units(Dim d);

/// A parsed input quantity.
struct Parsed {
  double si;  ///< value in SI
  Dim dim;    ///< dimension of the unit that was given
};

/// Parses "<number> <unit>" (e.g. "30 mm", "8.6 kN", "1.1e-4 s", "5 deg").
/// Returns std::nullopt with `why` set when the number or the unit is not understood.
std::optional<Parsed> parse_quantity(std::string_view text, std::string* why);

/// Converts an input string to SI for a key of dimension `want`.
/// On failure returns std::nullopt and sets `why` (unknown unit, wrong dimension, bad number).
std::optional<double> to_si(std::string_view text, Dim want, std::string* why);

/// SI factor of the unit `symbol` of dimension `want` ("ms" as Time: 1e-3; "g" as
/// Acceleration: 9.80665, as Mass: 1e-3), or nullopt with `why` ("unknown unit 'x'", "unit 'N'
/// is not a unit of m").
std::optional<double> unit_to_si(std::string_view symbol, Dim want, std::string* why);

/// One row of the display table: display value = SI value * scale.
struct Display {
  Dim dim;
  std::string_view symbol;  ///< display unit, e.g. "mm"
  double scale;             ///< multiply SI by this to get the display value
};

/// The display unit of a dimension (mm, deg, ms, N, N m, ...). One table for plots,
/// report tables and CSV headers.
const Display& display(Dim d);

/// SI value -> display value.
inline double to_display(double si, Dim d) { return si * display(d).scale; }

/// "phi (deg)"-style label for a quantity name in display units.
std::string label(std::string_view name, Dim d);

}  // namespace recoil::units
