// recoil synth: seeded and byte-for-byte deterministic, blind, noise as declared, the sensor
// model (offset, lag), and truth forms that differ from the library's (no inverse crime).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "analysis/synth.h"
#include "common/error.h"
#include "config/measurement.h"
#include "model/effect_library.h"
#include "sim/simulator.h"

using namespace recoil;
using analysis::SynthSpec;

namespace {

// A short, fast experiment: the first 40 ms of a shot (the whole firing cycle).
SynthSpec short_spec(std::vector<analysis::TruthSetting> effects = {}, std::uint64_t seed = 7) {
  SynthSpec s;
  s.effects = std::move(effects);
  s.sensor.duration = 0.04;
  s.seed = seed;
  s.rtol = 1e-10;
  return s;
}

double rms(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

// The minimum of f on [lo, hi] by golden sections (`iterations` of them): where and its value.
struct Minimum {
  double x, f;
};
template <class F>
Minimum golden_section(const F& f, double lo, double hi, int iterations) {
  const double g = (std::sqrt(5.0) - 1) / 2;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = f(x1), f2 = f(x2);
  for (int i = 0; i < iterations; ++i) {
    if (f1 < f2)
      hi = x2, x2 = x1, f2 = f1, x1 = hi - g * (hi - lo), f1 = f(x1);
    else
      lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (hi - lo), f2 = f(x2);
  }
  return f1 < f2 ? Minimum{x1, f1} : Minimum{x2, f2};
}

double std_dev(const std::vector<double>& a, const std::vector<double>& b) {
  double mean = 0;
  for (size_t i = 0; i < a.size(); ++i) mean += a[i] - b[i];
  mean /= static_cast<double>(a.size());
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i] - mean) * (a[i] - b[i] - mean);
  return std::sqrt(sum / static_cast<double>(a.size() - 1));
}

}  // namespace

TEST(Synth, SameSeedGivesTheSameFileByteForByteAndAnotherSeedAnother) {
  auto spec = short_spec({{"rail_friction", {{"F_f", 6.0}}}});
  spec.perturb = 0.1;
  const std::string a = config::measurement_csv(analysis::synthesize(spec).measurement);
  const std::string b = config::measurement_csv(analysis::synthesize(spec).measurement);
  EXPECT_EQ(a, b);
  spec.seed = 8;
  const std::string c = config::measurement_csv(analysis::synthesize(spec).measurement);
  EXPECT_NE(a, c);
  // The file reads back as a valid measurement with the declared channels.
  const auto m = config::parse_measurement(a, "synth.csv");
  EXPECT_EQ(m.channels, (std::vector<std::string>{"phi", "x_r", "y_r", "s"}));
  EXPECT_EQ(m.t.size(), 801u);
  EXPECT_EQ(m.t.back(), 0.04);
}

TEST(Synth, FileIsBlind) {
  std::vector<analysis::TruthSetting> all;
  for (const auto& s : analysis::truth_specs()) all.push_back({s.name, {}});
  auto spec = short_spec(all);
  spec.sets = {"spring.k=1200"};
  spec.params.k = 1200;
  const auto out = analysis::synthesize(spec);
  const std::string text = config::measurement_csv(out.measurement);
  for (const auto& s : analysis::truth_specs()) EXPECT_EQ(text.find(s.name), std::string::npos) << s.name;
  EXPECT_EQ(text.find("truth"), std::string::npos);
  EXPECT_EQ(text.find("effect"), std::string::npos);
  // Metadata: the note, the experiment's set, the sigmas; nothing else.
  EXPECT_TRUE(text.starts_with("# note: synthetic, seed 7\n# set: spring.k=1200\n# sigma.")) << text.substr(0, 200);
  EXPECT_EQ(out.measurement.notes, (std::vector<std::string>{"synthetic, seed 7"}));
}

TEST(Synth, NoiseHasTheDeclaredSigma) {
  auto spec = short_spec();
  spec.sensor.duration = 0.1;
  analysis::parse_noise("x_r=2e-5,phi=1e-4,s=40 um", spec.sensor);
  const auto out = analysis::synthesize(spec);
  const auto& m = out.measurement;
  EXPECT_EQ(m.sigma.at("x_r"), 2e-5);
  EXPECT_EQ(m.sigma.at("phi"), 1e-4);
  EXPECT_DOUBLE_EQ(m.sigma.at("s"), 4e-5);
  EXPECT_EQ(m.sigma.at("y_r"), analysis::default_sigma("y_r"));
  for (size_t c = 0; c < m.channels.size(); ++c) {
    const double s = std_dev(m.values[c], out.noiseless.values[c]);
    EXPECT_NEAR(s / m.sigma.at(m.channels[c]), 1.0, 0.1) << m.channels[c];
  }
}

