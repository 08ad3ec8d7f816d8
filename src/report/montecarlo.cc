#include "report/montecarlo.h"

#include <algorithm>
#include <cmath>

#include "report/figures.h"
#include "report/format.h"

namespace recoil::report {
namespace {

namespace amc = analysis::mc;
using units::Dim;

std::string with_unit(double si, Dim d, int sig = 4) {
  const std::string u = unit_of(d);
  return format_display(si, d, sig) + (u.empty() || u == "-" ? "" : " " + u);
}
std::string percent(double f) { return format_number(100 * f, 3) + " %"; }
std::string interval(const std::optional<double>& lo, const std::optional<double>& hi, Dim d) {
  return "[" + (lo ? format_display(*lo, d) : std::string("-")) + ", " + (hi ? format_display(*hi, d) : "-") + "]";
}

const amc::ColumnStats* metric(const amc::Summary& s, const std::string& name) {
  for (const auto& c : s.metrics)
    if (c.name == name) return &c;
  return nullptr;
}
size_t metric_index(const std::string& name) {
  const auto& n = amc::metric_names();
  return static_cast<size_t>(std::find(n.begin(), n.end(), name) - n.begin());
}
const amc::Percentile* percentile(const amc::ColumnStats& c, double p) {
  for (const auto& pc : c.percentiles)
    if (std::abs(pc.p - p) < 1e-12) return &pc;
  return nullptr;
}

std::string p95_sentence(const amc::ColumnStats& c) {
  const auto* p = percentile(c, 0.95);
  if (!p || c.n == 0) return c.name + ": no value";
  return c.name + " P95 = " + with_unit(p->value, c.dim) + " (95 % interval " + interval(p->lo, p->hi, c.dim) + " " +
         unit_of(c.dim) + ")";
}

Section answer_section(const amc::Design& d, const amc::Summary& s, const MonteCarloInfo& info) {
  Section sec{"answer", "1. Answer", {}};
  std::string lead = std::to_string(s.rows) + " samples (" + amc::to_string(d.sampler) + ", seed " +
                     std::to_string(d.seed) + ", " + std::to_string(info.shots) + " shot" +
                     (info.shots == 1 ? "" : "s") + " each) over " + std::to_string(d.inputs.size()) + " inputs. ";
  for (const char* name : {"phi_max", "F_h_max"})
    if (const auto* c = metric(s, name)) lead += p95_sentence(*c) + ". ";
  if (!s.limits.empty())
    lead += "Probability that a design limit fails or a run fails: " + percent(s.any_limit.p) + " (Wilson 95 % " +
            percent(s.any_limit.lo) + " to " + percent(s.any_limit.hi) + ").";
  else
    lead += "No design limits are set ([limits]); failed runs: " + percent(s.failed_run.p) + " (Wilson 95 % " +
            percent(s.failed_run.lo) + " to " + percent(s.failed_run.hi) + ").";
  sec.blocks.push_back(Paragraph{lead, true});

  Table t;
  t.caption =
      "Main metrics over the samples that ran: mean, sd and percentiles, each percentile with its 95 % "
      "order-statistic interval.";
  t.header = {"metric", "unit", "n", "mean", "sd", "P5", "P50", "P95 [95 % interval]", "P99 [95 % interval]"};
  t.widths = {1.2, 0.7, 0.7, 0.9, 0.9, 0.9, 0.9, 1.8, 1.8};
  for (const auto& name : montecarlo_main_metrics()) {
    const auto* c = metric(s, name);
    if (!c || c->n == 0) continue;
    auto pv = [&](double p) { return percentile(*c, p) ? format_display(percentile(*c, p)->value, c->dim) : "-"; };
    auto pci = [&](double p) {
      const auto* pc = percentile(*c, p);
      return pc ? format_display(pc->value, c->dim) + " " + interval(pc->lo, pc->hi, c->dim) : "-";
    };
    t.rows.push_back({text_cell(name), text_cell(unit_of(c->dim)), num_cell(std::to_string(c->n)),
                      num_cell(format_display(c->mean, c->dim)), num_cell(format_display(c->sd, c->dim)),
                      num_cell(pv(0.05)), num_cell(pv(0.5)), num_cell(pci(0.95)), num_cell(pci(0.99))});
  }
  sec.blocks.push_back(t);
  return sec;
}

Section input_section(const amc::Design& d, const amc::Summary& s, const MonteCarloInfo& info) {
  Section sec{"inputs", "2. Inputs", {}};
  std::string p = "Configuration " + info.name + " (" + info.config + ", hash " + info.config_hash +
                  "); every key not listed keeps its configured value. Each input is drawn from its distribution "
                  "truncated to the key's rule in the schema; the sampled mean and sd below include the "
                  "truncation and, for lhs and sobol, the design's stratification.";
  sec.blocks.push_back(Paragraph{p});
  Table t;
  t.header = {"key",        "distribution",   "kept by the rule", "mean (dist.)",
              "sd (dist.)", "mean (sampled)", "sd (sampled)",     "unit"};
  t.widths = {1.2, 2.4, 1.0, 1.0, 1.0, 1.0, 1.0, 0.7};
  for (size_t k = 0; k < d.inputs.size(); ++k) {
    const auto& in = d.inputs[k];
    const auto& c = s.inputs[k];
    t.rows.push_back({text_cell(in.key), text_cell(in.text), num_cell(percent(in.u_hi - in.u_lo)),
                      num_cell(format_display(in.dist.mean(), in.dim)), num_cell(format_display(in.dist.sd(), in.dim)),
                      num_cell(format_display(c.mean, in.dim)), num_cell(format_display(c.sd, in.dim)),
                      text_cell(unit_of(in.dim))});
  }
  sec.blocks.push_back(t);
  if (!d.correlations.empty()) {
    Table ct;
    ct.caption = "Correlations (of the inputs' normal scores, a Gaussian copula) and the rank correlation sampled.";
    ct.header = {"key", "key", "rho given", "rank correlation expected", "samples"};
    for (const auto& c : d.correlations)
      ct.rows.push_back({text_cell(c.a), text_cell(c.b), num_cell(format_number(c.rho, 3)),
                         num_cell(format_number(6 / M_PI * std::asin(c.rho / 2), 3)),
                         num_cell(std::to_string(s.rows))});
    sec.blocks.push_back(ct);
  }
  return sec;
}

Section limit_section(const amc::Summary& s) {
  Section sec{"limits", "3. Limits and failed runs", {}};
  Table t;
  t.caption = "A limit fails when the metric exceeds it; the probability carries a Wilson 95 % interval.";
  t.header = {"metric", "limit", "failures", "samples", "probability", "Wilson 95 %"};
  for (const auto& l : s.limits) {
    const Dim dim = amc::metric_dim(l.metric);
    t.rows.push_back({text_cell(l.metric),
                      num_cell(with_unit(l.limit, dim)),
                      {std::to_string(l.failures), l.failures ? Tone::Fail : Tone::Pass},
                      num_cell(std::to_string(l.n)),
                      num_cell(percent(l.p)),
                      num_cell(percent(l.lo) + " to " + percent(l.hi))});
  }
  auto add = [&](const std::string& what, const amc::LimitStats& l) {
    t.rows.push_back({text_cell(what),
                      text_cell(""),
                      {std::to_string(l.failures), l.failures ? Tone::Fail : Tone::Pass},
                      num_cell(std::to_string(l.n)),
                      num_cell(percent(l.p)),
                      num_cell(percent(l.lo) + " to " + percent(l.hi))});
  };
  add("failed run", s.failed_run);
  if (!s.limits.empty()) add("any limit or failed run", s.any_limit);
  if (s.limits.empty())
    sec.blocks.push_back(Paragraph{"No design limits are set: add them in [limits] (e.g. phi_max = \"8 deg\")."});
  sec.blocks.push_back(t);
  if (!s.failure_reasons.empty()) {
    Table r;
    r.caption = "Why runs failed (see samples.csv for each sample).";
    r.header = {"reason", "samples"};
    r.widths = {5, 1};
    for (const auto& [why, n] : s.failure_reasons) r.rows.push_back({text_cell(why), num_cell(std::to_string(n))});
    sec.blocks.push_back(r);
  }
  return sec;
}

double limit_of(const MonteCarloInfo& info, const std::string& metric) {
  for (const auto& l : info.limits)
    if (l.metric == metric) return l.value;
  return std::nan("");
}

Section distribution_section(const amc::Summary& s, const MonteCarloInfo& info, int& fig) {
  Section sec{"distributions", "4. Distributions", {}};
  plot::Figure hist, cdf;
  hist.columns = cdf.columns = 2;
  for (const auto& name : montecarlo_main_metrics()) {
    const size_t q = metric_index(name);
    const auto* c = metric(s, name);
    if (!c || c->n < 2 || q >= s.metric_hist.size()) continue;
    const auto& h = s.metric_hist[q];
    const Dim dim = c->dim;
    const int bins = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(c->n))), 10, 60);
    const double lo = c->min, hi = c->max > c->min ? c->max : c->min + 1e-12;
    const auto counts = h.counts(lo, hi, bins);
    plot::XYPanel p;
    p.title = name;
    p.x = {name, dim, {}, {}};
    p.y = {"samples", Dim::None, 0.0, {}};
    plot::Series bars{"", {}, {}, plot::SeriesStyle::Line, 0, 1.2, false};
    const double w = (hi - lo) / bins;
    for (int b = 0; b < bins; ++b) {
      const double x0 = lo + b * w, x1 = x0 + w;
      bars.x.insert(bars.x.end(), {x0, x0, x1, x1});
      bars.y.insert(bars.y.end(), {0.0, counts[b], counts[b], 0.0});
    }
    p.series.push_back(bars);
    p.legend = plot::LegendPlace::None;
    for (const auto& pc : c->percentiles)
      if (pc.p == 0.05 || pc.p == 0.5 || pc.p == 0.95)
        p.markers.push_back({pc.value, "P" + format_number(100 * pc.p, 2)});
    const double limit = limit_of(info, name);
    if (std::isfinite(limit)) p.markers.push_back({limit, "limit"});
    hist.panels.emplace_back(p);

