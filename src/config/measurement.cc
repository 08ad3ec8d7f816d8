#include "config/measurement.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "common/error.h"
#include "common/text.h"
#include "config/input_file.h"
#include "config/schema.h"

namespace recoil::config {
namespace {

std::string quoted(std::string_view s) { return "'" + std::string(s) + "'"; }

std::vector<std::string> channel_names() {
  std::vector<std::string> out;
  for (const auto& c : measurement_channels()) out.emplace_back(c.name);
  return out;
}

std::string known_channels() {
  std::string s = "t";
  for (const auto& c : measurement_channels()) s += ", " + std::string(c.name);
  return s;
}

// One "# key: value" line of the metadata block.
void read_metadata(std::string_view body, int line_no, Measurement& m, std::vector<Problem>& out) {
  const std::string at = m.name + ":" + std::to_string(line_no) + ": ";
  auto problem = [&](const std::string& text) { out.push_back({line_no, at + text}); };
  const size_t colon = body.find(':');
  if (colon == std::string_view::npos) {
    problem("expected a metadata line '# key: value' (keys: set, sigma.<channel>, note), got " +
            quoted(text::trim(body)));
    return;
  }
  const std::string_view key = text::trim(body.substr(0, colon));
  const std::string_view value = text::trim(body.substr(colon + 1));
  if (key == "note") {
    m.notes.emplace_back(value);
  } else if (key == "set") {
    // Only the key is checked here; its value is validated with the experiment's configuration.
    const size_t eq = value.find('=');
    const std::string_view path = text::trim(value.substr(0, eq));
    const size_t dot = path.rfind('.');
    if (eq == std::string_view::npos || dot == std::string_view::npos) {
      problem("set: expected 'section.key=value', got " + quoted(value));
      return;
    }
    if (!find_key(path.substr(0, dot), path.substr(dot + 1))) {
      std::vector<std::string> keys;
      for (const auto& k : schema()) keys.push_back(k.path());
      problem("set: unknown key " + quoted(path) + text::did_you_mean(path, keys));
      return;
    }
    m.sets.push_back(std::string(path) + "=" + std::string(text::trim(value.substr(eq + 1))));
    m.set_lines.push_back(line_no);
  } else if (key.starts_with("sigma.")) {
    const std::string_view name = key.substr(6);
    const Channel* c = find_channel(name);
    if (!c) {
      problem("sigma: unknown channel " + quoted(name) + text::did_you_mean(name, channel_names()) +
              " (channels: " + known_channels().substr(3) + ")");
      return;
    }
    std::string why;
    const auto v = units::to_si(value, c->dim, &why);
    if (!v)
      problem(std::string(key) + ": " + why + ", got " + quoted(value));
    else if (!(*v > 0.0))
      problem(std::string(key) + ": must be > 0, got " + quoted(value));
    else if (!m.sigma.emplace(std::string(name), *v).second)
      problem(std::string(key) + ": given twice");
  } else {
    std::vector<std::string> keys{"set", "note"};
    for (const auto& c : measurement_channels()) keys.push_back("sigma." + std::string(c.name));
    problem("unknown metadata key " + quoted(key) + text::did_you_mean(key, keys) +
            " (keys: set, sigma.<channel>, note)");
  }
}

}  // namespace

const std::vector<Channel>& measurement_channels() {
  using units::Dim;
  static const std::vector<Channel> channels{
      {"phi", Dim::Angle},  {"x_r", Dim::Length}, {"y_r", Dim::Length}, {"s", Dim::Length},
      {"x_s", Dim::Length}, {"F_h", Dim::Force},  {"F_v", Dim::Force},  {"M_h", Dim::Torque},
  };
  return channels;
}

const Channel* find_channel(std::string_view name) {
  for (const auto& c : measurement_channels())
    if (c.name == name) return &c;
  return nullptr;
}

int Measurement::column(std::string_view channel) const {
  for (size_t i = 0; i < channels.size(); ++i)
    if (channels[i] == channel) return static_cast<int>(i);
  return -1;
}

Measurement parse_measurement(std::string_view text, const std::string& name) {
  Measurement m;
  m.name = name;
  std::vector<Problem> problems;

  // The metadata block: the leading '#' lines (blank lines between them are allowed). The
  // numeric table below re-reads them as comments but without their line numbers.
  bool any_line = false;
  int line_no = 0;
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (line.ends_with('\r')) line.remove_suffix(1);
    if (text::trim(line).empty()) continue;
    any_line = true;
    if (!line.starts_with('#')) break;
    read_metadata(line.substr(1), line_no, m, problems);
  }
  if (!any_line) throw InputError(name + ": empty measurement file (expected a header 't,...' and rows)");

