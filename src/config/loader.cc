#include "config/loader.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

#include "common/error.h"
#include "common/limits.h"
#include "common/text.h"
#include "common/units.h"
#include "config/input_file.h"
#include "config/schema.h"

namespace recoil::config {
namespace {

namespace fs = std::filesystem;

std::string in_quotes(std::string_view s) { return "\"" + std::string(s) + "\""; }

// The nesting depth of a TOML document and the line where it is deepest, by a scan that
// knows strings, comments, brackets and dotted keys; run before toml++ parses (and recurses).
// It may overestimate (a dot of a dotted key inside brackets counts both), never underestimate.
struct Depth {
  int depth = 0;
  int line = 0;
};
Depth toml_depth(std::string_view t) {
  Depth deepest;
  std::vector<char> open;  // '[' and '{' of values, innermost last
  bool key = true;         // reading a key (before '='), not a value
  bool header = false;     // inside a [table] or [[array]] header
  int dots = 0, line = 1;
  auto note = [&] {
    const int d = static_cast<int>(open.size()) + dots + 1;
    if (d > deepest.depth) deepest = {d, line};
  };
  for (size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    if (c == '\n') {
      ++line;
      if (open.empty()) key = true, header = false, dots = 0;
    } else if (c == '#') {
      while (i + 1 < t.size() && t[i + 1] != '\n') ++i;
    } else if (c == '"' || c == '\'') {
      const bool triple = t.substr(i, 3) == std::string(3, c);
      const std::string_view end = triple ? std::string_view(c == '"' ? "\"\"\"" : "\'\'\'") : t.substr(i, 1);
      size_t j = i + end.size();
      for (; j < t.size(); ++j) {
        if (c == '"' && t[j] == '\\') {
          ++j;
          continue;
        }
        if (t[j] == '\n') {
          if (!triple) break;  // an unterminated string: toml++ reports it
          ++line;
        }
        if (t.substr(j, end.size()) == end) break;
      }
      i = std::min(t.size(), j + end.size()) - 1;
    } else if (header) {
      if (c == '.') ++dots, note();
      if (c == ']') header = false, dots = 0;
    } else if (key && c == '[' && open.empty() && dots == 0) {
      header = true;
      note();
    } else if (key && c == '.') {
      ++dots;
      note();
    } else if (key && c == '=') {
      key = false;
      dots = 0;
    } else if (c == '[' || c == '{') {
      open.push_back(c);
      key = c == '{';
      note();
    } else if (c == ']' || c == '}') {
      if (!open.empty()) open.pop_back();
      key = false;
    } else if (c == ',' && !open.empty() && open.back() == '{') {
      key = true;
    }
  }
  return deepest;
}

// A TOML value as the user wrote it, for "got ..." in messages.
std::string describe(const toml::node& n) {
  if (auto s = n.as_string()) return in_quotes(text::echo(s->get()));
  if (auto i = n.as_integer()) return std::to_string(i->get());
  if (auto f = n.as_floating_point()) return text::shortest(f->get());
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  if (n.is_array()) return "an array";
  if (n.is_table()) return "a table";
  return "a date/time";
}

std::string join(const std::vector<std::string>& items, std::string_view sep) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : std::string(sep)) + s;
  return out;
}

// True for a section with keys of its own (not "" and not a mere prefix such as "effects").
bool is_section(const std::string& path) {
  const auto all = sections();
  return std::find(all.begin(), all.end(), path) != all.end();
}

std::string section_label(const std::string& section) {
  return section.empty() ? "the top level" : "[" + section + "]";
}

// "unknown key 'm_x' in [pistol], did you mean 'm_s'?" and its variants; `name` quoted as
// text::echo quotes it, the suggestions made from the whole of it.
std::string unknown_key(const std::string& section, const std::string& name) {
  const std::string shown = text::echo(name);
  std::string msg =
      section.empty() ? "unknown top-level key '" + shown + "'" : "unknown key '" + shown + "' in [" + section + "]";
  std::vector<std::string> homes, here;
  for (const auto& k : schema()) {
    if (k.name == name) homes.push_back(section_label(k.section));
    if (k.section == section) here.push_back(k.name);
  }
  if (!homes.empty()) return msg + "; '" + shown + "' belongs in " + join(homes, " or ");
  if (auto best = text::nearest(name, here)) return msg + ", did you mean '" + *best + "'?";
  if (here.empty()) return msg;
  return msg + " (valid keys: " + join(here, ", ") + ")";
}

