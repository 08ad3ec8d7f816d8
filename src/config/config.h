// A validated pistol configuration (docs/interface.md, "Configuration (TOML)"): the model
// parameters plus the optional [limits], [study] and [report] settings, and where every
// value came from. Plain data, SI units throughout; filled by loader.h.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "common/limits.h"
#include "model/effects.h"
#include "model/params.h"

namespace recoil::config {

/// One design limit of [limits]: the run passes when the metric stays at or below it.
struct Limit {
  std::string metric;  ///< a summary.json metric name, e.g. "phi_max"
  double value = 0.0;  ///< upper limit, SI in the metric's dimension (rad, m, m/s, s, N, N m)
};

/// [study]: the report's parametric study.
struct Study {
  std::vector<double> P_max_scale{0.8, 1.0, 1.2};       ///< factors on breech.P_max (-)
  std::vector<double> k_values{500.0, 1000.0, 2000.0};  ///< recoil spring rates tried (N/m)
  int shots = 4;                                        ///< shots per study run (-)
  double interval = 0.25;                               ///< time between shots in a study run (s)
};

/// [report]: rendering and the slow-motion window of the firing cycle.
struct ReportSettings {
  int frames = 120;      ///< animation frames over [t_start, t_end] (-)
  int width = 1280;      ///< frame width (pixels)
  int height = 720;      ///< frame height (pixels)
  double t_start = 0.0;  ///< window start, time since the first shot (s)
  double t_end = 0.030;  ///< window end (s)
  double magnify = 1.0;  ///< magnification of the receiver motion in frames; 1 = real scale (-)
  double dt_out = 1e-5;  ///< output step of the report's time series (s)
};

/// One switched-on effect of [effects.<name>] (docs/diagnosis.md; the forms: model/effect_library.h).
/// An effect is on as soon as one of its parameters is given; the others take their defaults.
struct EffectSetting {
  std::string name;                      ///< library name, e.g. "rail_friction"
  std::map<std::string, double> params;  ///< parameters given (SI), by name
};

/// [montecarlo]: the design of `recoil montecarlo` (docs/montecarlo.md); its command-line options
/// override these. Distributions and correlations are parsed by analysis/montecarlo.h.
struct MonteCarloSettings {
  long long samples = 1000;        ///< number of samples (-)
  long long seed = 1;              ///< seed of the counter-based generator (-)
  std::string sampler = "random";  ///< "random", "lhs" or "sobol"
  std::string dist;                ///< one KEY=DIST per line or per ';', e.g. "spring.k=normal(1000 N/m, 40 N/m)"
  std::string correlation;         ///< one KEY1,KEY2=RHO per line or per ';'
};

/// Where a value came from.
enum class Origin {
  Default,  ///< the embedded default (reports/p64.toml)
  File,     ///< the configuration file
  Set,      ///< a --set override
};

/// "default", "file" or "set".
const char* to_string(Origin origin);

struct Provenance {
  Origin origin = Origin::Default;
  std::string where;  ///< "p64.toml:14", "--set pistol.m_s=0.25", or "" (built-in)
};

struct Config {
  std::string name;   ///< short identifier, used for the output directory
  std::string title;  ///< one-line human title
  model::Params params;
  std::vector<Limit> limits;  ///< in schema order (metric order of schema.cc), at most one per metric
  Study study;
  ReportSettings report;
  MonteCarloSettings montecarlo;
  std::vector<EffectSetting> effects;            ///< switched-on effects, in the order first given
  RunLimits run_limits;                          ///< [limits.run]: work and input sizes allowed (common/limits.h)
  std::map<std::string, Provenance> provenance;  ///< per key path ("pistol.m_s", "name")
  std::string source_path;                       ///< the file as given; "" for the embedded default
  std::string source_text;                       ///< raw TOML text (for hashing in reports)
  std::vector<std::string> sets;                 ///< the --set overrides applied, in order
};

/// The model a configuration describes: its parameters and the effects it switches on.
/// Throws InputError for an effect parameter out of its bounds.
model::Model build_model(const Config& c);

}  // namespace recoil::config
