// The plot module's entry (plot_module.h): the table of the real writers, which this module
// links statically (recoil_plot, recoil_report_pdf) with every symbol but the entry hidden.
#include "report/plot_module.h"

#include "render/plot/writers.h"
#include "report/pdf.h"

namespace recoil::report {
namespace {

constexpr PlotModuleApi kPlotApi{
    .version = kPlotModuleVersion,
    .write_png = &plot::write_png,
    .write_svg = &plot::write_svg,
    .write_pdf = &plot::write_pdf,
    .write_report_pdf = &report::write_pdf,
};

}  // namespace
}  // namespace recoil::report

// The module's one exported symbol.
extern "C" __attribute__((visibility("default"))) const recoil::report::PlotModuleApi* recoil_plot_module() {
  return &recoil::report::kPlotApi;
}
