// Steps 1-2 of the diagnosis: the nominal model aligned and recalibrated on the fitting files.
#include "analysis/diagnose_steps.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <optional>

#include <Eigen/SVD>

#include "common/error.h"
#include "config/schema.h"
#include "model/breech.h"
#include "model/channels.h"
#include "model/effect_library.h"

namespace recoil::analysis::detail {

/// The gap of the nominal model before calibration (fitting files): its value and its map.
std::pair<double, std::vector<GapCell>> gap_before_calibration(const Context& x,
                                                               const std::vector<std::string>& channels) {
  std::vector<FileResiduals> before;
  for (const auto& e : x.fit) before.push_back(residuals_of(e, e.config, 0.0, 0.0, x.build));
  size_t n = 0;
  const double ss = sum_of_squares(before, n);
  return {gap_of(ss, n), gap_map(x.fit, before, channels)};
}

// The gap, the recalibrated configurations and the offsets of r.cal.
void settle(const Context& x, Recalibration& r) {
  r.gap = gap_of(2.0 * r.cal.cost, r.cal.residuals);
  r.recal = with_config(x.fit, [&](const config::Config& c) { return apply_fit(c, r.cal); });
  r.offsets.clear();
  for (const auto& f : r.cal.files) r.offsets.push_back(f.time_offset.value_or(0.0));
}

// A misfit from one start may be a wrong basin (a soft backstop absorbing a firm grip's and an
// effect's signature): the global search from r's one-start fit, the better kept.
void search_globally(const Context& x, Recalibration& r) {
  if (!r.cal.misfit || x.o.recalibration_starts <= 1 ||
      x.out_of_time("recalibration", "the global search of the nominal recalibration"))
    return;
  x.say("the nominal recalibration is a misfit: again from " + std::to_string(x.o.recalibration_starts) +
        " starts (global search)");
  CalibrationOptions g = x.base;
  g.starts = x.o.recalibration_starts;
  g.first_start = 1;  // start 0 is the fit just made
  CalibrationResult global = calibrate(x.fit, g);
  r.global.tried = true;
  r.global.starts_run = g.starts;
  r.global.global_cost = global.cost;
  r.global.wall_time_s = global.wall_time_s;
  if (global.cost < r.cal.cost - std::max(1.0, 1e-3 * r.cal.cost)) {
    r.global.changed = true;
    r.global.starts = g.starts;
    r.cal = std::move(global);
    settle(x, r);
  }
}

// The nominal recalibration from one start (`global`: then the global search where it is a misfit).
Recalibration align_and_calibrate(const Context& x, bool global) {
  x.say("calibrating the nominal model on " + std::to_string(x.fit.size()) + " file(s)");
  Recalibration r;
  r.cal = calibrate(x.fit, x.base);
  r.global.one_start_cost = r.cal.cost;
  settle(x, r);
  if (global) search_globally(x, r);
  return r;
}

/// Step 1b: the calibration keys the present channels can see. A key whose change by a factor
/// e moves the fitting residuals by less than one noise unit (norm, at the configured point)
/// is invisible to them: it is held at its configured value (its prior) instead of being run
/// to a stiff bound by what little the data say (e.g. the vertical hand coefficients without
/// y_r). Later, keys the calibration still leaves on a bound inside a direction the data do
/// not pin down are held too (held_after_calibration).
std::vector<std::string> visible_keys(const Context& x, std::vector<std::string>& held) {
  const auto& keys = default_fit_keys();
  const auto stack = [&](const std::function<config::Config(const config::Config&)>& f) {
    std::vector<double> r;
    for (const auto& e : x.fit)
      for (const auto& ch : residuals_of(e, f(e.config), 0.0, 0.0, x.build).r) r.insert(r.end(), ch.begin(), ch.end());
    return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size())).eval();
  };
  const Eigen::VectorXd r0 = stack([](const config::Config& c) { return c; });
  std::vector<double> norm(keys.size(), 1e300);
  constexpr double h = 0.05;  // in log units
  parallel_for(keys.size(), thread_count(x.o.threads), [&](size_t j) {
    const config::Key* k = config::find_key_path(keys[j]);
    try {
      norm[j] = (stack([&](const config::Config& c) {
                   config::Config cc = c;
                   k->set(cc, config::Value{std::get<double>(*k->get(cc)) * std::exp(h)});
                   return cc;
                 }) -
                 r0)
                    .norm() /
                h;
    } catch (const SimulationError&) {
      // cannot tell: keep it fitted
    }
  });
  std::vector<std::string> out;
  for (size_t j = 0; j < keys.size(); ++j) (norm[j] >= 1.0 ? out : held).push_back(keys[j]);
  return out;
}

// Keys the calibration left on a search bound inside a direction the data do not pin down, and
// hand coefficients on or next to a bound at all (within 10 %: two decades from the configured
// value). Such a hand is not a measurement: the fit bends a coefficient the present channels
// barely see (without y_r, the vertical hand stiffness runs to 5e5 N/m and its damping to
// 1.5 N s/m, phi alone feeling them), the model turns stiff and every later fit slows down (a
// phi + s diagnosis took 52 s instead of 16). Held at their configured values, the gap they would
// have absorbed stays for the candidates to explain. The contact's stiffness is not held there:
// its upper bound is the rigid backstop, a physical limit (a wrong slide mass-centre height is
// fitted with k_c1 on it and named right). Also held: both coefficients of a hand direction the
// fit left nearly undamped (below).
constexpr double kMinHandDampingRatio = 0.05;

