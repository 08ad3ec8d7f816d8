#include "model/effects.h"

#include <algorithm>

#include "model/breech.h"

namespace recoil::model {

Vec4 Model::extra_force(const Vec4& q, const Vec4& qd, const EffectContext& c) const {
  Vec4 f = Vec4::Zero();
  for (const auto& e : effects) f += e->force(params, q, qd, c);
  return f;
}

double Model::lock_restitution() const {
  double e = 0.0;
  for (const auto& eff : effects) e = std::max(e, eff->lock_restitution());
  return e;
}

std::optional<Phase> phase_of(const Params& p, const EffectContext& c) {
  if (c.tau < 0.0) return std::nullopt;
  if (c.tau < breech_end(p)) return Phase::breech;
  if (!c.slide_free) return Phase::recovery;  // locked
  if (c.regions.backstop) return Phase::backstop;
  if (!c.counter_recoil) return Phase::free_recoil;
  if (c.regions.front) return Phase::battery;
  return Phase::counter_recoil;
}

}  // namespace recoil::model
