// The model parameters of reports/g17-class.toml (docs/parameters.md, "The locked breech") that
// differ from the defaults, for the locked-breech tests and benchmarks: written once here.
#pragma once
#include "model/params.h"

namespace test_g17 {

inline recoil::model::Params g17_class() {
  recoil::model::Params p;
  p.action = recoil::model::Action::ShortRecoil;
  p.m_r = 0.499;
  p.m_s = 0.300;
  p.J_r = 9.4e-4;
  p.J_s = 8.85e-4;
  p.a = 0.057;
  p.b = -0.048;
  p.c = 0.004;
  p.k = 1100;
  p.s_max = 0.033;
  p.b_c1 = 2000;
  p.P_max = 14980;
  p.t_m = 8.37e-5;
  p.t_e = 4.31e-4;
  p.kappa_Q = 0.10;
  return p;
}

}  // namespace test_g17
