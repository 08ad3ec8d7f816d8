// `recoil report [CONFIG...] [-o DIR] [--junit FILE] [--fail-on-limit] [--quiet]`: one report
// per configuration, then DIR/index.html over every report in DIR. Exit 3 when a design's run
// failed (its report is still written), 5 with --fail-on-limit when a limit failed, after
// every report is written.
#include <chrono>

#include "app/commands.h"
#include "app/limit_gate.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/output_plan.h"
#include "common/staged_dir.h"
#include "results/junit.h"

namespace recoil::app {

Command register_report(CLI::App& cli, const std::string& command_line) {
  struct Args {
    std::vector<std::string> configs;
    std::vector<std::string> sets;
    std::string out = "reports/out";
    LimitGate gate;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  auto* sub = cli.add_subcommand(
      "report",
      "write the engineering report (HTML, PDF, summary.json, time series, plots, frames) of each configuration");
  sub->add_option("configs", a->configs, "configuration TOML files (default: the embedded P-64)");
  sub->add_option("--set", a->sets, "override a key in every configuration: section.key=value (repeatable)");
  sub->add_option("-o,--output", a->out, "output directory; each report goes to <DIR>/<name>/ (default reports/out)");
  a->gate.add_options(sub, "one testsuite per configuration", "any design limit fails");
  sub->add_flag("-q,--quiet", a->quiet, "no progress lines on stderr");
  return {sub, [a, command_line] {
            // Load every configuration first: a bad one fails the command before anything is written.
            std::vector<config::Config> configs;
            if (a->configs.empty()) configs.push_back(load("", a->sets));
            for (const auto& path : a->configs) configs.push_back(load(path, a->sets));
            // Every output place before any work: a directory or file of the user's is refused now.
            check_unique_names(configs);
            files::OutputPlan plan;
            plan.collection(a->out, "-o");
            for (const auto& c : configs) plan.directory(a->out + "/" + c.name, "the report of '" + c.name + "'");
            plan.placed_file(a->out + "/index.html", "the index of the reports");
            a->gate.plan(plan);
            plan.check();
            files::make_collection(a->out);
            Progress progress("report", a->quiet);
            std::vector<results::JunitSuite> suites;
            bool failed_run = false;
            for (size_t i = 0; i < configs.size(); ++i) {
              const auto& c = configs[i];
              const auto t0 = std::chrono::steady_clock::now();
              progress.update("[" + std::to_string(i + 1) + "/" + std::to_string(configs.size()) + "] " + c.name);
              const results::Assessment as = write_report(c, a->out, command_line, &progress);
              const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
              suites.push_back({c.name, c.source_path, as, s});
              const std::string status(results::status_name(as.status));
              progress.line("[" + std::to_string(i + 1) + "/" + std::to_string(configs.size()) + "] wrote " + a->out +
                            "/" + c.name + "/index.html (" + status + ")");
              if (as.status == results::Status::FailedRun) {
                failed_run = true;
                // The failure is the finding: said even with --quiet, like any error.
                std::fprintf(stderr, "recoil: simulation failed: %s: %s (report written to %s/%s/)\n", c.name.c_str(),
                             as.error.c_str(), a->out.c_str(), c.name.c_str());
              }
            }
            write_report_index(a->out);
            std::string written = std::to_string(configs.size()) + (configs.size() == 1 ? " report" : " reports") +
                                  " and " + a->out + "/index.html";
            const int code = a->gate.finish(suites, failed_run ? 3 : 0, &written);
            progress.finish(written);
            return code;
          }};
}

}  // namespace recoil::app
