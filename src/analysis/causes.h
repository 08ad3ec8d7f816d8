// What a candidate cause of the sim-to-real gap is, as a type (docs/diagnosis.md, "Candidates"):
// a library effect, an error of a fixed parameter, a fault of one channel's sensor, the generic
// control, or two of them together. The diagnosis carries a CauseId everywhere; diagnosis.json's
// spelling of it ("m_s", "delay:s", "control:s@counter_recoil", "a+b") is made by to_string()
// at the edge, never parsed back. A new sensor fault is one row of sensor_fault_table().
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "analysis/observe.h"
#include "common/units.h"
#include "model/cycle.h"

namespace recoil::analysis {

/// A library effect (physics the model lacks), an error of a fixed parameter (the model's value
/// is wrong), a fault of one channel's sensor (the measurement chain, never the physics), the
/// generic control, or a pair of causes fitted jointly (the compound-gap search).
enum class CauseKind { Effect, Parameter, Sensor, Control, Compound };

/// diagnosis.json's word: "effect", "parameter", "sensor", "control", "compound".
const char* to_string(CauseKind k);

/// One sensor fault tried on every channel present: its fit variable and how it is told apart.
struct SensorFaultRow {
  const char* name;   ///< "delay": the candidate is "<name>:<channel>"
  const char* label;  ///< in the report's words ("low-pass")
  const char* param;  ///< its fit variable ("tau")
  /// Dimension of the variable; Dim::None with `channel_dim`: the channel's own (an offset)
  units::Dim dim;
  bool channel_dim;
  /// Start (no fault) and search bounds and scale of the variable; with `in_sigma`, in units of
  /// the channel's default noise
  double start, lower, upper, scale;
  bool in_sigma;
  /// The other lag form of the same channel (a delay and a low-pass look alike on slow
  /// signals), refitted from this one's fitted time; nullptr: none
  const char* lag_sibling;
  double SensorFault::*field;  ///< where observe() takes its value
  const char* check;           ///< the check of the sensor alone that separates it
};

/// The sensor faults, in the order tried (delay, lowpass, gain, offset).
const std::vector<SensorFaultRow>& sensor_fault_table();

/// The row named `name`, or nullptr.
const SensorFaultRow* find_sensor_fault(const std::string& name);

/// The window of the generic control: one constant generalized force on `coordinate`
/// during `phase`.
struct ControlWindow {
  model::Coordinate coordinate;
  model::Phase phase;
  bool operator==(const ControlWindow&) const = default;
};

/// Which cause a candidate is.
struct CauseId {
  CauseKind kind = CauseKind::Effect;
  std::string effect;                     ///< Effect: the library name
  std::string key;                        ///< Parameter: the schema key path ("pistol.m_s")
  const SensorFaultRow* fault = nullptr;  ///< Sensor: its row
  std::string channel;                    ///< Sensor: the channel
  std::optional<ControlWindow> window;    ///< Control: its window (unset: not tried)
  std::vector<CauseId> parts;             ///< Compound: the first and the second

  static CauseId of_effect(const std::string& name);
  static CauseId of_parameter(const std::string& key_path);
  static CauseId of_sensor(const SensorFaultRow& fault, const std::string& channel);
  static CauseId of_control(std::optional<ControlWindow> window);
  static CauseId of_pair(const CauseId& first, const CauseId& second);

  /// Parameter: its key path; Sensor: its channel; else empty.
  std::string subject() const;
  /// The kind diagnosis.json gives it (a pair: its first's).
  CauseKind json_kind() const;
  bool operator==(const CauseId& o) const;
};

/// diagnosis.json's id: the library name, a parameter's key name ("m_s"), "<fault>:<channel>"
/// ("delay:s"), "control:<coordinate>@<phase>", "<first>+<second>".
std::string to_string(const CauseId& id);

/// The fixed parameters whose error is a candidate (calibration never fits them), as key paths
/// of the configuration schema (their units and meanings come from there). Positive keys are
/// fitted as a factor on the configured value (breech.P_max: on every file's load), signed
/// ones (the offsets a, b, c) as a difference.
const std::vector<std::string>& parameter_candidates();

}  // namespace recoil::analysis