  NumericCsv csv = parse_numeric_csv(text, name);
  problems.insert(problems.end(), csv.problems.begin(), csv.problems.end());

  // Header: t and known channels, each once.
  int t_col = -1;
  std::vector<int> channel_col;  // CSV column of each entry of m.channels
  const std::string header_at = name + ":" + std::to_string(csv.header_line) + ":";
  for (size_t c = 0; c < csv.header.size(); ++c) {
    const std::string& h = csv.header[c];
    const std::string at = header_at + std::to_string(c + 1) + ": ";
    const bool seen = h == "t" ? t_col >= 0 : m.column(h) >= 0;
    if (seen) {
      problems.push_back({csv.header_line, at + "column " + quoted(h) + " given twice"});
    } else if (h == "t") {
      t_col = static_cast<int>(c);
    } else if (find_channel(h)) {
      m.channels.push_back(h);
      channel_col.push_back(static_cast<int>(c));
    } else {
      problems.push_back({csv.header_line, at + "unknown channel " + quoted(h) +
                                               text::did_you_mean(h, channel_names()) + " (known: " + known_channels() +
                                               ")"});
    }
  }
  if (csv.header_line > 0) {
    if (t_col < 0)
      problems.push_back(
          {csv.header_line, name + ":" + std::to_string(csv.header_line) + ": no column 't' (time, s) in the header"});
    else if (m.channels.empty() && csv.header.size() == 1)
      problems.push_back({csv.header_line, name + ":" + std::to_string(csv.header_line) +
                                               ": no measured channel besides 't' (known: " + known_channels() + ")"});
    if (csv.rows.empty() && csv.problems.empty())
      problems.push_back(
          {csv.header_line, name + ": no data rows after the header (line " + std::to_string(csv.header_line) + ")"});
  }

  // Rows: strictly increasing t.
  m.values.resize(m.channels.size());
  if (t_col >= 0) {
    for (size_t r = 0; r < csv.rows.size(); ++r) {
      const double t = csv.rows[r][t_col];
      if (!m.t.empty() && !(t > m.t.back())) {
        problems.push_back({csv.row_lines[r], name + ":" + std::to_string(csv.row_lines[r]) + ":" +
                                                  std::to_string(t_col + 1) + ": t: must be strictly increasing, got " +
                                                  text::shortest(t) + " after " + text::shortest(m.t.back())});
        continue;
      }
      m.t.push_back(t);
      m.lines.push_back(csv.row_lines[r]);
      for (size_t c = 0; c < channel_col.size(); ++c) m.values[c].push_back(csv.rows[r][channel_col[c]]);
    }
  }

  ErrorList errors;
  add_in_line_order(std::move(problems), errors);
  errors.throw_if_any();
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
  for (const auto& n : m.notes) out += "# note: " + n + "\n";
  for (const auto& s : m.sets) out += "# set: " + s + "\n";
  for (const auto& [channel, sigma] : m.sigma) out += "# sigma." + channel + ": " + text::shortest(sigma) + "\n";
  out += "t";
  for (const auto& c : m.channels) out += "," + c;
  out += "\n";
  for (size_t i = 0; i < m.t.size(); ++i) {
    out += text::shortest(m.t[i]);
    for (const auto& column : m.values) out += "," + text::shortest(column[i]);
    out += "\n";
  }
  return out;
}

}  // namespace recoil::config
