// Design limits as data and as a gate (summary.json "limits" and "status", the JUnit file):
// each limit of a configuration checked against the run's metrics, and the run's status.
// The one place where "does this design meet its limits" is decided; the report, summary.json,
// the JUnit file, comparison.json and `--fail-on-limit` all read these checks.
#pragma once
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/units.h"
#include "results/metrics.h"

namespace recoil::results {

/// Which side of the limit is allowed: kMax, |value| <= limit; kMin, value >= limit.
enum class LimitKind { Max, Min };

/// A design limit on a metric of metric_table() (SI, in the metric's dimension).
struct Limit {
  std::string metric;
  double limit = 0.0;
  LimitKind kind = LimitKind::Max;
};

/// One limit checked against a run. A metric without a value (e.g. t_battery of a slide that
/// never returns to battery) fails its limit: the design cannot be shown to meet it.
struct LimitCheck {
  std::string metric;
  units::Dim dim = units::Dim::None;
  std::optional<double> value;  ///< the run's metric (SI); empty when undefined
  double limit = 0.0;           ///< (SI)
  LimitKind kind = LimitKind::Max;
  bool pass = false;
};

/// The outcome of a run: summary.json "status".
enum class Status { Pass, Fail, NoLimits, FailedRun };

/// A run's checks, its status and, for a failed run, the error.
struct Assessment {
  std::vector<LimitCheck> limits;
  Status status = Status::NoLimits;
  std::string error;                  ///< the simulation error of a failed run ("" otherwise)
  std::optional<double> t_failure{};  ///< when a failed run stopped (s)
  sim::State x_failure{};             ///< its state there (SI)
};

/// Every limit checked against `m`, in the order given. Throws std::invalid_argument for a
/// metric that is not in metric_table() (the configuration layer checks names first).
std::vector<LimitCheck> check_limits(const Metrics& m, const std::vector<Limit>& limits);

/// The assessment of a run: failed_run when `error` is not empty, else fail when any limit
/// fails, pass when all hold, no_limits when there are none.
Assessment assess(const Metrics& m, const std::vector<Limit>& limits, const std::string& error = "");

/// The same for a run that failed with `f` (status failed_run, its error, time and state).
Assessment assess_failed(const Metrics& m, const std::vector<Limit>& limits, const sim::RunFailure& f);

/// "pass", "fail", "no_limits", "failed_run".
std::string_view status_name(Status s);

/// "max", "min".
std::string_view kind_name(LimitKind k);

/// "<=" or ">=".
std::string_view kind_relation(LimitKind k);

}  // namespace recoil::results
