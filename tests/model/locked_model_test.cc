// The locked breech's equations (model/locked.h) against an independent route: the bodies'
// positions and angles written again here from the geometry (receiver, slide, barrel on its cam),
// their Jacobians by finite differences, the mass matrix sum m J^T J + J w^T w, and the force
// vector from the Lagrangian differentiated numerically (T, V, the Rayleigh function and the
// virtual work of the breech and bore forces).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <type_traits>

#include "model/dynamics.h"
#include "model/locked.h"
#include "tests/g17_class.h"

using namespace recoil::model;

namespace {

Params g17() { return test_g17::g17_class(); }

// The cam written out as a polynomial in u (10 u^3 - 15 u^4 + 6 u^5), not from model::cam.
double tilt(const Params& p, double sb) {
  const auto& b = p.barrel;
  if (sb <= b.d_free) return 0.0;
  if (sb >= b.d_stop) return b.th_max;
  const double u = (sb - b.d_free) / (b.d_stop - b.d_free);
  return b.th_max * (10 * std::pow(u, 3) - 15 * std::pow(u, 4) + 6 * std::pow(u, 5));
}

// Positions (x, y) of the receiver, slide and barrel mass centres and the barrel's tilt centre K,
// the breech point on the bore line, and the absolute angles (z component, = -phi for the
// receiver and slide, -(phi + theta) for the barrel).
struct Bodies {
  Eigen::Vector2d r_r, r_s, r_b, r_K, r_P;
  double ang_r, ang_b;
};
Bodies bodies(const Params& p, const Vec5& q) {
  const double phi = q[0], s = q[3], sb = q[4];
  const Eigen::Vector2d i2(std::cos(phi), -std::sin(phi)), j2(std::sin(phi), std::cos(phi));
  const double hb = p.a - p.c, th = tilt(p, sb);
  Bodies o;
  o.r_r = {q[1], q[2]};
  o.r_s = o.r_r + (p.b + s) * i2 + p.a * j2;
  o.r_K = o.r_r + (p.barrel.d_b - p.barrel.l_p + sb) * i2 + hb * j2;
  const Eigen::Vector2d i_b = std::cos(th) * i2 - std::sin(th) * j2;
  o.r_b = o.r_K + p.barrel.l_p * i_b;
  o.r_P = o.r_r + (0.02 + s) * i2 + hb * j2;
  o.ang_r = -phi;
  o.ang_b = -(phi + th);
  return o;
}

// Velocity of a body quantity: its Jacobian (central differences, step h) times q'.
template <class F>
auto rate(F f, const Vec5& q, const Vec5& qd, double h = 1e-7) {
  using R = std::decay_t<decltype(f(q))>;
  R sum = f(q) * 0.0;
  for (int k = 0; k < 5; ++k) {
    Vec5 a = q, b = q;
    a[k] += h;
    b[k] -= h;
    sum += R((f(a) - f(b)) * (qd[k] / (2 * h)));
  }
  return sum;
}

double T_test(const Params& p, const Vec5& q, const Vec5& qd) {
  auto vr = rate([&](const Vec5& x) { return bodies(p, x).r_r; }, q, qd);
  auto vs = rate([&](const Vec5& x) { return bodies(p, x).r_s; }, q, qd);
  auto vb = rate([&](const Vec5& x) { return bodies(p, x).r_b; }, q, qd);
  const double wr = rate([&](const Vec5& x) { return bodies(p, x).ang_r; }, q, qd);
  const double wb = rate([&](const Vec5& x) { return bodies(p, x).ang_b; }, q, qd);
  return 0.5 * (p.m_r * vr.squaredNorm() + p.m_s * vs.squaredNorm() + p.barrel.m_b * vb.squaredNorm() +
                (p.J_r + p.J_s) * wr * wr + p.barrel.J_b * wb * wb);
}

// The mass matrix of T_test by polarization (T_test is exactly quadratic in q').
Mat5 A_test(const Params& p, const Vec5& q) {
  Mat5 A;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      const Vec5 ei = Vec5::Unit(i), ej = Vec5::Unit(j);
      A(i, j) = T_test(p, q, ei + ej) - T_test(p, q, ei) - T_test(p, q, ej);
      if (i == j) A(i, j) = 2 * T_test(p, q, ei);
    }
  return A;
}

