#include "model/dynamics.h"

#include <array>
#include <cmath>

namespace recoil::model {

namespace {

// Taylor coefficients (-1)^k / n! of cos (n = 2k, k = 0..8) and sin (n = 2k + 1, k = 0..7).
template <int N>
constexpr std::array<double, N> taylor(int first) {
  std::array<double, N> c{};
  double f = 1.0;
  for (int n = 1; n <= first; ++n) f *= n;
  for (int k = 0; k < N; ++k) {
    c[k] = (k % 2 ? -1.0 : 1.0) / f;
    f *= (first + 2 * k + 1.0) * (first + 2 * k + 2.0);
  }
  return c;
}
constexpr auto kCos = taylor<9>(0);
constexpr auto kSin = taylor<8>(1);

// cos_sin's body, inlined into this file's functions (a call to an exported function is not
// inlined in position-independent code, and the RHS makes one per call). Horner's rule in phi^2
// for cos and sin side by side in one packet of two (the same operations lane by lane, so the
// same results as two scalar loops); the first omitted terms, phi^18/18! and phi^17/17!, are below
// 1e-20 of the result at |phi| = 0.5.
using D2 = double __attribute__((vector_size(16)));
inline CosSin small_angle_cos_sin(double phi) {
  if (!(std::abs(phi) <= 0.5)) return {std::cos(phi), std::sin(phi)};
  const double x2 = phi * phi;
  const D2 x2v = {x2, x2};
  D2 v = {kCos[8], kSin[7]};
#pragma GCC unroll 8
  for (int j = 0; j < 7; ++j) v = D2{kCos[7 - j], kSin[6 - j]} + x2v * v;
  return {kCos[0] + x2 * v[0], phi * v[1]};
}

// contact_force's body, inlined into the force vector for the same reason.
inline double contact(const Params& p, double s, double ds, const Regions& r) {
  double f = 0.0;
  // Backstop: elasto-plastic Kelvin-Voigt element over the last e_1 of travel.
  if (r.backstop) f += -p.k_c1 * (s - (p.s_max - p.e_1)) - p.b_c1 * ds;
  // Front zone: plastic damper over the first e_2 of travel.
  if (r.front) f += -p.b_c2 * ds;
  return f;
}

}  // namespace

CosSin cos_sin(double phi) { return small_angle_cos_sin(phi); }

Mat4 mass_matrix(const Params& p, const Vec4& q) {
  const double s = q[3];
  const auto [c, sn] = small_angle_cos_sin(q[0]);
  const double bs = p.b + s;
  const double m = p.m_r + p.m_s;
  Mat4 A;
  A(0, 0) = p.J_r + p.J_s + p.m_s * (bs * bs + p.a * p.a);
  A(0, 1) = p.m_s * (p.a * c - bs * sn);
  A(0, 2) = -p.m_s * (bs * c + p.a * sn);
  A(0, 3) = p.m_s * p.a;
  A(1, 1) = m;
  A(1, 2) = 0.0;
  A(1, 3) = p.m_s * c;
  A(2, 2) = m;
  A(2, 3) = -p.m_s * sn;
  A(3, 3) = p.m_s;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < i; ++j) A(i, j) = A(j, i);
  return A;
}

double contact_force(const Params& p, double s, double ds, const Regions& r) { return contact(p, s, ds, r); }

namespace {

// b(q, q', t) with cos phi and sin phi given: force_vector and the accelerations share one
// sincos per right-hand side.
[[gnu::always_inline]] inline Vec4 force_vector_cs(const Params& p, const Vec4& q, const Vec4& qd, const BreechLoad& f,
                                                   const Regions& r, const Vec4& extra, double c, double sn) {
  const double phi = q[0], x = q[1], y = q[2], s = q[3];
  const double dphi = qd[0], dx = qd[1], dy = qd[2], ds = qd[3];
  const double bs = p.b + s;
  const double net = f.P_s - f.Q;
  const double m = p.m_r + p.m_s;
  Vec4 b;
  b[0] = -2.0 * p.m_s * bs * dphi * ds + p.m_s * p.g * (bs * c + p.a * sn) + (p.a - p.c) * net - p.k_hphi * phi -
         p.b_hphi * dphi;
  b[1] = 2.0 * p.m_s * dphi * ds * sn + p.m_s * (bs * c + p.a * sn) * dphi * dphi + net * c - p.k_hx * x - p.b_hx * dx;
  // Corrected Coriolis term: cos phi (the paper prints sin phi).
  b[2] = 2.0 * p.m_s * dphi * ds * c + p.m_s * (p.a * c - bs * sn) * dphi * dphi - m * p.g - net * sn - p.k_hy * y -
         p.b_hy * dy;
  b[3] = contact(p, s, ds, r) + p.m_s * bs * dphi * dphi + p.m_s * p.g * sn - (p.F_0 + p.k * s) + f.P_s;
  return b + extra;
}

}  // namespace

