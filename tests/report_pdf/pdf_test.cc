#include "report/pdf.h"

#include <cairo.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "common/error.h"
#include "tests/app/cli_support.h"
#include "tests/plot/figures.h"

namespace recoil::report {
namespace {

namespace fs = std::filesystem;
using cli::command_output;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// A contact sheet: a grid of grey frames with a dark bar moving across, like the real one.
void write_contact_sheet(const std::string& path) {
  cairo_surface_t* s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 960, 480);
  cairo_t* cr = cairo_create(s);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  for (int i = 0; i < 8; ++i) {
    const int column = i % 4, row = i / 4;  // 4 frames per row
    const double x = column * 240.0, y = row * 240.0;
    cairo_set_source_rgb(cr, 0.93, 0.94, 0.95);
    cairo_rectangle(cr, x + 4, y + 4, 232, 232);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.25, 0.28, 0.32);
    cairo_rectangle(cr, x + 30 + 12 * i, y + 100, 140, 30);
    cairo_fill(cr);
  }
  cairo_destroy(cr);
  cairo_surface_write_to_png(s, path.c_str());
  cairo_surface_destroy(s);
}

Table metrics_table() {
  Table t;
  t.caption = "Metrics of the run and design limits";
  t.header = {"Quantity", "Value", "Limit", "Verdict"};
  t.widths = {3, 1.2, 1.2, 1};
  t.rows = {
      {{"Peak hand force"}, {"412.5 N", Tone::Number}, {"450 N", Tone::Number}, {"pass", Tone::Pass}},
      {{"Peak climb phi"}, {"7.83 deg", Tone::Number}, {"6.00 deg", Tone::Number}, {"fail", Tone::Fail}},
      {{"Back in battery"}, {"18.2 ms", Tone::Number}, {"-", Tone::Muted}, {"n/a", Tone::Muted}},
  };
  return t;
}

// 80 parameter rows: too many for one page.
Table parameter_table() {
  Table t;
  t.caption = "Every parameter of the configuration";
  t.header = {"Symbol", "Meaning", "Value", "Unit", "Provenance"};
  t.widths = {1, 3.2, 1.1, 0.8, 1.4};
  for (int i = 1; i <= 80; ++i) {
    const std::string k = std::to_string(i);
    t.rows.push_back({{"k_" + k},
                      {"Stiffness of spring number " + k + " between the slide and the frame"},
                      {std::to_string(1000 + 7 * i) + ".0", Tone::Number},
                      {"N/m"},
                      {i % 5 == 0 ? "user" : "docs/parameters.md", i % 5 == 0 ? Tone::Plain : Tone::Muted}});
  }
  return t;
}

ReportModel sample_model() {
  ReportModel m;
  m.name = "p64";
  m.title = "P-64 pistol, default load <test> & check";
  m.title_block = {{"Program version", "0.1.0"},
                   {"Date", "2024-05-01 10:20:30"},
                   {"Configuration hash", "sha256:3f2a9c0d5e7b41a8c6d2e0f9b8a7c6d5e4f3a2b1c0d9e8f7a6b5c4d3e2f1a0b9"},
                   {"Command", "recoil report reports/p64.toml --out reports/out/p64"}};

  Section summary{"summary", "1. Summary", {}};
  summary.blocks.push_back(
      Paragraph{"The slide recoils 42.1 mm and returns to battery in 18.2 ms. Values < limits & "
                "margins: the caf\u00e9 test, 12 \u00b5m of drift, 7.83\u00b0 of climb. This sentence "
                "goes on long enough to wrap across several lines of the text column so that the "
                "paragraph layout, its leading and its right edge can be judged on the page."});
  summary.blocks.push_back(metrics_table());

  Section config{"configuration", "2. The configuration", {}};
  config.blocks.push_back(Paragraph{"Every parameter, with its origin."});
  config.blocks.push_back(parameter_table());

  Section histories{"time-histories", "3. Time histories", {}};
  Figure f;
  f.id = "time_histories";
  f.title = "Muzzle rise over the firing cycle";
  f.caption = "The muzzle climbs to its peak after bullet exit and recovers before the next shot.";
  f.spec.panels = {plot::test::rise_panel()};
  f.aspect = 0.55;
  histories.blocks.push_back(f);
  histories.blocks.push_back(Paragraph{"The phases are shaded; events are marked."});

  Section animation{"animation", "4. Animation", {}};
  Animation a;
  a.contact_sheet = "anim/contact_sheet.png";
  a.note = "Contact sheet of 8 frames, receiver motion x5.";
  animation.blocks.push_back(a);

  Section verification{"verification", "5. Verification", {}};
  for (int i = 0; i < 4; ++i)
    verification.blocks.push_back(
        Paragraph{"Energy balance closes to 1e-9 J. The solver took 1234 steps with 7890 right-hand "
                  "side evaluations at a relative tolerance of 1e-10."});

  m.sections = {summary, config, histories, animation, verification};
  m.downloads = {{"summary.json", "summary.json"}};
  return m;
}