std::vector<std::pair<std::string, std::string>> held_after_calibration(const CalibrationResult& cal,
                                                                        const model::Params& configured) {
  std::vector<std::pair<std::string, std::string>> out;  // key, why
  const auto has = [&](const std::string& key) {
    return std::any_of(out.begin(), out.end(), [&](const auto& o) { return o.first == key; });
  };
  // A hand direction the fit left nearly undamped (damping ratio below kMinHandDampingRatio,
  // with the mass or inertia it carries): not a hand, which is soft and heavily damped (the
  // configured P-64 grip: 1.3-3.8 in its three directions), but a direction the channels barely
  // see bent to absorb a gap (x_r and phi alone: k_hy 3.2e5 N/m and b_hy 2.7 N s/m, 0.003, and
  // every simulation then steps through its ringing). Both coefficients held.
  const auto fitted = [&](const std::string& key) {
    const auto it = std::find_if(cal.params.begin(), cal.params.end(), [&](const auto& p) { return p.key == key; });
    return it == cal.params.end() ? nullptr : &*it;
  };
  const double m = configured.m_r + configured.m_s;
  const double J = configured.J_r + configured.J_s +
                   configured.m_r * configured.m_s / m * (configured.a * configured.a + configured.b * configured.b);
  const struct {
    const char *k, *b;
    double kv, bv, inertia;
  } directions[] = {{"hand.k_hx", "hand.b_hx", configured.k_hx, configured.b_hx, m},
                    {"hand.k_hy", "hand.b_hy", configured.k_hy, configured.b_hy, m},
                    {"hand.k_hphi", "hand.b_hphi", configured.k_hphi, configured.b_hphi, J}};
  for (const auto& d : directions) {
    const auto *pk = fitted(d.k), *pb = fitted(d.b);
    const double k = pk ? pk->value : d.kv, b = pb ? pb->value : d.bv;
    if (k > 0.0 && b / (2.0 * std::sqrt(k * d.inertia)) < kMinHandDampingRatio)
      for (const auto* p : {pk, pb})
        if (p) out.emplace_back(p->key, "its hand direction was left nearly undamped (damping ratio under 0.05)");
  }
  for (const auto& p : cal.params) {
    if (has(p.key)) continue;
    const config::Key* key = config::find_key_path(p.key);
    const bool next_to_bound = key && key->group == config::Group::Hand && p.log_space && p.value > 0.0 &&
                               p.lower > 0.0 &&
                               std::min(std::log(p.value / p.lower), std::log(p.upper / p.value)) <= std::log(1.1);
    bool unseen = false;
    for (const auto& d : cal.unidentifiable)
      unseen = unseen ||
               std::any_of(d.components.begin(), d.components.end(), [&](const auto& c) { return c.first == p.key; });
    if (next_to_bound || (p.at_bound && unseen))
      out.emplace_back(p.key, next_to_bound ? "a hand coefficient left on or next to a search bound"
                                            : "left on a search bound in a direction the data do not pin down");
  }
  return out;
}

Recalibration recalibrate(Context& x, Diagnosis& out) {
  std::tie(out.start_gap, out.gap_before) = gap_before_calibration(x, out.channels);
  std::vector<std::string> unseen;
  x.base.fit = visible_keys(x, unseen);
  std::vector<std::pair<std::string, std::string>> held;  // key, why
  for (const auto& k : unseen) held.emplace_back(k, "the channels barely see it (under one noise unit per e-fold)");
  // One start first: the keys it leaves on a bound are held before any global search is spent.
  Recalibration rc = align_and_calibrate(x, false);
  if (const auto more = held_after_calibration(rc.cal, x.fit.front().config.params); !more.empty()) {
    std::vector<std::string> keep;
    for (const auto& k : x.base.fit)
      if (std::none_of(more.begin(), more.end(), [&](const auto& m) { return m.first == k; })) keep.push_back(k);
    x.base.fit = keep;
    held.insert(held.end(), more.begin(), more.end());
    x.say("holding " + std::to_string(more.size()) + " key(s) the data cannot pin down at their configured values");
    rc = align_and_calibrate(x, true);
  } else {
    search_globally(x, rc);
  }
  for (const auto& [k, why] : held) {
    x.say("held at its configured value (" + why + "): " + k);
    const config::Key* key = config::find_key_path(k);
    out.held.push_back({k, key ? std::get<double>(*key->get(x.fit.front().config)) : 0.0, why});
  }
  // Every later fit on the fitting files starts its offsets where the recalibration ended (its
  // own fits scanned them, CalibrationOptions::scan_time_offsets; never from a misfit's).
  x.base.time_offset_start = rc.offsets;
  x.unfinished(rc.cal, "the nominal recalibration");
  out.calibration = rc.cal;
  out.global_recalibration = rc.global;
  out.recalibrated_gap = rc.gap;
  return rc;
}

}  // namespace recoil::analysis::detail
