// The sensor chain evaluated from the equations of motion (docs/measurement-files.md, "How the
// model reads a sensor"): calibrate, diagnose (through observe()) and synth read every channel
// that needs more than the state on a grid (an accelerometer, a low-pass, a delay, a sensor's own
// sampling) here, while the simulator integrates:
//  - a reading at time t is the channel at t itself: q and q' from the dense output of the
//    integrator's step holding t, q'' from A(q) q'' = b there (accelerometers). A reading at or
//    past an event or breakpoint (bullet exit, backstop contact and release, front zone, lock-up)
//    reads the trajectory after it: the pieces the simulator shows (sim::Segment) are half-open,
//    [t0, t1), except the run's last. Nothing is interpolated across a jump.
//  - a low-pass is its own continuous linear system, H(s) = prod_k (-p_k) / (s - p_k) in modal
//    form (one complex state per conjugate pair of poles, one real state per real pole),
//    integrated exactly for its own dynamics (e^{p h}) and with 4-point Gauss-Legendre quadrature
//    of its input on sub-steps that never cross a piece's boundary, so the input's jumps fall on
//    sub-step ends; sub-steps are at most 2 / max |p_k| long (10 us for faster filters, where the
//    mode's kernel is integrated exactly against the cubic through the nodes). It starts settled on the resting
//    pistol's reading at t = 0.
//  - before t = 0 the pistol rests in its initial state: the reading there is the channel at that
//    state with q' = q'' = 0 (a filter's output: the same, as it is settled).
// Pure: no files.
#pragma once
#include <array>
#include <complex>
#include <functional>
#include <vector>

#include "analysis/observe.h"
#include "model/params.h"
#include "sim/simulator.h"

namespace recoil::analysis {

/// A linear low-pass of unit gain at DC in modal form (see the file comment).
class LowPass {
 public:
  /// No filter (no poles).
  LowPass() = default;
  /// A Butterworth filter of order n (1-8) at `cutoff` (Hz): poles 2 pi cutoff e^{i pi (2k + n +
  /// 1) / (2n)}, k = 0 .. n-1; order 1 is the first-order lag of time constant 1 / (2 pi cutoff).
  static LowPass butterworth(double cutoff, int order);
  /// This filter followed by a first-order lag of time constant tau (s; <= 0: this filter).
  /// Throws InputError when the lag's pole is one of this filter's (a repeated pole).
  LowPass then_lag(double tau) const;

  bool empty() const { return modes_.empty(); }
  /// Largest |p_k| (1/s); 0 without poles.
  double fastest() const;

  /// Gauss-Legendre nodes on [0, 1] of step() (its inputs are the signal at t + c_i h).
  static const std::array<double, 4> kNodes;
  /// The state at rest under a constant input u (the output is then u).
  void settle(double u);
  /// Advances the state by h (s) under the input whose values at t + kNodes[i] h are u[i].
  void step(double h, const std::array<double, 4>& u);
  /// The output.
  double output() const;

 private:
  struct Mode {
    std::complex<double> p, r, z;  // pole, residue, state
    double weight;                 // 2: a conjugate pair (its upper pole), 1: a real pole
  };
  void add_poles(std::vector<std::complex<double>> poles);
  std::vector<Mode> modes_;
  std::vector<std::complex<double>> poles_;
  // The exponentials of the last step length (e^{p h}, e^{p h (1 - c_i)}).
  double h_cached_ = -1.0;
  std::vector<std::array<std::complex<double>, 5>> e_;
};

/// The low-pass a sensor declaration asks for (none without `lowpass`).
LowPass sensor_filter(const config::SensorSpec& s);

/// One channel read at given times.
struct Reading {
  Probe probe;                ///< the channel and its point
  std::vector<double> times;  ///< read times on the model's clock (s, non-decreasing)
  LowPass filter;             ///< applied to the channel (none: the channel itself)
  /// Added to the channel before the filter (synth's truth sensor terms); unset: nothing.
  std::function<double(double t)> term;
};

/// Reads `readings` while a run integrates: pass it as sim::Options::observer, then values().
class SensorChain final : public sim::SegmentObserver {
 public:
  SensorChain(const model::Params& p, std::vector<Reading> readings);
  void segment(const sim::Segment& s) override;
  /// values()[c][i]: reading c at its times[i] (NaN where the run ended before it was reached).
  const std::vector<std::vector<double>>& values() const { return values_; }

 private:
  struct Channel {
    Reading r;
    size_t next = 0;  // first time not read yet
    double tf = 0.0;  // time of the filter's state
  };
  double channel_at(const sim::Segment& s, const Channel& c, double t) const;
  void start(const sim::Segment& s);
  void advance(const sim::Segment& s, Channel& c, double to) const;

  const model::Params& p_;
  std::vector<Channel> channels_;
  std::vector<std::vector<double>> values_;
  bool started_ = false;
  sim::State rest_{};
};

}  // namespace recoil::analysis
