// recoil montecarlo [CONFIG] --samples N --dist KEY=DIST... [--corr K1,K2=RHO]... [--seed S]
//                   [--sampler random|lhs|sobol] [-j N] [--shard i/N] [-o DIR]
// Samples the configuration's keys from their distributions (analysis/montecarlo.h), runs every
// sample, and writes samples.csv, montecarlo.json, run.json and the report (index.html,
// report.pdf, plots/) into DIR, which appears whole or not at all. With --shard i/N only the
// i-th of N contiguous index ranges is run and DIR holds samples.csv and shard.json, for
// `recoil merge`. Under mpirun the sample indices of every window are split over the ranks
// and rank 0 writes; the files are byte-identical to a single-process run (docs/montecarlo.md).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <tuple>

#include "analysis/montecarlo.h"
#include "analysis/parallel.h"
#include "app/commands.h"
#include "app/limit_gate.h"
#include "app/montecarlo_files.h"
#include "app/mpi_world.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/limits.h"
#include "common/output_plan.h"
#include "common/staged_dir.h"
#include "common/text.h"
#include "config/schema.h"

namespace recoil::app {
namespace {

namespace amc = analysis::mc;

struct MonteCarloArgs {
  std::string config;
  std::vector<std::string> sets, dists, corrs;
  std::optional<double>
      samples;  // checked by make_study: an integer within montecarlo.samples' rule and max_mc_samples
  std::optional<long long> seed;
  std::optional<std::string> sampler;
  std::string shard;
  int jobs = 0;
  bool quiet = false;
  std::string out_dir = "montecarlo";
  std::string command;
  LimitGate gate;                                 ///< --junit, --fail-on-limit
  std::optional<double> max_failure_probability;  ///< --max-failure-probability P (implies --fail-on-limit)
};

// Lines of a [montecarlo] text key: one item per line or per ';', '#' starts a comment.
std::vector<std::string> items(const std::string& s) {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] {
    std::string t(text::trim(cur));
    if (const size_t hash = t.find('#'); hash != std::string::npos) t = std::string(text::trim(t.substr(0, hash)));
    if (!t.empty()) out.push_back(t);
    cur.clear();
  };
  for (char c : s) {
    if (c == '\n' || c == ';')
      flush();
    else
      cur += c;
  }
  flush();
  return out;
}

std::string where_of(const config::Config& c, const std::string& key) {
  const auto it = c.provenance.find(key);
  const std::string w = it == c.provenance.end() || it->second.where.empty() ? "" : it->second.where + ": ";
  return w + key + ": ";
}

// The study of the configuration's [montecarlo] section with the command line on top.
mc::Study make_study(const config::Config& c, const MonteCarloArgs& a) {
  mc::Study s;
  // The number of samples, before any work: an integer within the key's rule and the run limit.
  std::string name = where_of(c, "montecarlo.samples");  // "p.toml:3: montecarlo.samples: "
  name = a.samples ? "--samples" : name.substr(0, name.size() - 2);
  const double samples = a.samples ? *a.samples : static_cast<double>(c.montecarlo.samples);
  const config::Key& samples_key = *config::find_key_path("montecarlo.samples");
  if (!samples_key.rule.admits(samples))
    throw InputError(name + ": " + samples_key.rule.text() + ", got " + text::shortest(samples));
  enforce(name + " = " + text::shortest(samples), samples, "samples", "max_mc_samples", c.run_limits.max_mc_samples);
  s.samples = static_cast<std::uint64_t>(samples);
  s.seed = static_cast<std::uint64_t>(a.seed ? *a.seed : c.montecarlo.seed);
  s.sampler = a.sampler ? *a.sampler : c.montecarlo.sampler;
  amc::parse_sampler(s.sampler);
  std::vector<amc::Input> inputs;
  auto add = [&](const std::string& text, const std::string& where) {
    amc::Input in;
    try {
      in = amc::parse_input(text);
    } catch (const InputError& e) {
      throw InputError(where + e.what());
    }
    for (auto& old : inputs)
      if (old.key == in.key) {
        old = in;  // the command line replaces the file's distribution of a key
        return;
      }
    inputs.push_back(in);
  };
  for (const auto& t : items(c.montecarlo.dist)) add(t, where_of(c, "montecarlo.dist"));
  for (const auto& t : a.dists) add(t, "--dist: ");
  for (const auto& in : inputs) s.dists.push_back(in.key + "=" + in.text);
  auto add_corr = [&](const std::string& text, const std::string& where) {
    try {
      const auto cr = amc::parse_correlation(text);
      s.correlations.push_back(cr.a + "," + cr.b + "=" + text::shortest(cr.rho));
    } catch (const InputError& e) {
      throw InputError(where + e.what());
    }
  };
  for (const auto& t : items(c.montecarlo.correlation)) add_corr(t, where_of(c, "montecarlo.correlation"));
  for (const auto& t : a.corrs) add_corr(t, "--corr: ");
  s.limits = c.limits;
  const auto meta = run_meta(c, "");
  s.name = c.name;
  s.title = c.title;
  s.config = meta["config"];
  s.config_hash = meta["config_hash"];
  s.shots = c.params.shots;
  return s;
}

// The study's JUnit testsuite: a testcase per design limit and one for "any limit or a failed
// run", each passing while its estimated failure probability is at most P (--max-failure-
// probability, default 0: no sample may fail).
results::JunitSuite study_suite(const config::Config& base, const amc::Summary& s, double p_max) {
  results::Assessment as;
  auto check = [&](const std::string& what, const amc::LimitStats& l) {
    results::LimitCheck c;
    c.metric = "P(" + what + ")";  // a stable testcase name; the counts and intervals: montecarlo.json
    c.value = l.p;
    c.limit = p_max;
    c.pass = l.p <= p_max;
    as.limits.push_back(c);
  };
  for (const auto& l : s.limits) check(l.metric + " over its limit", l);
  check("any limit over or a failed run", s.any_limit);
  as.status = results::Status::Pass;
  for (const auto& c : as.limits)
    if (!c.pass) as.status = results::Status::Fail;
  return {base.name + " (montecarlo)", base.source_path, as, 0.0};
}

int montecarlo_run(const MonteCarloArgs& a, const MpiWorld& world) {
  namespace fs = std::filesystem;
  const auto wall0 = std::chrono::steady_clock::now();
  const config::Config base = load(a.config, a.sets);
  const mc::Study study = make_study(base, a);
  const amc::Design design = mc::design_of(study);
  int shard_index = 0, shard_count = 0;
  std::uint64_t first = 0, last = study.samples;
  if (!a.shard.empty())
    std::tie(first, last) = mc::shard_range(a.shard, study.samples, "samples", shard_index, shard_count);
  const bool root = world.rank() == 0;
  const int threads = analysis::thread_count(a.jobs);

  std::unique_ptr<files::StagedDirectory> out;
  std::ofstream csv;
  if (!a.shard.empty() && (a.gate.fail_on_limit || !a.gate.junit.empty() || a.max_failure_probability))
    throw InputError("--fail-on-limit, --max-failure-probability and --junit need the whole study, not --shard " +
                     text::echo(a.shard) + " (the probabilities are over every sample); run the study whole");
  if (root) {
    files::OutputPlan plan;
    plan.directory(a.out_dir, "-o");
    a.gate.plan(plan);
    plan.check();
    out = std::make_unique<files::StagedDirectory>(a.out_dir);
    csv.open(out->path("samples.csv"), std::ios::binary);
    if (!csv) throw OutputError("cannot write '" + out->path("samples.csv") + "'");
    csv << mc::csv_header(design) << "\n";
  }
  const bool progress = root && !a.quiet && isatty(STDERR_FILENO);
  const std::uint64_t window = 2048 * static_cast<std::uint64_t>(world.size());
  std::uint64_t failed = 0;
  for (std::uint64_t w = first; w < last; w += window) {
    const std::uint64_t n = std::min(window, last - w);
    const auto r = static_cast<std::uint64_t>(world.rank()), k = static_cast<std::uint64_t>(world.size());
    const std::uint64_t a0 = w + n * r / k, a1 = w + n * (r + 1) / k;
    std::string mine;
    amc::run_samples(
        design, base, build_model, a0, a1, threads,
        [&](std::vector<amc::Row>& rows) {
          for (const auto& row : rows) {
            mine += mc::csv_row(row);
            failed += row.ok ? 0 : 1;
          }
        },
        static_cast<std::size_t>(std::max<std::uint64_t>(1, a1 - a0)));
    const auto parts = world.gather(mine);
    if (root) {
      for (const auto& p : parts) csv << p;
      if (!csv) throw OutputError("cannot write '" + out->path("samples.csv") + "'");
      if (progress) {
        const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        const std::uint64_t done = w + n - first;
        std::fprintf(stderr, "\rrecoil: montecarlo %llu/%llu samples (%.0f/s)", static_cast<unsigned long long>(done),
                     static_cast<unsigned long long>(last - first), done / std::max(1e-9, t));
      }
    }
  }
  if (progress) std::fprintf(stderr, "\n");
  if (!root) return 0;
  csv.close();
  if (!csv) throw OutputError("cannot write '" + out->path("samples.csv") + "'");

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  mc::Json run = {{"command", a.command},
                  {"threads", threads},
                  {"mpi_ranks", world.size()},
                  {"first", first},
                  {"last", last},
                  {"wall_time_s", wall},
                  {"samples_per_s", static_cast<double>(last - first) / std::max(1e-9, wall)}};
  if (shard_count) {
    mc::Json shard = {{"study", mc::study_json(study)},
                      {"shard", {{"index", shard_index}, {"count", shard_count}, {"first", first}, {"last", last}}}};
    files::write_atomic(out->path("shard.json"), shard.dump(2) + "\n");
    files::write_atomic(out->path("run.json"), run.dump(2) + "\n");
    out->commit();
    if (!a.quiet)
      std::fprintf(stderr,
                   "recoil: montecarlo: shard %d/%d, samples %llu..%llu, %llu failed, %.1f s; merge with "
                   "'recoil merge'\n",
                   shard_index, shard_count, static_cast<unsigned long long>(first),
                   static_cast<unsigned long long>(last - 1), static_cast<unsigned long long>(failed), wall);
    return 0;
  }
  const amc::Summary s = mc::write_results(study, out->path(""), a.command);
  run["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  files::write_atomic(out->path("run.json"), run.dump(2) + "\n");
  out->commit();
  std::string written = a.out_dir;
  const int code = a.gate.finish({study_suite(base, s, a.max_failure_probability.value_or(0.0))}, 0, &written);
  if (!a.quiet)
    std::fprintf(stderr, "recoil: montecarlo: %llu samples (%llu failed) in %.1f s (%.0f samples/s); wrote %s\n",
                 static_cast<unsigned long long>(s.rows), static_cast<unsigned long long>(s.failed), wall,
                 static_cast<double>(s.rows) / std::max(1e-9, wall), written.c_str());
  if (code == 5)  // the gate's finding: said even with --quiet
    std::fprintf(stderr,
                 "recoil: montecarlo: failure probability %s (%llu of %llu samples over a limit or failed), more "
                 "than %s (--fail-on-limit)\n",
                 text::shortest(s.any_limit.p).c_str(), static_cast<unsigned long long>(s.any_limit.failures),
                 static_cast<unsigned long long>(s.any_limit.n),
                 text::shortest(a.max_failure_probability.value_or(0.0)).c_str());
  return code;
}

int montecarlo(const MonteCarloArgs& a) {
  MpiWorld world;
  return world.run([&] { return montecarlo_run(a, world); });
}

}  // namespace

Command register_montecarlo(CLI::App& cli, const std::string& command_line) {
  auto a = std::make_shared<MonteCarloArgs>();
  a->command = command_line;
  auto* sub = cli.add_subcommand(
      "montecarlo", "Monte Carlo over shooters, ammunition and tolerances: percentiles, limit-failure probabilities");
  sub->add_option("config", a->config, "configuration TOML (default: the embedded P-64)");
  sub->add_option("-n,--samples", a->samples,
                  "number of samples (default: [montecarlo] samples, 1000; at most limits.run.max_mc_samples)");
  sub->add_option("--dist", a->dists,
                  "KEY=DIST: normal(mean, sd), lognormal(median, gsd), uniform(lo, hi), triangular(lo, mode, hi); "
                  "units allowed, e.g. spring.k=normal(1000 N/m, 40 N/m) (repeatable)");
  sub->add_option("--corr", a->corrs, "KEY1,KEY2=RHO: correlation of the two inputs' normal scores (repeatable)");
  sub->add_option("--seed", a->seed, "seed (default: [montecarlo] seed, 1)")
      ->check(in_range(0, 9007199254740992.0, Low::Closed, Whole::Yes));
  sub->add_option("--sampler", a->sampler, "random, lhs or sobol (default: [montecarlo] sampler, random)");
  sub->add_option("--set", a->sets, "override a key: section.key=value (repeatable)");
  sub->add_option("-j,--jobs", a->jobs, "threads per process (default: all cores)")
      ->check(in_range(0, 256, Low::Closed, Whole::Yes));
  sub->add_option("--shard", a->shard, "run only shard i of N (1-based) and write a partial result for recoil merge");
  sub->add_flag("-q,--quiet", a->quiet, "no progress or summary line on stderr");
  sub->add_option("-o,--output", a->out_dir, "output directory (default ./montecarlo)");
  a->gate.add_options(sub, "one testsuite for the study, a testcase per limit's failure probability",
                      "the estimated probability of a sample over any limit or failing to run is more than "
                      "--max-failure-probability (default 0: any such sample)");
  sub->add_option("--max-failure-probability", a->max_failure_probability,
                  "the largest estimated failure probability the gate passes (implies --fail-on-limit; the "
                  "estimate k/n, its 95 % Wilson interval in montecarlo.json and the JUnit file)")
      ->type_name("P")
      ->check(in_range(0, 1));
  return {sub, [a] {
            if (a->max_failure_probability) a->gate.fail_on_limit = true;
            return montecarlo(*a);
          }};
}

}  // namespace recoil::app
