// Steps 3-4 of the diagnosis: where the gap lies, and the missing generalized force.
#include "analysis/diagnose_steps.h"

#include <algorithm>
#include <chrono>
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

Localisation localise(const Context& x, const Recalibration& rc, const std::vector<std::string>& channels) {
  x.say("localising the gap (channel x phase)");
  Localisation l;
  std::vector<FileResiduals> after;
  for (size_t f = 0; f < x.fit.size(); ++f) {
    const double offset = rc.offsets[f];
    after.push_back(residuals_of(rc.recal[f], rc.recal[f].config, offset, std::abs(offset), x.build));
  }
  l.gap_after = gap_map(x.fit, after, channels);
  l.ranked = l.gap_after;
  std::stable_sort(l.ranked.begin(), l.ranked.end(),
                   [](const GapCell& a, const GapCell& b) { return a.share > b.share; });
  l.ranked.erase(std::remove_if(l.ranked.begin(), l.ranked.end(), [](const GapCell& c) { return c.n == 0; }),
                 l.ranked.end());
  for (const auto& c : l.gap_after) l.max_z = std::max(l.max_z, c.z);
  for (size_t f = 0; f < x.fit.size(); ++f) add_features(rc.recal[f], after[f].model, l.features);
  for (const auto& s : after.front().spans)
    if (s.shot == 0) l.phase_spans.push_back(s);
  return l;
}

Reference score_reference(const Context& x, const Recalibration& rc) {
  x.say("scoring the nominal model on " + std::string(x.has_holdout ? "the held-out files" : "the fitting files"));
  Reference ref;
  ref.nominal = score(x.scoring, x.build, x.o);  // its offsets from a scan of their range
  ref.recalibrated =
      score(with_config(x.scoring, [&](const config::Config& c) { return apply_fit(c, rc.cal); }), x.build, x.o);
  return ref;
}

// A gap at the noise level: g below the threshold, or mean(r^2) - 1 within four of its own
// standard deviations under pure noise (sqrt(2 / n)), so the test does not tighten as a
// record grows shorter.
bool at_noise(const Thresholds& T, double g, std::size_t n) {
  return g < T.no_gap || g * g < 4.0 * std::sqrt(2.0 / static_cast<double>(std::max<std::size_t>(n, 1)));
}

// Both gaps at the noise level, and no cell stands out.
bool is_no_gap(const Thresholds& T, const Recalibration& rc, const Reference& ref, double max_z) {
  return at_noise(T, rc.gap, rc.cal.residuals) && at_noise(T, ref.recalibrated.gap, ref.recalibrated.n) &&
         max_z < T.no_gap_z;
}

JointCheck joint_check(const Context& x, const Recalibration& rc, const Reference& ref, double max_z) {
  const Thresholds& T = x.o.thresholds;
  JointCheck j;
  if (!x.has_holdout || !at_noise(T, rc.gap, rc.cal.residuals) || max_z >= T.no_gap_z ||
      at_noise(T, ref.recalibrated.gap, ref.recalibrated.n) || x.base.fit.empty() ||
      x.out_of_time("joint check", "the joint fit of the fitting and the held-out files"))
    return j;
  x.say("the held-out files are not at the noise: fitting the nominal model on both sets together");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Experiment> all = rc.recal;
  for (auto& e : with_config(x.scoring, [&](const config::Config& c) { return apply_fit(c, rc.cal); }))
    all.push_back(std::move(e));
  CalibrationOptions co = x.base;
  co.starts = 1;  // from the recalibrated point, with the offsets found so far
  co.valley_from_any_start = true;
  co.time_offset_start = rc.offsets;
  co.time_offset_start.insert(co.time_offset_start.end(), ref.recalibrated.offsets.begin(),
                              ref.recalibrated.offsets.end());
  j.tried = true;
  try {
    const CalibrationResult r = calibrate(all, co);
    double ss[2] = {0.0, 0.0};
    std::size_t n[2] = {0, 0};
    for (size_t f = 0; f < r.files.size(); ++f) {
      const int set = f < rc.recal.size() ? 0 : 1;
      std::size_t nf = 0;
      for (const auto& ch : r.files[f].channels) nf += ch.samples;
      ss[set] += r.files[f].nrmse * r.files[f].nrmse * static_cast<double>(nf);
      n[set] += nf;
    }
    j.fit_gap = gap_of(ss[0], n[0]);
    j.heldout_gap = gap_of(ss[1], n[1]);
    for (const auto& c : r.cells) j.max_z = std::max(j.max_z, c.z);
    for (const auto& p : r.params) j.params[p.key] = p.value;
    j.explains = at_noise(T, j.fit_gap, n[0]) && at_noise(T, j.heldout_gap, n[1]) && j.max_z < T.no_gap_z && !r.misfit;
  } catch (const SimulationError&) {  // the joint fit cannot run: no check, the held-out gap stands
    j.explains = false;
  }
  j.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return j;
}