double V_test(const Params& p, const Vec5& q) {
  const Bodies o = bodies(p, q);
  const double s = q[3], sb = q[4];
  const double d = s - (p.s_max - p.e_1), e = sb - p.barrel.d_stop;
  return p.g * (p.m_r * o.r_r[1] + p.m_s * o.r_s[1] + p.barrel.m_b * o.r_b[1]) + p.F_0 * s + 0.5 * p.k * s * s +
         0.5 * (p.k_hx * q[1] * q[1] + p.k_hy * q[2] * q[2] + p.k_hphi * q[0] * q[0]) +
         (d > 0 ? 0.5 * p.k_c1 * d * d : 0.0) + (e > 0 ? 0.5 * p.barrel.k_bs * e * e : 0.0);
}

double D_test(const Params& p, const Vec5& qd, const Flags5& f) {
  double D = 0.5 * (p.b_hphi * qd[0] * qd[0] + p.b_hx * qd[1] * qd[1] + p.b_hy * qd[2] * qd[2]);
  if (f.slide.backstop) D += 0.5 * p.b_c1 * qd[3] * qd[3];
  if (f.slide.front) D += 0.5 * p.b_c2 * qd[3] * qd[3];
  if (f.ramp) D += 0.5 * p.barrel.b_cam * qd[4] * qd[4];
  if (f.stop) D += 0.5 * p.barrel.b_bs * qd[4] * qd[4];
  return D;
}

// Virtual work: P_s along the receiver's i2 at a point of the bore line moving with the slide,
// Q forward along the barrel's axis at K.
Vec5 Q_test(const Params& p, const Vec5& q, double P_s, double Q) {
  const double phi = q[0], th = tilt(p, q[4]);
  const Eigen::Vector2d i2(std::cos(phi), -std::sin(phi)), j2(std::sin(phi), std::cos(phi));
  const Eigen::Vector2d i_b = std::cos(th) * i2 - std::sin(th) * j2;
  Vec5 g;
  for (int k = 0; k < 5; ++k) {
    const double h = 1e-7;
    Vec5 a = q, b = q;
    a[k] += h;
    b[k] -= h;
    const Eigen::Vector2d dP = (bodies(p, a).r_P - bodies(p, b).r_P) / (2 * h);
    const Eigen::Vector2d dK = (bodies(p, a).r_K - bodies(p, b).r_K) / (2 * h);
    g[k] = P_s * i2.dot(dP) - Q * i_b.dot(dK);
  }
  return g;
}

// The velocity part of a body quantity's second time derivative: its second directional
// derivative along q' (central differences, a step of 1e-6 in q).
template <class F>
auto curvature(F f, const Vec5& q, const Vec5& qd) {
  const double h = 1e-6 / qd.cwiseAbs().maxCoeff();
  using R = std::decay_t<decltype(f(q))>;
  return R((f(q + h * qd) - 2.0 * f(q) + f(q - h * qd)) / (h * h));
}

// Kane's form of the same equations: A q'' = Q - dV/dq - dD/dq' - sum over the bodies of
// (d r / d q)^T m a_v + (d angle / d q)^T J alpha_v, with a_v and alpha_v the parts of the
// accelerations that q'' does not give.
Vec5 b_test(const Params& p, const Vec5& q, const Vec5& qd, double P_s, double Q, const Flags5& f) {
  auto rs = [&](const Vec5& x) { return bodies(p, x).r_s; };
  auto rb = [&](const Vec5& x) { return bodies(p, x).r_b; };
  auto rr = [&](const Vec5& x) { return bodies(p, x).r_r; };
  auto ar = [&](const Vec5& x) { return bodies(p, x).ang_r; };
  auto ab = [&](const Vec5& x) { return bodies(p, x).ang_b; };
  const Eigen::Vector2d a_r = curvature(rr, q, qd), a_s = curvature(rs, q, qd), a_b = curvature(rb, q, qd);
  const double al_r = curvature(ar, q, qd), al_b = curvature(ab, q, qd);
  const Vec5 gen = Q_test(p, q, P_s, Q);
  Vec5 b;
  const double h = 1e-7;
  for (int i = 0; i < 5; ++i) {
    Vec5 a = q, c = q;
    a[i] += h;
    c[i] -= h;
    auto d = [&](auto fn) {
      using R = std::decay_t<decltype(fn(a))>;
      return R((fn(a) - fn(c)) / (2 * h));
    };
    const double dV = d([&](const Vec5& x) { return V_test(p, x); });
    Vec5 va = qd, vc = qd;
    va[i] += 1e-3;
    vc[i] -= 1e-3;
    const double dD = (D_test(p, va, f) - D_test(p, vc, f)) / 2e-3;
    const double inertia = p.m_r * Eigen::Vector2d(d(rr)).dot(a_r) + p.m_s * Eigen::Vector2d(d(rs)).dot(a_s) +
                           p.barrel.m_b * Eigen::Vector2d(d(rb)).dot(a_b) + (p.J_r + p.J_s) * d(ar) * al_r +
                           p.barrel.J_b * d(ab) * al_b;
    b[i] = gen[i] - dV - dD - inertia;
  }
  return b;
}

