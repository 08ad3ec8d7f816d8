// The interior-ballistics equations (model/ballistics.h): the form functions, the Lagrange
// gradient, the exact dp/dt against the energy equation differentiated numerically, and the
// identity P_s - Q = (m + omega/2) dv/dt.
#include <gtest/gtest.h>

#include <cmath>

#include "model/ballistics.h"

namespace recoil::model {
namespace {

struct Grain {
  GrainShape shape;
  double R1, R2;
};
constexpr Grain kGrains[] = {{GrainShape::Flake, 15, 15},  {GrainShape::Flake, 1, 1},   {GrainShape::Flake, 3, 40},
                             {GrainShape::Tube, 1, 1},     {GrainShape::Tube, 1, 25},   {GrainShape::Sphere, 1, 1},
                             {GrainShape::Cylinder, 1, 1}, {GrainShape::Cylinder, 1, 8}};

TEST(FormFunction, EveryShapeBurnsOutAtZEqualsOne) {
  for (const auto& gr : kGrains) {
    const auto f = form_function(gr.shape, gr.R1, gr.R2);
    // The polynomial itself at Z = 1, not the clamp.
    EXPECT_NEAR(f.chi * (1.0 + f.lambda + f.mu), 1.0, 1e-15);
    EXPECT_EQ(f.psi(1.0), 1.0);
    EXPECT_EQ(f.psi(0.0), 0.0);
  }
}

TEST(FormFunction, IsMonotoneWithItsDerivativeOnTheWholeWeb) {
  for (const auto& gr : kGrains) {
    const auto f = form_function(gr.shape, gr.R1, gr.R2);
    double previous = 0.0;
    for (int i = 1; i <= 1000; ++i) {
      const double Z = i / 1000.0 * (1.0 - 1e-12);
      EXPECT_GE(f.dpsi(Z), 0.0);
      EXPECT_GE(f.psi(Z), previous);
      previous = f.psi(Z);
      const double h = 1e-6;
      if (Z > h && Z < 1.0 - h) {
        EXPECT_NEAR(f.dpsi(Z), (f.psi(Z + h) - f.psi(Z - h)) / (2 * h), 1e-8);
      }
    }
  }
}

TEST(FormFunction, ItsInverseReturnsTheWeb) {
  for (const auto& gr : kGrains) {
    const auto f = form_function(gr.shape, gr.R1, gr.R2);
    // psi'(1) = 0 for a cube-like flake (R1 = R2 = 1): the inverse is checked on psi there.
    for (double Z : {1e-6, 0.04, 0.5, 0.999}) {
      EXPECT_NEAR(f.psi(f.Z_of(f.psi(Z))), f.psi(Z), 4e-16);
      if (f.dpsi(Z) > 0.1) {
        EXPECT_NEAR(f.Z_of(f.psi(Z)), Z, 1e-14);
      }
    }
  }
}

TEST(FormFunction, TheSphereIsTheCubeOfItsRadius) {
  const auto f = form_function(GrainShape::Sphere, 1, 1);
  for (double Z : {0.1, 0.5, 0.9}) EXPECT_NEAR(f.psi(Z), 1.0 - std::pow(1.0 - Z, 3), 1e-15);
}

TEST(LagrangeGradient, BreechPressureExceedsMeanExceedsBasePressure) {
  const Ballistics in;
  const auto g = gas_of(in);
  const auto p = pressures(g, {0.3, 0.01, 150.0, 0.0}, 0.0);
  EXPECT_GT(p.p_b, p.p);
  EXPECT_GT(p.p, p.p_s);
  EXPECT_NEAR(p.p_b / p.p, 1.0062, 1e-4);  // the P-64 defaults (docs/model.md)
}

// A coupled state (slide moving) and its derivative: dp/dt by the exact formula against the
// central difference of the energy equation along the motion.
TEST(PressureRate, EqualsTheEnergyEquationDifferentiatedAlongTheMotion) {
  Ballistics in;
  in.A_h = 1.1 * in.A_b;
  const auto g = gas_of(in);
  const GasState x{0.4, 0.012, 180.0, 2.0};
  const double s = 1e-4, ds = 3.0;
  for (bool burning : {true, false}) {
    const auto p = pressures(g, x, s);
    const auto d = derivative(g, x, p, burning, ds);
    const double h = 1e-9;
    auto at = [&](double k) {
      const GasState y{x.Z + k * h * d.Z, x.l + k * h * d.l, x.v + k * h * d.v, x.W_s + k * h * d.W_s};
      return pressures(g, y, s + k * h * ds).p;
    };
    const double numeric = (at(1) - at(-1)) / (2 * h);
    EXPECT_NEAR(pressure_rate(g, x, p, burning, s, ds) / numeric, 1.0, 1e-6) << burning;
  }
}

TEST(BoreLoad, BreechMinusBarrelForceIsBulletAndGasMomentumRate) {
  for (double step : {1.0, 1.3}) {
    Ballistics in;
    in.A_h = step * in.A_b;
    in.kappa_f = 0.12;
    const auto g = gas_of(in);
    const GasState x{0.2, 0.003, 90.0, 0.0};
    const auto p = pressures(g, x, 0.0);
    const auto f = bore_load(g, p);
    const auto d = derivative(g, x, p, true, 0.0);
    EXPECT_NEAR((f.P_s - f.Q) / ((in.m + 0.5 * in.omega) * d.v), 1.0, 1e-14);
  }
}

TEST(AfterEffect, GivesThePistolTheGasMomentumOfItsVelocity) {
  const Ballistics in;
  const auto g = gas_of(in);
  const double v_e = 305.9, p_b_e = 34.2e6;
  const auto a = after_effect(g, v_e, p_b_e);
  // Bore period (m + omega/2) v_e plus after-effect: m v_e + c_beta omega (1 - e^-20 of the tail).
  EXPECT_NEAR(a.impulse / ((in.c_beta - 0.5 * v_e) * in.omega), 1.0 - std::exp(-kAfterEffectSpan), 1e-14);
  // The load integrates to the impulse (trapezoid on a fine grid) and starts at A_h p_b,e.
  EXPECT_DOUBLE_EQ(after_effect_load(g, a, 0.0).P_s, in.A_h * p_b_e);
  double sum = 0.0;
  const int n = 200000;
  const double dt = kAfterEffectSpan * a.b / n;
  for (int i = 0; i <= n; ++i) {
    const auto f = after_effect_load(g, a, i * dt);
    sum += (i == 0 || i == n ? 0.5 : 1.0) * (f.P_s - f.Q) * dt;
  }
  EXPECT_NEAR(sum / a.impulse, 1.0, 1e-8);
  EXPECT_EQ(after_effect_load(g, a, -1e-9).P_s, 0.0);
}

}  // namespace
}  // namespace recoil::model
