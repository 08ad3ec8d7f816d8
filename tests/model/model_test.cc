// The equations of motion checked against an independent derivation: the Lagrangian
// (T, V, D and the virtual work of the paper's sec. 4) differentiated numerically.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "model/breech.h"
#include "model/dynamics.h"

using namespace recoil::model;

namespace {

// Kinetic energy written from the velocities of the paper's eq. 3.7 and 3.9, not from A.
double T_independent(const Params& p, const Vec4& q, const Vec4& qd) {
  const double phi = q[0], s = q[3];
  const double dphi = qd[0], dx = qd[1], dy = qd[2], ds = qd[3];
  const double c = std::cos(phi), sn = std::sin(phi);
  const double v_i2 = dx * c - dy * sn + dphi * p.a + ds;
  const double v_j2 = dx * sn + dy * c - dphi * (p.b + s);
  return 0.5 * p.m_r * (dx * dx + dy * dy) + 0.5 * (p.J_r + p.J_s) * dphi * dphi +
         0.5 * p.m_s * (v_i2 * v_i2 + v_j2 * v_j2);
}

// Potential energy: paper eq. 4.5 plus the hand springs, the preload and the backstop element.
double V_independent(const Params& p, const Vec4& q) {
  const double phi = q[0], x = q[1], y = q[2], s = q[3];
  const double d = s - (p.s_max - p.e_1);
  return p.m_r * p.g * y + p.m_s * p.g * (y - (p.b + s) * std::sin(phi) + p.a * std::cos(phi)) + 0.5 * p.k * s * s +
         p.F_0 * s + 0.5 * p.k_hx * x * x + 0.5 * p.k_hy * y * y + 0.5 * p.k_hphi * phi * phi +
         (d > 0 ? 0.5 * p.k_c1 * d * d : 0.0);
}

// Rayleigh function of the hand dampers and the slide dampers (regions given).
double D_independent(const Params& p, const Vec4& q, const Vec4& qd, const Regions& r) {
  const double d = q[3] - (p.s_max - p.e_1);
  double D = 0.5 * (p.b_hphi * qd[0] * qd[0] + p.b_hx * qd[1] * qd[1] + p.b_hy * qd[2] * qd[2]);
  if (r.backstop && d >= 0) D += 0.5 * p.b_c1 * qd[3] * qd[3];
  if (r.front) D += 0.5 * p.b_c2 * qd[3] * qd[3];
  return D;
}

// Virtual work of P_s (on the slide, along the bore) and Q (on the receiver, forward).
Vec4 Qn_independent(const Params& p, const Vec4& q, double P_s, double Q) {
  const double phi = q[0];
  return {(p.a - p.c) * (P_s - Q), (P_s - Q) * std::cos(phi), -(P_s - Q) * std::sin(phi), P_s};
}

using Fn = std::function<double(const Vec4&)>;
double partial(const Fn& f, Vec4 v, int i, double h) {
  Vec4 a = v, b = v;
  a[i] += h;
  b[i] -= h;
  return (f(a) - f(b)) / (2 * h);
}

// b_i = Q_i - dV/dq_i - dD/dqd_i + dT/dq_i - sum_k d2T/(dqd_i dq_k) qd_k   (paper sec. 5)
Vec4 b_from_lagrangian(const Params& p, const Vec4& q, const Vec4& qd, double P_s, double Q, const Regions& r) {
  Vec4 b;
  for (int i = 0; i < 4; ++i) {
    const double dV = partial([&](const Vec4& qq) { return V_independent(p, qq); }, q, i, 1e-7);
    const double dD = partial([&](const Vec4& v) { return D_independent(p, q, v, r); }, qd, i, 1e-5);
    const double dTq = partial([&](const Vec4& qq) { return T_independent(p, qq, qd); }, q, i, 1e-6);
    double mixed = 0;
    for (int k = 0; k < 4; ++k) {
      auto dT_dqdi = [&](const Vec4& qq) {
        return partial([&](const Vec4& v) { return T_independent(p, qq, v); }, qd, i, 1e-4);
      };
      mixed += partial(dT_dqdi, q, k, 1e-5) * qd[k];
    }
    b[i] = Qn_independent(p, q, P_s, Q)[i] - dV - dD + dTq - mixed;
  }
  return b;
}

Params test_params() { return Params{}; }

}  // namespace