    plot::XYPanel e;
    e.title = name;
    e.x = p.x;
    e.y = {"fraction <=", Dim::None, 0.0, 1.0};
    plot::Series curve{"empirical CDF", {}, {}, plot::SeriesStyle::Line, 0, 1.4, false};
    double previous = 0;
    for (const auto& [x, f] : h.cdf_points()) {
      curve.x.insert(curve.x.end(), {x, x});
      curve.y.insert(curve.y.end(), {previous, f});
      previous = f;
    }
    e.series.push_back(curve);
    e.legend = plot::LegendPlace::None;
    if (std::isfinite(limit)) e.markers.push_back({limit, "limit " + with_unit(limit, dim, 3)});
    e.ref_lines.push_back({0.95, "0.95"});
    cdf.panels.emplace_back(e);
  }
  sec.blocks.push_back(
      make_figure("mc_histograms", "Figure " + std::to_string(fig++) + ": histograms",
                  "Histograms of the main metrics over the samples that ran, with P5, P50, P95 and the "
                  "design limit (where one is set) marked.",
                  hist, 1.0));
  sec.blocks.push_back(make_figure("mc_cdfs", "Figure " + std::to_string(fig++) + ": empirical CDFs",
                                   "Fraction of samples at or below each value; the vertical lines are the design "
                                   "limits, the horizontal line the 95 % level.",
                                   cdf, 1.0));
  return sec;
}

