// Measurement files (INTERFACE.md, "Measurement files"): read by calibrate and diagnose,
// written by synth.
//
//   # note: free text                      (may repeat)
//   # set: breech.P_max=9 kN               (config override for this experiment; may repeat)
//   # sigma.x_r: 2e-5                      (noise of a channel, SI or with a unit)
//   t,phi,x_r,s                            (t and any subset of the channels, any order)
//   0,-0.00177,0,0
//   ...                                    (strictly increasing t, on the simulation's clock)
//
// Every problem is an InputError naming the file, line and column, one line per problem:
//   "data.csv:17:3: x_r: not a number, got \"abc\"",
//   "data.csv:2: unknown metadata key 'sgma.x_r', did you mean 'sigma.x_r'?".
#pragma once
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "common/units.h"

namespace recoil::config {

/// A measured channel: its name (as in the header) and its dimension.
struct Channel {
  std::string_view name;
  units::Dim dim;
};

/// Every channel a measurement file may hold, in the canonical column order
/// (phi, x_r, y_r, s, x_s, F_h, F_v, M_h).
const std::vector<Channel>& measurement_channels();

/// The channel called `name`, or nullptr.
const Channel* find_channel(std::string_view name);

struct Measurement {
  std::string name;                         ///< the file as given (used in messages and outputs)
  std::vector<std::string> notes;           ///< "# note:" texts
  std::vector<std::string> sets;            ///< "# set:" overrides, "section.key=value", in order
  std::vector<int> set_lines;               ///< 1-based line of each set
  std::map<std::string, double> sigma;      ///< "# sigma.<channel>:" values (SI), by channel
  std::vector<std::string> channels;        ///< measured channels in file order (t excluded)
  std::vector<double> t;                    ///< sample times (s), strictly increasing
  std::vector<std::vector<double>> values;  ///< values[c][i]: channel c at t[i] (SI)
  std::vector<int> lines;                   ///< 1-based line of each sample

  /// Index of `channel` in channels, or -1.
  int column(std::string_view channel) const;
};

/// Parses the text of a measurement file named `name`. Throws InputError listing every problem.
Measurement parse_measurement(std::string_view text, const std::string& name);

/// Reads and parses the file at `path`. Throws InputError ("cannot read measurement file
/// 'x.csv': No such file or directory", or the problems of parse_measurement).
Measurement read_measurement(const std::string& path);

/// The file text of `m`: notes, sets, sigmas, header, rows (shortest round-trip numbers).
/// parse_measurement(measurement_csv(m), ...) gives back m's values exactly.
std::string measurement_csv(const Measurement& m);

}  // namespace recoil::config
