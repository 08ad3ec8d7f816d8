#include "common/budget_clock.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

#include "common/error.h"

namespace recoil::budget {
namespace {

// Seconds per evaluation of RECOIL_BUDGET_CLOCK=evaluations:<S>; -1 without it (the wall clock).
double from_environment() {
  const char* v = std::getenv("RECOIL_BUDGET_CLOCK");
  if (!v || !*v) return -1.0;
  constexpr const char* kPrefix = "evaluations:";
  char* end = nullptr;
  const double x =
      std::strncmp(v, kPrefix, std::strlen(kPrefix)) == 0 ? std::strtod(v + std::strlen(kPrefix), &end) : -1.0;
  if (!end || *end != '\0' || !(x >= 0.0) || x > 1e6)
    throw InputError(std::string("RECOIL_BUDGET_CLOCK: expected evaluations:<seconds per evaluation> (>= 0), got '") +
                     std::string(v).substr(0, 40) + "'");
  return x;
}

std::once_flag environment_read;
std::atomic<double> per_evaluation{-1.0};  // < 0: the wall clock
std::atomic<long long> evaluations{0};

// Seconds per evaluation, or < 0 for the wall clock. The environment is read once (a bad value
// throws InputError at every call until then).
double seconds_per_evaluation() {
  std::call_once(environment_read, [] { per_evaluation = from_environment(); });
  return per_evaluation.load(std::memory_order_relaxed);
}

}  // namespace

Clock::time_point now() {
  const double s = seconds_per_evaluation();
  if (s < 0.0) return Clock::now();
  return Clock::time_point{} + std::chrono::duration_cast<Clock::duration>(
                                   std::chrono::duration<double>(s * static_cast<double>(evaluations.load())));
}

void evaluation_done() {
  if (seconds_per_evaluation() >= 0.0) ++evaluations;
}

void set_evaluation_clock(std::optional<double> s) {
  seconds_per_evaluation();  // the environment first, so it never overrides this later
  per_evaluation = s && *s >= 0.0 ? *s : -1.0;
}

Clock::time_point after(Clock::time_point start, double seconds) {
  return start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(now() - start).count(); }

}  // namespace recoil::budget