Section correlation_section(const amc::Design& d, const amc::Summary& s, int& fig) {
  Section sec{"correlations", "5. What drives the spread", {}};
  sec.blocks.push_back(Paragraph{
      "Rank (Spearman) correlation of every input with every metric: +1 when the metric always rises with the "
      "input, 0 when the input does not matter; below, the samples of the strongest pairs."});
  std::vector<std::string> inputs, metrics;
  for (const auto& in : d.inputs) inputs.push_back(in.key);
  std::vector<size_t> cols;
  for (const auto& name : montecarlo_main_metrics()) cols.push_back(metric_index(name));
  for (size_t q : cols) metrics.push_back(amc::metric_names()[q]);
  auto h = heat_map("rank correlation", inputs, metrics, {plot::ColorScale::Diverging, -1.0, 1.0, 2, "rho"});
  for (size_t k = 0; k < d.inputs.size(); ++k)
    for (size_t j = 0; j < cols.size(); ++j)
      if (s.rank[k][cols[j]]) h.values[k][j] = *s.rank[k][cols[j]];
  plot::Figure hf;
  hf.panels.emplace_back(h);
  sec.blocks.push_back(make_figure("mc_rank_correlation", "Figure " + std::to_string(fig++) + ": rank correlations",
                                   "Spearman correlation of each input (rows) with each metric (columns).", hf,
                                   heat_map_aspect(d.inputs.size())));
  if (!s.scatters.empty()) {
    plot::Figure sf;
    sf.columns = 2;
    for (const auto& sc : s.scatters) {
      plot::XYPanel p;
      Dim xd = Dim::None;
      for (const auto& in : d.inputs)
        if (in.key == sc.input) xd = in.dim;
      p.title = sc.metric + " vs " + sc.input + " (rho = " + format_number(sc.rho, 2) + ")";
      p.x = {sc.input, xd, {}, {}};
      p.y = {sc.metric, amc::metric_dim(sc.metric), {}, {}};
      p.series.push_back({"", sc.x, sc.y, plot::SeriesStyle::Markers, 0, 0.6, false});
      p.legend = plot::LegendPlace::None;
      sf.panels.emplace_back(p);
    }
    sec.blocks.push_back(make_figure(
        "mc_scatter", "Figure " + std::to_string(fig++) + ": strongest input-metric pairs",
        "Each point is one sample (the first " + std::to_string(amc::kScatterPoints) + " by index at most).", sf,
        s.scatters.size() > 2 ? 0.9 : 0.45));
  }
  return sec;
}

