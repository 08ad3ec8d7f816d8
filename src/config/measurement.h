// Measurement files (docs/interface.md, "Measurement files"; docs/measurement-files.md): read by
// calibrate and diagnose, written by synth.
//
//   # note: free text                      (may repeat)
//   # set: breech.P_max=9 kN               (config override for this experiment; may repeat)
//   # sigma.x_r: 2e-5                      (noise of a channel, SI or with a unit)
//   # marker.m1: slide 0.05 0.012          (a point on the receiver or the slide: u v, m or with units)
//   # acc.a1: receiver 0.02 -0.03          (a body-fixed accelerometer at a point)
//   # rate.acc.a1.u: 5 kHz                 (a channel's own sampling, held between its samples)
//   # lowpass.acc.a1.u: 2 kHz, order 2     (first order, or Butterworth of the order given)
//   # delay.marker.m1.x: 20 us             (the sensor's output lags the motion)
//   # separator: ;                         (',', ';' or tab; detected from the header if not given)
//   # decimal: ,                           ('.' or ','; with ';' or tab separators detected from the
//                                           cells if not given; a file showing both is an error)
//   t,phi [deg],x_r [mm],s                 (t or time, any subset of the channels, any order,
//   0,-0.1,0,0                              units in brackets converted to SI)
//   ...                                    (strictly increasing t, on the simulation's clock)
//
// A cell left empty is a missing sample of that channel only (a sensor sampled at a lower rate
// than the file's rows leaves its cells empty between its samples): kMissing in values, never 0;
// by_time_axis() gives each such channel its own time axis. The t cell is never empty.
// A UTF-8 byte-order mark and CRLF line ends are accepted. Every problem is an InputError naming
// the file, line and column; a column that is bad in many rows is one line ("data.csv:3:2: x_r:
// not a number in 2999 of 3000 rows, first \"abc\""), an unsorted time axis is one line, and at
// most kMaxProblems lines are listed per file, followed by a count of the rest. A bad cell is
// quoted to its first few characters only.
#pragma once
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/units.h"
#include "model/channels.h"

namespace recoil::config {

/// Problem lines listed per file before "... and N more problems".
inline constexpr size_t kMaxProblems = 5;

/// A channel's value in a row where its cell was empty (no sample of that channel at that t).
inline constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

/// How a channel's sensor records it (applied in the observation, analysis/observe).
struct SensorSpec {
  double rate = 0.0;     ///< own sampling rate (Hz), held between its samples; 0: every row is a sample
  double lowpass = 0.0;  ///< cutoff (Hz) of a low-pass filter; 0: none
  int order = 1;         ///< 1: first order; n > 1: Butterworth of order n
  double delay = 0.0;    ///< pure delay (s): the output at t shows the motion at t - delay
  bool operator==(const SensorSpec&) const = default;
};

struct Measurement {
  std::string name;                                          ///< the file as given (used in messages and outputs)
  std::vector<std::string> notes;                            ///< "# note:" texts
  std::vector<std::string> sets;                             ///< "# set:" overrides, "section.key=value", in order
  std::vector<int> set_lines;                                ///< 1-based line of each set
  std::map<std::string, double> sigma;                       ///< "# sigma.<channel>:" values (SI), by channel
  std::map<std::string, model::SensorPoint> markers;         ///< "# marker.<name>:" points, by name
  std::map<std::string, model::SensorPoint> accelerometers;  ///< "# acc.<name>:" points, by name
  std::map<std::string, SensorSpec> sensors;                 ///< "# rate|lowpass|delay.<channel>:", by channel
  std::vector<std::string> channels;                         ///< measured channels in file order (t excluded)
  std::vector<double> t;                                     ///< sample times (s), strictly increasing
  std::vector<std::vector<double>> values;                   ///< values[c][i]: channel c at t[i] (SI), or kMissing
  std::vector<int> lines;                                    ///< 1-based line of each sample

  /// Index of `channel` in channels, or -1.
  int column(std::string_view channel) const;
  /// The declared point of a marker or accelerometer channel (a default point otherwise).
  model::SensorPoint point(std::string_view channel) const;
  /// The sensor of `channel` (defaults when nothing was declared).
  SensorSpec sensor(std::string_view channel) const;
  /// Whether every channel has a value in every row (no kMissing).
  bool complete() const;
  /// The file as complete measurements, one per time axis: the channels sampled in the same rows
  /// go together, with those rows' t (a file without empty cells gives itself). Declarations,
  /// notes and sets go with every part; when there is more than one, each is named
  /// "<file> [<its first channel>...]".
  std::vector<Measurement> by_time_axis() const;
};

/// A point declaration "receiver|slide u v" (or comma-separated; u, v SI or with a unit), or
/// nullopt with `why` set.
std::optional<model::SensorPoint> parse_sensor_point(std::string_view text, std::string* why);

/// Parses the text of a measurement file named `name`. Throws InputError listing its problems.
Measurement parse_measurement(std::string_view text, const std::string& name);

/// Reads and parses the file at `path`. Throws InputError ("cannot read measurement file
/// 'x.csv': No such file or directory", or the problems of parse_measurement).
Measurement read_measurement(const std::string& path);

/// The file text of `m`: notes, sets, sigmas, declarations, header, rows (shortest round-trip
/// numbers, SI, comma-separated; a missing value is an empty cell).
/// parse_measurement(measurement_csv(m), ...) gives back m's values exactly.
std::string measurement_csv(const Measurement& m);

}  // namespace recoil::config
