#include "config/measurement.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>

#include "common/error.h"
#include "common/text.h"
#include "config/input_file.h"
#include "config/schema.h"

namespace recoil::config {
namespace {

// A cell or value quoted in a message: its first few characters (text::echo), never a file's line.
std::string clip(std::string_view s) { return text::echo(text::trim(s)); }
std::string echo_quoted(std::string_view s) { return "'" + clip(s) + "'"; }
std::string echo_dquoted(std::string_view s) { return "\"" + clip(s) + "\""; }

constexpr std::string_view kMetadataKeys =
    "set, note, sigma.<channel>, marker.<name>, acc.<name>, rate.<channel>, lowpass.<channel>, delay.<channel>, "
    "separator, decimal";

std::string known_channels() { return "t, " + model::channel_list(); }

// Words of a declaration value: comma-separated if it has a comma, else white-space-separated.
std::vector<std::string_view> words(std::string_view s) {
  if (s.find(',') != std::string_view::npos) return text::split(s, ',');
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    const size_t b = i;
    while (i < s.size() && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    if (i > b) out.push_back(s.substr(b, i - b));
  }
  return out;
}

class MetadataReader {
 public:
  MetadataReader(Measurement& m, std::vector<Problem>& out, char& separator, char& decimal)
      : m_(m), out_(out), separator_(separator), decimal_(decimal) {}

  int separator_line() const { return separator_line_; }
  int decimal_line() const { return decimal_line_; }

  // One "# key: value" line of the metadata block.
  void read(std::string_view body, int line_no) {
    at_ = m_.name + ":" + std::to_string(line_no) + ": ";
    line_ = line_no;
    const size_t colon = body.find(':');
    if (colon == std::string_view::npos) {
      problem("expected a metadata line '# key: value' (keys: " + std::string(kMetadataKeys) + "), got " +
              echo_quoted(body));
      return;
    }
    const std::string_view key = text::trim(body.substr(0, colon));
    const std::string_view value = text::trim(body.substr(colon + 1));
    if (key == "note") {
      m_.notes.emplace_back(value);
    } else if (key == "set") {
      read_set(value);
    } else if (key == "separator") {
      read_separator(value);
    } else if (key == "decimal") {
      read_decimal(value);
    } else if (key.starts_with("sigma.")) {
      read_sigma(key, value);
    } else if (key.starts_with("marker.") || key.starts_with("acc.")) {
      read_point(key, value);
    } else if (key.starts_with("rate.") || key.starts_with("lowpass.") || key.starts_with("delay.")) {
      read_sensor(key, value);
    } else {
      std::vector<std::string> keys{"set", "note", "separator", "decimal"};
      for (const auto& n : model::channel_names()) keys.push_back("sigma." + n);
      problem("unknown metadata key " + echo_quoted(key) + text::did_you_mean(key, keys) +
              " (keys: " + std::string(kMetadataKeys) + ")");
    }
  }

 private:
  void problem(const std::string& text) { out_.push_back({line_, at_ + text}); }

  // The channel of a "<what>.<channel>" key, or nullopt after a problem.
  std::optional<model::ChannelRef> channel_of(std::string_view key, std::string_view what) {
    const std::string_view name = key.substr(what.size() + 1);
    auto ref = model::find_channel(name);
    if (!ref)
      problem(std::string(what) + ": unknown channel " + echo_quoted(name) +
              text::did_you_mean(name, model::channel_names()) + " (channels: " + model::channel_list() + ")");
    return ref;
  }

  void read_set(std::string_view value) {
    // Only the key is checked here; its value is validated with the experiment's configuration.
    const size_t eq = value.find('=');
    const std::string_view path = text::trim(value.substr(0, eq));
    const size_t dot = path.rfind('.');
    if (eq == std::string_view::npos || dot == std::string_view::npos) {
      problem("set: expected 'section.key=value', got " + echo_quoted(value));
      return;
    }
    if (!find_key(path.substr(0, dot), path.substr(dot + 1))) {
      std::vector<std::string> keys;
      for (const auto& k : schema()) keys.push_back(k.path());
      problem("set: unknown key " + echo_quoted(path) + text::did_you_mean(path, keys));
      return;
    }
    m_.sets.push_back(std::string(path) + "=" + std::string(text::trim(value.substr(eq + 1))));
    m_.set_lines.push_back(line_);
  }

