// Parametric sweeps and sensitivities: parallel equals serial, failed points are recorded,
// and the paper's trends (peak climb and drift over a series grow with P_max).
#include <gtest/gtest.h>

#include "analysis/sweep.h"
#include "common/error.h"
#include "config/loader.h"

using namespace recoil;

namespace {

analysis::ConfigMaker maker(std::vector<std::string> base) {
  return [base](const std::vector<std::string>& sets) {
    auto all = base;
    all.insert(all.end(), sets.begin(), sets.end());
    return config::load_default(all);
  };
}

}  // namespace

TEST(Sweep, ParallelEqualsSerial) {
  const std::vector<analysis::SweepAxis> axes{analysis::parse_vary("breech.P_max=7 kN,8600,10 kN"),
                                              analysis::parse_vary("spring.k=800,1200")};
  analysis::SweepOptions serial, parallel;
  serial.threads = 1;
  parallel.threads = 2;
  size_t calls = 0;
  parallel.progress = [&](size_t done, size_t total) {
    ++calls;
    EXPECT_EQ(total, 6u);
    EXPECT_LE(done, total);
  };
  const auto a = analysis::sweep(axes, maker({"series.shots=2"}), serial);
  const auto b = analysis::sweep(axes, maker({"series.shots=2"}), parallel);
  EXPECT_EQ(calls, 6u);
  ASSERT_EQ(a.points.size(), 6u);
  ASSERT_EQ(b.points.size(), 6u);
  EXPECT_EQ(a.keys, (std::vector<std::string>{"breech.P_max", "spring.k"}));
  // Grid order: the last key varies fastest; values in SI.
  EXPECT_EQ(a.points[1].values, (std::vector<double>{7000.0, 1200.0}));
  EXPECT_EQ(a.points[1].text, (std::vector<std::string>{"7 kN", "1200"}));
  for (size_t i = 0; i < a.points.size(); ++i) {
    ASSERT_TRUE(a.points[i].ok) << a.points[i].reason;
    EXPECT_EQ(a.points[i].values, b.points[i].values);
    EXPECT_EQ(a.points[i].metrics.run.phi_max, b.points[i].metrics.run.phi_max);
    EXPECT_EQ(a.points[i].metrics.run.x_r_max, b.points[i].metrics.run.x_r_max);
    EXPECT_EQ(a.points[i].metrics.drift, b.points[i].metrics.drift);
    EXPECT_EQ(a.points[i].phi, b.points[i].phi);
  }
}

TEST(Sweep, PeakClimbAndDriftGrowWithPMax) {
  const auto r =
      analysis::sweep({analysis::parse_vary("breech.P_max=6 kN,7.5 kN,8.6 kN,10 kN")}, maker({"series.shots=4"}));
  ASSERT_EQ(r.points.size(), 4u);
  for (size_t i = 1; i < r.points.size(); ++i) {
    ASSERT_TRUE(r.points[i].ok) << r.points[i].reason;
    EXPECT_GT(r.points[i].metrics.run.phi_max, r.points[i - 1].metrics.run.phi_max);
    EXPECT_GT(r.points[i].metrics.drift, r.points[i - 1].metrics.drift);
  }
  EXPECT_EQ(r.shots, 4);
}

TEST(Sweep, RecordsAFailedPointAndGoesOn) {
  // Without preload and spring the slide never returns: out of battery at the second shot.
  const auto r = analysis::sweep({analysis::parse_vary("spring.k=0,1000")}, maker({"series.shots=2", "spring.F_0=0"}));
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_FALSE(r.points[0].ok);
  EXPECT_NE(r.points[0].reason.find("out of battery at shot 2"), std::string::npos) << r.points[0].reason;
  EXPECT_TRUE(r.points[1].ok) << r.points[1].reason;
}

TEST(Sweep, RejectsBadValuesBeforeRunning) {
  auto message = [](const std::string& vary) {
    try {
      analysis::sweep({analysis::parse_vary(vary)}, maker({}));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message("spring.k=500,3 mm"),
            "--vary spring.k: --set spring.k=3 mm: spring.k: unit of the wrong dimension: expected "
            "N/m (or a unit of the same dimension), got \"3 mm\"");
  EXPECT_EQ(message("spring.k=500,,600"), "--vary spring.k=500,,600: empty value in the list");
  EXPECT_EQ(message("spring.k"), "--vary spring.k: expected section.key=V1,V2,...");
}

TEST(Sweep, RefusesASettingNamingTheRule) {
  // A run limit or the shot count describes the run, not the pistol (both were swept before the roles).
  try {
    analysis::parse_vary("limits.run.max_samples=1e6,2e6");
    FAIL() << "limits.run.max_samples was accepted as a sweep axis";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--vary limits.run.max_samples: limits.run.max_samples is a setting, not a property of the pistol: "
              "only physical, calibrated and candidate keys can be varied (roles: recoil doc config)");
  }
  EXPECT_THROW(analysis::parse_vary("series.shots=1,2"), InputError);
  EXPECT_NO_THROW(analysis::parse_vary("breech.model=pulse,table"));  // physical, if not a number
}

TEST(Sensitivity, SignsAndSizesOfTheMainEffects) {
  auto c = config::load_default({"series.shots=2"});
  const auto s = analysis::sensitivities(c);
  EXPECT_EQ(s.metrics, analysis::sensitivity_metrics());
  auto row = [&](const std::string& key) {
    for (const auto& r : s.rows)
      if (r.key == key) return r;
    ADD_FAILURE() << key;
    return analysis::SensitivityRow{};
  };
  // Climb, recoil travel and hand load grow with the breech force; roughly in proportion.
  const auto p = row("breech.P_max");
  for (size_t q = 0; q < 3; ++q) {
    ASSERT_TRUE(p.s[q]) << s.metrics[q];
    EXPECT_GT(*p.s[q], 0.3) << s.metrics[q];
    EXPECT_LT(*p.s[q], 3.0) << s.metrics[q];
  }
  // More hand damping in x holds the receiver back: less rearward travel.
  ASSERT_TRUE(row("hand.b_hx").s[1]);
  EXPECT_LT(*row("hand.b_hx").s[1], 0.0);
  // Every model parameter is listed.
  EXPECT_GE(s.rows.size(), 20u);
}

// Throughput in simulated shots per second on 1 and 2 threads (a measurement, not a check:
// run with --gtest_also_run_disabled_tests).
TEST(Sweep, DISABLED_Throughput) {
  const auto axis = analysis::parse_vary("breech.P_max=6 kN,7 kN,8 kN,8.6 kN,9 kN,10 kN,11 kN,12 kN");
  const auto axis2 = analysis::parse_vary("spring.k=600,800,1000,1200,1500");
  for (int threads : {1, 2}) {
    analysis::SweepOptions o;
    o.threads = threads;
    const auto r = analysis::sweep({axis, axis2}, maker({"series.shots=4"}), o);
    const double shots = static_cast<double>(r.points.size() * static_cast<size_t>(r.shots));
    std::printf("[ bench    ] sweep, %d thread(s): %zu points x %d shots in %.3f s = %.0f shots/s\n", threads,
                r.points.size(), r.shots, r.wall_time_s, shots / r.wall_time_s);
  }
}