Vec4 force_vector(const Params& p, const Vec4& q, const Vec4& qd, const BreechLoad& f, const Regions& r,
                  const Vec4& extra) {
  const auto [c, sn] = small_angle_cos_sin(q[0]);
  return force_vector_cs(p, q, qd, f, r, extra, c, sn);
}

// The solves below use the structure of A (A22 = A33 = m = m_r + m_s, A23 = 0, A24 = m_s cos phi,
// A34 = -m_s sin phi, A14 = m_s a): eliminating x_r'' and y_r'' (rows 2 and 3) leaves a 2x2
// (free) or 1x1 (locked) system in phi'' and s'' whose Schur complement has the closed form
//   S = [[J + mu (a^2 + (b+s)^2), mu a], [mu a, mu]],  J = J_r + J_s,  mu = m_r m_s / m,
// det S = mu (J + mu (b+s)^2) > 0. Exact algebra, no cancellation; the same solution as a
// Cholesky solve of A q'' = b to rounding, at a fraction of its cost (it runs in every RHS call).
Vec4 accel_free(const Params& p, const Vec4& q, const Vec4& qd, const BreechLoad& f, const Regions& r,
                const Vec4& extra) {
  const auto [c, sn] = small_angle_cos_sin(q[0]);
  const Vec4 b = force_vector_cs(p, q, qd, f, r, extra, c, sn);
  const double bs = p.b + q[3];
  const double m = p.m_r + p.m_s;
  const double mu = p.m_r * p.m_s / m;
  const double J = p.J_r + p.J_s;
  const double A12 = p.m_s * (p.a * c - bs * sn), A13 = -p.m_s * (bs * c + p.a * sn);
  const double A24 = p.m_s * c, A34 = -p.m_s * sn;
  // Right-hand sides of the reduced system (rows 1 and 4 after eliminating rows 2 and 3).
  const double r1 = b[0] - (A12 * b[1] + A13 * b[2]) / m;
  const double r4 = b[3] - (A24 * b[1] + A34 * b[2]) / m;
  const double den = J + mu * bs * bs;  // det S / mu
  Vec4 a;
  a[0] = (r1 - p.a * r4) / den;
  a[3] = r4 / mu - p.a * a[0];
  a[1] = (b[1] - A12 * a[0] - A24 * a[3]) / m;
  a[2] = (b[2] - A13 * a[0] - A34 * a[3]) / m;
  return a;
}

Vec3 accel_locked(const Params& p, const Vec4& q, const Vec4& qd, const BreechLoad& f, const Vec4& extra) {
  Vec4 q0 = q, qd0 = qd;
  q0[3] = 0.0;
  qd0[3] = 0.0;
  const auto [c, sn] = small_angle_cos_sin(q[0]);
  const Vec4 b = force_vector_cs(p, q0, qd0, f, Regions{false, false}, extra, c, sn);
  const double m = p.m_r + p.m_s;
  const double mu = p.m_r * p.m_s / m;
  const double J = p.J_r + p.J_s;
  const double bs = p.b;
  const double A12 = p.m_s * (p.a * c - bs * sn), A13 = -p.m_s * (bs * c + p.a * sn);
  // 1x1 Schur complement: A11 - (A12^2 + A13^2) / m = J + mu (a^2 + b^2).
  Vec3 a;
  a[0] = (b[0] - (A12 * b[1] + A13 * b[2]) / m) / (J + mu * (p.a * p.a + bs * bs));
  a[1] = (b[1] - A12 * a[0]) / m;
  a[2] = (b[2] - A13 * a[0]) / m;
  return a;
}