  void read_separator(std::string_view value) {
    if (value == "," || value == "comma")
      separator_ = ',';
    else if (value == ";" || value == "semicolon")
      separator_ = ';';
    else if (value == "tab" || value == "\\t")
      separator_ = '\t';
    else
      problem("separator: expected ',', ';' or tab, got " + echo_quoted(value));
    separator_line_ = line_;
  }

  // "# decimal: ," (spreadsheet exports of locales that write 0,0012) or "# decimal: .".
  void read_decimal(std::string_view value) {
    if (value == "," || value == "comma")
      decimal_ = ',';
    else if (value == "." || value == "point")
      decimal_ = '.';
    else
      problem("decimal: expected '.' or ',', got " + echo_quoted(value));
    decimal_line_ = line_;
  }

  void read_sigma(std::string_view key, std::string_view value) {
    const auto ref = channel_of(key, "sigma");
    if (!ref) return;
    std::string why;
    const auto v = units::to_si(value, ref->row->dim, &why);
    const std::string name(key.substr(6));
    if (!v)
      problem(std::string(key) + ": " + why + ", got " + echo_quoted(value));
    else if (!(*v > 0.0))
      problem(std::string(key) + ": must be > 0, got " + echo_quoted(value));
    else if (!m_.sigma.emplace(name, *v).second)
      problem(std::string(key) + ": given twice");
  }

  // "# marker.<name>: receiver|slide u v" and "# acc.<name>: ...".
  void read_point(std::string_view key, std::string_view value) {
    const bool marker = key.starts_with("marker.");
    const std::string name(key.substr(marker ? 7 : 4));
    const std::string probe = std::string(marker ? "marker." : "acc.") + name + (marker ? ".x" : ".u");
    if (!model::find_channel(probe)) {
      problem(std::string(key) + ": a sensor name is letters, digits, '_' or '-', got " + echo_quoted(name));
      return;
    }
    std::string why;
    const auto pt = parse_sensor_point(value, &why);
    if (!pt) {
      problem(std::string(key) + ": " + why + ", got " + echo_quoted(value));
      return;
    }
    auto& points = marker ? m_.markers : m_.accelerometers;
    if (!points.emplace(name, *pt).second) problem(std::string(key) + ": given twice");
  }

  // "# rate.<channel>: 5 kHz", "# lowpass.<channel>: 2 kHz, order 2", "# delay.<channel>: 20 us".
  void read_sensor(std::string_view key, std::string_view value) {
    const std::string_view what = key.substr(0, key.find('.'));
    const auto ref = channel_of(key, what);
    if (!ref) return;
    SensorSpec& s = m_.sensors[std::string(key.substr(what.size() + 1))];
    std::string why;
    if (what == "delay") {
      const auto v = units::to_si(value, units::Dim::Time, &why);
      if (!v || !(*v >= 0.0) || *v > 0.1)
        problem(std::string(key) + ": " + (v ? "must be in [0, 0.1] s" : why) + ", got " + echo_quoted(value));
      else
        s.delay = *v;
      return;
    }
    std::string_view f = value;
    if (what == "lowpass") {
      const size_t order_at = value.find("order");
      if (order_at != std::string_view::npos) {
        f = text::trim(value.substr(0, order_at));
        if (f.ends_with(',')) f = text::trim(f.substr(0, f.size() - 1));
        const std::string_view n = text::trim(value.substr(order_at + 5));
        int order = 0;
        const auto [ptr, ec] = std::from_chars(n.data(), n.data() + n.size(), order);
        if (ec != std::errc() || ptr != n.data() + n.size() || order < 1 || order > 8) {
          problem(std::string(key) + ": order: expected an integer in [1, 8], got " + echo_quoted(n));
          return;
        }
        s.order = order;
      }
    }
    const auto v = units::to_si(f, units::Dim::Frequency, &why);
    if (!v || !(*v > 0.0)) {
      problem(std::string(key) + ": " + (v ? "must be > 0 Hz" : why) + ", got " + echo_quoted(value));
      return;
    }
    (what == "rate" ? s.rate : s.lowpass) = *v;
  }

