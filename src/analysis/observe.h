// The measurement chain in the forward path (GAP.md, step 1): simulate one experiment and
// sample the model's channels at the data's times, optionally shifted by a time offset.
// Shared by calibrate and (later) diagnose.
#pragma once
#include <string_view>
#include <vector>

#include "config/measurement.h"
#include "model/effects.h"
#include "sim/simulator.h"

namespace recoil::analysis {

/// A channel of a measurement file from a state: phi, x_r, y_r, s from x; x_s, F_h, F_v, M_h
/// from sim::derive. Unknown names give NaN.
double channel_value(const model::Params& p, const sim::State& x, std::string_view channel);

struct ObserveOptions {
  /// Output-grid points per data interval. 1 samples the simulator's dense output exactly at
  /// the data's times (uniform data on the simulator's grid t = i dt, no offset). Fitting a
  /// time offset needs > 1: values between grid points are then cubic Hermite interpolants
  /// (positions with their exact rates; rates with central-difference slopes), which are C1
  /// in the offset, so finite differences in the offset are smooth.
  int subdivisions = 1;
  double max_offset = 0.0;  ///< largest |offset| to be asked for (s); extends the run
};

struct Observation {
  /// values[c][i]: model channel d.channels[c] at d.t[i] + offset.
  std::vector<std::vector<double>> values;
  sim::Result result;  ///< the run (grid samples, events), e.g. for plots
};

/// Simulates `m` from t = 0 to past the last sample and samples d's channels at t_i + offset
/// (s; the model is read `offset` later than the data's clock says). Before t = 0 the pistol
/// rests in its initial state. A record longer than m's series (shots * interval) is taken
/// to show the series continuing: the run fires shot k at k * interval up to the last sample. `o.dt_out` and `o.t_end`
/// are chosen here; the rest of `o` is used. Throws SimulationError.
Observation observe(const model::Model& m, const config::Measurement& d, double offset, const ObserveOptions& oo = {},
                    sim::Options o = {});

}  // namespace recoil::analysis