namespace {

// The output sensitivities at the recalibrated point: the residuals r0 there and one column of J
// per window force, calibration key (in log units) and file offset; a column the model cannot
// compute is zero, its error recorded (`error`, and a Failure).
struct Sensitivities {
  Eigen::VectorXd r0;
  Eigen::MatrixXd J;
  std::vector<std::string> error;  // per column: empty where it was computed
  size_t nw = 0, ncol = 0;         // window columns (first), all columns
};

Sensitivities sensitivities(const Context& x, const Recalibration& rc, const std::vector<Window>& windows,
                            std::vector<Failure>& failures) {
  const auto& recal = rc.recal;
  const auto& offsets = rc.offsets;
  const auto stack = [&](const std::function<config::Config(size_t)>& cfg, const std::vector<double>& off,
                         const std::shared_ptr<const model::Effect>& extra) {
    std::vector<double> r;
    for (size_t f = 0; f < recal.size(); ++f)
      for (const auto& ch : residuals_of(recal[f], cfg(f), off[f], x.o.max_time_offset, x.build, extra).r)
        r.insert(r.end(), ch.begin(), ch.end());
    return Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size())).eval();
  };
  const auto base_cfg = [&](size_t f) { return recal[f].config; };
  const Eigen::VectorXd r0 = stack(base_cfg, offsets, nullptr);
  const auto& keys = x.base.fit;
  const size_t nw = windows.size(), nk = keys.size(), nf = offsets.size();
  const size_t ncol = nw + nk + nf;
  auto column_name = [&](size_t j) {
    return j < nw ? windows[j].name() : j < nw + nk ? keys[j - nw] : "offset:" + recal[j - nw - nk].data.name;
  };
  Eigen::MatrixXd J(r0.size(), static_cast<Eigen::Index>(ncol));
  std::vector<std::string> error(ncol);
  parallel_for(ncol, thread_count(x.o.threads), [&](size_t j) {
    try {
      Eigen::VectorXd rj;
      double h = 1.0;
      if (j < nw) {
        h = force_scale(windows[j].coordinate);
        rj = stack(base_cfg, offsets, window_force(windows[j].coordinate, windows[j].phase, h));
      } else if (j < nw + nk) {
        const config::Key* k = config::find_key_path(keys[j - nw]);
        h = 1e-3;  // in log units
        rj = stack(
            [&](size_t f) {
              config::Config c = recal[f].config;
              k->set(c, config::Value{std::get<double>(*k->get(c)) * std::exp(h)});
              return c;
            },
            offsets, nullptr);
      } else {
        auto off = offsets;
        h = 1e-6;
        off[j - nw - nk] += h;
        rj = stack(base_cfg, off, nullptr);
      }
      J.col(static_cast<Eigen::Index>(j)) = (rj - r0) / h;
    } catch (const SimulationError& e) {
      error[j] = e.what();
    }
  });
  for (size_t j = 0; j < ncol; ++j)
    if (!error[j].empty()) {
      J.col(static_cast<Eigen::Index>(j)).setZero();
      failures.push_back({"reconstruct", column_name(j), error[j]});
    }
  return {r0, J, error, nw, ncol};
}

