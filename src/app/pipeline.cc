#include "app/pipeline.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <iostream>

#include "common/error.h"
#include "common/files.h"
#include "common/hash.h"
#include "common/limits.h"
#include "common/output_plan.h"
#include "common/text.h"
#include "config/loader.h"
#include "config/measurement.h"
#include "model/effect_library.h"
#include "results/output.h"

namespace recoil::app {

void note_files(const std::vector<analysis::FileFit>& files) {
  for (const auto& f : files) {
    for (const auto& c : f.channels)
      if (!c.sigma_given)
        std::fprintf(stderr, "recoil: note: %s: no '# sigma.%s', using 1 %% of the channel's range: %s\n",
                     f.name.c_str(), c.channel.c_str(), text::shortest(c.sigma).c_str());
    if (f.shots > f.configured_shots)
      std::fprintf(stderr,
                   "recoil: note: %s spans %d shots of the series, more than series.shots = %d: the series is taken "
                   "to continue (a file declares its own with '# set: series.shots=N')\n",
                   f.name.c_str(), f.shots, f.configured_shots);
  }
}

namespace {

// '-' names stdout where a file is written; where one is read it is refused by name (input files
// are regular files, docs/limits.md), with what to do instead.
void refuse_stdin(const std::string& path, const std::string& what) {
  if (path == "-")
    throw InputError("'-' as " + what +
                     ": standard input is not read (an input must be a regular file, "
                     "docs/limits.md); save it to a file and name that");
}

}  // namespace

config::Config load(const std::string& path, const std::vector<std::string>& sets) {
  refuse_stdin(path, "a configuration");
  return path.empty() ? config::load_default(sets) : config::load_config(path, sets);
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  for (size_t start = 0;;) {
    const size_t end = s.find(',', start);
    out.push_back(s.substr(start, end - start));
    if (end == std::string::npos) return out;
    start = end + 1;
  }
}

// Each file is its own experiment: the base configuration with the file's "# set:" lines (a file
// whose slower sensors leave cells empty is one experiment per time axis, see by_time_axis).
std::vector<analysis::Experiment> load_experiments(const std::string& config_path, const std::vector<std::string>& sets,
                                                   const std::vector<std::string>& paths) {
  std::vector<analysis::Experiment> experiments;
  for (const auto& path : paths) {
    refuse_stdin(path, "a measurement file");
    config::Measurement m = config::read_measurement(path);
    auto all = sets;
    all.insert(all.end(), m.sets.begin(), m.sets.end());
    config::Config c;
    try {
      c = load(config_path, all);
    } catch (const InputError& e) {
      throw InputError(path + ": in its '# set:' lines: " + e.what());
    }
    for (auto& part : m.by_time_axis()) experiments.push_back({c, std::move(part)});
  }
  return experiments;
}

Run run(const config::Config& c, const sim::Options& o) {
  Run r{c, sim::simulate(build_model(c), o), {}, std::nullopt};
  r.metrics = results::compute_metrics(c.params, r.result);
  if (source_date_epoch()) r.result.stats.wall_time_s = 0;  // reproducible output: no clock in it
  return r;
}

std::optional<std::time_t> source_date_epoch() {
  const char* v = std::getenv("SOURCE_DATE_EPOCH");
  if (!v || !*v) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const long long t = std::strtoll(v, &end, 10);
  if (errno || *end || t < 0)
    throw InputError("SOURCE_DATE_EPOCH: must be whole seconds since 1970, got '" + text::echo(v) + "'");
  return static_cast<std::time_t>(t);
}

Run run_to_failure(const config::Config& c, const sim::Options& o) {
  try {
    return run(c, o);
  } catch (const sim::RunFailure& f) {
    if (f.partial->samples.size() < 2 || f.partial->shots.empty()) throw;
    Run r{c, *f.partial, {}, f};
    r.metrics = results::compute_metrics(c.params, r.result);
    return r;
  }
}

std::vector<results::Limit> limits_of(const config::Config& c) {
  std::vector<results::Limit> out;
  for (const auto& l : c.limits) out.push_back({l.metric, l.value, results::LimitKind::Max});
  return out;
}

void check_unique_names(const std::vector<config::Config>& configs) {
  auto where = [](const config::Config& c) {
    return c.source_path.empty() ? std::string("the embedded default") : "'" + c.source_path + "'";
  };
  for (size_t i = 0; i < configs.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (configs[i].name == configs[j].name)
        throw InputError("two configurations are named '" + configs[i].name + "': " + where(configs[j]) + " and " +
                         where(configs[i]) + " (their reports would overwrite each other; give each its own name)");
}

std::string today_utc() {
  const std::time_t now = source_date_epoch().value_or(std::time(nullptr));
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[16];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", &tm);
  return buf;
}

nlohmann::ordered_json run_meta(const config::Config& c, const std::string& command) {
  std::string identity = c.source_text;
  for (const auto& s : c.sets) identity += "\n--set " + s;
  return {{"name", c.name},
          {"title", c.title},
          {"version", RECOIL_VERSION},
          {"config", c.source_path.empty() ? "(embedded default)" : c.source_path},
          {"config_hash", content_hash(identity)},
          {"command", command}};
}

Run simulate_run(const SimulateArgs& a, std::string_view dt_out_name) {
  auto sets = a.sets;
  if (a.shots) sets.push_back("series.shots=" + std::to_string(*a.shots));
  const auto cfg = load(a.config, sets);
  config::check_output_size(cfg, a.dt_out, dt_out_name);
  {
    files::OutputPlan plan;
    plan.file(a.csv_path.empty() ? "-" : a.csv_path,
              a.csv_path.empty() ? "the time series, on stdout without -o" : "-o");
    if (!a.summary_path.empty()) plan.file(a.summary_path, "--summary");
    plan.check();
  }
  sim::Options o;
  o.dt_out = a.dt_out;
  Building b("the simulated time series");
  return run(cfg, o);
}

int simulate(const SimulateArgs& a) {
  const Run r = simulate_run(a, "--dt-out");
  const config::Config& cfg = r.config;
  // A file name ending in .npy: the NumPy array (full precision, no text to format); else CSV.
  const bool npy = a.csv_path.ends_with(".npy");
  Building b(npy ? "the time-series .npy array" : "the time-series CSV");
  const std::string csv =
      npy ? results::timeseries_npy(cfg.params, r.result) : results::timeseries_csv(cfg.params, r.result);
  // Both files written before either is put in place: a failure of one (a full disk, a missing
  // directory) leaves the earlier version of both as it was. The summary first: if it cannot be
  // written, nothing has gone to stdout yet.
  files::OutputFiles outputs;
  if (!a.summary_path.empty())
    outputs.add(a.summary_path,
                results::summary_json(cfg.params, r.result, r.metrics, run_meta(cfg, a.command)).dump(2) + "\n");
  // "-" and /dev/stdout as stdout, with the same check of the write as no -o.
  const bool to_stdout = a.csv_path.empty() || files::is_stdout(a.csv_path);
  if (!to_stdout) outputs.add(a.csv_path, csv);
  if (to_stdout) {
    // A full disk, /dev/full or a closed stdout is an output failure, not a silent exit 0.
    errno = 0;
    const size_t written = std::fwrite(csv.data(), 1, csv.size(), stdout);
    if (written != csv.size() || std::fflush(stdout) != 0 || std::ferror(stdout))
      throw OutputError(std::string("cannot write the time series to stdout: ") +
                        (errno ? std::strerror(errno) : "write failed"));
  }
  outputs.commit();
  return 0;
}

}  // namespace recoil::app