std::string unknown_section(const std::string& path) {
  const auto all = sections();
  std::string msg = "unknown section [" + text::echo(path) + "]";
  if (auto best = text::nearest(path, all)) return msg + ", did you mean [" + *best + "]?";
  return msg + " (valid sections: " + join(all, ", ") + ")";
}

// What a key accepts, for type errors: "a number (kg) or a string with a unit".
std::string expected_number(const Key& k) {
  const std::string what = k.kind == Kind::Integer ? "an integer" : "a number";
  if (k.dim == units::Dim::None) return what;
  return what + " (" + std::string(units::si_symbol(k.dim)) + ") or a string with a unit";
}

// One number (a TOML number, or a string with a unit), converted to SI and checked.
std::optional<double> read_number(const Key& k, const toml::node& n, const std::string& path,
                                  std::vector<std::string>& problems) {
  std::string got = describe(n);
  double v = 0.0;
  if (auto i = n.as_integer()) {
    v = static_cast<double>(i->get());
  } else if (auto f = n.as_floating_point()) {
    v = f->get();
  } else if (auto s = n.as_string()) {
    std::string why;
    const auto si = units::to_si(s->get(), k.dim, &why);
    if (!si) {
      problems.push_back(path + ": " + why + ", got " + got);
      return std::nullopt;
    }
    v = *si;
    if (k.dim != units::Dim::None) got += " (" + text::shortest(v) + " " + std::string(units::si_symbol(k.dim)) + ")";
  } else {
    problems.push_back(path + ": must be " + expected_number(k) + ", got " + got);
    return std::nullopt;
  }
  if (!k.rule.admits(v)) {
    problems.push_back(path + ": " + k.rule.text() + ", got " + got);
    return std::nullopt;
  }
  return v;
}

// A node as the key's Value; every problem goes to `problems` as "path: rule, got value".
std::optional<Value> read_value(const Key& k, const toml::node& n, std::vector<std::string>& problems) {
  const std::string path = k.path();
  switch (k.kind) {
    case Kind::Number:
    case Kind::Integer:
      if (auto v = read_number(k, n, path, problems)) return Value{*v};
      return std::nullopt;
    case Kind::Text:
    case Kind::Path:
      if (auto s = n.as_string()) return Value{s->get()};
      problems.push_back(path + ": must be a string, got " + describe(n));
      return std::nullopt;
    case Kind::Choice: {
      const auto s = n.as_string();
      if (s && std::find(k.choices.begin(), k.choices.end(), s->get()) != k.choices.end()) return Value{s->get()};
      std::vector<std::string> options;
      for (const auto& c : k.choices) options.push_back(in_quotes(c));
      problems.push_back(path + ": must be one of " + join(options, ", ") + ", got " + describe(n));
      return std::nullopt;
    }
    case Kind::NumberList: {
      const auto arr = n.as_array();
      if (!arr || arr->empty()) {
        problems.push_back(path + ": must be a non-empty array of numbers" +
                           (k.dim == units::Dim::None ? "" : " (" + std::string(units::si_symbol(k.dim)) + ")") +
                           ", got " + (arr ? "[]" : describe(n)));
        return std::nullopt;
      }
      std::vector<double> out;
      for (size_t i = 0; i < arr->size(); ++i)
        if (auto v = read_number(k, *arr->get(i), path + "[" + std::to_string(i) + "]", problems)) out.push_back(*v);
      if (out.size() != arr->size()) return std::nullopt;
      return Value{std::move(out)};
    }
  }
  return std::nullopt;
}

// A --set value: a TOML value if it parses as one ("0.25", "\"31 mm\"", "[1, 2]"), else the
// raw text as a string ("31 mm", "pulse").
toml::table parse_set_value(std::string_view text) {
  try {
    toml::table t = toml::parse("v = " + std::string(text));
    if (t.size() == 1 && t.contains("v")) return t;
  } catch (const toml::parse_error&) {
  }
  toml::table t;
  t.insert("v", std::string(text));
  return t;
}

