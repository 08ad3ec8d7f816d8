// The locked-breech (short-recoil, tilting-barrel) action: the 5-coordinate model of
// docs/model.md, "The locked breech".
//
//   q5 = [phi, x_r, y_r, s, s_b]: the four coordinates of the blowback model and the barrel's
//   travel s_b relative to the receiver along i2 (m, 0 in battery, > 0 rearward). The barrel tilts
//   by theta(s_b) (the cam profile, C2) about its tilt centre K, which runs on the bore line; its
//   mass centre is r_b = r_r + U i2 + W j2, U = d_b - l_p + s_b + l_p cos th, W = h_b - l_p sin th.
//
//   A5(q) q5'' = b5(q, q', t) with the slide free and the barrel behind the breech face (mode U);
//   the other constraint states are linear embeddings q5 = E q_m + q_off with A_m = E^T A5 E and
//   b_m = E^T b5 (battery B, coupled K, unlocked U, barrel parked P).
//
// With m_b = J_b = 0 and d_free = d_stop = th_max = 0 rows and columns 1-4 are the blowback
// model's A and b exactly (model/dynamics.h).
#pragma once
#include <Eigen/Dense>

#include "model/dynamics.h"
#include "model/params.h"

namespace recoil::model {

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;

/// The cam profile at s_b: theta and its first two derivatives in s_b (rad, rad/m, rad/m^2).
struct Cam {
  double th = 0, th1 = 0, th2 = 0;
};
Cam cam(const Barrel& b, double s_b);

/// The barrel's mass centre in the receiver frame and its derivatives in s_b (docs/model.md).
struct BarrelGeometry {
  Cam cam;
  double U = 0, W = 0, U1 = 0, W1 = 0, U2 = 0, W2 = 0;
};
BarrelGeometry barrel_geometry(const Params& p, double s_b);

/// The constraint states of the locked breech (docs/model.md).
enum class Mode { Battery, Coupled, Unlocked, Parked };

/// The Heaviside switches of one segment: the slide's contact regions, the cam ramp's friction
/// (d_free < s_b < d_stop) and the barrel stop element (s_b > d_stop).
struct Flags5 {
  Regions slide{false, true};
  bool ramp = false;
  bool stop = false;
};

/// Mass matrix A5(q5) (symmetric; positive definite for m_b > 0).
Mat5 mass_matrix5(const Params& p, const Vec5& q);

/// Force vector b5(q5, q5', t) of the unlocked equations.
Vec5 force_vector5(const Params& p, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl);

/// The generalized-force rows of the breech force (on the slide, along +i2, on the bore line)
/// and of the bore force (on the barrel, forward along its axis, through K), per unit force.
Vec5 breech_direction(const Params& p, const Vec5& q);
Vec5 bore_direction(const Params& p, const Vec5& q);

/// Force on the barrel's s_b from the cam friction and the barrel stop (N).
double barrel_force(const Params& p, double s_b, double ds_b, const Flags5& fl);

/// The embedding q5 = E q_m + q_off of a mode: E (5 x n, n = 3, 4, 5, 4).
using Embedding = Eigen::Matrix<double, 5, Eigen::Dynamic, 0, 5, 5>;
Embedding embedding(Mode m);
int dof(Mode m);

/// The mode's generalized accelerations, returned as q5'' = E q_m''. The cam is the piece the flags
/// name, carried on past the switching surface that ends the segment (coupled: the locked travel,
/// the stop; coupled or unlocked: the ramp past d_stop, the stop), so that a step across it is
/// smooth; elsewhere, and in the other functions here, the profile at s_b.
/// `extra`: the effects' generalized force on [phi, x_r, y_r, s] (model/effects.h), added to b5.
Vec5 accel5(const Params& p, Mode m, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl,
            const Vec4& extra = Vec4::Zero());

/// The coupling force in mode K (N): the force the barrel exerts on the slide along +s, lambda =
/// A5[3,:] q5'' - b4 with q5'' the coupled accelerations (the cam as accel5 has it); > 0
/// compression at the breech face.
double coupling_force(const Params& p, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl,
                      const Vec4& extra = Vec4::Zero());

/// The separation function g = s'' - s_b'' of the unlocked equations at a coupled state (m/s^2).
double separation_rate(const Params& p, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl,
                       const Vec4& extra = Vec4::Zero());

/// A perfectly plastic impact from mode `from` to mode `to` at q: the velocities after it,
/// v_to = (E_to^T A5 E_to)^-1 E_to^T A5 E_from v_from, returned as q5' = E_to v_to.
Vec5 impact5(const Params& p, Mode to, const Vec5& q, const Vec5& qd);

/// Static equilibrium in battery, at rest (docs/model.md): x_r0 = 0, y_r0 = -M g / k_hy, phi0 from
/// the gravity moment of slide and barrel.
Vec5 equilibrium5(const Params& p);

/// Energies (J): T = 1/2 q'^T A5 q'; V: gravity, spring, hand, backstop and barrel-stop elements.
double kinetic_energy5(const Params& p, const Vec5& q, const Vec5& qd);
double potential_energy5(const Params& p, const Vec5& q);
/// Both, with the trig and the barrel's geometry computed once (the ledger at every step).
struct Energies5 {
  double T = 0, V = 0;
};
Energies5 energies5(const Params& p, const Vec5& q, const Vec5& qd);

/// The barrel's mass centre in the inertial frame (m).
Eigen::Vector2d barrel_position(const Params& p, const Vec5& q);

/// The total linear momentum (kg m/s) and the angular momentum about the inertial origin
/// (kg m^2/s, z = x cross y as in docs/model.md) of receiver, slide and barrel.
struct Momentum5 {
  Eigen::Vector2d p;
  double L_O;
};
Momentum5 momentum5(const Params& p, const Vec5& q, const Vec5& qd);

/// Power flows (W) for the energy ledger: the blowback model's and the barrel's dampers.
struct Power5 {
  Power base;
  double cam = 0, stop = 0;
};
Power5 power5(const Params& p, const Vec5& q, const Vec5& qd, const BreechLoad& f, const Flags5& fl);

}  // namespace recoil::model
