// The firing-cycle integrator (docs/model.md, "Locked slide and the firing cycle").
//
// Boost.Odeint's Dormand-Prince 5(4) controlled stepper with its 4th-order dense output,
// driven by our own loop so that
//  - shot, unlock and bullet-exit times (and breech-table nodes) are hard breakpoints: no
//    step straddles a discontinuity of P_s or Q;
//  - switching surfaces (backstop s = s_max - e_1, front zone s = e_2, return to battery
//    s = 0) are located on the dense output (Boost.Math toms748) and the integration restarts
//    there with the new discrete state;
//  - outputs are sampled on the requested grid from the dense output, not at step points;
//  - a step limit and a step-size floor turn a stalled integration into a SimulationError.
// Absolute tolerances are per coordinate: atol times the coordinate's scale (kScale), realised by
// integrating the scaled state z = x / kScale with one scalar atol.
//
// Returns data only; it writes nothing (docs/architecture.md).
#pragma once
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/error.h"
#include "model/ballistics.h"
#include "model/effects.h"
#include "model/locked.h"

namespace recoil::sim {

/// State x = [phi, x_r, y_r, s, phi', x_r', y_r', s'] (rad, m, m, m, rad/s, m/s, m/s, m/s).
using State = std::array<double, 8>;

/// Characteristic magnitude of each state component; absolute tolerance = atol * kScale[i].
inline constexpr State kScale{0.1, 0.01, 0.01, 0.03, 10.0, 1.0, 1.0, 10.0};

/// A piece of the trajectory between two consecutive step ends, events or breakpoints: the discrete
/// state (slide locked or free, contact regions, breech load on or off, the effects' phase) is the
/// same on all of it and the solution smooth. What an Options::observer is shown, in time order,
/// contiguous from the first shot to the end of the run.
class Segment {
 public:
  double t0 = 0, t1 = 0;  ///< the piece is [t0, t1] (s); a state past t1 belongs to the next one
  bool last = false;      ///< the run's final piece (t1 is its end)
  /// The dense output at t in [t0, t1].
  virtual State state(double t) const = 0;
  /// q'' at state x and time t from the equations of motion under this piece's discrete state
  /// (A(q) q'' = b(q, q', t); s'' = 0 while the slide is locked). Not counted in Stats.
  virtual std::array<double, 4> accel(const State& x, double t) const = 0;

 protected:
  ~Segment() = default;
};

/// Sees every Segment of a run as it is integrated (a sensor chain evaluating the model at its own
/// times: analysis/sensor_chain.h).
class SegmentObserver {
 public:
  virtual void segment(const Segment& s) = 0;

