// plot_demo <directory>: writes a sample of every panel kind (PNG, SVG, PDF) and an A4 page
// composed with draw_on_page, from a damped-sine fake signal. For looking at, not a test.
#include <cairo-pdf.h>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <numbers>
#include <string>

#include "common/error.h"
#include "render/plot/draw.h"
#include "render/plot/writers.h"

namespace plot = recoil::plot;
using recoil::units::Dim;

namespace {

// Fixed-seed noise (docs/architecture.md, "Determinism").
double noise(uint64_t& state) {
  state = state * 6364136223846793005ULL + 1442695040888963407ULL;
  return static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
}

// One channel: simulated damped sine and "measured" samples of it with noise.
plot::XYPanel channel(const std::string& title, const std::string& name, Dim dim, double amp, double freq, double phase,
                      double limit, uint64_t seed) {
  plot::XYPanel p;
  p.title = title;
  p.x = {"t", Dim::Time, {}, {}};
  p.y = {name, dim, {}, {}};
  plot::Series sim{"simulation", {}, {}, plot::SeriesStyle::Line, -1, 1.3, false};
  plot::Series meas{"measured", {}, {}, plot::SeriesStyle::Markers, -1, 0.8, false};
  plot::Series rigid{"rigid-hand model", {}, {}, plot::SeriesStyle::Line, -1, 1.0, true};
  for (int i = 0; i <= 400; ++i) {
    const double t = 20e-3 * i / 400.0;
    const double v = amp * std::exp(-t / 5e-3) * std::sin(2 * std::numbers::pi * freq * t + phase);
    sim.x.push_back(t), sim.y.push_back(v);
    rigid.x.push_back(t),
        rigid.y.push_back(1.15 * amp * std::exp(-t / 8e-3) * std::sin(2 * std::numbers::pi * 0.9 * freq * t + phase));
    if (i % 16 == 0) meas.x.push_back(t), meas.y.push_back(v + 0.06 * amp * noise(seed));
  }
  p.series = {sim, meas, rigid};
  p.markers = {{0.35e-3, "bullet exit"}, {1.1e-3, "unlock"}, {6.2e-3, "slide stop"}, {12.5e-3, "in battery"}};
  p.spans = {{0.0, 0.35e-3, "barrel", -1},
             {0.35e-3, 1.1e-3, "unlock", -1},
             {1.1e-3, 6.2e-3, "recoil", -1},
             {6.2e-3, 12.5e-3, "counter-recoil", -1}};
  if (limit != 0.0) p.ref_lines = {{limit, "design limit"}};
  return p;
}

plot::Figure time_histories() {
  plot::Figure f;
  f.title = "P64 recoil, 9x18 mm, firm grip";
  f.columns = 2;
  f.caption = "Simulation against high-speed-video measurement; shaded: firing-cycle phases.";
  f.panels = {channel("Slide travel", "s", Dim::Length, 30e-3, 60, 0.2, 0.0, 1),
              channel("Muzzle rise", "phi", Dim::Angle, 0.12, 45, 0.0, 0.16, 2),
              channel("Hand force", "F", Dim::Force, 420, 80, 0.5, 450, 3),
              channel("Receiver rate", "omega", Dim::AngVelocity, 25, 50, 1.0, 0.0, 4)};
  return f;
}

plot::Figure gap_map() {
  plot::HeatMapPanel h;
  h.title = "Sim-to-real gap (normalised RMS error)";
  h.rows = {"slide s", "muzzle phi", "hand force F", "receiver rate omega", "frame x"};
  h.columns = {"barrel", "unlock", "recoil", "counter-recoil", "settle"};
  h.values = {{0.02, 0.05, 0.11, 0.18, 0.07},
              {0.04, 0.09, 0.23, 0.41, 0.16},
              {0.12, 0.31, 0.08, 0.12, NAN},
              {0.03, 0.07, 0.19, 0.37, 0.22},
              {0.01, 0.02, 0.05, 0.09, 0.04}};
  h.value_name = "gap";
  plot::Figure f;
  f.title = "Gap map: channel x phase";
  f.panels = {h};
  return f;
}

plot::Figure tornado() {
  plot::BarPanel b;
  b.title = "Sensitivity of peak muzzle rise (+/-20 % per parameter)";
  b.value = {"delta phi_max", Dim::Angle, {}, {}};
  const double deg = std::numbers::pi / 180;
  b.rows = {{"recoil spring k_s", 0.9 * deg, -0.7 * deg},
            {"slide mass m_s", -0.6 * deg, 0.5 * deg},
            {"hand stiffness k_hphi", 0.5 * deg, -0.35 * deg},
            {"bore height h", -0.3 * deg, 0.32 * deg},
            {"hammer spring", 0.05 * deg, 0.12 * deg}};
  plot::Figure f;
  f.panels = {b};
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: plot_demo <output directory>\n";
    return 2;
  }
  const std::string dir = argv[1];
  try {
    const plot::Figure th = time_histories(), gap = gap_map(), bars = tornado();
    // 170 mm wide at 2x: 482 pt -> 964 px.
    plot::write_png(th, dir + "/time_histories.png", 964, 680, 2.0);
    plot::write_pdf(th, dir + "/time_histories.pdf", 482, 340);
    plot::write_svg(th, dir + "/time_histories.svg", 482, 340);
    plot::write_png(gap, dir + "/gap_map.png", 964, 440, 2.0);
    plot::write_pdf(gap, dir + "/gap_map.pdf", 482, 220);
    plot::write_png(bars, dir + "/tornado.png", 964, 400, 2.0);
    plot::write_pdf(bars, dir + "/tornado.pdf", 482, 200);

    // An A4 page as a report composer would make it.
    const std::string page_path = dir + "/page.pdf";
    cairo_surface_t* page = cairo_pdf_surface_create(page_path.c_str(), 595, 842);
    cairo_t* cr = cairo_create(page);
    plot::draw_on_page(cr, th, 56, 60, 482, 340);
    plot::draw_on_page(cr, gap, 56, 420, 482, 200);
    plot::draw_on_page(cr, bars, 56, 630, 241, 160);
    cairo_show_page(cr);
    cairo_destroy(cr);
    cairo_surface_finish(page);
    const cairo_status_t st = cairo_surface_status(page);
    cairo_surface_destroy(page);
    if (st != CAIRO_STATUS_SUCCESS)
      throw recoil::OutputError("cannot write PDF '" + page_path + "': " + cairo_status_to_string(st));
  } catch (const recoil::OutputError& e) {
    std::cerr << "plot_demo: " << e.what() << "\n";
    return 4;
  }
  std::cout << "wrote figures to " << dir << "\n";
  return 0;
}
