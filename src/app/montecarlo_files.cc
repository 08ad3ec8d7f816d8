#include "app/montecarlo_files.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "common/error.h"
#include "common/files.h"
#include "common/text.h"
#include "config/input_file.h"
#include "report/build.h"
#include "report/html.h"
#include "report/montecarlo.h"
#include "report/pdf.h"
#include "results/output.h"

namespace recoil::app::mc {
namespace amc = analysis::mc;

namespace {

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c == '\n' || c == '\r' ? ' ' : c);
  return out + "\"";
}

// Splits one CSV line (quotes as csv_cell writes them).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        out.back() += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        out.back() += c;
    } else if (c == '"')
      quoted = true;
    else if (c == ',')
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}

Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }
Json opt(const std::optional<double>& v) { return v && std::isfinite(*v) ? Json(*v) : Json(nullptr); }

Json column_json(const amc::ColumnStats& c) {
  Json j;
  j["unit"] = std::string(units::si_symbol(c.dim));
  j["n"] = c.n;
  if (c.undefined) j["undefined"] = c.undefined;
  if (c.n == 0) return j;
  j["mean"] = number(c.mean);
  j["mean_ci95"] = {number(c.mean_lo), number(c.mean_hi)};
  j["sd"] = number(c.sd);
  j["min"] = number(c.min);
  j["max"] = number(c.max);
  Json p = Json::object();
  for (const auto& pc : c.percentiles) {
    const std::string name = "P" + text::shortest(100 * pc.p);
    p[name] = {{"value", number(pc.value)}, {"ci95", {opt(pc.lo), opt(pc.hi)}}};
  }
  j["percentiles"] = p;
  return j;
}

Json probability_json(const amc::LimitStats& l) {
  return {{"failures", l.failures}, {"n", l.n}, {"p", l.p}, {"wilson95", {l.lo, l.hi}}};
}

}  // namespace

Json study_json(const Study& s) {
  Json lim = Json::array();
  for (const auto& l : s.limits) lim.push_back({{"metric", l.metric}, {"value", l.value}});
  return {{"samples", s.samples},
          {"seed", s.seed},
          {"sampler", s.sampler},
          {"dist", s.dists},
          {"correlation", s.correlations},
          {"limits", lim},
          {"shots", s.shots},
          {"name", s.name},
          {"title", s.title},
          {"config", s.config},
          {"config_hash", s.config_hash}};
}

std::string json_problem(const nlohmann::json::exception& e) {
  if (const auto* p = dynamic_cast<const nlohmann::json::parse_error*>(&e))
    return "syntax error at byte " + std::to_string(p->byte);
  return text::echo_at_most(e.what(), 120);  // type and key errors: the rule, no input text
}

Study study_from_json(const Json& j, const std::string& where) {
  try {
    Study s;
    s.samples = j.at("samples").get<std::uint64_t>();
    s.seed = j.at("seed").get<std::uint64_t>();
    s.sampler = j.at("sampler").get<std::string>();
    s.dists = j.at("dist").get<std::vector<std::string>>();
    s.correlations = j.at("correlation").get<std::vector<std::string>>();
    for (const auto& l : j.at("limits"))
      s.limits.push_back({l.at("metric").get<std::string>(), l.at("value").get<double>()});
    s.shots = j.at("shots").get<int>();
    s.name = j.at("name").get<std::string>();
    s.title = j.at("title").get<std::string>();
    s.config = j.at("config").get<std::string>();
    s.config_hash = j.at("config_hash").get<std::string>();
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": not a montecarlo study: " + json_problem(e));
  }
}

amc::Design design_of(const Study& s) {
  std::vector<amc::Input> in;
  for (const auto& d : s.dists) in.push_back(amc::parse_input(d));
  std::vector<amc::Correlation> corr;
  for (const auto& c : s.correlations) corr.push_back(amc::parse_correlation(c));
  return amc::make_design(std::move(in), std::move(corr), amc::parse_sampler(s.sampler), s.seed, s.samples);
}

