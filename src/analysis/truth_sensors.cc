#include "analysis/truth_sensors.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

#include "common/error.h"
#include "common/text.h"

namespace recoil::analysis {
namespace {

enum Kind { kPhi, kXr, kYr, kS, kXs, kFh, kFv, kMh, kMarkerX, kMarkerY, kAccU, kAccV };

// The instrument's kind from its channel name, by the names of docs/measurement-files.md.
int kind_of(const std::string& channel) {
  static const std::vector<std::pair<std::string, int>> plain{{"phi", kPhi}, {"x_r", kXr}, {"y_r", kYr}, {"s", kS},
                                                              {"x_s", kXs},  {"F_h", kFh}, {"F_v", kFv}, {"M_h", kMh}};
  for (const auto& [name, kind] : plain)
    if (channel == name) return kind;
  const size_t dot = channel.rfind('.');
  const std::string head = channel.substr(0, channel.find('.')),
                    axis = dot == std::string::npos ? "" : channel.substr(dot + 1);
  if (head == "marker" && (axis == "x" || axis == "y")) return axis == "x" ? kMarkerX : kMarkerY;
  if (head == "acc" && (axis == "u" || axis == "v")) return axis == "u" ? kAccU : kAccV;
  throw InputError("synth: no truth instrument reads channel '" + text::echo(channel) + "'");
}

using Vec2 = std::array<double, 2>;
using Mat2 = std::array<Vec2, 2>;  // rows

Vec2 times(const Mat2& m, const Vec2& p) { return {m[0][0] * p[0] + m[0][1] * p[1], m[1][0] * p[0] + m[1][1] * p[1]}; }

// What the instrument shows at state x (q'' = qdd where it needs it).
double reading(const model::Params& p, int kind, const model::SensorPoint& pt, const sim::State& x,
               const std::array<double, 4>& qdd) {
  const double phi = x[0], w = x[4];
  switch (kind) {
    case kPhi:
      return phi;
    case kXr:
      return x[1];
    case kYr:
      return x[2];
    case kS:
      return x[3];
    case kFh:
      return p.k_hx * x[1] + p.b_hx * x[5];
    case kFv:
      return p.k_hy * x[2] + p.b_hy * x[6];
    case kMh:
      return p.k_hphi * x[0] + p.b_hphi * x[4];
    default:
      break;
  }
  const double c = std::cos(phi), sn = std::sin(phi);
  const Mat2 R{{{c, sn}, {-sn, c}}};
  const Mat2 dR{{{-sn, c}, {-c, -sn}}};  // dR / dphi
  // The point in body axes and its rates: the slide's mass centre for x_s; on the slide u + s.
  const bool slide = kind == kXs || pt.body == model::Body::Slide;
  const Vec2 q{kind == kXs ? p.b + x[3] : pt.u + (slide ? x[3] : 0.0), kind == kXs ? p.a : pt.v};
  const Vec2 dq{slide ? x[7] : 0.0, 0.0}, ddq{slide ? qdd[3] : 0.0, 0.0};
  const Vec2 r = times(R, q);
  if (kind == kXs) return x[1] + r[0];
  if (kind == kMarkerX) return x[1] + r[0];
  if (kind == kMarkerY) return x[2] + r[1];
  const Vec2 Rp = times(R, ddq), dRp = times(dR, dq), dRq = times(dR, q);
  const double al = qdd[0];
  const Vec2 a{qdd[1] + Rp[0] + 2.0 * w * dRp[0] + al * dRq[0] - w * w * r[0],
               qdd[2] + Rp[1] + 2.0 * w * dRp[1] + al * dRq[1] - w * w * r[1] + p.g};  // minus gravity
  // On the body's axes e_u = R (1, 0), e_v = R (0, 1).
  return kind == kAccU ? a[0] * R[0][0] + a[1] * R[1][0] : a[0] * R[0][1] + a[1] * R[1][1];
}

// The Butterworth poles (rad/s) of order n at f_c, as real sections, and the lag.
std::vector<double> section_rates(const TruthInstrument& in, std::vector<double>& two_zeta_w) {
  std::vector<double> w;
  if (in.cutoff > 0.0) {
    const double wc = 2.0 * std::numbers::pi * in.cutoff;
    const int n = in.order;
    for (int k = 0; k < n / 2; ++k) {  // the pairs: angle pi (2k + n + 1) / (2n) from the real axis
      const double theta = std::numbers::pi * (2.0 * k + n + 1.0) / (2.0 * n);
      w.push_back(wc);
      two_zeta_w.push_back(-2.0 * wc * std::cos(theta));
    }
    if (n % 2 == 1) {
      w.push_back(wc);
      two_zeta_w.push_back(-1.0);
    }
  }
  if (in.lag > 0.0) {
    w.push_back(1.0 / in.lag);
    two_zeta_w.push_back(-1.0);
  }
  return w;
}

// d/dt of the cascade's states under input u: (y, dy) per section.
void cascade_rate(const std::vector<double>& w, const std::vector<double>& tzw, const std::vector<double>& y, double u,
                  std::vector<double>& out) {
  double in = u;
  for (size_t k = 0; k < w.size(); ++k) {
    const double yk = y[2 * k], dyk = y[2 * k + 1];
    if (tzw[k] < 0.0) {
      out[2 * k] = w[k] * (in - yk);
      out[2 * k + 1] = 0.0;
    } else {
      out[2 * k] = dyk;
      out[2 * k + 1] = w[k] * w[k] * (in - yk) - tzw[k] * dyk;
    }
    in = yk;
  }
}

}  // namespace

TruthSensors::TruthSensors(const model::Params& p, std::vector<TruthInstrument> instruments) : p_(p) {
  for (auto& in : instruments) {
    Channel c;
    c.kind = kind_of(in.channel);
    for (const double t : in.times) {
      const double held = in.rate > 0.0 ? std::floor(t * in.rate + 1e-9) / in.rate : t;
      c.reads.push_back(held + in.offset - in.delay);
    }
    std::vector<double> tzw;
    const std::vector<double> w = section_rates(in, tzw);
    for (size_t k = 0; k < w.size(); ++k) c.sections.push_back({w[k], tzw[k]});
    if (!w.empty()) c.h_max = 0.05 / *std::max_element(w.begin(), w.end());
    values_.emplace_back(in.times.size(), std::numeric_limits<double>::quiet_NaN());
    c.in = std::move(in);
    channels_.push_back(std::move(c));
  }
}

double TruthSensors::read(const sim::Segment* s, const Channel& c, double t) const {
  const bool resting = s == nullptr;
  const sim::State x = resting ? rest_ : s->state(t);
  std::array<double, 4> qdd{};
  if (!resting && (c.kind == kAccU || c.kind == kAccV)) qdd = s->accel(x, t);
  const double v = reading(p_, c.kind, c.in.point, x, qdd);
  return c.in.term ? v + c.in.term(t) : v;
}

double TruthSensors::filtered(const Channel& c) const {
  return c.sections.empty() ? std::numeric_limits<double>::quiet_NaN() : c.sections.back().y;
}

// The cascade of `c` from c.t_filter to `to` inside s: classical RK4 on equal sub-steps.
void TruthSensors::advance(const sim::Segment& s, Channel& c, double to) const {
  const double span = to - c.t_filter;
  if (!(span > 0.0)) return;
  const auto n = static_cast<long>(std::ceil(span / c.h_max));
  const double h = span / static_cast<double>(n);
  const size_t m = c.sections.size();
  std::vector<double> w(m), tzw(m), y(2 * m), k1(2 * m), k2(2 * m), k3(2 * m), k4(2 * m), tmp(2 * m);
  for (size_t k = 0; k < m; ++k) {
    w[k] = c.sections[k].w;
    tzw[k] = c.sections[k].two_zeta_w;
    y[2 * k] = c.sections[k].y;
    y[2 * k + 1] = c.sections[k].dy;
  }
  double u0 = read(&s, c, c.t_filter);
  for (long j = 0; j < n; ++j) {
    const double ta = c.t_filter + static_cast<double>(j) * h;
    const double um = read(&s, c, ta + 0.5 * h), u1 = read(&s, c, j + 1 == n ? to : ta + h);
    cascade_rate(w, tzw, y, u0, k1);
    for (size_t i = 0; i < y.size(); ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
    cascade_rate(w, tzw, tmp, um, k2);
    for (size_t i = 0; i < y.size(); ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
    cascade_rate(w, tzw, tmp, um, k3);
    for (size_t i = 0; i < y.size(); ++i) tmp[i] = y[i] + h * k3[i];
    cascade_rate(w, tzw, tmp, u1, k4);
    for (size_t i = 0; i < y.size(); ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    u0 = u1;
  }
  for (size_t k = 0; k < m; ++k) {
    c.sections[k].y = y[2 * k];
    c.sections[k].dy = y[2 * k + 1];
  }
  c.t_filter = to;
}

void TruthSensors::segment(const sim::Segment& s) {
  if (!started_) {
    // The resting pistol: the first piece's state with q' = 0 (and q'' = 0).
    started_ = true;
    rest_ = s.state(s.t0);
    for (size_t i = 4; i < 8; ++i) rest_[i] = 0.0;
    for (size_t c = 0; c < channels_.size(); ++c) {
      Channel& ch = channels_[c];
      ch.t_filter = s.t0;
      for (auto& sec : ch.sections) {
        sec.y = read(nullptr, ch, s.t0);
        sec.dy = 0.0;
      }
      for (; ch.next < ch.reads.size() && ch.reads[ch.next] < s.t0; ++ch.next)
        values_[c][ch.next] = ch.sections.empty() ? read(nullptr, ch, ch.reads[ch.next]) : filtered(ch);
    }
  }
  for (size_t c = 0; c < channels_.size(); ++c) {
    Channel& ch = channels_[c];
    for (; ch.next < ch.reads.size() && (ch.reads[ch.next] < s.t1 || s.last); ++ch.next) {
      const double t = std::clamp(ch.reads[ch.next], s.t0, s.t1);
      if (ch.sections.empty()) {
        values_[c][ch.next] = read(&s, ch, t);
      } else {
        advance(s, ch, t);
        values_[c][ch.next] = filtered(ch);
      }
    }
    if (!ch.sections.empty() && !s.last) advance(s, ch, s.t1);
  }
}

}  // namespace recoil::analysis
