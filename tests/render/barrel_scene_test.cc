// The locked breech's tilting barrel in the scene: where its outline, mass centre, axis and the
// slide's breech face are drawn, checked against docs/model.md's kinematics written out again
// here, not through the scene's Placement.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "render/scene/scene.h"
#include "test_poses.h"

namespace recoil::scene {
namespace {

using test::barrel_pose;
using test::g17_geometry;
using test::plain;
using test::pose;

constexpr double kThMax = 0.018;  // reports/g17-class.toml [barrel] th_max (rad)

const Shape& fill_of(const Scene& sc, Rgba colour) {
  for (const Shape& s : sc.shapes)
    if (s.kind == Shape::Kind::Fill && s.color == colour) return s;
  throw std::runtime_error("no fill of that colour");
}

const Marker* find_marker(const Scene& sc, const std::string& name) {
  for (const Marker& m : sc.markers)
    if (m.name == name) return &m;
  return nullptr;
}

// Receiver frame -> world (docs/model.md: r = r_r + x2 i2 + y2 j2, i2 = (cos phi, -sin phi),
// j2 = (sin phi, cos phi)).
Vec2 world(const Pose& p, double x2, double y2) {
  return {p.x_r + x2 * std::cos(p.phi) + y2 * std::sin(p.phi), p.y_r - x2 * std::sin(p.phi) + y2 * std::cos(p.phi)};
}

// A barrel point drawn at receiver-frame `battery` in battery, at the pose's s_b and theta: its
// offset (u, v) from the tilt centre K0 = (d_b - l_p, a - c) along and across the barrel's axis
// is kept, K moves to K0 + s_b i2 and the axis turns to i_b = cos th i2 - sin th j2 (theta > 0
// drops the breech end), so the point is K + u i_b + v j_b, j_b = sin th i2 + cos th j2.
Vec2 model_point(const Geometry& g, const Pose& p, Vec2 battery) {
  const double kx = g.tilting_barrel->d_b - g.tilting_barrel->l_p, ky = g.a - g.c;
  const double u = battery.x - kx, v = battery.y - ky, th = p.barrel->theta;
  const double x2 = kx + p.barrel->s_b + u * std::cos(th) + v * std::sin(th);
  const double y2 = ky - u * std::sin(th) + v * std::cos(th);
  return world(p, x2, y2);
}

// The barrel outline in battery with the receiver at the origin: receiver-frame coordinates.
std::vector<Vec2> battery_barrel(const Geometry& g) {
  const Pose rest = barrel_pose(0, 0, 0, 0, 0, 0, "locked, in battery");
  return fill_of(build_scene(g, rest, rest, {}, plain()), palette::barrel).paths.at(0);
}

TEST(SceneBarrel, TheTiltedBarrelIsTurnedByThetaAboutThePivotAndMovedBySb) {
  const Geometry g = g17_geometry();
  const std::vector<Vec2> rest = battery_barrel(g);
  const Pose p = barrel_pose(0.05, 0.003, -0.001, 0.025, 0.005, kThMax);
  const Scene sc = build_scene(g, p, pose(0, 0, 0, 0), {}, plain());
  const Shape& barrel = fill_of(sc, palette::barrel);
  ASSERT_EQ(barrel.paths.size(), 1u);
  ASSERT_EQ(barrel.paths[0].size(), rest.size());
  for (size_t i = 0; i < rest.size(); ++i) {
    const Vec2 want = model_point(g, p, rest[i]);
    EXPECT_NEAR(barrel.paths[0][i].x, want.x, 1e-12) << "vertex " << i;
    EXPECT_NEAR(barrel.paths[0][i].y, want.y, 1e-12) << "vertex " << i;
  }
}

TEST(SceneBarrel, PositiveThetaDropsTheBreechEndAndNotTheMuzzle) {
  const Geometry g = g17_geometry();
  const std::vector<Vec2> rest = battery_barrel(g);
  const Pose p = barrel_pose(0, 0, 0, 0.03, 0.005, kThMax);
  const Scene sc = build_scene(g, p, p, {}, plain());
  const std::vector<Vec2>& tilted = fill_of(sc, palette::barrel).paths.at(0);
  // The rearmost and foremost corners, each compared with itself in battery.
  const auto rear = std::max_element(rest.begin(), rest.end(), [](Vec2 a, Vec2 b) { return a.x < b.x; });
  const auto front = std::min_element(rest.begin(), rest.end(), [](Vec2 a, Vec2 b) { return a.x < b.x; });
  const double k_x = g.tilting_barrel->d_b - g.tilting_barrel->l_p;
  const double drop_rear = rear->y - tilted[static_cast<size_t>(rear - rest.begin())].y;
  const double drop_front = front->y - tilted[static_cast<size_t>(front - rest.begin())].y;
  EXPECT_NEAR(drop_rear, (rear->x - k_x) * std::sin(kThMax), 2e-4) << "about 2 mm at the breech, 110 mm behind K";
  EXPECT_GT(drop_rear, 0.0015);
  EXPECT_LT(std::abs(drop_front), 1e-4) << "the muzzle end stays near the bore line: K is 4 mm behind it";
}

TEST(SceneBarrel, TheBarrelMassCentreMarkerIsWhereTheModelPutsIt) {
  const Geometry g = g17_geometry();
  const Pose p = barrel_pose(-0.02, 0.001, 0.002, 0.02, 0.004, 0.6 * kThMax);
  const Scene sc = build_scene(g, p, pose(0, 0, 0, 0), {}, plain());
  const Marker* m = find_marker(sc, "barrel");
  ASSERT_NE(m, nullptr);
  // docs/model.md: r_b = r_r + U i2 + W j2, U = d_b - l_p + s_b + l_p cos th, W = h_b - l_p sin th.
  const double d_b = -0.037, l_p = 0.066, th = p.barrel->theta;
  const Vec2 want = world(p, d_b - l_p + p.barrel->s_b + l_p * std::cos(th), g.a - g.c - l_p * std::sin(th));
  EXPECT_NEAR(m->centre.x, want.x, 1e-12);
  EXPECT_NEAR(m->centre.y, want.y, 1e-12);
}

TEST(SceneBarrel, WhileLockedTheBarrelMovesWithTheSlide) {
  const Geometry g = g17_geometry();
  const Pose rest = barrel_pose(0, 0, 0, 0, 0, 0, "locked, in battery");
  const Pose locked = barrel_pose(0, 0, 0, 0.0025, 0.0025, 0.0, "locked");
  const Scene a = build_scene(g, rest, rest, {}, plain()), b = build_scene(g, locked, rest, {}, plain());
  const auto& barrel0 = fill_of(a, palette::barrel).paths[0];
  const auto& barrel1 = fill_of(b, palette::barrel).paths[0];
  const auto& slide0 = fill_of(a, palette::slide).paths;
  const auto& slide1 = fill_of(b, palette::slide).paths;
  for (size_t i = 0; i < barrel0.size(); ++i) {
    EXPECT_NEAR(barrel1[i].x - barrel0[i].x, 0.0025, 1e-12);
    EXPECT_NEAR(barrel1[i].y - barrel0[i].y, 0.0, 1e-12);
  }
  ASSERT_EQ(slide0.size(), 2u) << "the slide's outline and its cut-away over the chamber";
  for (size_t r = 0; r < slide0.size(); ++r)
    for (size_t i = 0; i < slide0[r].size(); ++i) EXPECT_NEAR(slide1[r][i].x - slide0[r][i].x, 0.0025, 1e-12);
}

// The cut-away's rear edge is the breech face: against the barrel's breech end while they are
// locked, s - s_b behind it once the slide has run on.
TEST(SceneBarrel, TheBreechFaceSeparatesFromTheBarrelBySMinusSb) {
  const Geometry g = g17_geometry();
  auto gap = [&](const Pose& p) {
    const Scene sc = build_scene(g, p, p, {}, plain());
    const auto& window = fill_of(sc, palette::slide).paths.at(1);
    const auto& barrel = fill_of(sc, palette::barrel).paths.at(0);
    auto max_x = [](const std::vector<Vec2>& ring) {
      return std::max_element(ring.begin(), ring.end(), [](Vec2 a, Vec2 b) { return a.x < b.x; })->x;
    };
    return max_x(window) - max_x(barrel);
  };
  EXPECT_NEAR(gap(barrel_pose(0, 0, 0, 0, 0, 0, "locked, in battery")), 0.0, 1e-12);
  EXPECT_NEAR(gap(barrel_pose(0, 0, 0, 0.002, 0.002, 0, "locked")), 0.0, 1e-12);
  // Tilted, the breech end's lower corner is the rearmost barrel point (it moved by s_b and,
  // below the axis, rearward by the turn about K); the breech face moved by s.
  const Pose apart = barrel_pose(0, 0, 0, 0.030, 0.005, kThMax);
  const std::vector<Vec2> rest = battery_barrel(g);
  double face = -1.0, rear = -1.0;
  for (const Vec2 v : rest) {
    face = std::max(face, v.x + apart.s);
    rear = std::max(rear, model_point(g, apart, v).x);
  }
  EXPECT_NEAR(gap(apart), face - rear, 1e-12);
  EXPECT_GT(gap(apart), 0.024);
}

TEST(SceneBarrel, TheBoreAxisFollowsTheBarrel) {
  const Geometry g = g17_geometry();
  const Pose p = barrel_pose(0.04, 0.002, 0.0, 0.03, 0.005, kThMax);
  const Scene sc = build_scene(g, p, pose(0, 0, 0, 0), {}, plain());
  const Shape* axis = nullptr;
  for (const Shape& s : sc.shapes)
    if (s.kind == Shape::Kind::Stroke && s.color == palette::centre_line) axis = &s;
  ASSERT_NE(axis, nullptr);
  // Every dash lies on the line through K along i_b, at the barrel's absolute angle phi + theta.
  const double kx = g.tilting_barrel->d_b - g.tilting_barrel->l_p + p.barrel->s_b, ky = g.a - g.c;
  const Vec2 k = world(p, kx, ky);
  const double angle = p.phi + p.barrel->theta;
  size_t points = 0;
  for (const auto& dash : axis->paths)
    for (const Vec2& q : dash) {
      const double across = -(q.x - k.x) * std::sin(angle) - (q.y - k.y) * std::cos(angle);
      EXPECT_NEAR(across, 0.0, 1e-12);
      ++points;
    }
  EXPECT_GT(points, 10u);
}

TEST(SceneBarrel, TheHudShowsTheLockStateAndTheBarrelTravelBesideTheSlideTravel) {
  const Pose p = barrel_pose(0, 0, 0, 0.025, 0.005, kThMax, "unlocked");
  const Scene sc = build_scene(g17_geometry(), p, pose(0, 0, 0, 0), {}, FrameOptions{});
  auto has = [&sc](const std::string& text) {
    return std::any_of(sc.hud.begin(), sc.hud.end(), [&](const std::string& l) { return l == text; });
  };
  EXPECT_TRUE(has("lock: unlocked"));
  EXPECT_TRUE(has("s = 25.0 mm, s_b = 5.0 mm"));
  EXPECT_TRUE(has("theta_b = 1.03 deg"));
  const std::vector<std::string> brief = hud_lines(p, 1.0, /*brief=*/true);
  EXPECT_NE(std::find(brief.begin(), brief.end(), "lock: unlocked"), brief.end()) << "the contact sheet's tiles too";
}

// A blowback pistol's barrel is part of the receiver: the scene is the one it always was, and a
// barrel pose (there is none under blowback) would not move it.
TEST(SceneBarrel, ABlowbackBarrelStaysFixedInTheReceiver) {
  const Geometry g = test::p64_geometry();
  const Pose rest = pose(0, 0, 0, 0), back = pose(0, 0, 0, 0.02);
  const Scene a = build_scene(g, rest, rest, {}, plain()), b = build_scene(g, back, rest, {}, plain());
  EXPECT_EQ(fill_of(a, palette::barrel), fill_of(b, palette::barrel));
  EXPECT_EQ(fill_of(b, palette::slide).paths.size(), 1u) << "no cut-away";
  EXPECT_EQ(find_marker(b, "barrel"), nullptr);
  Pose with_barrel = back;
  with_barrel.barrel = BarrelPose{0.005, kThMax, "unlocked"};
  EXPECT_EQ(build_scene(g, with_barrel, rest, {}, plain()).shapes, b.shapes);
}

}  // namespace
}  // namespace recoil::scene