// States over the range of the cycle: receiver turned and displaced, slide anywhere, the barrel
// locked, in the ramp or in the stop zone.
std::vector<std::pair<Vec5, Vec5>> states(const Params& p) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<std::pair<Vec5, Vec5>> out;
  const double sbs[] = {0.001, 0.0033, 0.004, 0.0047, 0.0052};
  for (double sb : sbs) {
    Vec5 q, qd;
    q << 0.2 * u(rng), 0.01 * u(rng), 0.01 * u(rng), sb + 0.02 * std::abs(u(rng)), sb;
    qd << 10 * u(rng), u(rng), u(rng), 8 * u(rng), 5 * u(rng);
    (void)p;
    out.push_back({q, qd});
  }
  return out;
}

Flags5 flags_at(const Params& p, const Vec5& q) {
  Flags5 f;
  f.slide = {q[3] > p.s_max - p.e_1, q[3] < p.e_2};
  f.ramp = q[4] > p.barrel.d_free && q[4] < p.barrel.d_stop;
  f.stop = q[4] > p.barrel.d_stop;
  return f;
}

}  // namespace

TEST(LockedCam, IsC2AndItsDerivativesAreThoseOfTheProfile) {
  const Params p = g17();
  const auto& b = p.barrel;
  for (double sb : {b.d_free, b.d_stop}) {
    const Cam lo = cam(b, sb - 1e-12), hi = cam(b, sb + 1e-12);
    EXPECT_NEAR(lo.th, hi.th, 1e-12);
    EXPECT_NEAR(lo.th1, hi.th1, 1e-6);
    EXPECT_NEAR(lo.th2, hi.th2, 1.0);  // th2 ~ th_max / L^2 = 4500 rad/m^2
  }
  for (double sb = b.d_free + 1e-4; sb < b.d_stop; sb += 1.7e-4) {
    const double h = 1e-8;
    EXPECT_NEAR(cam(b, sb).th, tilt(p, sb), 1e-15);
    EXPECT_NEAR(cam(b, sb).th1, (tilt(p, sb + h) - tilt(p, sb - h)) / (2 * h), 1e-5);
    EXPECT_NEAR(cam(b, sb).th2, (cam(b, sb + h).th1 - cam(b, sb - h).th1) / (2 * h), 1e-2);
  }
  EXPECT_EQ(cam(b, b.d_stop + 1e-3).th, b.th_max);
}

TEST(LockedMassMatrix, IsSymmetricPositiveDefiniteAndTheKineticEnergysHessian) {
  const Params p = g17();
  for (const auto& [q, qd] : states(p)) {
    const Mat5 A = mass_matrix5(p, q);
    EXPECT_LT((A - A.transpose()).norm(), 1e-15);
    EXPECT_GT(A.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff(), 0.0);
    const Mat5 At = A_test(p, q);
    EXPECT_LT((A - At).cwiseAbs().maxCoeff(), 1e-8 * At.cwiseAbs().maxCoeff()) << "s_b = " << q[4] << "\n" << A - At;
    EXPECT_NEAR(kinetic_energy5(p, q, qd), T_test(p, q, qd), 1e-8 * T_test(p, q, qd));
  }
}

TEST(LockedForceVector, MatchesTheLagrangianDifferentiatedNumericallyOverTheCamRamp) {
  const Params p = g17();
  for (const auto& [q, qd] : states(p)) {
    const Flags5 f = flags_at(p, q);
    const BreechLoad load{9000.0, 900.0};
    const Vec5 b = force_vector5(p, q, qd, load, f);
    const Vec5 bt = b_test(p, q, qd, load.P_s, load.Q, f);
    for (int i = 0; i < 5; ++i)
      EXPECT_NEAR(b[i], bt[i], 2e-5 * (1.0 + std::abs(bt[i]))) << "row " << i << ", s_b = " << q[4];
  }
}

