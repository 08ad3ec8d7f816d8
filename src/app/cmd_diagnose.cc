// recoil diagnose CONFIG --data FILE.csv [--data ...] [--holdout FILE.csv ...] [-o DIR]
// The sim-to-real gap diagnosis (analysis/diagnose.h, docs/diagnosis.md): where the gap lies, which
// effect of the library causes it, how far it shrinks on held-out data. Writes
// diagnosis.json, index.html, report.pdf and plots/ to DIR, which appears whole. Every
// verdict (no_gap ... not_explained) is a successful run: exit 0.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "analysis/diagnose.h"
#include "app/commands.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/output_plan.h"
#include "common/staged_dir.h"
#include "common/text.h"
#include "config/schema.h"
#include "model/effect_library.h"
#include "report/diagnosis.h"

namespace recoil::app {
namespace {

struct DiagnoseArgs {
  std::string config;
  std::vector<std::string> data, holdout, sets;
  std::string candidates;  // "a,b,..."; empty: the whole library
  int refit = 8;
  std::string kinds = "effect,parameter,sensor";  // which kinds of cause are candidates
  int jobs = 0;
  int max_iterations = 25;
  double budget = 600;  // s
  std::string out_dir = "diagnosis";
  std::string command;
  bool quiet = false;
};

// A file given both to fit and to score would score a model on its own fitting data.
void check_disjoint(const std::vector<std::string>& data, const std::vector<std::string>& holdout) {
  namespace fs = std::filesystem;
  for (const auto& h : holdout)
    for (const auto& f : data) {
      std::error_code ec;
      if (h == f || fs::equivalent(h, f, ec))
        throw InputError(h + ": given both as --data and as --holdout; a held-out file must not be fitted");
    }
}

std::vector<std::string> candidate_names(const std::string& list) {
  std::vector<std::string> out;
  for (const auto& name : split_list(list)) {
    if (name.empty()) throw InputError("--candidates: empty name in '" + text::echo(list) + "'");
    out.push_back(model::effect_spec(name).name);  // throws InputError with the nearest name
  }
  return out;
}

int diagnose(const DiagnoseArgs& a) {
  check_disjoint(a.data, a.holdout);
  const config::Config base = load(a.config, a.sets);
  const std::vector<analysis::Experiment> fit = load_experiments(a.config, a.sets, a.data);
  const std::vector<analysis::Experiment> holdout = load_experiments(a.config, a.sets, a.holdout);
  // The output's place first: an unwritable one, or one holding an input, fails now, not after
  // the diagnosis.
  files::OutputPlan().directory(a.out_dir, "-o").check();
  files::StagedDirectory out(a.out_dir);

  analysis::DiagnoseOptions o;
  o.build_model = build_model;
  if (!a.candidates.empty()) o.candidates = candidate_names(a.candidates);
  o.refit = a.refit;
  {
    const auto kinds = split_list(a.kinds);
    for (const auto& k : kinds)
      if (k != "effect" && k != "parameter" && k != "sensor")
        throw InputError("--kinds: '" + text::echo(k) + "' is not one of effect, parameter, sensor");
    const auto has = [&](const char* k) { return std::find(kinds.begin(), kinds.end(), k) != kinds.end(); };
    o.parameters = has("parameter");
    o.sensors = has("sensor");
    o.effects = has("effect");
  }
  o.max_iterations = a.max_iterations;
  o.wall_budget_s = a.budget;
  o.threads = a.jobs;
  Progress progress("diagnose", a.quiet);
  o.progress = [&](const std::string& stage) { progress.update(stage); };

  const analysis::Diagnosis d = analysis::diagnose(fit, holdout, o);
  note_files(d.calibration.files);

  if (d.budget.stopped) std::fprintf(stderr, "recoil: note: %s\n", report::budget_sentence(d).c_str());
  write_diagnosis({&d, &base, &fit, &holdout, o.thresholds, a.command, today_utc()}, out);
  progress.finish(a.out_dir + "/ (diagnosis.json, index.html, report.pdf)");
  // The answer on stdout: the verdict sentence and where the report is.
  std::printf("%s\nrecoil: diagnosis written to %s/ (index.html, report.pdf, diagnosis.json)\n",
              report::verdict_sentence(d).c_str(), a.out_dir.c_str());
  if (std::fflush(stdout) != 0) throw OutputError("cannot write to stdout");
  return 0;
}

}  // namespace

Command register_diagnose(CLI::App& cli, const std::string& command_line) {
  auto a = std::make_shared<DiagnoseArgs>();
  a->command = command_line;
  auto* sub = cli.add_subcommand(
      "diagnose",
      "diagnose the sim-to-real gap: where it lies (channel x phase), which unmodelled effect of the library "
      "causes it, and how far adding it shrinks the gap on held-out files");
  sub->footer(
      "Writes DIR/diagnosis.json, DIR/index.html, DIR/report.pdf and DIR/plots/. Each measurement file is one "
      "experiment: CONFIG with --set, then the file's own '# set:' lines. The verdict is one of attributed, "
      "ambiguous, partial, not_explained, no_gap; every verdict exits 0. Without --holdout the candidates are "
      "scored on the fitting files (in-sample, said so in the report).\n"
      "Candidates: " +
      [] {
        std::string s;
        for (const auto& n : model::effect_names()) s += (s.empty() ? "" : ", ") + n;
        return s;
      }() +
      ".\nExit codes: 0 ok, 2 bad input, 3 simulation failure, 4 output failure.");
  sub->add_option("config", a->config, "configuration TOML of the nominal model (the calibration's start point)")
      ->required();
  sub->add_option("--data", a->data,
                  "measurement file to fit (CSV; format: docs/measurement-files.md); repeat to fit several jointly")
      ->required();
  sub->add_option("--holdout", a->holdout,
                  "measurement file to score on, never fitted (e.g. another load or spring); repeatable");
  sub->add_option("--set", a->sets, "override a key: section.key=value (repeatable)");
  sub->add_option("--candidates", a->candidates, "library effects to consider, comma-separated (default: all)");
  sub->add_option("--kinds", a->kinds,
                  "kinds of cause to consider, comma-separated among effect, parameter, sensor (default: all)");
  sub->add_option("--refit", a->refit, "how many screened candidates are refitted jointly (default 8)")
      ->check(in_range(1, 64, Low::Closed, Whole::Yes));
  sub->add_option("--max-iterations", a->max_iterations, "Levenberg-Marquardt iterations of each fit (default 25)")
      ->check(in_range(1, 10000, Low::Closed, Whole::Yes));
  sub->add_option("--budget", a->budget,
                  "wall-time budget in seconds (default 600): then the candidates not yet tried are left out, listed, "
                  "and the verdict is marked provisional")
      ->check(in_range(0, kMaxBudgetS, Low::Open, Whole::No, "s"));
  sub->add_option("-j,--jobs", a->jobs, "threads (default: all cores)")
      ->check(in_range(0, 256, Low::Closed, Whole::Yes));
  sub->add_option("-o,--output", a->out_dir, "output directory (default ./diagnosis)");
  sub->add_flag("-q,--quiet", a->quiet, "no progress lines on stderr");
  return {sub, [a] { return diagnose(*a); }};
}

}  // namespace recoil::app
