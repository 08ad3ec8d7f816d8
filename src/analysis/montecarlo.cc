#include "analysis/montecarlo.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <bit>
#include <boost/math/distributions/binomial.hpp>
#include <boost/math/special_functions/erf.hpp>
#include <charconv>
#include <cmath>

#include "analysis/parallel.h"
#include "common/error.h"
#include "common/text.h"
#include "config/schema.h"
#include "results/metrics.h"
#include "sim/simulator.h"

namespace recoil::analysis::mc {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;

double normal_cdf(double z) { return 0.5 * std::erfc(-z / kSqrt2); }
double normal_quantile(double u) { return -kSqrt2 * boost::math::erfc_inv(2.0 * u); }

// SplitMix64 finaliser: the round function of the LHS permutation.
std::uint64_t mix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A pseudorandom permutation of [0, n) (4-round Feistel network on 2h bits, cycle walking),
// keyed by (seed, dim): the LHS stratum of each sample, computable from its index alone.
std::uint64_t permute(std::uint64_t i, std::uint64_t n, std::uint64_t seed, std::uint64_t dim) {
  int h = 1;
  while ((std::uint64_t{1} << (2 * h)) < n) ++h;
  const std::uint64_t mask = (std::uint64_t{1} << h) - 1;
  const std::uint64_t key = mix64(seed ^ mix64(dim + 0x1234567ull));
  std::uint64_t x = i;
  do {
    std::uint64_t l = x >> h, r = x & mask;
    for (std::uint64_t round = 0; round < 4; ++round) {
      const std::uint64_t f = mix64(key ^ (r << 8) ^ round) & mask;
      const std::uint64_t nl = r;
      r = l ^ f;
      l = nl;
    }
    x = (l << h) | r;
  } while (x >= n);
  return x;
}

// Joe and Kuo's table (new-joe-kuo-6.21201) for dimensions 2..21: degree s, coefficients a,
// initial direction numbers m_1..m_s. Dimension 1 is the van der Corput sequence.
struct SobolRow {
  int s;
  std::uint32_t a;
  std::array<std::uint32_t, 7> m;
};
constexpr std::array<SobolRow, kSobolMaxDims - 1> kSobol{{
    {1, 0, {1}},
    {2, 1, {1, 3}},
    {3, 1, {1, 3, 1}},
    {3, 2, {1, 1, 1}},
    {4, 1, {1, 1, 3, 3}},
    {4, 4, {1, 3, 5, 13}},
    {5, 2, {1, 1, 5, 5, 17}},
    {5, 4, {1, 1, 5, 5, 5}},
    {5, 7, {1, 1, 7, 11, 19}},
    {5, 11, {1, 1, 5, 1, 1}},
    {5, 13, {1, 1, 1, 3, 11}},
    {5, 14, {1, 3, 5, 5, 31}},
    {6, 1, {1, 3, 3, 9, 7, 49}},
    {6, 13, {1, 1, 1, 15, 21, 21}},
    {6, 16, {1, 3, 1, 13, 27, 49}},
    {6, 19, {1, 1, 1, 15, 7, 5}},
    {6, 22, {1, 3, 1, 15, 13, 25}},
    {6, 25, {1, 1, 5, 5, 19, 61}},
    {7, 1, {1, 3, 7, 11, 23, 15, 103}},
    {7, 4, {1, 3, 7, 13, 13, 15, 69}},
}};

std::vector<std::string> split_args(std::string_view s) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t end = s.find(',', start);
    out.emplace_back(text::trim(s.substr(start, end == std::string_view::npos ? end : end - start)));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return out;
}

// A number with an optional unit of dimension `dim`.
double quantity(const std::string& s, units::Dim dim, const std::string& where) {
  double v = 0;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, v);
  if (ec == std::errc() && ptr == end && std::isfinite(v)) return v;
  std::string why;
  if (auto si = units::to_si(s, dim, &why); si && std::isfinite(*si)) return *si;
  throw InputError(where + ": '" + text::echo(s) + "': " + (why.empty() ? "not a number" : why));
}

const config::Key& numeric_key(const std::string& path, const std::string& where) {
  const config::Key* k = config::find_key_path(path);
  if (!k) {
    std::vector<std::string> names;
    for (const auto& key : config::schema())
      if (key.kind == config::Kind::Number && key.role != config::Role::Setting) names.push_back(key.path());
    throw InputError(where + ": unknown key '" + path + "'" + text::did_you_mean(path, names));
  }
  if (k->kind != config::Kind::Number)
    throw InputError(
        where + ": '" + path +
        "' cannot be distributed (only real-valued keys of pistol, spring, slide, hand, breech, ballistics, "
        "effects.*)");
  if (const auto why = config::setting_refused(*k, "distributed")) throw InputError(where + ": " + *why);
  return *k;
}

}  // namespace

// ---- counter-based random numbers ----

