#include "model/locked.h"

#include <algorithm>
#include <cmath>

namespace recoil::model {

namespace {

using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 5, 5>;
using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 5, 1>;

double h_b(const Params& p) { return p.a - p.c; }

// E^T A E and E^T b for a mode, with E made of unit columns (and e_s + e_sb for K).
MatN reduce(const Mat5& A, Mode m) {
  const Embedding E = embedding(m);
  return E.transpose() * A * E;
}

}  // namespace

namespace {

// The cam profile; the ramp's polynomial past d_stop when `above`, short of d_free when `below`
// (see segment_cam()).
Cam cam_profile(const Barrel& b, double s_b, bool above, bool below) {
  const double L = b.d_stop - b.d_free;
  if (!(L > 0.0) || (s_b <= b.d_free && !below)) return {};
  if (s_b >= b.d_stop && !above) return {b.th_max, 0.0, 0.0};
  const double u = (s_b - b.d_free) / L;
  const double S = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
  const double S1 = 30.0 * u * u * (1.0 - u) * (1.0 - u);
  const double S2 = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u);
  return {b.th_max * S, b.th_max * S1 / L, b.th_max * S2 / (L * L)};
}

// The cam as a segment of the coupled or unlocked motion has it: the piece its flags name, carried
// on smoothly past the switching surface that ends the segment (the profile is only C2 at d_free
// and d_stop, and a step over the surface before the event is located there saw the kink: a run of
// rejected steps each time). Only across surfaces with an event in that mode (docs/model.md's
// event table): coupled, the locked travel (barrel unlock at d_free), the ramp short of d_free
// (relock: the pair only comes forward after its maximum travel) and the stop (stop off); coupled
// or unlocked, the ramp past d_stop (separation at the stop, stop contact) and the stop (unlocked:
// the catch at the stop). Elsewhere the profile at s_b.
Cam segment_cam(const Barrel& b, double s_b, Mode m, const Flags5& fl) {
  if (m != Mode::Coupled && m != Mode::Unlocked) return cam(b, s_b);
  if (fl.stop) return {b.th_max, 0.0, 0.0};
  if (fl.ramp) return cam_profile(b, s_b, true, m == Mode::Coupled);
  return m == Mode::Coupled ? Cam{} : cam(b, s_b);
}

}  // namespace

Cam cam(const Barrel& b, double s_b) { return cam_profile(b, s_b, false, false); }

namespace {

// The barrel's geometry at s_b, with the cosine and sine of its tilt (bore_direction needs them).
BarrelGeometry geometry5(const Params& p, double s_b, const Cam& c, CosSin& tilt) {
  const Barrel& b = p.barrel;
  BarrelGeometry g;
  g.cam = c;
  // theta is 0 in battery and on the locked travel, most of the cycle: no sincos there.
  tilt = g.cam.th == 0.0 ? CosSin{1.0, 0.0} : cos_sin(g.cam.th);
  const double ct = tilt.c, st = tilt.s;
  const double th1 = g.cam.th1, th2 = g.cam.th2, l = b.l_p;
  g.U = b.d_b - l + s_b + l * ct;
  g.W = h_b(p) - l * st;
  g.U1 = 1.0 - l * th1 * st;
  g.W1 = -l * th1 * ct;
  g.U2 = -l * (th2 * st + th1 * th1 * ct);
  g.W2 = -l * (th2 * ct - th1 * th1 * st);
  return g;
}

// What the mass matrix, the force vector and the load directions at one q have in common: the
// trig of phi and of the tilt, the cam and the barrel's geometry. A right-hand side used to
// compute each of them two or three times; the values are the same, so are the results.
struct Kinematics5 {
  CosSin phi, tilt;
  BarrelGeometry g;
};
Kinematics5 kinematics5(const Params& p, const Vec5& q, const Cam& c) {
  Kinematics5 k;
  k.phi = cos_sin(q[0]);
  k.g = geometry5(p, q[4], c, k.tilt);
  return k;
}
Kinematics5 kinematics5(const Params& p, const Vec5& q) { return kinematics5(p, q, cam(p.barrel, q[4])); }

Mat5 mass_terms5(const Params& p, const Vec5& q, const Kinematics5& k) {
  const auto [c, sn] = k.phi;
  const double bs = p.b + q[3];
  const auto& g = k.g;
  const double ms = p.m_s, mb = p.barrel.m_b, M = p.m_r + p.m_s + mb;
  const double Jb = p.barrel.J_b;
  Mat5 A;
  A(0, 0) = p.J_r + p.J_s + Jb + ms * (bs * bs + p.a * p.a) + mb * (g.U * g.U + g.W * g.W);
  A(0, 1) = ms * (p.a * c - bs * sn) + mb * (g.W * c - g.U * sn);
  A(0, 2) = -ms * (bs * c + p.a * sn) - mb * (g.U * c + g.W * sn);
  A(0, 3) = ms * p.a;
  A(0, 4) = mb * (g.W * g.U1 - g.U * g.W1) + Jb * g.cam.th1;
  A(1, 1) = M;
  A(1, 2) = 0.0;
  A(1, 3) = ms * c;
  A(1, 4) = mb * (g.U1 * c + g.W1 * sn);
  A(2, 2) = M;
  A(2, 3) = -ms * sn;
  A(2, 4) = mb * (g.W1 * c - g.U1 * sn);
  A(3, 3) = ms;
  A(3, 4) = 0.0;
  A(4, 4) = mb * (g.U1 * g.U1 + g.W1 * g.W1) + Jb * g.cam.th1 * g.cam.th1;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < i; ++j) A(i, j) = A(j, i);
  return A;
}