  Measurement& m_;
  std::vector<Problem>& out_;
  char& separator_;
  char& decimal_;
  int separator_line_ = 0, decimal_line_ = 0;
  std::string at_;
  int line_ = 0;
};

// "phi [deg]" -> name "phi", unit "deg"; "time" is "t".
struct HeaderCell {
  std::string name;
  std::string unit;
  bool bracket_error = false;
};
HeaderCell header_cell(std::string_view cell) {
  HeaderCell h;
  cell = text::trim(cell);
  const size_t open = cell.find('[');
  if (open != std::string_view::npos) {
    if (!cell.ends_with(']')) h.bracket_error = true;
    h.unit = std::string(text::trim(cell.substr(open + 1, cell.size() - open - (cell.ends_with(']') ? 2 : 1))));
    cell = text::trim(cell.substr(0, open));
  }
  h.name = cell == "time" ? "t" : std::string(cell);
  return h;
}

// Detected separator: the one of ';', tab, ',' the header holds most often (',' for one column).
char detect_separator(std::string_view header) {
  char best = ',';
  long most = 0;
  for (const char c : {';', '\t', ','}) {
    const long n = std::count(header.begin(), header.end(), c);
    if (n > most) most = n, best = c;
  }
  return best;
}

// Bad cells of one column: how many, and the first one.
struct ColumnTrouble {
  size_t count = 0;
  int line = 0;
  std::string what;  // "not a number, got \"abc\""
};

enum class Cell { Ok, Empty, NotANumber, NotFinite };
// One number; with decimal ',' the cell's one comma is its decimal mark (a '.' is then not a number).
Cell parse_cell(std::string_view s, char decimal, double& v) {
  s = text::trim(s);
  if (s.empty()) return Cell::Empty;
  if (s.front() == '+') s.remove_prefix(1);
  char buf[64];
  if (decimal == ',') {
    if (s.size() >= sizeof buf || s.find('.') != std::string_view::npos) return Cell::NotANumber;
    std::copy(s.begin(), s.end(), buf);
    std::replace(buf, buf + s.size(), ',', '.');
    s = std::string_view(buf, s.size());
  }
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range) return Cell::NotFinite;
  if (ec != std::errc() || ptr != s.data() + s.size()) return Cell::NotANumber;
  return std::isfinite(v) ? Cell::Ok : Cell::NotFinite;
}

// The decimal mark a cell shows: ',' or '.', or 0 when it has none ("0", "12", "1e-3").
char decimal_mark(std::string_view cell) {
  const bool comma = cell.find(',') != std::string_view::npos, point = cell.find('.') != std::string_view::npos;
  return comma && !point ? ',' : point && !comma ? '.' : 0;
}

std::string more(size_t n, const char* what) {
  return n == 0 ? "" : " (and " + std::to_string(n) + " more " + what + ")";
}

}  // namespace

std::optional<model::SensorPoint> parse_sensor_point(std::string_view text, std::string* why) {
  // The body, then u and v (separated by a comma, or by white space when there is none).
  text = text::trim(text);
  const size_t end = std::min(text.find(','), text.find_first_of(" \t"));
  auto w = words(end == std::string_view::npos ? std::string_view{} : text::trim(text.substr(end + 1)));
  w.insert(w.begin(), text.substr(0, end));
  if (w.size() != 3 || (w[0] != "receiver" && w[0] != "slide")) {
    *why = "expected 'receiver|slide u v' (body coordinates, m or with a unit)";
    return std::nullopt;
  }
  model::SensorPoint pt;
  pt.body = w[0] == "slide" ? model::Body::Slide : model::Body::Receiver;
  const auto u = units::to_si(w[1], units::Dim::Length, why);
  const auto v = u ? units::to_si(w[2], units::Dim::Length, why) : std::nullopt;
  if (!u || !v) return std::nullopt;
  pt.u = *u;
  pt.v = *v;
  return pt;
}