TEST(Synth, RelativeNoiseIsAFractionOfEachChannelsRangeAndZeroIsNoiseless) {
  auto spec = short_spec();
  analysis::parse_noise("0.01", spec.sensor);
  const auto out = analysis::synthesize(spec);
  const auto& s = out.noiseless.values[3];
  const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
  EXPECT_DOUBLE_EQ(out.measurement.sigma.at("s"), 0.01 * (*hi - *lo));
  auto quiet = short_spec();
  analysis::parse_noise("0", quiet.sensor);
  const auto q = analysis::synthesize(quiet);
  EXPECT_TRUE(q.measurement.sigma.empty());
  EXPECT_EQ(q.measurement.values, q.noiseless.values);
  EXPECT_EQ(config::measurement_csv(q.measurement).find("# sigma"), std::string::npos);
}

TEST(Synth, ParsesEffectsAndNoiseAndNamesTheBadPart) {
  const auto e = analysis::parse_effect("rail_friction:F_f=6 N,v_s=0.2");
  EXPECT_EQ(e.name, "rail_friction");
  EXPECT_EQ(e.params.at("F_f"), 6.0);
  EXPECT_EQ(e.params.at("v_s"), 0.2);
  EXPECT_EQ(analysis::parse_effect("barrel_whip").params.size(), 0u);
  auto what = [](auto f) {
    try {
      f();
    } catch (const InputError& err) {
      return std::string(err.what());
    }
    return std::string("(no error)");
  };
  EXPECT_TRUE(what([] {
                analysis::parse_effect("rail_frictio:F_f=1");
              }).starts_with("unknown effect 'rail_frictio', did you mean 'rail_friction'?"));
  EXPECT_TRUE(what([] {
                analysis::parse_effect("rail_friction:F_g=1");
              }).starts_with("effect rail_friction: unknown parameter 'F_g', did you mean 'F_f'?"));
  EXPECT_EQ(what([] { analysis::parse_effect("rail_friction:F_f=6 mm"); }),
            "--effect rail_friction: F_f: unit of the wrong dimension: expected N (or a unit of the same dimension)");
  EXPECT_TRUE(
      what([] { analysis::parse_effect("return_bounce:e=2"); }).starts_with("effect return_bounce: e: must be in"));
  analysis::SensorModel s;
  EXPECT_TRUE(
      what([&] { analysis::parse_noise("x_q=1e-5", s); }).starts_with("--noise x_q=1e-5: unknown channel 'x_q'"));
  auto bad = short_spec();
  bad.sensor.channels = {"phi", "velocity"};
  EXPECT_TRUE(what([&] { analysis::synthesize(bad); }).starts_with("--channels: unknown channel 'velocity'"));
}

TEST(Synth, TimeOffsetReadsTheTruthLaterAndLagSmoothsIt) {
  auto base = short_spec();
  analysis::parse_noise("0", base.sensor);
  const auto a = analysis::synthesize(base);
  // One sample interval late: the same values shifted by one sample, exactly.
  auto shifted = base;
  shifted.sensor.time_offset = 1.0 / base.sensor.rate;
  const auto b = analysis::synthesize(shifted);
  for (size_t c = 0; c < 4; ++c)
    for (size_t i = 0; i + 1 < a.noiseless.t.size(); ++i)
      ASSERT_NEAR(b.noiseless.values[c][i], a.noiseless.values[c][i + 1], 1e-12) << c << " " << i;
  // Between the truth's grid points: within a small fraction of the noise of the reference
  // sampled there directly.
  auto odd = base;
  odd.sensor.time_offset = 7.3e-6;
  const auto o = analysis::synthesize(odd);
  auto fine = base;
  fine.sensor.rate = 1.0 / 1e-7;  // reads every 0.1 us (dense output there)
  fine.sensor.duration = 0.01;
  const auto f = analysis::synthesize(fine);
  for (size_t i = 0; i < 190; ++i) {  // t + offset up to 9.5 ms, through the backstop impact
    const size_t k = static_cast<size_t>(std::llround((o.noiseless.t[i] + 7.3e-6) * 1e7));
    EXPECT_NEAR(o.noiseless.values[3][i], f.noiseless.values[3][k], 2e-6) << i;
  }
  // A lag delays and flattens: the slide peak is lower and later.
  auto lagged = base;
  lagged.sensor.lag = 5e-4;
  const auto l = analysis::synthesize(lagged);
  const auto& s0 = a.noiseless.values[3];
  const auto& s1 = l.noiseless.values[3];
  const auto p0 = std::max_element(s0.begin(), s0.end()), p1 = std::max_element(s1.begin(), s1.end());
  EXPECT_LT(*p1, *p0);
  EXPECT_GT(p1 - s1.begin(), p0 - s0.begin());
}

