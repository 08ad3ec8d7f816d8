#include "report/pdf.h"

#include <cairo-pdf.h>
#include <cairo.h>
#include <pango/pangocairo.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <numeric>
#include <optional>
#include <regex>
#include <set>
#include <string_view>

#include "common/error.h"
#include "common/files.h"
#include "render/plot/cairo_owner.h"
#include "render/plot/draw.h"
#include "render/plot/text.h"
#include "report/format.h"

namespace recoil::report {
namespace {

// ---------------------------------------------------------------------------------------
// Page geometry (pt): A4 portrait, 20 mm margins; header and footer sit in the margins.
constexpr double kPageW = 595.28;
constexpr double kPageH = 841.89;
constexpr double kMargin = 20.0 / 25.4 * 72.0;  // 56.69 pt
constexpr double kLeft = kMargin;
constexpr double kTextW = kPageW - 2 * kMargin;  // 481.9 pt = 170 mm, the plots' design width
constexpr double kBodyTop = kMargin;
constexpr double kBodyBottom = kPageH - kMargin;
constexpr double kHeaderTop = 30.0;  // running header text
constexpr double kHeaderRule = 43.0;
constexpr double kFooterRule = kPageH - 43.0;
constexpr double kFooterTop = kPageH - 39.0;

// Vertical rhythm (pt).
constexpr double kAfterParagraph = 7.0;
constexpr double kBeforeTable = 4.0;
constexpr double kAfterTable = 14.0;
constexpr double kAfterFigure = 16.0;
constexpr double kBeforeHeading = 18.0;
constexpr double kCellPadX = 4.0;
constexpr double kCellPadY = 2.6;

struct Rgb {
  double r, g, b;
};
constexpr Rgb kInk{0.11, 0.13, 0.16};
constexpr Rgb kAccent{0.09, 0.22, 0.40};
constexpr Rgb kGrey{0.42, 0.45, 0.50};
constexpr Rgb kCaptionInk{0.26, 0.29, 0.33};
constexpr Rgb kRule{0.74, 0.77, 0.81};
constexpr Rgb kHeaderFill{0.90, 0.93, 0.96};
constexpr Rgb kPass{0.05, 0.47, 0.20};
constexpr Rgb kFail{0.74, 0.10, 0.09};

// Text styles. Sizes in points (Pango at 72 dpi, so a point is a user unit).
struct Style {
  double size;
  Rgb color = kInk;
  PangoWeight weight = PANGO_WEIGHT_NORMAL;
  PangoStyle slant = PANGO_STYLE_NORMAL;
  bool mono = false;
  double leading = 0.0;  ///< extra space between lines
};
const Style kBody{9.5, kInk, PANGO_WEIGHT_NORMAL, PANGO_STYLE_NORMAL, false, 2.6};
const Style kHeading{14.0, kAccent, PANGO_WEIGHT_BOLD};
const Style kTableCaption{9.0, kInk, PANGO_WEIGHT_BOLD, PANGO_STYLE_NORMAL, false, 1.0};
const Style kFigureTitle{9.5, kInk, PANGO_WEIGHT_BOLD, PANGO_STYLE_NORMAL, false, 1.0};
const Style kFigureCaption{8.5, kCaptionInk, PANGO_WEIGHT_NORMAL, PANGO_STYLE_ITALIC, false, 1.5};
const Style kCell{8.5, kInk, PANGO_WEIGHT_NORMAL, PANGO_STYLE_NORMAL, false, 1.0};
const Style kCellHead{8.5, kInk, PANGO_WEIGHT_BOLD, PANGO_STYLE_NORMAL, false, 1.0};
const Style kRunning{7.5, kGrey};
const Style kKicker{9.0, kAccent, PANGO_WEIGHT_BOLD};
const Style kTitle{22.0, kAccent, PANGO_WEIGHT_BOLD, PANGO_STYLE_NORMAL, false, 3.0};
const Style kSubtitle{11.5, kGrey};
const Style kKey{9.0, kGrey, PANGO_WEIGHT_BOLD};
const Style kValue{9.0, kInk, PANGO_WEIGHT_NORMAL, PANGO_STYLE_NORMAL, false, 1.0};
const Style kValueMono{8.5, kInk, PANGO_WEIGHT_NORMAL, PANGO_STYLE_NORMAL, true, 1.0};
const Style kToc{10.0, kInk};
const Style kLead{12.0, kAccent, PANGO_WEIGHT_BOLD, PANGO_STYLE_NORMAL, false, 3.0};
constexpr double kLeadPad = 9.0;  // inside the lead box
constexpr double kLeadBar = 4.0;  // its left bar
constexpr Rgb kLeadFill{0.95, 0.96, 0.98};

Style cell_style(Tone tone) {
  Style s = kCell;
  if (tone == Tone::Pass) s.color = kPass;
  if (tone == Tone::Fail) s.color = kFail, s.weight = PANGO_WEIGHT_BOLD;
  if (tone == Tone::Muted) s.color = kGrey;
  return s;
}

// ---------------------------------------------------------------------------------------
// Owners of the C objects.
struct GObjectDeleter {
  void operator()(void* p) const { g_object_unref(p); }
};
using plot::Context;
using plot::Surface;
using Layout = std::unique_ptr<PangoLayout, GObjectDeleter>;
using PangoCtx = std::unique_ptr<PangoContext, GObjectDeleter>;

/// Page numbers learnt by the first pass.
struct Plan {
  std::vector<int> section_page;
  int pages = 0;
};

/// One line of a laid-out paragraph, relative to the layout's top (pt).
struct LineBox {
  double top, advance, baseline, x;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return s;
}

// A string value for a Cairo attribute list: quoted, with ' and \ escaped.
std::string attr_string(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'' || c == '\\') out += '\\';
    out += c;
  }
  return out + "'";
}

