#include "report/html.h"

#include <kainjow/mustache.hpp>

#include "common/error.h"
#include "report/format.h"
#include "report/templates.h"

namespace recoil::report {
namespace {

using kainjow::mustache::data;
using kainjow::mustache::list;
using kainjow::mustache::mustache;
using kainjow::mustache::object;

const char* tone_class(Tone t) {
  switch (t) {
    case Tone::Number:
      return "number";
    case Tone::Pass:
      return "pass";
    case Tone::Fail:
      return "fail";
    case Tone::Muted:
      return "muted";
    case Tone::Plain:
      break;
  }
  return "";
}

// A cell's text escaped, each number in a span that keeps it on one line (a cell of numbers
// is kept on one line whole, by its class).
std::string cell_html(const std::string& text) {
  std::string out;
  size_t at = 0;
  for (const auto& [begin, length] : number_runs(text)) {
    out += kainjow::mustache::html_escape(text.substr(at, begin - at));
    out += "<span class=\"nobr\">" + kainjow::mustache::html_escape(text.substr(begin, length)) + "</span>";
    at = begin + length;
  }
  return out + kainjow::mustache::html_escape(text.substr(at));
}

// At most this many rows: short enough for a printed page.
constexpr size_t kShortTableRows = 25;

// One mustache object per block; exactly one of its keys (paragraph, table, figure,
// animation) is set, which selects the template's section.
struct BlockData {
  data operator()(const Paragraph& p) const {
    return object{{"paragraph", object{{"text", p.text}, {"lead", data(p.lead)}}}};
  }
  data operator()(const Table& t) const {
    // A column of numbers gets a right-aligned header, like its cells.
    list header;
    for (size_t i = 0; i < t.header.size(); ++i) {
      const bool numeric = !t.rows.empty() && i < t.rows.front().size() && t.rows.front()[i].tone == Tone::Number;
      header.push_back(object{{"text", t.header[i]}, {"tone", numeric ? "number" : ""}});
    }
    list rows;
    for (const auto& r : t.rows) {
      list cells;
      for (const auto& c : r) {
        object cell{{"text", c.text},
                    {"html", c.tone == Tone::Number ? kainjow::mustache::html_escape(c.text) : cell_html(c.text)},
                    {"tone", tone_class(c.tone)}};
        if (!c.href.empty()) cell["href"] = c.href;
        cells.push_back(cell);
      }
      rows.push_back(object{{"cells", cells}});
    }
    // A table that fits on a printed page is printed whole (print CSS).
    object o{{"header", header}, {"rows", rows}, {"short", data(t.rows.size() <= kShortTableRows)}};
    if (!t.caption.empty()) o["caption"] = t.caption;
    return object{{"table", o}};
  }
  data operator()(const Figure& f) const {
    return object{{"figure", object{{"id", f.id}, {"title", f.title}, {"caption", f.caption}, {"png", f.png}}}};
  }
  data operator()(const Animation& a) const {
    list frames;
    for (size_t i = 0; i < a.frames.size(); ++i)
      frames.push_back(object{{"src", a.frames[i]}, {"label", i < a.labels.size() ? a.labels[i] : ""}});
    object o{{"frames", frames},
             {"has_frames", data(!a.frames.empty())},
             {"first", a.frames.empty() ? "" : a.frames.front()},
             {"first_label", a.labels.empty() ? "" : a.labels.front()},
             {"last_index", std::to_string(a.frames.empty() ? 0 : a.frames.size() - 1)},
             {"contact_sheet", a.contact_sheet},
             {"video", a.video},
             {"has_video", data(!a.video.empty())},
             {"note", a.note}};
    return object{{"animation", o}};
  }
};

}  // namespace

std::string render_html(const ReportModel& m, const std::string& version) {
  mustache tmpl{std::string(report_template())};
  if (!tmpl.is_valid()) throw OutputError("report template: " + tmpl.error_message());
  list title_block;
  for (const auto& [label, value] : m.title_block) title_block.push_back(object{{"label", label}, {"value", value}});
  list downloads;
  for (const auto& [href, label] : m.downloads) downloads.push_back(object{{"href", href}, {"label", label}});
  list sections;
  for (const auto& s : m.sections) {
    list blocks;
    for (const auto& b : s.blocks) blocks.push_back(std::visit(BlockData{}, b));
    sections.push_back(object{{"id", s.id}, {"title", s.title}, {"blocks", blocks}});
  }
  std::string kicker = "Recoil " + m.kind;
  data d = object{{"title", m.title},
                  {"kind", m.kind},
                  {"kicker", kicker},
                  {"version", version},
                  {"title_block", title_block},
                  {"downloads", downloads},
                  {"sections", sections},
                  {"footer", m.name},
                  {"css", std::string(report_css())},
                  {"player_js", std::string(player_js())}};
  std::string out = tmpl.render(d);
  if (!tmpl.is_valid()) throw OutputError("report template: " + tmpl.error_message());
  return out;
}

}  // namespace recoil::report
