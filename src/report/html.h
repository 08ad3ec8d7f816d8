// HTML writer of the report model: templates/report.html.mustache through the logic-less
// mustache engine (libkainjow-mustache-dev), every text value escaped by the engine.
#pragma once
#include <string>

#include "report/report_model.h"

namespace recoil::report {

/// The report as one HTML document (links relative to the report directory).
/// `version` and `footer` fill the page footer. Throws OutputError if the template fails.
std::string render_html(const ReportModel& m, const std::string& version);

}  // namespace recoil::report
