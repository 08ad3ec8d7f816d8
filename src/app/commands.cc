#include "app/commands.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>

#include "common/files.h"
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

// f(app) for `app` and every command below it.
template <class F>
void for_each_command(CLI::App& app, const F& f) {
  f(app);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) for_each_command(*sub, f);
}

void refuse_meaningless_values(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_type_size() == 0) continue;  // a flag
    bool path = false;
    for (const char* name : {"config", "configs", "--output", "--summary", "--data", "--holdout"})
      path = path || opt->check_name(name);
    opt->check(CLI::Validator([path](std::string& v) { return meaningful_value(v, path); }, "", "meaningful"));
  }
}

// A --set value that is no section.key=value but names a configuration file: the positional
// CONFIG given in the place of a --set value, said with the fix.
std::string set_value_problem(const std::string& value, const std::string& command) {
  if (value.find('=') != std::string::npos) return "";
  std::error_code ec;
  if (!value.ends_with(".toml") && !std::filesystem::is_regular_file(value, ec)) return "";
  return "expected section.key=value, got the file " + files::in_quotes(value) +
         "; a configuration is named on its own, before or after the options: recoil " + command + " " +
         text::echo_path(value) + " --set section.key=value";
}

// Options and positionals in any order: an option that takes a list takes one value per
// occurrence (`--set a=1 --set b=2`), so `--set spring.k=1200 heavy.toml` leaves heavy.toml to
// the CONFIG. A --set whose value is a configuration file says so.
void one_value_per_occurrence(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_positional() || opt->get_type_size() == 0) continue;
    if (opt->get_expected_max() > 1) opt->allow_extra_args(false);
    if (opt->check_name("--set"))
      opt->check(CLI::Validator([command = app.get_name()](std::string& v) { return set_value_problem(v, command); },
                                "", "set_value"));
  }
}

// The commands whose --help lists a run limit's option: the limits every simulating command
// meets (max_samples, max_sim_time) everywhere, a study's own limit in that study's command. The
// limits on reading files (max_config_bytes, max_depth, max_text_length, max_input_bytes,
// max_line_length) apply alike to every command and are not in this table: `recoil help limits`
// lists them. Every command that takes --set accepts all of the options.
struct LimitListing {
  std::string_view limit;
  std::vector<std::string_view> commands;  ///< empty: every command that takes --set
};
const std::vector<LimitListing>& limit_listings() {
  static const std::vector<LimitListing> listings{
      {"max_samples", {}},
      {"max_sim_time", {}},
      {"max_study_runs", {"report", "compare"}},
      {"max_sweep_points", {"sweep"}},
      {"max_mc_samples", {"montecarlo"}},
      {"max_memory", {"sweep", "calibrate", "diagnose"}},
  };
  return listings;
}

const LimitListing* listing_of(std::string_view limit) {
  for (const auto& l : limit_listings())
    if (l.limit == limit) return &l;
  return nullptr;
}

bool lists_limit(std::string_view command, std::string_view limit) {
  const LimitListing* l = listing_of(limit);
  return l && (l->commands.empty() || std::find(l->commands.begin(), l->commands.end(), command) != l->commands.end());
}

constexpr const char* kLimitsGroup = "Run limits";
constexpr const char* kLimitsFooter =
    "Run limits: each --max-<name> N is the same as --set limits.run.<name>=N (docs/limits.md); the command "
    "takes every one of them, and 'recoil help limits' lists them all.";

// --max-<name> N on every command that takes --set, one per [limits.run] key of the schema (the
// one table of the limits): the same as --set limits.run.<name>=N, added to that command's sets
// as it is parsed, so the key's rule and message apply. Its --help lists those of limit_listings()
// under "Run limits"; the others are hidden there (a group of "").
void add_limit_options(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    CLI::Option* set = sub->get_option_no_throw("--set");
    if (!set) continue;
    for (const auto& key : config::schema()) {
      if (key.section != "limits.run") continue;
      sub->add_option_function<std::string>(
             limit_option(key.name),
             [set, path = key.path()](const std::string& v) { set->add_result(path + "=" + v); }, key.meaning)
          ->type_name("N")
          ->group(lists_limit(sub->get_name(), key.name) ? kLimitsGroup : "")
          ->trigger_on_parse();
    }
    const std::string own = sub->get_footer();  // the command's own (diagnose's library and exit codes) first
    sub->footer(own.empty() ? std::string(kLimitsFooter) : own + "\n\n" + kLimitsFooter);
  }
}

// The command `args` name (a command of a command for `doc`), or the message for a word that
// is none: "unknown command 'simulat'; did you mean 'simulate'?".
CLI::App* chosen_command(CLI::App& cli, const std::vector<std::string>& args, std::string& problem) {
  CLI::App* app = &cli;
  std::string chain = "recoil";
  for (const auto& a : args) {
    const auto subs = app->get_subcommands([](CLI::App*) { return true; });
    if (subs.empty()) break;
    if (a.starts_with('-')) continue;  // the root and `doc` take flags only
    CLI::App* next = nullptr;
    std::vector<std::string> names;
    for (CLI::App* s : subs) {
      names.push_back(s->get_name());
      if (s->check_name(a)) next = s;
    }
    if (!next) {
      const auto near = text::nearest(a, names);
      problem = "unknown command '" + text::echo(a) + "'" + (app == &cli ? "" : " of '" + chain + "'") +
                (near ? "; did you mean '" + *near + "'?" : "") + " ('" + chain + " --help' lists the commands)";
      return nullptr;
    }
    app = next;
    chain += " " + next->get_name();
  }
  return app;
}

