// The program's side of the plot module (plot_module.h): the figure writers and the report PDF
// writer as forwarders through the module's table, loaded on the first call (thread-safe:
// figures are written from several threads).
#include "common/module_loader.h"
#include "render/plot/writers.h"
#include "report/pdf.h"
#include "report/plot_module.h"

namespace recoil {
namespace {

constexpr modules::ModuleSpec kPlotModule{
    .title = "plot module",
    .file = RECOIL_PLOT_MODULE_FILE,
    .install_dir = RECOIL_PLOT_MODULE_INSTALL_DIR,
    .build_path = RECOIL_PLOT_MODULE_BUILD_PATH,
    .env = "RECOIL_PLOT_MODULE",
    .entry = report::kPlotModuleEntry,
    .version = report::kPlotModuleVersion,
    .purpose = "needed to draw figures and PDFs; are libcairo2 and libpango-1.0-0 installed?",
    .target = "recoil_plot_module",
};

const report::PlotModuleApi& plot_module() { return modules::api<report::PlotModuleApi>(kPlotModule); }

}  // namespace

namespace plot {

void write_png(const Figure& fig, const std::string& path, int width_px, int height_px, double scale) {
  plot_module().write_png(fig, path, width_px, height_px, scale);
}

void write_svg(const Figure& fig, const std::string& path, double width_pt, double height_pt) {
  plot_module().write_svg(fig, path, width_pt, height_pt);
}

void write_pdf(const Figure& fig, const std::string& path, double width_pt, double height_pt) {
  plot_module().write_pdf(fig, path, width_pt, height_pt);
}

}  // namespace plot

namespace report {

void write_pdf(const ReportModel& m, const std::string& report_dir, const std::string& pdf_path) {
  plot_module().write_report_pdf(m, report_dir, pdf_path);
}

}  // namespace report
}  // namespace recoil
