#include "analysis/causes.h"

#include "config/schema.h"

#include <algorithm>

namespace recoil::analysis {

const char* to_string(CauseKind k) {
  switch (k) {
    case CauseKind::Effect:
      return "effect";
    case CauseKind::Parameter:
      return "parameter";
    case CauseKind::Sensor:
      return "sensor";
    case CauseKind::Control:
      return "control";
    case CauseKind::Compound:
      return "compound";
  }
  return "effect";
}

// [table] The sensor faults: one row each (docs/diagnosis.md, "Sensor faults").
const std::vector<SensorFaultRow>& sensor_fault_table() {
  using units::Dim;
  static const std::vector<SensorFaultRow> rows{
      {"delay", "delay", "delay", Dim::Time, false, 0.0, 0.0, 300e-6, 1e-5, false, "lowpass", &SensorFault::delay,
       "a known motion or a step"},
      {"lowpass", "low-pass", "tau", Dim::Time, false, 0.0, 0.0, 500e-6, 1e-5, false, "delay", &SensorFault::tau,
       "a known motion or a step"},
      {"gain", "gain", "gain", Dim::None, false, 1.0, 0.8, 1.25, 0.01, false, nullptr, &SensorFault::gain,
       "a known motion or a step"},
      {"offset", "offset", "offset", Dim::None, true, 0.0, -300.0, 300.0, 3.0, true, nullptr, &SensorFault::offset,
       "a known motion or a step"},
  };
  return rows;
}

const SensorFaultRow* find_sensor_fault(const std::string& name) {
  const auto& rows = sensor_fault_table();
  const auto it = std::find_if(rows.begin(), rows.end(), [&](const SensorFaultRow& r) { return name == r.name; });
  return it == rows.end() ? nullptr : &*it;
}

CauseId CauseId::of_effect(const std::string& name) {
  CauseId id;
  id.effect = name;
  return id;
}

CauseId CauseId::of_parameter(const std::string& key_path) {
  CauseId id;
  id.kind = CauseKind::Parameter;
  id.key = key_path;
  return id;
}

CauseId CauseId::of_sensor(const SensorFaultRow& fault, const std::string& channel) {
  CauseId id;
  id.kind = CauseKind::Sensor;
  id.fault = &fault;
  id.channel = channel;
  return id;
}

CauseId CauseId::of_control(std::optional<ControlWindow> window) {
  CauseId id;
  id.kind = CauseKind::Control;
  id.window = window;
  return id;
}

CauseId CauseId::of_pair(const CauseId& first, const CauseId& second) {
  CauseId id;
  id.kind = CauseKind::Compound;
  id.parts = {first, second};
  return id;
}

std::string CauseId::subject() const {
  if (kind == CauseKind::Parameter) return key;
  if (kind == CauseKind::Sensor) return channel;
  return "";
}

CauseKind CauseId::json_kind() const {
  return kind == CauseKind::Compound && !parts.empty() ? parts.front().json_kind() : kind;
}

bool CauseId::operator==(const CauseId& o) const {
  return kind == o.kind && effect == o.effect && key == o.key && fault == o.fault && channel == o.channel &&
         window == o.window && parts == o.parts;
}

std::string to_string(const CauseId& id) {
  switch (id.kind) {
    case CauseKind::Effect:
      return id.effect;
    case CauseKind::Parameter:
      return id.key.substr(id.key.rfind('.') + 1);
    case CauseKind::Sensor:
      return std::string(id.fault ? id.fault->name : "") + ":" + id.channel;
    case CauseKind::Control:
      return id.window ? "control:" + std::string(model::name(id.window->coordinate)) + "@" +
                             std::string(model::name(id.window->phase))
                       : "";
    case CauseKind::Compound: {
      std::string s;
      for (const auto& p : id.parts) s += (s.empty() ? "" : "+") + to_string(p);
      return s;
    }
  }
  return "";
}

// spring.F_0 is not among them: its error is the library's spring_preload (the same force on
// the slide while it is free), which would otherwise rival itself under two names.
const std::vector<std::string>& parameter_candidates() {
  static const std::vector<std::string> keys = config::paths_with(config::Role::Candidate);  // by rank
  return keys;
}

}  // namespace recoil::analysis
