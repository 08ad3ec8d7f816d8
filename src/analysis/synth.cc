#include "analysis/synth.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <set>

#include "analysis/observe.h"
#include "analysis/truth_sensors.h"
#include "common/error.h"
#include "common/text.h"
#include "common/units.h"
#include "config/loader.h"

namespace recoil::analysis {
namespace {

// Uniform and normal variates from the raw 64-bit output by fixed formulas, so a seed gives the
// same numbers with every standard library.
class Random {
 public:
  explicit Random(std::uint64_t seed) : rng_(seed) {}
  double uniform() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform(), u2 = uniform();  // u1 in (0, 1]
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

double* param_ref(model::Params& p, std::string_view key) {
  if (key == "k_c1") return &p.k_c1;
  if (key == "b_c1") return &p.b_c1;
  if (key == "b_c2") return &p.b_c2;
  if (key == "k_hx") return &p.k_hx;
  if (key == "k_hy") return &p.k_hy;
  if (key == "k_hphi") return &p.k_hphi;
  if (key == "b_hx") return &p.b_hx;
  if (key == "b_hy") return &p.b_hy;
  if (key == "b_hphi") return &p.b_hphi;
  return nullptr;
}

void check_sensor(const SensorModel& s) {
  std::vector<std::string> problems;
  if (!(s.rate > 0.0) || !std::isfinite(s.rate)) problems.push_back("--rate: must be > 0 Hz");
  if (!(s.duration > 0.0) || !std::isfinite(s.duration)) problems.push_back("--duration: must be > 0 s");
  if (s.rate > 0 && s.duration > 0 && s.rate * s.duration > 2e7)
    problems.push_back("--rate x --duration: at most 2e7 samples");
  if (!(s.lag >= 0.0) || !std::isfinite(s.lag)) problems.push_back("--lag: must be >= 0 s");
  if (!std::isfinite(s.time_offset) || std::abs(s.time_offset) > 0.1)
    problems.push_back("--time-offset: must be in [-0.1, 0.1] s");
  if (s.relative && (!(*s.relative >= 0.0) || !std::isfinite(*s.relative)))
    problems.push_back("--noise: relative noise must be >= 0");
  if (s.channels.empty()) problems.push_back("--channels: at least one channel");
  std::set<std::string> seen;
  for (const auto& c : s.channels) {
    const auto ref = model::find_channel(c);
    if (!ref) {
      problems.push_back("--channels: unknown channel '" + text::echo(c) + "'" +
                         text::did_you_mean(c, model::channel_names()) + " (channels: " + model::channel_list() + ")");
    } else if (!seen.insert(c).second) {
      problems.push_back("--channels: '" + c + "' given twice");
    } else if (ref->row->needs != model::Needs::Nothing) {
      const bool marker = ref->row->needs == model::Needs::Marker;
      if (!(marker ? s.markers : s.accelerometers).contains(ref->sensor))
        problems.push_back("--channels: " + c + ": no " + (marker ? "--marker " : "--acc ") + ref->sensor +
                           "=receiver|slide,u,v declares where it is");
    }
  }
  for (const auto* own : {&s.channel_sensors, &s.declared})
    for (const auto& [c, spec] : *own)
      if (std::find(s.channels.begin(), s.channels.end(), c) == s.channels.end())
        problems.push_back(std::string(own == &s.declared ? "--declare " : "--sensor ") + c + ": not among --channels");
  for (const auto& [c, v] : s.sigma) {
    if (!model::find_channel(c))
      problems.push_back("--noise: unknown channel '" + text::echo(c) + "' (channels: " + model::channel_list() + ")");
    else if (!(v >= 0.0) || !std::isfinite(v))
      problems.push_back("--noise: " + c + ": must be >= 0");
  }
  if (!problems.empty()) {
    std::string msg;
    for (const auto& p : problems) msg += (msg.empty() ? "" : "\n") + p;
    throw InputError(msg);
  }
}

}  // namespace

double default_sigma(std::string_view channel) {
  const auto ref = model::find_channel(channel);
  return ref ? ref->row->default_sigma : 0.0;
}

std::optional<double> param_value(const model::Params& p, std::string_view key) {
  model::Params q = p;
  const double* v = param_ref(q, key);
  return v ? std::optional<double>(*v) : std::nullopt;
}

const std::vector<std::string>& perturbed_keys() {
  static const std::vector<std::string> keys{"k_c1",   "b_c1", "b_c2", "k_hx",  "k_hy",
                                             "k_hphi", "b_hx", "b_hy", "b_hphi"};
  return keys;
}

SynthOutput synthesize(const SynthSpec& spec) {
  const SensorModel& sn = spec.sensor;
  check_sensor(sn);
  if (!(spec.perturb >= 0.0 && spec.perturb < 1.0)) throw InputError("--perturb: must be in [0, 1)");
  if (!(spec.rtol >= 1e-14 && spec.rtol <= 1e-4)) throw InputError("--rtol: must be in [1e-14, 1e-4]");

  // The file's samples, checked before anything runs.
  const double t_record = std::llround(sn.duration * sn.rate) / sn.rate + std::max(sn.time_offset, 0.0);
  config::check_grid_size(
      spec.limits, "--duration " + text::shortest(sn.duration) + " s at --rate " + text::shortest(sn.rate) + " Hz",
      t_record, 1.0 / sn.rate);
  const auto n = static_cast<size_t>(std::llround(sn.duration * sn.rate)) + 1;

  SynthOutput out;
  Random rnd(spec.seed);

  // The truth: perturbed coefficients (the first draws), tight tolerance, truth effects.
  model::Params p = spec.params;
  for (const auto& k : perturbed_keys()) {
    const double f = 1.0 + spec.perturb * (2.0 * rnd.uniform() - 1.0);
    *param_ref(p, k) *= f;
    out.factors[k] = f;
  }
  p.rtol = p.atol = spec.rtol;
  continue_series(p, t_record);  // a record longer than the series shows it continuing
  model::Model truth{p, {}};
  std::vector<std::function<double(std::string_view, double)>> sensor_terms;
  for (const auto& e : spec.effects) {
    TruthEffect t = make_truth_effect(e);
    if (t.force) truth.effects.push_back(t.force);
    if (t.sensor) sensor_terms.push_back(t.sensor);
  }
  out.truth = p;

  // The file's declarations.
  config::Measurement m;
  m.name = spec.name;
  m.markers = sn.markers;
  m.accelerometers = sn.accelerometers;
  m.channels = sn.channels;
  m.t.resize(n);
  for (size_t i = 0; i < n; ++i) m.t[i] = static_cast<double>(i) / sn.rate;

  // The truth read by its own instruments (analysis/truth_sensors.h, not the fit's sensor chain)
  // at the file's times, time_offset late: each channel with the sensor's own terms, its
  // low-pass, the lag and its delay.
  std::vector<TruthInstrument> instruments;
  for (const auto& ch : sn.channels) {
    TruthInstrument in;
    in.channel = ch;
    in.times = m.t;
    in.offset = sn.time_offset;
    const std::string sensor = model::find_channel(ch)->sensor;
    const auto& points = ch.starts_with("marker.") ? sn.markers : sn.accelerometers;
    if (const auto it = points.find(sensor); it != points.end()) in.point = it->second;
    const auto fault = sn.channel_sensors.find(ch), declared = sn.declared.find(ch);
    if (fault != sn.channel_sensors.end() && declared != sn.declared.end())
      throw InputError("--sensor and --declare " + ch + ": a channel's sensor is faulty or declared, not both");
    const config::SensorSpec* own = fault != sn.channel_sensors.end() ? &fault->second
                                    : declared != sn.declared.end()   ? &declared->second
                                                                      : nullptr;
    if (own) {
      in.rate = own->rate;
      in.delay = own->delay;
      in.cutoff = own->lowpass;
      in.order = own->order;
    }
    in.lag = sn.lag;
    if (!sensor_terms.empty())
      in.term = [&sensor_terms, ch](double t) {
        double v = 0.0;
        for (const auto& term : sensor_terms) v += term(ch, t);
        return v;
      };
    instruments.push_back(std::move(in));
  }
  TruthSensors sensors(p, std::move(instruments));
  sim::Options o;
  o.dt_out = 0.0;  // no grid: the instruments read the dense output
  o.t_end = t_record + 1.0 / sn.rate;
  o.max_steps = 20000000;
  o.ledger = false;
  o.observer = &sensors;
  const sim::Result r = sim::simulate(truth, o);
  out.events = r.events;

  m.notes = {"synthetic, seed " + std::to_string(spec.seed) +
             (spec.noise_seed ? ", noise seed " + std::to_string(*spec.noise_seed) : "")};
  m.sets = spec.sets;
  m.values = sensors.values();
  m.sensors = sn.declared;  // written as the file's declarations
  out.noiseless = m;

  // Noise, channel by channel in file order.
  if (spec.noise_seed) rnd = Random(*spec.noise_seed);
  for (size_t c = 0; c < sn.channels.size(); ++c) {
    const std::string& ch = sn.channels[c];
    double sigma = default_sigma(ch);
    if (auto it = sn.sigma.find(ch); it != sn.sigma.end()) {
      sigma = it->second;
    } else if (sn.relative) {
      const auto [lo, hi] = std::minmax_element(m.values[c].begin(), m.values[c].end());
      sigma = *sn.relative * (*hi - *lo);
    }
    if (!(sigma > 0.0)) continue;
    m.sigma[ch] = sigma;
    for (auto& v : m.values[c]) v += sigma * rnd.normal();
  }
  out.measurement = std::move(m);
  return out;
}

void parse_noise(std::string_view text, SensorModel& s) {
  for (const auto part : text::split(text, ',')) {
    if (part.empty()) throw InputError("--noise " + std::string(text) + ": empty item");
    const size_t eq = part.find('=');
    std::string why;
    if (eq == std::string_view::npos) {
      const auto v = units::to_si(part, units::Dim::None, &why);
      if (!v || *v < 0.0)
        throw InputError("--noise " + std::string(part) + ": expected a relative noise >= 0 or channel=sigma" +
                         (why.empty() ? "" : " (" + why + ")"));
      s.relative = *v;
      continue;
    }
    const std::string ch(text::trim(part.substr(0, eq)));
    const auto c = model::find_channel(ch);
    if (!c)
      throw InputError("--noise " + text::echo(part) + ": unknown channel '" + text::echo(ch) +
                       "' (channels: " + model::channel_list() + ")");
    const auto v = units::to_si(text::trim(part.substr(eq + 1)), c->row->dim, &why);
    if (!v || *v < 0.0) throw InputError("--noise " + text::echo(part) + ": " + (why.empty() ? "must be >= 0" : why));
    s.sigma[ch] = *v;
  }
}

void parse_channel_sensor(std::string_view option, std::string_view text,
                          std::map<std::string, config::SensorSpec>& into) {
  const std::string opt(option);
  const size_t colon = text.find(':');
  const std::string ch(text::trim(text.substr(0, colon)));
  if (colon == std::string_view::npos || !model::find_channel(ch))
    throw InputError(opt + " " + text::echo(text) +
                     ": expected CHANNEL:delay=S,lowpass=HZ,order=N,rate=HZ (channels: " + model::channel_list() + ")");
  config::SensorSpec spec;
  for (const auto part : text::split(text.substr(colon + 1), ',')) {
    const size_t eq = part.find('=');
    const std::string key(text::trim(part.substr(0, eq)));
    const units::Dim dim = key == "delay"                      ? units::Dim::Time
                           : key == "lowpass" || key == "rate" ? units::Dim::Frequency
                                                               : units::Dim::None;
    std::string why;
    const auto v =
        eq == std::string_view::npos ? std::nullopt : units::to_si(text::trim(part.substr(eq + 1)), dim, &why);
    if (!v || *v < 0.0 || (key != "delay" && key != "lowpass" && key != "order" && key != "rate") ||
        (key == "order" && (*v < 1.0 || *v > 8.0 || *v != std::floor(*v))))
      throw InputError(opt + " " + text::echo(text) + ": '" + text::echo(part) +
                       "': expected delay=S (>= 0), lowpass=HZ (>= 0), order=N (1-8) or rate=HZ (>= 0)" +
                       (why.empty() ? "" : " (" + why + ")"));
    if (key == "delay") spec.delay = *v;
    if (key == "lowpass") spec.lowpass = *v;
    if (key == "order") spec.order = static_cast<int>(*v);
    if (key == "rate") spec.rate = *v;
  }
  if (!into.emplace(ch, spec).second) throw InputError(opt + " " + ch + ": given twice");
}

void parse_point(std::string_view option, std::string_view text, std::map<std::string, model::SensorPoint>& points) {
  const size_t eq = text.find('=');
  const std::string name(text::trim(text.substr(0, eq)));
  const std::string probe = std::string(option == "--marker" ? "marker." : "acc.") + name + ".x";
  if (eq == std::string_view::npos || name.empty())
    throw InputError(std::string(option) + " " + text::echo(text) + ": expected NAME=receiver|slide,u,v");
  if (!model::find_channel(option == "--marker" ? probe : "acc." + name + ".u"))
    throw InputError(std::string(option) + " " + text::echo(name) + ": a sensor name is letters, digits, '_' or '-'");
  std::string why;
  const auto pt = config::parse_sensor_point(text.substr(eq + 1), &why);
  if (!pt) throw InputError(std::string(option) + " " + text::echo(text) + ": " + why);
  if (!points.emplace(name, *pt).second) throw InputError(std::string(option) + " " + name + ": given twice");
}

TruthSetting parse_effect(std::string_view text) {
  TruthSetting t;
  const size_t colon = text.find(':');
  t.name = std::string(text::trim(text.substr(0, colon)));
  const TruthSpec& spec = truth_spec(t.name);  // throws on an unknown name
  if (colon == std::string_view::npos || text::trim(text.substr(colon + 1)).empty()) return t;
  for (const auto part : text::split(text.substr(colon + 1), ',')) {
    const size_t eq = part.find('=');
    if (eq == std::string_view::npos)
      throw InputError("--effect " + text::echo(text) + ": expected NAME:param=value,..., got '" + text::echo(part) +
                       "'");
    const std::string key(text::trim(part.substr(0, eq)));
    auto it = std::find_if(spec.params.begin(), spec.params.end(), [&](const auto& p) { return p.name == key; });
    // An unknown name: make_truth_effect's message, with the nearest one.
    if (it == spec.params.end()) make_truth_effect({t.name, {{key, 0.0}}});
    const units::Dim dim = it->dim;
    std::string why;
    const auto v = units::to_si(text::trim(part.substr(eq + 1)), dim, &why);
    if (!v) throw InputError("--effect " + t.name + ": " + key + ": " + why);
    t.params[key] = *v;
  }
  make_truth_effect(t);  // validates names and ranges now, with the effect's messages
  return t;
}

}  // namespace recoil::analysis