Vec5 breech_dir5(const Params& p, const Kinematics5& k) {
  Vec5 d;
  d << h_b(p), k.phi.c, -k.phi.s, 1.0, 0.0;
  return d;
}

Vec5 bore_dir5(const Params& p, const Vec5& q, const Kinematics5& k) {
  const double th = k.g.cam.th;
  const auto [ct, st] = k.tilt;
  const double X = p.barrel.d_b - p.barrel.l_p + q[4];
  Vec5 d;
  // With no tilt q[0] + th is q[0]: its trig is known.
  const auto [cpt, spt] = th == 0.0 ? k.phi : cos_sin(q[0] + th);
  d << -(h_b(p) * ct + X * st), -cpt, spt, 0.0, -ct;
  return d;
}

Vec5 force_terms5(const Params& p, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl,
                  const Kinematics5& k) {
  const double phi = q[0], x = q[1], y = q[2], s = q[3], sb = q[4];
  const double dphi = qd[0], dx = qd[1], dy = qd[2], ds = qd[3], dsb = qd[4];
  const auto [c, sn] = k.phi;
  const double bs = p.b + s;
  const double ms = p.m_s, mb = p.barrel.m_b, M = p.m_r + p.m_s + mb, G = p.g, Jb = p.barrel.J_b;
  const auto& g = k.g;
  const double Ai = g.U2 * dsb * dsb + 2.0 * g.W1 * dphi * dsb - g.U * dphi * dphi;
  const double Aj = g.W2 * dsb * dsb - 2.0 * g.U1 * dphi * dsb - g.W * dphi * dphi;
  Vec5 b;
  b[0] = -2.0 * ms * bs * dphi * ds + ms * G * (bs * c + p.a * sn) - mb * (g.W * Ai - g.U * Aj) -
         Jb * g.cam.th2 * dsb * dsb + mb * G * (g.U * c + g.W * sn) - p.k_hphi * phi - p.b_hphi * dphi;
  b[1] = 2.0 * ms * dphi * ds * sn + ms * (bs * c + p.a * sn) * dphi * dphi - mb * (c * Ai + sn * Aj) - p.k_hx * x -
         p.b_hx * dx;
  b[2] = 2.0 * ms * dphi * ds * c + ms * (p.a * c - bs * sn) * dphi * dphi - mb * (-sn * Ai + c * Aj) - M * G -
         p.k_hy * y - p.b_hy * dy;
  b[3] = contact_force(p, s, ds, fl.slide) + ms * bs * dphi * dphi + ms * G * sn - (p.F_0 + p.k * s);
  b[4] = -mb * (g.U1 * Ai + g.W1 * Aj) - Jb * g.cam.th1 * g.cam.th2 * dsb * dsb + mb * G * (g.U1 * sn - g.W1 * c) +
         barrel_force(p, sb, dsb, fl);
  if (f.P_s != 0.0) b += f.P_s * breech_dir5(p, k);
  if (f.Q != 0.0) b += f.Q * bore_dir5(p, q, k);
  return b;
}

}  // namespace

BarrelGeometry barrel_geometry(const Params& p, double s_b) {
  CosSin tilt;
  return geometry5(p, s_b, cam(p.barrel, s_b), tilt);
}

