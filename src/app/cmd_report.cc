#include <unistd.h>
#include <chrono>
#include <cstdio>

#include "app/commands.h"
#include "app/pipeline.h"
#include "common/staged_dir.h"

namespace recoil::app {

Command register_report(CLI::App& cli, const std::string& command_line) {
  struct Args {
    std::vector<std::string> configs;
    std::vector<std::string> sets;
    std::string out = "reports/out";
  };
  auto a = std::make_shared<Args>();
  auto* sub = cli.add_subcommand(
      "report",
      "write the engineering report (HTML, PDF, summary.json, time series, plots, frames) of each configuration");
  sub->add_option("configs", a->configs, "configuration TOML files (default: the embedded P-64)");
  sub->add_option("--set", a->sets, "override a key in every configuration: section.key=value (repeatable)");
  sub->add_option("-o,--output", a->out, "output directory; each report goes to <DIR>/<name>/ (default reports/out)");
  return {sub, [a, command_line] {
            // Load every configuration first: a bad one fails the command before anything is written.
            std::vector<config::Config> configs;
            if (a->configs.empty()) configs.push_back(load("", a->sets));
            for (const auto& path : a->configs) configs.push_back(load(path, a->sets));
            // Every output place before any work: a directory of the user's is refused now.
            for (const auto& c : configs) files::check_replaceable(a->out + "/" + c.name);
            const bool tty = ::isatty(STDERR_FILENO);
            for (size_t i = 0; i < configs.size(); ++i) {
              const auto t0 = std::chrono::steady_clock::now();
              if (tty) std::fprintf(stderr, "[%zu/%zu] %s ...", i + 1, configs.size(), configs[i].name.c_str());
              write_report(configs[i], a->out, command_line);
              const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
              std::fprintf(stderr, "%s%s/%s/index.html (%.1f s)\n", tty ? " " : "report: ", a->out.c_str(),
                           configs[i].name.c_str(), s);
            }
            return 0;
          }};
}

}  // namespace recoil::app