int Measurement::column(std::string_view channel) const {
  for (size_t i = 0; i < channels.size(); ++i)
    if (channels[i] == channel) return static_cast<int>(i);
  return -1;
}

model::SensorPoint Measurement::point(std::string_view channel) const {
  const auto ref = model::find_channel(channel);
  if (!ref) return {};
  const auto& points = ref->row->needs == model::Needs::Marker ? markers : accelerometers;
  const auto it = points.find(ref->sensor);
  return it == points.end() ? model::SensorPoint{} : it->second;
}

SensorSpec Measurement::sensor(std::string_view channel) const {
  const auto it = sensors.find(std::string(channel));
  return it == sensors.end() ? SensorSpec{} : it->second;
}

bool Measurement::complete() const {
  return std::none_of(values.begin(), values.end(), [](const auto& v) {
    return std::any_of(v.begin(), v.end(), [](double x) { return std::isnan(x); });
  });
}

std::vector<Measurement> Measurement::by_time_axis() const {
  if (complete()) return {*this};
  // Channels grouped by the rows they fill, in file order of each group's first channel.
  std::vector<std::vector<bool>> masks;
  std::vector<std::vector<size_t>> groups;
  for (size_t c = 0; c < channels.size(); ++c) {
    std::vector<bool> mask(t.size());
    for (size_t i = 0; i < t.size(); ++i) mask[i] = !std::isnan(values[c][i]);
    const auto it = std::find(masks.begin(), masks.end(), mask);
    if (it == masks.end()) {
      masks.push_back(std::move(mask));
      groups.push_back({c});
    } else {
      groups[static_cast<size_t>(it - masks.begin())].push_back(c);
    }
  }
  std::vector<Measurement> out;
  for (size_t g = 0; g < groups.size(); ++g) {
    Measurement p = *this;
    p.name =
        groups.size() == 1 ? name : name + " [" + channels[groups[g][0]] + (groups[g].size() > 1 ? ", ..." : "") + "]";
    p.channels.clear();
    p.values.assign(groups[g].size(), {});
    p.t.clear();
    p.lines.clear();
    p.sigma.clear();
    p.sensors.clear();
    for (size_t k = 0; k < groups[g].size(); ++k) {
      const std::string& ch = channels[groups[g][k]];
      p.channels.push_back(ch);
      if (const auto s = sigma.find(ch); s != sigma.end()) p.sigma.insert(*s);
      if (const auto s = sensors.find(ch); s != sensors.end()) p.sensors.insert(*s);
    }
    for (size_t i = 0; i < t.size(); ++i) {
      if (!masks[g][i]) continue;
      p.t.push_back(t[i]);
      p.lines.push_back(lines[i]);
      for (size_t k = 0; k < groups[g].size(); ++k) p.values[k].push_back(values[groups[g][k]][i]);
    }
    out.push_back(std::move(p));
  }
  return out;
}

namespace {

// What parse_measurement has read so far, step by step (metadata, header, decimal mark, rows,
// time axis), and every problem found on the way with its line.
struct Reading {
  Reading(std::string_view file_text, const std::string& file_name, Measurement& out)
      : text(file_text), name(file_name), m(out) {}
  std::string_view text;
  const std::string& name;
  Measurement& m;
  std::vector<Problem> problems;
  char separator = 0, decimal = 0;
  int header_line = 0;  // 0: no header
  std::string_view header_text;
  std::vector<std::string_view> cells;  // of the header
  size_t width = 0;
  int t_col = -1;
  double t_scale = 1.0;
  std::vector<int> channel_col;            // column of each entry of m.channels
  std::vector<double> scale;               // SI factor of each entry of m.channels
  std::vector<std::vector<double>> table;  // rows without problems
  std::vector<int> table_lines;

