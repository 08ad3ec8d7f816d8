// Parameters of the 4-DOF recoil model (docs/model.md; values and provenance: docs/parameters.md).
// Plain data, SI units throughout; the configuration layer fills and validates it.
#pragma once
#include <string>
#include <vector>

namespace recoil::model {

/// Tabulated breech force: tau (s since the shot), P_s (N), Q (N); linear interpolation,
/// zero outside the table.
struct BreechTable {
  std::vector<double> tau;  ///< strictly increasing (s)
  std::vector<double> P_s;  ///< breech force on the slide (N)
  std::vector<double> Q;    ///< bore resistance on the receiver, forward (N)
};

enum class BreechModel { Pulse, Table, Ballistics };

/// The pistol's action (docs/model.md): blowback (the paper's 4-DOF model; the barrel is part of the
/// receiver) or short recoil with a tilting barrel (5 coordinates, "The locked breech").
enum class Action { Blowback, ShortRecoil };

/// The barrel and its cam under Action::ShortRecoil (docs/model.md, "The locked breech"; values and
/// provenance: docs/parameters.md). Defaults: a Glock-17-class 9x19 pistol.
struct Barrel {
  double m_b = 0.100;     ///< barrel mass (kg)
  double J_b = 1.1e-4;    ///< barrel moment of inertia about its mass centre (kg m^2)
  double d_b = -0.037;    ///< barrel mass centre behind the receiver mass centre along the bore, in battery (m)
  double l_p = 0.066;     ///< tilt centre ahead of the barrel mass centre, on its axis (m)
  double th_max = 0.018;  ///< tilt of the barrel past the cam ramp (rad); > 0 drops the breech end
  double d_free = 0.003;  ///< locked travel: the cam ramp starts here (m)
  double d_stop = 0.005;  ///< barrel stop: the cam ramp ends here (m)
  double b_cam = 100.0;   ///< viscous cam friction over the ramp (N s/m)
  double k_bs = 5.0e7;    ///< barrel stop stiffness (N/m)
  double b_bs = 1600.0;   ///< barrel stop damping (N s/m)
};

/// Grain shapes of the interior ballistics' form function (docs/model.md, "Interior ballistics").
enum class GrainShape { Flake, Tube, Sphere, Cylinder };

/// The cartridge, the propellant and the barrel of the interior ballistics (docs/model.md;
/// values and provenance: docs/parameters.md). Defaults: 9x18 mm Makarov in the P-64.
struct Ballistics {
  double A_b = 6.64761e-5;  ///< bore cross-section, rifling included (m^2): pi/4 (9.20 mm)^2
  double A_h = 6.64761e-5;  ///< breech area the gas pushes on the slide (m^2)
  double V_0 = 0.55e-6;     ///< initial combustion volume (m^3)
  double l_g = 0.0707;      ///< bullet travel to the muzzle (m)
  double m = 6.1e-3;        ///< bullet mass (kg)
  double p_0 = 30e6;        ///< shot-start pressure (Pa)
  double kappa_f = 0.08;    ///< bore resistance as a fraction of the base force (-)
  double omega = 0.25e-3;   ///< charge mass (kg)
  double f = 1.0007e6;      ///< propellant impetus (J/kg)
  double alpha = 1.040e-3;  ///< covolume (m^3/kg)
  double rho_p = 1552.0;    ///< propellant density (kg/m^3)
  double gamma = 1.245;     ///< ratio of specific heats of the gas (-)
  double u_1 = 2.3306e-8;   ///< burn-rate coefficient (m s^-1 Pa^-n)
  double n = 0.8053;        ///< burn-rate exponent (-)
  double web = 43.95e-6;    ///< web 2 e_1: flake thickness, ball diameter, tube wall (m)
  GrainShape shape = GrainShape::Flake;
  double R1 = 15.0;        ///< flake: half width / half web (-)
  double R2 = 15.0;        ///< flake, tube, rod: half length / half web (-)
  double eta_h = 0.0;      ///< heat loss: fraction of the chemical energy lost to the barrel (-)
  double c_beta = 1300.0;  ///< after-effect gas velocity (m/s)
};

struct Params {
  // [pistol]
  double m_r = 0.420;   ///< receiver mass (kg)
  double m_s = 0.240;   ///< slide mass (kg)
  double J_r = 7.0e-4;  ///< receiver moment of inertia about its mass centre (kg m^2)
  double J_s = 5.0e-4;  ///< slide moment of inertia about its mass centre (kg m^2)
  double a = 0.035;     ///< slide mass centre above the receiver mass centre (m)
  double b = -0.015;    ///< slide mass centre behind the receiver mass centre, signed (m)
  double c = 0.005;     ///< slide mass centre above the bore axis (m)
  Action action = Action::Blowback;
  Barrel barrel;  ///< used when action == ShortRecoil
  // [spring]
  double k = 1000.0;  ///< recoil spring rate (N/m)
  double F_0 = 40.0;  ///< recoil spring preload in battery (N); 0 is the paper's model
  // [slide]
  double s_max = 0.030;  ///< maximal slide travel (m)
  double e_1 = 0.002;    ///< backstop Kelvin-Voigt element length (m): contact for s > s_max - e_1
  double e_2 = 0.002;    ///< front damper zone length (m): damping for s < e_2
  double k_c1 = 5.0e7;   ///< backstop contact stiffness (N/m)
  double b_c1 = 1500.0;  ///< backstop contact damping (N s/m)
  double b_c2 = 150.0;   ///< front-zone damping (N s/m)
  // [hand]
  double k_hx = 1000.0;  ///< hand stiffness, horizontal (N/m)
  double k_hy = 5000.0;  ///< hand stiffness, vertical (N/m)
  double k_hphi = 20.0;  ///< hand stiffness, angular (N m/rad)
  double b_hx = 200.0;   ///< hand damping, horizontal (N s/m)
  double b_hy = 150.0;   ///< hand damping, vertical (N s/m)
  double b_hphi = 0.5;   ///< hand damping, angular (N m s/rad)
  // [breech]
  BreechModel breech_model = BreechModel::Pulse;
  double P_max = 8600.0;   ///< peak breech force (N)
  double t_m = 1.1e-4;     ///< time of peak breech force after the shot (s)
  double t_e = 3.75e-4;    ///< bullet exit after the shot (s); the pulse ends there
  double kappa_Q = 0.12;   ///< bore resistance Q as a fraction of P_s (-)
  BreechTable table;       ///< used when breech_model == Table
  std::string table_file;  ///< where the table came from (for reports)
  // [ballistics]
  Ballistics ballistics;
  // [series]
  int shots = 1;           ///< number of shots (-)
  double interval = 0.25;  ///< time between shots (s)
  // [solver]
  double rtol = 1e-8;  ///< relative tolerance (-)
  double atol = 1e-8;  ///< absolute tolerance, as a fraction of each coordinate's scale (-)
  // environment
  double g = 9.81;  ///< gravitational acceleration (m/s^2)
};

}  // namespace recoil::model