Mat5 mass_matrix5(const Params& p, const Vec5& q) { return mass_terms5(p, q, kinematics5(p, q)); }

Vec5 breech_direction(const Params& p, const Vec5& q) { return breech_dir5(p, kinematics5(p, q)); }

Vec5 bore_direction(const Params& p, const Vec5& q) { return bore_dir5(p, q, kinematics5(p, q)); }

double barrel_force(const Params& p, double s_b, double ds_b, const Flags5& fl) {
  double f = 0.0;
  if (fl.ramp) f -= p.barrel.b_cam * ds_b;
  if (fl.stop) f -= p.barrel.k_bs * (s_b - p.barrel.d_stop) + p.barrel.b_bs * ds_b;
  return f;
}

Vec5 force_vector5(const Params& p, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl) {
  return force_terms5(p, q, qd, f, fl, kinematics5(p, q));
}

int dof(Mode m) {
  switch (m) {
    case Mode::Battery:
      return 3;
    case Mode::Unlocked:
      return 5;
    default:
      return 4;
  }
}

Embedding embedding(Mode m) {
  Embedding E = Embedding::Zero(5, dof(m));
  for (int i = 0; i < std::min(dof(m), 4); ++i) E(i, i) = 1.0;
  if (m == Mode::Coupled) E(4, 3) = 1.0;
  if (m == Mode::Unlocked) E(4, 4) = 1.0;
  return E;
}

namespace {

// Solves K a = r for a mode's N x N mass matrix (N = 3, 4, 5: the leading block of A5 or the
// coupled E^T A5 E; symmetric positive definite) by its structure: the rows of x_r and y_r are M
// on the diagonal and 0 between them (docs/model.md). Eliminating those two leaves the Schur
// complement on phi and the slide's and barrel's coordinates, 1 x 1 to 3 x 3, solved by its
// adjugate: one division per solve. Cholesky's chain of N square roots and divisions was the
// latency of a right-hand side (and Eigen's fixed-size LLT ran loops over dynamic-size blocks).
// A matrix that is not positive definite gives inf or NaN (the integrators stop on a non-finite
// state).
template <int N, class M, class V>
Eigen::Matrix<double, N, 1> mode_solve(const M& K, const V& r) {
  constexpr int n = N - 2;            // phi, then s (or the coupled pair's s), then s_b
  constexpr int kIdx[3] = {0, 3, 4};  // their rows in K
  const double invM = 1.0 / K(1, 1);
  double S[3][3], g[3], y[3];
#pragma GCC unroll 3
  for (int i = 0; i < n; ++i) {
    const int a = kIdx[i];
    g[i] = r[a] - (K(a, 1) * r[1] + K(a, 2) * r[2]) * invM;
#pragma GCC unroll 3
    for (int j = 0; j <= i; ++j) {
      const int c = kIdx[j];
      S[i][j] = S[j][i] = K(a, c) - (K(a, 1) * K(c, 1) + K(a, 2) * K(c, 2)) * invM;
    }
  }
  if constexpr (n == 1) {
    y[0] = g[0] / S[0][0];
  } else if constexpr (n == 2) {
    const double inv = 1.0 / (S[0][0] * S[1][1] - S[0][1] * S[0][1]);
    y[0] = (S[1][1] * g[0] - S[0][1] * g[1]) * inv;
    y[1] = (S[0][0] * g[1] - S[0][1] * g[0]) * inv;
  } else {
    const double c00 = S[1][1] * S[2][2] - S[1][2] * S[1][2], c01 = S[0][2] * S[1][2] - S[0][1] * S[2][2];
    const double c02 = S[0][1] * S[1][2] - S[0][2] * S[1][1], c11 = S[0][0] * S[2][2] - S[0][2] * S[0][2];
    const double c12 = S[0][1] * S[0][2] - S[0][0] * S[1][2], c22 = S[0][0] * S[1][1] - S[0][1] * S[0][1];
    const double inv = 1.0 / (S[0][0] * c00 + S[0][1] * c01 + S[0][2] * c02);
    y[0] = (c00 * g[0] + c01 * g[1] + c02 * g[2]) * inv;
    y[1] = (c01 * g[0] + c11 * g[1] + c12 * g[2]) * inv;
    y[2] = (c02 * g[0] + c12 * g[1] + c22 * g[2]) * inv;
  }
  Eigen::Matrix<double, N, 1> x;
  double sx = 0.0, sy = 0.0;
#pragma GCC unroll 3
  for (int i = 0; i < n; ++i) {
    x[kIdx[i]] = y[i];
    sx += K(1, kIdx[i]) * y[i];
    sy += K(2, kIdx[i]) * y[i];
  }
  x[1] = (r[1] - sx) * invM;
  x[2] = (r[2] - sy) * invM;
  return x;
}

// The mode's equations E^T A5 E a = E^T b5 written out per mode (fixed sizes: this runs in every
// right-hand side), solved by Cholesky and returned as q5'' = E a.
Vec5 mode_accel5(const Mat5& A, const Vec5& b, Mode m) {
  Vec5 out = Vec5::Zero();
  switch (m) {
    case Mode::Battery:
      out.head<3>() = mode_solve<3>(A, b);
      break;
    case Mode::Parked:
      out.head<4>() = mode_solve<4>(A, b);
      break;
    case Mode::Coupled: {
      Eigen::Matrix4d K = A.topLeftCorner<4, 4>();
      K.col(3).head<3>() += A.col(4).head<3>();
      K.row(3).head<3>() = K.col(3).head<3>().transpose();
      K(3, 3) = A(3, 3) + 2.0 * A(3, 4) + A(4, 4);
      Eigen::Vector4d bk = b.head<4>();
      bk[3] += b[4];
      out.head<4>() = mode_solve<4>(K, bk);
      out[4] = out[3];
      break;
    }
    case Mode::Unlocked:
      out = mode_solve<5>(A, b);
      break;
  }
  return out;
}

}  // namespace

