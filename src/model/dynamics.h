// Equations of motion of the 4-DOF planar pistol model (docs/model.md; paper sec. 4-5).
//
//   q = [phi, x_r, y_r, s]: receiver rotation (rad, > 0 muzzle up), receiver mass-centre
//   position (m, x rearward, y up), slide travel relative to the receiver along i2 (m, > 0 rearward).
//
//   Free slide:   A(q) q'' = b(q, q', t)                                   (paper eq. 5.3)
//   Locked slide: A[0:3,0:3] q''[0:3] = b[0:3] at s = s' = 0                (3 DOF)
//
//   A11 = J_r + J_s + m_s((b+s)^2 + a^2)     A12 = m_s(a cos phi - (b+s) sin phi)
//   A13 = -m_s((b+s) cos phi + a sin phi)   A14 = m_s a
//   A22 = A33 = m_r + m_s   A23 = 0   A24 = m_s cos phi   A34 = -m_s sin phi   A44 = m_s
//
//   b1 = -2 m_s (b+s) phi' s' + m_s g[(b+s) cos phi + a sin phi] + (a-c)(P_s - Q) - k_hphi phi - b_hphi phi'
//   b2 =  2 m_s phi' s' sin phi + m_s[(b+s) cos phi + a sin phi] phi'^2 + (P_s - Q) cos phi - k_hx x_r - b_hx x_r'
//   b3 =  2 m_s phi' s' cos phi + m_s[a cos phi - (b+s) sin phi] phi'^2 - (m_r + m_s) g
//         - (P_s - Q) sin phi - k_hy y_r - b_hy y_r'
//   b4 =  F_contact(s, s') + m_s (b+s) phi'^2 + m_s g sin phi - (F_0 + k s) + P_s
//
// The paper prints b3 with "2 m_s phi' s' sin phi"; its own eq. 4.4 (third line) gives cos phi,
// and so does a re-derivation from T (tests/model checks b against finite differences of the
// Lagrangian). docs/model.md stands where it differs from the paper: cos phi here, and the spring
// preload F_0 (F_0 = 0 is the paper's model).
#pragma once
#include <Eigen/Dense>

#include "model/params.h"

namespace recoil::model {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

/// Which contact regions of the slide are active (set by the integrator at the switching
/// surfaces s = s_max - e_1 and s = e_2, never guessed inside a step).
struct Regions {
  bool backstop = false;  ///< s >= s_max - e_1: backstop Kelvin-Voigt element engaged
  bool front = true;      ///< s <  e_2: front damper zone
};

/// Breech force on the slide and bore resistance on the receiver at one instant (N).
struct BreechLoad {
  double P_s = 0.0;  ///< breech force, rearward on the slide (N)
  double Q = 0.0;    ///< bore resistance, forward on the receiver (N)
};

/// cos and sin of a receiver angle: a Taylor polynomial for |phi| <= 0.5 rad (the pistol's
/// range; within 2 ulp of std::cos/std::sin), the library functions outside it. Every model
/// function takes its cos phi and sin phi from here (the RHS needs one pair per call).
struct CosSin {
  double c, s;
};
CosSin cos_sin(double phi);

/// Mass matrix A(q) (kg, kg m, kg m^2). Depends on phi and s only.
Mat4 mass_matrix(const Params& p, const Vec4& q);

/// Contact force on the slide (N): backstop Kelvin-Voigt element and front-zone damper.
double contact_force(const Params& p, double s, double ds, const Regions& r);

/// Right-hand side b(q, q', t) of the free-slide equations, given the breech load and an
/// extra generalized force (effects; zero for the nominal model).
Vec4 force_vector(const Params& p, const Vec4& q, const Vec4& qd, const BreechLoad& f, const Regions& r,
                  const Vec4& extra = Vec4::Zero());

/// Generalized accelerations with the slide free (4 DOF).
Vec4 accel_free(const Params& p, const Vec4& q, const Vec4& qd, const BreechLoad& f, const Regions& r,
                const Vec4& extra = Vec4::Zero());

/// Generalized accelerations with the slide locked in battery (3 DOF; s = s' = 0).
Vec3 accel_locked(const Params& p, const Vec4& q, const Vec4& qd, const BreechLoad& f,
                  const Vec4& extra = Vec4::Zero());

/// Perfectly plastic lock-up at s = 0: the receiver velocities after the impact, conserving
/// the generalized momenta of phi, x_r, y_r: v3+ = A33^-1 (A[0:3, 0:4] q'-), A at s = 0.
Vec3 lock_velocities(const Params& p, const Vec4& q, const Vec4& qd);

/// Generalized momenta p = A(q) q' = dT/dq', in the order of q: p_phi (angular momentum about the
/// receiver's reference point), p_x and p_y (the total linear momentum of both bodies), p_s (the
/// slide's momentum along its axis).
Vec4 generalized_momenta(const Params& p, const Vec4& q, const Vec4& qd);

/// Static equilibrium in battery with all velocities zero (docs/model.md, "Initial state"):
/// x_r0 = 0, y_r0 = -(m_r + m_s) g / k_hy, k_hphi phi0 = m_s g (b cos phi0 + a sin phi0).
/// With k_hy = 0 or k_hphi = 0 the corresponding coordinate starts at 0 (free flight, g = 0).
Vec4 equilibrium(const Params& p);

/// Slide mass-centre position in the inertial frame (m).
Eigen::Vector2d slide_position(const Params& p, const Vec4& q);

/// Loads on the hand (docs/model.md): F_h = k_hx x_r + b_hx x_r' (N), F_v = k_hy y_r + b_hy y_r'
/// (N, includes the static weight), M_h = k_hphi phi + b_hphi phi' (N m).
struct HandLoads {
  double F_h, F_v, M_h;
};
HandLoads hand_loads(const Params& p, const Vec4& q, const Vec4& qd);

/// Mechanical energy (J): kinetic 1/2 q'^T A q', and potential: gravity, recoil spring with
/// preload (F_0 s + 1/2 k s^2), hand springs, backstop element 1/2 k_c1 delta^2.
double kinetic_energy(const Params& p, const Vec4& q, const Vec4& qd);
double potential_energy(const Params& p, const Vec4& q);

/// Power flows (W) at one instant, for the energy ledger. Each is >= 0 for dissipation.
struct Power {
  double breech = 0;                            ///< work rate of P_s (W)
  double bore = 0;                              ///< work rate of Q (W, usually < 0)
  double extra = 0;                             ///< work rate of the extra (effect) forces (W)
  double hand_x = 0, hand_y = 0, hand_phi = 0;  ///< dissipated in the hand dampers (W)
  double backstop = 0;                          ///< dissipated in the backstop damper (W)
  double front = 0;                             ///< dissipated in the front-zone damper (W)
};
Power power(const Params& p, const Vec4& q, const Vec4& qd, const BreechLoad& f, const Regions& r, bool slide_free,
            const Vec4& extra = Vec4::Zero());

}  // namespace recoil::model
