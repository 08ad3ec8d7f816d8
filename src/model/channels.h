// The one table of observation channels: what a measurement file may hold, what the model
// predicts for it, and how it is titled and how noisy a typical rig records it. A new measured
// channel is one row here (and, if it needs one, its getter below).
//
// Channels of a whole body are plain names (phi, x_r, y_r, s, x_s, F_h, F_v, M_h). Sensors at a
// declared point are families: `marker.<name>.x|y` (lab position of a point fixed on the receiver
// or the slide) and `acc.<name>.u|v` (a body-fixed accelerometer: specific force, acceleration
// minus gravity, projected on the body axes e_u = (cos phi, -sin phi), e_v = (sin phi, cos phi)).
// A point is given in body coordinates (u rearward along the slide axis, v up, origin at the
// receiver's reference point); a slide point moves with s along u.
//
// Pure: depends on the model only (config reads names and dimensions, analysis and results call
// the getters).
#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/units.h"
#include "model/dynamics.h"

namespace recoil::model {

enum class Body { Receiver, Slide };

/// A point fixed on a body (m, body coordinates).
struct SensorPoint {
  Body body = Body::Receiver;
  double u = 0.0, v = 0.0;
};

/// The kinematic state a getter reads: q, q' and (for accelerometers) q''.
struct Kinematics {
  Vec4 q = Vec4::Zero(), qd = Vec4::Zero(), qdd = Vec4::Zero();
};

/// Which declaration a channel family needs in a measurement file.
enum class Needs { Nothing, Marker, Accelerometer };

struct ChannelRow {
  std::string_view name;  ///< "phi", or a family pattern "marker.*.x"
  units::Dim dim;
  std::string_view title;  ///< for figures: "muzzle climb phi"
  double default_sigma;    ///< noise of a typical rig (SI): synth's default
  Needs needs;
  /// The channel's value (SI). `point` is the declared point of a family, ignored otherwise.
  double (*get)(const Params& p, const Kinematics& k, const SensorPoint& point);
};

/// Every channel, in the canonical order (files, reports and summaries list them so).
const std::vector<ChannelRow>& channel_table();

/// A channel name resolved against the table: its row and, for a family, the sensor's name
/// ("m1" in "marker.m1.x").
struct ChannelRef {
  const ChannelRow* row = nullptr;
  std::string sensor;
};

/// The row of `name` ("phi", "marker.m1.x"), or nullopt for an unknown name.
std::optional<ChannelRef> find_channel(std::string_view name);

/// Whether `name` (a plain channel or a family member) is a channel at all.
inline bool is_channel(std::string_view name) { return find_channel(name).has_value(); }

/// The title of a channel for figures ("muzzle climb phi", "marker m1, lab x"); `name` itself
/// when it is no channel.
std::string channel_title(std::string_view name);

/// The names of the table (families as their patterns), for messages and did-you-mean.
std::vector<std::string> channel_names();

/// "phi, x_r, ..., marker.<name>.x, ..." (families with <name>).
std::string channel_list();

/// `names` without duplicates, in the table's order (families by sensor name).
std::vector<std::string> ordered_channels(std::vector<std::string> names);

/// Lab position of a body point (m).
Eigen::Vector2d point_position(const Vec4& q, const SensorPoint& pt);

/// Specific force at a body point (m/s^2; acceleration minus gravity g downward) on (e_u, e_v).
Eigen::Vector2d point_specific_force(const Params& p, const Kinematics& k, const SensorPoint& pt);

}  // namespace recoil::model
