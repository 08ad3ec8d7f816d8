// Shared fixtures of the render tests: the P-64 geometry and poses.
#pragma once
#include "render/scene/scene.h"

namespace recoil::test {

inline scene::Geometry p64_geometry() { return {0.035, -0.015, 0.005, 0.030, 0.002, 0.002}; }

inline scene::Pose pose(double phi, double x_r, double y_r, double s, double t = 0.0) {
  return {t, phi, x_r, y_r, s, s == 0.0, "free", 0.0, 0.0, 0.0};
}

/// Options with nothing but the pistol and the hand (no ghost, trace or HUD).
inline scene::FrameOptions plain(int width = 1280, int height = 720) {
  scene::FrameOptions o;
  o.width = width;
  o.height = height;
  o.ghost = o.trace = o.hud = false;
  return o;
}

}  // namespace recoil::test