std::array<std::uint32_t, 4> philox4x32(std::array<std::uint32_t, 4> c, std::array<std::uint32_t, 2> k) {
  constexpr std::uint64_t M0 = 0xD2511F53u, M1 = 0xCD9E8D57u;
  constexpr std::uint32_t W0 = 0x9E3779B9u, W1 = 0xBB67AE85u;
  for (int round = 0; round < 10; ++round) {
    const std::uint64_t p0 = M0 * c[0], p1 = M1 * c[2];
    c = {static_cast<std::uint32_t>(p1 >> 32) ^ c[1] ^ k[0], static_cast<std::uint32_t>(p1),
         static_cast<std::uint32_t>(p0 >> 32) ^ c[3] ^ k[1], static_cast<std::uint32_t>(p0)};
    k[0] += W0;
    k[1] += W1;
  }
  return c;
}

double uniform(std::uint64_t seed, std::uint64_t index, std::uint32_t stream) {
  const auto r = philox4x32({static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(index >> 32), stream, 0u},
                            {static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)});
  const std::uint64_t bits = (std::uint64_t{r[0]} << 21) ^ (std::uint64_t{r[1]} >> 11);  // 53 bits
  return (static_cast<double>(bits & ((std::uint64_t{1} << 53) - 1)) + 0.5) * 0x1p-53;
}

// ---- distributions ----

const char* Distribution::name() const {
  switch (kind) {
    case DistKind::Normal:
      return "normal";
    case DistKind::Lognormal:
      return "lognormal";
    case DistKind::Uniform:
      return "uniform";
    case DistKind::Triangular:
      return "triangular";
  }
  return "";
}

std::vector<std::string> Distribution::param_names() const {
  switch (kind) {
    case DistKind::Normal:
      return {"mean", "sd"};
    case DistKind::Lognormal:
      return {"median", "gsd"};
    case DistKind::Uniform:
      return {"lo", "hi"};
    case DistKind::Triangular:
      return {"lo", "mode", "hi"};
  }
  return {};
}

double Distribution::cdf(double x) const {
  switch (kind) {
    case DistKind::Normal:
      return normal_cdf((x - p[0]) / p[1]);
    case DistKind::Lognormal:
      return x <= 0 ? 0.0 : normal_cdf(std::log(x / p[0]) / std::log(p[1]));
    case DistKind::Uniform:
      return std::clamp((x - p[0]) / (p[1] - p[0]), 0.0, 1.0);
    case DistKind::Triangular: {
      const double a = p[0], c = p[1], b = p[2];
      if (x <= a) return 0.0;
      if (x >= b) return 1.0;
      if (x <= c) return (x - a) * (x - a) / ((b - a) * (c - a));
      return 1.0 - (b - x) * (b - x) / ((b - a) * (b - c));
    }
  }
  return 0.0;
}

double Distribution::quantile(double u) const {
  switch (kind) {
    case DistKind::Normal:
      return p[0] + p[1] * normal_quantile(u);
    case DistKind::Lognormal:
      return p[0] * std::exp(std::log(p[1]) * normal_quantile(u));
    case DistKind::Uniform:
      return p[0] + u * (p[1] - p[0]);
    case DistKind::Triangular: {
      const double a = p[0], c = p[1], b = p[2];
      const double fc = (c - a) / (b - a);
      if (u < fc) return a + std::sqrt(u * (b - a) * (c - a));
      return b - std::sqrt((1.0 - u) * (b - a) * (b - c));
    }
  }
  return 0.0;
}

double Distribution::mean() const {
  switch (kind) {
    case DistKind::Normal:
      return p[0];
    case DistKind::Lognormal:
      return p[0] * std::exp(0.5 * std::pow(std::log(p[1]), 2));
    case DistKind::Uniform:
      return 0.5 * (p[0] + p[1]);
    case DistKind::Triangular:
      return (p[0] + p[1] + p[2]) / 3.0;
  }
  return 0.0;
}

double Distribution::sd() const {
  switch (kind) {
    case DistKind::Normal:
      return p[1];
    case DistKind::Lognormal: {
      const double s2 = std::pow(std::log(p[1]), 2);
      return p[0] * std::exp(0.5 * s2) * std::sqrt(std::expm1(s2));
    }
    case DistKind::Uniform:
      return (p[1] - p[0]) / std::sqrt(12.0);
    case DistKind::Triangular: {
      const double a = p[0], c = p[1], b = p[2];
      return std::sqrt((a * a + b * b + c * c - a * b - a * c - b * c) / 18.0);
    }
  }
  return 0.0;
}

double Input::value(double u) const {
  double x = dist.quantile(u_lo + u * (u_hi - u_lo));
  // Rounding may land on (or a hair past) a bound: pull it inside the rule.
  if (x < lo || (lo_open && x <= lo)) x = std::nextafter(lo, hi);
  if (x > hi || (hi_open && x >= hi)) x = std::nextafter(hi, lo);
  return x;
}

