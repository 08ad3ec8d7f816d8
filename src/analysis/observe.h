// The measurement chain in the forward path (docs/diagnosis.md, step 1): simulate one experiment and
// sample the model's channels at the data's times, optionally shifted by a time offset.
// Shared by calibrate and diagnose; a channel that needs more than the state at one instant (an
// accelerometer, a filter, a delay) is read by the sensor chain (sensor_chain.h), as synth's are.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "common/limits.h"
#include "config/measurement.h"
#include "model/effects.h"
#include "sim/simulator.h"

namespace recoil::analysis {

/// A measured channel resolved against the channel table (model/channels.h) with its file's
/// declarations: the row's getter, the sensor's point and how the sensor records it.
struct Probe {
  std::string name;
  const model::ChannelRow* row = nullptr;
  model::SensorPoint point;
  config::SensorSpec sensor;
  /// Whether the value needs more than the state at one instant (q'', a filter, a delay, a
  /// sampling rate of its own): such channels are read by the sensor chain (sensor_chain.h).
  bool chained() const;
};

/// The probes of d's channels, in d's order (names the parser accepted).
std::vector<Probe> probes(const config::Measurement& d);
/// A probe of a whole-body channel ("phi", "F_h"; no declaration needed).
Probe probe(std::string_view channel);

/// The kinematics of grid sample j of `r` (q'' from r.accelerations when recorded, else 0).
model::Kinematics kinematics(const sim::Result& r, size_t j);
model::Kinematics kinematics(const sim::State& x);

/// The model's value of a probe's channel (SI) at one instant, before the sensor's filter.
double channel_value(const model::Params& p, const model::Kinematics& k, const Probe& probe);

/// The times at which the model is read for a chained probe's samples at data times t (s): each
/// held at the sensor's own sampling instant (floor(t rate) / rate), then + offset - delay.
std::vector<double> read_times(const std::vector<double>& t, double offset, const config::SensorSpec& s);

struct ObserveOptions {
  /// Output-grid points per data interval. 1 samples the simulator's dense output exactly at
  /// the data's times (uniform data on the simulator's grid t = i dt, no offset). Fitting a
  /// time offset needs > 1: values between grid points are then cubic Hermite interpolants
  /// (positions with their exact rates; rates with central-difference slopes), which are C1
  /// in the offset, so finite differences in the offset are smooth.
  int subdivisions = 1;
  double max_offset = 0.0;  ///< largest |offset| to be asked for (s); extends the run
  /// A fit's evaluation: the channels of one instant read from the simulator's dense output
  /// exactly at the data's times (t_i + offset), with no grid between them and no energy
  /// ledger; Observation::result then holds those samples only (its events and shots as
  /// ever). The dense output is C1 in time, so finite differences in the offset stay smooth.
  /// Chained channels (an accelerometer, a filter, a delay) are read by the sensor chain
  /// either way.
  bool at_samples = false;
  /// Also read every channel on the model's grid (Observation::trace), for plots.
  bool trace = false;
};

/// The simulator's grid an observation of `d` sets up (the run of observe()): its output step
/// and end. `offset_bound`: the largest |offset| it is asked for (a fit's max_time_offset).
struct ObservationGrid {
  double dt_out = 0.0;
  double t_end = 0.0;
};
ObservationGrid observation_grid(const config::Measurement& d, double offset_bound, const ObserveOptions& oo);

/// Throws InputError naming the file when the grid of observation_grid(d, oo.max_offset, oo)
/// holds more than `limits` max_samples samples (config::check_grid_size): before a fit or a
/// diagnosis starts. A fit's evaluation at the samples holds fewer, but its plot holds this grid.
void check_observation_size(const RunLimits& limits, const config::Measurement& d, const ObserveOptions& oo);

struct Observation {
  /// values[c][i]: model channel d.channels[c] at d.t[i] + offset.
  std::vector<std::vector<double>> values;
  sim::Result result;  ///< the run (grid samples, events), e.g. for plots
  /// With ObserveOptions::trace: trace[c][j] is channel d.channels[c] at the model's time
  /// trace_t[j] (the grid), as its sensor records it (filter, delay) but not held at its own rate.
  std::vector<double> trace_t;
  std::vector<std::vector<double>> trace;
};

/// The shots of the series fired by time t (s; shot k fires at k * interval on the data's clock):
/// floor(t / interval) + 1, and 1 before t = 0.
int shots_until(const model::Params& p, double t);

/// A record longer than the configured series (shots * interval) is taken to show the series
/// continuing: where the series ends before t_end, p.shots is raised to shots_until(p, t_end).
/// The one rule of observe() and synth.
void continue_series(model::Params& p, double t_end);

/// The shots of the series a record spans: shots_until its last sample, which may exceed
/// params.shots (continue_series). A file declares its own with '# set: series.shots=N'.
int shots_spanned(const model::Params& p, const config::Measurement& d);

/// Simulates `m` from t = 0 to past the last sample and samples d's channels at t_i + offset
/// (s; the model is read `offset` later than the data's clock says). Before t = 0 the pistol
/// rests in its initial state. A record longer than m's series (shots * interval) is taken
/// to show the series continuing: the run fires shot k at k * interval up to the last sample. `o.dt_out` and `o.t_end`
/// are chosen here; the rest of `o` is used. Throws SimulationError.
Observation observe(const model::Model& m, const config::Measurement& d, double offset, const ObserveOptions& oo = {},
                    sim::Options o = {});

/// A fault of one channel's sensor (the diagnosis' sensor candidates), in the measurement chain,
/// never the physics: the channel reads gain * (its sensor's output, `delay` later and through a
/// first-order low-pass of time constant `tau`) + offset. tau <= kMinFaultTau: no filter; a
/// channel with a declared low-pass of its own keeps that one.
struct SensorFault {
  std::string channel;
  double delay = 0;   ///< extra pure delay (s, >= 0)
  double tau = 0;     ///< first-order lag time constant (s); cutoff 1 / (2 pi tau)
  double gain = 1;    ///< scale of the reading
  double offset = 0;  ///< added to the reading (SI of the channel)
};
inline constexpr double kMinFaultTau = 1e-7;

/// observe() with every fault of `faults` applied to its channel (a channel d does not have: no
/// fault). Faults on one channel compose: their delays add, the first lag applies (a declared
/// filter stays as declared), then each gain and offset in turn.
Observation observe(const model::Model& m, const config::Measurement& d, double offset, const ObserveOptions& oo,
                    const std::vector<SensorFault>& faults, sim::Options o = {});

}  // namespace recoil::analysis
