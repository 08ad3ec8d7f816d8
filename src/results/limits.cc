#include "results/limits.h"

#include <cmath>
#include <stdexcept>

namespace recoil::results {

std::vector<LimitCheck> check_limits(const Metrics& m, const std::vector<Limit>& limits) {
  std::vector<LimitCheck> out;
  for (const auto& l : limits) {
    const MetricInfo* info = nullptr;
    for (const auto& i : metric_table())
      if (i.name == l.metric) info = &i;
    if (!info) throw std::invalid_argument("limit on an unknown metric '" + l.metric + "'");
    LimitCheck c{l.metric, info->dim, metric_value(m, l.metric), l.limit, l.kind, false};
    if (c.value && std::isfinite(*c.value))
      c.pass = l.kind == LimitKind::Max ? std::abs(*c.value) <= l.limit : *c.value >= l.limit;
    out.push_back(c);
  }
  return out;
}

Assessment assess(const Metrics& m, const std::vector<Limit>& limits, const std::string& error) {
  Assessment a;
  a.limits = check_limits(m, limits);
  a.error = error;
  if (!error.empty()) {
    a.status = Status::FailedRun;
  } else if (!a.limits.empty()) {
    a.status = Status::Pass;
    for (const auto& c : a.limits)
      if (!c.pass) a.status = Status::Fail;
  }
  return a;
}

Assessment assess_failed(const Metrics& m, const std::vector<Limit>& limits, const sim::RunFailure& f) {
  Assessment a = assess(m, limits, f.what());
  a.t_failure = f.t;
  a.x_failure = f.x;
  return a;
}

std::string_view status_name(Status s) {
  switch (s) {
    case Status::Pass:
      return "pass";
    case Status::Fail:
      return "fail";
    case Status::NoLimits:
      return "no_limits";
    case Status::FailedRun:
      return "failed_run";
  }
  return "failed_run";
}

std::string_view kind_name(LimitKind k) { return k == LimitKind::Max ? "max" : "min"; }

std::string_view kind_relation(LimitKind k) { return k == LimitKind::Max ? "<=" : ">="; }

}  // namespace recoil::results
