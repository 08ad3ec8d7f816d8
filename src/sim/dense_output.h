// The Dormand-Prince 5(4) dense output as a polynomial in th = (t - t0) / h, shared by the
// blowback and the locked-breech integrators.
#pragma once

namespace recoil::sim {

// Odeint's dopri5 dense output (runge_kutta_dopri5::calc_state, Hairer-Norsett-Wanner I,
// p. 191): x(th) = x0 + h sum_i b_i(th) k_i over the stages k1, k3, k4, k5, k6, k7, with the
// b_i(th) expanded in powers th^1 .. th^5 (exact rationals; sympy from the formulas there).
// Evaluating it per step and then by Horner's rule is the same polynomial as calc_state to
// rounding, at a fifth of its cost per output sample.
inline constexpr double kDense[6][5] = {
    {1.0, -4034104133.0 / 1410260304.0, 105330401.0 / 33982176.0, -13107642775.0 / 11282082432.0,
     6542295.0 / 470086768.0},  // k1
    {0.0, 132343189600.0 / 32700410799.0, -833316000.0 / 131326951.0, 91412856700.0 / 32700410799.0,
     -523383600.0 / 10900136933.0},  // k3
    {0.0, -115792950.0 / 29380423.0, 185270875.0 / 16991088.0, -12653452475.0 / 1880347072.0,
     98134425.0 / 235043384.0},  // k4
    {0.0, 70805911779.0 / 24914598704.0, -4531260609.0 / 600351776.0, 988140236175.0 / 199316789632.0,
     -14307999165.0 / 24914598704.0},  // k5
    {0.0, -331320693.0 / 205662961.0, 31361737.0 / 7433601.0, -2426908385.0 / 822651844.0,
     97305120.0 / 205662961.0},                                                                                // k6
    {0.0, 44764047.0 / 29380423.0, -1532549.0 / 353981.0, 90730570.0 / 29380423.0, -8293050.0 / 29380423.0}};  // k7

}  // namespace recoil::sim
