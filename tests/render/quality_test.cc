// The picture quality of the frames: each sampled frame of an animation, as written (analytic
// coverage, backdrop kept, 64-colour animation palette), against a 4x4-supersampled render of
// the same scene (16 aliased samples a pixel, box-filtered). The thresholds (docs/outputs.md,
// "Frames") hold the frames at least as close to the reference as the 2x2 supersampling they
// replace, and an aliased render fails them.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "context_fixture.h"
#include "render/gl/frames.h"
#include "render/gl/offscreen_context.h"
#include "render/image/image.h"
#include "test_poses.h"

namespace recoil::gl {
namespace {

// Absolute differences per colour channel, in levels of 255.
struct Difference {
  double mean = 0;  ///< over every channel of every pixel
  int p999 = 0;     ///< the 99.9th percentile: all but one channel value in a thousand
  int max = 0;
};

// Thresholds. Measured (1280x720, this firing cycle; the test prints them): the frames as
// written mean 0.13-0.15, 99.9 % 24-27, max 85-100 (the worst pixels are where strokes cross:
// their union coverage is the larger of the two); as drawn, before the palette, mean 0.13; the
// 2x2 supersampling before them mean 0.55, 99.9 % 58, max 86-101; no antialiasing mean 1.24,
// 99.9 % 114, max 186.
constexpr double kMeanLimit = 0.35;
constexpr int kP999Limit = 40;
constexpr int kMaxLimit = 120;

Difference difference(const image::Image& a, const image::Image& b) {
  std::array<size_t, 256> histogram{};
  double sum = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4)
    for (int k = 0; k < 3; ++k) {
      const int d = std::abs(int(a.rgba[i + k]) - int(b.rgba[i + k]));
      ++histogram[static_cast<size_t>(d)];
      sum += d;
    }
  const size_t n = 3 * a.rgba.size() / 4;
  Difference out;
  out.mean = sum / static_cast<double>(n);
  size_t above = 0;
  for (int d = 255; d >= 0; --d) {
    if (histogram[static_cast<size_t>(d)] > 0 && out.max == 0) out.max = d;
    above += histogram[static_cast<size_t>(d)];
    if (above > n / 1000) {
      out.p999 = d;
      break;
    }
  }
  return out;
}

bool within_limits(const Difference& d) { return d.mean < kMeanLimit && d.p999 < kP999Limit && d.max < kMaxLimit; }

// A P-64 firing cycle: the slide to 28 mm and back, the muzzle climbing 5 degrees.
std::vector<scene::Pose> firing_cycle(int n) {
  std::vector<scene::Pose> poses;
  for (int i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) / (n - 1);
    scene::Pose p = test::pose(0.09 * std::sin(3.0 * u), 0.004 * std::sin(5.0 * u), 0.001 * u,
                               0.028 * std::sin(3.14159 * std::min(1.0, 1.6 * u)), 0.03 * u);
    p.phase = "recoil";
    p.F_h = 120.0 * i;
    poses.push_back(p);
  }
  return poses;
}

// A locked-breech cycle (reports/g17-class.toml's layout): locked to 3 mm, the barrel then
// tilting to th_max over a 2 mm ramp and parked at 5 mm while the slide runs to 33 mm and back.
std::vector<scene::Pose> short_recoil_cycle(int n) {
  std::vector<scene::Pose> poses;
  for (int i = 0; i < n; ++i) {
    const double u = static_cast<double>(i) / (n - 1);
    const double s = 0.033 * std::sin(3.14159 * std::min(1.0, 1.4 * u));
    const double s_b = std::min(s, 0.005), ramp = std::clamp((s_b - 0.003) / 0.002, 0.0, 1.0);
    scene::Pose p = test::barrel_pose(0.06 * std::sin(3.0 * u), 0.003 * std::sin(5.0 * u), 0.001 * u, s, s_b,
                                      0.018 * ramp * ramp * (3.0 - 2.0 * ramp), s > s_b ? "unlocked" : "locked");
    p.t = 0.03 * u;
    p.phase = "recoil";
    p.F_h = 100.0 * i;
    poses.push_back(p);
  }
  return poses;
}

class Quality : public test::ContextTest {};

TEST_F(Quality, WrittenFramesMatchA4x4SupersampledReference) {
  const scene::Geometry g = test::p64_geometry();
  const std::vector<scene::Pose> poses = firing_cycle(24);
  const scene::FrameOptions o;  // 1280x720 with ghost, trace and HUD
  const auto dir = std::filesystem::path(testing::TempDir()) / "recoil_quality_frames";
  std::filesystem::remove_all(dir);
  const std::vector<std::string> paths = write_frames(*context_, g, poses, o, dir.string());
  image::Image reference;
  for (const size_t i : {size_t{0}, size_t{5}, size_t{11}, size_t{23}}) {
    const std::vector<scene::Pose> history(poses.begin(), poses.begin() + static_cast<std::ptrdiff_t>(i));
    const scene::Scene sc = scene::build_scene(g, poses[i], poses.front(), history, o);
    context_->render(sc, o.width, o.height, reference, Antialias::Supersample4);
    const Difference d = difference(image::read_png(paths[i]), reference);
    std::printf("frame %2zu: mean %.3f, 99.9 %% %d, max %d\n", i, d.mean, d.p999, d.max);
    EXPECT_TRUE(within_limits(d)) << "frame " << i << ": mean " << d.mean << " (limit " << kMeanLimit << "), 99.9 % "
                                  << d.p999 << " (" << kP999Limit << "), max " << d.max << " (" << kMaxLimit << ")";
  }
}

