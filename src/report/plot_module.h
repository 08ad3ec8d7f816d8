// The interface between the program and the plot module (librecoil_plot_module.so): every
// function that draws with Cairo and Pango, the figure writers of render/plot and the report's
// PDF composer (pdf.cc), built into one shared object that the program loads with dlopen on the
// first figure or PDF it writes (common/module_loader.h). Commands that draw nothing never map
// Cairo, Pango, fontconfig or HarfBuzz.
//
// In the program, plot::write_png / write_svg / write_pdf (render/plot/writers.h) and
// report::write_pdf (report/pdf.h) are forwarders through this table (plot_front.cc, the
// library recoil_plot_front); the module holds the real ones (recoil_plot, recoil_report_pdf)
// and exports only kPlotModuleEntry. Tests that draw directly link those static libraries.
#pragma once
#include <string>

#include "render/plot/spec.h"
#include "report/report_model.h"

namespace recoil::report {

/// Bumped whenever PlotModuleApi or the signatures it points to change.
constexpr int kPlotModuleVersion = 1;

/// What the module exports. Every function throws what its writer documents (OutputError).
struct PlotModuleApi {
  int version;
  void (*write_png)(const plot::Figure& fig, const std::string& path, int width_px, int height_px, double scale);
  void (*write_svg)(const plot::Figure& fig, const std::string& path, double width_pt, double height_pt);
  void (*write_pdf)(const plot::Figure& fig, const std::string& path, double width_pt, double height_pt);
  void (*write_report_pdf)(const ReportModel& m, const std::string& report_dir, const std::string& pdf_path);
};

/// The module's entry point: extern "C" const PlotModuleApi* recoil_plot_module();
constexpr const char* kPlotModuleEntry = "recoil_plot_module";

}  // namespace recoil::report