Section method_section(const amc::Design& d) {
  Section sec{"method", "6. Method", {}};
  std::string sampler;
  switch (d.sampler) {
    case amc::Sampler::Random:
      sampler = "independent uniform numbers per input";
      break;
    case amc::Sampler::Lhs:
      sampler =
          "a Latin hypercube: each input's range cut into n equal-probability strata, one sample in each, strata "
          "paired by a keyed pseudorandom permutation per input";
      break;
    case amc::Sampler::Sobol:
      sampler = "a Sobol sequence (Joe and Kuo direction numbers) with a random digital shift per input";
      break;
  }
  sec.blocks.push_back(Paragraph{
      "Sampler: " + sampler +
      ". Random numbers come from the counter-based Philox4x32-10 generator keyed by the "
      "seed with the sample index and the input as the counter, so sample i is the same whatever the split of the "
      "work (threads, MPI ranks, shards). Correlated inputs share a Gaussian copula. Statistics are exact sums "
      "(mean, sd) and a log-binned histogram with 2^14 bins per octave (percentiles, CDFs, ranks), so memory does "
      "not grow with the number of samples; percentile intervals are distribution-free order-statistic intervals, "
      "probabilities carry Wilson intervals."});
  return sec;
}

}  // namespace

const std::vector<std::string>& montecarlo_main_metrics() { return amc::main_metrics(); }

ReportModel build_montecarlo_report(const amc::Design& d, const amc::Summary& s, const MonteCarloInfo& info) {
  ReportModel m;
  m.name = info.name;
  m.title = info.title.empty() ? info.name : info.title;
  m.kind = "Monte Carlo study";
  m.title_block = {{"configuration", info.name},
                   {"source", info.config},
                   {"configuration hash", info.config_hash},
                   {"samples", std::to_string(s.rows)},
                   {"sampler", std::string(amc::to_string(d.sampler)) + ", seed " + std::to_string(d.seed)},
                   {"program", "recoil " + info.version},
                   {"command", info.command}};
  m.downloads = {{"report.pdf", "PDF report"}, {"montecarlo.json", "montecarlo.json"}, {"samples.csv", "samples.csv"}};
  int fig = 1;
  m.sections.push_back(answer_section(d, s, info));
  m.sections.push_back(input_section(d, s, info));
  m.sections.push_back(limit_section(s));
  m.sections.push_back(distribution_section(s, info, fig));
  m.sections.push_back(correlation_section(d, s, fig));
  m.sections.push_back(method_section(d));
  return m;
}

}  // namespace recoil::report
