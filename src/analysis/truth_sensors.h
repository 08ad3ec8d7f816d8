// The truth's instruments (`recoil synth`, the benches' and the tests' records): how a rig's
// sensors read the truth run. Written apart from the fit's observation (analysis/observe.h and
// analysis/sensor_chain.h read the model for calibrate and diagnose), so that a record and the
// model fitted to it share the physics (the simulator, the equations of motion) but no sensor
// code: an error in the fit's sensor chain is not cancelled by the same error in its data.
// tests/analysis/truth_sensors_test.cc holds the two against each other at every sample, events
// included, and tests/reference/ holds this one against an independent SciPy implementation.
//  - coordinates read from the state; the hand loads from the Kelvin-Voigt laws of the hand;
//  - a point (u, v) of the receiver or of the slide (u + s on the slide) at r = r_r + R(phi) p,
//    R(phi) = [[cos, sin], [-sin, cos]] (phi > 0 muzzle up, y up); an accelerometer reads the
//    specific force r'' - g on its own axes R(phi) e_u, R(phi) e_v, with r'' from the matrix
//    form r'' = r_r'' + R p'' + 2 R' p' + R'' p, R' = phi' dR, R'' = phi'' dR - phi'^2 R, and q''
//    from the equations of motion of the piece holding the read time (a read at an event time
//    reads the piece after it);
//  - a low-pass (Butterworth of order n at f_c, then the optional first-order lag) as a cascade of
//    real sections in the time domain: one y'' + 2 zeta w y' + w^2 y = w^2 u per conjugate pole
//    pair, one y' = w (u - y) per real pole, integrated by the classical Runge-Kutta method on
//    fixed sub-steps of at most 0.05 / w_max that end on every read time and never cross a
//    piece's end (the input jumps only there); settled on the resting reading at the start;
//  - a sensor's own rate holds its last sample, a delay reads t - delay, a trigger offset t +
//    offset; before the first piece the pistol rests (q' = q'' = 0).
// Pure: no files.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "model/channels.h"
#include "model/params.h"
#include "sim/simulator.h"

namespace recoil::analysis {

/// One instrument: a channel at a point, read at given times.
struct TruthInstrument {
  std::string channel;        ///< "phi", "x_s", "F_h", "marker.<name>.x", "acc.<name>.u", ...
  model::SensorPoint point;   ///< where a marker or an accelerometer sits
  std::vector<double> times;  ///< sample times of the file (s, non-decreasing)
  double offset = 0.0;        ///< trigger offset: the sample at t shows the sensor at t + offset (s)
  double rate = 0.0;          ///< own sampling rate (Hz): holds its last sample; 0: every row
  double delay = 0.0;         ///< pure delay (s)
  double cutoff = 0.0;        ///< low-pass cutoff (Hz); 0: none
  int order = 1;              ///< Butterworth order of the low-pass (1-8)
  double lag = 0.0;           ///< first-order lag after it (time constant, s); 0: none
  /// Added to the channel before the filter (a truth sensor term, e.g. drift); unset: nothing.
  std::function<double(double t)> term;
};

/// Reads the instruments while the truth run integrates: pass it as sim::Options::observer.
class TruthSensors final : public sim::SegmentObserver {
 public:
  /// Throws InputError for a channel it cannot read.
  TruthSensors(const model::Params& p, std::vector<TruthInstrument> instruments);
  void segment(const sim::Segment& s) override;
  /// values()[c][i]: instrument c at its times[i] (NaN where the run ended before it).
  const std::vector<std::vector<double>>& values() const { return values_; }

 private:
  struct Section {
    double w = 0.0, two_zeta_w = 0.0;  // second order: w, 2 zeta w; first order: two_zeta_w < 0
    double y = 0.0, dy = 0.0;
  };
  struct Channel {
    TruthInstrument in;
    int kind = 0;               // see truth_sensors.cc
    std::vector<double> reads;  // read times on the model's clock
    std::vector<Section> sections;
    double h_max = 0.0;  // largest sub-step (s)
    size_t next = 0;
    double t_filter = 0.0;
  };
  double read(const sim::Segment* s, const Channel& c, double t) const;
  void advance(const sim::Segment& s, Channel& c, double to) const;
  double filtered(const Channel& c) const;

  const model::Params& p_;
  std::vector<Channel> channels_;
  std::vector<std::vector<double>> values_;
  bool started_ = false;
  sim::State rest_{};
};

}  // namespace recoil::analysis
