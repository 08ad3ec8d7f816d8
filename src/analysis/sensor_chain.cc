#include "analysis/sensor_chain.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "common/error.h"
#include "common/text.h"

namespace recoil::analysis {
namespace {

// 4-point Gauss-Legendre rule on [0, 1].
constexpr double kG1 = 0.8611363115940526, kG2 = 0.3399810435848563;
// Sub-steps of a filter faster than 2 / kMinSubStep are this long (s): the input's cubic over
// it is then integrated exactly against the mode's kernel.
constexpr double kMinSubStep = 1e-5;
constexpr std::array<double, 4> kWeights{0.5 * 0.3478548451374538, 0.5 * 0.6521451548625461, 0.5 * 0.6521451548625461,
                                         0.5 * 0.3478548451374538};

// The Lagrange basis of the nodes as polynomials: basis[i][k] is the coefficient of s^k in the
// cubic that is 1 at node i and 0 at the others.
std::array<std::array<double, 4>, 4> lagrange_basis(const std::array<double, 4>& c) {
  std::array<std::array<double, 4>, 4> out{};
  for (size_t i = 0; i < 4; ++i) {
    std::array<double, 4> poly{1.0, 0.0, 0.0, 0.0};  // prod_{j != i} (s - c_j) / (c_i - c_j)
    size_t degree = 0;
    for (size_t j = 0; j < 4; ++j) {
      if (j == i) continue;
      const double d = c[i] - c[j];
      for (size_t k = ++degree; k > 0; --k) poly[k] = (poly[k - 1] - c[j] * poly[k]) / d;
      poly[0] = -c[j] * poly[0] / d;
    }
    out[i] = poly;
  }
  return out;
}

// m_k = int_0^1 e^{z (1 - s)} s^k ds = k! phi_{k+1}(z), k = 0..3 (the phi functions of
// exponential integrators, phi_{j+1} = (phi_j - 1 / j!) / z from phi_0 = e^z; used for |z| > 2,
// where the recurrence loses at most a factor 2 per step).
std::array<std::complex<double>, 4> exponential_moments(std::complex<double> z) {
  std::array<std::complex<double>, 5> phi{};
  phi[0] = std::exp(z);
  double fact = 1.0;  // j!
  for (size_t j = 0; j < 4; ++j) {
    phi[j + 1] = (phi[j] - 1.0 / fact) / z;
    fact *= static_cast<double>(j) + 1.0;
  }
  return {phi[1], phi[2], 2.0 * phi[3], 6.0 * phi[4]};
}

}  // namespace

const std::array<double, 4> LowPass::kNodes{0.5 - 0.5 * kG1, 0.5 - 0.5 * kG2, 0.5 + 0.5 * kG2, 0.5 + 0.5 * kG1};

LowPass LowPass::butterworth(double cutoff, int order) {
  LowPass f;
  if (!(cutoff > 0.0) || order < 1) return f;
  const double w = 2.0 * std::numbers::pi * cutoff;
  std::vector<std::complex<double>> poles;
  for (int k = 0; k < order; ++k)
    poles.push_back(std::polar(w, std::numbers::pi * (2.0 * k + order + 1.0) / (2.0 * order)));
  f.add_poles(std::move(poles));
  return f;
}

LowPass LowPass::then_lag(double tau) const {
  if (!(tau > 0.0)) return *this;
  LowPass f;
  std::vector<std::complex<double>> poles = poles_;
  poles.emplace_back(-1.0 / tau, 0.0);
  f.add_poles(std::move(poles));
  return f;
}

void LowPass::add_poles(std::vector<std::complex<double>> poles) {
  // A pole within 1e-12 of its magnitude of the real axis is real (the polar form's rounding).
  for (auto& p : poles)
    if (std::abs(p.imag()) < 1e-12 * std::abs(p)) p = {p.real(), 0.0};
  std::complex<double> gain = 1.0;
  for (const auto& p : poles) gain *= -p;
  for (size_t k = 0; k < poles.size(); ++k) {
    if (poles[k].imag() < 0.0) continue;  // its conjugate carries the pair
    std::complex<double> den = 1.0;
    for (size_t j = 0; j < poles.size(); ++j) {
      if (j == k) continue;
      if (std::abs(poles[k] - poles[j]) < 1e-6 * std::abs(poles[k]))
        throw InputError("a first-order lag at the cutoff of an odd-order low-pass (a repeated pole at " +
                         text::shortest(std::abs(poles[k]) / (2.0 * std::numbers::pi)) +
                         " Hz) is not supported: move the lag or the cutoff");
      den *= poles[k] - poles[j];
    }
    modes_.push_back({poles[k], gain / den, 0.0, poles[k].imag() > 0.0 ? 2.0 : 1.0});
  }
  poles_ = std::move(poles);
  e_.assign(modes_.size(), {});
  h_cached_ = -1.0;
}

double LowPass::fastest() const {
  double m = 0.0;
  for (const auto& md : modes_) m = std::max(m, std::abs(md.p));
  return m;
}

void LowPass::settle(double u) {
  for (auto& md : modes_) md.z = md.r * u / -md.p;
}

void LowPass::step(double h, const std::array<double, 4>& u) {
  if (h != h_cached_) {
    static const auto basis = lagrange_basis(kNodes);
    for (size_t k = 0; k < modes_.size(); ++k) {
      const std::complex<double> z = modes_[k].p * h;
      e_[k][0] = std::exp(z);
      if (std::abs(z) <= 2.0) {
        // Gauss-Legendre on the whole integrand e^{p (h - t)} u(t).
        for (size_t i = 0; i < 4; ++i) e_[k][i + 1] = modes_[k].r * (h * kWeights[i]) * std::exp(z * (1.0 - kNodes[i]));
      } else {
        // A step long against the mode: the kernel integrated exactly against the cubic through
        // the nodes' values (exact for a cubic input however fast the mode).
        const auto m = exponential_moments(z);
        for (size_t i = 0; i < 4; ++i) {
          std::complex<double> w = 0.0;
          for (size_t j = 0; j < 4; ++j) w += basis[i][j] * m[j];
          e_[k][i + 1] = modes_[k].r * h * w;
        }
      }
    }
    h_cached_ = h;
  }
  for (size_t k = 0; k < modes_.size(); ++k) {
    const auto& e = e_[k];
    modes_[k].z = e[0] * modes_[k].z + e[1] * u[0] + e[2] * u[1] + e[3] * u[2] + e[4] * u[3];
  }
}

double LowPass::output() const {
  double y = 0.0;
  for (const auto& md : modes_) y += md.weight * md.z.real();
  return y;
}

LowPass sensor_filter(const config::SensorSpec& s) { return LowPass::butterworth(s.lowpass, s.order); }

SensorChain::SensorChain(const model::Params& p, std::vector<Reading> readings) : p_(p) {
  for (auto& r : readings) {
    values_.emplace_back(r.times.size(), std::numeric_limits<double>::quiet_NaN());
    channels_.push_back({std::move(r)});
  }
}

double SensorChain::channel_at(const sim::Segment& s, const Channel& c, double t) const {
  const sim::State x = s.state(t);
  model::Kinematics k = kinematics(x);
  if (c.r.probe.row->needs == model::Needs::Accelerometer) {
    const auto a = s.accel(x, t);
    k.qdd = {a[0], a[1], a[2], a[3]};
  }
  const double v = channel_value(p_, k, c.r.probe);
  return c.r.term ? v + c.r.term(t) : v;
}

// At the first piece: the resting pistol (its state at t0 with q' = q'' = 0), readings before it,
// and the filters settled there.
void SensorChain::start(const sim::Segment& s) {
  started_ = true;
  rest_ = s.state(s.t0);
  for (size_t i = 4; i < 8; ++i) rest_[i] = 0.0;
  const model::Kinematics k = kinematics(rest_);
  for (size_t c = 0; c < channels_.size(); ++c) {
    Channel& ch = channels_[c];
    const double v = channel_value(p_, k, ch.r.probe);
    auto at = [&](double t) { return ch.r.term ? v + ch.r.term(t) : v; };
    ch.tf = s.t0;
    ch.r.filter.settle(at(s.t0));
    for (; ch.next < ch.r.times.size() && ch.r.times[ch.next] < s.t0; ++ch.next)
      values_[c][ch.next] = ch.r.filter.empty() ? at(ch.r.times[ch.next]) : ch.r.filter.output();
  }
}

// The filter of `c` from c.tf to `to` (inside s), on sub-steps of at most 2 / max |p_k| (and
// kMinSubStep for faster filters).
void SensorChain::advance(const sim::Segment& s, Channel& c, double to) const {
  const double span = to - c.tf;
  if (!(span > 0.0)) return;
  const double h_max = std::max(2.0 / c.r.filter.fastest(), kMinSubStep);
  const auto n = static_cast<long>(std::ceil(span / h_max));
  const double h = span / static_cast<double>(n);
  for (long j = 0; j < n; ++j) {
    const double ta = c.tf + static_cast<double>(j) * h;
    std::array<double, 4> u{};
    for (size_t i = 0; i < 4; ++i) u[i] = channel_at(s, c, ta + LowPass::kNodes[i] * h);
    c.r.filter.step(h, u);
  }
  c.tf = to;
}

void SensorChain::segment(const sim::Segment& s) {
  if (!started_) start(s);
  for (size_t c = 0; c < channels_.size(); ++c) {
    Channel& ch = channels_[c];
    const auto& times = ch.r.times;
    for (; ch.next < times.size() && (times[ch.next] < s.t1 || s.last); ++ch.next) {
      const double t = std::clamp(times[ch.next], s.t0, s.t1);
      if (ch.r.filter.empty()) {
        values_[c][ch.next] = channel_at(s, ch, t);
      } else {
        advance(s, ch, t);
        values_[c][ch.next] = ch.r.filter.output();
      }
    }
    if (!ch.r.filter.empty() && !s.last) advance(s, ch, s.t1);
  }
}

}  // namespace recoil::analysis