Vec5 accel5(const Params& p, Mode m, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl,
            const Vec4& extra) {
  const Kinematics5 k = kinematics5(p, q, segment_cam(p.barrel, q[4], m, fl));
  Vec5 b = force_terms5(p, q, qd, f, fl, k);
  if ((extra.array() != 0.0).any()) b.head<4>() += extra;  // none: b bit for bit as without effects
  return mode_accel5(mass_terms5(p, q, k), b, m);
}

double coupling_force(const Params& p, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl,
                      const Vec4& extra) {
  const Kinematics5 k = kinematics5(p, q, segment_cam(p.barrel, q[4], Mode::Coupled, fl));
  const Mat5 A = mass_terms5(p, q, k);
  Vec5 b = force_terms5(p, q, qd, f, fl, k);
  if ((extra.array() != 0.0).any()) b.head<4>() += extra;  // none: b bit for bit as without effects
  return A.row(3).dot(mode_accel5(A, b, Mode::Coupled)) - b[3];
}

double separation_rate(const Params& p, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl,
                       const Vec4& extra) {
  const Kinematics5 k = kinematics5(p, q);
  Vec5 b = force_terms5(p, q, qd, f, fl, k);
  if ((extra.array() != 0.0).any()) b.head<4>() += extra;  // none: b bit for bit as without effects
  const Vec5 a = mass_terms5(p, q, k).ldlt().solve(b);
  return a[3] - a[4];
}

Vec5 impact5(const Params& p, Mode to, const Vec5& q, const Vec5& qd) {
  const Mat5 A = mass_matrix5(p, q);
  const Embedding E = embedding(to);
  const MatN Am = reduce(A, to);
  const VecN rhs = E.transpose() * (A * qd);
  const VecN v = Am.llt().solve(rhs);
  return E * v;
}

Vec5 equilibrium5(const Params& p) {
  Vec5 q = Vec5::Zero();
  const double mb = p.barrel.m_b, hb = h_b(p);
  if (p.k_hy > 0.0) q[2] = -(p.m_r + p.m_s + mb) * p.g / p.k_hy;
  if (p.k_hphi > 0.0) {
    double phi = 0.0;
    for (int it = 0; it < 50; ++it) {
      const auto [c, sn] = cos_sin(phi);
      const double r = p.k_hphi * phi - p.g * (p.m_s * (p.b * c + p.a * sn) + mb * (p.barrel.d_b * c + hb * sn));
      const double dr = p.k_hphi - p.g * (p.m_s * (-p.b * sn + p.a * c) + mb * (-p.barrel.d_b * sn + hb * c));
      const double step = r / dr;
      phi -= step;
      if (std::abs(step) < 1e-16) break;
    }
    q[0] = phi;
  }
  return q;
}