// Whether `arg` reads as an option name rather than a value: "-x", "--name", "--name=v"; not "-",
// "--" or a negative number.
bool looks_like_option(const std::string& arg) {
  if (arg.size() < 2 || arg[0] != '-' || arg == "--") return false;
  const char c = arg[1] == '-' ? (arg.size() > 2 ? arg[2] : '\0') : arg[1];
  return std::isalpha(static_cast<unsigned char>(c)) != 0;
}

// "unknown option '--shot' of 'recoil simulate'; did you mean '--shots'?" for every option of
// `args` that `app` does not take; "" when it takes them all.
std::string unknown_options(const CLI::App& app, const std::vector<std::string>& args) {
  std::vector<std::string> names{"--help", "-h"};
  for (const CLI::Option* opt : app.get_options([](const CLI::Option* o) { return !o->get_positional(); })) {
    for (const auto& n : opt->get_lnames()) names.push_back("--" + n);
    for (const auto& n : opt->get_snames()) names.push_back("-" + n);
  }
  std::string where;  // "recoil doc man"
  for (const CLI::App* up = &app; up->get_parent(); up = up->get_parent()) where = " " + up->get_name() + where;
  where = "recoil" + where;
  std::string out;
  for (const auto& a : args) {
    if (!looks_like_option(a)) continue;
    // "--name=value" and the short "-j4": the name alone.
    const std::string name = a[1] == '-' ? a.substr(0, a.find('=')) : a.substr(0, 2);
    if (std::find(names.begin(), names.end(), name) != names.end()) continue;
    const auto near = text::nearest(name, names);
    out += (out.empty() ? "" : "\n") + std::string("unknown option '") + text::echo(name) + "' of '" + where + "'" +
           (near ? "; did you mean '" + *near + "'?" : "") + " ('" + where + " --help' lists its options)";
  }
  return out;
}

// For a word left over after a repeatable option's value that reads as another value of it
// ("--vary spring.k=1,2 hand.k_hx=3,4"): "each value needs its own --vary (--vary hand.k_hx=3,4)";
// "" when there is none.
std::string values_without_their_option(const CLI::App& app, const std::vector<std::string>& args) {
  std::string out;
  const CLI::Option* repeatable = nullptr;  // the last repeatable option given
  bool has_value = false;                   // whether its value has come
  for (const auto& a : args) {
    if (looks_like_option(a)) {
      const CLI::Option* opt = app.get_option_no_throw(a.substr(0, a.find('=')));
      repeatable = opt && opt->get_expected_max() > 1 && opt->get_type_size() > 0 ? opt : nullptr;
      has_value = a.find('=') != std::string::npos;
    } else if (repeatable && !has_value) {
      has_value = true;
    } else if (repeatable && a.find('=') != std::string::npos) {
      const std::string name = repeatable->get_name();
      out += (out.empty() ? "" : "\n") + std::string("unexpected argument '") + text::echo(a) + "': each value of " +
             name + " needs its own " + name + " (" + name + " " + text::echo(a) + ")";
    } else {
      repeatable = nullptr;
    }
  }
  return out;
}

}  // namespace

std::string parse_error_message(CLI::App& cli, const CLI::ParseError& e, const std::vector<std::string>& args) {
  std::string problem;
  const CLI::App* app = chosen_command(cli, args, problem);
  if (!app) return problem;
  if (app == &cli && dynamic_cast<const CLI::RequiredError*>(&e)) {
    std::string names;
    for (const CLI::App* s : cli.get_subcommands([](CLI::App*) { return true; }))
      names += (names.empty() ? "" : ", ") + s->get_name();
    return "no command given: recoil COMMAND [OPTIONS]; the commands: " + names + " ('recoil --help' says more)";
  }
  if (const std::string unknown = unknown_options(*app, args); !unknown.empty()) return unknown;
  if (dynamic_cast<const CLI::ExtrasError*>(&e))
    if (const std::string loose = values_without_their_option(*app, args); !loose.empty()) return loose;
  return e.what();
}

std::string limits_help() {
  std::string out =
      "Run limits ([limits.run] in a configuration, docs/limits.md): every command that takes --set takes each as\n"
      "--max-<name> N, the same as --set limits.run.<name>=N; over a limit is exit 2 before any work, with a line\n"
      "naming the key, the value and the limit.\n\n";
  for (const auto& key : config::schema()) {
    if (key.section != "limits.run") continue;
    std::string head = "  " + limit_option(key.name) + " N";
    head.resize(std::max<size_t>(head.size() + 2, 24), ' ');
    std::string where = "every command (reading files)";
    if (const LimitListing* l = listing_of(key.name)) {
      where = l->commands.empty() ? "every command that simulates" : "";
      for (const auto c : l->commands) where += (where.empty() ? "" : ", ") + std::string(c);
    }
    out += head + key.meaning + "\n" + std::string(24, ' ') + "applies to: " + where + "\n";
  }
  return out;
}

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
      register_help(cli, command_line),
  };
  add_limit_options(cli);
  for_each_command(cli, refuse_meaningless_values);
  for_each_command(cli, one_value_per_occurrence);
  return commands;
}

}  // namespace recoil::app