// The breech table from CSV text: header tau,P_s,Q; tau >= 0, strictly increasing. A file
// that is not a breech table (a wrong header) gives one line that shows its first few
// characters only; an unsorted tau column one line with the count.
model::BreechTable breech_table(std::string_view text, const std::string& name, double max_line_length,
                                ErrorList& errors) {
  NumericCsv csv = parse_numeric_csv(text, name, max_line_length);
  model::BreechTable table;
  if (csv.header_line != 0 && csv.header != std::vector<std::string>{"tau", "P_s", "Q"}) {
    errors.add(name + ":" + std::to_string(csv.header_line) + ": expected the header tau,P_s,Q, got \"" +
               text::echo(join(csv.header, ",")) + "\"");
    return table;
  }
  auto problems = std::move(csv.problems);
  int unsorted = 0, first_unsorted = 0;
  std::string first_unsorted_text;
  for (size_t i = 0; i < csv.rows.size(); ++i) {
    const double tau = csv.rows[i][0];
    const int line = csv.row_lines[i];
    const std::string where = name + ":" + std::to_string(line) + ":1: tau: ";
    if (tau < 0.0) {
      problems.push_back({line, where + "must be >= 0, got " + text::shortest(tau)});
    } else if (!table.tau.empty() && tau <= table.tau.back()) {
      if (unsorted++ == 0) {
        first_unsorted = line;
        first_unsorted_text =
            where + "must be > the previous tau (" + text::shortest(table.tau.back()) + "), got " + text::shortest(tau);
      }
    }
    table.tau.push_back(tau);
    table.P_s.push_back(csv.rows[i][1]);
    table.Q.push_back(csv.rows[i][2]);
  }
  if (unsorted)
    problems.push_back({first_unsorted, first_unsorted_text + (unsorted > 1 ? " (and " + std::to_string(unsorted - 1) +
                                                                                  " more rows not above the previous)"
                                                                            : "")});
  if (problems.empty() && csv.more_problems == 0 && table.tau.size() < 2)
    problems.push_back({0, name + ": needs at least 2 rows, got " + std::to_string(table.tau.size())});
  add_in_line_order(std::move(problems), errors);
  errors.count(csv.more_problems);
  return table;
}

// Applies one document and then --set overrides to a Config, collecting every problem.
class Loader {
 public:
  Loader(Config& config, std::string display_name) : config_(config), display_(std::move(display_name)) {}

  void document(std::string_view text, Origin origin) {
    const Depth depth = toml_depth(text);
    if (depth.depth > config_.run_limits.max_depth) {
      errors_.add(display_ + ":" + std::to_string(depth.line) + ": nesting depth " + std::to_string(depth.depth) +
                  ", " + over_limit("max_depth", config_.run_limits.max_depth));
      return;
    }
    toml::table root;
    try {
      root = toml::parse(text, display_);
    } catch (const toml::parse_error& e) {
      errors_.add(display_ + ":" + std::to_string(e.source().begin.line) + ":" +
                  std::to_string(e.source().begin.column) + ": " + std::string(e.description()));
      return;
    }
    const fs::path dir = fs::path(display_).parent_path();
    walk(root, "", origin, dir);
  }

  void set(const std::string& arg) {
    const std::string where = "--set " + text::echo(arg);
    const size_t eq = arg.find('=');
    const std::string path = eq == std::string::npos ? "" : arg.substr(0, eq);
    if (path.empty()) {
      errors_.add(where + ": expected section.key=value");
      return;
    }
    const size_t dot = path.rfind('.');
    const std::string section = dot == std::string::npos ? "" : path.substr(0, dot);
    const std::string name = dot == std::string::npos ? path : path.substr(dot + 1);
    const Key* k = find_key(section, name);
    if (!k) {
      const bool known = section.empty() || is_section_or_prefix(section);
      errors_.add(where + ": " + (known ? unknown_key(section, name) : unknown_section(section)));
      return;
    }
    const toml::table holder = parse_set_value(std::string_view(arg).substr(eq + 1));
    apply(*k, *holder.get("v"), where, Origin::Set, fs::path());
  }

  /// Loads the breech table, checks the rules across keys, throws if anything was wrong.
  void finish() {
    check_sizes();
    load_table();
    for (const auto& rule : cross_rules()) {
      std::vector<std::string> keys = rule.others;
      keys.insert(keys.begin(), rule.key);
      if (std::any_of(keys.begin(), keys.end(), [&](const auto& k) { return bad_.count(k) > 0; })) continue;
      // A key that broke one rule is not reported again by the rules built on it.
      if (auto why = rule.check(config_)) {
        errors_.add(where_of(keys) + ": " + rule.key + ": " + *why);
        bad_.insert(rule.key);
      }
    }
    errors_.throw_if_any();
  }

