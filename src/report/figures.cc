#include "report/figures.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace recoil::report {

Figure make_figure(const std::string& id, const std::string& title, const std::string& caption, plot::Figure spec,
                   double aspect) {
  return Figure{id, title, caption, std::move(spec), aspect, "plots/" + id + ".png"};
}

size_t grid_rows(const plot::Figure& f) {
  const size_t columns = static_cast<size_t>(std::max(1, f.columns));
  return (f.panels.size() + columns - 1) / columns;
}

plot::HeatMapPanel heat_map(std::string title, std::vector<std::string> rows, std::vector<std::string> columns,
                            const HeatMapScale& scale) {
  plot::HeatMapPanel h;
  h.title = std::move(title);
  h.values.assign(rows.size(), std::vector<double>(columns.size(), NAN));
  h.rows = std::move(rows);
  h.columns = std::move(columns);
  h.value_name = scale.value_name;
  h.scale = scale.colors;
  h.min = scale.min;
  h.max = scale.max;
  h.decimals = scale.decimals;
  return h;
}

bool set_cell(plot::HeatMapPanel& h, const std::vector<std::string>& row_keys,
              const std::vector<std::string>& column_keys, std::string_view row, std::string_view column,
              double value) {
  const auto r = static_cast<size_t>(std::find(row_keys.begin(), row_keys.end(), row) - row_keys.begin());
  const auto k = static_cast<size_t>(std::find(column_keys.begin(), column_keys.end(), column) - column_keys.begin());
  if (r >= h.values.size() || k >= h.values[r].size()) return false;
  h.values[r][k] = value;
  return true;
}

double heat_map_aspect(size_t rows, size_t panels) {
  const double panel_pt = 60.0 + 26.0 * static_cast<double>(std::max<size_t>(1, rows));
  return std::min(1.2, static_cast<double>(std::max<size_t>(1, panels)) * panel_pt / 482.0);
}

}  // namespace recoil::report