// The tilting barrel adds thin features (the gap over the dropped hood, the breech face, the
// pivot symbol) and a colour (the cut-away) to the animation's palette: the same limits hold.
TEST_F(Quality, WrittenShortRecoilFramesMatchA4x4SupersampledReference) {
  const scene::Geometry g = test::g17_geometry();
  const std::vector<scene::Pose> poses = short_recoil_cycle(16);
  const scene::FrameOptions o;
  const auto dir = std::filesystem::path(testing::TempDir()) / "recoil_quality_barrel_frames";
  std::filesystem::remove_all(dir);
  const std::vector<std::string> paths = write_frames(*context_, g, poses, o, dir.string());
  image::Image reference;
  for (const size_t i : {size_t{0}, size_t{4}, size_t{12}}) {
    const std::vector<scene::Pose> history(poses.begin(), poses.begin() + static_cast<std::ptrdiff_t>(i));
    const scene::Scene sc = scene::build_scene(g, poses[i], poses.front(), history, o);
    context_->render(sc, o.width, o.height, reference, Antialias::Supersample4);
    const Difference d = difference(image::read_png(paths[i]), reference);
    std::printf("short recoil frame %2zu: mean %.3f, 99.9 %% %d, max %d\n", i, d.mean, d.p999, d.max);
    EXPECT_TRUE(within_limits(d)) << "frame " << i << ": mean " << d.mean << ", 99.9 % " << d.p999 << ", max " << d.max;
  }
}

TEST_F(Quality, TheThresholdsCatchAFrameWithoutAntialiasing) {
  const scene::Geometry g = test::p64_geometry();
  const std::vector<scene::Pose> poses = firing_cycle(24);
  const scene::FrameOptions o;
  const std::vector<scene::Pose> history(poses.begin(), poses.begin() + 11);
  const scene::Scene sc = scene::build_scene(g, poses[11], poses.front(), history, o);
  image::Image reference, coverage, aliased, supersampled;
  context_->render(sc, o.width, o.height, reference, Antialias::Supersample4);
  context_->render(sc, o.width, o.height, coverage, Antialias::Coverage);
  context_->render(sc, o.width, o.height, aliased, Antialias::Off);
  context_->render(sc, o.width, o.height, supersampled, Antialias::Supersample2);
  const Difference good = difference(coverage, reference), bad = difference(aliased, reference);
  const Difference before = difference(supersampled, reference);
  std::printf(
      "coverage: mean %.3f, 99.9 %% %d, max %d; 2x2: mean %.3f, 99.9 %% %d, max %d; none: mean %.3f, 99.9 %% %d, max "
      "%d\n",
      good.mean, good.p999, good.max, before.mean, before.p999, before.max, bad.mean, bad.p999, bad.max);
  EXPECT_TRUE(within_limits(good)) << "coverage: mean " << good.mean << ", 99.9 % " << good.p999 << ", max "
                                   << good.max;
  EXPECT_FALSE(within_limits(bad)) << "aliased: mean " << bad.mean << ", 99.9 % " << bad.p999 << ", max " << bad.max;
  EXPECT_GT(bad.mean, 2 * kMeanLimit);
  EXPECT_GT(bad.p999, 2 * kP999Limit);
}

TEST_F(Quality, TheKeptBackdropGivesTheSamePixelsAsAFreshDraw) {
  // The same scene drawn after another (backdrop reused) and in a new context (drawn anew).
  const scene::Geometry g = test::p64_geometry();
  const std::vector<scene::Pose> poses = firing_cycle(6);
  const scene::FrameOptions o = test::plain(320, 180);
  scene::FrameOptions with_ghost = o;
  with_ghost.ghost = true;
  const scene::Scene first = scene::build_scene(g, poses[1], poses[0], {}, with_ghost);
  const scene::Scene second = scene::build_scene(g, poses[4], poses[0], {}, with_ghost);
  ASSERT_GT(second.backdrop, 0u);
  image::Image reused, fresh;
  context_->render(first, o.width, o.height, reused);
  context_->render(second, o.width, o.height, reused);
  OffscreenContext other;
  other.render(second, o.width, o.height, fresh);
  EXPECT_EQ(reused.rgba, fresh.rgba);
}

}  // namespace
}  // namespace recoil::gl