TEST(MassMatrix, IsSymmetricPositiveDefiniteOverTheStateRange) {
  const Params p = test_params();
  for (double phi = -0.6; phi <= 0.6; phi += 0.1)
    for (double s = 0.0; s <= p.s_max; s += 0.005) {
      const Mat4 A = mass_matrix(p, {phi, 0.01, -0.02, s});
      EXPECT_NEAR((A - A.transpose()).norm(), 0.0, 1e-15);
      Eigen::SelfAdjointEigenSolver<Mat4> es(A);
      EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << "phi=" << phi << " s=" << s;
      EXPECT_EQ(A(1, 2), 0.0);  // A23 = 0, as in the paper
    }
}

TEST(MassMatrix, EqualsTheHessianOfTheKineticEnergyInTheVelocities) {
  const Params p = test_params();
  const Vec4 q{0.2, 0.01, -0.003, 0.012}, qd{3.0, 1.0, -0.5, 8.0};
  const Mat4 A = mass_matrix(p, q);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      auto dTi = [&](const Vec4& v) {
        return partial([&](const Vec4& w) { return T_independent(p, q, w); }, v, i, 1e-3);
      };
      EXPECT_NEAR(partial(dTi, qd, j, 1e-3), A(i, j), 1e-8) << i << "," << j;
    }
}

TEST(ForceVector, MatchesTheLagrangianDifferentiatedNumerically) {
  const Params p = test_params();
  const Vec4 qs[] = {{0.15, 0.004, -0.002, 0.01}, {-0.3, -0.01, 0.02, 0.0285}, {0.05, 0.0, 0.0, 0.001}};
  const Vec4 qds[] = {{4.0, 1.5, -0.7, 9.0}, {-7.0, 0.3, 2.0, -6.0}, {1.0, -2.0, 0.5, 3.0}};
  const Regions rs[] = {{false, false}, {true, false}, {false, true}};
  for (int n = 0; n < 3; ++n) {
    const Vec4 expected = b_from_lagrangian(p, qs[n], qds[n], 5000.0, 600.0, rs[n]);
    const Vec4 got = force_vector(p, qs[n], qds[n], {5000.0, 600.0}, rs[n]);
    for (int i = 0; i < 4; ++i)
      EXPECT_NEAR(got[i], expected[i], 1e-5 * (1.0 + std::abs(expected[i]))) << "case " << n << " b" << i + 1;
  }
}

TEST(ForceVector, UsesTheCorrectedCoriolisTermInB3NotThePapersMisprint) {
  const Params p = test_params();
  const Vec4 q{0.4, 0.0, 0.0, 0.01}, qd{6.0, 0.0, 0.0, 9.0};
  const Regions r{false, false};
  const double b3 = force_vector(p, q, qd, {}, r)[2];
  const double lagrange = b_from_lagrangian(p, q, qd, 0, 0, r)[2];
  // The paper's b3: 2 m_s phi' s' sin(phi) in place of cos(phi).
  const double misprint = b3 - 2 * p.m_s * qd[0] * qd[3] * (std::cos(q[0]) - std::sin(q[0]));
  EXPECT_NEAR(b3, lagrange, 1e-5);
  EXPECT_GT(std::abs(misprint - lagrange), 0.1) << "the test must be able to tell the two apart";
}

TEST(StaticEquilibrium, HasZeroAccelerationInBattery) {
  const Params p = test_params();
  const Vec4 q = equilibrium(p);
  EXPECT_DOUBLE_EQ(q[1], 0.0);
  EXPECT_NEAR(q[2], -(p.m_r + p.m_s) * p.g / p.k_hy, 1e-15);
  const Vec3 a = accel_locked(p, q, Vec4::Zero(), {});
  EXPECT_LT(a.norm(), 1e-12);
  // The slide centre is ahead of the receiver centre (b < 0): its weight tips the muzzle down.
  EXPECT_LT(q[0], 0.0);
}

TEST(LockUp, ConservesTheGeneralizedMomentaOfTheReceiverCoordinates) {
  const Params p = test_params();
  const Vec4 q{0.05, 0.004, -0.001, 0.0}, qd{-2.0, 0.8, 0.3, -7.5};
  const Vec3 v = lock_velocities(p, q, qd);
  const Vec4 after{v[0], v[1], v[2], 0.0};
  const Vec4 before_p = generalized_momenta(p, q, qd), after_p = generalized_momenta(p, q, after);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(after_p[i], before_p[i], 1e-14);
  EXPECT_LT(kinetic_energy(p, q, after), kinetic_energy(p, q, qd));  // plastic: energy is lost
}

