// The clock of the time budgets (`calibrate --budget`, `diagnose --budget`, the fits' deadlines).
//
// By default it is the wall clock (std::chrono::steady_clock). With the hidden test hook
// RECOIL_BUDGET_CLOCK=evaluations:<S> in the environment it is a count of model evaluations,
// each advancing it by S seconds (S >= 0; 0: the budget is never spent), so a test says after
// how many evaluations a budget runs out, whatever the machine's speed or load. The wall times
// written to the outputs (wall_time_s) always come from the wall clock.
#pragma once
#include <chrono>
#include <optional>

namespace recoil::budget {

using Clock = std::chrono::steady_clock;

/// Now on the budget clock.
Clock::time_point now();

/// One model evaluation done (a fit's residuals of one file): advances the evaluation clock;
/// nothing on the wall clock. Thread-safe.
void evaluation_done();

/// The same switch from inside a process (the library's tests): `seconds_per_evaluation` S >= 0
/// makes the clock count evaluations at S seconds each (from the evaluations done so far, so a
/// start taken before the switch is not comparable); nullopt: the wall clock again.
void set_evaluation_clock(std::optional<double> seconds_per_evaluation);

/// `start` plus `seconds` on the budget clock.
Clock::time_point after(Clock::time_point start, double seconds);

/// Seconds on the budget clock from `start` to now.
double seconds_since(Clock::time_point start);

}  // namespace recoil::budget