Input parse_input(const std::string& given) {
  const std::string where = "distribution '" + text::echo(given) + "'";
  const size_t eq = given.find('=');
  if (eq == std::string::npos) throw InputError(where + ": expected section.key=DIST(...)");
  Input in;
  in.key = std::string(text::trim(std::string_view(given).substr(0, eq)));
  const config::Key& k = numeric_key(in.key, where);
  in.dim = k.dim;
  const std::string dist(text::trim(std::string_view(given).substr(eq + 1)));
  in.text = dist;
  const size_t open = dist.find('(');
  if (open == std::string::npos || dist.back() != ')')
    throw InputError(where +
                     ": expected normal(mean, sd), lognormal(median, gsd), uniform(lo, hi) or "
                     "triangular(lo, mode, hi)");
  const std::string name(text::trim(std::string_view(dist).substr(0, open)));
  const std::vector<std::string> names{"normal", "lognormal", "uniform", "triangular"};
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end())
    throw InputError(where + ": unknown distribution '" + text::echo(name) + "'" + text::did_you_mean(name, names));
  in.dist.kind = static_cast<DistKind>(it - names.begin());
  const auto args = split_args(std::string_view(dist).substr(open + 1, dist.size() - open - 2));
  const auto pnames = in.dist.param_names();
  if (args.size() != pnames.size())
    throw InputError(where + ": " + name + " takes " + std::to_string(pnames.size()) + " values (" + [&] {
      std::string s;
      for (size_t i = 0; i < pnames.size(); ++i) s += (i ? ", " : "") + pnames[i];
      return s;
    }() + "), got " + std::to_string(args.size()));
  for (size_t i = 0; i < args.size(); ++i) {
    const bool dimensionless = in.dist.kind == DistKind::Lognormal && i == 1;
    in.dist.p.push_back(quantity(args[i], dimensionless ? units::Dim::None : in.dim, where + ": " + pnames[i]));
  }
  const auto& p = in.dist.p;
  auto bad = [&](const std::string& rule) { throw InputError(where + ": " + rule); };
  switch (in.dist.kind) {
    case DistKind::Normal:
      if (!(p[1] > 0)) bad("sd must be > 0, got " + text::shortest(p[1]));
      break;
    case DistKind::Lognormal:
      if (!(p[0] > 0)) bad("median must be > 0, got " + text::shortest(p[0]));
      if (!(p[1] > 1)) bad("gsd (geometric standard deviation) must be > 1, got " + text::shortest(p[1]));
      break;
    case DistKind::Uniform:
      if (!(p[0] < p[1])) bad("must have lo < hi, got " + text::shortest(p[0]) + ", " + text::shortest(p[1]));
      break;
    case DistKind::Triangular:
      if (!(p[0] <= p[1] && p[1] <= p[2] && p[0] < p[2])) bad("must have lo <= mode <= hi and lo < hi");
      break;
  }
  in.lo = k.rule.lo;
  in.hi = k.rule.hi;
  in.lo_open = k.rule.lo_open;
  in.hi_open = k.rule.hi_open;
  in.u_lo = std::isfinite(in.lo) ? in.dist.cdf(in.lo) : 0.0;
  in.u_hi = std::isfinite(in.hi) ? in.dist.cdf(in.hi) : 1.0;
  if (!(in.u_hi - in.u_lo > 1e-9)) bad("no probability left inside the key's rule (" + k.rule.text() + ")");
  // Values derived from the parameters (hi - lo, the sd, the extreme quantiles a sample can
  // reach) must stay finite: +-1e308 bounds would give infinite inputs.
  const double u_min = 0x1p-53, u_max = 1.0 - 0x1p-53;
  for (const auto& [what, v] : {std::pair<const char*, double>{"the mean", in.dist.mean()},
                                {"the sd", in.dist.sd()},
                                {"the smallest value", in.value(u_min)},
                                {"the largest value", in.value(u_max)}})
    if (!std::isfinite(v))
      bad(std::string(what) + " overflows to " + text::shortest(v) +
          ": the parameters must keep every value, the mean and the sd finite (|x| <= 1.8e308)");
  return in;
}

Correlation parse_correlation(const std::string& given) {
  const std::string where = "correlation '" + text::echo(given) + "'";
  const size_t eq = given.find('=');
  const size_t comma = given.find(',');
  if (eq == std::string::npos || comma == std::string::npos || comma > eq)
    throw InputError(where + ": expected KEY1,KEY2=RHO");
  Correlation c;
  c.a = std::string(text::trim(std::string_view(given).substr(0, comma)));
  c.b = std::string(text::trim(std::string_view(given).substr(comma + 1, eq - comma - 1)));
  c.rho = quantity(std::string(text::trim(std::string_view(given).substr(eq + 1))), units::Dim::None, where);
  if (!(c.rho > -1 && c.rho < 1)) throw InputError(where + ": rho must be in (-1, 1), got " + text::shortest(c.rho));
  if (c.a == c.b) throw InputError(where + ": a key cannot be correlated with itself");
  return c;
}

const char* to_string(Sampler s) {
  switch (s) {
    case Sampler::Random:
      return "random";
    case Sampler::Lhs:
      return "lhs";
    case Sampler::Sobol:
      return "sobol";
  }
  return "";
}

Sampler parse_sampler(const std::string& t) {
  if (t == "random") return Sampler::Random;
  if (t == "lhs") return Sampler::Lhs;
  if (t == "sobol") return Sampler::Sobol;
  throw InputError("sampler '" + text::echo(t) + "': must be random, lhs or sobol" +
                   text::did_you_mean(t, std::vector<std::string>{"random", "lhs", "sobol"}));
}

