#include "model/effects.h"

#include <algorithm>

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

}  // namespace recoil::model
