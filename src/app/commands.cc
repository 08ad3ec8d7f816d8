#include "app/commands.h"

#include <charconv>
#include <cmath>

#include "common/text.h"

namespace recoil::app {

CLI::Validator in_range(double lo, double hi, Low low, Whole whole, const std::string& unit) {
  // An infinite hi: no upper bound.
  const std::string high = std::isinf(hi) ? "" : " and <= " + text::shortest(hi);
  const std::string rule =
      std::string(whole == Whole::Yes ? "a whole number" : "a number") +
      (low == Low::Open || std::isinf(hi) ? (low == Low::Open ? " > " : " >= ") + text::shortest(lo) + high
                                          : " in [" + text::shortest(lo) + ", " + text::shortest(hi) + "]") +
      (unit.empty() ? "" : " (" + unit + ")");
  return CLI::Validator(
      [=](std::string& value) -> std::string {
        std::string_view t = text::trim(value);
        if (t.starts_with('+')) t.remove_prefix(1);
        double v = 0;
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        const bool number = ec == std::errc() && end == t.data() + t.size() && std::isfinite(v);
        const bool inside = number && (low == Low::Open ? v > lo : v >= lo) && v <= hi;
        if (inside && (whole == Whole::No || v == std::floor(v))) return "";
        return "must be " + rule + ", got " + text::echo(value);
      },
      rule, "in_range");
}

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