std::pair<int, std::uint32_t> sobol_polynomial(std::size_t dim) {
  if (dim == 0 || dim >= kSobolMaxDims) return {0, 0};
  return {kSobol[dim - 1].s, kSobol[dim - 1].a};
}

std::array<std::uint32_t, 32> sobol_directions(std::size_t dim) {
  std::array<std::uint32_t, 32> v{};
  if (dim == 0) {
    for (int j = 0; j < 32; ++j) v[j] = std::uint32_t{1} << (31 - j);
    return v;
  }
  const SobolRow& r = kSobol.at(dim - 1);
  const int s = r.s;
  for (int j = 0; j < s; ++j) v[j] = r.m[j] << (31 - j);
  for (int j = s; j < 32; ++j) {
    v[j] = v[j - s] ^ (v[j - s] >> s);
    for (int k = 1; k < s; ++k)
      if ((r.a >> (s - 1 - k)) & 1u) v[j] ^= v[j - k];
  }
  return v;
}

Design make_design(std::vector<Input> inputs, std::vector<Correlation> correlations, Sampler sampler,
                   std::uint64_t seed, std::uint64_t samples) {
  Design d;
  if (inputs.empty()) throw InputError("montecarlo: no distribution given (--dist KEY=DIST or [montecarlo] dist)");
  if (samples < 1) throw InputError("montecarlo: samples must be >= 1");
  for (size_t i = 0; i < inputs.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (inputs[i].key == inputs[j].key) throw InputError("montecarlo: " + inputs[i].key + " is distributed twice");
  const size_t n = inputs.size();
  if (sampler == Sampler::Sobol && n > kSobolMaxDims)
    throw InputError("montecarlo: the sobol sampler takes at most " + std::to_string(kSobolMaxDims) + " inputs, got " +
                     std::to_string(n) + " (use lhs or random)");
  auto index_of = [&](const std::string& key, const std::string& what) {
    for (size_t i = 0; i < n; ++i)
      if (inputs[i].key == key) return i;
    throw InputError("montecarlo: correlation " + what + ": " + key + " has no distribution");
  };
  if (!correlations.empty()) {
    Eigen::MatrixXd c = Eigen::MatrixXd::Identity(n, n);
    for (const auto& cr : correlations) {
      const std::string what = cr.a + "," + cr.b;
      const size_t a = index_of(cr.a, what), b = index_of(cr.b, what);
      if (c(a, b) != 0.0) throw InputError("montecarlo: correlation " + what + " given twice");
      c(a, b) = c(b, a) = cr.rho;
    }
    Eigen::LLT<Eigen::MatrixXd> llt(c);
    if (llt.info() != Eigen::Success)
      throw InputError(
          "montecarlo: the correlation matrix is not positive definite (the correlations given "
          "contradict each other)");
    const Eigen::MatrixXd l = llt.matrixL();
    for (size_t i = 0; i < n; ++i)
      for (size_t j = 0; j < n; ++j) d.cholesky.push_back(l(i, j));
  }
  d.inputs = std::move(inputs);
  d.correlations = std::move(correlations);
  d.sampler = sampler;
  d.seed = seed;
  d.samples = samples;
  for (size_t i = 0; i < n; ++i) {
    const auto r = philox4x32({0xFFFFFFFFu, 0xFFFFFFFFu, static_cast<std::uint32_t>(i), 1u},
                              {static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)});
    d.sobol_shift.push_back(r[0]);
    if (sampler == Sampler::Sobol) d.sobol_v.push_back(sobol_directions(i));
  }
  return d;
}

std::vector<double> unit_point(const Design& d, std::uint64_t index) {
  const size_t n = d.inputs.size();
  std::vector<double> u(n);
  for (size_t j = 0; j < n; ++j) {
    const double jitter = uniform(d.seed, index, static_cast<std::uint32_t>(j));
    switch (d.sampler) {
      case Sampler::Random:
        u[j] = jitter;
        break;
      case Sampler::Lhs:
        u[j] = (static_cast<double>(permute(index, d.samples, d.seed, j)) + jitter) / static_cast<double>(d.samples);
        break;
      case Sampler::Sobol: {
        const auto& v = d.sobol_v[j];
        std::uint32_t x = 0;
        for (int b = 0; b < 32; ++b)
          if ((index >> b) & 1u) x ^= v[b];
        x ^= d.sobol_shift[j];
        u[j] = (static_cast<double>(x) + jitter) * 0x1p-32;
        break;
      }
    }
    u[j] = std::clamp(u[j], 0x1p-60, 1.0 - 0x1p-53);
  }
  return u;
}

