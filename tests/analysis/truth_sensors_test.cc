// The truth's instruments (analysis/truth_sensors.h, what synth writes) against the fit's sensor
// chain (analysis/sensor_chain.h, what calibrate and diagnose read): two implementations of
// docs/measurement-files.md written apart (point kinematics in matrix form vs expanded, filters as
// real sections by Runge-Kutta vs modal exponential integration), reading the same run. They must
// agree at every sample, also at the samples on and next to the model's events, far below a
// rig's noise; either one drifting (a grid error at an event, a filter started wrongly, a delay
// of the wrong sign) fails it. tests/reference/ holds the truth's against SciPy.
#include "analysis/truth_sensors.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/observe.h"
#include "analysis/sensor_chain.h"
#include "model/channels.h"

namespace recoil {
namespace {

struct Case {
  const char* channel;
  config::SensorSpec sensor;  // low-pass, delay
  double sigma;               // the channel table's noise: the scale of "far below"
};

class TruthSensorsVsChain : public ::testing::TestWithParam<double> {};

TEST_P(TruthSensorsVsChain, AgreeAtEverySampleEventsIncluded) {
  const double offset = GetParam();
  model::Params p;
  p.rtol = p.atol = 1e-11;
  config::Measurement m;
  m.accelerometers["rcv"] = {model::Body::Receiver, 0.01, -0.05};
  m.accelerometers["sld"] = {model::Body::Slide, -0.05, 0.015};
  m.markers["muz"] = {model::Body::Receiver, 0.12, 0.02};
  m.markers["ej"] = {model::Body::Slide, -0.02, 0.01};
  const Case cases[] = {
      {"phi", {}, 2e-4},
      {"s", {0, 0, 1, 20e-6}, 2e-5},  // delayed 20 us
      {"x_s", {}, 2e-5},
      {"F_h", {}, 1.0},
      {"M_h", {0, 2000, 1, 0}, 0.02},  // first-order low-pass
      {"marker.muz.x", {}, 1e-5},
      {"marker.muz.y", {}, 1e-5},
      {"marker.ej.x", {}, 1e-5},
      {"acc.rcv.u", {}, 10.0},
      {"acc.rcv.v", {0, 5000, 2, 0}, 10.0},     // Butterworth 2
      {"acc.sld.u", {0, 8000, 3, 5e-6}, 10.0},  // Butterworth 3 and a delay
      {"acc.sld.v", {}, 10.0},
  };
  for (const auto& c : cases) m.channels.push_back(c.channel);
  // 50 kHz over 30 ms: the shot, exit, backstop contact and release, front zone and lock-up.
  for (int i = 0; i <= 1500; ++i) m.t.push_back(i * 2e-5);

  const auto pr = analysis::probes(m);
  std::vector<analysis::Reading> readings;
  std::vector<analysis::TruthInstrument> instruments;
  for (size_t c = 0; c < pr.size(); ++c) {
    readings.push_back(
        {pr[c], analysis::read_times(m.t, offset, cases[c].sensor), analysis::sensor_filter(cases[c].sensor), {}});
    analysis::TruthInstrument in;
    in.channel = cases[c].channel;
    const auto ref = model::find_channel(in.channel);
    if (ref->row->needs == model::Needs::Marker) in.point = m.markers.at(ref->sensor);
    if (ref->row->needs == model::Needs::Accelerometer) in.point = m.accelerometers.at(ref->sensor);
    in.times = m.t;
    in.offset = offset;
    in.delay = cases[c].sensor.delay;
    in.cutoff = cases[c].sensor.lowpass;
    in.order = cases[c].sensor.order;
    instruments.push_back(in);
  }
  analysis::SensorChain chain(p, std::move(readings));
  analysis::TruthSensors truth(p, std::move(instruments));
  sim::Options o;
  o.dt_out = 0.0;
  o.t_end = 0.031;
  o.ledger = false;
  o.observer = &chain;
  const auto run = sim::simulate(p, o);
  o.observer = &truth;
  sim::simulate(p, o);
  ASSERT_GE(run.events.size(), 5u);

  for (size_t c = 0; c < pr.size(); ++c) {
    double worst = 0.0, worst_t = 0.0, range = 0.0;
    for (size_t i = 0; i < m.t.size(); ++i) {
      const double a = chain.values()[c][i], b = truth.values()[c][i];
      ASSERT_TRUE(std::isfinite(a) && std::isfinite(b)) << cases[c].channel << " at " << m.t[i];
      range = std::max(range, std::abs(a));
      if (std::abs(a - b) > worst) {
        worst = std::abs(a - b);
        worst_t = m.t[i];
      }
    }
    // Signals well above the noise (the comparison means something), and equal far below it.
    EXPECT_GT(range, 10.0 * cases[c].sigma) << cases[c].channel;
    EXPECT_LT(worst, 1e-3 * cases[c].sigma) << cases[c].channel << ": worst " << worst << " at t = " << worst_t;
  }
}

// On the file's grid and read 3.3 us late (samples then fall inside the model's pieces, not on
// their ends).
INSTANTIATE_TEST_SUITE_P(Offsets, TruthSensorsVsChain, ::testing::Values(0.0, 3.3e-6));

TEST(TruthSensors, RefusesAChannelItCannotRead) {
  model::Params p;
  analysis::TruthInstrument in;
  in.channel = "strain.gauge";
  EXPECT_THROW(analysis::TruthSensors(p, {in}), InputError);
}

}  // namespace
}  // namespace recoil