class ReportPdf : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("recoil_report_pdf_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "anim");
    write_contact_sheet((dir_ / "anim/contact_sheet.png").string());
  }
  void TearDown() override {
    if (!std::getenv("RECOIL_KEEP_TEST_PDF")) fs::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const ReportModel& m, const std::string& name = "report.pdf") {
    const std::string pdf = path(name);
    write_pdf(m, dir_.string(), pdf);
    return pdf;
  }
  static int pages(const std::string& pdf) {
    std::smatch match;
    const std::string info = command_output("pdfinfo '" + pdf + "'");
    if (!std::regex_search(info, match, std::regex(R"(Pages:\s+(\d+))"))) return -1;
    return std::stoi(match[1]);
  }
  static std::string page_text(const std::string& pdf, int page) {
    const std::string p = std::to_string(page);
    return command_output("pdftotext -f " + p + " -l " + p + " '" + pdf + "' -");
  }
  fs::path dir_;
};

TEST_F(ReportPdf, IsAnA4DocumentOfASensibleNumberOfPages) {
  const std::string pdf = write(sample_model());
  const std::string info = command_output("pdfinfo '" + pdf + "'");
  EXPECT_TRUE(contains(info, "595.28 x 841.89 pts (A4)")) << info;
  const int n = pages(pdf);
  EXPECT_GE(n, 4) << info;
  EXPECT_LE(n, 9) << info;
}

TEST_F(ReportPdf, TextHoldsTheSectionTitlesValuesSpecialCharactersAndFooters) {
  const std::string pdf = write(sample_model());
  const std::string text = command_output("pdftotext '" + pdf + "' -");
  for (const char* s :
       {"1. Summary", "2. The configuration", "3. Time histories", "4. Animation", "5. Verification", "412.5 N",
        "1560.0", "caf\u00e9", "12 \u00b5m", "7.83\u00b0", "Values < limits & margins",
        "P-64 pistol, default load <test> & check", "Muzzle rise over the firing cycle", "receiver motion x5"})
    EXPECT_TRUE(contains(text, s)) << "missing: " << s;
  const std::string total = std::to_string(pages(pdf));
  EXPECT_TRUE(contains(page_text(pdf, 2), "page 2 of " + total));
  EXPECT_TRUE(contains(page_text(pdf, 1), "page 1 of " + total));
}

TEST_F(ReportPdf, FirstPageHasTheTitleBlockAndContentsWithPageNumbers) {
  const std::string pdf = write(sample_model());
  const std::string first = page_text(pdf, 1);
  for (const char* s :
       {"P-64 pistol", "Program version", "0.1.0", "Configuration hash", "Contents", "1. Summary", "5. Verification"})
    EXPECT_TRUE(contains(first, s)) << "missing on page 1: " << s;
  // Each contents entry's page number is the page its heading is on.
  const std::string dests = command_output("pdfinfo -dests '" + pdf + "'");
  const std::pair<const char*, const char*> sections[] = {{"summary", "1. Summary"},
                                                          {"configuration", "2. The configuration"},
                                                          {"time-histories", "3. Time histories"},
                                                          {"animation", "4. Animation"},
                                                          {"verification", "5. Verification"}};
  for (const auto& [id, title] : sections) {
    std::smatch match;
    ASSERT_TRUE(std::regex_search(dests, match, std::regex(std::string(R"((\d+) +\[.*")") + id + "\""))) << id << "\n"
                                                                                                         << dests;
    const int page = std::stoi(match[1]);
    EXPECT_GE(page, 2) << id;
    EXPECT_TRUE(contains(page_text(pdf, page), title)) << id << " not on page " << page;
    // The contents line reads "<title> ... <page>".
    EXPECT_TRUE(std::regex_search(first, std::regex(std::string(title) + R"([^\n]*\n*\s*)" + std::to_string(page))))
        << title << " " << page << "\n"
        << first;
  }
  // The contents lines are links; the outline (bookmarks) has one entry per section.
  const std::string bytes = read_bytes(pdf);
  size_t links = 0;
  for (size_t at = 0; (at = bytes.find("/Subtype /Link", at)) != std::string::npos; ++at) ++links;
  EXPECT_EQ(links, 5u);
  EXPECT_TRUE(contains(bytes, "/Outlines"));
  EXPECT_TRUE(contains(bytes, "/Count 5") || contains(bytes, "/Count -5"));
}

