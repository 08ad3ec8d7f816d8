#include "report/compare.h"

#include <algorithm>
#include <cmath>

#include "report/build.h"
#include "report/format.h"
#include "results/output.h"

namespace recoil::report {
namespace {

using units::Dim;
using Json = nlohmann::ordered_json;

bool numeric(const config::Key& k) {
  return k.kind == config::Kind::Number || k.kind == config::Kind::Integer || k.kind == config::Kind::NumberList;
}

std::string origin_of(const config::Config& c, const std::string& path) {
  const auto it = c.provenance.find(path);
  if (it == c.provenance.end() || it->second.origin == config::Origin::Default) return "default";
  return std::string(config::to_string(it->second.origin)) + " (" + it->second.where + ")";
}

Json value_json(const std::optional<config::Value>& v) {
  if (!v) return nullptr;
  if (const auto* s = std::get_if<std::string>(&*v)) return *s;
  if (const auto* x = std::get_if<double>(&*v)) return *x;
  return std::get<std::vector<double>>(*v);
}

std::string value_text(const std::optional<config::Value>& v, const config::Key& k) {
  if (!v) return "-";
  if (const auto* s = std::get_if<std::string>(&*v)) return *s;
  if (const auto* x = std::get_if<double>(&*v)) return format_display(*x, k.dim, 6);
  std::string out;
  for (double x : std::get<std::vector<double>>(*v)) out += (out.empty() ? "" : ", ") + format_display(x, k.dim, 6);
  return out;
}

std::optional<double> delta(std::optional<double> v, std::optional<double> base) {
  if (!v || !base) return std::nullopt;
  return *v - *base;
}

std::optional<double> delta_pct(std::optional<double> v, std::optional<double> base) {
  if (!v || !base || *base == 0.0) return std::nullopt;
  return 100.0 * (*v - *base) / std::abs(*base);
}

// Every metric of the tables, by name: those of metric_table() and the series drift.
struct MetricRow {
  std::string name;
  Dim dim;
  std::string meaning;
  std::vector<std::optional<double>> values;
};

std::vector<MetricRow> metric_rows(const CompareInputs& in) {
  std::vector<MetricRow> rows;
  for (const auto& info : results::metric_table()) {
    MetricRow r{std::string(info.name), info.dim, std::string(info.meaning), {}};
    for (const auto& e : in.entries) r.values.push_back(results::metric_value(e.main_metrics->run, info.name));
    rows.push_back(r);
  }
  MetricRow drift{
      "series_drift", Dim::Length, "x_r before the last shot of the study series minus before the first", {}};
  for (const auto& e : in.entries) drift.values.push_back(e.series_metrics->drift);
  rows.push_back(drift);
  return rows;
}

std::vector<const config::Config*> configs_of(const CompareInputs& in) {
  std::vector<const config::Config*> out;
  for (const auto& e : in.entries) out.push_back(e.config);
  return out;
}

std::string signed_text(std::optional<double> v, Dim d) {
  if (!v) return "-";
  const std::string t = format_display(*v, d);
  return *v > 0 ? "+" + t : t;
}

}  // namespace

std::vector<KeyDifference> differing_keys(const std::vector<const config::Config*>& configs) {
  std::vector<KeyDifference> out;
  for (const auto& key : config::schema()) {
    KeyDifference d{&key, {}, {}};
    bool differs = false;
    for (const auto* c : configs) {
      d.values.push_back(key.get ? key.get(*c) : std::nullopt);
      d.origins.push_back(origin_of(*c, key.path()));
      differs |= d.values.back() != d.values.front();
    }
    if (differs) out.push_back(std::move(d));
  }
  return out;
}

Json comparison_json(const CompareInputs& in) {
  Json j;
  const auto& base = *in.entries.front().config;
  j["baseline"] = base.name;
  Json cfgs = Json::array();
  for (const auto& e : in.entries) {
    Json c{{"name", e.config->name},
           {"title", e.config->title},
           {"config", e.config->source_path.empty() ? "(embedded default)" : e.config->source_path},
           {"status", results::status_name(e.assessment->status)}};
    if (!e.assessment->error.empty()) c["error"] = e.assessment->error;
    c["limits"] = results::limits_json(e.assessment->limits);
    cfgs.push_back(c);
  }
  j["configurations"] = cfgs;
  Json keys = Json::array();
  for (const auto& d : differing_keys(configs_of(in))) {
    Json values = Json::array();
    for (const auto& v : d.values) values.push_back(value_json(v));
    keys.push_back({{"key", d.key->path()},
                    {"unit", numeric(*d.key) ? std::string(units::si_symbol(d.key->dim)) : ""},
                    {"meaning", d.key->meaning},
                    {"values", values},
                    {"origins", d.origins}});
  }
  j["differing_keys"] = keys;
  Json metrics = Json::array();
  for (const auto& r : metric_rows(in)) {
    Json values = Json::array(), deltas = Json::array(), pcts = Json::array();
    for (const auto& v : r.values) {
      values.push_back(results::number_or_null(v));
      deltas.push_back(results::number_or_null(delta(v, r.values.front())));
      pcts.push_back(results::number_or_null(delta_pct(v, r.values.front())));
    }
    metrics.push_back({{"metric", r.name},
                       {"unit", std::string(units::si_symbol(r.dim))},
                       {"values", values},
                       {"delta", deltas},
                       {"delta_pct", pcts}});
  }
  j["metrics"] = metrics;
  Json energy = Json::array();
  for (const auto& e : in.entries) {
    Json items = Json::object();
    for (const auto& [label, v] : ledger_items(*e.main)) items[label] = v;
    energy.push_back({{"name", e.config->name}, {"ledger_J", items}});
  }
  j["energy"] = energy;
  return j;
}

namespace {

// The comparison's title, title block and downloads.
void title_comparison(ReportModel& m, const CompareInputs& in) {
  const auto& base = *in.entries.front().config;
  m.name = "comparison";
  m.kind = "comparison";
  std::string names;
  for (size_t i = 1; i < in.entries.size(); ++i) names += (i > 1 ? ", " : "") + in.entries[i].config->name;
  m.title = base.name + " against " + names;
  m.title_block = {{"baseline", base.name + " (" + base.title + ")"}};
  for (size_t i = 1; i < in.entries.size(); ++i)
    m.title_block.push_back({"variant", in.entries[i].config->name + " (" + in.entries[i].config->title + ")"});
  m.title_block.push_back({"program", "recoil " + in.version});
  m.title_block.push_back({"date", in.date});
  m.title_block.push_back({"command", in.command});
  m.downloads = {{"report.pdf", "PDF report"}, {"comparison.json", "comparison.json"}};
}

std::vector<std::string> entry_names(const CompareInputs& in) {
  std::vector<std::string> out;
  for (const auto& e : in.entries) out.push_back(e.config->name);
  return out;
}

// One failure section per failed run.
void add_failures(ReportModel& m, const CompareInputs& in) {
  for (const auto& e : in.entries)
    if (e.assessment->status == results::Status::FailedRun) {
      Section f = failure_section(*e.assessment);
      f.id = "failure-" + e.config->name;
      f.title += ": " + e.config->name;
      m.sections.push_back(f);
    }
}

Section differences_section(const CompareInputs& in) {
  const auto& base = *in.entries.front().config;
  Section s{"differences", "What differs", {}};
  s.blocks.push_back(
      Paragraph{"Every configuration key whose value is not the same in all configurations, in "
                "display units, with where each value comes from. The baseline is " +
                base.name + "."});
  Table t;
  t.header = {"key", "unit"};
  for (const auto& n : entry_names(in)) t.header.push_back(n);
  t.header.push_back("origin (variants)");
  for (const auto& d : differing_keys(configs_of(in))) {
    std::vector<Cell> row{text_cell(d.key->path()), text_cell(numeric(*d.key) ? unit_of(d.key->dim) : "")};
    for (const auto& v : d.values)
      row.push_back(numeric(*d.key) ? num_cell(value_text(v, *d.key)) : text_cell(value_text(v, *d.key)));
    std::string origins;
    for (size_t i = 1; i < d.origins.size(); ++i) origins += (i > 1 ? "; " : "") + d.origins[i];
    row.push_back({origins, Tone::Muted, ""});
    t.rows.push_back(row);
  }
  if (t.rows.empty())
    s.blocks.push_back(Paragraph{"The configurations do not differ in any key."});
  else
    s.blocks.push_back(t);
  return s;
}

Section metrics_section(const CompareInputs& in) {
  const auto header_names = entry_names(in);
  Section s{"metrics", "Metrics", {}};
  s.blocks.push_back(
      Paragraph{"Metrics of each configuration's own run (the drift: of its study series) in "
                "display units; delta and delta % of each variant against the baseline."});
  Table t;
  t.header = {"metric", "unit", in.entries.front().config->name};
  for (size_t i = 1; i < in.entries.size(); ++i) {
    t.header.push_back(header_names[i]);
    t.header.push_back("delta");
    t.header.push_back("delta %");
  }
  for (const auto& r : metric_rows(in)) {
    std::vector<Cell> row{text_cell(r.name), text_cell(unit_of(r.dim)),
                          num_cell(format_display(r.values.front(), r.dim))};
    for (size_t i = 1; i < r.values.size(); ++i) {
      row.push_back(num_cell(format_display(r.values[i], r.dim)));
      row.push_back(num_cell(signed_text(delta(r.values[i], r.values.front()), r.dim)));
      const auto p = delta_pct(r.values[i], r.values.front());
      row.push_back(num_cell(p ? (*p > 0 ? "+" : "") + format_number(*p, 3) : "-"));
    }
    t.rows.push_back(row);
  }
  s.blocks.push_back(t);
  return s;
}

Section limits_section(const CompareInputs& in) {
  Section s{"limits", "Design limits", {}};
  Table t;
  t.header = {"configuration", "status", "limits", "failed"};
  for (const auto& e : in.entries) {
    std::string failed;
    for (const auto& c : e.assessment->limits)
      if (!c.pass) failed += (failed.empty() ? "" : ", ") + c.metric;
    const auto st = e.assessment->status;
    const Tone tone = st == results::Status::Pass       ? Tone::Pass
                      : st == results::Status::NoLimits ? Tone::Muted
                                                        : Tone::Fail;
    t.rows.push_back({text_cell(e.config->name),
                      {std::string(results::status_name(st)), tone, ""},
                      num_cell(std::to_string(e.assessment->limits.size())),
                      text_cell(failed.empty() ? "-" : failed)});
  }
  s.blocks.push_back(t);
  for (const auto& e : in.entries) {
    Table lt = metrics_table(e.main_metrics->run, e.assessment);
    lt.caption = e.config->name;
    std::erase_if(lt.rows, [](const std::vector<Cell>& r) { return r[4].text == "-"; });
    if (!lt.rows.empty()) s.blocks.push_back(lt);
  }
  return s;
}

// Figure 1: the first shot's cycle of every configuration, over the longest first-cycle window.
Figure cycle_overlay(const CompareInputs& in) {
  double w = 0;
  for (const auto& e : in.entries) {
    const auto& p = e.config->params;
    w = std::max(w, first_cycle_window(*e.main, p.shots * p.interval));
  }
  plot::Figure f1;
  f1.columns = 2;
  const std::pair<const char*, const char*> chans[] = {
      {"phi", "muzzle climb phi"},          {"x_r", "receiver, rearward x_r"},  {"s", "slide travel s"},
      {"F_h", "horizontal hand force F_h"}, {"F_v", "vertical hand force F_v"}, {"M_h", "hand torque M_h"}};
  for (const auto& [ch, title] : chans) {
    auto panel = channel_panel(title, ch, 0.0, w);
    for (const auto& e : in.entries)
      panel.series.push_back(channel_series(e.config->params, *e.main, ch, 0.0, w, e.config->name));
    f1.panels.push_back(panel);
  }
  return Figure{"compare_cycle",
                "Figure 1. The first shot's cycle",
                "Each configuration's own run over "
                "the first shot; the legend names the configurations.",
                f1,
                0.95,
                "plots/compare_cycle.png"};
}

// Figure 2: the study shot series of every configuration, over the longest series.
Figure series_overlay(const CompareInputs& in) {
  double t_series = 0;
  for (const auto& e : in.entries) t_series = std::max(t_series, e.config->study.shots * e.config->study.interval);
  plot::Figure f2;
  f2.columns = 1;
  for (const char* ch : {"phi", "x_r"}) {
    auto panel = channel_panel(std::string(ch) + " over the study series", ch, 0.0, t_series);
    for (const auto& e : in.entries) {
      model::Params p = e.config->params;
      p.shots = e.config->study.shots;
      p.interval = e.config->study.interval;
      panel.series.push_back(channel_series(p, *e.series, ch, 0.0, t_series, e.config->name, 2000));
    }
    f2.panels.push_back(panel);
  }
  return Figure{"compare_series",
                "Figure 2. The shot series",
                "Muzzle climb and receiver drift over each configuration's study series.",
                f2,
                0.6,
                "plots/compare_series.png"};
}

Section frames_section(const CompareInputs& in) {
  Section s{"frames", "Frames at the same instants", {}};
  std::string times;
  for (double t : in.instants) times += (times.empty() ? "" : ", ") + format_display(t, Dim::Time);
  s.blocks.push_back(Paragraph{
      "Side views of each configuration before the shot and at t = " + times + " " + unit_of(Dim::Time) +
      " (the baseline's bullet exit, peak slide travel, mid counter-recoil and return to battery), one row per "
      "configuration, the same instant in each column."});
  for (const auto& e : in.entries) {
    Animation a;
    a.contact_sheet = e.sheet;
    a.sheet_aspect = 9.0 / (16.0 * static_cast<double>(in.instants.size() + 1));  // the initial pose, then the instants
    a.note = e.config->name;
    s.blocks.push_back(a);
  }
  return s;
}

Section energy_section(const CompareInputs& in) {
  Section s{"energy", "Energy ledgers", {}};
  Table t;
  t.caption = "Energy ledger of each configuration's own run (J)";
  t.header = {"item"};
  for (const auto& n : entry_names(in)) t.header.push_back(n);
  std::vector<std::vector<std::pair<std::string, double>>> ledgers;
  for (const auto& e : in.entries) ledgers.push_back(ledger_items(*e.main));
  for (size_t i = 0; i < ledgers.front().size(); ++i) {
    std::vector<Cell> row{text_cell(ledgers.front()[i].first)};
    for (const auto& l : ledgers) row.push_back(num_cell(format_number(l[i].second, 5)));
    t.rows.push_back(row);
  }
  s.blocks.push_back(t);
  return s;
}

}  // namespace

ReportModel build_comparison(const CompareInputs& in) {
  ReportModel m;
  title_comparison(m, in);
  add_failures(m, in);  // failed runs first: they are the finding
  m.sections.push_back(differences_section(in));
  m.sections.push_back(metrics_section(in));
  m.sections.push_back(limits_section(in));
  m.sections.push_back(
      {"overlays", "Time histories and shot series overlaid", {cycle_overlay(in), series_overlay(in)}});
  m.sections.push_back(frames_section(in));
  m.sections.push_back(energy_section(in));
  number_sections(m);
  return m;
}

ReportModel build_index(const std::vector<std::pair<std::string, nlohmann::json>>& summaries,
                        const std::string& version) {
  ReportModel m;
  m.name = "index";
  m.kind = "report index";
  m.title = "Reports";
  m.title_block = {{"program", "recoil " + version}, {"reports", std::to_string(summaries.size())}};
  Section s{"reports", "Every configuration", {}};
  s.blocks.push_back(
      Paragraph{"One row per report in this directory: its status against its design limits "
                "(pass, fail, no_limits, failed_run) and key metrics in display units. The name "
                "links to the report."});
  Table t;
  const std::pair<const char*, Dim> keys[] = {
      {"phi_max", Dim::Angle}, {"x_r_max", Dim::Length}, {"F_h_max", Dim::Force}, {"t_battery", Dim::Time}};
  t.header = {"configuration", "title", "status", "limits failed"};
  for (const auto& [k, d] : keys) t.header.push_back(units::label(k, d));
  for (const auto& [dir, j] : summaries) {
    const std::string status = j.value("status", std::string("no_limits"));
    const Tone tone = status == "pass" ? Tone::Pass : status == "no_limits" ? Tone::Muted : Tone::Fail;
    size_t failed = 0, n = 0;
    if (j.contains("limits"))
      for (const auto& l : j["limits"]) {
        ++n;
        failed += !l.value("pass", false);
      }
    std::vector<Cell> row{{dir, Tone::Plain, dir + "/index.html"},
                          text_cell(j.contains("run") ? j["run"].value("title", std::string()) : ""),
                          {status, tone, ""},
                          num_cell(n ? std::to_string(failed) + " of " + std::to_string(n) : "-")};
    for (const auto& [k, d] : keys) {
      std::optional<double> v;
      if (j.contains("metrics") && j["metrics"].contains(k) && j["metrics"][k].is_number())
        v = j["metrics"][k].get<double>();
      row.push_back(num_cell(format_display(v, d)));
    }
    t.rows.push_back(row);
  }
  s.blocks.push_back(t);
  m.sections.push_back(s);
  number_sections(m);
  return m;
}

}  // namespace recoil::report