// A declared sensor (--declare) is read like the same faulty one (--sensor) and written to the
// file as its declaration, so that the fit reads the model through it; a channel has one or the
// other, on a channel of the record.
TEST(Synth, DeclaredSensorsAreAppliedAndWrittenFaultsAreNot) {
  config::SensorSpec spec;
  spec.delay = 1e-4;
  spec.lowpass = 2000.0;
  spec.order = 2;
  SynthSpec declared = short_spec(), faulty = short_spec();
  declared.sensor.declared["s"] = spec;
  faulty.sensor.channel_sensors["s"] = spec;
  const auto a = analysis::synthesize(declared), b = analysis::synthesize(faulty);
  ASSERT_EQ(a.measurement.sensors.count("s"), 1u);
  EXPECT_EQ(a.measurement.sensors.at("s"), spec);
  EXPECT_TRUE(b.measurement.sensors.empty());
  EXPECT_EQ(a.noiseless.values, b.noiseless.values);
  const std::string text = config::measurement_csv(a.measurement);
  EXPECT_NE(text.find("# lowpass.s: 2000, order 2"), std::string::npos) << text.substr(0, 400);
  const auto read = config::parse_measurement(text, "synth.csv");  // what a fit reads
  ASSERT_EQ(read.sensors.count("s"), 1u) << text.substr(0, 400);
  EXPECT_EQ(read.sensors.at("s"), spec);

  SynthSpec both = declared;
  both.sensor.channel_sensors["s"] = spec;
  EXPECT_THROW(analysis::synthesize(both), InputError);
  SynthSpec elsewhere = short_spec();
  elsewhere.sensor.declared["F_h"] = spec;  // not among the channels
  EXPECT_THROW(analysis::synthesize(elsewhere), InputError);
  std::map<std::string, config::SensorSpec> parsed;
  analysis::parse_channel_sensor("--declare", "acc.g.u:lowpass=5kHz,order=2,rate=2kHz,delay=20us", parsed);
  EXPECT_EQ(parsed.at("acc.g.u").rate, 2000.0);
  EXPECT_EQ(parsed.at("acc.g.u").lowpass, 5000.0);
  EXPECT_NEAR(parsed.at("acc.g.u").delay, 20e-6, 1e-18);
  EXPECT_THROW(analysis::parse_channel_sensor("--declare", "s:rate=-1", parsed), InputError);
}

TEST(Synth, PerturbationIsSeededAndBounded) {
  auto spec = short_spec();
  spec.perturb = 0.2;
  const auto a = analysis::synthesize(spec);
  ASSERT_EQ(a.factors.size(), analysis::perturbed_keys().size());
  bool any_off = false;
  for (const auto& [k, f] : a.factors) {
    EXPECT_GE(f, 0.8) << k;
    EXPECT_LE(f, 1.2) << k;
    any_off |= std::abs(f - 1.0) > 0.01;
  }
  EXPECT_TRUE(any_off);
  EXPECT_DOUBLE_EQ(a.truth.k_hx, model::Params{}.k_hx * a.factors.at("k_hx"));
  EXPECT_EQ(a.truth.rtol, 1e-10);
  EXPECT_EQ(analysis::synthesize(spec).factors, a.factors);
}

