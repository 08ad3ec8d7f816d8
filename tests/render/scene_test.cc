// Scene builder: geometry checked from the Scene data, no OpenGL.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "render/scene/scene.h"
#include "test_poses.h"

namespace recoil::scene {
namespace {

using test::p64_geometry;
using test::pose;

const Marker& marker(const Scene& sc, const std::string& name) {
  for (const Marker& m : sc.markers)
    if (m.name == name) return m;
  throw std::runtime_error("no marker " + name);
}

bool has_line_containing(const Scene& sc, const std::string& text) {
  for (const std::string& line : sc.hud)
    if (line.find(text) != std::string::npos) return true;
  return false;
}

TEST(SceneMarkers, MassCentreMarkersSitWhereTheModelPutsThem) {
  const Geometry g = p64_geometry();
  const Pose p = pose(0.1, 0.003, -0.002, 0.012);
  const Scene sc = build_scene(g, p, pose(0, 0, 0, 0), {}, FrameOptions{});
  ASSERT_EQ(sc.markers.size(), 2u);
  EXPECT_NEAR(marker(sc, "receiver").centre.x, p.x_r, 1e-12);
  EXPECT_NEAR(marker(sc, "receiver").centre.y, p.y_r, 1e-12);
  // docs/model.md: x_s = x_r + (b+s) cos phi + a sin phi, y_s = y_r - (b+s) sin phi + a cos phi.
  const double bs = g.b + p.s;
  EXPECT_NEAR(marker(sc, "slide").centre.x, p.x_r + bs * std::cos(p.phi) + g.a * std::sin(p.phi), 1e-12);
  EXPECT_NEAR(marker(sc, "slide").centre.y, p.y_r - bs * std::sin(p.phi) + g.a * std::cos(p.phi), 1e-12);
}

TEST(SceneClimb, PositivePhiPutsTheMuzzleAboveItsLevelPose) {
  const Geometry g = p64_geometry();
  const Pose level = pose(0, 0, 0, 0), up = pose(0.1, 0, 0, 0);
  const Vec2 m0 = build_scene(g, level, level, {}, FrameOptions{}).muzzle;
  const Vec2 m1 = build_scene(g, up, level, {}, FrameOptions{}).muzzle;
  EXPECT_LT(m0.x, 0.0) << "the muzzle lies on the -x side (forward, left in the picture)";
  EXPECT_NEAR(m0.y, g.a - g.c, 1e-12) << "the bore axis runs a - c above the receiver mass centre";
  EXPECT_GT(m1.y, m0.y + 0.005) << "phi > 0 is muzzle up";
}

TEST(SceneMagnify, ScalesTheReceiverMotionButNeverTheSlideTravel) {
  const Geometry g = p64_geometry();
  const Pose initial = pose(0.01, 0.0, -0.001, 0.0);
  const Pose p = pose(0.03, 0.002, 0.0005, 0.02);
  FrameOptions o;
  o.magnify = 5.0;
  const Scene sc = build_scene(g, p, initial, {}, o);
  const Vec2 r = marker(sc, "receiver").centre, sl = marker(sc, "slide").centre;
  EXPECT_NEAR(r.x, 0.0 + 5.0 * 0.002, 1e-12);
  EXPECT_NEAR(r.y, -0.001 + 5.0 * 0.0015, 1e-12);
  const double phi = 0.01 + 5.0 * 0.02, bs = g.b + p.s;  // s itself unscaled
  EXPECT_NEAR(sl.x - r.x, bs * std::cos(phi) + g.a * std::sin(phi), 1e-12);
  EXPECT_NEAR(sl.y - r.y, -bs * std::sin(phi) + g.a * std::cos(phi), 1e-12);
}

TEST(SceneHud, SaysInEveryFrameWhenTheReceiverMotionIsMagnified) {
  const Geometry g = p64_geometry();
  FrameOptions o;
  o.magnify = 5.0;
  for (const double s : {0.0, 0.01, 0.028})
    EXPECT_TRUE(has_line_containing(build_scene(g, pose(0, 0, 0, s), pose(0, 0, 0, 0), {}, o), "receiver motion x5"));
  o.magnify = 1.0;
  EXPECT_FALSE(has_line_containing(build_scene(g, pose(0, 0, 0, 0), pose(0, 0, 0, 0), {}, o), "receiver motion"));
}

TEST(SceneHud, ShowsTimePhaseAngleTravelAndForceInDisplayUnits) {
  Pose p = pose(2.0 * std::numbers::pi / 180.0, 0, 0, 0.025, 0.00125);
  p.F_h = 123.0;
  p.phase = "backstop";
  const Scene sc = build_scene(p64_geometry(), p, pose(0, 0, 0, 0), {}, FrameOptions{});
  EXPECT_TRUE(has_line_containing(sc, "t = 1.25 ms"));
  EXPECT_TRUE(has_line_containing(sc, "phase: backstop"));
  EXPECT_TRUE(has_line_containing(sc, "phi = 2.00 deg"));
  EXPECT_TRUE(has_line_containing(sc, "s = 25.0 mm"));
  EXPECT_TRUE(has_line_containing(sc, "F_h = 123 N"));
}

TEST(SceneView, IsTheSameForEveryPoseAndHasTheImageAspect) {
  const Geometry g = p64_geometry();
  const Pose initial = pose(0, 0, -0.0013, 0);
  const FrameOptions o;
  const ViewBox a = build_scene(g, initial, initial, {}, o).view;
  const ViewBox b = build_scene(g, pose(0.1, 0.004, 0.002, 0.028), initial, {}, o).view;
  EXPECT_EQ(a.x_min, b.x_min);
  EXPECT_EQ(a.x_max, b.x_max);
  EXPECT_EQ(a.y_min, b.y_min);
  EXPECT_EQ(a.y_max, b.y_max);
  EXPECT_NEAR(a.width() / a.height(), 1280.0 / 720.0, 1e-12);
}

TEST(SceneTrace, RunsThroughEveryPastMuzzlePositionToTheCurrentOne) {
  const Geometry g = p64_geometry();
  const Pose initial = pose(0, 0, 0, 0);
  const std::vector<Pose> history{initial, pose(0.02, 0.001, 0, 0.01), pose(0.05, 0.002, 0, 0.02)};
  const Scene sc = build_scene(g, pose(0.08, 0.003, 0, 0.025), initial, history, FrameOptions{});
  const Shape* trace = nullptr;
  for (const Shape& s : sc.shapes)
    if (s.kind == Shape::Kind::Stroke && s.color.r == palette::trace.r && s.color.g == palette::trace.g) trace = &s;
  ASSERT_NE(trace, nullptr);
  ASSERT_EQ(trace->paths.size(), 1u);
  ASSERT_EQ(trace->paths[0].size(), history.size() + 1);
  EXPECT_NEAR(trace->paths[0][1].y, muzzle_position(g, history[1]).y, 1e-12);
  EXPECT_NEAR(trace->paths[0].back().x, sc.muzzle.x, 1e-12);
}

}  // namespace
}  // namespace recoil::scene
