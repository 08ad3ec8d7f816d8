#include "app/commands.h"

#include <cctype>
#include <charconv>
#include <cmath>

#include "common/limits.h"
#include "common/text.h"
#include "config/schema.h"

namespace recoil::app {
namespace {

// Every option value must say something: "" is refused everywhere ("--fit ''"), and a value
// that reads as a non-finite number ("nan", "inf") everywhere but where it could be a file name.
// CLI11's Range and PositiveNumber let NaN through (every comparison with NaN is false).
std::string meaningful_value(const std::string& value, bool path) {
  if (text::trim(value).empty()) return "must not be empty";
  if (path) return "";
  std::string v(text::trim(value));
  for (auto& ch : v) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (!v.empty() && (v[0] == '+' || v[0] == '-')) v.erase(0, 1);
  if (v == "nan" || v == "inf" || v == "infinity" || v.starts_with("nan("))
    return "must be a finite number, got " + text::echo(value);
  return "";
}

void refuse_meaningless_values(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_type_size() == 0) continue;  // a flag
    bool path = false;
    for (const char* name : {"config", "configs", "--output", "--summary", "--data", "--holdout"})
      path = path || opt->check_name(name);
    opt->check(CLI::Validator([path](std::string& v) { return meaningful_value(v, path); }, "", "meaningful"));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) refuse_meaningless_values(*sub);
}

// --max-<name> N on every command that takes --set, one per [limits.run] key of the schema (the
// one table of the limits): the same as --set limits.run.<name>=N, added to that command's sets
// as it is parsed, so the key's rule and message apply.
void add_limit_options(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    CLI::Option* set = sub->get_option_no_throw("--set");
    if (!set) continue;
    for (const auto& key : config::schema()) {
      if (key.section != "limits.run") continue;
      sub->add_option_function<std::string>(
             limit_option(key.name),
             [set, path = key.path()](const std::string& v) { set->add_result(path + "=" + v); },
             key.meaning + " (the same as --set " + key.path() + "=N; docs/limits.md)")
          ->type_name("N")
          ->group("Run limits")
          ->trigger_on_parse();
    }
  }
}

}  // namespace

std::string out_of_memory_message() {
  const char* what = Building::failed();
  return std::string("out of memory while building ") + (what ? what : "the command's results") +
         " (a smaller run, or raise the limits of [limits.run] only with the memory to match)";
}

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
  std::vector<Command> commands{
      register_simulate(cli, command_line), register_calibrate(cli, command_line),
      register_sweep(cli, command_line),    register_report(cli, command_line),
      register_synth(cli, command_line),    register_diagnose(cli, command_line),
      register_compare(cli, command_line),  register_montecarlo(cli, command_line),
      register_merge(cli, command_line),    register_doc(cli, command_line),
      register_schema(cli, command_line),   register_ballistics(cli, command_line),
  };
  add_limit_options(cli);
  refuse_meaningless_values(cli);
  return commands;
}

}  // namespace recoil::app