TEST_F(ReportPdf, LongTableContinuesOnTheNextPageWithItsHeaderRepeated) {
  const std::string pdf = write(sample_model());
  int first = 0, last = 0;
  for (int p = 1; p <= pages(pdf); ++p) {
    const std::string t = page_text(pdf, p);
    if (!first && contains(t, "spring number 1 between")) first = p;
    if (contains(t, "spring number 80 between")) last = p;
  }
  ASSERT_GT(first, 0);
  ASSERT_GT(last, first) << "80 rows must not fit on one page";
  const std::string cont = page_text(pdf, first + 1);
  EXPECT_TRUE(contains(cont, "Every parameter of the configuration (continued)")) << cont;
  for (const char* h : {"Symbol", "Meaning", "Provenance"})
    EXPECT_TRUE(contains(cont, h)) << "header not repeated: " << h;
}

TEST_F(ReportPdf, FontsAreEmbedded) {
  const std::string pdf = write(sample_model());
  std::istringstream fonts(command_output("pdffonts '" + pdf + "'"));
  std::string line;
  int n = 0;
  for (int i = 0; std::getline(fonts, line); ++i) {
    if (i < 2 || line.empty()) continue;  // the two header lines
    std::istringstream tokens(line);
    std::vector<std::string> t{std::istream_iterator<std::string>(tokens), {}};
    ASSERT_GE(t.size(), 6u) << line;
    EXPECT_EQ(t[t.size() - 5], "yes") << "not embedded: " << line;
    ++n;
  }
  EXPECT_GE(n, 2);  // at least regular and bold
}

TEST_F(ReportPdf, MetadataComesFromTheModelAndTheOutputIsDeterministic) {
  const std::string a = write(sample_model(), "a.pdf");
  const std::string b = write(sample_model(), "b.pdf");
  const std::string info = command_output("pdfinfo '" + a + "'");
  EXPECT_TRUE(contains(info, "P-64 pistol, default load <test> & check")) << info;
  EXPECT_TRUE(std::regex_search(info, std::regex(R"(Creator:\s+recoil 0\.1\.0)"))) << info;
  EXPECT_TRUE(contains(info, "May  1 10:20:30 2024")) << info;
  EXPECT_EQ(read_bytes(a), read_bytes(b));
}

TEST_F(ReportPdf, NoDateInTheTitleBlockMeansNoCreationDate) {
  ReportModel m = sample_model();
  m.title_block.erase(m.title_block.begin() + 1);
  const std::string info = command_output("pdfinfo '" + write(m) + "'");
  EXPECT_FALSE(contains(info, "CreationDate")) << info;
}

TEST_F(ReportPdf, UnwritablePathThrowsOutputErrorNamingIt) {
  const std::string bad = path("no/such/dir/report.pdf");
  try {
    write_pdf(sample_model(), dir_.string(), bad);
    FAIL() << "no exception";
  } catch (const OutputError& e) {
    EXPECT_TRUE(contains(e.what(), "cannot write PDF '" + bad + "'")) << e.what();
  }
}

TEST_F(ReportPdf, MissingContactSheetThrowsNamingItAndLeavesNoFile) {
  fs::remove(dir_ / "anim/contact_sheet.png");
  const std::string pdf = path("report.pdf");
  try {
    write_pdf(sample_model(), dir_.string(), pdf);
    FAIL() << "no exception";
  } catch (const OutputError& e) {
    EXPECT_TRUE(contains(e.what(), "cannot write PDF '" + pdf + "'")) << e.what();
    EXPECT_TRUE(contains(e.what(), "anim/contact_sheet.png")) << e.what();
  }
  EXPECT_FALSE(fs::exists(pdf));
}

TEST_F(ReportPdf, NonPositiveFigureAspectThrows) {
  ReportModel m = sample_model();
  std::get<Figure>(m.sections[2].blocks[0]).aspect = 0;
  try {
    write(m);
    FAIL() << "no exception";
  } catch (const OutputError& e) {
    EXPECT_TRUE(contains(e.what(), "figure 'time_histories': aspect must be positive")) << e.what();
  }
}

