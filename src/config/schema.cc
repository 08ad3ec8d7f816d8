#include "config/schema.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "common/files.h"
#include "common/metric_info.h"
#include "common/text.h"
#include "model/ballistics.h"
#include "model/effect_library.h"

namespace recoil::config {
namespace {

using model::Params;
using units::Dim;

// The part of a Config that a field of type Part lives in (keeps constness of c).
template <class Part, class C>
auto& part(C& c) {
  if constexpr (std::is_same_v<Part, Params>)
    return c.params;
  else if constexpr (std::is_same_v<Part, Study>)
    return c.study;
  else if constexpr (std::is_same_v<Part, ReportSettings>)
    return c.report;
  else if constexpr (std::is_same_v<Part, RunLimits>)
    return c.run_limits;
  else if constexpr (std::is_same_v<Part, MonteCarloSettings>)
    return c.montecarlo;
  else if constexpr (std::is_same_v<Part, model::Ballistics>)
    return c.params.ballistics;
  else
    return c;
}

template <class T>
constexpr Kind kind_of() {
  if constexpr (std::is_same_v<T, std::string>)
    return Kind::Text;
  else if constexpr (std::is_same_v<T, std::vector<double>>)
    return Kind::NumberList;
  else if constexpr (std::is_integral_v<T>)
    return Kind::Integer;
  else
    return Kind::Number;
}

// A key stored in a plain member; its kind follows from the member's type.
template <class Part, class T>
Key row(std::string section, std::string name, Dim dim, Rule rule, std::string meaning, std::string origin,
        T Part::*member) {
  Key k;
  k.section = std::move(section);
  k.symbol = k.name = std::move(name);
  k.kind = kind_of<T>();
  k.dim = dim;
  k.rule = rule;
  k.meaning = std::move(meaning);
  k.default_origin = std::move(origin);
  k.set = [member](Config& c, const Value& v) {
    if constexpr (std::is_arithmetic_v<T>)
      part<Part>(c).*member = static_cast<T>(std::get<double>(v));
    else
      part<Part>(c).*member = std::get<T>(v);
  };
  k.get = [member](const Config& c) -> std::optional<Value> {
    const auto& x = part<Part>(c).*member;
    if constexpr (std::is_arithmetic_v<T>)
      return Value{static_cast<double>(x)};
    else
      return Value{x};
  };
  return k;
}

template <class Part>
Key text(std::string section, std::string name, std::string meaning, std::string origin, std::string Part::*member) {
  return row(std::move(section), std::move(name), Dim::None, finite(), std::move(meaning), std::move(origin), member);
}

// [limits]: one optional key per limitable metric of the metric table, in its order.
size_t metric_rank(std::string_view name) {
  const auto& table = metric_table();
  for (size_t i = 0; i < table.size(); ++i)
    if (name == table[i].name) return i;
  return table.size();
}

Key limit(const MetricInfo& m) {
  Key k;
  k.section = "limits";
  k.symbol = k.name = m.name;
  k.dim = m.dim;
  k.rule = positive();
  k.meaning = "upper design limit: " + std::string(m.meaning);
  k.default_origin = "none (no limit unless given)";
  std::string metric(m.name);
  // Replace an earlier value, else insert keeping metric order.
  k.set = [metric](Config& c, const Value& v) {
    const double value = std::get<double>(v);
    auto it = std::find_if(c.limits.begin(), c.limits.end(),
                           [&](const Limit& l) { return metric_rank(l.metric) >= metric_rank(metric); });
    if (it != c.limits.end() && it->metric == metric)
      it->value = value;
    else
      c.limits.insert(it, Limit{metric, value});
  };
  k.get = [metric](const Config& c) -> std::optional<Value> {
    for (const auto& l : c.limits)
      if (l.metric == metric) return Value{l.value};
    return std::nullopt;
  };
  return k;
}

Key breech_model() {
  Key k;
  k.section = "breech";
  k.symbol = k.name = "model";
  k.kind = Kind::Choice;
  k.choices = {"pulse", "table", "ballistics"};  // in the order of model::BreechModel
  k.meaning =
      "breech force model: \"pulse\" (P_max, t_m, t_e, kappa_Q), \"table\" (file) or \"ballistics\" (the "
      "interior ballistics of [ballistics], integrated with the slide)";
  k.default_origin = "the paper's pulse (docs/model.md)";
  k.set = [choices = k.choices](Config& c, const Value& v) {
    const auto it = std::find(choices.begin(), choices.end(), std::get<std::string>(v));
    c.params.breech_model = static_cast<model::BreechModel>(it - choices.begin());
  };
  k.get = [choices = k.choices](const Config& c) -> std::optional<Value> {
    return Value{choices[static_cast<size_t>(c.params.breech_model)]};
  };
  return k;
}

Key breech_file() {
  Key k;
  k.section = "breech";
  k.symbol = k.name = "file";
  k.kind = Kind::Path;
  k.meaning = "CSV with columns tau,P_s,Q (s, N, N), relative to the configuration file; \"\" = none";
  k.default_origin = "none";
  k.set = [](Config& c, const Value& v) { c.params.table_file = std::get<std::string>(v); };
  k.get = [](const Config& c) -> std::optional<Value> { return Value{c.params.table_file}; };
  return k;
}

// [ballistics]: the cartridge, the propellant and the barrel (model/ballistics.h). The keys are
// in force only with breech.model = "ballistics": get() is nullopt under the other breech
// models, so that writers, reports and sensitivities of a pulse or table configuration skip them
// (`recoil ballistics` reads the section whatever the breech model).
bool ballistics_in_force(const Config& c) { return c.params.breech_model == model::BreechModel::Ballistics; }

template <class T>
Key ballistics_row(std::string name, Dim dim, Rule rule, std::string meaning, std::string origin,
                   T model::Ballistics::*member) {
  Key k = row("ballistics", std::move(name), dim, rule, std::move(meaning), std::move(origin), member);
  k.role = Role::Physical;
  k.group = Group::Breech;
  k.get = [member](const Config& c) -> std::optional<Value> {
    if (!ballistics_in_force(c)) return std::nullopt;
    return Value{static_cast<double>(c.params.ballistics.*member)};
  };
  return k;
}

constexpr std::array<std::pair<const char*, model::GrainShape>, 4> kGrainShapes{{
    {"flake", model::GrainShape::Flake},
    {"tube", model::GrainShape::Tube},
    {"sphere", model::GrainShape::Sphere},
    {"cylinder", model::GrainShape::Cylinder},
}};

Key grain_shape() {
  Key k;
  k.section = "ballistics";
  k.symbol = k.name = "shape";
  k.kind = Kind::Choice;
  for (const auto& [name, shape] : kGrainShapes) k.choices.push_back(name);
  k.meaning =
      "grain shape of the form function: \"flake\" (plate 2e_1 x 2b x 2c), \"tube\" (single perforation, "
      "length 2c), \"sphere\" (ball, diameter 2e_1), \"cylinder\" (solid rod, length 2c)";
  k.default_origin = "estimate: a pistol flake";
  k.role = Role::Physical;
  k.group = Group::Breech;
  k.set = [](Config& c, const Value& v) {
    for (const auto& [name, shape] : kGrainShapes)
      if (std::get<std::string>(v) == name) c.params.ballistics.shape = shape;
  };
  k.get = [](const Config& c) -> std::optional<Value> {
    if (!ballistics_in_force(c)) return std::nullopt;
    for (const auto& [name, shape] : kGrainShapes)
      if (c.params.ballistics.shape == shape) return Value{std::string(name)};
    return std::nullopt;
  };
  return k;
}

std::vector<Key> ballistics_keys() {
  using B = model::Ballistics;
  const char* kPropellant =
      "IMR 4227 (single base, like the P-125 powder of 9x18 ammunition): the PIBS propellant "
      "table (from ADA 086093)";
  const char* kCalibre = "π/4 (9.20 mm)²: between the 9.0 mm lands and the 9.22-9.27 mm bullet";
  return {
      ballistics_row("A_b", Dim::Area, positive(), "bore cross-section, rifling included", kCalibre, &B::A_b),
      ballistics_row("A_h", Dim::Area, positive(), "breech area: the case head the gas pushes on the slide",
                     "= A_b: the case mouth's bore equals the bullet", &B::A_h),
      ballistics_row("V_0", Dim::Volume, positive(), "initial combustion volume: case capacity minus the seated bullet",
                     "estimate: ≈ 0.83 cm³ case capacity (9x19's 0.862 cm³ scaled by length) - 0.28 cm³ of bullet "
                     "seated 4.2 mm",
                     &B::V_0),
      ballistics_row("l_g", Dim::Length, positive(),
                     "bullet travel to the muzzle (barrel length - breech face to bullet base)",
                     "P-64 barrel 84.6 mm - (case 18.1 mm - seating 4.2 mm)", &B::l_g),
      ballistics_row("m", Dim::Mass, positive(), "bullet mass", "57-N-181S ball, 6.1 g (commonly quoted)", &B::m),
      ballistics_row("omega", Dim::Mass, positive(), "charge mass", "0.25 g (commonly quoted Soviet figure)",
                     &B::omega),
      ballistics_row("p_0", Dim::Pressure, positive(),
                     "shot-start pressure: mean gas pressure at which the bullet moves",
                     "estimate (pistol loads 25-70 MPa)", &B::p_0),
      ballistics_row("kappa_f", Dim::None, half_open(0.0, 1.0),
                     "bore resistance (engraving, friction, rotation) as a fraction of the base force",
                     "estimate: Q / P_s ≈ 0.079, beside the pulse's kappa_Q = 0.12", &B::kappa_f),
      ballistics_row("f", Dim::SpecificEnergy, positive(), "propellant impetus (force) f = R T_v", kPropellant, &B::f),
      ballistics_row("alpha", Dim::SpecificVolume, non_negative(), "covolume of the gas (Noble-Abel)", kPropellant,
                     &B::alpha),
      ballistics_row("rho_p", Dim::Density, positive(), "propellant density", kPropellant, &B::rho_p),
      ballistics_row("gamma", Dim::None, Rule{.lo = 1.0, .hi = 2.0, .lo_open = true},
                     "ratio of specific heats of the gas (theta = gamma - 1)", kPropellant, &B::gamma),
      ballistics_row("u_1", Dim::None, positive(),
                     "burn-rate coefficient of r = u_1 p^n (m s^-1 Pa^-n, SI numbers only)", kPropellant, &B::u_1),
      ballistics_row("n", Dim::None, closed(0.0, 1.5), "burn-rate exponent of r = u_1 p^n", kPropellant, &B::n),
      ballistics_row("web", Dim::Length, positive(), "web 2 e_1: flake thickness, ball diameter, tube wall",
                     "tuned: 315.0 m/s from the Makarov PM's 93.5 mm barrel (docs/parameters.md)", &B::web),
      grain_shape(),
      ballistics_row("R1", Dim::None, Rule{.lo = 1.0}, "flake: half width over half web (b / e_1)",
                     "estimate: a flake 15 times wider than thick", &B::R1),
      ballistics_row("R2", Dim::None, Rule{.lo = 1.0}, "flake, tube, cylinder: half length over half web (c / e_1)",
                     "estimate: a flake 15 times wider than thick", &B::R2),
      ballistics_row("eta_h", Dim::None, half_open(0.0, 1.0),
                     "heat loss: fraction of the chemical energy lost to the barrel", "0: the tuned web absorbs it",
                     &B::eta_h),
      ballistics_row("c_beta", Dim::Velocity, positive(), "after-effect gas velocity (Bravin's blowdown after exit)",
                     "the Soviet rule beta ≈ 1300 m/s / v_0 (the 4000-4700 ft/s gas-velocity rule)", &B::c_beta),
  };
}

// pistol.action: blowback (the paper's model) or short recoil (docs/model.md, "The locked breech").
Key pistol_action() {
  Key k;
  k.section = "pistol";
  k.symbol = k.name = "action";
  k.kind = Kind::Choice;
  k.choices = {"blowback", "short_recoil"};  // in the order of model::Action
  k.meaning =
      "the action: \"blowback\" (the slide alone recoils; the barrel is part of the receiver) or \"short_recoil\" "
      "(locked breech, tilting barrel: [barrel])";
  k.default_origin = "the P-64 is a blowback pistol (paper)";
  k.role = Role::Physical;
  k.group = Group::Body;
  k.set = [choices = k.choices](Config& c, const Value& v) {
    const auto it = std::find(choices.begin(), choices.end(), std::get<std::string>(v));
    c.params.action = static_cast<model::Action>(it - choices.begin());
  };
  k.get = [choices = k.choices](const Config& c) -> std::optional<Value> {
    return Value{choices[static_cast<size_t>(c.params.action)]};
  };
  return k;
}

// [barrel]: the barrel and its cam (model/locked.h). In force only with pistol.action =
// "short_recoil": get() is nullopt under blowback, so writers, reports and sensitivities of a
// blowback configuration skip them.
bool barrel_in_force(const Config& c) { return c.params.action == model::Action::ShortRecoil; }

Key barrel_row(std::string name, Dim dim, Rule rule, Group group, std::string meaning, std::string origin,
               double model::Barrel::*member) {
  Key k;
  k.section = "barrel";
  k.symbol = k.name = std::move(name);
  k.kind = Kind::Number;
  k.dim = dim;
  k.rule = rule;
  k.meaning = std::move(meaning);
  k.default_origin = std::move(origin);
  k.role = Role::Physical;
  k.group = group;
  k.set = [member](Config& c, const Value& v) { c.params.barrel.*member = std::get<double>(v); };
  k.get = [member](const Config& c) -> std::optional<Value> {
    if (!barrel_in_force(c)) return std::nullopt;
    return Value{c.params.barrel.*member};
  };
  return k;
}

std::vector<Key> barrel_keys() {
  using B = model::Barrel;
  const char* kG17 = "Glock-17 class (docs/parameters.md, \"The locked breech\")";
  return {
      barrel_row("m_b", Dim::Mass, non_negative(), Group::Body, "barrel mass",
                 std::string("estimate: 114 mm tube 13.5/9.0 mm plus chamber block and lugs, steel; ") + kG17, &B::m_b),
      barrel_row("J_b", Dim::Inertia, non_negative(), Group::Body, "barrel moment of inertia about its mass centre",
                 std::string("estimate, rod 114 mm: m L² / 12; ") + kG17, &B::J_b),
      barrel_row("d_b", Dim::Length, finite(), Group::Body,
                 "barrel mass centre behind the receiver mass centre along the bore, in battery (signed)",
                 std::string("estimate: 44 mm ahead of the breech face (heavy chamber end); ") + kG17, &B::d_b),
      barrel_row("l_p", Dim::Length, non_negative(), Group::Body,
                 "tilt centre ahead of the barrel mass centre, on its axis (where the slide holds the muzzle)",
                 std::string("estimate: 4 mm behind the muzzle; ") + kG17, &B::l_p),
      barrel_row("th_max", Dim::Angle, closed(0.0, 0.5), Group::Slide,
                 "barrel tilt past the cam ramp (> 0 drops the breech end)",
                 std::string("estimate: breech-end drop 2 mm over 110 mm; ") + kG17, &B::th_max),
      barrel_row("d_free", Dim::Length, non_negative(), Group::Slide,
                 "locked travel of barrel and slide: the cam ramp starts here",
                 std::string("published: the barrel recoils locked about 3 mm; ") + kG17, &B::d_free),
      barrel_row("d_stop", Dim::Length, non_negative(), Group::Slide, "barrel stop: the cam ramp ends here",
                 std::string("estimate: a 2 mm cam ramp; ") + kG17, &B::d_stop),
      barrel_row("b_cam", Dim::Damping, non_negative(), Group::Slide, "viscous cam friction over the ramp",
                 std::string("estimate: takes about 2 m/s off the barrel over the ramp; ") + kG17, &B::b_cam),
      barrel_row("k_bs", Dim::Stiffness, non_negative(), Group::Slide, "barrel stop stiffness",
                 std::string("estimate, the backstop's stiffness class; ") + kG17, &B::k_bs),
      barrel_row("b_bs", Dim::Damping, non_negative(), Group::Slide, "barrel stop damping",
                 std::string("estimate: restitution about 0.26; ") + kG17, &B::b_bs),
  };
}

// A key of the pistol or the shooter: its role and group (a key left as built is a setting).
Key as(Role role, Group group, Key k) {
  k.role = role;
  k.group = group;
  return k;
}

// A candidate of the diagnosis' screen, screened in `rank` order.
Key as(Role role, Group group, int rank, Key k) {
  k.rank = rank;
  return as(role, group, std::move(k));
}

// [effects.<name>]: one row per parameter of a library effect (model/effect_library.h).
// Giving any parameter switches the effect on; get() is nullopt while it is off, so
// writers and reports skip it, and a value reads back as it was given or defaulted.
Key effect_param(const model::EffectSpec& e, const model::EffectParamSpec& p) {
  Key k;
  k.role = Role::Physical;
  k.group = Group::Effect;
  k.section = "effects." + e.name;
  k.symbol = k.name = p.name;
  k.dim = p.dim;
  k.rule = closed(p.lower, p.upper);
  k.meaning = p.meaning;
  k.default_origin = "effect library default " + text::shortest(p.default_value) +
                     (p.dim == Dim::None ? "" : " " + std::string(units::si_symbol(p.dim))) +
                     " (the effect is off unless one of its parameters is given)";
  const std::string effect = e.name, param = p.name;
  const double fallback = p.default_value;
  k.set = [effect, param](Config& c, const Value& v) {
    auto it =
        std::find_if(c.effects.begin(), c.effects.end(), [&](const EffectSetting& s) { return s.name == effect; });
    if (it == c.effects.end()) it = c.effects.insert(c.effects.end(), EffectSetting{effect, {}});
    it->params[param] = std::get<double>(v);
  };
  k.get = [effect, param, fallback](const Config& c) -> std::optional<Value> {
    for (const auto& s : c.effects)
      if (s.name == effect) {
        const auto it = s.params.find(param);
        return Value{it == s.params.end() ? fallback : it->second};
      }
    return std::nullopt;
  };
  return k;
}

// [limits.run]: a run limit; get() is nullopt while it keeps its default, so that written
// configurations carry only the limits a user raised.
template <class T>
Key run_limit(std::string name, Dim dim, Rule rule, std::string meaning, std::string origin, T RunLimits::*member) {
  Key k = row("limits.run", std::move(name), dim, rule, std::move(meaning), std::move(origin), member);
  k.get = [member](const Config& c) -> std::optional<Value> {
    if (c.run_limits.*member == RunLimits{}.*member) return std::nullopt;
    return Value{static_cast<double>(c.run_limits.*member)};
  };
  return k;
}

// [table]
std::vector<Key> make_schema() {
  const char* kEstimate = "estimate";
  std::vector<Key> keys{
      text<Config>("", "name", "short identifier; names the output directory", "p64", &Config::name),
      text<Config>("", "title", "one-line title of the configuration", "p64", &Config::title),

      as(Role::Candidate, Group::Body, 2,
         row("pistol", "m_r", Dim::Mass, positive(), "receiver mass",
             "receiver + barrel + magazine with 3 cartridges (paper, sec. 3); total ≈ 0.636 kg empty "
             "(commonly quoted spec)",
             &Params::m_r)),
      as(Role::Candidate, Group::Body, 1,
         row("pistol", "m_s", Dim::Mass, positive(), "slide mass",
             "estimate, 0.22-0.28 kg (Makarov PM student model 0.292 kg of 0.730 kg, scaled)", &Params::m_s)),
      as(Role::Candidate, Group::Body, 3,
         row("pistol", "J_r", Dim::Inertia, positive(), "receiver moment of inertia about its mass centre",
             "estimate, sum of parts about the receiver mass centre", &Params::J_r)),
      as(Role::Candidate, Group::Body, 4,
         row("pistol", "J_s", Dim::Inertia, positive(), "slide moment of inertia about its mass centre",
             "estimate, slab 155 x 28 mm: m (L² + h²) / 12", &Params::J_s)),
      as(Role::Candidate, Group::Body, 5,
         row("pistol", "a", Dim::Length, finite(), "slide mass centre above the receiver mass centre",
             "bore ≈ 30 mm above the receiver mass centre, slide centre 5 mm above bore", &Params::a)),
      as(Role::Candidate, Group::Body, 6,
         row("pistol", "b", Dim::Length, finite(),
             "slide mass centre behind the receiver mass centre (signed, x is rearward)",
             "slide mass centre 15 mm ahead of the receiver mass centre", &Params::b)),
      as(Role::Candidate, Group::Body, 7,
         row("pistol", "c", Dim::Length, finite(), "slide mass centre above the bore axis", kEstimate, &Params::c)),
      pistol_action(),

      as(Role::Candidate, Group::Spring, 8,
         row("spring", "k", Dim::Stiffness, non_negative(), "recoil spring rate", "estimate (500-3200 N/m)",
             &Params::k)),
      as(Role::Physical, Group::Spring,
         row("spring", "F_0", Dim::Force, non_negative(), "recoil spring preload in battery",
             "estimate (30-60 N); 0 reproduces the paper's model", &Params::F_0)),

      as(Role::Candidate, Group::Slide, 9,
         row("slide", "s_max", Dim::Length, positive(), "maximal slide travel",
             "must exceed the 25 mm cartridge length", &Params::s_max)),
      as(Role::Physical, Group::Slide,
         row("slide", "e_1", Dim::Length, non_negative(),
             "backstop Kelvin-Voigt element length (contact from s = s_max - e_1)", kEstimate, &Params::e_1)),
      as(Role::Physical, Group::Slide,
         row("slide", "e_2", Dim::Length, non_negative(), "front damper zone length (0 <= s < e_2)", kEstimate,
             &Params::e_2)),
      as(Role::Calibrated, Group::Contact,
         row("slide", "k_c1", Dim::Stiffness, positive(), "backstop contact stiffness",
             "estimate (contact time ≈ 0.17 ms)", &Params::k_c1)),
      as(Role::Calibrated, Group::Contact,
         row("slide", "b_c1", Dim::Damping, non_negative(), "backstop contact damping", "estimate (restitution ≈ 0.4)",
             &Params::b_c1)),
      as(Role::Calibrated, Group::Contact,
         row("slide", "b_c2", Dim::Damping, non_negative(), "front-zone damping",
             "estimate, small enough that the slide reaches s = 0", &Params::b_c2)),

      as(Role::Calibrated, Group::Hand,
         row("hand", "k_hx", Dim::Stiffness, non_negative(), "hand stiffness, horizontal",
             "soft and heavily damped, so displacements accumulate over a series (paper, sec. 8)", &Params::k_hx)),
      as(Role::Calibrated, Group::Hand,
         row("hand", "k_hy", Dim::Stiffness, positive(), "hand stiffness, vertical", kEstimate, &Params::k_hy)),
      as(Role::Calibrated, Group::Hand,
         row("hand", "k_hphi", Dim::RotStiffness, non_negative(), "hand stiffness, angular",
             "climb damped out well within 0.25 s (paper, sec. 8)", &Params::k_hphi)),
      as(Role::Calibrated, Group::Hand,
         row("hand", "b_hx", Dim::Damping, non_negative(), "hand damping, horizontal",
             "soft and heavily damped, so displacements accumulate over a series (paper, sec. 8)", &Params::b_hx)),
      as(Role::Calibrated, Group::Hand,
         row("hand", "b_hy", Dim::Damping, non_negative(), "hand damping, vertical", kEstimate, &Params::b_hy)),
      as(Role::Calibrated, Group::Hand,
         row("hand", "b_hphi", Dim::RotDamping, non_negative(), "hand damping, angular",
             "climb damped out well within 0.25 s (paper, sec. 8)", &Params::b_hphi)),

      as(Role::Physical, Group::Breech, breech_model()),
      as(Role::Candidate, Group::Breech, 10,
         row("breech", "P_max", Dim::Force, non_negative(), "peak breech force",
             "≈ 128 MPa on a 9.2 mm bore; 9x18 limits are quoted at 140-166 MPa", &Params::P_max)),
      as(Role::Candidate, Group::Breech, 11,
         row("breech", "t_m", Dim::Time, positive(), "time of peak breech force after the shot", kEstimate,
             &Params::t_m)),
      as(Role::Physical, Group::Breech,
         row("breech", "t_e", Dim::Time, positive(), "bullet exit after the shot; the pulse ends there",
             "paper: ≈ 0.375 ms", &Params::t_e)),
      as(Role::Candidate, Group::Breech, 12,
         row("breech", "kappa_Q", Dim::None, half_open(0.0, 1.0), "bore resistance Q as a fraction of P_s",
             "gives ≈ 1.93 N s to a 6.1 g bullet, ≈ 316 m/s", &Params::kappa_Q)),
      as(Role::Physical, Group::Breech, breech_file()),
  };
  for (auto& k : ballistics_keys()) keys.push_back(std::move(k));
  for (auto& k : barrel_keys()) keys.push_back(std::move(k));
  keys.insert(keys.end(), {

                              row("series", "shots", Dim::None, integer(1, 1000), "number of shots",
                                  "1; the paper's series uses 4 shots", &Params::shots),
                              row("series", "interval", Dim::Time, positive(), "time between shots",
                                  "the paper's series: 0.25 s apart", &Params::interval),

                              row("solver", "rtol", Dim::None, closed(1e-14, 1e-2), "relative tolerance",
                                  "numerical choice", &Params::rtol),
                              row("solver", "atol", Dim::None, closed(1e-16, 1e-2),
                                  "absolute tolerance, as a fraction of each coordinate's scale", "numerical choice",
                                  &Params::atol),
                          });
  for (const auto& m : metric_table())
    if (m.limitable) keys.push_back(limit(m));
  // [limits.run]: how much one run may take (common/limits.h, docs/limits.md).
  const char* kRun = "sized for 500 MB and seconds of work; raise it when the run is meant to be large";
  const double kBig = 1e15;
  keys.push_back(run_limit("max_samples", Dim::None, integer(1, kBig),
                           "output samples of one simulated run (shots x interval / output step)", kRun,
                           &RunLimits::max_samples));
  keys.push_back(run_limit("max_sim_time", Dim::Time, positive(), "simulated time of one run (shots x interval)", kRun,
                           &RunLimits::max_sim_time));
  keys.push_back(run_limit("max_study_runs", Dim::None, integer(1, 1e6),
                           "study variants of a report (P_max_scale and k_values together)", kRun,
                           &RunLimits::max_study_runs));
  keys.push_back(run_limit("max_sweep_points", Dim::None, integer(1, 1e9),
                           "points of a sweep grid (the product of the --vary lists)", kRun,
                           &RunLimits::max_sweep_points));
  keys.push_back(run_limit("max_mc_samples", Dim::None, integer(1, 1e12),
                           "samples of a Monte Carlo design (--samples, montecarlo.samples)", kRun,
                           &RunLimits::max_mc_samples));
  keys.push_back(run_limit("max_memory", Dim::None, integer(1e6, kBig),
                           "bytes a command may hold at once by the memory model of docs/limits.md (a sweep's points "
                           "and traces)",
                           kRun, &RunLimits::max_memory));
  keys.push_back(run_limit("max_input_bytes", Dim::None, integer(1, kBig),
                           "bytes of a data file (measurement, breech table)", kRun, &RunLimits::max_input_bytes));
  keys.push_back(run_limit("max_config_bytes", Dim::None, integer(1, kBig),
                           "bytes of a configuration file (raise it with --set: it is read before the file)", kRun,
                           &RunLimits::max_config_bytes));
  keys.push_back(run_limit("max_line_length", Dim::None, integer(1, kBig), "characters of one line of a CSV file", kRun,
                           &RunLimits::max_line_length));
  keys.push_back(run_limit("max_text_length", Dim::None, integer(1, 1e9), "characters of a text key (name, title)",
                           kRun, &RunLimits::max_text_length));
  keys.push_back(run_limit("max_depth", Dim::None, integer(1, 1000),
                           "nesting depth of a TOML document (raise it with --set: it is checked before parsing)", kRun,
                           &RunLimits::max_depth));
  const char* kStudy = "report design choice";
  keys.push_back(
      row("study", "P_max_scale", Dim::None, positive(), "factors on breech.P_max", kStudy, &Study::P_max_scale));
  keys.push_back(row("study", "k_values", Dim::Stiffness, non_negative(), "recoil spring rates tried",
                     "spans the 500-3200 N/m estimate", &Study::k_values));
  keys.push_back(row("study", "shots", Dim::None, integer(1, 1000), "shots per study run",
                     "the paper's series: 4 shots", &Study::shots));
  keys.push_back(row("study", "interval", Dim::Time, positive(), "time between shots in a study run",
                     "the paper's series: 0.25 s", &Study::interval));
  keys.push_back(row("report", "frames", Dim::None, integer(0, 10000), "animation frames (0: no animation)", kStudy,
                     &ReportSettings::frames));
  keys.push_back(
      row("report", "width", Dim::None, integer(16, 8192), "frame width (pixels)", kStudy, &ReportSettings::width));
  keys.push_back(
      row("report", "height", Dim::None, integer(16, 8192), "frame height (pixels)", kStudy, &ReportSettings::height));
  keys.push_back(row("report", "t_start", Dim::Time, non_negative(),
                     "slow-motion window start, time since the first shot", kStudy, &ReportSettings::t_start));
  keys.push_back(row("report", "t_end", Dim::Time, positive(), "slow-motion window end",
                     "covers the firing cycle (back in battery ≈ 24 ms)", &ReportSettings::t_end));
  keys.push_back(row("report", "magnify", Dim::None, positive(),
                     "magnification of the receiver motion in frames (1 = real scale)", kStudy,
                     &ReportSettings::magnify));
  keys.push_back(row("report", "dt_out", Dim::Time, positive(), "output step of the time series",
                     "the default output step of recoil simulate", &ReportSettings::dt_out));
  // [montecarlo]: the design of recoil montecarlo (docs/montecarlo.md).
  keys.push_back(row("montecarlo", "samples", Dim::None, integer(1, 1e12), "number of Monte Carlo samples", kStudy,
                     &MonteCarloSettings::samples));
  keys.push_back(row("montecarlo", "seed", Dim::None, integer(0, 9007199254740992.0),
                     "seed: sample i's random numbers depend only on (seed, i)", kStudy, &MonteCarloSettings::seed));
  {
    Key k = text("montecarlo", "sampler", "sampler: \"random\", \"lhs\" (Latin hypercube) or \"sobol\"", kStudy,
                 &MonteCarloSettings::sampler);
    k.kind = Kind::Choice;
    k.choices = {"random", "lhs", "sobol"};
    keys.push_back(k);
  }
  keys.push_back(text("montecarlo", "dist",
                      "distributions, one KEY=DIST per line or ';': normal(mean, sd), lognormal(median, gsd), "
                      "uniform(lo, hi), triangular(lo, mode, hi); units allowed",
                      kStudy, &MonteCarloSettings::dist));
  keys.push_back(text("montecarlo", "correlation", "correlations of normal scores, one KEY1,KEY2=RHO per line or ';'",
                      kStudy, &MonteCarloSettings::correlation));
  for (const auto& e : model::effect_specs())
    for (const auto& p : e.params) keys.push_back(effect_param(e, p));
  return keys;
}

// The value of a numeric key that is always set; any other path is a mistake in a rule of
// this file, never a silent 0.
double number(const Config& c, std::string_view path) {
  for (const auto& k : schema())
    if (k.path() == path) {
      const auto v = k.get(c);
      if (v && std::holds_alternative<double>(*v)) return std::get<double>(*v);
      throw std::logic_error("schema: '" + std::string(path) + "' is not a number that is always set");
    }
  throw std::logic_error("schema: no key '" + std::string(path) + "'");
}

// `key` must lie strictly below (or above) a bound made of other keys, e.g.
// "must be < slide.s_max (0.03), got 0.031".
CrossRule bounded(std::string key, std::vector<std::string> others, bool below, std::string bound_text,
                  std::function<double(const Config&)> bound) {
  CrossRule r{key, std::move(others), nullptr};
  r.check = [key, below, bound_text, bound](const Config& c) -> std::optional<std::string> {
    const double v = number(c, key), b = bound(c);
    if (below ? v < b : v > b) return std::nullopt;
    return std::string("must be ") + (below ? "< " : "> ") + bound_text + " (" + text::shortest(b) + "), got " +
           text::shortest(v);
  };
  return r;
}

// The locked breech's rules (docs/model.md): 0 < d_free < d_stop, or the blowback limit d_free =
// d_stop = th_max = 0; a massive barrel outside that limit; the pulse or table breech force; no effects.
std::vector<CrossRule> barrel_rules() {
  std::vector<CrossRule> rules;
  rules.push_back(CrossRule{"barrel.d_stop",
                            {"barrel.d_free", "barrel.th_max", "pistol.action"},
                            [](const Config& c) -> std::optional<std::string> {
                              const auto& b = c.params.barrel;
                              if (!barrel_in_force(c)) return std::nullopt;
                              if (b.d_free > 0.0 && b.d_stop > b.d_free) return std::nullopt;
                              if (b.d_free == 0.0 && b.d_stop == 0.0 && b.th_max == 0.0) return std::nullopt;
                              return "must be > barrel.d_free (" + text::shortest(b.d_free) +
                                     ") with barrel.d_free > 0, "
                                     "or barrel.d_free = barrel.d_stop = barrel.th_max = 0 (the blowback limit), got " +
                                     text::shortest(b.d_stop);
                            }});
  rules.push_back(
      CrossRule{"barrel.m_b", {"barrel.d_free", "pistol.action"}, [](const Config& c) -> std::optional<std::string> {
                  const auto& b = c.params.barrel;
                  if (!barrel_in_force(c) || b.d_free == 0.0 || b.m_b > 0.0) return std::nullopt;
                  return "must be > 0 outside the blowback limit (barrel.d_free = " + text::shortest(b.d_free) +
                         "), got " + text::shortest(b.m_b);
                }});
  rules.push_back(CrossRule{"pistol.action", {"breech.model"}, [](const Config& c) -> std::optional<std::string> {
                              if (!barrel_in_force(c)) return std::nullopt;
                              if (c.params.breech_model == model::BreechModel::Ballistics)
                                return std::string(
                                    "\"short_recoil\" takes breech.model = \"pulse\" or \"table\", "
                                    "got \"ballistics\"");
                              for (const auto& e : c.effects)
                                if (e.name == "return_bounce")
                                  return std::string(
                                      "\"short_recoil\" takes no [effects.return_bounce] (a rebounding lock-up "
                                      "is a map of the blowback's; the locked breech's battery impact has none)");
                              return std::nullopt;
                            }});
  return rules;
}

std::vector<CrossRule> make_cross_rules() {
  std::vector<CrossRule> rules{
      bounded("slide.e_1", {"slide.s_max"}, true, "slide.s_max", [](const Config& c) { return c.params.s_max; }),
      bounded("slide.e_2", {"slide.s_max", "slide.e_1"}, true, "slide.s_max - slide.e_1",
              [](const Config& c) { return c.params.s_max - c.params.e_1; }),
      bounded("breech.t_m", {"breech.t_e"}, true, "breech.t_e", [](const Config& c) { return c.params.t_e; }),
      bounded("report.t_end", {"report.t_start"}, false, "report.t_start",
              [](const Config& c) { return c.report.t_start; }),
  };
  rules.push_back(CrossRule{"ballistics.A_h", {"ballistics.A_b"}, [](const Config& c) -> std::optional<std::string> {
                              const auto& b = c.params.ballistics;
                              if (b.A_h >= b.A_b) return std::nullopt;
                              return "must be >= ballistics.A_b (" + text::shortest(b.A_b) + "), got " +
                                     text::shortest(b.A_h) + ": the case head cannot be narrower than the bore";
                            }});
  // Shot start: the charge burnt at constant volume up to p_0 must be a fraction in (0, 1).
  rules.push_back(CrossRule{"ballistics.p_0",
                            {"ballistics.omega", "ballistics.V_0", "ballistics.f", "ballistics.alpha",
                             "ballistics.rho_p", "ballistics.eta_h"},
                            [](const Config& c) -> std::optional<std::string> {
                              const double psi_0 = model::shot_start_fraction(c.params.ballistics);
                              if (psi_0 > 0.0 && psi_0 < 1.0) return std::nullopt;
                              if (psi_0 >= 1.0)
                                return "the charge cannot reach the shot-start pressure (burnt fraction at shot "
                                       "start " +
                                       text::shortest(psi_0) + " >= 1): lower p_0 or raise omega";
                              return "the loading density is too high for p_0 (burnt fraction at shot start " +
                                     text::shortest(psi_0) + " <= 0: omega / rho_p fills V_0)";
                            }});
  for (auto& r : barrel_rules()) rules.push_back(std::move(r));
  // `name` becomes a directory name under the report's -o: nothing that could leave it.
  rules.push_back(CrossRule{"name", {}, [](const Config& c) { return files::output_name_problem(c.name); }});
  rules.push_back(CrossRule{"breech.file", {"breech.model"}, [](const Config& c) -> std::optional<std::string> {
                              if (c.params.breech_model != model::BreechModel::Table || !c.params.table_file.empty())
                                return std::nullopt;
                              return std::string("must name a CSV file when breech.model = \"table\", got \"\"");
                            }});
  return rules;
}

}  // namespace

bool Rule::admits(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return !integer || v == std::floor(v);
}

std::string Rule::text() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  const std::string what = integer ? "must be an integer" : "must be";
  if (has_lo && has_hi)
    return what + " in " + (lo_open ? "(" : "[") + text::shortest(lo) + ", " + text::shortest(hi) +
           (hi_open ? ")" : "]");
  if (has_lo) return what + (lo_open ? " > " : " >= ") + text::shortest(lo);
  if (has_hi) return what + (hi_open ? " < " : " <= ") + text::shortest(hi);
  return integer ? what : "must be finite";
}

