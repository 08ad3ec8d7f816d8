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
  const bool after_breech = c.tau >= breech_end(p);
#define RECOIL_PHASE(name, ends_at, holds) \
  if (holds) return Phase::name;
#include "model/phases.def"
#undef RECOIL_PHASE
  return std::nullopt;  // unreachable: the rows' conditions cover every state
}

}  // namespace recoil::model