  // Calls f(line, line_no) on each data row (after the header, not blank, not '#') until it returns false.
  template <class F>
  void data_rows(F&& f) const {
    text::for_each_line(text, [&](std::string_view line, int line_no) {
      if (line_no <= header_line || text::trim(line).empty() || line.starts_with('#')) return true;
      return f(line, line_no);
    });
  }
};

// The metadata block: the leading '#' lines (blank lines between them are allowed), up to the
// header line; then the separator (declared or detected) and a decimal comma it rules out.
void read_metadata(Reading& r) {
  MetadataReader metadata(r.m, r.problems, r.separator, r.decimal);
  bool any_line = false;
  text::for_each_line(r.text, [&](std::string_view line, int line_no) {
    if (text::trim(line).empty()) return true;
    any_line = true;
    if (!line.starts_with('#')) {
      r.header_line = line_no;
      r.header_text = line;
      return false;
    }
    metadata.read(line.substr(1), line_no);
    return true;
  });
  if (!any_line) throw InputError(r.name + ": empty measurement file (expected a header 't,...' and rows)");
  if (r.header_line == 0) r.problems.push_back({0, r.name + ": no header line"});
  if (!r.separator) r.separator = detect_separator(r.header_text);
  if (r.decimal == ',' && r.separator == ',') {
    const int at = metadata.decimal_line();
    r.problems.push_back({at, r.name + ":" + std::to_string(at) +
                                  ": decimal: ',' needs cells separated by something else (declare '# separator: ;' "
                                  "or tab)"});
    r.decimal = '.';
  }
}

// One header cell: t (or time) or a known channel, once, with an optional unit in brackets.
void read_column(Reading& r, size_t c, const std::vector<std::string>& suggestions) {
  Measurement& m = r.m;
  const HeaderCell h = header_cell(r.cells[c]);
  const std::string at = r.name + ":" + std::to_string(r.header_line) + ":" + std::to_string(c + 1) + ": ";
  auto problem = [&](const std::string& t) { r.problems.push_back({r.header_line, at + t}); };
  const auto ref = h.name == "t" ? std::nullopt : model::find_channel(h.name);
  if (h.bracket_error) return problem("column " + echo_quoted(r.cells[c]) + ": expected 'name [unit]'");
  if (h.name == "t" ? r.t_col >= 0 : m.column(h.name) >= 0)
    return problem("column " + echo_quoted(h.name) + " given twice");
  if (h.name != "t" && !ref)
    return problem("unknown channel " + echo_quoted(h.name) + text::did_you_mean(h.name, suggestions) +
                   " (known: " + known_channels() + ")");
  if (ref && ref->row->needs != model::Needs::Nothing) {
    const bool marker = ref->row->needs == model::Needs::Marker;
    const auto& points = marker ? m.markers : m.accelerometers;
    if (!points.contains(ref->sensor)) {
      const std::string decl = std::string(marker ? "marker." : "acc.") + ref->sensor;
      return problem(clip(h.name) + ": no '# " + clip(decl) + ": receiver|slide u v' line declares where the " +
                     (marker ? "marker" : "accelerometer") + " is");
    }
  }
  const units::Dim dim = ref ? ref->row->dim : units::Dim::Time;
  double f = 1.0;
  if (!h.unit.empty()) {
    std::string why;
    const auto s = units::unit_to_si(h.unit, dim, &why);
    if (!s) return problem(clip(h.name) + ": " + why);
    f = *s;
  }
  if (h.name == "t") {
    r.t_col = static_cast<int>(c);
    r.t_scale = f;
  } else {
    m.channels.push_back(h.name);
    r.channel_col.push_back(static_cast<int>(c));
    r.scale.push_back(f);
  }
}

// The header: its columns, then a missing 't' or no measured channel.
void read_header(Reading& r) {
  if (r.header_line) r.cells = text::split(r.header_text, r.separator);
  r.width = r.cells.size();
  std::vector<std::string> declared;
  for (const auto& [n, pt] : r.m.markers) declared.insert(declared.end(), {"marker." + n + ".x", "marker." + n + ".y"});
  for (const auto& [n, pt] : r.m.accelerometers)
    declared.insert(declared.end(), {"acc." + n + ".u", "acc." + n + ".v"});
  auto suggestions = model::channel_names();
  suggestions.insert(suggestions.end(), declared.begin(), declared.end());
  suggestions.push_back("t");
  for (size_t c = 0; c < r.width; ++c) read_column(r, c, suggestions);
  if (r.header_line == 0) return;
  const std::string header_at = r.name + ":" + std::to_string(r.header_line) + ": ";
  if (r.t_col < 0 && std::none_of(r.cells.begin(), r.cells.end(), [](auto c) { return header_cell(c).name == "t"; }))
    r.problems.push_back({r.header_line, header_at + "no column 't' (time, s) in the header" +
                                             (r.width == 1 && r.separator == ',' &&
                                                      r.header_text.find_first_of(";\t") != std::string_view::npos
                                                  ? " (declare the separator with '# separator: ;')"
                                                  : "")});
  else if (r.m.channels.empty() && r.width == 1)
    r.problems.push_back(
        {r.header_line, header_at + "no measured channel besides 't' (known: " + known_channels() + ")"});
}

// The decimal mark: declared, or what the cells show when they are not comma-separated; a file
// that shows both is an error, never read half one way.
void choose_decimal(Reading& r) {
  if (r.header_line > 0 && !r.decimal && r.separator != ',') {
    struct Seen {
      int line = 0;
      size_t col = 0;
      std::string cell;
    } comma, point;
    r.data_rows([&](std::string_view line, int line_no) {
      const auto cs = text::split(line, r.separator);
      for (size_t c = 0; c < cs.size(); ++c) {
        const char mark = decimal_mark(cs[c]);
        Seen& seen = mark == ',' ? comma : point;
        if (mark && seen.line == 0) seen = {line_no, c + 1, clip(cs[c])};
      }
      return comma.line == 0 || point.line == 0;
    });
    if (comma.line > 0 && point.line > 0) {
      const Seen& later = comma.line > point.line ? comma : point;
      r.problems.push_back({later.line, r.name + ":" + std::to_string(later.line) + ":" + std::to_string(later.col) +
                                            ": mixed decimal marks: " + echo_dquoted(comma.cell) + " (line " +
                                            std::to_string(comma.line) + ") has a decimal comma, " +
                                            echo_dquoted(point.cell) + " (line " + std::to_string(point.line) +
                                            ") a decimal point (declare '# decimal: ,' or '# decimal: .')"});
    }
    r.decimal = comma.line > 0 && point.line == 0 ? ',' : '.';
  }
  if (!r.decimal) r.decimal = '.';
}

// What the rows showed per column: bad cells, filled and empty cells; and the rows of the wrong width.
struct RowsSeen {
  explicit RowsSeen(size_t width) : trouble(width), filled(width, 0), empty(width, 0) {}
  std::vector<ColumnTrouble> trouble;
  std::vector<size_t> filled, empty;
  size_t wrong_width = 0, rows = 0;
  int wrong_width_line = 0;
  std::string wrong_width_what;
};

// One data row: t a finite number, each channel's cell a finite number or empty (a slower
// sensor leaves its cells empty between its samples: missing for that channel only). A row
// without problems goes to the table.
void read_row(Reading& r, RowsSeen& seen, std::vector<double>& row, std::string_view line, int line_no) {
  ++seen.rows;
  const auto cs = text::split(line, r.separator);
  if (cs.size() != r.width) {
    if (seen.wrong_width++ == 0) {
      seen.wrong_width_line = line_no;
      seen.wrong_width_what = "expected " + std::to_string(r.width) + " cells, got " + std::to_string(cs.size());
    }
    return;
  }
  bool ok = true;
  for (size_t c = 0; c < r.width; ++c) {
    const Cell k = parse_cell(cs[c], r.decimal, row[c]);
    if (k == Cell::Ok) {
      ++seen.filled[c];
      continue;
    }
    if (k == Cell::Empty && static_cast<int>(c) != r.t_col) {
      row[c] = kMissing;
      ++seen.empty[c];
      continue;
    }
    ok = false;
    if (seen.trouble[c].count++ == 0) {
      const char mark = k == Cell::NotANumber ? decimal_mark(cs[c]) : 0;
      const std::string hint = mark == ',' && r.separator != ',' ? " (a decimal comma: declare '# decimal: ,')"
                               : mark == '.' && r.decimal == ','
                                   ? " (a decimal point in a file read with decimal commas)"
                                   : "";
      seen.trouble[c].line = line_no;
      seen.trouble[c].what = k == Cell::Empty       ? std::string("empty cell")
                             : k == Cell::NotFinite ? "must be finite, got " + clip(cs[c])
                                                    : "not a number, got " + echo_dquoted(cs[c]) + hint;
    }
  }
  if (ok) {
    r.table.push_back(row);
    r.table_lines.push_back(line_no);
  }
}

// The rows, then their problems gathered per column: no rows, the wrong width, a column
// with no values, the first bad cell of each column.
void read_rows(Reading& r) {
  RowsSeen seen(r.width);
  if (r.header_line > 0) {
    std::vector<double> row(r.width);
    r.data_rows([&](std::string_view line, int line_no) {
      read_row(r, seen, row, line, line_no);
      return true;
    });
    if (seen.rows == 0)
      r.problems.push_back(
          {r.header_line, r.name + ": no data rows after the header (line " + std::to_string(r.header_line) + ")"});
  }
  if (seen.wrong_width > 0)
    r.problems.push_back({seen.wrong_width_line, r.name + ":" + std::to_string(seen.wrong_width_line) + ": " +
                                                     seen.wrong_width_what +
                                                     more(seen.wrong_width - 1, "rows of the wrong width")});
  for (size_t c = 0; c < r.channel_col.size(); ++c) {
    const size_t col = static_cast<size_t>(r.channel_col[c]);
    if (seen.filled[col] == 0 && seen.empty[col] > 0 && seen.trouble[col].count == 0)
      r.problems.push_back({r.header_line, r.name + ":" + std::to_string(r.header_line) + ":" +
                                               std::to_string(col + 1) + ": " + r.m.channels[c] +
                                               ": no values (every cell of the column is empty)"});
  }
  for (size_t c = 0; c < r.width; ++c) {
    const auto& tr = seen.trouble[c];
    if (tr.count == 0) continue;
    const std::string col = clip(header_cell(r.cells[c]).name);
    r.problems.push_back({tr.line, r.name + ":" + std::to_string(tr.line) + ":" + std::to_string(c + 1) + ": " + col +
                                       ": " + tr.what + more(tr.count - 1, "bad cells in this column")});
  }
}

// The table into t and the channels' values (SI), t strictly increasing: one line for the whole axis.
void fill_time_axis(Reading& r) {
  Measurement& m = r.m;
  m.values.resize(m.channels.size());
  if (r.t_col < 0) return;
  size_t unsorted = 0, decreasing = 0;
  Problem first;
  for (size_t i = 0; i < r.table.size(); ++i) {
    const double t = r.table[i][r.t_col] * r.t_scale;
    if (!m.t.empty() && !(t > m.t.back())) {
      decreasing += t < m.t.back();
      if (unsorted++ == 0)
        first = {r.table_lines[i], r.name + ":" + std::to_string(r.table_lines[i]) + ":" + std::to_string(r.t_col + 1) +
                                       ": t: must be strictly increasing, got " + text::shortest(t) + " after " +
                                       text::shortest(m.t.back())};
      continue;
    }
    m.t.push_back(t);
    m.lines.push_back(r.table_lines[i]);
    for (size_t c = 0; c < r.channel_col.size(); ++c) m.values[c].push_back(r.table[i][r.channel_col[c]] * r.scale[c]);
  }
  if (unsorted > 0) {
    first.text += more(unsorted - 1, "rows out of order");
    if (r.table.size() > 2 && decreasing + 1 == r.table.size()) first.text += "; the rows are in reverse order";
    r.problems.push_back(first);
  }
}

// A record in which nothing moves (every channel one constant value): a dead sensor or a
// broken export, never a shot; fitting it drives the model to its bounds for minutes.
void refuse_constant_record(Reading& r) {
  const Measurement& m = r.m;
  if (!r.problems.empty() || m.t.size() <= 2 || m.channels.empty()) return;
  std::string values;
  bool all_constant = true;
  for (size_t c = 0; c < m.values.size() && all_constant; ++c) {
    std::optional<double> first;
    for (const double v : m.values[c]) {
      if (!std::isfinite(v)) continue;  // a missing cell of a slower sensor
      if (!first) first = v;
      if (v != *first) {
        all_constant = false;
        break;
      }
    }
    values += (c ? ", " : "") + m.channels[c] + " = " + (first ? text::shortest(*first) : std::string("none"));
  }
  if (all_constant)
    r.problems.push_back({r.header_line, r.name + ":" + std::to_string(r.header_line) +
                                             ": every channel is constant (" + values + " over " +
                                             std::to_string(m.t.size()) +
                                             " rows): nothing moves, so there is no shot to fit (a dead sensor or a "
                                             "broken export?); a record needs at least one channel that changes"});
}

// The first few problems in line order, and how many more there are, as one InputError.
void throw_problems(std::vector<Problem> problems, const std::string& name) {
  std::stable_sort(problems.begin(), problems.end(),
                   [](const Problem& a, const Problem& b) { return a.line < b.line; });
  const size_t total = problems.size();
  if (total > kMaxProblems) {
    problems.resize(kMaxProblems);
    problems.push_back({0, name + ": " + std::to_string(total - kMaxProblems) + " more problems not listed"});
  }
  ErrorList errors;
  for (auto& p : problems) errors.add(std::move(p.text));
  errors.throw_if_any();
}

}  // namespace