Rule finite() { return Rule{}; }
Rule positive() { return Rule{.lo = 0.0, .lo_open = true}; }
Rule non_negative() { return Rule{.lo = 0.0}; }
Rule closed(double lo, double hi) { return Rule{.lo = lo, .hi = hi}; }
Rule half_open(double lo, double hi) { return Rule{.lo = lo, .hi = hi, .hi_open = true}; }
Rule integer(double lo, double hi) { return Rule{.lo = lo, .hi = hi, .integer = true}; }

std::string Key::path() const { return section.empty() ? name : section + "." + name; }

const std::vector<Key>& schema() {
  static const std::vector<Key> keys = make_schema();
  return keys;
}

const Key* find_key(std::string_view section, std::string_view name) {
  for (const auto& k : schema())
    if (k.section == section && k.name == name) return &k;
  return nullptr;
}

const Key* find_key_path(std::string_view path) {
  const size_t dot = path.rfind('.');
  return dot == std::string_view::npos ? nullptr : find_key(path.substr(0, dot), path.substr(dot + 1));
}

std::optional<Value> shown_value(const Key& k, const Config& c) {
  if (k.section != "ballistics" && k.section != "barrel") return k.get(c);
  Config in_force = c;
  in_force.params.breech_model = model::BreechModel::Ballistics;
  in_force.params.action = model::Action::ShortRecoil;
  return k.get(in_force);
}