// Per coordinate (its windows are far less collinear with each other than with the other
// coordinates' windows in the same short phase): solve min |r0 + J_c x| by SVD over its
// windows and the calibration directions (rank-revealing: windows the data do not see get
// no force), standard errors from s^2 (J_c^T J_c)^-1.
void solve_coordinate(const Context& x, const Sensitivities& s, const std::vector<Window>& windows,
                      model::Coordinate coord, const std::vector<results::PhaseSpan>& phase_spans,
                      std::vector<ForceWindow>& forces) {
  const auto& [r0, J, error, nw, ncol] = s;
  std::vector<size_t> cols;
  for (size_t j = 0; j < nw; ++j)
    if (windows[j].coordinate == coord) cols.push_back(j);
  const size_t nc = cols.size();
  for (size_t j = nw; j < ncol; ++j) cols.push_back(j);
  Eigen::MatrixXd Jc(J.rows(), static_cast<Eigen::Index>(cols.size()));
  for (size_t k = 0; k < cols.size(); ++k)
    Jc.col(static_cast<Eigen::Index>(k)) = J.col(static_cast<Eigen::Index>(cols[k]));
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jc, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(1e-9);
  const Eigen::VectorXd u = -svd.solve(r0);
  const Eigen::VectorXd r1 = r0 + Jc * u;
  const double dof = std::max(1.0, static_cast<double>(r0.size()) - static_cast<double>(svd.rank()));
  const double s2 = r1.squaredNorm() / dof;
  const Eigen::VectorXd& sv = svd.singularValues();
  const Eigen::MatrixXd& V = svd.matrixV();
  x.say("  " + std::string(model::name(coord)) + " windows: cost " + short_number(0.5 * r0.squaredNorm()) + " -> " +
        short_number(0.5 * r1.squaredNorm()));
  for (size_t k = 0; k < nc; ++k) {
    const size_t j = cols[k];
    ForceWindow fw;
    fw.coordinate = coord;
    fw.phase = windows[j].phase;
    const bool seen = error[j].empty() && J.col(static_cast<Eigen::Index>(j)).norm() > 0.0;
    double var = 0.0;
    for (Eigen::Index i = 0; i < svd.rank(); ++i)
      var += V(static_cast<Eigen::Index>(k), i) * V(static_cast<Eigen::Index>(k), i) / (sv[i] * sv[i]);
    fw.force = seen ? u[static_cast<Eigen::Index>(k)] : 0.0;
    fw.se = seen ? std::sqrt(s2 * var) : std::numeric_limits<double>::infinity();
    fw.reduction = r0.squaredNorm() > 0.0 ? 1.0 - r1.squaredNorm() / r0.squaredNorm() : 0.0;
    for (const auto& span : phase_spans)
      if (span.phase == fw.phase) {
        fw.t0 = span.t0;
        fw.t1 = span.t1;
        fw.duration = span.t1 - span.t0;
      }
    fw.impulse = fw.force * fw.duration;
    forces.push_back(fw);
  }
}

}  // namespace

// Step 4: the missing generalized force, a constant force per coordinate x phase window, by
// linear least squares on the output sensitivities at the recalibrated point, together with
// the calibration directions (so that no force is credited with what the calibration
// parameters already explain). No derivative of the data is taken. A sensitivity that
// cannot be computed (the model fails there) is a Failure, its window gets no force.
std::vector<ForceWindow> reconstruct(const Context& x, const Recalibration& rc,
                                     const std::vector<results::PhaseSpan>& phase_spans,
                                     std::vector<Failure>& failures) {
  x.say("reconstructing the missing generalized force");
  const auto windows = all_windows();
  const Sensitivities s = sensitivities(x, rc, windows, failures);
  std::vector<ForceWindow> forces;
  for (const auto coord : model::all<model::Coordinate>()) solve_coordinate(x, s, windows, coord, phase_spans, forces);
  return forces;
}

}  // namespace recoil::analysis::detail
