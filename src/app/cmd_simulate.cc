#include "app/commands.h"
#include "app/pipeline.h"

namespace recoil::app {

Command register_simulate(CLI::App& cli, const std::string& command_line) {
  auto a = std::make_shared<SimulateArgs>();
  auto shots = std::make_shared<int>(0);
  a->command = command_line;
  auto* sub = cli.add_subcommand("simulate", "simulate one configuration; CSV time series to stdout or -o");
  sub->add_option("config", a->config, "configuration TOML (default: the embedded P-64)");
  sub->add_option("--set", a->sets, "override a key: section.key=value (repeatable)");
  auto* shots_opt = sub->add_option("--shots", *shots, "number of shots (overrides series.shots)")
                        ->check(in_range(1, 1000, Low::Closed, Whole::Yes));
  // Checked with the run's size (config::check_output_size): finite, > 0, within max_samples.
  sub->add_option("--dt-out", a->dt_out, "output step of the time series (s); default 1e-5");
  sub->add_option("-o,--output", a->csv_path,
                  "write the CSV here instead of stdout; a name ending in .npy writes a NumPy structured array "
                  "(the same columns at full precision: numpy.load(path)['x_r'])");
  sub->add_option("--summary", a->summary_path, "write summary.json (metrics, events, solver, energy)");
  return {sub, [a, shots, shots_opt] {
            if (*shots_opt) a->shots = *shots;
            return simulate(*a);
          }};
}

}  // namespace recoil::app