std::vector<double> sample_values(const Design& d, std::uint64_t index) {
  std::vector<double> u = unit_point(d, index);
  const size_t n = u.size();
  if (!d.cholesky.empty()) {
    std::vector<double> z(n);
    for (size_t j = 0; j < n; ++j) z[j] = normal_quantile(u[j]);
    for (size_t i = 0; i < n; ++i) {
      double s = 0;
      for (size_t j = 0; j <= i; ++j) s += d.cholesky[i * n + j] * z[j];
      u[i] = std::clamp(normal_cdf(s), 0x1p-60, 1.0 - 0x1p-53);
    }
  }
  std::vector<double> x(n);
  for (size_t j = 0; j < n; ++j) x[j] = d.inputs[j].value(u[j]);
  return x;
}

// ---- one sample ----

const std::vector<std::string>& metric_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& m : results::metric_table()) v.emplace_back(m.name);
    v.emplace_back("drift");
    return v;
  }();
  return names;
}

const std::vector<std::string>& main_metrics() {
  static const std::vector<std::string> m{"phi_max", "F_h_max", "x_r_max",   "s_peak",
                                          "M_h_max", "F_v_max", "t_battery", "v_backstop"};
  return m;
}

units::Dim metric_dim(const std::string& name) {
  for (const auto& m : results::metric_table())
    if (m.name == name) return m.dim;
  return name == "drift" ? units::Dim::Length : units::Dim::None;
}

Row run_sample(const Design& d, std::uint64_t index, config::Config& c, const ModelBuilder& build) {
  Row r;
  r.index = index;
  r.inputs = sample_values(d, index);
  for (size_t j = 0; j < d.inputs.size(); ++j) {
    config::find_key_path(d.inputs[j].key)->set(c, config::Value{r.inputs[j]});
  }
  for (const auto& rule : config::cross_rules())
    if (auto why = rule.check(c)) {
      r.reason = "input rule: " + rule.key + " " + *why;
      return r;
    }
  try {
    const model::Model m = build ? build(c) : config::build_model(c);
    sim::Options so;
    so.dt_out = 0.0;           // metrics only
    so.ledger_points = false;  // a stalled sample's memory does not grow with its steps
    const results::RunMetrics rm = results::compute_metrics(c.params, sim::simulate(m, so));
    for (const auto& mi : results::metric_table()) r.metrics.push_back(results::metric_value(rm.run, mi.name));
    r.metrics.emplace_back(rm.drift);
    r.ok = true;
  } catch (const SimulationError& e) {
    r.reason = e.what();
  } catch (const InputError& e) {
    r.reason = std::string("input: ") + e.what();
  }
  return r;
}

void run_samples(const Design& d, const config::Config& base, const ModelBuilder& build, std::uint64_t first,
                 std::uint64_t last, int threads, const std::function<void(std::vector<Row>&)>& sink,
                 std::size_t window) {
  const int t = thread_count(threads);
  std::vector<Row> rows;
  for (std::uint64_t w = first; w < last; w += window) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(window, last - w));
    rows.assign(n, Row{});
    const std::size_t pieces = std::min<std::size_t>(n, static_cast<std::size_t>(8 * t));
    parallel_for(pieces, t, [&](std::size_t piece) {
      config::Config scratch = base;
      const std::size_t a = n * piece / pieces, b = n * (piece + 1) / pieces;
      for (std::size_t i = a; i < b; ++i) rows[i] = run_sample(d, w + i, scratch, build);
    });
    sink(rows);
  }
}

// ---- statistics ----

void ExactSum::add(double x) {
  if (x == 0.0 || !std::isfinite(x)) return;
  int e = 0;
  const double f = std::frexp(x, &e);
  const auto m = static_cast<std::int64_t>(std::ldexp(f, 53));  // exact, |m| < 2^53
  const int pos = e - 53 + 1126;                                // bit position of m's lowest bit
  const int limb = pos / 32, shift = pos % 32;
  const std::uint64_t mag = static_cast<std::uint64_t>(m < 0 ? -m : m);
  const std::int64_t sign = m < 0 ? -1 : 1;
  // mag << shift spans at most 85 bits: three 32-bit pieces.
  const UInt128 wide = static_cast<UInt128>(mag) << shift;
  for (int k = 0; k < 3; ++k) {
    const auto piece = static_cast<std::int64_t>((wide >> (32 * k)) & 0xFFFFFFFFu);
    limb_[limb + k] += sign * piece;
  }
  if (++pending_ >= (1 << 20)) normalize();
}

void ExactSum::normalize() {
  for (int i = 0; i < kLimbs - 1; ++i) {
    const std::int64_t carry = limb_[i] >> 32;  // floor division by 2^32
    limb_[i] -= carry * (std::int64_t{1} << 32);
    limb_[i + 1] += carry;
  }
  pending_ = 0;
}

void ExactSum::merge(const ExactSum& o) {
  ExactSum b = o;
  b.normalize();
  normalize();
  for (int i = 0; i < kLimbs; ++i) limb_[i] += b.limb_[i];
  normalize();
}

double ExactSum::value() const {
  ExactSum c = *this;
  c.normalize();
  bool negative = c.limb_[kLimbs - 1] < 0;
  if (negative) {
    for (auto& l : c.limb_) l = -l;
    c.normalize();
  }
  long double s = 0;
  for (int i = kLimbs - 1; i >= 0; --i)
    if (c.limb_[i]) s += std::ldexp(static_cast<long double>(c.limb_[i]), 32 * i - 1126);
  return static_cast<double>(negative ? -s : s);
}

