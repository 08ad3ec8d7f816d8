// The one table of configuration keys: where each key lives, the field it sets, its unit,
// meaning, the origin of its default (docs/parameters.md) and its validity rule; plus the
// rules that tie several keys together. The loader, the writer and the report's
// provenance table are all driven from here.
//
// Adding a section (e.g. a later [effects.<name>]) means adding rows: a section path may
// contain dots, and every prefix of a known section path is accepted as a TOML table.
#pragma once
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "common/units.h"
#include "config/config.h"

namespace recoil::config {

/// What a key holds.
enum class Kind {
  Text,        ///< a string
  Number,      ///< a real number, SI, or a string with a unit of the key's dimension
  Integer,     ///< a whole number (same input forms as Number)
  Choice,      ///< one of Key::choices
  Path,        ///< a file path, relative to the configuration file
  NumberList,  ///< an array of Number
};

/// A key's value: Text/Choice/Path -> string, Number/Integer -> double, NumberList -> vector.
using Value = std::variant<std::string, double, std::vector<double>>;

/// Validity of a number: lo <(=) v <(=) hi, finite, and whole if `integer`.
struct Rule {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  bool integer = false;

  bool admits(double v) const;
  /// e.g. "must be > 0", "must be in [0, 1)", "must be an integer in [1, 1000]".
  std::string text() const;
};

Rule finite();                         ///< any finite number
Rule positive();                       ///< > 0
Rule non_negative();                   ///< >= 0
Rule closed(double lo, double hi);     ///< [lo, hi]
Rule half_open(double lo, double hi);  ///< [lo, hi)
Rule integer(double lo, double hi);    ///< whole number in [lo, hi]

/// What a key is to the analyses (names: to_string, in this order): whether it may be a variable of `calibrate --fit`,
/// `sweep --vary` and `montecarlo --dist` (a real number that is not a setting), and which a command takes by default.
/// One place decides; `config::keys_with` answers (docs/configuration.md, "Roles").
enum class Role {
  Setting,     ///< how a run is done or reported (name, series, solver, limits, study, report, montecarlo)
  Physical,    ///< a property of the pistol or the shooter: may be fitted, varied and distributed
  Calibrated,  ///< physical, and fitted by default (calibrate's --fit, the diagnosis' recalibration)
  Candidate,   ///< physical, and a cause the diagnosis screens (a wrong configured value)
};

/// The part of the pistol or shooter a physical key describes (Group::None for settings; names:
/// to_string, in this order).
enum class Group {
  None,
  Body,     ///< [pistol]: masses, inertias, geometry
  Spring,   ///< [spring]
  Slide,    ///< [slide]: travel and damper zones
  Contact,  ///< the slide-receiver contact: k_c1, b_c1, b_c2
  Hand,     ///< [hand]: the shooter's hand
  Breech,   ///< [breech]
  Effect,   ///< [effects.<name>]
};

/// "setting", "physical", "calibrated", "candidate".
const char* to_string(Role r);
/// "", "body", "spring", "slide", "contact", "hand", "breech", "effect".
const char* to_string(Group g);

struct Key {
  std::string section;  ///< "pistol", "effects.rail_friction"; "" for top-level keys
  std::string name;     ///< key inside the section, e.g. "k_hphi"
  Kind kind = Kind::Number;
  units::Dim dim = units::Dim::None;               ///< for Number, Integer, NumberList
  std::string symbol;                              ///< the paper's symbol, e.g. "k_hphi"
  std::string meaning;                             ///< e.g. "hand stiffness, angular"
  std::string default_origin;                      ///< where the default comes from (docs/parameters.md, "origin")
  Rule rule;                                       ///< for Number, Integer and each NumberList element
  std::vector<std::string> choices;                ///< for Choice
  std::function<void(Config&, const Value&)> set;  ///< stores a validated value
  std::function<std::optional<Value>(const Config&)> get;  ///< nullopt: not set (limits)
  Role role = Role::Setting;
  Group group = Group::None;
  /// Order among the keys of its role where a command goes through them in turn (the diagnosis
  /// screens its candidates by rank); keys_with() sorts by it, ties in schema order.
  int rank = 0;

  /// "pistol.m_s", or "name" for a top-level key.
  std::string path() const;
};

/// Every key, in file order (sections in the order of reports/p64.toml).
const std::vector<Key>& schema();

/// The key at `section`.`name`, or nullptr.
const Key* find_key(std::string_view section, std::string_view name);
/// The key of a "section.name" path ("hand.k_hy", "effects.rail_friction.F_f"), or nullptr (also
/// for a path without a section).
const Key* find_key_path(std::string_view path);

/// The value of `k` in `c` as the reference shows it: the [ballistics] keys, which are in force
/// only with breech.model = "ballistics" (get() is nullopt otherwise), as they would be there.
std::optional<Value> shown_value(const Key& k, const Config& c);

/// Section paths in schema order, without "" (top level).
std::vector<std::string> sections();

/// True if `path` is a section or a prefix of one ("effects" for "effects.x").
bool is_section_or_prefix(std::string_view path);

/// The keys of a role, by rank (ties in schema order).
std::vector<const Key*> keys_with(Role r);
/// The keys of a group, in schema order.
std::vector<const Key*> keys_with(Group g);
/// The paths ("slide.k_c1") of keys_with(r).
std::vector<std::string> paths_with(Role r);

/// The one rule of the analyses' variables: nullopt where `k` may be one, else why not (a setting),
/// e.g. "limits.run.max_samples is a setting, not a property of the pistol: only physical,
/// calibrated and candidate keys can be fitted (roles: recoil doc config)". `verb`: "fitted",
/// "varied", "distributed". The kind (a real number) is each command's own check.
std::optional<std::string> setting_refused(const Key& k, std::string_view verb);

/// A rule over several keys. `check` returns the problem ("must be < slide.s_max (0.03),
/// got 0.03") or nullopt; the error is reported against `key`, or against the first of
/// `others` that was given when `key` was not.
struct CrossRule {
  std::string key;
  std::vector<std::string> others;
  std::function<std::optional<std::string>(const Config&)> check;
};

const std::vector<CrossRule>& cross_rules();

}  // namespace recoil::config