TEST(SynthTruth, EveryLibraryEffectHasATruthFormOfItsOwn) {
  // The bench's measurements come from these forms: a library effect without one could not be
  // tested blind, and one equal to the library's would be an inverse crime.
  for (const auto& lib : model::effect_specs()) {
    const auto* truth = [&]() -> const analysis::TruthSpec* {
      for (const auto& t : analysis::truth_specs())
        if (t.name == lib.name) return &t;
      return nullptr;
    }();
    ASSERT_NE(truth, nullptr) << lib.name << " has no truth form in analysis/synth_truth.cc";
    EXPECT_TRUE(truth->in_library()) << lib.name;
    EXPECT_FALSE(truth->form.empty()) << lib.name;
    EXPECT_NE(truth->form, lib.form) << lib.name;
  }
  size_t in_library = 0;
  for (const auto& t : analysis::truth_specs()) in_library += t.in_library();
  EXPECT_EQ(in_library, model::effect_specs().size());
  EXPECT_FALSE(analysis::truth_spec("barrel_whip").in_library());
}

TEST(SynthTruth, EveryTruthEffectChangesTheMeasurement) {
  auto quiet = short_spec();
  quiet.sensor.duration = 0.1;
  analysis::parse_noise("0", quiet.sensor);
  const auto nominal = analysis::synthesize(quiet);
  for (const auto& spec : analysis::truth_specs()) {
    auto s = quiet;
    s.effects = {{spec.name, {}}};
    if (spec.name == "muscle_reaction") s.effects[0].params = {{"t_lat", 0.04}};
    // The default buffer (40 N s/m over 1.5 mm) nearly stops the slide before it locks, so the
    // default rebound is small (0.16 noise RMS); a livelier restitution is what the bench uses.
    if (spec.name == "return_bounce") s.effects[0].params = {{"e", 0.6}, {"b_buf", 5.0}};
    const auto out = analysis::synthesize(s);
    double change = 0;
    for (size_t c = 0; c < 4; ++c) {
      const double scale = c == 0 ? 2e-4 : c == 3 ? 2e-5 : 1e-5;  // the default noise
      change = std::max(change, rms(out.noiseless.values[c], nominal.noiseless.values[c]) / scale);
    }
    EXPECT_GT(change, 0.3) << spec.name << " is invisible at the default noise";
  }
}

// No inverse crime: the best library rail friction (F_f fitted to the truth's slide travel)
// does not reproduce the truth's Stribeck friction exactly.
TEST(SynthTruth, TruthRailFrictionIsNotTheLibraryForm) {
  auto quiet = short_spec({{"rail_friction", {{"F_f", 8.0}}}});
  analysis::parse_noise("0", quiet.sensor);
  const auto truth = analysis::synthesize(quiet);
  const auto& s_truth = truth.noiseless.values[3];
  auto misfit = [&](double F_f) {
    model::Params p;
    p.rtol = p.atol = 1e-10;
    const model::Model m{p, {model::make_effect("rail_friction", {{"F_f", F_f}})}};
    sim::Options o;
    o.dt_out = 1.0 / quiet.sensor.rate;
    o.t_end = quiet.sensor.duration + 1e-4;
    const auto r = sim::simulate(m, o);
    std::vector<double> s(s_truth.size());
    for (size_t i = 0; i < s.size(); ++i) s[i] = r.samples[i].x[3];
    return rms(s, s_truth);
  };
  const double best = golden_section(misfit, 4.0, 16.0, 18).f;  // over F_f
  const double zero = misfit(0.1);
  EXPECT_LT(best, 0.5 * zero);  // the library form explains most of it ...
  EXPECT_GT(best, 2e-7);        // ... but not exactly (integration error is ~1e-9 m)
  EXPECT_GT(best / zero, 1e-3);
}

