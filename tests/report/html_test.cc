// The HTML writer (report/html): numbers never break inside a table cell, and printed tables
// stay whole or repeat their header row.
#include "report/html.h"

#include <gtest/gtest.h>

#include <string>

namespace recoil::report {
namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

ReportModel model_with(const Table& t) {
  ReportModel m;
  m.name = "t";
  m.title = "Tables";
  m.sections = {Section{"s", "1. Tables", {t}}};
  return m;
}

TEST(Html, ANumberInsideTextIsKeptOnOneLineAndTheRestStaysEscaped) {
  Table t;
  t.header = {"key", "value"};
  t.rows = {{{"k <soft> & -1.032e+04 N/m, 27.3 ms"}, {"1.032e+04", Tone::Number}}};
  const std::string html = render_html(model_with(t), "test");
  EXPECT_TRUE(contains(html,
                       "k &lt;soft&gt; &amp; <span class=\"nobr\">-1.032e+04</span> N/m, "
                       "<span class=\"nobr\">27.3</span> ms"))
      << html;
  EXPECT_TRUE(contains(html, "<td class=\"number\">1.032e+04</td>")) << "a cell of numbers is kept whole by its class";
  EXPECT_TRUE(contains(html, "table.data .nobr { white-space: nowrap; }"));
  EXPECT_TRUE(contains(html, "table.data td.number {")) << "the number class";
  const auto rule = html.find("table.data td.number {");
  EXPECT_TRUE(contains(html.substr(rule, html.find('}', rule) - rule), "white-space: nowrap"));
}

TEST(Html, AShortTablePrintsWholeAndALongOneRepeatsItsHeaderRow) {
  Table small, big;
  small.header = big.header = {"i", "value"};
  for (int i = 0; i < 5; ++i) small.rows.push_back({{std::to_string(i)}, {"1.5", Tone::Number}});
  for (int i = 0; i < 80; ++i) big.rows.push_back({{std::to_string(i)}, {"1.5", Tone::Number}});
  const std::string a = render_html(model_with(small), "test"), b = render_html(model_with(big), "test");
  EXPECT_TRUE(contains(a, "<table class=\"data short\">"));
  EXPECT_TRUE(contains(b, "<table class=\"data\">"));
  EXPECT_TRUE(contains(b, "<thead><tr><th"));
  const auto print = b.find("@media print");
  ASSERT_NE(print, std::string::npos);
  const std::string css = b.substr(print);
  EXPECT_TRUE(contains(css, "table.data.short { break-inside: avoid; }"));
  EXPECT_TRUE(contains(css, "table.data thead { display: table-header-group; }"));
  EXPECT_TRUE(contains(css, ".table-wrap { overflow: visible; }")) << "a scrolling wrapper would stop both in print";
}

}  // namespace
}  // namespace recoil::report
