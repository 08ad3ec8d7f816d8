// Builds the report model of a Monte Carlo study (recoil montecarlo / merge, docs/montecarlo.md):
// the answer in one paragraph (percentiles of the main metrics with intervals, the probability
// of a limit failing), the inputs and their sampled spread, the limits, histograms, empirical
// CDFs with the limits marked, the rank correlations (heat map) and the input-metric scatter of
// the strongest correlations. Pure: formats numbers and makes plot specs; html.h and pdf.h write it.
#pragma once
#include <string>
#include <vector>

#include "analysis/montecarlo.h"
#include "report/report_model.h"

namespace recoil::report {

struct MonteCarloInfo {
  std::string name, title, config, config_hash, version, command;
  int shots = 1;
  std::vector<config::Limit> limits;
};

/// The metrics the report discusses first (answer, histograms, CDFs), in order.
const std::vector<std::string>& montecarlo_main_metrics();

ReportModel build_montecarlo_report(const analysis::mc::Design& d, const analysis::mc::Summary& s,
                                    const MonteCarloInfo& info);

}  // namespace recoil::report