// No inverse crime, on the forces: for every library effect, its library form with the
// parameters that fit the truth form's generalized force best (along the nominal firing cycle,
// at the truth's default parameters) still leaves a residual of at least kFormFloor of the truth
// force's RMS. A truth form that nested the library form (a parameter value at which the two are
// equal) or differed from it only in a parameter would leave ~0. The search: coordinate-wise
// golden sections over each library parameter within its bounds (log-spaced where the bounds are
// positive), 12 sweeps from the library's defaults; a better optimum only lowers the
// residual, so the floor is checked against the best found.
namespace {

constexpr double kFormFloor = 0.05;

struct CycleSample {
  model::Vec4 q, qd;
  model::EffectContext c;
};

// The nominal first shot's cycle, every 20 us, with the context an effect sees.
std::vector<CycleSample> nominal_cycle(const model::Params& p) {
  sim::Options o;
  o.dt_out = 2e-5;
  o.t_end = 0.12;
  const auto r = sim::simulate(p, o);
  std::vector<CycleSample> out;
  bool past_max = false;
  double s_prev = 0;
  for (const auto& smp : r.samples) {
    CycleSample cs;
    for (int i = 0; i < 4; ++i) cs.q[i] = smp.x[static_cast<size_t>(i)], cs.qd[i] = smp.x[static_cast<size_t>(i) + 4];
    const double s = smp.x[3];
    past_max = past_max || (smp.free && s < s_prev && smp.x[7] < 0);
    s_prev = s;
    cs.c.t = cs.c.tau = smp.t;
    cs.c.shot = 0;
    cs.c.slide_free = smp.free;
    cs.c.regions.backstop = s >= p.s_max - p.e_1;
    cs.c.regions.front = s < p.e_2;
    cs.c.counter_recoil = past_max;
    out.push_back(cs);
  }
  return out;
}

// The forces of an effect along the cycle, component-major (4 x n).
std::vector<double> forces_along(const model::Effect& e, const model::Params& p, const std::vector<CycleSample>& cyc) {
  std::vector<double> f;
  f.reserve(4 * cyc.size());
  for (const auto& cs : cyc) {
    const auto v = e.force(p, cs.q, cs.qd, cs.c);
    for (int i = 0; i < 4; ++i) f.push_back(v[i]);
  }
  return f;
}

// sum over components of |a_i - b_i|^2 / |b_i|^2 (components where b acts), over their count.
double relative_misfit(const std::vector<double>& a, const std::vector<double>& b) {
  double num[4] = {0, 0, 0, 0}, den[4] = {0, 0, 0, 0};
  for (size_t k = 0; k < a.size(); ++k) {
    num[k % 4] += (a[k] - b[k]) * (a[k] - b[k]);
    den[k % 4] += b[k] * b[k];
  }
  double sum = 0;
  int acting = 0;
  for (int i = 0; i < 4; ++i)
    if (den[i] > 0) sum += num[i] / den[i], ++acting;
  return acting ? std::sqrt(sum / acting) : 0.0;
}

}  // namespace

TEST(SynthTruth, EveryTruthFormDiffersFromTheBestFittingLibraryForm) {
  model::Params p;
  const auto cycle = nominal_cycle(p);
  // The best fit of the library form to `target`, from the library's defaults moved by `start`.
  auto best_fit = [&](const model::EffectSpec& lib, const std::vector<double>& target, double start) {
    std::vector<double> x = model::effect_values(lib, {});
    for (size_t k = 0; k < x.size(); ++k) x[k] = std::clamp(x[k] * start, lib.params[k].lower, lib.params[k].upper);
    auto misfit = [&](const std::vector<double>& v) {
      return relative_misfit(forces_along(*model::make_effect(lib.name, v), p, cycle), target);
    };
    double best = misfit(x);
    for (int sweep = 0; sweep < 12; ++sweep)
      for (size_t k = 0; k < x.size(); ++k) {
        const auto& ps = lib.params[k];
        const bool log_scale = ps.lower > 0;
        auto at = [&](double u) {
          auto v = x;
          v[k] = log_scale ? std::exp(u) : u;
          return misfit(v);
        };
        const Minimum m = log_scale ? golden_section(at, std::log(ps.lower), std::log(ps.upper), 40)
                                    : golden_section(at, ps.lower, ps.upper, 40);
        if (m.f < best) best = m.f, x[k] = log_scale ? std::exp(m.x) : m.x;
      }
    return best;
  };
  for (const auto& lib : model::effect_specs()) {
    const auto truth = analysis::make_truth_effect({lib.name, {}});
    ASSERT_NE(truth.force, nullptr) << lib.name;
    // The search's own check: the library form's force, from a start 30 % off, is found again.
    const auto own = forces_along(*model::make_effect(lib.name, model::effect_values(lib, {})), p, cycle);
    if (std::any_of(own.begin(), own.end(), [](double f) { return f != 0.0; })) {
      EXPECT_LT(best_fit(lib, own, 1.3), 0.01) << lib.name << ": the search does not find the library form itself";
    }
    const double best = best_fit(lib, forces_along(*truth.force, p, cycle), 1.0);
    EXPECT_GT(best, kFormFloor) << lib.name << ": the library form fits the truth form's force to " << best
                                << " of its RMS: the truth nests the library form (an inverse crime)";
    std::printf("%-16s best library fit leaves %.3f of the truth force's RMS\n", lib.name.c_str(), best);
  }
}