 protected:
  ~SegmentObserver() = default;
};

struct Options {
  double dt_out = 1e-5;      ///< output grid step (s); <= 0 gives no grid samples
  double t_end = -1.0;       ///< end of the run (s); < 0: shots * interval
  long max_steps = 2000000;  ///< accepted + rejected step attempts before giving up
  double dt_max = 5e-3;      ///< largest step (s): a tenth of the slowest hand period, so no extremum hides in a step
  double dt_first = 1e-7;    ///< first step after a shot or a restart (s)
  std::optional<State> initial;  ///< replaces the static equilibrium (tests, what-if runs)
  bool accelerations = false;    ///< also record q'' at every grid sample (Result::accelerations)
  /// Samples at these times (s, ascending; not owned) instead of the grid i * dt_out: one
  /// sample each, the dense output exactly there (a time <= 0: the initial state; one past
  /// t_end: none). For a fit, which reads the model at its data's times and nothing between.
  const std::vector<double>* at = nullptr;
  /// The energy ledger (Result::ledger) and the hand-load extremes inside steps. false: a
  /// fit's run, which reads only samples, events and shot times; the trajectory, events and
  /// samples are the same either way.
  bool ledger = true;
  /// Keep every point of the ledger (Result::ledger: one per accepted step and event, 104 bytes
  /// each, so up to max_steps of them in a run that stalls). false: only the first and the
  /// latest point, for runs whose caller reads metrics, events and samples only (Monte Carlo,
  /// sweep points, sensitivities, fits): their memory then does not grow with the steps.
  bool ledger_points = true;
  /// Shown every piece of the trajectory (not owned; nullptr: none).
  SegmentObserver* observer = nullptr;
};

/// One output sample on the grid.
struct Sample {
  double t;                ///< time (s)
  State x;                 ///< state at t
  bool free;               ///< slide unlocked (4 DOF) at t
  model::BreechLoad load;  ///< P_s, Q at t (N)
};

/// A located event (its type's name, as in summary.json: model::name(type)).
struct Event {
  model::EventType type;
  double t;  ///< time (s)
  int shot;  ///< index of the shot it belongs to
  State x;   ///< state at the event (before any jump it causes)
};

/// Energy bookkeeping from t = 0 (J). Closes when residual() ~ integration accuracy.
struct Ledger {
  double kinetic = 0, potential = 0;                           ///< current values
  double work_breech = 0, work_bore = 0, work_extra = 0;       ///< work done on the pistol
  double diss_hand_x = 0, diss_hand_y = 0, diss_hand_phi = 0;  ///< dissipated by the hand
  double diss_backstop = 0, diss_front = 0;                    ///< dissipated by the slide dampers
  double loss_lock = 0;                                        ///< kinetic energy lost in the lock-up impacts
  /// pistol.action = "short_recoil": dissipated in the cam friction and the barrel stop's damper,
  /// and lost in the barrel's catch, pickup and catch-up impacts (0 under blowback).
  double diss_cam = 0, diss_stop = 0, loss_barrel = 0;
  /// breech.model = "ballistics", the current shot's gas in the bore: the powder's energy released
  /// f_e omega psi / theta = the gas's internal energy p V / theta + the bullet's, the moving gas's
  /// and the bore resistance's share phi m v^2 / 2 + the work on the slide W_s (docs/model.md);
  /// work_slide is the same W_s from the mechanism's side: the quadrature of P_s s'.
  double gas_released = 0, gas_internal = 0, gas_kinetic = 0, gas_slide = 0, work_slide = 0;
  double dissipated() const {
    return diss_hand_x + diss_hand_y + diss_hand_phi + diss_backstop + diss_front + loss_lock + diss_cam + diss_stop +
           loss_barrel;
  }
};

struct LedgerPoint {
  double t;
  Ledger ledger;
  double residual;  ///< (T + V) - (T0 + V0) - (work in - dissipated) (J)
};

struct Extreme {
  double value = 0;  ///< value (SI)
  double t = 0;      ///< when (s)
};

/// The shot's interior ballistics under breech.model = "ballistics" (docs/model.md): the same
/// figures as the fixed-breech solve (sim/ballistics.h), with the slide moving.
struct GasStats {
  double v_e = 0;                   ///< muzzle velocity relative to the barrel (m/s)
  double psi_e = 0;                 ///< burnt fraction at exit
  double W_s_e = 0;                 ///< work of the gas on the slide up to exit (J)
  double s_e = 0;                   ///< slide travel at exit (m)
  model::Pressures peak;            ///< the largest mean pressure and its base and breech pressures (Pa)
  model::Pressures at_exit;         ///< the pressures at exit (Pa)
  double t_m = 0, l_m = 0;          ///< time (absolute, s) and bullet travel (m) of the peak
  std::optional<double> t_burnout;  ///< absolute (s); none when the charge is not burnt out at exit
  model::AfterEffect after;         ///< Bravin's after-effect from the exit state
  double impulse = 0;               ///< integral of (P_s - Q) dt from the shot to exit (N s)
};

/// The barrel's part of a shot under pistol.action = "short_recoil" (docs/model.md, "The locked
/// breech"). Times are absolute (s); t_unlock of ShotStats is the departure from battery.
struct BarrelStats {
  std::optional<double> t_unlock;         ///< the barrel reaches d_free: the lugs disengage
  std::optional<double> t_separation;     ///< barrel and slide part
  std::optional<double> t_stop;           ///< the barrel meets its stop (s_b = d_stop)
  std::optional<double> t_catch;          ///< the barrel is caught (parked)
  std::optional<double> t_pickup;         ///< the returning slide picks the barrel up
  std::optional<double> t_relock;         ///< the lugs re-engage (s_b = d_free in counter-recoil)
  double v_stop = 0;                      ///< barrel speed relative to the receiver at the stop (m/s)
  double s_b_separation = 0;              ///< barrel travel at separation (m)
  double v_unlock = 0;                    ///< slide speed relative to the receiver at unlock (m/s)
  double lambda_min = 0, lambda_max = 0;  ///< extremes of the coupling force while coupled (N)
};

/// What happened in one shot window [t_k, t_k + interval).
struct ShotStats {
  int index = 0;
  double t_shot = 0;                  ///< firing time (s)
  State before{};                     ///< state just before it fires
  Extreme phi_max, x_r_max;           ///< largest phi, x_r in the window (absolute, SI)
  Extreme s_max;                      ///< largest slide travel
  Extreme F_h_max, F_v_max, M_h_max;  ///< largest magnitudes of the hand loads
  std::optional<double> t_unlock, t_exit, t_backstop, t_release, t_battery;  ///< absolute (s)
  double v_backstop = 0;              ///< slide speed relative to the receiver at first backstop contact (m/s)
  State at_exit{};                    ///< state at bullet exit
  std::optional<GasStats> gas;        ///< breech.model = "ballistics" only
  std::optional<BarrelStats> barrel;  ///< pistol.action = "short_recoil" only
};

struct Stats {
  long steps = 0, rejected = 0, rhs_evaluations = 0;
  double rtol = 0, atol = 0, wall_time_s = 0;
};

/// The barrel at an output sample under pistol.action = "short_recoil" (its tilt and inertial
/// position follow from s_b and the sample's q: model::cam, model::barrel_position).
struct BarrelSample {
  double s_b = 0;     ///< barrel travel relative to the receiver (m)
  double ds_b = 0;    ///< its rate (m/s)
  double lambda = 0;  ///< coupling force in mode coupled (N; 0 in the other modes)
  model::Mode mode = model::Mode::Battery;
};

struct Result {
  State initial{};
  std::vector<Sample> samples;
  std::vector<BarrelSample> barrel;  ///< one per sample under pistol.action = "short_recoil", else empty
  std::vector<std::array<double, 4>> accelerations;  ///< q'' at each sample (Options::accelerations), else empty
  std::vector<Event> events;                         ///< sorted by time
  std::vector<ShotStats> shots;
  std::vector<LedgerPoint> ledger;  ///< at every accepted step end and event
  Stats stats;
};

/// A run that stopped part-way (a SimulationError, exit 3) with what it had computed: the
/// samples, events, shots and ledger up to the failure, and where it stopped, so that a failed
/// design can still be reported.
struct RunFailure : SimulationError {
  RunFailure(const std::string& what, Result so_far, double t_stop, const State& x_stop)
      : SimulationError(what), partial(std::make_shared<const Result>(std::move(so_far))), t(t_stop), x(x_stop) {}
  std::shared_ptr<const Result> partial;  ///< the trajectory up to the failure
  double t;                               ///< time of the failure (s)
  State x;                                ///< state there
};

/// Runs the firing cycle of m.params.shots shots.
/// Throws RunFailure (a SimulationError) on a non-finite state, step-size underflow, the step
/// limit, or a slide out of battery when a shot is due ("out of battery at shot 2 of 4, t = 0.25 s ...").
Result simulate(const model::Model& m, const Options& o = {});

/// Convenience: the nominal model (no effects).
Result simulate(const model::Params& p, const Options& o = {});

/// Derived quantities of a state: x_s, y_s (m) and the hand loads.
struct Derived {
  double x_s, y_s, F_h, F_v, M_h;
};
Derived derive(const model::Params& p, const State& x);

}  // namespace recoil::sim
