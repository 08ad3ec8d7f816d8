// The firing cycle as types (docs/interface.md, "Phase names" and "Events"): the phases, the
// generalized coordinates and the simulator's event types, each an enum with one name table.
// Names are made and read only at the edges (TOML, JSON, CSV, report text): with name() and
// parse<E>(); inside, code passes the enums.
#pragma once
#include <array>
#include <cstddef>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace recoil::model {

/// The phases of a shot's cycle, in cycle order, one per row of model/phases.def: breech (shot to
/// bullet exit), free_recoil (to backstop contact), backstop (in contact), counter_recoil (to the
/// front zone), battery (front zone to lock), recovery (locked, until the next shot).
enum class Phase {
#define RECOIL_PHASE(name, ends_at, holds) name,
#include "model/phases.def"
#undef RECOIL_PHASE
};

/// The generalized coordinates q, in the state's order (q[0] .. q[3]).
enum class Coordinate { phi, x_r, y_r, s };

/// The events the simulator locates, in the order they occur in a shot (bounce: a slide that
/// rebounds at lock-up, return_bounce; peak_climb is added after the shot's cycle).
enum class EventType {
  shot,
  unlock,
  bullet_exit,
  backstop_contact,
  max_slide_travel,
  backstop_release,
  front_zone,
  bounce,
  battery,
  peak_climb,
  burnout,        ///< breech.model = "ballistics": the charge burnt out (Z = 1)
  peak_pressure,  ///< breech.model = "ballistics": a maximum of the chamber pressure (dp/dt = 0)
  // pistol.action = "short_recoil" (docs/model.md, "The locked breech"); there `unlock` is the
  // departure of the locked group from battery.
  barrel_unlock,  ///< the barrel reaches d_free: the lugs disengage
  separation,     ///< barrel and slide part
  barrel_stop,    ///< the barrel meets its stop
  barrel_catch,   ///< the barrel is caught by the slide's underside (parked)
  catch_up,       ///< the slide meets the barrel again before its maximum travel
  pickup,         ///< the returning slide picks the barrel up
  relock          ///< the lugs re-engage (d_free in counter-recoil)
};

/// The name table of each enum, indexed by its value: the one place a name is spelt.
template <class E>
struct Names;
template <>
struct Names<Phase> {
  static constexpr std::array table{
#define RECOIL_PHASE(name, ends_at, holds) std::string_view(#name),
#include "model/phases.def"
#undef RECOIL_PHASE
  };
};
template <>
struct Names<Coordinate> {
  static constexpr std::array<std::string_view, 4> table{"phi", "x_r", "y_r", "s"};
};
template <>
struct Names<EventType> {
  static constexpr std::array<std::string_view, 19> table{
      "shot",          "unlock",     "bullet_exit", "backstop_contact", "max_slide_travel", "backstop_release",
      "front_zone",    "bounce",     "battery",     "peak_climb",       "burnout",          "peak_pressure",
      "barrel_unlock", "separation", "barrel_stop", "barrel_catch",     "catch_up",         "pickup",
      "relock"};
};

/// The name of a value (as in the files), e.g. name(Phase::free_recoil) == "free_recoil".
template <class E>
constexpr std::string_view name(E e) {
  return Names<E>::table[static_cast<size_t>(e)];
}

/// The value named `s`, or std::nullopt when no value has that name.
template <class E>
constexpr std::optional<E> parse(std::string_view s) {
  for (size_t i = 0; i < Names<E>::table.size(); ++i)
    if (Names<E>::table[i] == s) return static_cast<E>(i);
  return std::nullopt;
}

/// Every value, in order.
template <class E>
constexpr auto all() {
  std::array<E, Names<E>::table.size()> out{};
  for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<E>(i);
  return out;
}

/// The index of a value (a coordinate's index into q, a phase's position in the cycle).
template <class E>
constexpr size_t index(E e) {
  return static_cast<size_t>(e);
}

/// The names of a list of values, in its order (text edges: docs, report tables).
template <class E, class List>
std::vector<std::string> names(const List& values) {
  std::vector<std::string> out;
  for (const E e : values) out.emplace_back(name(e));
  return out;
}

/// A value printed by its name (test messages, logs).
template <class E>
requires requires { Names<E>::table; }
std::ostream& operator<<(std::ostream& o, E e) { return o << name(e); }

}  // namespace recoil::model