namespace {
std::int64_t bin_key(double x) {
  const auto bits = std::bit_cast<std::uint64_t>(x);
  const std::uint64_t ordered = (bits >> 63) ? ~bits : bits | (std::uint64_t{1} << 63);
  return static_cast<std::int64_t>(ordered >> 38) - (std::int64_t{1} << 25);
}
}  // namespace

void LogHistogram::add(double x) {
  if (!std::isfinite(x)) return;
  if (x == 0.0) x = 0.0;  // -0 and +0 together
  add_entry({bin_key(x), Bin{1, x, x}});
}

namespace {
void combine(LogHistogram::Bin& into, const LogHistogram::Bin& o) {
  into.count += o.count;
  into.min = std::min(into.min, o.min);
  into.max = std::max(into.max, o.max);
}
}  // namespace

void LogHistogram::add_entry(const Entry& e) {
  n_ += e.bin.count;
  frozen_ = false;
  const auto it =
      std::lower_bound(sorted_.begin(), sorted_.end(), e.key, [](const Entry& a, std::int64_t k) { return a.key < k; });
  if (it != sorted_.end() && it->key == e.key) {
    combine(it->bin, e.bin);
    return;
  }
  pending_.push_back(e);
  if (pending_.size() >= std::max<size_t>(1024, sorted_.size() / 4)) flush();
}

void LogHistogram::flush() const {
  if (pending_.empty()) return;
  std::stable_sort(pending_.begin(), pending_.end(), [](const Entry& a, const Entry& b) { return a.key < b.key; });
  std::vector<Entry> merged;
  merged.reserve(sorted_.size() + pending_.size());
  auto p = pending_.begin();
  auto s = sorted_.begin();
  while (p != pending_.end() || s != sorted_.end()) {
    const bool from_sorted = p == pending_.end() || (s != sorted_.end() && s->key <= p->key);
    const Entry& e = from_sorted ? *s++ : *p++;
    if (!merged.empty() && merged.back().key == e.key)
      combine(merged.back().bin, e.bin);
    else
      merged.push_back(e);
  }
  sorted_ = std::move(merged);
  pending_.clear();
  pending_.shrink_to_fit();
}

std::size_t LogHistogram::bins() const {
  flush();
  return sorted_.size();
}

void LogHistogram::merge(const LogHistogram& o) {
  o.flush();
  for (const auto& e : o.sorted_) add_entry(e);
}

void LogHistogram::freeze() const {
  if (frozen_) return;
  flush();
  below_.resize(sorted_.size());
  std::uint64_t below = 0;
  for (size_t j = 0; j < sorted_.size(); ++j) {
    below_[j] = below;
    below += sorted_[j].bin.count;
  }
  frozen_ = true;
}

double LogHistogram::order_statistic(std::uint64_t k) const {
  freeze();
  if (n_ == 0) return std::nan("");
  k = std::clamp<std::uint64_t>(k, 1, n_);
  const size_t j = static_cast<size_t>(std::upper_bound(below_.begin(), below_.end(), k - 1) - below_.begin()) - 1;
  const Bin& b = sorted_[j].bin;
  const std::uint64_t inside = k - 1 - below_[j];
  if (b.count == 1) return b.min;
  return b.min + (b.max - b.min) * static_cast<double>(inside) / static_cast<double>(b.count - 1);
}

std::uint64_t LogHistogram::twice_midrank(double x) const {
  freeze();
  if (x == 0.0) x = 0.0;
  const std::int64_t key = bin_key(x);
  const auto it =
      std::lower_bound(sorted_.begin(), sorted_.end(), key, [](const Entry& a, std::int64_t k) { return a.key < k; });
  const size_t j = static_cast<size_t>(it - sorted_.begin());
  if (it == sorted_.end() || it->key != key) return 2 * (j < below_.size() ? below_[j] : n_) + 1;
  return 2 * below_[j] + it->bin.count + 1;
}

double LogHistogram::ecdf(double x) const {
  flush();
  std::uint64_t c = 0;
  for (const auto& e : sorted_)
    if (e.bin.max <= x) c += e.bin.count;
  return n_ ? static_cast<double>(c) / static_cast<double>(n_) : 0.0;
}

std::vector<std::pair<double, double>> LogHistogram::cdf_points() const {
  flush();
  std::vector<std::pair<double, double>> out;
  std::uint64_t c = 0;
  for (const auto& e : sorted_) {
    c += e.bin.count;
    out.emplace_back(e.bin.max, static_cast<double>(c) / static_cast<double>(n_));
  }
  return out;
}

std::vector<double> LogHistogram::counts(double lo, double hi, int n) const {
  flush();
  std::vector<double> out(static_cast<size_t>(std::max(1, n)), 0.0);
  const double w = hi > lo ? (hi - lo) / n : 1.0;
  for (const auto& e : sorted_) {
    const double mid = 0.5 * (e.bin.min + e.bin.max);
    const int i = std::clamp(static_cast<int>(std::floor((mid - lo) / w)), 0, n - 1);
    out[static_cast<size_t>(i)] += static_cast<double>(e.bin.count);
  }
  return out;
}