TEST(LockedModel, ReducesToTheBlowbackModelWithAMasslessBarrelAndNoCam) {
  Params p;  // the P-64
  p.barrel.m_b = p.barrel.J_b = 0.0;
  p.barrel.d_free = p.barrel.d_stop = p.barrel.th_max = 0.0;
  for (const auto& [q, qd] : states(p)) {
    Vec5 q5 = q, qd5 = qd;
    q5[4] = 0.0;
    qd5[4] = 0.0;
    const Vec4 q4 = q5.head<4>(), qd4 = qd5.head<4>();
    const Regions r{q4[3] > p.s_max - p.e_1, q4[3] < p.e_2};
    const BreechLoad load{8000.0, 960.0};
    EXPECT_LT((mass_matrix5(p, q5).topLeftCorner<4, 4>() - mass_matrix(p, q4)).cwiseAbs().maxCoeff(), 1e-15);
    const Vec5 b5 = force_vector5(p, q5, qd5, load, Flags5{r, false, false});
    const Vec4 b4 = force_vector(p, q4, qd4, load, r);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(b5[i], b4[i], 1e-12 * (1 + std::abs(b4[i]))) << i;
    EXPECT_NEAR(potential_energy5(p, q5), potential_energy(p, q4), 1e-12);
  }
}

TEST(LockedModes, TheCoupledEquationsAreTheUnlockedOnesWithTheCouplingForce) {
  const Params p = g17();
  for (auto [q, qd] : states(p)) {
    q[3] = q[4];
    qd[3] = qd[4];
    const Flags5 f = flags_at(p, q);
    const BreechLoad load{12000.0, 1200.0};
    const Vec5 a = accel5(p, Mode::Coupled, q, qd, load, f);
    EXPECT_EQ(a[3], a[4]);
    // A5 a - b5 is the constraint force: lambda on the slide, -lambda on the barrel, nothing else.
    const Vec5 r = mass_matrix5(p, q) * a - force_vector5(p, q, qd, load, f);
    const double lambda = coupling_force(p, q, qd, load, f);
    const double scale = std::abs(lambda) + 1.0;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(r[i], 0.0, 1e-10 * scale);
    EXPECT_NEAR(r[3], lambda, 1e-10 * scale);
    EXPECT_NEAR(r[4], -lambda, 1e-10 * scale);
    // g = s'' - s_b'' of the unlocked equations has the opposite sign of lambda.
    const double g = separation_rate(p, q, qd, load, f);
    if (std::abs(lambda) > 1e-6) {
      EXPECT_EQ(g > 0, lambda < 0) << lambda << " " << g;
    }
  }
}

TEST(LockedImpacts, ConserveLinearAndAngularMomentumAndLoseEnergy) {
  Params p = g17();
  for (const auto& [q0, qd] : states(p)) {
    struct Case {
      Mode to;
      Vec5 q;
    };
    Vec5 qk = q0, qb = q0;
    qk[3] = qk[4];  // pickup: the gap closed
    qb[3] = qb[4] = 0.0;
    for (const Case& c : {Case{Mode::Parked, q0}, Case{Mode::Coupled, qk}, Case{Mode::Battery, qb}}) {
      const Vec5 v = impact5(p, c.to, c.q, qd);
      const auto m0 = momentum5(p, c.q, qd), m1 = momentum5(p, c.q, v);
      EXPECT_NEAR((m1.p - m0.p).norm(), 0.0, 1e-12 * m0.p.norm() + 1e-14);
      EXPECT_NEAR(m1.L_O, m0.L_O, 1e-12 * (std::abs(m0.L_O) + 0.1 * m0.p.norm()));
      EXPECT_LE(kinetic_energy5(p, c.q, v), kinetic_energy5(p, c.q, qd) * (1 + 1e-14));
      if (c.to == Mode::Parked) {
        EXPECT_EQ(v[4], 0.0);
      } else if (c.to == Mode::Coupled) {
        EXPECT_EQ(v[3], v[4]);
      } else {
        EXPECT_EQ(v[3], 0.0);
      }
    }
  }
}

TEST(LockedEquilibrium, HasZeroAccelerationInBattery) {
  const Params p = g17();
  const Vec5 q = equilibrium5(p);
  const Vec5 a = accel5(p, Mode::Battery, q, Vec5::Zero(), {}, {});
  EXPECT_LT(a.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(q[2], -(p.m_r + p.m_s + p.barrel.m_b) * p.g / p.k_hy, 1e-15);
}