 private:
  void walk(const toml::table& table, const std::string& section, Origin origin, const fs::path& dir) {
    // In file order (toml++ keeps keys sorted), so errors read top to bottom.
    std::vector<std::pair<const toml::key*, const toml::node*>> entries;
    for (auto&& [key, node] : table) entries.emplace_back(&key, &node);
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& x, const auto& y) { return x.first->source().begin < y.first->source().begin; });
    for (const auto& [key_ptr, node_ptr] : entries) {
      const toml::key& key = *key_ptr;
      const toml::node& node = *node_ptr;
      const std::string name(key.str());
      const std::string where = at(key.source());
      const std::string path = section.empty() ? name : section + "." + name;
      const Key* k = find_key(section, name);
      if (!k && !is_section_or_prefix(path) && errors_.full()) {
        errors_.count();  // one more unknown key or section: no suggestion to compute
        continue;
      }
      if (k) {
        apply(*k, node, where, origin, dir);
      } else if (is_section_or_prefix(path)) {
        if (auto sub = node.as_table())
          walk(*sub, path, origin, dir);
        else
          errors_.add(where + ": " + path + ": must be a table (section [" + path + "]), got " + describe(node));
      } else if (node.is_table() && !is_section(section)) {
        errors_.add(where + ": " + unknown_section(path));
      } else {
        errors_.add(where + ": " + unknown_key(section, name));
      }
    }
  }

  // Converts, checks and stores one value; records where it came from.
  void apply(const Key& k, const toml::node& n, const std::string& where, Origin origin, const fs::path& dir) {
    std::vector<std::string> problems;
    auto v = read_value(k, n, problems);
    if (!v) {
      for (const auto& p : problems) errors_.add(where + ": " + p);
      bad_.insert(k.path());
      return;
    }
    // A relative file path is relative to the file that names it.
    if (auto* s = std::get_if<std::string>(&*v); k.kind == Kind::Path && s && !s->empty())
      *s = (dir / *s).lexically_normal().string();
    k.set(config_, *v);
    config_.provenance[k.path()] = Provenance{origin, where};
  }

  // The limits of [limits.run] that a configuration alone decides: text lengths, the simulated
  // time of its runs and the size of its study (output samples depend on the command's
  // output step: check_output_size).
  void check_sizes() {
    const RunLimits& lim = config_.run_limits;
    for (const auto& k : schema()) {
      if (k.kind != Kind::Text || bad_.count(k.path())) continue;
      const auto v = k.get(config_);
      const auto* s = v ? std::get_if<std::string>(&*v) : nullptr;
      if (s && s->size() > static_cast<size_t>(lim.max_text_length)) {
        errors_.add(where_of({k.path()}) + ": " + k.path() + ": " + std::to_string(s->size()) + " characters, " +
                    over_limit("max_text_length", lim.max_text_length));
        bad_.insert(k.path());
      }
    }
    auto sim_time = [&](const std::string& shots_key, const std::string& interval_key, double shots, double interval) {
      if (bad_.count(shots_key) || bad_.count(interval_key)) return;
      const double t = shots * interval;
      if (t > lim.max_sim_time)
        errors_.add(where_of({interval_key, shots_key}) + ": " + shots_key + " x " + interval_key + ": " +
                    text::shortest(shots) + " x " + text::shortest(interval) + " s = " + text::shortest(t) +
                    " s of simulated time, " + over_limit("max_sim_time", lim.max_sim_time));
    };
    sim_time("series.shots", "series.interval", config_.params.shots, config_.params.interval);
    sim_time("study.shots", "study.interval", config_.study.shots, config_.study.interval);
    const size_t variants = config_.study.P_max_scale.size() + config_.study.k_values.size();
    if (variants > static_cast<size_t>(lim.max_study_runs))
      errors_.add(where_of({"study.P_max_scale", "study.k_values"}) + ": study.P_max_scale + study.k_values: " +
                  std::to_string(variants) + " variants, " + over_limit("max_study_runs", lim.max_study_runs));
  }

  void load_table() {
    const std::string& file = config_.params.table_file;
    if (file.empty() || bad_.count("breech.file")) return;
    std::string why;
    const auto& limits = config_.run_limits;
    const auto text = read_text_file(file, &why, limits.max_input_bytes);
    if (!text) {
      errors_.add(where_of({"breech.file"}) + ": breech.file: cannot read '" + text::echo_path(file) + "': " + why);
      return;
    }
    config_.params.table = breech_table(*text, file, limits.max_line_length, errors_);
  }

  // "p64.toml:14" for a position in the document.
  std::string at(const toml::source_region& region) const {
    return region.begin.line == 0 ? display_ : display_ + ":" + std::to_string(region.begin.line);
  }

  // Where to report a rule over `keys`: the first one that was given, else the first one.
  std::string where_of(const std::vector<std::string>& keys) const {
    for (const auto& k : keys)
      if (auto it = config_.provenance.find(k); it != config_.provenance.end() && it->second.origin != Origin::Default)
        return it->second.where;
    const auto it = config_.provenance.find(keys.front());
    return it != config_.provenance.end() && !it->second.where.empty() ? it->second.where : display_;
  }

  Config& config_;
  std::string display_;
  ErrorList errors_;
  std::set<std::string> bad_;  ///< keys whose value was rejected (their rules across keys are skipped)
};