std::pair<std::uint64_t, std::uint64_t> shard_range(const std::string& t, std::uint64_t items, const std::string& what,
                                                    int& index, int& count) {
  const size_t slash = t.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    size_t p1 = 0, p2 = 0;
    index = std::stoi(t.substr(0, slash), &p1);
    count = std::stoi(t.substr(slash + 1), &p2);
    if (p1 != slash || p2 != t.size() - slash - 1) throw std::invalid_argument("");
  } catch (const std::logic_error&) {
    throw InputError("--shard " + t + ": expected i/N, e.g. 1/4");
  }
  if (count < 1 || index < 1 || index > count)
    throw InputError("--shard " + t + ": must have 1 <= i <= N, got i = " + std::to_string(index) +
                     ", N = " + std::to_string(count));
  if (static_cast<std::uint64_t>(count) > items)
    throw InputError("--shard " + t + ": more shards than " + what + " (" + std::to_string(items) + ")");
  const std::uint64_t first = items * static_cast<std::uint64_t>(index - 1) / static_cast<std::uint64_t>(count);
  const std::uint64_t last = items * static_cast<std::uint64_t>(index) / static_cast<std::uint64_t>(count);
  return {first, last};
}

std::string csv_header(const amc::Design& d) {
  std::string h = "index";
  for (const auto& in : d.inputs) h += "," + in.key;
  for (const auto& m : amc::metric_names()) h += "," + m;
  return h + ",status,reason";
}

std::string csv_row(const amc::Row& r) {
  std::string out = std::to_string(r.index);
  for (double v : r.inputs) out += "," + text::shortest(v);
  for (size_t q = 0; q < amc::metric_names().size(); ++q) {
    out += ",";
    if (r.ok && q < r.metrics.size() && r.metrics[q] && std::isfinite(*r.metrics[q]))
      out += text::shortest(*r.metrics[q]);
  }
  out += r.ok ? ",ok," : ",failed," + csv_cell(r.reason);
  return out + "\n";
}

