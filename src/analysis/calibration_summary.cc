// The summaries of a fitted point: per file and channel, pooled per channel, per channel x phase
// (the misfit test), and the fitted model on the simulator's grid for the plots.
#include "analysis/calibration_fit.h"

#include <cmath>

#include "common/error.h"
#include "model/channels.h"
#include "results/phases.h"

namespace recoil::analysis::calibration {

void Fit::summarise(const VectorXd& u, const VectorXd& r, CalibrationResult& out) const {
  std::vector<std::string> all;
  for (const auto& e : e_) all.insert(all.end(), e.data.channels.begin(), e.data.channels.end());
  const std::vector<std::string> pooled = model::ordered_channels(all);
  std::vector<double> pooled_sum(pooled.size(), 0.0);
  constexpr auto phases = model::all<model::Phase>();
  std::vector<double> cell_chi2(pooled.size() * phases.size(), 0.0);
  std::vector<size_t> cell_n(cell_chi2.size(), 0);
  std::vector<size_t> pooled_n(pooled_sum.size(), 0);
  std::vector<bool> pooled_given(pooled_sum.size(), true);
  double total = 0.0;
  for (size_t f = 0; f < e_.size(); ++f) {
    const auto& d = e_[f].data;
    FileFit ff;
    ff.name = d.name;
    double file_sum = 0.0;
    size_t file_n = 0;
    Eigen::Index k = static_cast<Eigen::Index>(offsets_[f]);
    for (size_t c = 0; c < d.channels.size(); ++c) {
      const auto n = static_cast<Eigen::Index>(d.t.size());
      const double sum = r.segment(k, n).squaredNorm();
      k += n;
      ff.channels.push_back({d.channels[c], std::sqrt(sum / n), d.t.size(), w_[f].sigma[c], w_[f].given[c]});
      file_sum += sum;
      file_n += d.t.size();
      for (size_t q = 0; q < pooled_sum.size(); ++q)
        if (pooled[q] == d.channels[c]) {
          pooled_sum[q] += sum;
          pooled_n[q] += d.t.size();
          pooled_given[q] = pooled_given[q] && w_[f].given[c];
        }
    }
    ff.nrmse = std::sqrt(file_sum / static_cast<double>(file_n));
    total += file_sum;
    if (o_.fit_time_offset) ff.time_offset = offset_at(f, u);
    ff.configured_shots = e_[f].config.params.shots;
    ff.shots = shots_spanned(e_[f].config.params, d);

    // The fitted model on the simulator's grid, for the fit plot.
    try {
      const Observation obs = observe_at(f, u, true);
      for (double t : obs.trace_t) ff.model_t.push_back(t - offset_at(f, u));  // on the data's clock
      ff.model_values = obs.trace;
      for (const auto& ev : obs.result.events)
        if (ev.type == model::EventType::bullet_exit) ff.bullet_exits.push_back(ev.t - offset_at(f, u));
      // chi-square per channel x phase (phases from the fitted run's own events)
      const std::vector<model::Phase> phase_of = sample_phases(f, obs, u);
      Eigen::Index k0 = static_cast<Eigen::Index>(offsets_[f]);
      for (size_t c = 0; c < d.channels.size(); ++c) {
        size_t row = 0;
        while (row < pooled.size() && pooled[row] != d.channels[c]) ++row;
        for (size_t i = 0; i < d.t.size(); ++i, ++k0) {
          if (row == pooled.size()) continue;
          cell_chi2[row * phases.size() + model::index(phase_of[i])] += r[k0] * r[k0];
          cell_n[row * phases.size() + model::index(phase_of[i])] += 1;
        }
      }
    } catch (const SimulationError& e) {
      ff.model_t.clear();
      ff.model_values.clear();
      ff.bullet_exits.clear();
      ff.model_error = e.what();
    }
    out.files.push_back(std::move(ff));
  }
  for (size_t q = 0; q < pooled_sum.size(); ++q)
    if (pooled_n[q] > 0)
      out.channels.push_back(
          {pooled[q], std::sqrt(pooled_sum[q] / static_cast<double>(pooled_n[q])), pooled_n[q], 0.0, pooled_given[q]});
  out.nrmse = std::sqrt(total / static_cast<double>(m_));
  out.noise_known = true;
  for (const auto& w : w_)
    for (bool g : w.given) out.noise_known = out.noise_known && g;
  for (size_t q = 0; q < cell_chi2.size(); ++q) {
    if (cell_n[q] == 0) continue;
    PhaseCell cell;
    cell.channel = pooled[q / phases.size()];
    cell.phase = phases[q % phases.size()];
    cell.n = cell_n[q];
    cell.chi2 = cell_chi2[q];
    const double n = static_cast<double>(cell.n);
    cell.nrmse = std::sqrt(cell.chi2 / n);
    cell.z = (cell.chi2 - n) / std::sqrt(2.0 * n);
    cell.misfit = out.noise_known && cell.z > o_.misfit_z && cell.nrmse > o_.misfit_nrmse;
    out.misfit = out.misfit || cell.misfit;
    out.cells.push_back(std::move(cell));
  }
}

}  // namespace recoil::analysis::calibration
