#include "common/limits.h"

#include "common/error.h"
#include "common/text.h"

namespace recoil {
namespace {
thread_local const char* innermost = nullptr;
}

std::string over_limit(std::string_view limit_name, double limit) {
  const std::string n(limit_name);
  return "more than the limit of " + text::shortest(limit) + " (raise it with --set limits.run." + n +
         "=N or [limits.run] " + n + " = N)";
}

void enforce(std::string_view what, double value, std::string_view noun, std::string_view limit_name, double limit) {
  if (value <= limit) return;  // NaN never gets here: callers pass checked values
  throw InputError(std::string(what) + ": " + text::shortest(value) + (noun.empty() ? "" : " ") + std::string(noun) +
                   ", " + over_limit(limit_name, limit));
}

Building::Building(const char* what) : what_(what), outer_(innermost) { innermost = what_; }
Building::~Building() { innermost = outer_; }
const char* Building::current() { return innermost; }

}  // namespace recoil
