#include "common/limits.h"

#include <exception>

#include "common/error.h"
#include "common/text.h"

namespace recoil {
namespace {
thread_local const char* innermost = nullptr;
thread_local const char* unwound = nullptr;  // innermost scope an exception left
}  // namespace

std::string limit_option(std::string_view limit_name) {
  std::string o = "--" + std::string(limit_name);
  for (auto& c : o)
    if (c == '_') c = '-';
  return o;
}

std::string over_limit(std::string_view limit_name, double limit) {
  const std::string n(limit_name);
  return "more than the limit of " + text::shortest(limit) + " (raise it with " + limit_option(n) +
         " N, --set limits.run." + n + "=N or [limits.run] " + n + " = N)";
}

void enforce(std::string_view what, double value, std::string_view noun, std::string_view limit_name, double limit) {
  if (value <= limit) return;  // NaN never gets here: callers pass checked values
  throw InputError(std::string(what) + ": " + text::shortest(value) + (noun.empty() ? "" : " ") + std::string(noun) +
                   ", " + over_limit(limit_name, limit));
}

Building::Building(const char* what) : what_(what), outer_(innermost), exceptions_(std::uncaught_exceptions()) {
  if (!outer_) unwound = nullptr;  // a new outermost scope: forget what an earlier, handled exception left
  innermost = what_;
}
Building::~Building() {
  if (std::uncaught_exceptions() > exceptions_ && !unwound) unwound = what_;
  innermost = outer_;
}
const char* Building::current() { return innermost; }
const char* Building::failed() { return unwound ? unwound : innermost; }

}  // namespace recoil