TEST_F(ReportPdf, ParagraphLongerThanAPageBreaksBetweenLinesWithNothingLostOrRepeated) {
  ReportModel m;
  m.name = "long";
  m.title = "A long paragraph";
  std::string text;
  for (int i = 1; i <= 1200; ++i) text += "word" + std::to_string(i) + "x ";
  m.sections = {{"long", "1. Long", {Paragraph{text}}}};
  const std::string pdf = write(m);
  ASSERT_EQ(pages(pdf), 4);  // title page, and the paragraph over three pages
  const std::string all = command_output("pdftotext '" + pdf + "' -");
  for (int i = 1; i <= 1200; ++i) {
    const std::string w = "word" + std::to_string(i) + "x";
    const size_t at = all.find(w);
    ASSERT_NE(at, std::string::npos) << w;
    EXPECT_EQ(all.find(w, at + 1), std::string::npos) << w << " twice";
  }
}

TEST_F(ReportPdf, AnEmptyModelStillGivesAFirstPage) {
  ReportModel m;
  m.name = "empty";
  const std::string pdf = write(m);
  EXPECT_EQ(pages(pdf), 1);
  EXPECT_TRUE(contains(page_text(pdf, 1), "page 1 of 1"));
}

// Words of page `page` with their boxes (pt, origin top left), from pdftotext -bbox.
struct Word {
  double x0, y0, x1, y1;
  std::string text;
};
std::vector<Word> page_words(const std::string& pdf, int page) {
  const std::string p = std::to_string(page);
  const std::string xml = command_output("pdftotext -bbox -f " + p + " -l " + p + " '" + pdf + "' -");
  std::vector<Word> out;
  const std::regex word(
      R"re(<word xMin="([0-9.]+)" yMin="([0-9.]+)" xMax="([0-9.]+)" yMax="([0-9.]+)">([^<]*)</word>)re");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), word); it != std::sregex_iterator(); ++it)
    out.push_back({std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4]), (*it)[5]});
  return out;
}

TEST_F(ReportPdf, NumbersStayWholeOnOneLineInNarrowCells) {
  // Nine columns, the numeric ones given a sliver of the width: without room made for them,
  // "1.032e+04" would break inside, as it did in the variant tables.
  ReportModel m;
  m.name = "narrow";
  m.title = "Narrow cells";
  Section s{"t", "1. Table", {}};
  Table t;
  t.header = {"variant", "a", "b", "c", "d", "e", "f", "g", "note"};
  t.widths = {3, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 3};
  for (int i = 0; i < 3; ++i) {
    std::vector<Cell> row{{"variant " + std::to_string(i)}};
    for (int c = 0; c < 7; ++c) row.push_back({"1.032e+04", Tone::Number});
    row.push_back({"k = -2.0466e-05 N/m after 27.3 ms"});
    t.rows.push_back(row);
  }
  s.blocks.push_back(t);
  m.sections = {s};
  const std::string pdf = write(m);
  int whole = 0, signed_whole = 0;
  for (int p = 1; p <= pages(pdf); ++p)
    for (const Word& w : page_words(pdf, p)) {
      whole += w.text == "1.032e+04";
      signed_whole += w.text == "-2.0466e-05";
      EXPECT_FALSE(w.text != "1.032e+04" && w.text.find("1.032") != std::string::npos) << "broken: " << w.text;
      EXPECT_FALSE(w.text != "-2.0466e-05" && w.text.find("2.04") != std::string::npos) << "broken: " << w.text;
    }
  EXPECT_EQ(whole, 21) << "every number cell on one line";
  EXPECT_EQ(signed_whole, 3) << "the number inside a text cell on one line";
}

TEST_F(ReportPdf, RunningHeadersNameTheSectionsOnTheirPage) {
  const std::string pdf = write(sample_model());
  const std::vector<std::string> titles{"1. Summary", "2. The configuration", "3. Time histories", "4. Animation",
                                        "5. Verification"};
  auto join = [](const std::vector<Word>& ws, bool header) {
    std::string out;
    for (const Word& w : ws)
      if ((w.y1 < 45.0) == header) out += w.text + " ";
    return out;
  };
  std::string running;  // the section in progress at the end of the previous page
  int headed_pages = 0;
  for (int p = 2; p <= pages(pdf); ++p) {
    const auto words = page_words(pdf, p);
    const std::string header = join(words, true), body = join(words, false);
    std::string last;
    for (const auto& t : titles)
      if (contains(body, t + " ")) last = t;
    const bool opens_with_heading =
        std::any_of(titles.begin(), titles.end(), [&](const std::string& t) { return body.rfind(t + " ", 0) == 0; });
    if (!running.empty() && !opens_with_heading) {
      EXPECT_TRUE(contains(header, running)) << "page " << p << " starts in " << running << ": " << header;
    }
    if (!last.empty()) {
      EXPECT_TRUE(contains(header, last)) << "page " << p << " has " << last << ": " << header;
      running = last;
      ++headed_pages;
    }
  }
  EXPECT_GE(headed_pages, 3);
}

}  // namespace
}  // namespace recoil::report
