#include "config/config.h"
#include "model/effect_library.h"

namespace recoil::config {

// The nominal model plus every [effects.<name>] the configuration switches on, in the order given.
model::Model build_model(const Config& c) {
  model::Model m{c.params, {}};
  for (const auto& e : c.effects) m.effects.push_back(model::make_effect(e.name, e.params));
  return m;
}

}  // namespace recoil::config
