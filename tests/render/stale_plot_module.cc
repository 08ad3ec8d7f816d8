// A plot module of another version (for PlotModule.AModuleOfAnotherVersionIsRejectedAsStale):
// the right entry point, a table whose version is not the program's.
#include "report/plot_module.h"

namespace {
constexpr recoil::report::PlotModuleApi kStale{.version = recoil::report::kPlotModuleVersion + 1,
                                               .write_png = nullptr,
                                               .write_svg = nullptr,
                                               .write_pdf = nullptr,
                                               .write_report_pdf = nullptr};
}  // namespace

extern "C" __attribute__((visibility("default"))) const recoil::report::PlotModuleApi* recoil_plot_module() {
  return &kStale;
}
