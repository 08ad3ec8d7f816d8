#include "model/channels.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <tuple>

namespace recoil::model {
namespace {

using units::Dim;

double u_of(const Vec4& q, const SensorPoint& pt) { return pt.u + (pt.body == Body::Slide ? q[3] : 0.0); }

double marker_x(const Params&, const Kinematics& k, const SensorPoint& pt) { return point_position(k.q, pt)[0]; }
double marker_y(const Params&, const Kinematics& k, const SensorPoint& pt) { return point_position(k.q, pt)[1]; }
double acc_u(const Params& p, const Kinematics& k, const SensorPoint& pt) { return point_specific_force(p, k, pt)[0]; }
double acc_v(const Params& p, const Kinematics& k, const SensorPoint& pt) { return point_specific_force(p, k, pt)[1]; }

// The family patterns: "<prefix>.*.<suffix>".
bool matches(std::string_view pattern, std::string_view name, std::string* sensor) {
  const size_t star = pattern.find('*');
  if (star == std::string_view::npos) return pattern == name;
  const std::string_view prefix = pattern.substr(0, star), suffix = pattern.substr(star + 1);
  if (name.size() <= prefix.size() + suffix.size() || !name.starts_with(prefix) || !name.ends_with(suffix))
    return false;
  const std::string_view middle = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  // A sensor name: letters, digits, '_' and '-' (no dot, so "marker.a.b.x" is no channel).
  if (!std::all_of(middle.begin(), middle.end(),
                   [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; }))
    return false;
  if (sensor) *sensor = std::string(middle);
  return true;
}

}  // namespace

const std::vector<ChannelRow>& channel_table() {
  // Default noise: a high-speed camera with marker tracking, a load cell in the grip fixture and
  // a piezoelectric accelerometer (1 g).
  static const std::vector<ChannelRow> table{
      {"phi", Dim::Angle, "muzzle climb phi", 2e-4, Needs::Nothing,
       [](const Params&, const Kinematics& k, const SensorPoint&) { return k.q[0]; }},
      {"x_r", Dim::Length, "receiver, rearward x_r", 1e-5, Needs::Nothing,
       [](const Params&, const Kinematics& k, const SensorPoint&) { return k.q[1]; }},
      {"y_r", Dim::Length, "receiver, vertical y_r", 1e-5, Needs::Nothing,
       [](const Params&, const Kinematics& k, const SensorPoint&) { return k.q[2]; }},
      {"s", Dim::Length, "slide travel s", 2e-5, Needs::Nothing,
       [](const Params&, const Kinematics& k, const SensorPoint&) { return k.q[3]; }},
      {"x_s", Dim::Length, "slide, inertial x_s", 2e-5, Needs::Nothing,
       [](const Params& p, const Kinematics& k, const SensorPoint&) { return slide_position(p, k.q)[0]; }},
      {"F_h", Dim::Force, "horizontal hand force F_h", 1.0, Needs::Nothing,
       [](const Params& p, const Kinematics& k, const SensorPoint&) { return hand_loads(p, k.q, k.qd).F_h; }},
      {"F_v", Dim::Force, "vertical hand force F_v", 1.0, Needs::Nothing,
       [](const Params& p, const Kinematics& k, const SensorPoint&) { return hand_loads(p, k.q, k.qd).F_v; }},
      {"M_h", Dim::Torque, "hand torque M_h", 0.02, Needs::Nothing,
       [](const Params& p, const Kinematics& k, const SensorPoint&) { return hand_loads(p, k.q, k.qd).M_h; }},
      {"marker.*.x", Dim::Length, "marker *, lab x", 1e-5, Needs::Marker, marker_x},
      {"marker.*.y", Dim::Length, "marker *, lab y", 1e-5, Needs::Marker, marker_y},
      {"acc.*.u", Dim::Acceleration, "accelerometer *, along u", 10.0, Needs::Accelerometer, acc_u},
      {"acc.*.v", Dim::Acceleration, "accelerometer *, along v", 10.0, Needs::Accelerometer, acc_v},
  };
  return table;
}

std::optional<ChannelRef> find_channel(std::string_view name) {
  for (const auto& row : channel_table()) {
    ChannelRef ref;
    if (matches(row.name, name, &ref.sensor)) {
      ref.row = &row;
      return ref;
    }
  }
  return std::nullopt;
}

std::string channel_title(std::string_view name) {
  const auto ref = find_channel(name);
  if (!ref) return std::string(name);
  std::string t(ref->row->title);
  if (const size_t star = t.find('*'); star != std::string::npos) t.replace(star, 1, ref->sensor);
  return t;
}

std::vector<std::string> channel_names() {
  std::vector<std::string> out;
  for (const auto& row : channel_table()) out.emplace_back(row.name);
  return out;
}

std::string channel_list() {
  std::string s;
  for (const auto& row : channel_table()) {
    std::string n(row.name);
    if (const size_t star = n.find('*'); star != std::string::npos) n.replace(star, 1, "<name>");
    s += (s.empty() ? "" : ", ") + n;
  }
  return s;
}

std::vector<std::string> ordered_channels(std::vector<std::string> names) {
  const auto& table = channel_table();
  // A family's members group by sensor: marker.a.x, marker.a.y, marker.b.x, ...; unknown names last.
  auto rank = [&](const std::string& n) {
    const auto ref = find_channel(n);
    if (!ref) return std::make_tuple(table.size(), n, table.size());
    const auto i = static_cast<size_t>(ref->row - table.data());
    const std::string_view prefix = ref->row->name.substr(0, ref->row->name.find('*'));
    size_t group = i;
    while (group > 0 && table[group - 1].name.starts_with(prefix) && !ref->sensor.empty()) --group;
    return std::make_tuple(group, ref->sensor, i);
  };
  std::sort(names.begin(), names.end(), [&](const auto& a, const auto& b) { return rank(a) < rank(b); });
  names.erase(std::unique(names.begin(), names.end()), names.end());
  return names;
}

Eigen::Vector2d point_position(const Vec4& q, const SensorPoint& pt) {
  const double c = std::cos(q[0]), sn = std::sin(q[0]), u = u_of(q, pt);
  return {q[1] + u * c + pt.v * sn, q[2] - u * sn + pt.v * c};
}

Eigen::Vector2d point_specific_force(const Params& p, const Kinematics& k, const SensorPoint& pt) {
  const double phi = k.q[0], w = k.qd[0], al = k.qdd[0];
  const double c = std::cos(phi), sn = std::sin(phi), u = u_of(k.q, pt), v = pt.v;
  const bool slide = pt.body == Body::Slide;
  const double ds = slide ? k.qd[3] : 0.0, dds = slide ? k.qdd[3] : 0.0;
  // Second derivative of point_position (u = u0 + s on the slide).
  const double ax = k.qdd[1] + dds * c - 2 * ds * sn * w - u * (c * w * w + sn * al) + v * (c * al - sn * w * w);
  const double ay = k.qdd[2] - dds * sn - 2 * ds * c * w + u * (sn * w * w - c * al) - v * (c * w * w + sn * al);
  const double fx = ax, fy = ay + p.g;
  return {fx * c - fy * sn, fx * sn + fy * c};
}

}  // namespace recoil::model