std::pair<double, double> wilson(std::uint64_t k, std::uint64_t n, double z) {
  if (n == 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n), p = static_cast<double>(k) / nn, z2 = z * z;
  const double denom = 1.0 + z2 / nn;
  const double center = (p + z2 / (2 * nn)) / denom;
  const double half = z * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / denom;
  return {k == 0 ? 0.0 : std::max(0.0, center - half), k == n ? 1.0 : std::min(1.0, center + half)};
}

std::pair<std::optional<std::uint64_t>, std::optional<std::uint64_t>> quantile_ci_ranks(std::uint64_t n, double p,
                                                                                        double level) {
  if (n == 0) return {std::nullopt, std::nullopt};
  const double alpha = 0.5 * (1.0 - level);
  boost::math::binomial_distribution<double> bin(static_cast<double>(n), p);
  auto F = [&](std::uint64_t k) { return boost::math::cdf(bin, static_cast<double>(k)); };
  std::optional<std::uint64_t> lo, hi;
  // lower: the largest l >= 1 with F(l - 1) <= alpha
  if (F(0) <= alpha) {
    std::uint64_t a = 1, b = n;  // F(a - 1) <= alpha holds at a
    while (a < b) {
      const std::uint64_t m = a + (b - a + 1) / 2;
      if (F(m - 1) <= alpha)
        a = m;
      else
        b = m - 1;
    }
    lo = a;
  }
  // upper: the smallest u <= n with F(u - 1) >= 1 - alpha
  if (n >= 1 && F(n - 1) >= 1.0 - alpha) {
    std::uint64_t a = 1, b = n;
    while (a < b) {
      const std::uint64_t m = a + (b - a) / 2;
      if (F(m - 1) >= 1.0 - alpha)
        b = m;
      else
        a = m + 1;
    }
    hi = a;
  }
  return {lo, hi};
}

const std::vector<double>& percentile_levels() {
  static const std::vector<double> p{0.01, 0.05, 0.5, 0.95, 0.99};
  return p;
}

Accumulator::Accumulator(const Design& d, std::vector<config::Limit> limits)
    : d_(d),
      limits_(std::move(limits)),
      in_(d.inputs.size()),
      out_(metric_names().size()),
      ranks_(d.inputs.size() * metric_names().size()),
      limit_fail_(limits_.size()),
      limit_n_(limits_.size()) {}

void Accumulator::add(const Row& r) {
  ++rows_;
  for (size_t j = 0; j < in_.size(); ++j) {
    const double x = r.inputs[j];
    in_[j].n++;
    in_[j].s1.add(x);
    in_[j].s2.add(x * x);
    in_[j].h.add(x);
  }
  if (!r.ok) {
    ++failed_;
    ++any_;
    std::string reason = r.reason.substr(0, r.reason.find('\n'));
    // Group by the reason without its numbers' tail: the text up to the first ',' or '('.
    const size_t cut = reason.find_first_of(",(");
    if (cut != std::string::npos) reason = std::string(text::trim(reason.substr(0, cut)));
    if (reasons_.count(reason) || reasons_.size() < 20) ++reasons_[reason];
    return;
  }
  ++ok_;
  bool any = false;
  const auto& names = metric_names();
  for (size_t q = 0; q < out_.size(); ++q) {
    const auto& v = r.metrics[q];
    if (!v || !std::isfinite(*v)) {
      out_[q].undefined++;
      continue;
    }
    out_[q].n++;
    out_[q].s1.add(*v);
    out_[q].s2.add(*v * *v);
    out_[q].h.add(*v);
    for (size_t l = 0; l < limits_.size(); ++l)
      if (limits_[l].metric == names[q]) {
        ++limit_n_[l];
        if (*v > limits_[l].value) ++limit_fail_[l], any = true;
      }
  }
  if (any) ++any_;
  if (r.index < kScatterPoints) {
    std::vector<double> v = r.inputs;
    for (const auto& m : r.metrics) v.push_back(m && std::isfinite(*m) ? *m : std::nan(""));
    first_.emplace_back(r.index, std::move(v));
  }
}

void Accumulator::add_rank(const Row& r) {
  if (!r.ok) return;
  const size_t nm = out_.size();
  std::array<std::uint64_t, 64> ry{};  // metric ranks once per row (0: undefined)
  for (size_t q = 0; q < nm && q < ry.size(); ++q)
    if (const auto& v = r.metrics[q]; v && std::isfinite(*v)) ry[q] = out_[q].h.twice_midrank(*v);
  for (size_t j = 0; j < in_.size(); ++j) {
    const auto rx = static_cast<Int128>(in_[j].h.twice_midrank(r.inputs[j]));
    for (size_t q = 0; q < nm; ++q) {
      if (ry[q] == 0) continue;
      const auto y = static_cast<Int128>(ry[q]);
      RankSums& s = ranks_[j * nm + q];
      s.n++;
      s.sx += rx;
      s.sy += y;
      s.sxx += rx * rx;
      s.syy += y * y;
      s.sxy += rx * y;
    }
  }
}