namespace {

double kinetic5(const Vec5& qd, const Mat5& A) { return 0.5 * qd.dot(A * qd); }

double potential5(const Params& p, const Vec5& q, const Kinematics5& k) {
  const double phi = q[0], x = q[1], y = q[2], s = q[3], sb = q[4];
  const auto [c, sn] = k.phi;
  const double y_s = y - (p.b + s) * sn + p.a * c;
  const double y_b = q[2] - k.g.U * sn + k.g.W * c;  // barrel_position's y
  const double delta = std::max(0.0, s - (p.s_max - p.e_1));
  const double stop = std::max(0.0, sb - p.barrel.d_stop);
  return p.g * (p.m_r * y + p.m_s * y_s + p.barrel.m_b * y_b) + p.F_0 * s + 0.5 * p.k * s * s +
         0.5 * (p.k_hx * x * x + p.k_hy * y * y + p.k_hphi * phi * phi) + 0.5 * p.k_c1 * delta * delta +
         0.5 * p.barrel.k_bs * stop * stop;
}

}  // namespace

double kinetic_energy5(const Params& p, const Vec5& q, const Vec5& qd) { return kinetic5(qd, mass_matrix5(p, q)); }

double potential_energy5(const Params& p, const Vec5& q) { return potential5(p, q, kinematics5(p, q)); }

Energies5 energies5(const Params& p, const Vec5& q, const Vec5& qd) {
  const Kinematics5 k = kinematics5(p, q);
  return {kinetic5(qd, mass_terms5(p, q, k)), potential5(p, q, k)};
}

Eigen::Vector2d barrel_position(const Params& p, const Vec5& q) {
  const auto [c, sn] = cos_sin(q[0]);
  const auto g = barrel_geometry(p, q[4]);
  return {q[1] + g.U * c + g.W * sn, q[2] - g.U * sn + g.W * c};
}

Momentum5 momentum5(const Params& p, const Vec5& q, const Vec5& qd) {
  const Mat5 A = mass_matrix5(p, q);
  Momentum5 m;
  m.p = {A.row(1).dot(qd), A.row(2).dot(qd)};
  const auto [c, sn] = cos_sin(q[0]);
  const double bs = p.b + q[3], dphi = qd[0];
  // Slide: r_s' = r_r' + (s' + a phi') i2 - (b + s) phi' j2.
  const Eigen::Vector2d i2{c, -sn}, j2{sn, c};
  const Eigen::Vector2d rr{q[1], q[2]}, vr{qd[1], qd[2]};
  const Eigen::Vector2d rs = rr + bs * i2 + p.a * j2;
  const Eigen::Vector2d vs = vr + (qd[3] + p.a * dphi) * i2 - bs * dphi * j2;
  const auto g = barrel_geometry(p, q[4]);
  const Eigen::Vector2d rb = rr + g.U * i2 + g.W * j2;
  const Eigen::Vector2d vb = vr + (g.U1 * qd[4] + g.W * dphi) * i2 + (g.W1 * qd[4] - g.U * dphi) * j2;
  auto cross = [](const Eigen::Vector2d& r, const Eigen::Vector2d& v) { return r[0] * v[1] - r[1] * v[0]; };
  m.L_O = p.m_r * cross(rr, vr) + p.m_s * cross(rs, vs) + p.barrel.m_b * cross(rb, vb) - (p.J_r + p.J_s) * dphi -
          p.barrel.J_b * (dphi + g.cam.th1 * qd[4]);
  return m;
}

Power5 power5(const Params& p, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl) {
  Power5 w;
  // Without a load (most of the cycle) no directions: +0 adds nothing to the ledger's sums.
  if (f.P_s != 0.0 || f.Q != 0.0) {
    const Kinematics5 k = kinematics5(p, q);
    w.base.breech = f.P_s * breech_dir5(p, k).dot(qd);
    w.base.bore = f.Q * bore_dir5(p, q, k).dot(qd);
  }
  w.base.hand_x = p.b_hx * qd[1] * qd[1];
  w.base.hand_y = p.b_hy * qd[2] * qd[2];
  w.base.hand_phi = p.b_hphi * qd[0] * qd[0];
  if (fl.slide.backstop) w.base.backstop = p.b_c1 * qd[3] * qd[3];
  if (fl.slide.front) w.base.front = p.b_c2 * qd[3] * qd[3];
  if (fl.ramp) w.cam = p.barrel.b_cam * qd[4] * qd[4];
  if (fl.stop) w.stop = p.barrel.b_bs * qd[4] * qd[4];
  return w;
}

}  // namespace recoil::model