// Destination names for the sections: the model's id when it is a plain, unique word (so
// report.pdf#summary works), else "section-<n>".
std::vector<std::string> destinations(const ReportModel& m) {
  std::vector<std::string> out;
  std::set<std::string> seen;
  const std::regex plain("[A-Za-z0-9_.-]+");
  for (size_t i = 0; i < m.sections.size(); ++i) {
    const std::string& id = m.sections[i].id;
    std::string name = std::regex_match(id, plain) && !seen.count(id) ? id : "section-" + std::to_string(i + 1);
    seen.insert(name);
    out.push_back(name);
  }
  return out;
}

// ---------------------------------------------------------------------------------------
// Composes the whole document onto `cr`, page by page. Run twice: the first run (on a
// surface that discards its output) records the page of every section and the page count,
// which the second run prints in the contents and the footers.
class Composer {
 public:
  Composer(cairo_t* cr, cairo_surface_t* surface, const ReportModel& m, std::string report_dir, const Plan* known)
      : cr_(cr), surface_(surface), m_(m), report_dir_(std::move(report_dir)), known_(known), dest_(destinations(m)) {
    // The font check of the plot library: a clear error when no font is installed.
    { plot::Text font_check(cr_); }
    pango_.reset(pango_cairo_create_context(cr_));
    pango_cairo_context_set_resolution(pango_.get(), 72.0);  // points, not 96 dpi pixels
    cairo_font_options_t* options = cairo_font_options_create();
    cairo_font_options_set_hint_metrics(options, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_hint_style(options, CAIRO_HINT_STYLE_NONE);
    pango_cairo_context_set_font_options(pango_.get(), options);
    cairo_font_options_destroy(options);
    plan_.section_page.assign(m.sections.size(), 0);
  }

  Plan run() {
    title_page();
    for (size_t i = 0; i < m_.sections.size(); ++i) {
      if (i == 0) running_ = m_.sections[0].title, new_page();  // the body starts on page 2
      section(m_.sections[i], i);
    }
    cairo_show_page(cr_);
    check();
    plan_.pages = page_;
    return plan_;
  }

 private:
  // --- text -----------------------------------------------------------------------------
  Layout make(std::string_view text, const Style& s, double width, PangoAlignment align = PANGO_ALIGN_LEFT,
              bool ellipsize = false) const {
    Layout l(pango_layout_new(pango_.get()));
    PangoFontDescription* fd = pango_font_description_new();
    pango_font_description_set_family(fd, s.mono ? "DejaVu Sans Mono" : "DejaVu Sans");
    pango_font_description_set_size(fd, static_cast<int>(std::lround(s.size * PANGO_SCALE)));
    pango_font_description_set_weight(fd, s.weight);
    pango_font_description_set_style(fd, s.slant);
    pango_layout_set_font_description(l.get(), fd);
    pango_font_description_free(fd);
    pango_layout_set_text(l.get(), text.data(), static_cast<int>(text.size()));
    if (width > 0) {
      pango_layout_set_width(l.get(), static_cast<int>(width * PANGO_SCALE));
      pango_layout_set_wrap(l.get(), PANGO_WRAP_WORD_CHAR);
    }
    if (ellipsize) pango_layout_set_ellipsize(l.get(), PANGO_ELLIPSIZE_END);
    pango_layout_set_alignment(l.get(), align);
    pango_layout_set_spacing(l.get(), static_cast<int>(s.leading * PANGO_SCALE));
    return l;
  }

  static double height(PangoLayout* l) {
    PangoRectangle logical;
    pango_layout_get_extents(l, nullptr, &logical);
    return static_cast<double>(logical.height) / PANGO_SCALE;
  }

  static std::vector<LineBox> lines(PangoLayout* l) {
    std::vector<LineBox> out;
    PangoLayoutIter* it = pango_layout_get_iter(l);
    do {
      PangoRectangle logical;
      pango_layout_iter_get_line_extents(it, nullptr, &logical);
      out.push_back({static_cast<double>(logical.y) / PANGO_SCALE, 0.0,
                     static_cast<double>(pango_layout_iter_get_baseline(it)) / PANGO_SCALE,
                     static_cast<double>(logical.x) / PANGO_SCALE});
    } while (pango_layout_iter_next_line(it));
    pango_layout_iter_free(it);
    // A line's advance reaches the next line's top (so it includes the leading).
    for (size_t i = 0; i < out.size(); ++i)
      out[i].advance = (i + 1 < out.size() ? out[i + 1].top : height(l)) - out[i].top;
    return out;
  }

  void show(PangoLayout* l, const Rgb& c, double x, double y) const {
    cairo_set_source_rgb(cr_, c.r, c.g, c.b);
    cairo_move_to(cr_, x, y);
    pango_cairo_show_layout(cr_, l);
    cairo_new_path(cr_);
  }

  void show(std::string_view text, const Style& s, double x, double y, double width,
            PangoAlignment align = PANGO_ALIGN_LEFT, bool ellipsize = false) const {
    Layout l = make(text, s, width, align, ellipsize);
    show(l.get(), s.color, x, y);
  }

  // --- drawing helpers ------------------------------------------------------------------
  void rule(double x0, double x1, double y, double width, const Rgb& c) const {
    cairo_set_source_rgb(cr_, c.r, c.g, c.b);
    cairo_set_line_width(cr_, width);
    cairo_move_to(cr_, x0, y);
    cairo_line_to(cr_, x1, y);
    cairo_stroke(cr_);
  }

  void fill(double x, double y, double w, double h, const Rgb& c) const {
    cairo_set_source_rgb(cr_, c.r, c.g, c.b);
    cairo_rectangle(cr_, x, y, w, h);
    cairo_fill(cr_);
  }

  void check() const {
    if (cairo_status_t st = cairo_status(cr_); st != CAIRO_STATUS_SUCCESS)
      throw OutputError(cairo_status_to_string(st));
  }

  // --- pages ----------------------------------------------------------------------------
  double remaining() const { return kBodyBottom - y_; }
  bool at_top() const { return y_ <= kBodyTop + 0.01; }

  // Starts a new page unless `h` fits on this one (or this page is still empty).
  void ensure(double h) {
    if (h > remaining() && !at_top()) new_page();
  }

  void new_page() {
    if (page_ > 0) {
      cairo_show_page(cr_);
      check();
    }
    ++page_;
    y_ = kBodyTop;
    furniture();
  }

  // The sections on this page: the one it starts in, and (known from the first pass) the last
  // one that begins on it, "3. Time histories – 5. Verification".
  std::string running_header() const {
    std::string last;
    if (known_)
      for (size_t i = 0; i < known_->section_page.size() && i < m_.sections.size(); ++i)
        if (known_->section_page[i] == page_) last = m_.sections[i].title;
    return last.empty() || last == running_ ? running_ : running_ + " \u2013 " + last;
  }

  // Running header (from page 2) and footer: config title, the sections on the page, page N of M.
  void furniture() const {
    if (page_ > 1) {
      show(m_.title, kRunning, kLeft, kHeaderTop, kTextW * 0.43, PANGO_ALIGN_LEFT, true);
      show(running_header(), kRunning, kLeft + kTextW * 0.45, kHeaderTop, kTextW * 0.55, PANGO_ALIGN_RIGHT, true);
      rule(kLeft, kLeft + kTextW, kHeaderRule, 0.4, kRule);
    }
    rule(kLeft, kLeft + kTextW, kFooterRule, 0.4, kRule);
    const std::string left = "recoil " + m_.kind + " \u00b7 " + m_.name;
    show(left, kRunning, kLeft, kFooterTop, kTextW * 0.7, PANGO_ALIGN_LEFT, true);
    const std::string total = known_ ? std::to_string(known_->pages) : "?";
    show("page " + std::to_string(page_) + " of " + total, kRunning, kLeft + kTextW * 0.7, kFooterTop, kTextW * 0.3,
         PANGO_ALIGN_RIGHT);
  }

  // --- first page: title, title block, contents ----------------------------------------
  void title_page() {
    new_page();
    y_ += 18;
    show("RECOIL SIMULATION \u00b7 " + upper(m_.kind), kKicker, kLeft, y_, kTextW);
    y_ += 20;
    Layout title = make(m_.title.empty() ? m_.name : m_.title, kTitle, kTextW);
    show(title.get(), kTitle.color, kLeft, y_);
    y_ += height(title.get()) + 6;
    Layout sub = make("Configuration \u201c" + m_.name + "\u201d", kSubtitle, kTextW);
    show(sub.get(), kSubtitle.color, kLeft, y_);
    y_ += height(sub.get()) + 10;
    rule(kLeft, kLeft + kTextW, y_, 1.6, kAccent);
    y_ += 22;

    title_block();
    y_ += 26;
    contents();
  }

  // The title block as a two-column key / value table.
  void title_block() {
    if (m_.title_block.empty()) return;
    const double key_w = kTextW * 0.28;
    const double value_w = kTextW - key_w;
    rule(kLeft, kLeft + kTextW, y_, 0.8, kInk);
    bool first = true;
    for (const auto& [key, value] : m_.title_block) {
      const std::string k = lower(key);
      const bool mono = k.find("hash") != std::string::npos || k.find("command") != std::string::npos;
      Layout kl = make(key, kKey, key_w - 2 * kCellPadX);
      Layout vl = make(value, mono ? kValueMono : kValue, value_w - 2 * kCellPadX);
      const double h = std::max(height(kl.get()), height(vl.get())) + 2 * 3.2;
      if (h > remaining() && !at_top()) {
        rule(kLeft, kLeft + kTextW, y_, 0.8, kInk);
        new_page();
        rule(kLeft, kLeft + kTextW, y_, 0.8, kInk);
        first = true;
      }
      if (!first) rule(kLeft, kLeft + kTextW, y_, 0.3, kRule);
      first = false;
      show(kl.get(), kKey.color, kLeft + kCellPadX, y_ + 3.2);
      show(vl.get(), kValue.color, kLeft + key_w + kCellPadX, y_ + 3.2);
      y_ += h;
    }
    rule(kLeft, kLeft + kTextW, y_, 0.8, kInk);
  }

  // Contents: one line per section with a dot leader and its page number, each a link.
  void contents() {
    if (m_.sections.empty()) return;
    Layout head = make("Contents", kHeading, kTextW);
    ensure(height(head.get()) + 40);
    show(head.get(), kHeading.color, kLeft, y_);
    y_ += height(head.get()) + 3;
    rule(kLeft, kLeft + kTextW, y_, 0.6, kAccent);
    y_ += 8;
    const double num_w = 36;
    const double title_w = kTextW - num_w - 24;
    for (size_t i = 0; i < m_.sections.size(); ++i) {
      const int page = known_ ? known_->section_page[i] : 0;
      Layout tl = make(m_.sections[i].title, kToc, title_w);
      Layout nl = make(page > 0 ? std::to_string(page) : "", kToc, num_w, PANGO_ALIGN_RIGHT);
      const double h = height(tl.get()) + 6;
      ensure(h);
      const std::vector<LineBox> ls = lines(tl.get());
      show(tl.get(), kToc.color, kLeft, y_);
      show(nl.get(), kToc.color, kLeft + kTextW - num_w, y_ + ls.back().top);
      // Dot leader on the baseline of the title's last line.
      PangoRectangle last;
      pango_layout_line_get_extents(pango_layout_get_line_readonly(tl.get(), pango_layout_get_line_count(tl.get()) - 1),
                                    nullptr, &last);
      const double x0 = kLeft + static_cast<double>(last.width) / PANGO_SCALE + 6;
      const double x1 = kLeft + kTextW - num_w - 4;
      if (x1 > x0) {
        const double dots[] = {0.0, 3.0};
        cairo_save(cr_);
        cairo_set_dash(cr_, dots, 2, 0);
        cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
        rule(x0, x1, y_ + ls.back().baseline - 0.5, 0.9, kGrey);
        cairo_restore(cr_);
      }
      const std::string attrs = "dest=" + attr_string(dest_[i]) + " rect=[" + std::to_string(kLeft) + " " +
                                std::to_string(y_) + " " + std::to_string(kTextW) + " " + std::to_string(h) + "]";
      cairo_tag_begin(cr_, CAIRO_TAG_LINK, attrs.c_str());
      cairo_tag_end(cr_, CAIRO_TAG_LINK);
      y_ += h;
    }
    check();
  }

  // --- sections -------------------------------------------------------------------------
  void section(const Section& s, size_t index) {
    Layout head = make(s.title, kHeading, kTextW);
    const double head_h = height(head.get()) + 3 + 9;
    const double before = at_top() ? 0.0 : kBeforeHeading;
    // Keep the heading with the start of its first block.
    const double keep = s.blocks.empty() ? 0.0 : keep_height(s.blocks.front());
    if (before + head_h + keep > remaining() && !at_top()) {
      running_ = s.title;
      new_page();
    } else {
      y_ += before;
    }
    plan_.section_page[index] = page_;
    const std::string dest = "name=" + attr_string(dest_[index]);
    cairo_tag_begin(cr_, CAIRO_TAG_DEST, dest.c_str());
    show(head.get(), kHeading.color, kLeft, y_);
    cairo_tag_end(cr_, CAIRO_TAG_DEST);
    y_ += height(head.get()) + 3;
    rule(kLeft, kLeft + kTextW, y_, 0.6, kAccent);
    y_ += 9;
    running_ = s.title;
    cairo_pdf_surface_add_outline(surface_, CAIRO_PDF_OUTLINE_ROOT, s.title.c_str(),
                                  ("dest=" + attr_string(dest_[index])).c_str(),
                                  static_cast<cairo_pdf_outline_flags_t>(0));
    for (const Block& b : s.blocks) {
      std::visit([this](const auto& block) { draw(block); }, b);
      check();
    }
  }

  // The height that must fit below a heading for the block to start on the same page.
  double keep_height(const Block& b) {
    if (const auto* p = std::get_if<Paragraph>(&b)) {
      if (p->lead) return lead_height(*p);
      Layout l = make(p->text, kBody, kTextW);
      const std::vector<LineBox> ls = lines(l.get());
      return ls.size() > 1 ? ls[0].advance + ls[1].advance : ls[0].advance;
    }
    if (const auto* t = std::get_if<Table>(&b)) {
      const TableLayout tl = lay_out(*t);
      double h = tl.caption_h + tl.header.h;
      for (size_t i = 0; i < std::min<size_t>(2, tl.rows.size()); ++i) h += tl.rows[i].h;
      return h;
    }
    if (const auto* f = std::get_if<Figure>(&b)) return figure_box(*f).total;
    return animation_box(std::get<Animation>(b)).total;
  }

  // --- paragraph: wrapped text, split between lines at a page break ---------------------
  // A lead paragraph: larger text in a shaded box with an accent bar, never split.
  Layout lead_layout(const Paragraph& p) const { return make(p.text, kLead, kTextW - kLeadBar - 2 * kLeadPad); }
  double lead_height(const Paragraph& p) const { return height(lead_layout(p).get()) + 2 * kLeadPad; }

  void draw_lead(const Paragraph& p) {
    Layout l = lead_layout(p);
    const double h = height(l.get()) + 2 * kLeadPad;
    ensure(h);
    fill(kLeft, y_, kTextW, h, kLeadFill);
    fill(kLeft, y_, kLeadBar, h, kAccent);
    show(l.get(), kLead.color, kLeft + kLeadBar + kLeadPad, y_ + kLeadPad);
    y_ += h + kAfterParagraph + 4;
  }

  void draw(const Paragraph& p) {
    if (p.lead) return draw_lead(p);
    Layout l = make(p.text, kBody, kTextW);
    const double h = height(l.get());
    if (h <= remaining()) {
      show(l.get(), kBody.color, kLeft, y_);
      y_ += h + kAfterParagraph;
      return;
    }
    const std::vector<LineBox> ls = lines(l.get());
    // No orphan: move the paragraph when fewer than two of its lines fit here.
    if (ls.size() > 2 && ls[0].advance + ls[1].advance > remaining()) new_page();
    cairo_set_source_rgb(cr_, kBody.color.r, kBody.color.g, kBody.color.b);
    for (size_t i = 0; i < ls.size(); ++i) {
      if (ls[i].advance > remaining() && !at_top()) {
        new_page();
        cairo_set_source_rgb(cr_, kBody.color.r, kBody.color.g, kBody.color.b);
      }
      cairo_move_to(cr_, kLeft + ls[i].x, y_ + (ls[i].baseline - ls[i].top));
      pango_cairo_show_layout_line(cr_, pango_layout_get_line_readonly(l.get(), static_cast<int>(i)));
      cairo_new_path(cr_);
      y_ += ls[i].advance;
    }
    y_ += kAfterParagraph;
  }

  // --- table: shaded header, thin rules, continued with its header on the next page -----
  struct RowLayout {
    std::vector<Layout> cells;
    std::vector<Rgb> colors;
    double h = 0;
  };
  struct TableLayout {
    std::vector<double> widths;
    RowLayout header;
    std::vector<RowLayout> rows;
    double caption_h = 0;
  };

  double text_width(std::string_view text, const Style& s) const {
    PangoRectangle logical;
    pango_layout_get_extents(make(text, s, -1).get(), nullptr, &logical);
    return static_cast<double>(logical.width) / PANGO_SCALE;
  }

  // A number never breaks inside a cell: each column is made at least as wide as its widest
  // number (a cell of numbers whole), the room taken from the columns that have more than
  // they need, in proportion to their spare width.
  void widen_for_numbers(const Table& t, std::vector<double>& widths) const {
    const size_t n = widths.size();
    std::vector<double> need(n, 0.0);
    for (const auto& r : t.rows)
      for (size_t c = 0; c < std::min(n, r.size()); ++c) {
        const Style& st = cell_style(r[c].tone);
        if (r[c].tone == Tone::Number)
          need[c] = std::max(need[c], text_width(r[c].text, st));
        else
          for (const auto& [begin, length] : number_runs(r[c].text))
            need[c] = std::max(need[c], text_width(std::string_view(r[c].text).substr(begin, length), st));
      }
    double short_by = 0.0, spare = 0.0;
    for (size_t c = 0; c < n; ++c) {
      need[c] = std::min(need[c] + 2 * kCellPadX + 0.5, kTextW / static_cast<double>(n) * 3.0);
      if (widths[c] < need[c])
        short_by += need[c] - widths[c];
      else
        spare += widths[c] - need[c];
    }
    if (short_by <= 0.0 || spare <= 0.0) return;
    const double give = std::min(1.0, short_by / spare), take = std::min(1.0, spare / short_by);
    for (size_t c = 0; c < n; ++c)
      widths[c] =
          widths[c] < need[c] ? widths[c] + take * (need[c] - widths[c]) : widths[c] - give * (widths[c] - need[c]);
  }

  TableLayout lay_out(const Table& t) const {
    TableLayout out;
    size_t n = t.header.size();
    for (const auto& r : t.rows) n = std::max(n, r.size());
    if (n == 0) return out;
    // Column widths: relative `widths` when given for every column, else equal.
    const bool given = t.widths.size() == n && std::all_of(t.widths.begin(), t.widths.end(),
                                                           [](double w) { return std::isfinite(w) && w > 0; });
    const double sum = given ? std::accumulate(t.widths.begin(), t.widths.end(), 0.0) : n;
    for (size_t c = 0; c < n; ++c) out.widths.push_back(kTextW * (given ? t.widths[c] : 1.0) / sum);
    widen_for_numbers(t, out.widths);
    // A column of numbers has its header right-aligned too.
    std::vector<bool> numeric(n, false);
    if (!t.rows.empty())
      for (size_t c = 0; c < t.rows.front().size(); ++c) numeric[c] = t.rows.front()[c].tone == Tone::Number;

    auto cell = [&](RowLayout& row, const std::string& text, const Style& s, bool right, size_t c) {
      row.cells.push_back(make(text, s, out.widths[c] - 2 * kCellPadX, right ? PANGO_ALIGN_RIGHT : PANGO_ALIGN_LEFT));
      row.colors.push_back(s.color);
      row.h = std::max(row.h, height(row.cells.back().get()) + 2 * kCellPadY);
    };
    if (!t.header.empty())
      for (size_t c = 0; c < n; ++c) cell(out.header, c < t.header.size() ? t.header[c] : "", kCellHead, numeric[c], c);
    for (const auto& r : t.rows) {
      RowLayout row;
      for (size_t c = 0; c < n; ++c) {
        const Cell empty;
        const Cell& v = c < r.size() ? r[c] : empty;
        cell(row, v.text, cell_style(v.tone), v.tone == Tone::Number, c);
      }
      out.rows.push_back(std::move(row));
    }
    if (!t.caption.empty()) out.caption_h = height(make(t.caption, kTableCaption, kTextW).get()) + 5;
    return out;
  }

  void draw_row(const RowLayout& row, const std::vector<double>& widths) const {
    double x = kLeft;
    for (size_t c = 0; c < row.cells.size(); ++c) {
      show(row.cells[c].get(), row.colors[c], x + kCellPadX, y_ + kCellPadY);
      x += widths[c];
    }
  }

  // Caption and header at the top of the table (and again on each continuation page).
  void table_top(const Table& t, const TableLayout& tl, bool continued) {
    if (!t.caption.empty() || continued) {
      const std::string caption = t.caption.empty() ? "(continued)"
                                  : continued       ? t.caption + " (continued)"
                                                    : t.caption;
      Layout l = make(caption, kTableCaption, kTextW);
      show(l.get(), kTableCaption.color, kLeft, y_);
      y_ += height(l.get()) + 5;
    }
    rule(kLeft, kLeft + kTextW, y_, 0.8, kInk);
    if (!tl.header.cells.empty()) {
      fill(kLeft, y_ + 0.4, kTextW, tl.header.h - 0.4, kHeaderFill);
      draw_row(tl.header, tl.widths);
      y_ += tl.header.h;
      rule(kLeft, kLeft + kTextW, y_, 0.5, kInk);
    }
  }

  void draw(const Table& t) {
    const TableLayout tl = lay_out(t);
    if (tl.widths.empty()) return;
    if (!at_top()) y_ += kBeforeTable;
    double keep = tl.caption_h + tl.header.h;
    for (size_t i = 0; i < std::min<size_t>(3, tl.rows.size()); ++i) keep += tl.rows[i].h;
    ensure(keep);
    table_top(t, tl, false);
    for (size_t i = 0; i < tl.rows.size(); ++i) {
      const RowLayout& row = tl.rows[i];
      if (row.h > remaining()) {
        rule(kLeft, kLeft + kTextW, y_, 0.8, kInk);
        new_page();
        table_top(t, tl, true);
      } else if (i > 0) {
        rule(kLeft, kLeft + kTextW, y_, 0.25, kRule);
      }
      draw_row(row, tl.widths);
      y_ += row.h;
    }
    rule(kLeft, kLeft + kTextW, y_, 0.8, kInk);
    y_ += kAfterTable;
  }

  // --- figure: vector plot with its title above and caption below, never split ----------
  struct Box {
    Layout title, caption;
    double title_h = 0, caption_h = 0, w = 0, h = 0, total = 0;
  };

  // Fits a w x (w * aspect) picture with its title and caption into one page body.
  Box box(const std::string& title, const std::string& caption, const Style& caption_style, double aspect) const {
    Box b;
    if (!title.empty()) {
      b.title = make(title, kFigureTitle, kTextW);
      b.title_h = height(b.title.get()) + 5;
    }
    if (!caption.empty()) {
      b.caption = make(caption, caption_style, kTextW);
      b.caption_h = height(b.caption.get()) + 5;
    }
    b.w = kTextW;
    b.h = b.w * aspect;
    const double room = kBodyBottom - kBodyTop - b.title_h - b.caption_h;
    if (b.h > room) b.h = room, b.w = b.h / aspect;
    b.total = b.title_h + b.h + b.caption_h;
    return b;
  }

  Box figure_box(const Figure& f) const {
    if (!(std::isfinite(f.aspect) && f.aspect > 0))
      throw OutputError("figure '" + f.id + "': aspect must be positive, got " + std::to_string(f.aspect));
    return box(f.title, f.caption, kFigureCaption, f.aspect);
  }

  // Title above, picture (drawn by `picture(x, y, w, h)`) centred, caption below.
  template <class Picture>
  void place(const Box& b, Picture picture, double after) {
    ensure(b.total);
    if (b.title) show(b.title.get(), kFigureTitle.color, kLeft, y_);
    y_ += b.title_h;
    picture(kLeft + (kTextW - b.w) / 2, y_, b.w, b.h);
    y_ += b.h + 5;
    if (b.caption) show(b.caption.get(), kFigureCaption.color, kLeft, y_);
    y_ += b.caption_h - 5 + after;
  }

  void draw(const Figure& f) {
    const Box b = figure_box(f);
    // The report Figure's title and caption are printed by the page; drop the spec's own.
    plot::Figure spec = f.spec;
    if (!f.title.empty()) spec.title.clear();
    if (!f.caption.empty()) spec.caption.clear();
    place(
        b, [&](double x, double y, double w, double h) { plot::draw_on_page(cr_, spec, x, y, w, h); }, kAfterFigure);
  }

  // --- animation: the contact sheet, embedded at the text width, with its note ----------
  Surface contact_sheet(const Animation& a) const {
    if (a.contact_sheet.empty()) throw OutputError("the animation has no contact sheet");
    const std::string path = (std::filesystem::path(report_dir_) / a.contact_sheet).string();
    Surface img(cairo_image_surface_create_from_png(path.c_str()));
    if (cairo_status_t st = cairo_surface_status(img.get()); st != CAIRO_STATUS_SUCCESS)
      throw OutputError("cannot read the contact sheet '" + path + "': " + cairo_status_to_string(st));
    return img;
  }

  Box animation_box(const Animation& a) const { return animation_box(a, contact_sheet(a).get()); }

  Box animation_box(const Animation& a, cairo_surface_t* img) const {
    const double aspect =
        static_cast<double>(cairo_image_surface_get_height(img)) / std::max(1, cairo_image_surface_get_width(img));
    return box("", a.note, kFigureCaption, aspect > 0 ? aspect : a.sheet_aspect);
  }

  void draw(const Animation& a) {
    Surface img = contact_sheet(a);
    const int iw = cairo_image_surface_get_width(img.get());
    const int ih = cairo_image_surface_get_height(img.get());
    const Box b = animation_box(a, img.get());
    place(
        b,
        [&](double x, double y, double w, double h) {
          cairo_save(cr_);
          cairo_translate(cr_, x, y);
          cairo_scale(cr_, w / std::max(1, iw), h / std::max(1, ih));
          cairo_set_source_surface(cr_, img.get(), 0, 0);
          cairo_pattern_set_filter(cairo_get_source(cr_), CAIRO_FILTER_GOOD);
          cairo_paint(cr_);
          cairo_restore(cr_);
          cairo_set_source_rgb(cr_, kRule.r, kRule.g, kRule.b);
          cairo_set_line_width(cr_, 0.5);
          cairo_rectangle(cr_, x, y, w, h);
          cairo_stroke(cr_);
        },
        kAfterFigure);
  }

  cairo_t* cr_;
  cairo_surface_t* surface_;
  const ReportModel& m_;
  std::string report_dir_;
  const Plan* known_;  ///< page numbers from the first pass; null during it
  std::vector<std::string> dest_;
  PangoCtx pango_;
  Plan plan_;
  int page_ = 0;
  double y_ = kBodyTop;
  std::string running_;
};

// Composes `m` onto `surface` and finishes it (which writes the file, if any).
Plan compose(cairo_surface_t* surface, const ReportModel& m, const std::string& report_dir, const Plan* known) {
  if (cairo_status_t st = cairo_surface_status(surface); st != CAIRO_STATUS_SUCCESS)
    throw OutputError(cairo_status_to_string(st));
  Plan plan;
  {
    Context cr(cairo_create(surface));
    if (cairo_status_t st = cairo_status(cr.get()); st != CAIRO_STATUS_SUCCESS)
      throw OutputError(cairo_status_to_string(st));
    plan = Composer(cr.get(), surface, m, report_dir, known).run();
  }
  cairo_surface_finish(surface);
  if (cairo_status_t st = cairo_surface_status(surface); st != CAIRO_STATUS_SUCCESS)
    throw OutputError(cairo_status_to_string(st));
  return plan;
}

// "recoil <version>" from the title block (a label containing "version"), else this build's.
std::string creator(const ReportModel& m) {
  for (const auto& [key, value] : m.title_block)
    if (lower(key).find("version") != std::string::npos && !value.empty())
      return lower(value).rfind("recoil", 0) == 0 ? value : "recoil " + value;
#ifdef RECOIL_VERSION
  return std::string("recoil ") + RECOIL_VERSION;
#else
  return "recoil";
#endif
}

// The creation date from a title-block entry labelled "date...", as ISO 8601 for Cairo;
// empty (no date in the PDF) when there is none, so the output never depends on the clock.
std::string creation_date(const ReportModel& m) {
  const std::regex date(R"(\s*(\d{4})-(\d{2})-(\d{2})(?:[ T](\d{2}):(\d{2})(?::(\d{2}))?)?\s*(Z|UTC)?.*)");
  for (const auto& [key, value] : m.title_block) {
    if (lower(key).rfind("date", 0) != 0) continue;
    std::smatch d;
    if (!std::regex_match(value, d, date)) continue;
    auto part = [&](int i) { return d[i].matched ? d[i].str() : std::string("00"); };
    return d[1].str() + "-" + d[2].str() + "-" + d[3].str() + "T" + part(4) + ":" + part(5) + ":" + part(6) +
           (d[7].matched ? "Z" : "");
  }
  return "";
}

}  // namespace

