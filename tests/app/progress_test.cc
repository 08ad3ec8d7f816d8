// The progress reporter of the long commands: plain lines at most every interval off a
// terminal, always the final line, nothing with --quiet.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "common/progress.h"

namespace {

std::string contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  char buf[256];
  while (size_t n = std::fread(buf, 1, sizeof buf, f)) s.append(buf, n);
  return s;
}

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace

TEST(Progress, OffATerminalUpdatesWithinTheIntervalAreDroppedButTheFinalLineIsNot) {
  std::FILE* f = std::tmpfile();
  {
    recoil::Progress p("sweep", false, 3600.0, f, false);
    for (int i = 0; i < 100; ++i) p.update(i, 100, "points");
    p.finish("out/sweep.csv");
  }
  const std::string s = contents(f);
  EXPECT_EQ(lines(s), 2) << s;  // the first update, then the final line
  EXPECT_NE(s.find("recoil: sweep: 0/100 points\n"), std::string::npos) << s;
  EXPECT_NE(s.find("recoil: sweep: wrote out/sweep.csv ("), std::string::npos) << s;
  EXPECT_EQ(s.find('\r'), std::string::npos) << "no carriage returns in a log";
  std::fclose(f);
}

TEST(Progress, OffATerminalEveryUpdateAfterTheIntervalIsALine) {
  std::FILE* f = std::tmpfile();
  {
    recoil::Progress p("calibrate", false, 0.0, f, false);
    for (int i = 0; i < 5; ++i) p.update("iteration " + std::to_string(i));
  }
  EXPECT_EQ(lines(contents(f)), 5);
  std::fclose(f);
}

TEST(Progress, QuietPrintsNothingAtAll) {
  std::FILE* f = std::tmpfile();
  {
    recoil::Progress p("report", true, 0.0, f, false);
    p.update("p64: simulating");
    p.line("wrote one");
    p.finish("everything");
  }
  EXPECT_TRUE(contents(f).empty());
  std::fclose(f);
}

TEST(Progress, OnATerminalUpdatesRewriteOneLineAndTheFinalLineEndsIt) {
  std::FILE* f = std::tmpfile();
  {
    recoil::Progress p("sweep", false, 3600.0, f, true);
    for (int i = 1; i <= 3; ++i) p.update(i, 3, "points");
    p.finish("sweep/");
  }
  const std::string s = contents(f);
  EXPECT_EQ(lines(s), 1) << s;
  EXPECT_NE(s.find("\rrecoil: sweep: 3/3 points"), std::string::npos) << s;
  std::fclose(f);
}
