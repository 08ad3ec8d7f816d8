#include "results/junit.h"

#include <cmath>
#include <cstdio>

namespace recoil::results {
namespace {

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // XML 1.0 allows no control characters but tab, newline and carriage return.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r')
          out += ' ';
        else
          out += c;
    }
  }
  return out;
}

std::string display_text(double si, units::Dim d) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", units::to_display(si, d));
  const auto sym = units::display(d).symbol;
  return std::string(buf) + (sym.empty() || sym == "-" ? "" : " " + std::string(sym));
}

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", std::isfinite(s) && s > 0 ? s : 0.0);
  return buf;
}

}  // namespace

std::string junit_xml(const std::vector<JunitSuite>& suites) {
  size_t tests = 0, failures = 0, errors = 0, skipped = 0;
  std::string body;
  for (const auto& s : suites) {
    const auto& a = s.assessment;
    const bool failed_run = a.status == Status::FailedRun;
    size_t f = 0;
    for (const auto& c : a.limits) f += !failed_run && !c.pass;
    const size_t n = 1 + a.limits.size();
    tests += n;
    failures += f;
    errors += failed_run;
    skipped += failed_run ? a.limits.size() : 0;
    const std::string cls = "recoil." + s.name;
    body += "  <testsuite name=\"" + xml_escape(s.name) + "\" tests=\"" + std::to_string(n) + "\" failures=\"" +
            std::to_string(f) + "\" errors=\"" + std::to_string(failed_run ? 1 : 0) + "\" skipped=\"" +
            std::to_string(failed_run ? a.limits.size() : 0) + "\" time=\"" + seconds(s.time_s) + "\">\n";
    if (!s.file.empty())
      body += "    <properties><property name=\"config\" value=\"" + xml_escape(s.file) + "\"/></properties>\n";
    body +=
        "    <testcase classname=\"" + xml_escape(cls) + "\" name=\"simulation\" time=\"" + seconds(s.time_s) + "\"";
    if (failed_run)
      body += ">\n      <error type=\"failed_run\" message=\"" + xml_escape(a.error) + "\">" + xml_escape(a.error) +
              "</error>\n    </testcase>\n";
    else
      body += "/>\n";
    for (const auto& c : a.limits) {
      const std::string rel(kind_relation(c.kind));
      const std::string name = c.metric + " " + rel + " " + display_text(c.limit, c.dim);
      body += "    <testcase classname=\"" + xml_escape(cls) + "\" name=\"" + xml_escape(name) + "\" time=\"0\"";
      if (failed_run) {
        body += ">\n      <skipped message=\"the run failed before the limit could be checked\"/>\n    </testcase>\n";
      } else if (!c.pass) {
        const std::string value = c.value ? display_text(*c.value, c.dim) : "no value";
        const std::string msg = c.metric + " = " + value + ", limit " + display_text(c.limit, c.dim) + " (" +
                                std::string(kind_name(c.kind)) + ")";
        body += ">\n      <failure type=\"limit\" message=\"" + xml_escape(msg) + "\">" + xml_escape(msg) +
                "</failure>\n    </testcase>\n";
      } else {
        body += "/>\n";
      }
    }
    body += "  </testsuite>\n";
  }
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"recoil report\" tests=\"" +
         std::to_string(tests) + "\" failures=\"" + std::to_string(failures) + "\" errors=\"" + std::to_string(errors) +
         "\" skipped=\"" + std::to_string(skipped) + "\">\n" + body + "</testsuites>\n";
}

}  // namespace recoil::results