void write_pdf(const ReportModel& m, const std::string& report_dir, const std::string& pdf_path) {
  const std::string what = "cannot write PDF '" + pdf_path + "': ";
  // Pass 1, onto a PDF surface without output: where every section starts, how many pages.
  Plan plan;
  try {
    Surface dry(cairo_pdf_surface_create_for_stream(nullptr, nullptr, kPageW, kPageH));
    plan = compose(dry.get(), m, report_dir, nullptr);
  } catch (const OutputError& e) {
    throw OutputError(what + e.what());
  }

  // Pass 2, the document itself, into memory (plot::append_to_string: Cairo never sees the file);
  // the bytes go to it in one files::write_atomic (exit 4 naming the path).
  std::string bytes;
  Surface pdf(cairo_pdf_surface_create_for_stream(plot::append_to_string, &bytes, kPageW, kPageH));
  if (cairo_status_t st = cairo_surface_status(pdf.get()); st != CAIRO_STATUS_SUCCESS)
    throw OutputError(what + cairo_status_to_string(st));
  try {
    cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_TITLE, (m.title.empty() ? m.name : m.title).c_str());
    cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_SUBJECT,
                                   ("Recoil " + m.kind + ", configuration " + m.name).c_str());
    cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_CREATOR, creator(m).c_str());
    // Cairo 1.16 stamps the clock's time unless told otherwise; "" leaves the date out.
    cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_CREATE_DATE, creation_date(m).c_str());
    const Plan written = compose(pdf.get(), m, report_dir, &plan);
    if (written.pages != plan.pages || written.section_page != plan.section_page)
      throw OutputError("internal: the two layout passes disagree on the page numbers");
    cairo_surface_finish(pdf.get());
    if (cairo_status_t st = cairo_surface_status(pdf.get()); st != CAIRO_STATUS_SUCCESS)
      throw OutputError(cairo_status_to_string(st));
  } catch (const OutputError& e) {
    throw OutputError(what + e.what());
  }
  pdf.reset();
  try {
    files::write_atomic(pdf_path, bytes);
  } catch (const OutputError& e) {  // "cannot write 'x.pdf': why" as "cannot write PDF 'x.pdf': why"
    const std::string text = e.what(), head = "cannot write " + files::in_quotes(pdf_path) + ": ";
    throw OutputError(what + (text.starts_with(head) ? text.substr(head.size()) : text));
  }
}

}  // namespace recoil::report