amc::Row parse_sample(const std::string& line, const amc::Design& d, const std::string& where) {
  const size_t ni = d.inputs.size(), nm = amc::metric_names().size();
  const size_t columns = 1 + ni + nm + 2;
  const auto cells = split_csv(line);
  if (cells.size() != columns)
    throw InputError(where + ": " + std::to_string(cells.size()) + " columns, expected " + std::to_string(columns));
  // Every number finite: a NaN or an infinity would be left out of the statistics unseen.
  auto parse = [&](const std::string& cell, size_t col) {
    double v = 0;
    const auto [p, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
    const std::string at = where + ":" + std::to_string(col + 1) + ": ";
    const bool whole = p == cell.data() + cell.size();
    if (!whole || (ec != std::errc() && ec != std::errc::result_out_of_range))
      throw InputError(at + "not a number, got \"" + text::echo(cell) + "\"");
    if (ec != std::errc() || !std::isfinite(v)) throw InputError(at + "must be finite, got " + text::echo(cell));
    return v;
  };
  amc::Row r;
  const auto [p, ec] = std::from_chars(cells[0].data(), cells[0].data() + cells[0].size(), r.index);
  if (ec != std::errc() || p != cells[0].data() + cells[0].size())
    throw InputError(where + ":1: not a sample index, got \"" + text::echo(cells[0]) + "\"");
  r.inputs.resize(ni);
  for (size_t j = 0; j < ni; ++j) r.inputs[j] = parse(cells[1 + j], 1 + j);
  const std::string& status = cells[1 + ni + nm];
  if (status != "ok" && status != "failed")
    throw InputError(where + ":" + std::to_string(2 + ni + nm) + ": status must be ok or failed, got '" +
                     text::echo(status) + "'");
  r.ok = status == "ok";
  r.reason = cells.back();
  r.metrics.assign(r.ok ? nm : 0, std::nullopt);
  if (r.ok)
    for (size_t q = 0; q < nm; ++q)
      if (!cells[1 + ni + q].empty()) r.metrics[q] = parse(cells[1 + ni + q], 1 + ni + q);
  return r;
}

std::unique_ptr<config::LineReader> open_samples(const std::string& path, const amc::Design& d) {
  std::string why;
  auto in = config::LineReader::open(path, &why);
  if (!in) throw InputError("cannot read '" + path + "': " + why);
  std::string line;
  if (!in->next(line) || line != csv_header(d))
    throw InputError(path + ":1: the header does not match the study (expected '" + text::echo(csv_header(d)) +
                     "', got '" + text::echo(line) + "')");
  return in;
}

void read_samples(const std::string& path, const amc::Design& d, const std::function<void(const amc::Row&)>& row) {
  const auto in = open_samples(path, d);
  for (std::string line; in->next(line);) row(parse_sample(line, d, path + ":" + std::to_string(in->line_no())));
}

Json summary_json(const Study& s, const amc::Design& d, const amc::Summary& m) {
  Json j;
  j["study"] = study_json(s);
  Json inputs = Json::array();
  for (size_t k = 0; k < d.inputs.size(); ++k) {
    const auto& in = d.inputs[k];
    Json dist = {{"kind", in.dist.name()}};
    const auto names = in.dist.param_names();
    for (size_t p = 0; p < names.size(); ++p) dist[names[p]] = in.dist.p[p];
    Json t = {{"lo", number(in.lo)}, {"hi", number(in.hi)}, {"probability_removed", 1.0 - (in.u_hi - in.u_lo)}};
    inputs.push_back({{"key", in.key},
                      {"given", in.text},
                      {"unit", std::string(units::si_symbol(in.dim))},
                      {"distribution", dist},
                      {"truncation", t},
                      {"sampled", column_json(m.inputs[k])}});
  }
  j["inputs"] = inputs;
  j["counts"] = {{"samples", m.rows}, {"ok", m.ok}, {"failed", m.failed}};
  Json reasons = Json::object();
  for (const auto& [r, n] : m.failure_reasons) reasons[r] = n;
  j["failure_reasons"] = reasons;
  Json metrics = Json::object();
  for (const auto& c : m.metrics) metrics[c.name] = column_json(c);
  j["metrics"] = metrics;
  Json limits = Json::array();
  for (const auto& l : m.limits) {
    Json lj = {{"metric", l.metric}, {"limit", l.limit}};
    lj.update(probability_json(l));
    limits.push_back(lj);
  }
  j["limits"] = limits;
  j["any_limit_or_failed_run"] = probability_json(m.any_limit);
  j["failed_run"] = probability_json(m.failed_run);
  Json rank = Json::object();
  const auto& names = amc::metric_names();
  for (size_t q = 0; q < names.size(); ++q) {
    Json row = Json::object();
    for (size_t k = 0; k < d.inputs.size(); ++k) row[d.inputs[k].key] = opt(m.rank[k][q]);
    rank[names[q]] = row;
  }
  j["rank_correlation"] = rank;
  j["method"] = {{"random_numbers",
                  "Philox4x32-10 keyed by the seed, counter (sample index, input): sample i depends only on "
                  "(seed, i, samples)"},
                 {"truncation",
                  "each input is drawn from its distribution truncated to the key's schema rule (inverse CDF "
                  "on [F(lo), F(hi)])"},
                 {"correlation", "Gaussian copula: the given rho is the correlation of the inputs' normal scores"},
                 {"statistics",
                  "mean and sd from exact sums; percentiles are order statistics X_(ceil(n p)) from a "
                  "log-binned histogram (2^14 bins per octave, each with its count, min and max; values "
                  "interpolated inside a bin), so memory is bounded by the range of the values, not by n"},
                 {"percentile_ci95",
                  "distribution-free order-statistic interval from Binomial(n, p); null where n is too "
                  "small for that side"},
                 {"probability_ci95", "Wilson score interval"},
                 {"limits", "a limit fails when the metric exceeds it; counted over the samples that ran"},
                 {"rank_correlation",
                  "Spearman: Pearson correlation of mid-ranks (values in one histogram bin tie), over "
                  "the samples that ran and have both values"}};
  j["version"] = RECOIL_VERSION;
  return j;
}

amc::Summary write_results(const Study& s, const std::string& dir, const std::string& command) {
  namespace fs = std::filesystem;
  const amc::Design d = design_of(s);
  const std::string csv = (fs::path(dir) / "samples.csv").string();
  amc::Accumulator acc(d, s.limits);
  read_samples(csv, d, [&](const amc::Row& r) { acc.add(r); });
  read_samples(csv, d, [&](const amc::Row& r) { acc.add_rank(r); });
  const amc::Summary m = acc.finish();
  if (m.rows != s.samples)
    throw InputError(csv + ": " + std::to_string(m.rows) + " rows, the study has " + std::to_string(s.samples));
  files::write_atomic((fs::path(dir) / "montecarlo.json").string(), summary_json(s, d, m).dump(2) + "\n");

  report::MonteCarloInfo info;
  info.name = s.name;
  info.title = s.title;
  info.config = s.config;
  info.config_hash = s.config_hash;
  info.version = RECOIL_VERSION;
  info.command = command;
  info.shots = s.shots;
  info.limits = s.limits;
  const report::ReportModel model = report::build_montecarlo_report(d, m, info);
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "plots", ec);
  if (ec) throw OutputError("cannot create '" + (fs::path(dir) / "plots").string() + "': " + ec.message());
  report::write_figure_pngs(model, dir);
  files::write_atomic((fs::path(dir) / "index.html").string(), report::render_html(model, RECOIL_VERSION));
  report::write_pdf(model, dir, (fs::path(dir) / "report.pdf").string());
  return m;
}

}  // namespace recoil::app::mc
