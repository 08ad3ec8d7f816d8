#include "common/budget_clock.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include "common/error.h"

namespace recoil::budget {
namespace {

// Seconds per evaluation of RECOIL_BUDGET_CLOCK=evaluations:<S>, or none (the wall clock).
std::optional<double> evaluation_seconds() {
  static const std::optional<double> s = []() -> std::optional<double> {
    const char* v = std::getenv("RECOIL_BUDGET_CLOCK");
    if (!v || !*v) return std::nullopt;
    constexpr const char* kPrefix = "evaluations:";
    char* end = nullptr;
    const double x = std::strncmp(v, kPrefix, std::strlen(kPrefix)) == 0
                         ? std::strtod(v + std::strlen(kPrefix), &end)
                         : -1.0;
    if (!end || *end != '\0' || !(x >= 0.0) || x > 1e6)
      throw InputError(std::string("RECOIL_BUDGET_CLOCK: expected evaluations:<seconds per evaluation> (>= 0), got '") +
                       std::string(v).substr(0, 40) + "'");
    return x;
  }();
  return s;
}

std::atomic<long long> evaluations{0};

}  // namespace

Clock::time_point now() {
  const auto s = evaluation_seconds();
  if (!s) return Clock::now();
  return Clock::time_point{} + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(*s * static_cast<double>(evaluations.load())));
}

void evaluation_done() {
  if (evaluation_seconds()) ++evaluations;
}

Clock::time_point after(Clock::time_point start, double seconds) {
  return start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(now() - start).count(); }

}  // namespace recoil::budget