Measurement parse_measurement(std::string_view text, const std::string& name) {
  Measurement m;
  m.name = name;
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);  // UTF-8 byte-order mark
  Reading r(text, name, m);
  read_metadata(r);
  read_header(r);
  choose_decimal(r);
  read_rows(r);
  fill_time_axis(r);
  refuse_constant_record(r);
  throw_problems(std::move(r.problems), name);
  return m;
}

Measurement read_measurement(const std::string& path) {
  std::string why;
  const auto text = read_text_file(path, &why);
  if (!text) throw InputError("cannot read measurement file '" + path + "': " + why);
  return parse_measurement(*text, path);
}

std::string measurement_csv(const Measurement& m) {
  std::string out;
  auto body = [](const model::SensorPoint& p) {
    return std::string(p.body == model::Body::Slide ? "slide " : "receiver ") + text::shortest(p.u) + " " +
           text::shortest(p.v);
  };
  for (const auto& n : m.notes) out += "# note: " + n + "\n";
  for (const auto& s : m.sets) out += "# set: " + s + "\n";
  for (const auto& [channel, sigma] : m.sigma) out += "# sigma." + channel + ": " + text::shortest(sigma) + "\n";
  for (const auto& [n, p] : m.markers) out += "# marker." + n + ": " + body(p) + "\n";
  for (const auto& [n, p] : m.accelerometers) out += "# acc." + n + ": " + body(p) + "\n";
  for (const auto& [channel, s] : m.sensors) {
    if (s.rate > 0) out += "# rate." + channel + ": " + text::shortest(s.rate) + "\n";
    if (s.lowpass > 0)
      out += "# lowpass." + channel + ": " + text::shortest(s.lowpass) +
             (s.order > 1 ? ", order " + std::to_string(s.order) : "") + "\n";
    if (s.delay > 0) out += "# delay." + channel + ": " + text::shortest(s.delay) + "\n";
  }
  out += "t";
  for (const auto& c : m.channels) out += "," + c;
  out += "\n";
  for (size_t i = 0; i < m.t.size(); ++i) {
    out += text::shortest(m.t[i]);
    for (const auto& column : m.values)
      out += "," + (std::isnan(column[i]) ? std::string() : text::shortest(column[i]));
    out += "\n";
  }
  return out;
}

}  // namespace recoil::config
