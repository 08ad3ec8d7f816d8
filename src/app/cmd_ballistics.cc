// recoil ballistics [CONFIG] [--set K=V]... [--rtol R] [--dt-out S] [-o DIR]
// The fixed-breech interior ballistics of the configuration's [ballistics] section
// (sim/ballistics.h, docs/model.md): the proof-barrel figures on stdout, ballistics.json and
// ballistics.csv (t, p, p_b, p_s, v, l, psi) in DIR.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "app/commands.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/output_plan.h"
#include "common/staged_dir.h"
#include "common/text.h"
#include "results/ballistics.h"
#include "sim/ballistics.h"

namespace recoil::app {
namespace {

struct BallisticsArgs {
  std::string config;
  std::vector<std::string> sets;
  double rtol = 1e-12;
  double dt_out = 1e-6;
  std::string out_dir = "ballistics";
  std::string command;
};

int ballistics(const BallisticsArgs& a) {
  files::OutputPlan().directory(a.out_dir, "-o").check();
  const auto [cfg, r] = ballistics_run(a.config, a.sets, a.rtol, a.dt_out);
  files::StagedDirectory out(a.out_dir);
  files::write_atomic(out.path("ballistics.json"),
                      results::ballistics_json(cfg.params.ballistics, r, run_meta(cfg, a.command)).dump(2) + "\n");
  files::write_atomic(out.path("ballistics.csv"), results::ballistics_csv(r));
  out.commit();
  const std::string table = results::ballistics_table(cfg.params.ballistics, r);
  errno = 0;
  if (std::fwrite(table.data(), 1, table.size(), stdout) != table.size() || std::fflush(stdout) != 0)
    throw OutputError(std::string("cannot write the table to stdout: ") +
                      (errno ? std::strerror(errno) : "write failed"));
  return 0;
}

}  // namespace

BallisticsRun ballistics_run(const std::string& config, const std::vector<std::string>& sets, double rtol,
                             double dt_out) {
  BallisticsRun run{load(config, sets), {}};
  // One sample per dt_out up to exit, which comes within a few ms for any load worth the name; a
  // tiny step must not fill the memory (10 ms of samples against limits.run.max_samples).
  const double limit = run.config.run_limits.max_samples;
  if (dt_out > 0.0 && 1e-2 / dt_out > limit)
    throw InputError("dt_out: " + text::shortest(dt_out) + " s would give up to " + text::shortest(1e-2 / dt_out) +
                     " samples in 10 ms, more than limits.run.max_samples (" + text::shortest(limit) +
                     "); raise the step or --max-samples");
  sim::BallisticsOptions o;
  o.rtol = rtol;
  o.dt_out = dt_out;
  run.result = sim::solve_fixed_breech(run.config.params.ballistics, o);
  return run;
}

Command register_ballistics(CLI::App& cli, const std::string& command_line) {
  auto a = std::make_shared<BallisticsArgs>();
  a->command = command_line;
  auto* sub = cli.add_subcommand(
      "ballistics",
      "fixed-breech interior ballistics of the [ballistics] section: v_e, t_e, peak pressures, burnout; "
      "ballistics.json and ballistics.csv in -o");
  sub->add_option("config", a->config, "configuration TOML (default: the embedded P-64 with its 9x18 load)");
  sub->add_option("--set", a->sets, "override a key: section.key=value (repeatable)");
  sub->add_option("--rtol", a->rtol, "relative tolerance of the integration; default 1e-12")
      ->check(in_range(1e-14, 1e-4));
  sub->add_option("--dt-out", a->dt_out, "output step of ballistics.csv (s); default 1e-6; 0: the exit only")
      ->check(in_range(0, 1e-3, Low::Closed, Whole::No, "s"));
  sub->add_option("-o,--output", a->out_dir, "output directory; default ballistics");
  return {sub, [a] { return ballistics(*a); }};
}

}  // namespace recoil::app
