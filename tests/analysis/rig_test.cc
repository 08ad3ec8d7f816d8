// Data as test rigs record it: markers and accelerometers checked against finite differences
// of the simulated trajectory, the sensor declarations (rate, lowpass, delay) against their
// definitions, and synth -> calibrate recovering the truth from a markers + accelerometer file
// written the way a spreadsheet writes it (BOM, CRLF, units in the header); spreadsheet exports
// with decimal commas and slower sensors' empty cells; and diagnose attributing a library effect
// hidden in a markers + accelerometer file.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "analysis/calibrate.h"
#include "analysis/diagnose.h"
#include "analysis/observe.h"
#include "analysis/sensor_chain.h"
#include "analysis/synth.h"
#include "common/error.h"
#include "common/text.h"
#include "config/loader.h"
#include "config/measurement.h"
#include "model/breech.h"
#include "model/channels.h"
#include "sim/simulator.h"

using namespace recoil;

namespace {

// Lab position of a body point by plain trigonometry (the point rotated by phi with y up and x
// rearward, then carried by the receiver): the definition, written out independently.
Eigen::Vector2d lab_point(const sim::State& x, bool on_slide, double u, double v) {
  const double phi = x[0], uu = u + (on_slide ? x[3] : 0.0);
  return {x[1] + uu * std::cos(phi) + v * std::sin(phi), x[2] - uu * std::sin(phi) + v * std::cos(phi)};
}

// The one error line of parsing `text`, or "" when it parses.
std::string rig_parse_error(const std::string& text) {
  try {
    config::parse_measurement(text, "rig.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool near_event(const sim::Result& r, double t, double window) {
  for (const auto& e : r.events)
    if (std::abs(e.t - t) < window) return true;
  return false;
}

}  // namespace

TEST(RigChannels, ASlideMarkerAtTheSlideMassCentreIsTheModelsSlidePosition) {
  const model::Params p;
  sim::Options o;
  o.dt_out = 1e-4;
  o.t_end = 0.03;
  const auto r = sim::simulate(p, o);
  const auto pr = [&] {
    config::Measurement m;
    m.markers["c"] = {model::Body::Slide, p.b, p.a};
    m.channels = {"marker.c.x", "marker.c.y"};
    return analysis::probes(m);
  }();
  for (size_t j = 0; j < r.samples.size(); j += 7) {
    const auto d = sim::derive(p, r.samples[j].x);
    const auto k = analysis::kinematics(r, j);
    EXPECT_NEAR(analysis::channel_value(p, k, pr[0]), d.x_s, 1e-15) << r.samples[j].t;
    EXPECT_NEAR(analysis::channel_value(p, k, pr[1]), d.y_s, 1e-15) << r.samples[j].t;
  }
}

TEST(RigChannels, AccelerometerReadingsAreTheSecondDifferenceOfTheMarkerPathMinusGravity) {
  model::Params p;
  p.rtol = p.atol = 1e-12;
  sim::Options o;
  o.dt_out = 2e-6;
  o.t_end = 0.03;
  o.accelerations = true;
  const auto r = sim::simulate(p, o);
  ASSERT_EQ(r.accelerations.size(), r.samples.size());

  struct Point {
    const char* name;
    bool slide;
    double u, v;
  };
  const Point points[] = {{"rcv", false, 0.03, -0.04}, {"sld", true, -0.05, 0.015}};
  config::Measurement m;
  for (const auto& pt : points)
    m.accelerometers[pt.name] = {pt.slide ? model::Body::Slide : model::Body::Receiver, pt.u, pt.v};
  m.channels = {"acc.rcv.u", "acc.rcv.v", "acc.sld.u", "acc.sld.v"};
  const auto pr = analysis::probes(m);

  const double h = o.dt_out;
  for (size_t q = 0; q < 2; ++q) {
    const Point& pt = points[q];
    double peak = 0.0, worst = 0.0, worst_t = 0.0;
    size_t compared = 0;
    for (size_t j = 1; j + 1 < r.samples.size(); ++j) {
      const double t = r.samples[j].t;
      // Second differences straddle no jump of q'' (shot, impacts, lock-up).
      // Nor the breech phase, whose tabulated load has kinks and ends with a jump at no event.
      const auto& before = r.samples[j - 1].load;
      const auto& after = r.samples[j + 1].load;
      // And the contact zones' edges (s = e_2, s = s_max - e_1), where the damper switches.
      const double s0 = r.samples[j - 1].x[3], s1 = r.samples[j + 1].x[3];
      auto crosses = [&](double edge) { return (s0 - edge) * (s1 - edge) <= 0.0; };
      if (near_event(r, t, 3 * h) || r.samples[j - 1].free != r.samples[j + 1].free || before.P_s != 0.0 ||
          after.P_s != 0.0 || before.Q != 0.0 || after.Q != 0.0 || crosses(p.e_2) || crosses(p.s_max - p.e_1))
        continue;
      const auto a = lab_point(r.samples[j - 1].x, pt.slide, pt.u, pt.v);
      const auto b = lab_point(r.samples[j].x, pt.slide, pt.u, pt.v);
      const auto c = lab_point(r.samples[j + 1].x, pt.slide, pt.u, pt.v);
      const Eigen::Vector2d acc = (a - 2 * b + c) / (h * h);
      const Eigen::Vector2d f(acc[0], acc[1] + p.g);  // specific force: gravity pulls down
      const double phi = r.samples[j].x[0];
      const double fu = f[0] * std::cos(phi) - f[1] * std::sin(phi);
      const double fv = f[0] * std::sin(phi) + f[1] * std::cos(phi);
      const auto k = analysis::kinematics(r, j);
      const double mu = analysis::channel_value(p, k, pr[2 * q]), mv = analysis::channel_value(p, k, pr[2 * q + 1]);
      peak = std::max({peak, std::abs(fu), std::abs(fv)});
      if (std::max(std::abs(mu - fu), std::abs(mv - fv)) > worst) worst_t = t;
      worst = std::max({worst, std::abs(mu - fu), std::abs(mv - fv)});
      ++compared;
    }
    EXPECT_GT(compared, r.samples.size() * 9 / 10) << pt.name;
    EXPECT_GT(peak, 1000.0) << pt.name;  // the shot shakes it by far more than g
    EXPECT_LT(worst, 2e-3 * peak) << pt.name << ": worst " << worst << " at t = " << worst_t << " of peak " << peak;
  }
}

TEST(RigChannels, AtRestTheAccelerometerReadsGravityAlongTheBodyAxes) {
  const model::Params p;
  sim::Options o;
  o.dt_out = 1e-4;
  o.t_end = 0.0;
  o.accelerations = true;
  const auto r = sim::simulate(p, o);
  ASSERT_FALSE(r.samples.empty());
  config::Measurement m;
  m.accelerometers["a"] = {model::Body::Receiver, 0.02, 0.01};
  m.channels = {"acc.a.u", "acc.a.v"};
  const auto pr = analysis::probes(m);
  const auto k = analysis::kinematics(r, 0);
  const double phi = r.samples[0].x[0];
  // Resting in the static equilibrium: a = 0, so the reading is -g rotated into the body: (0, +g)
  // in the lab, (-g sin phi, g cos phi) on (e_u, e_v).
  EXPECT_NEAR(analysis::channel_value(p, k, pr[0]), -p.g * std::sin(phi), 1e-6);
  EXPECT_NEAR(analysis::channel_value(p, k, pr[1]), p.g * std::cos(phi), 1e-6);
}

namespace {

// The output of `f` (settled at u(0)) at the times `at`, under the input u(t), on steps of h.
std::vector<double> filter_response(analysis::LowPass f, const std::function<double(double)>& u, double h,
                                    const std::vector<double>& at) {
  f.settle(u(0.0));
  std::vector<double> out;
  double t = 0.0;
  for (double target : at) {
    for (; t + 0.5 * h < target; t += h) {
      std::array<double, 4> x{};
      for (size_t i = 0; i < 4; ++i) x[i] = u(t + analysis::LowPass::kNodes[i] * h);
      f.step(h, x);
    }
    out.push_back(f.output());
  }
  return out;
}

}  // namespace

TEST(RigSensors, AFirstOrderLowpassFollowsAStepAsOneMinusTheExponential) {
  const double h = 1e-5, fc = 2000.0, tau = 1.0 / (2 * std::numbers::pi * fc);
  // A unit step at t = 0+ (the filter settled at 0 before it).
  analysis::LowPass f = analysis::LowPass::butterworth(fc, 1);
  f.settle(0.0);
  for (int j = 1; j <= 400; ++j) {
    f.step(h, {1.0, 1.0, 1.0, 1.0});
    if (j % 50 == 0) {
      EXPECT_NEAR(f.output(), 1.0 - std::exp(-j * h / tau), 1e-12) << j;
    }
  }
}

// A lag much faster than its steps (|p| h = 100): the kernel integrated against the input's cubic.
TEST(RigSensors, AFastLagOnLongStepsIsExactForACubicInput) {
  const double tau = 1e-7, h = 1e-5;
  const auto u = [](double t) { return 1e3 * t + 2e6 * t * t - 5e9 * t * t * t; };
  const auto du = [](double t) { return 1e3 + 4e6 * t - 15e9 * t * t; };
  const auto ddu = [](double t) { return 4e6 - 30e9 * t; };
  const auto y =
      filter_response(analysis::LowPass::butterworth(1.0 / (2 * std::numbers::pi * tau), 1), u, h, {1e-4, 2e-4, 3e-4});
  // Long after the start: y = u - tau u' + tau^2 u'' - tau^3 u''' (the series of 1 / (1 + tau s)).
  for (size_t j = 0; j < y.size(); ++j) {
    const double t = 1e-4 * (j + 1.0);
    EXPECT_NEAR(y[j], u(t) - tau * du(t) + tau * tau * ddu(t) + tau * tau * tau * 30e9, 1e-12 * std::abs(u(t))) << t;
  }
}

TEST(RigSensors, AButterworthLowpassHasUnitGainAtDcHalfPowerAtTheCutoffAndItsClosedFormStepResponse) {
  const double fc = 5000.0, w = 2 * std::numbers::pi * fc, h = 2e-5;
  for (int order : {2, 3, 4, 8}) {
    const auto f = analysis::LowPass::butterworth(fc, order);
    // DC: settled at 3, it stays at 3.
    EXPECT_NEAR(filter_response(f, [](double) { return 3.0; }, h, {1e-3}).front(), 3.0, 1e-10) << order;
    // A sine at the cutoff: after the transient, amplitude 1 / sqrt(2); at twice the cutoff
    // 1 / sqrt(1 + 2^(2n)) (|H|^2 = 1 / (1 + (f / fc)^(2n))).
    for (double ratio : {1.0, 2.0}) {
      std::vector<double> at;
      for (int j = 0; j < 400; ++j) at.push_back(4e-3 + j * 1e-6);  // two periods at the cutoff, four at twice it
      const auto y = filter_response(
          f, [&](double t) { return std::sin(ratio * w * t); }, 1e-6, at);
      // The amplitude of the sine fitted over whole periods.
      double a = 0.0, b = 0.0;
      for (size_t j = 0; j < at.size(); ++j) {
        a += 2.0 / at.size() * y[j] * std::sin(ratio * w * at[j]);
        b += 2.0 / at.size() * y[j] * std::cos(ratio * w * at[j]);
      }
      const double amp = std::hypot(a, b);
      EXPECT_NEAR(amp, 1.0 / std::sqrt(1.0 + std::pow(ratio, 2 * order)), 1e-6) << order << " " << ratio;
    }
  }
  // Order 2: the step response of s^2 + sqrt(2) w s + w^2, zeta = 1 / sqrt(2):
  // 1 - e^{-zeta w t} (cos w_d t + zeta / sqrt(1 - zeta^2) sin w_d t), w_d = w sqrt(1 - zeta^2).
  const double zeta = 1.0 / std::sqrt(2.0), wd = w * std::sqrt(1.0 - zeta * zeta);
  analysis::LowPass f = analysis::LowPass::butterworth(fc, 2);
  f.settle(0.0);
  for (int j = 1; j <= 100; ++j) {
    f.step(h / 4, {1.0, 1.0, 1.0, 1.0});
    const double t = j * h / 4;
    const double exact =
        1.0 - std::exp(-zeta * w * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
    EXPECT_NEAR(f.output(), exact, 1e-12) << t;
  }
}

TEST(RigSensors, DelayAndOwnSamplingReadTheModelEarlierAndHeld) {
  config::SensorSpec s;
  s.delay = 20e-6;
  EXPECT_NEAR(analysis::read_times({1e-3}, 0.0, s).front(), 1e-3 - 20e-6, 1e-18);
  s.delay = 0.0;
  s.rate = 1000.0;  // held at k ms
  EXPECT_NEAR(analysis::read_times({2.7e-3}, 0.0, s).front(), 2e-3, 1e-18);
  EXPECT_NEAR(analysis::read_times({2.7e-3}, 5e-6, s).front(), 2e-3 + 5e-6, 1e-18);
}

// An accelerometer sample at or past an event reads the equations of motion after it: at bullet
// exit P_s has ended, at backstop contact the contact force acts; just before, neither.
TEST(RigSensors, AnAccelerometerSampleAtAnEventReadsTheSideOfTheJumpItLiesOn) {
  const auto cfg = config::load_default({});
  const model::Model m{cfg.params, {}};
  const model::Params& p = cfg.params;
  config::Measurement d;
  d.accelerometers["sl"] = {model::Body::Slide, -0.05, 0.01};
  d.channels = {"acc.sl.u"};
  // The events of the run an observation of samples up to 10 ms makes (the same run each time).
  d.t = {0.0, 1e-3, 2e-3, 0.01};
  d.values.assign(1, std::vector<double>(4));
  const auto run = analysis::observe(m, d, 0.0, {.at_samples = true}).result;
  const analysis::Probe pr = analysis::probes(d).front();
  for (const auto& ev : run.events) {
    if (ev.type != model::EventType::bullet_exit && ev.type != model::EventType::backstop_contact) continue;
    d.t = {0.0, std::nextafter(ev.t, 0.0), ev.t, 0.01};
    const auto obs = analysis::observe(m, d, 0.0, {.at_samples = true});
    // The state is continuous there; q'' from the model's functions on either side.
    model::Kinematics k = analysis::kinematics(ev.x);
    const bool exit = ev.type == model::EventType::bullet_exit;
    const bool front = exit && ev.x[3] < p.e_2;
    k.qdd = model::accel_free(p, k.q, k.qd, exit ? model::breech_load(p, ev.t, true) : model::BreechLoad{},
                              model::Regions{false, front});
    const double pre = analysis::channel_value(p, k, pr);
    k.qdd = model::accel_free(p, k.q, k.qd, {}, model::Regions{!exit, front});
    const double post = analysis::channel_value(p, k, pr);
    ASSERT_GT(std::abs(post - pre), 1e4) << model::name(ev.type);  // the jump: > 1000 g
    EXPECT_NEAR(obs.values[0][1], pre, 1e-4 * std::abs(post - pre)) << model::name(ev.type);
    EXPECT_NEAR(obs.values[0][2], post, 1e-4 * std::abs(post - pre)) << model::name(ev.type);
  }
}

TEST(RigSensors, ObservationAppliesTheFilesDelayToItsChannel) {
  const auto cfg = config::load_default({});
  config::Measurement plain;
  plain.channels = {"s"};
  for (int i = 0; i <= 200; ++i) plain.t.push_back(i * 2e-5);
  plain.values.assign(1, std::vector<double>(plain.t.size()));
  config::Measurement delayed = plain;
  delayed.sensors["s"].delay = 1e-4;
  const model::Model m{cfg.params, {}};
  const auto a = analysis::observe(m, plain, 0.0), b = analysis::observe(m, delayed, 0.0);
  for (size_t i = 5; i < plain.t.size(); ++i) EXPECT_NEAR(b.values[0][i], a.values[0][i - 5], 1e-12) << i;
}

// Rig files: two slide markers, a receiver marker and a receiver accelerometer at
// 10 kHz, written with a BOM, CRLF and units in the header, calibrate to the truth they were
// made with.
TEST(RigCalibration, MarkersAndAnAccelerometerInASpreadsheetFileCalibrateToTheTruth) {
  analysis::SynthSpec spec;
  spec.params = config::load_default({}).params;
  spec.sensor.rate = 10000.0;
  spec.sensor.duration = 0.05;
  spec.sensor.markers = {{"front", {model::Body::Slide, -0.09, 0.012}},
                         {"rear", {model::Body::Slide, 0.03, 0.015}},
                         {"frame", {model::Body::Receiver, -0.02, -0.03}}};
  spec.sensor.accelerometers = {{"grip", {model::Body::Receiver, 0.01, -0.05}}};
  spec.sensor.channels = {"marker.front.x", "marker.front.y", "marker.rear.x", "marker.rear.y",
                          "marker.frame.x", "marker.frame.y", "acc.grip.u",    "acc.grip.v"};
  spec.perturb = 0.15;
  spec.seed = 11;
  spec.rtol = 1e-11;
  const auto out = analysis::synthesize(spec);

  // As a spreadsheet exports it: BOM, CRLF, ';', t in ms, markers in mm, the accelerometer in g.
  const config::Measurement& m = out.measurement;
  std::string text = "\xEF\xBB\xBF";
  for (const auto& [n, pt] : m.markers)
    text += "# marker." + n + ": " + (pt.body == model::Body::Slide ? "slide " : "receiver ") +
            std::to_string(pt.u * 1e3) + " mm, " + std::to_string(pt.v * 1e3) + " mm\r\n";
  text += "# acc.grip: receiver 10 mm, -50 mm\r\n";
  for (const auto& [c, s] : m.sigma) text += "# sigma." + c + ": " + text::shortest(s) + "\r\n";
  text += "t [ms]";
  for (const auto& c : m.channels) text += ";" + c + (c.starts_with("acc") ? " [g]" : " [mm]");
  text += "\r\n";
  char buf[64];
  for (size_t i = 0; i < m.t.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g", m.t[i] * 1e3);
    text += buf;
    for (size_t c = 0; c < m.channels.size(); ++c) {
      std::snprintf(buf, sizeof buf, ";%.17g", m.values[c][i] / (m.channels[c].starts_with("acc") ? 9.80665 : 1e-3));
      text += buf;
    }
    text += "\r\n";
  }
  const auto read = config::parse_measurement(text, "rig.csv");
  ASSERT_EQ(read.channels, m.channels);
  ASSERT_EQ(read.t.size(), m.t.size());
  for (size_t c = 0; c < m.channels.size(); ++c)
    for (size_t i = 0; i < m.t.size(); i += 37)
      EXPECT_NEAR(read.values[c][i], m.values[c][i], 1e-12 * (1.0 + std::abs(m.values[c][i]))) << m.channels[c];

  analysis::CalibrationOptions o;
  const auto r = analysis::calibrate({{config::load_default({}), read}}, o);
  ASSERT_TRUE(r.converged) << r.reason;
  EXPECT_NEAR(r.nrmse, 1.0, 0.05);
  for (const auto& c : r.channels) EXPECT_NEAR(c.nrmse, 1.0, 0.1) << c.channel;
  size_t bounded = 0;
  for (const auto& p : r.params) {
    const std::string key = p.key.substr(p.key.find('.') + 1);
    const double truth = [&] {
      // The truth: the default value times the seeded perturbation factor.
      const auto& t = out.truth;
      if (key == "k_c1") return t.k_c1;
      if (key == "b_c1") return t.b_c1;
      if (key == "b_c2") return t.b_c2;
      if (key == "k_hx") return t.k_hx;
      if (key == "k_hy") return t.k_hy;
      if (key == "k_hphi") return t.k_hphi;
      if (key == "b_hx") return t.b_hx;
      if (key == "b_hy") return t.b_hy;
      return t.b_hphi;
    }();
    if (!p.lo95 || !p.hi95) continue;
    ++bounded;
    EXPECT_LE(*p.lo95, truth) << p.key << " = " << p.value << ", truth " << truth;
    EXPECT_GE(*p.hi95, truth) << p.key << " = " << p.value << ", truth " << truth;
  }
  EXPECT_GE(bounded, 7u);
}

// Rig files: a spreadsheet export with ';', decimal commas and t in ms is read.
TEST(RigFiles, ASemicolonExportWithDecimalCommasAndTInMsIsRead) {
  const auto m = config::parse_measurement("t [ms];x_r [mm];phi [deg]\n0;0;0\n0,5;1,25;-0,5\n1;2,5e-1;1\n", "rig.csv");
  ASSERT_EQ(m.t.size(), 3u);
  EXPECT_DOUBLE_EQ(m.t[1], 0.5e-3);
  EXPECT_DOUBLE_EQ(m.values[0][1], 1.25e-3);
  EXPECT_DOUBLE_EQ(m.values[0][2], 0.25e-3);
  EXPECT_DOUBLE_EQ(m.values[1][1], -0.5 * std::numbers::pi / 180.0);
  // Declared, with tabs; and a declared point reads the same numbers written the other way.
  const auto d = config::parse_measurement("# decimal: ,\nt\ts\n0\t0,001\n0,001\t0,002\n", "rig.csv");
  EXPECT_DOUBLE_EQ(d.t[1], 0.001);
  EXPECT_DOUBLE_EQ(d.values[0][1], 0.002);
  const auto p = config::parse_measurement("# decimal: .\nt;s\n0;0.001\n0.001;0.002\n", "rig.csv");
  EXPECT_EQ(p.values, d.values);
}

TEST(RigFiles, DecimalMarksAreNeverMixedSilently) {
  // Both marks in one file: one line naming both cells, not a file read half one way.
  const std::string mixed = rig_parse_error("t;s\n0;0,001\n0.001;0,002\n0.002;0,003\n");
  EXPECT_NE(mixed.find("mixed decimal marks"), std::string::npos) << mixed;
  EXPECT_NE(mixed.find("0,001"), std::string::npos) << mixed;
  EXPECT_NE(mixed.find("0.001"), std::string::npos) << mixed;
  EXPECT_NE(mixed.find("# decimal:"), std::string::npos) << mixed;
  // A point in a file declared with commas, and a comma in a file declared with points: the
  // column named once, with what it looks like.
  const std::string point = rig_parse_error("# decimal: ,\nt;s\n0;0,001\n0,001;0.002\n0,002;0.003\n");
  EXPECT_EQ(point,
            "rig.csv:4:2: s: not a number, got \"0.002\" (a decimal point in a file read with decimal "
            "commas) (and 1 more bad cells in this column)");
  const std::string comma = rig_parse_error("# decimal: .\nt;s\n0;0.001\n0.001;0,002\n");
  EXPECT_EQ(comma, "rig.csv:4:2: s: not a number, got \"0,002\" (a decimal comma: declare '# decimal: ,')");
  // Commas cannot be both the separator and the decimal mark.
  const std::string both = rig_parse_error("# decimal: ,\nt,s\n0,1\n");
  EXPECT_NE(both.find("rig.csv:1: decimal: ',' needs cells separated by something else"), std::string::npos) << both;
  EXPECT_NE(rig_parse_error("# decimal: ;\nt;s\n0;1\n").find("decimal: expected '.' or ','"), std::string::npos);
}

// Rig files: a bad column gives one error line naming it, however long the file.
TEST(RigFiles, ABadColumnInASpreadsheetExportIsOneErrorLineNamingIt) {
  std::string text = "t [ms];s [mm];x_r [mm]\n";
  for (int i = 0; i < 3000; ++i) text += std::to_string(i) + ",5;" + "1,5;n/a\n";
  const std::string e = rig_parse_error(text);
  EXPECT_EQ(e, "rig.csv:2:3: x_r: not a number, got \"n/a\" (and 2999 more bad cells in this column)");
}

// A sensor sampled at a lower rate than the file's rows leaves its cells empty between its
// samples: missing for that channel only, on its own time axis, never read as 0.
TEST(RigFiles, EmptyCellsOfASlowerSensorAreMissingForThatChannelOnlyOnItsOwnTimeAxis) {
  std::string text = "# acc.g: receiver 0 0\n# sigma.acc.g.u: 5\nt [ms];s [mm];acc.g.u\n";
  for (int i = 0; i < 12; ++i)
    text += std::to_string(i) + ";" + std::to_string(i) + (i % 3 == 0 ? ";" + std::to_string(100 + i) : ";") + "\n";
  const auto m = config::parse_measurement(text, "rig.csv");
  ASSERT_EQ(m.t.size(), 12u);
  EXPECT_FALSE(m.complete());
  for (size_t i = 0; i < 12; ++i) {
    EXPECT_DOUBLE_EQ(m.values[0][i], i * 1e-3);
    EXPECT_EQ(std::isnan(m.values[1][i]), i % 3 != 0) << i;  // missing, not 0
  }
  const auto parts = m.by_time_axis();
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].name, "rig.csv [s]");
  EXPECT_EQ(parts[0].channels, std::vector<std::string>{"s"});
  EXPECT_EQ(parts[0].t, m.t);
  EXPECT_TRUE(parts[0].sigma.empty());
  EXPECT_EQ(parts[1].name, "rig.csv [acc.g.u]");
  EXPECT_EQ(parts[1].channels, std::vector<std::string>{"acc.g.u"});
  EXPECT_EQ(parts[1].t, (std::vector<double>{m.t[0], m.t[3], m.t[6], m.t[9]}));
  EXPECT_EQ(parts[1].values[0], (std::vector<double>{100.0, 103.0, 106.0, 109.0}));
  EXPECT_EQ(parts[1].lines, (std::vector<int>{4, 7, 10, 13}));
  EXPECT_EQ(parts[1].sigma.at("acc.g.u"), 5.0);
  EXPECT_EQ(parts[1].accelerometers.count("g"), 1u);
  for (const auto& part : parts) EXPECT_TRUE(part.complete());
  // Written back, the missing samples are empty cells again.
  const auto again = config::parse_measurement(config::measurement_csv(m), "again.csv");
  EXPECT_EQ(again.by_time_axis()[1].values, parts[1].values);
  EXPECT_EQ(again.by_time_axis()[0].values, parts[0].values);
  // A file without empty cells is itself.
  const auto full = config::parse_measurement("t,s\n0,0\n1,1\n", "full.csv");
  ASSERT_EQ(full.by_time_axis().size(), 1u);
  EXPECT_EQ(full.by_time_axis()[0].name, "full.csv");
}

TEST(RigFiles, AnEmptyTimeCellOrAColumnWithoutValuesIsAnError) {
  EXPECT_EQ(rig_parse_error("t;s\n0;1\n;2\n1;3\n"), "rig.csv:3:1: t: empty cell");
  EXPECT_EQ(rig_parse_error("t;s;x_r\n0;1;\n1;2;\n"),
            "rig.csv:1:3: x_r: no values (every cell of the column is empty)");
}

// Rig files: diagnose attributes a library effect hidden in a file of markers and
// an accelerometer as well as it does with the generalized coordinates (the same truth, seeds
// and verdict as Diagnose.StrongFeedResistanceIsAttributedInCounterRecoil in diagnose_test.cc).
TEST(RigDiagnosis, AFeedResistanceHiddenInMarkersAndAnAccelerometerIsAttributed) {
  auto experiment = [](const std::vector<std::string>& sets, std::uint64_t noise_seed, double offset) {
    const config::Config c = config::load_default(sets);
    analysis::SynthSpec s;
    s.params = c.params;
    s.sets = sets;
    s.effects = {{"feed_resistance", {{"F_fd", 40.0}}}};
    s.sensor.rate = 10000.0;
    s.sensor.duration = 0.3;
    s.sensor.time_offset = offset;
    s.sensor.markers = {{"front", {model::Body::Slide, -0.09, 0.012}},
                        {"rear", {model::Body::Slide, 0.03, 0.015}},
                        {"frame", {model::Body::Receiver, -0.02, -0.03}}};
    s.sensor.accelerometers = {{"grip", {model::Body::Receiver, 0.01, -0.05}}};
    s.sensor.channels = {"marker.front.x", "marker.front.y", "marker.rear.x", "marker.rear.y",
                         "marker.frame.x", "marker.frame.y", "acc.grip.u",    "acc.grip.v"};
    s.perturb = 0.1;
    s.seed = 11;
    s.noise_seed = noise_seed;
    s.name = "rig-" + std::to_string(noise_seed) + ".csv";
    // Through the file format, as the command reads it.
    const auto m = analysis::synthesize(s).measurement;
    return analysis::Experiment{c, config::parse_measurement(config::measurement_csv(m), m.name)};
  };
  const auto fit = experiment({}, 1, 12e-6);
  const auto held = experiment({"breech.P_max=9000"}, 2, -8e-6);
  analysis::DiagnoseOptions o;
  o.build_model = config::build_model;
  // What is checked here is the file format's path into the diagnosis; that parameter and sensor
  // candidates do not steal a library effect is Diagnose.StrongFeedResistance...'s (all kinds).
  o.parameters = o.sensors = false;
  const auto d = analysis::diagnose({fit}, {held}, o);
  std::string why = std::string(analysis::to_string(d.verdict.status)) + ":";
  for (const auto& c : d.candidates)
    why += " " + analysis::to_string(c.cause) + " shrink " + std::to_string(c.heldout_shrink);
  EXPECT_EQ(d.verdict.status, analysis::VerdictStatus::Attributed) << why;
  ASSERT_TRUE(d.verdict.cause.has_value()) << why;
  EXPECT_EQ(analysis::to_string(*d.verdict.cause), "feed_resistance") << why;
  EXPECT_GT(*d.verdict.heldout_shrink, 0.7) << why;
}

// A record whose clock is 18 us off, with accelerometers (their samples meet the impacts' jumps
// of 1000 g and more at other phases as the offset moves): the committed rig bench's case52 (s,
// a receiver accelerometer behind a declared Butterworth-2, a slide accelerometer with a
// declared delay; no effect; the truth's hand and contact 10 % off the configuration). Its
// offset's search starts at the best of calibrate()'s scan over the bound, and the staged start
// ends at the noise. Started at 0 (issue 26), the fit was a misfit (a cell at z = 54 in the
// backstop) and the diagnosis a false alarm.
TEST(RigCalibration, AnAccelerometerRecordWithItsClockOffCalibratesFromTheScannedOffset) {
  const auto m = config::read_measurement(std::string(RECOIL_SOURCE_DIR) + "/tests/data/gap_bench_rig/case52/fit.csv");
  const std::vector<analysis::Experiment> e{{config::load_default({}), m}};
  for (const bool scan : {true, false}) {
    analysis::CalibrationOptions o;
    o.fit = {"k_c1", "b_c1", "b_c2", "k_hx", "k_hphi", "b_hx", "b_hphi"};  // y is barely seen: held
    o.fit_time_offset = true;
    o.scan_time_offsets = scan;
    o.starts = 2;
    o.solver.max_iterations = 25;
    const auto r = analysis::calibrate(e, o);
    ASSERT_TRUE(r.files.front().time_offset);
    if (scan) {
      EXPECT_NEAR(*r.files.front().time_offset, -18e-6, 1e-6);  // make_dataset.sh's trigger offset
      EXPECT_FALSE(r.misfit);
      EXPECT_LT(r.nrmse, 1.01);
    } else {
      // The mutation this test guards against: from 0 the fit is not at the noise.
      EXPECT_TRUE(r.misfit || r.nrmse > 1.01) << "calibrates without the scan too: the test no longer shows it";
    }
  }
}
