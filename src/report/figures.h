// Figure helpers shared by the report builders (engineering report, diagnosis, Monte Carlo):
// a figure block and the heat maps (diagnosis gap and force maps, Monte Carlo rank correlations).
// Pure: makes plot specs, writes nothing.
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "render/plot/spec.h"
#include "report/report_model.h"

namespace recoil::report {

/// A figure block whose PNG is plots/<id>.png; `aspect` is its height / width.
Figure make_figure(const std::string& id, const std::string& title, const std::string& caption, plot::Figure spec,
                   double aspect);

/// The rows of `f`'s grid of panels (`columns` to a row, filled row by row).
size_t grid_rows(const plot::Figure& f);

/// How a heat map colours and prints its cells.
struct HeatMapScale {
  plot::ColorScale colors = plot::ColorScale::Sequential;
  double min = 0.0,
         max = 1.0;  ///< colour-scale limits (SI); beyond them the colour saturates, the cell prints the value
  int decimals = 2;  ///< digits after the point in the cells
  std::string value_name = {};  ///< the colour bar's label ("" none)
};

/// A heat map of rows x columns cells, every cell NaN (drawn as a dash: no data) until set.
plot::HeatMapPanel heat_map(std::string title, std::vector<std::string> rows, std::vector<std::string> columns,
                            const HeatMapScale& scale);

/// Sets the cell of `row` and `column`, found by position in `row_keys` and `column_keys` (the
/// panel's labels may differ from the keys: a phase and its label). A key not in its list sets
/// nothing; returns whether the cell was set.
bool set_cell(plot::HeatMapPanel& h, const std::vector<std::string>& row_keys,
              const std::vector<std::string>& column_keys, std::string_view row, std::string_view column, double value);

/// The aspect (height / width at the PDF's 482 pt text width) of a figure of `panels` heat maps
/// of `rows` rows each, one above the other: title, column labels and 26 pt per row.
double heat_map_aspect(size_t rows, size_t panels = 1);

}  // namespace recoil::report