// The embedded default, parsed once: the base of every configuration.
const Config& embedded_base() {
  static const Config base = [] {
    Config c;
    for (const auto& k : schema()) c.provenance[k.path()] = Provenance{};
    Loader loader(c, "p64.toml");
    loader.document(default_config_text(), Origin::Default);
    loader.finish();
    c.source_text = default_config_text();
    return c;
  }();
  return base;
}

}  // namespace

const char* to_string(Origin origin) {
  switch (origin) {
    case Origin::Default:
      return "default";
    case Origin::File:
      return "file";
    case Origin::Set:
      return "set";
  }
  return "?";
}

RunLimits limits_from_sets(const std::vector<std::string>& sets) {
  std::vector<std::string> run;
  for (const auto& s : sets)
    if (s.starts_with("limits.run.")) run.push_back(s);
  if (run.empty()) return RunLimits{};
  return load_default(run).run_limits;
}

Config load_config(const std::string& path, const std::vector<std::string>& sets) {
  std::string why;
  const auto text = read_text_file(path, &why, limits_from_sets(sets).max_config_bytes, "max_config_bytes");
  if (!text) throw InputError("cannot read config '" + text::echo_path(path) + "': " + why);
  return load_from_string(*text, path, sets);
}

double grid_samples(double t_end, double dt) {
  if (!(std::isfinite(dt) && dt > 0)) return std::numeric_limits<double>::infinity();
  return std::floor(std::max(0.0, t_end) / dt) + 1;
}

void check_output_size(const Config& c, double dt_out, std::string_view dt_out_name) {
  const double t = c.params.shots * c.params.interval;
  if (!(std::isfinite(dt_out) && dt_out > 0))
    throw InputError(std::string(dt_out_name) + ": must be a finite number > 0, got " + text::shortest(dt_out));
  enforce(std::string(dt_out_name) + " = " + text::shortest(dt_out) +
              " s over series.shots x series.interval = " + text::shortest(t) + " s",
          grid_samples(t, dt_out), "output samples", "max_samples", c.run_limits.max_samples);
}

void check_grid_size(const RunLimits& limits, std::string_view what, double t_end, double dt) {
  enforce(std::string(what) + ": t = 0 .. " + text::shortest(t_end) + " s at a step of " + text::shortest(dt) + " s",
          grid_samples(t_end, dt), "output samples", "max_samples", limits.max_samples);
}

void check_memory(const RunLimits& limits, std::string_view what, double bytes) {
  enforce(what, std::ceil(bytes), "bytes by the memory model of docs/limits.md", "max_memory", limits.max_memory);
}

Config load_default(const std::vector<std::string>& sets) {
  Config c = embedded_base();
  Loader loader(c, "p64.toml");
  for (const auto& s : sets) loader.set(s);
  loader.finish();
  c.sets = sets;
  return c;
}

Config load_from_string(std::string_view text, const std::string& display_name, const std::vector<std::string>& sets) {
  Config c = embedded_base();
  c.name = c.title = fs::path(display_name).stem().string();
  c.provenance["name"] = c.provenance["title"] = Provenance{};
  c.source_path = display_name;
  c.source_text = std::string(text);
  c.sets = sets;
  c.run_limits = limits_from_sets(sets);  // the limits that govern reading the document itself
  Loader loader(c, display_name);
  loader.document(text, Origin::File);
  for (const auto& s : sets) loader.set(s);
  loader.finish();
  return c;
}

}  // namespace recoil::config
