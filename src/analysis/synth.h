// `recoil synth`: a measurement file from a TRUTH model and a sensor model (docs/diagnosis.md, "How it must
// be checked"). The truth is the nominal model of the experiment's configuration with
//  - its own effect forms (analysis/synth_truth.h, never the library's),
//  - the hand and contact coefficients perturbed (seeded), and a tighter tolerance (rtol = atol);
// the sensor samples it like a high-speed camera:
//  - at `rate` over [0, duration] on the simulation's clock, read `time_offset` late
//    (the file's sample at t holds the sensor at t + time_offset: the sign of analysis::observe's
//    offset, so a fitted offset recovers it),
//  - through an optional first-order lag (time constant `lag`), every channel read by the
//    truth's own instruments (analysis/truth_sensors.h: the equations of motion at each read
//    time, filters as continuous systems), written apart from the sensor chain that calibrate and
//    diagnose read the model with, so that a record does not share the fit's sensor code,
//  - plus white Gaussian noise (seeded), sigma per channel.
// The output is blind: its metadata are the experiment's "# set:" lines, the "# sigma.<ch>:"
// actually used and a neutral "# note: synthetic, seed N" - never an effect.
//
// Determinism: one std::mt19937_64 seeded with `seed` (no global random state), uniform and
// normal variates drawn from its raw output by fixed formulas (Box-Muller), in a fixed order
// (perturbations first, then noise channel by channel; with noise_seed the noise comes from
// a second generator seeded with it): the same spec gives the same file.
//
// Pure: no files (the command writes the file).
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/synth_truth.h"
#include "common/limits.h"
#include "config/measurement.h"
#include "model/params.h"
#include "sim/simulator.h"

namespace recoil::analysis {

struct SensorModel {
  double rate = 20000.0;  ///< sampling rate (Hz)
  double duration = 0.5;  ///< samples at t = i / rate, i = 0 .. round(duration * rate) (s)
  std::vector<std::string> channels{"phi", "x_r", "y_r", "s"};  ///< measurement channels
  /// Noise of channels not in `sigma`: this fraction of the channel's range (max - min of the
  /// noiseless signal); unset: default_sigma(channel).
  std::optional<double> relative;
  std::map<std::string, double> sigma;  ///< absolute noise per channel (SI); 0 = noiseless
  double lag = 0.0;                     ///< first-order sensor lag time constant (s); 0 = none
  /// One channel's own sensor chain on top (a faulty sensor): a pure delay, and a low-pass of
  /// its order (Butterworth for order > 1, so that an order-2 truth differs from the
  /// diagnosis' first-order candidate). Not written to the file (blind).
  std::map<std::string, config::SensorSpec> channel_sensors;
  /// One channel's declared sensor: applied to the truth like channel_sensors, and written to
  /// the file ("# delay|lowpass|rate.<channel>:"), as a rig declares its instruments. A channel
  /// has one or the other.
  std::map<std::string, config::SensorSpec> declared;
  double time_offset = 0.0;                                  ///< trigger offset (s), see above
  std::map<std::string, model::SensorPoint> markers;         ///< points of marker.<name>.x|y channels
  std::map<std::string, model::SensorPoint> accelerometers;  ///< points of acc.<name>.u|v channels
};

/// Default noise of a channel (SI): the channel table's (model/channels.h): a high-speed camera
/// with marker tracking, a load cell and an accelerometer: phi 2e-4 rad, x_r, y_r and markers
/// 1e-5 m, s and x_s 2e-5 m, F_h and F_v 1 N, M_h 0.02 N m, accelerometers 10 m/s^2.
double default_sigma(std::string_view channel);

/// The hand and contact coefficients that --perturb varies, in the order the draws are made.
const std::vector<std::string>& perturbed_keys();

/// The value of one of perturbed_keys() (a bare name, "k_c1") in `p`; nullopt for another name.
std::optional<double> param_value(const model::Params& p, std::string_view key);

struct SynthSpec {
  model::Params params;               ///< the experiment's nominal parameters (config with its sets)
  std::vector<std::string> sets;      ///< the experiment's config overrides, written as "# set:"
  std::vector<TruthSetting> effects;  ///< truth effects switched on
  SensorModel sensor;
  double perturb = 0.0;    ///< each perturbed key is scaled by 1 + perturb * U(-1, 1)
  std::uint64_t seed = 1;  ///< the random seed of the perturbations (and of the noise, unless noise_seed)
  /// Seed of the noise alone: two experiments of one truth (same seed, same perturbed
  /// coefficients) with independent noise. Unset: the noise continues the seed's stream.
  std::optional<std::uint64_t> noise_seed;
  double rtol = 1e-11;             ///< truth tolerance (rtol = atol)
  std::string name = "synth.csv";  ///< Measurement::name
  RunLimits limits;  ///< the experiment's [limits.run]: the file's samples are checked against max_samples
};

struct SynthOutput {
  config::Measurement measurement;        ///< the file's content (blind)
  config::Measurement noiseless;          ///< the same samples without noise (tests, truth figures)
  model::Params truth;                    ///< the truth's parameters (perturbed, with rtol)
  std::map<std::string, double> factors;  ///< perturbation factor per key
  std::vector<sim::Event> events;         ///< the truth run's events
};

/// Runs the truth and the sensor. Throws InputError (unknown effect or channel, bad sensor
/// settings) or SimulationError (the truth run failed).
SynthOutput synthesize(const SynthSpec& spec);

/// Parses a --noise value into `s`: "0.01" (relative to each channel's range), "x_r=2e-5,phi=1e-4"
/// (absolute, SI or with a unit: "x_r=20 um"), both mixed ("0.005,s=1e-5"), or "0" (noiseless).
/// Throws InputError naming the bad part.
void parse_noise(std::string_view text, SensorModel& s);

/// Parses a --sensor or --declare value "CHANNEL:delay=S,lowpass=HZ,order=N,rate=HZ" (any of them;
/// values SI or with a unit) into `into` (SensorModel::channel_sensors or declared). Throws
/// InputError naming the option and the bad part.
void parse_channel_sensor(std::string_view option, std::string_view text,
                          std::map<std::string, config::SensorSpec>& into);

/// Parses a --marker / --acc value "NAME=receiver|slide,u,v" (u, v SI or with a unit) into
/// `points`. Throws InputError naming the bad part.
void parse_point(std::string_view option, std::string_view text, std::map<std::string, model::SensorPoint>& points);

/// Parses a --effect value "NAME:param=value,..." (values SI or with a unit of the parameter's
/// dimension, e.g. "rail_friction:F_f=6 N"). Throws InputError.
TruthSetting parse_effect(std::string_view text);

}  // namespace recoil::analysis