Vec3 lock_velocities(const Params& p, const Vec4& q, const Vec4& qd) {
  Vec4 q0 = q;
  q0[3] = 0.0;
  const Mat4 A = mass_matrix(p, q0);
  const Vec3 momenta = A.topRows<3>() * qd;
  return A.topLeftCorner<3, 3>().llt().solve(momenta);
}

Vec4 generalized_momenta(const Params& p, const Vec4& q, const Vec4& qd) { return mass_matrix(p, q) * qd; }

Vec4 equilibrium(const Params& p) {
  Vec4 q = Vec4::Zero();
  if (p.k_hy > 0.0) q[2] = -(p.m_r + p.m_s) * p.g / p.k_hy;
  if (p.k_hphi > 0.0) {
    // Newton on r(phi) = k_hphi phi - m_s g (b cos phi + a sin phi); converges in a few steps
    // since the gravity moment is small against the hand's angular stiffness.
    double phi = 0.0;
    for (int it = 0; it < 50; ++it) {
      const auto [c, sn] = small_angle_cos_sin(phi);
      const double r = p.k_hphi * phi - p.m_s * p.g * (p.b * c + p.a * sn);
      const double dr = p.k_hphi - p.m_s * p.g * (-p.b * sn + p.a * c);
      const double step = r / dr;
      phi -= step;
      if (std::abs(step) < 1e-16) break;
    }
    q[0] = phi;
  }
  return q;
}

Eigen::Vector2d slide_position(const Params& p, const Vec4& q) {
  const double bs = p.b + q[3];
  const auto [c, sn] = small_angle_cos_sin(q[0]);
  return {q[1] + bs * c + p.a * sn, q[2] - bs * sn + p.a * c};
}

HandLoads hand_loads(const Params& p, const Vec4& q, const Vec4& qd) {
  return {p.k_hx * q[1] + p.b_hx * qd[1], p.k_hy * q[2] + p.b_hy * qd[2], p.k_hphi * q[0] + p.b_hphi * qd[0]};
}

double kinetic_energy(const Params& p, const Vec4& q, const Vec4& qd) { return 0.5 * qd.dot(mass_matrix(p, q) * qd); }

double potential_energy(const Params& p, const Vec4& q) {
  const double phi = q[0], x = q[1], y = q[2], s = q[3];
  const double y_s = slide_position(p, q)[1];
  const double delta = std::max(0.0, s - (p.s_max - p.e_1));
  return p.m_r * p.g * y + p.m_s * p.g * y_s + p.F_0 * s + 0.5 * p.k * s * s +
         0.5 * (p.k_hx * x * x + p.k_hy * y * y + p.k_hphi * phi * phi) + 0.5 * p.k_c1 * delta * delta;
}

Power power(const Params& p, const Vec4& q, const Vec4& qd, const BreechLoad& f, const Regions& r, bool slide_free,
            const Vec4& extra) {
  const auto [c, sn] = small_angle_cos_sin(q[0]);
  // Generalized direction of a force along the bore (i2) applied through the model's
  // virtual work: phi: (a - c), x_r: cos phi, y_r: -sin phi.
  const double bore_rate = (p.a - p.c) * qd[0] + c * qd[1] - sn * qd[2];
  const double ds = slide_free ? qd[3] : 0.0;
  Power w;
  w.breech = f.P_s * (bore_rate + ds);
  w.bore = -f.Q * bore_rate;
  Vec4 v = qd;
  v[3] = ds;
  w.extra = extra.dot(v);
  w.hand_x = p.b_hx * qd[1] * qd[1];
  w.hand_y = p.b_hy * qd[2] * qd[2];
  w.hand_phi = p.b_hphi * qd[0] * qd[0];
  if (slide_free && r.backstop) w.backstop = p.b_c1 * ds * ds;
  if (slide_free && r.front) w.front = p.b_c2 * ds * ds;
  return w;
}

}  // namespace recoil::model
