#include "results/ballistics.h"

#include <cstdio>
#include <vector>

#include "common/text.h"
#include "common/units.h"

namespace recoil::results {
namespace {

const char* peak_name(sim::PeakAt a) {
  switch (a) {
    case sim::PeakAt::Root:
      return "dp/dt = 0";
    case sim::PeakAt::Burnout:
      return "burnout";
    case sim::PeakAt::Start:
      return "shot start";
    case sim::PeakAt::Exit:
      return "exit";
  }
  return "";
}

struct Figure {
  const char* name;
  const char* meaning;
  units::Dim dim;
  double value;
};

std::vector<Figure> figures(const sim::BallisticsResult& r) {
  using units::Dim;
  return {
      {"v_e", "muzzle velocity", Dim::Velocity, r.v_e},
      {"t_e", "bullet exit after shot start", Dim::Time, r.t_e},
      {"p_max", "peak mean pressure", Dim::Pressure, r.peak.p},
      {"p_b_max", "peak breech pressure", Dim::Pressure, r.peak.p_b},
      {"p_s_max", "peak base pressure", Dim::Pressure, r.peak.p_s},
      {"t_m", "time of the peak", Dim::Time, r.t_m},
      {"l_m", "bullet travel at the peak", Dim::Length, r.l_m},
      {"psi_e", "burnt fraction at exit", Dim::None, r.psi_e},
      {"p_e", "mean pressure at exit", Dim::Pressure, r.at_exit.p},
      {"p_b_e", "breech pressure at exit", Dim::Pressure, r.at_exit.p_b},
      {"psi_0", "burnt fraction at shot start", Dim::None, r.start.psi_0},
      {"impulse", "impulse of P_s - Q in the bore", Dim::Impulse, r.impulse},
      {"b", "after-effect time constant", Dim::Time, r.after.b},
      {"impulse_after", "after-effect impulse", Dim::Impulse, r.after.impulse},
  };
}

}  // namespace

nlohmann::ordered_json ballistics_json(const model::Ballistics& in, const sim::BallisticsResult& r,
                                       nlohmann::ordered_json meta) {
  nlohmann::ordered_json j;
  j["meta"] = std::move(meta);
  auto& f = j["figures"];
  for (const auto& x : figures(r)) f[x.name] = x.value;
  f["peak_at"] = peak_name(r.peak_at);
  if (r.burnout)
    j["burnout"] = {{"t", r.burnout->t}, {"l", r.burnout->l}, {"v", r.burnout->v}, {"p", r.burnout->p}};
  else
    j["burnout"] = nullptr;
  j["shot_start"] = {{"psi_0", r.start.psi_0}, {"Z_0", r.start.Z_0}, {"p_0", in.p_0}};
  j["after_effect"] = {{"beta", r.after.beta}, {"b", r.after.b}, {"impulse", r.after.impulse}};
  // The checks of docs/model.md: both ratios are 1 to the integration's accuracy.
  j["checks"] = {{"momentum", r.impulse / ((in.m + 0.5 * in.omega) * r.v_e)},
                 {"energy", (r.energy_released - r.energy_gas) / r.work}};
  j["energy"] = {{"released", r.energy_released}, {"gas", r.energy_gas}, {"work", r.work}};
  j["solver"] = {{"steps", r.steps}, {"samples", r.samples.size()}};
  return j;
}

std::string ballistics_csv(const sim::BallisticsResult& r) {
  std::string out = "t,p,p_b,p_s,v,l,psi\n";
  char buf[256];
  for (const auto& s : r.samples) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", s.t, s.p, s.p_b, s.p_s, s.v, s.l,
                  s.psi);
    out += buf;
  }
  return out;
}

std::string ballistics_table(const model::Ballistics& in, const sim::BallisticsResult& r) {
  std::string out;
  char buf[256];
  for (const auto& x : figures(r)) {
    const auto& d = units::display(x.dim);
    std::snprintf(buf, sizeof buf, "%-14s %12.6g %-6s %s\n", x.name, units::to_display(x.value, x.dim),
                  std::string(d.symbol).c_str(), x.meaning);
    out += buf;
  }
  std::snprintf(buf, sizeof buf, "%-14s %12s %-6s %s\n", "peak_at", peak_name(r.peak_at), "", "where the peak lies");
  out += buf;
  if (r.burnout) {
    std::snprintf(buf, sizeof buf, "%-14s %12.6g %-6s %s\n", "t_burnout",
                  units::to_display(r.burnout->t, units::Dim::Time), "ms", "burnout after shot start");
    out += buf;
    std::snprintf(buf, sizeof buf, "%-14s %12.6g %-6s %s\n", "l_burnout",
                  units::to_display(r.burnout->l, units::Dim::Length), "mm", "bullet travel at burnout");
  } else {
    std::snprintf(buf, sizeof buf, "%-14s %12s %-6s %s\n", "burnout", "none", "",
                  ("the charge is not burnt out at exit (" + text::shortest(in.l_g * 1e3) + " mm of travel)").c_str());
  }
  out += buf;
  return out;
}

}  // namespace recoil::results