std::vector<std::string> sections() {
  std::vector<std::string> out;
  for (const auto& k : schema())
    if (!k.section.empty() && std::find(out.begin(), out.end(), k.section) == out.end()) out.push_back(k.section);
  return out;
}

bool is_section_or_prefix(std::string_view path) {
  for (const auto& s : sections())
    if (s == path || (s.size() > path.size() && s.starts_with(path) && s[path.size()] == '.')) return true;
  return false;
}

const char* to_string(Role r) {
  static constexpr const char* kNames[] = {"setting", "physical", "calibrated", "candidate"};
  return kNames[static_cast<size_t>(r)];
}

const char* to_string(Group g) {
  static constexpr const char* kNames[] = {"", "body", "spring", "slide", "contact", "hand", "breech", "effect"};
  return kNames[static_cast<size_t>(g)];
}

std::vector<const Key*> keys_with(Role r) {
  std::vector<const Key*> out;
  for (const auto& k : schema())
    if (k.role == r) out.push_back(&k);
  std::stable_sort(out.begin(), out.end(), [](const Key* a, const Key* b) { return a->rank < b->rank; });
  return out;
}

std::vector<const Key*> keys_with(Group g) {
  std::vector<const Key*> out;
  for (const auto& k : schema())
    if (k.group == g) out.push_back(&k);
  return out;
}

std::vector<std::string> paths_with(Role r) {
  std::vector<std::string> out;
  for (const Key* k : keys_with(r)) out.push_back(k->path());
  return out;
}

std::optional<std::string> setting_refused(const Key& k, std::string_view verb) {
  if (k.role != Role::Setting) return std::nullopt;
  return k.path() +
         " is a setting, not a property of the pistol: only physical, calibrated and candidate keys can be " +
         std::string(verb) + " (roles: recoil doc config)";
}

const std::vector<CrossRule>& cross_rules() {
  static const std::vector<CrossRule> rules = make_cross_rules();
  return rules;
}

}  // namespace recoil::config
