// Work-precision table of the simulation core (README, "Measured figures": accuracy goal 1e-6 of range).
//
// For rtol = atol = 1e-4 ... 1e-11 (atol as a fraction of each coordinate's scale, as in
// model::Params), one run of the default configuration on the 1e-5 s output grid is compared
// with a reference run at rtol = atol = 1e-12: for every output channel (phi, x_r, y_r, s, x_s,
// y_s, dphi, dx_r, dy_r, ds, F_h, F_v, M_h) the largest |difference| over the grid, divided by
// the channel's range in the reference run. Grid samples whose mode (locked / free) differs
// between the two runs are skipped: they lie within the lock-up time error of the jump, where
// the two runs are on different sides of the discontinuity (as in tests/sim/sim_test.cc,
// Accuracy). Also reported: RHS evaluations, accepted and rejected steps, median wall time.
//
// Usage: recoil_work_precision [--shots N] [--p64 reports/p64.toml]
// Prints a markdown table and whether the default tolerance meets "every channel within 1e-6
// of its range". Exit 0 if it does, 1 if not.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "model/params.h"
#include "sim/simulator.h"

#ifndef RECOIL_SOURCE_DIR
#define RECOIL_SOURCE_DIR "."
#endif

namespace {

using recoil::model::Params;
namespace sim = recoil::sim;

constexpr int kChannels = 13;
constexpr std::array<const char*, kChannels> kNames{"phi",  "x_r",  "y_r", "s",   "x_s", "y_s", "dphi",
                                                    "dx_r", "dy_r", "ds",  "F_h", "F_v", "M_h"};

std::array<double, kChannels> channels(const Params& p, const sim::State& x) {
  const auto d = sim::derive(p, x);
  return {x[0], x[1], x[2], x[3], d.x_s, d.y_s, x[4], x[5], x[6], x[7], d.F_h, d.F_v, d.M_h};
}

struct Row {
  double tol = 0;
  bool ok = false;
  std::string failure;
  long rhs = 0, steps = 0, rejected = 0;
  double wall_ms = 0;
  std::array<double, kChannels> err{};
  size_t skipped = 0;
  double worst() const { return *std::max_element(err.begin(), err.end()); }
  int worst_channel() const { return static_cast<int>(std::max_element(err.begin(), err.end()) - err.begin()); }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// rtol and atol of the [solver] section of a TOML file (plain "key = number" lines);
// negative when absent.
std::pair<double, double> solver_tolerances(const std::string& path) {
  std::ifstream in(path);
  std::string line, section;
  double rtol = -1, atol = -1;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    line.erase(0, line.find_first_not_of(" \t"));
    if (line.empty()) continue;
    if (line[0] == '[') {
      section = line.substr(1, line.find(']') - 1);
      continue;
    }
    if (section != "solver") continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    std::string key = line.substr(0, eq);
    key.erase(key.find_last_not_of(" \t") + 1);
    const double v = std::strtod(line.c_str() + eq + 1, nullptr);
    if (key == "rtol") rtol = v;
    if (key == "atol") atol = v;
  }
  return {rtol, atol};
}

Row measure(const Params& base, double rtol, double atol, const sim::Result& ref,
            const std::array<double, kChannels>& range) {
  Row row;
  row.tol = rtol;
  Params p = base;
  p.rtol = rtol;
  p.atol = atol;
  sim::Result r;
  std::vector<double> walls;
  double total = 0;
  try {
    // At least 5 runs and about 0.3 s of timing per row; the first run is the one compared.
    for (int i = 0; i < 5 || (total < 0.3 && i < 200); ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      auto ri = sim::simulate(p);
      const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      walls.push_back(w);
      total += w;
      if (i == 0) r = std::move(ri);
    }
  } catch (const std::exception& e) {
    row.failure = e.what();
    return row;
  }
  row.ok = true;
  row.wall_ms = 1e3 * median(walls);
  row.rhs = r.stats.rhs_evaluations;
  row.steps = r.stats.steps;
  row.rejected = r.stats.rejected;
  if (r.samples.size() != ref.samples.size()) {
    row.ok = false;
    row.failure =
        "grid has " + std::to_string(r.samples.size()) + " samples, reference " + std::to_string(ref.samples.size());
    return row;
  }
  for (size_t i = 0; i < ref.samples.size(); ++i) {
    if (r.samples[i].free != ref.samples[i].free) {
      ++row.skipped;
      continue;
    }
    const auto a = channels(p, r.samples[i].x), b = channels(p, ref.samples[i].x);
    for (int c = 0; c < kChannels; ++c) row.err[c] = std::max(row.err[c], std::abs(a[c] - b[c]) / range[c]);
  }
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  int shots = 1;
  std::string p64 = std::string(RECOIL_SOURCE_DIR) + "/reports/p64.toml";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--shots" && i + 1 < argc) {
      shots = std::atoi(argv[++i]);
    } else if (a == "--p64" && i + 1 < argc) {
      p64 = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s [--shots N] [--p64 FILE]\n", argv[0]);
      return 2;
    }
  }
  const double kLimit = 1e-6;
  Params base;
  base.shots = shots;

  // Default tolerance: model::Params, cross-checked with reports/p64.toml [solver].
  const double def_rtol = base.rtol, def_atol = base.atol;
  const auto [toml_rtol, toml_atol] = solver_tolerances(p64);
  std::string def_note = "model::Params";
  if (toml_rtol > 0 || toml_atol > 0) {
    if ((toml_rtol < 0 || toml_rtol == def_rtol) && (toml_atol < 0 || toml_atol == def_atol))
      def_note += " = " + p64 + " [solver]";
    else
      std::printf("warning: %s [solver] rtol = %g, atol = %g differ from model::Params (%g, %g)\n\n", p64.c_str(),
                  toml_rtol, toml_atol, def_rtol, def_atol);
  }

  Params pref = base;
  pref.rtol = pref.atol = 1e-12;
  sim::Result ref;
  try {
    ref = sim::simulate(pref);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: reference run at rtol = atol = 1e-12 failed: %s\n", e.what());
    return 3;
  }
  std::array<double, kChannels> lo, hi, range;
  lo.fill(1e300);
  hi.fill(-1e300);
  for (const auto& s : ref.samples) {
    const auto v = channels(pref, s.x);
    for (int c = 0; c < kChannels; ++c) {
      lo[c] = std::min(lo[c], v[c]);
      hi[c] = std::max(hi[c], v[c]);
    }
  }
  for (int c = 0; c < kChannels; ++c) range[c] = hi[c] > lo[c] ? hi[c] - lo[c] : 1.0;

  std::printf(
      "Work-precision of the default configuration (%d shot%s, %.3g s, 1e-5 s grid, %zu samples);\n"
      "error = max |x - x_ref| / range(x_ref) per channel, reference rtol = atol = 1e-12 "
      "(%ld RHS evaluations, %ld steps).\n\n",
      shots, shots == 1 ? "" : "s", shots * base.interval, ref.samples.size(), ref.stats.rhs_evaluations,
      ref.stats.steps);
  std::printf("| rtol = atol | RHS evals | steps | rejected | wall ms (median) |");
  for (const char* n : kNames) std::printf(" %s |", n);
  std::printf(" worst | skipped |\n|---:|---:|---:|---:|---:|");
  for (int c = 0; c < kChannels; ++c) std::printf("---:|");
  std::printf("---|---:|\n");

  std::vector<double> tols;
  for (int e = 4; e <= 11; ++e) tols.push_back(std::pow(10.0, -e));
  const bool default_in_table = def_rtol == def_atol && std::any_of(tols.begin(), tols.end(), [&](double t) {
                                  return std::abs(t - def_rtol) < 1e-6 * def_rtol;
                                });
  Row def_row;
  auto print = [&](const Row& row, const char* label) {
    if (!row.ok) {
      std::printf("| %s | failed: %s |\n", label, row.failure.c_str());
      return;
    }
    std::printf("| %s | %ld | %ld | %ld | %.3f |", label, row.rhs, row.steps, row.rejected, row.wall_ms);
    for (int c = 0; c < kChannels; ++c) std::printf(" %.1e |", row.err[c]);
    std::printf(" %.1e (%s) | %zu |\n", row.worst(), kNames[row.worst_channel()], row.skipped);
  };
  for (double t : tols) {
    const Row row = measure(base, t, t, ref, range);
    char label[32];
    const bool is_default = default_in_table && std::abs(t - def_rtol) < 1e-6 * def_rtol;
    std::snprintf(label, sizeof label, is_default ? "**%.0e** (default)" : "%.0e", t);
    print(row, label);
    if (is_default) def_row = row;
  }
  if (!default_in_table) {
    def_row = measure(base, def_rtol, def_atol, ref, range);
    char label[64];
    std::snprintf(label, sizeof label, "**%.0e / %.0e** (default)", def_rtol, def_atol);
    print(def_row, label);
  }

  std::printf("\nDefault tolerance (%s): rtol = %g, atol = %g: ", def_note.c_str(), def_rtol, def_atol);
  if (!def_row.ok) {
    std::printf("the run failed (%s).\n", def_row.failure.c_str());
    return 1;
  }
  const bool meets = def_row.worst() < kLimit;
  std::printf("worst channel %s at %.2e of its range: %s the goal \"every channel within %g of its range\".\n",
              kNames[def_row.worst_channel()], def_row.worst(), meets ? "MEETS" : "MISSES", kLimit);
  return meets ? 0 : 1;
}
