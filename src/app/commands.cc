#include "app/commands.h"

namespace recoil::app {

std::vector<Command> register_all(CLI::App& cli, const std::string& command_line) {
  // One line per command; each lives in src/app/cmd_<name>.cc.
  return {
      register_simulate(cli, command_line), register_calibrate(cli, command_line),
      register_sweep(cli, command_line),    register_report(cli, command_line),
      register_synth(cli, command_line),    register_diagnose(cli, command_line),
      register_compare(cli, command_line),  register_montecarlo(cli, command_line),
      register_merge(cli, command_line),    register_doc(cli, command_line),
      register_schema(cli, command_line),
  };
}

}  // namespace recoil::app
