// The frames of a locked-breech report take the barrel from the simulation (report/animation.h):
// the poses of a simulated Glock-17-class shot carry s_b, theta and the lock state, in the order
// of the firing cycle; a blowback report's poses carry none.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "config/config.h"
#include "model/locked.h"
#include "report/animation.h"
#include "sim/simulator.h"
#include "tests/g17_class.h"

namespace recoil::report {
namespace {

config::ReportSettings window() {
  config::ReportSettings rs;
  rs.frames = 120;
  rs.t_end = 0.040;  // reports/g17-class.toml: the whole firing cycle
  return rs;
}

class BarrelFrames : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    params_ = new model::Params(test_g17::g17_class());
    result_ = new sim::Result(sim::simulate(*params_));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete params_;
  }
  static inline model::Params* params_ = nullptr;
  static inline sim::Result* result_ = nullptr;
};

TEST_F(BarrelFrames, TheDrawnGeometryHasTheModelsTiltingBarrel) {
  const scene::Geometry g = frame_geometry(*params_);
  ASSERT_TRUE(g.tilting_barrel.has_value());
  EXPECT_EQ(g.tilting_barrel->d_b, params_->barrel.d_b);
  EXPECT_EQ(g.tilting_barrel->l_p, params_->barrel.l_p);
  EXPECT_EQ(g.a, params_->a);
  EXPECT_FALSE(frame_geometry(model::Params{}).tilting_barrel.has_value()) << "blowback: the barrel is fixed";
}

TEST_F(BarrelFrames, EveryPoseCarriesTheSimulatedBarrel) {
  const FramePlan plan = plan_frames(*params_, window(), *result_);
  ASSERT_EQ(plan.poses.size(), 120u);
  ASSERT_EQ(result_->barrel.size(), result_->samples.size());
  for (const scene::Pose& p : plan.poses) {
    ASSERT_TRUE(p.barrel.has_value()) << "t = " << p.t;
    const size_t i = static_cast<size_t>(&sample_at(*result_, p.t) - result_->samples.data());
    EXPECT_EQ(p.barrel->s_b, result_->barrel[i].s_b) << "t = " << p.t;
    EXPECT_EQ(p.barrel->theta, model::cam(params_->barrel, result_->barrel[i].s_b).th) << "t = " << p.t;
    EXPECT_EQ(p.barrel->lock, lock_label(*params_, result_->barrel[i])) << "t = " << p.t;
    EXPECT_LE(p.barrel->s_b, p.s + 1e-12) << "the barrel never passes the breech face";
  }
}

// Locked (battery or coupled below d_free) the barrel is drawn where the slide is; unlocked or
// parked the breech end is down and the slide has run on; back in counter-recoil the barrel is
// lifted into the lock again.
TEST_F(BarrelFrames, TheFramesShowTheLockedRecoilTheDropTheRunOnAndTheRelock) {
  const FramePlan plan = plan_frames(*params_, window(), *result_);
  const double th_max = params_->barrel.th_max;
  std::vector<std::string> order;
  bool dropped_and_apart = false;
  for (const scene::Pose& p : plan.poses) {
    const scene::BarrelPose& b = *p.barrel;
    if (order.empty() || order.back() != b.lock) order.push_back(b.lock);
    if (b.lock == "locked" || b.lock == "locked, in battery") {
      EXPECT_NEAR(b.s_b, p.s, 1e-12) << "t = " << p.t;
      EXPECT_EQ(b.theta, 0.0) << "t = " << p.t;
    }
    if ((b.lock == "unlocked" || b.lock == "parked") && b.theta == th_max && p.s - b.s_b > 0.02)
      dropped_and_apart = true;
  }
  EXPECT_TRUE(dropped_and_apart) << "a frame with the breech end down and the slide 20 mm behind the barrel";
  const std::vector<std::string> cycle{"locked, in battery", "locked", "unlocked",          "parked",
                                       "relocking",          "locked", "locked, in battery"};
  EXPECT_EQ(order, cycle);
}

TEST_F(BarrelFrames, TheContactSheetHasTheBarrelsEvents) {
  const FramePlan plan = plan_frames(*params_, window(), *result_);
  auto has = [&](const std::string& phase) {
    return std::any_of(plan.key_poses.begin(), plan.key_poses.end(),
                       [&](const scene::Pose& p) { return p.phase == phase && p.barrel.has_value(); });
  };
  for (const char* e : {"barrel unlock", "barrel stop", "pickup", "relock"}) EXPECT_TRUE(has(e)) << e;
}

TEST(BlowbackFrames, CarryNoBarrel) {
  const model::Params p;  // the embedded P-64
  const sim::Result r = sim::simulate(p);
  config::ReportSettings rs;
  rs.frames = 12;
  const FramePlan plan = plan_frames(p, rs, r);
  ASSERT_EQ(plan.poses.size(), 12u);
  for (const scene::Pose& pose : plan.poses) EXPECT_FALSE(pose.barrel.has_value());
  for (const scene::Pose& pose : plan.key_poses) EXPECT_FALSE(pose.barrel.has_value());
}

}  // namespace
}  // namespace recoil::report