namespace {
ColumnStats column_stats(const std::string& name, units::Dim dim, std::uint64_t n, std::uint64_t undefined,
                         const ExactSum& s1, const ExactSum& s2, const LogHistogram& h) {
  ColumnStats c;
  c.name = name;
  c.dim = dim;
  c.n = n;
  c.undefined = undefined;
  if (n == 0) return c;
  const double nn = static_cast<double>(n);
  const long double S1 = s1.value(), S2 = s2.value();
  c.mean = static_cast<double>(S1 / nn);
  const long double var = n > 1 ? (S2 - S1 * S1 / nn) / (nn - 1) : 0.0L;
  c.sd = static_cast<double>(std::sqrt(std::max<long double>(0.0L, var)));
  c.min = h.order_statistic(1);
  c.max = h.order_statistic(n);
  const double half = 1.959963984540054 * c.sd / std::sqrt(nn);
  c.mean_lo = c.mean - half;
  c.mean_hi = c.mean + half;
  for (double p : percentile_levels()) {
    Percentile pc;
    pc.p = p;
    const auto k = static_cast<std::uint64_t>(std::max(1.0, std::ceil(nn * p - 1e-9)));
    pc.value = h.order_statistic(k);
    const auto [lo, hi] = quantile_ci_ranks(n, p);
    if (lo) pc.lo = h.order_statistic(*lo);
    if (hi) pc.hi = h.order_statistic(*hi);
    c.percentiles.push_back(pc);
  }
  return c;
}

LimitStats limit_stats(std::string metric, double limit, std::uint64_t k, std::uint64_t n) {
  LimitStats l;
  l.metric = std::move(metric);
  l.limit = limit;
  l.failures = k;
  l.n = n;
  l.p = n ? static_cast<double>(k) / static_cast<double>(n) : 0.0;
  std::tie(l.lo, l.hi) = wilson(k, n);
  return l;
}
}  // namespace

Summary Accumulator::finish() const {
  Summary s;
  s.rows = rows_;
  s.ok = ok_;
  s.failed = failed_;
  s.failure_reasons = reasons_;
  const auto& names = metric_names();
  for (size_t j = 0; j < in_.size(); ++j) {
    s.inputs.push_back(column_stats(d_.inputs[j].key, d_.inputs[j].dim, in_[j].n, 0, in_[j].s1, in_[j].s2, in_[j].h));
    s.input_hist.push_back(in_[j].h);
  }
  for (size_t q = 0; q < out_.size(); ++q) {
    s.metrics.push_back(
        column_stats(names[q], metric_dim(names[q]), out_[q].n, out_[q].undefined, out_[q].s1, out_[q].s2, out_[q].h));
    s.metric_hist.push_back(out_[q].h);
  }
  for (size_t l = 0; l < limits_.size(); ++l)
    s.limits.push_back(limit_stats(limits_[l].metric, limits_[l].value, limit_fail_[l], limit_n_[l]));
  s.any_limit = limit_stats("any", 0, any_, rows_);
  s.failed_run = limit_stats("failed_run", 0, failed_, rows_);

  const size_t nm = out_.size();
  struct Pair {
    size_t j, q;
    double rho;
  };
  std::vector<Pair> pairs;
  s.rank.assign(in_.size(), std::vector<std::optional<double>>(nm));
  for (size_t j = 0; j < in_.size(); ++j)
    for (size_t q = 0; q < nm; ++q) {
      const RankSums& r = ranks_[j * nm + q];
      if (r.n < 3) continue;
      const auto n = static_cast<Int128>(r.n);
      const Int128 cov = n * r.sxy - r.sx * r.sy, vx = n * r.sxx - r.sx * r.sx, vy = n * r.syy - r.sy * r.sy;
      if (vx <= 0 || vy <= 0) continue;
      const long double rho =
          static_cast<long double>(cov) / std::sqrt(static_cast<long double>(vx) * static_cast<long double>(vy));
      s.rank[j][q] = static_cast<double>(rho);
      const auto& main = main_metrics();
      if (std::find(main.begin(), main.end(), names[q]) != main.end())
        pairs.push_back({j, q, static_cast<double>(rho)});
    }
  std::stable_sort(pairs.begin(), pairs.end(),
                   [](const Pair& a, const Pair& b) { return std::abs(a.rho) > std::abs(b.rho); });
  auto first = first_;
  std::sort(first.begin(), first.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (size_t k = 0; k < std::min<size_t>(4, pairs.size()); ++k) {
    Scatter sc;
    sc.input = d_.inputs[pairs[k].j].key;
    sc.metric = names[pairs[k].q];
    sc.rho = pairs[k].rho;
    for (const auto& [idx, v] : first) {
      const double y = v[in_.size() + pairs[k].q];
      if (!std::isfinite(y)) continue;
      sc.x.push_back(v[pairs[k].j]);
      sc.y.push_back(y);
    }
    s.scatters.push_back(std::move(sc));
  }
  return s;
}

}  // namespace recoil::analysis::mc