TEST(SignConventions, RearwardBreechForceDrivesTheSlideToPositiveTravel) {
  const Params p = test_params();
  const Vec4 qdd = accel_free(p, Vec4::Zero(), Vec4::Zero(), {5000.0, 0.0}, {false, false});
  EXPECT_GT(qdd[3], 0.0);
}

TEST(SignConventions, BoreAboveTheReceiverMassCentreClimbsTheMuzzle) {
  Params p = test_params();
  p.g = 0;
  ASSERT_GT(p.a - p.c, 0.0);
  const Vec3 a = accel_locked(p, Vec4::Zero(), Vec4::Zero(), {5000.0, 0.0});
  EXPECT_GT(a[0], 0.0) << "phi'' > 0: muzzle up";
  EXPECT_GT(a[1], 0.0) << "x_r'' > 0: rearward";
  p.c = p.a + 0.01;  // bore above the slide centre and the receiver centre reversed
  EXPECT_LT(accel_locked(p, Vec4::Zero(), Vec4::Zero(), {5000.0, 0.0})[0], 0.0);
}

TEST(SignConventions, SlidePositionFollowsTheReceiverFrame) {
  const Params p = test_params();
  const auto r0 = slide_position(p, {0.0, 0.0, 0.0, 0.01});
  EXPECT_NEAR(r0[0], p.b + 0.01, 1e-15);  // rearward along x at phi = 0
  EXPECT_NEAR(r0[1], p.a, 1e-15);
  const auto r1 = slide_position(p, {0.1, 0.0, 0.0, 0.02});
  EXPECT_LT(r1[1], slide_position(p, {0.1, 0.0, 0.0, 0.0})[1])
      << "with the muzzle up, a slide moving rearward also moves down";
}

TEST(HandLoads, IncludeTheStaticWeightInBattery) {
  const Params p = test_params();
  const auto h = hand_loads(p, equilibrium(p), Vec4::Zero());
  EXPECT_NEAR(h.F_v, -(p.m_r + p.m_s) * p.g, 1e-12);
  EXPECT_DOUBLE_EQ(h.F_h, 0.0);
}

TEST(BreechPulse, PeaksAtTmWithPmaxAndEndsAtBulletExit) {
  const Params p = test_params();
  EXPECT_NEAR(breech_load(p, p.t_m).P_s, p.P_max, 1e-9);
  EXPECT_NEAR(breech_load(p, p.t_m).Q, p.kappa_Q * p.P_max, 1e-9);
  EXPECT_GT(breech_load(p, p.t_e).P_s, 0.0);
  EXPECT_EQ(breech_load(p, p.t_e * 1.001).P_s, 0.0);
  EXPECT_EQ(breech_load(p, 0.0).P_s, 0.0);
}

TEST(BreechPulse, UnlocksWhenTheBreechForceReachesThePreload) {
  Params p = test_params();
  const double tau_u = unlock_delay(p);
  EXPECT_NEAR(breech_load(p, tau_u).P_s, p.F_0, 1e-9);
  EXPECT_NEAR(tau_u, 1.9e-7, 0.1e-7);  // docs/parameters.md: about 0.19 us
  p.F_0 = 0;
  EXPECT_EQ(unlock_delay(p), 0.0);
  p.F_0 = 2 * p.P_max;
  EXPECT_LT(unlock_delay(p), 0.0) << "never unlocks";
}

TEST(BreechTable, InterpolatesLinearlyAndIsZeroOutside) {
  Params p = test_params();
  p.breech_model = BreechModel::Table;
  p.table = {{0.0, 1e-4, 3e-4}, {0.0, 9000.0, 3000.0}, {0.0, 900.0, 300.0}};
  EXPECT_NEAR(breech_load(p, 0.5e-4).P_s, 4500.0, 1e-9);
  EXPECT_NEAR(breech_load(p, 2e-4).Q, 600.0, 1e-9);
  EXPECT_EQ(breech_load(p, 3.1e-4).P_s, 0.0);
  EXPECT_NEAR(breech_load(p, unlock_delay(p)).P_s, p.F_0, 1e-9);
}
