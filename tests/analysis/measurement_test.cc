// The measurement-file reader: what it accepts, and the exact message of every rejection.
#include <gtest/gtest.h>

#include "common/error.h"
#include "config/measurement.h"

using namespace recoil;
using config::parse_measurement;

namespace {

// The InputError text of parsing `text` as "data.csv", or "" if it parses.
std::string error_of(const std::string& text) {
  try {
    parse_measurement(text, "data.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Measurement, ReadsMetadataHeaderAndRows) {
  const auto m = parse_measurement(
      "# note: bench 3, camera at 20 kHz\n"
      "# set: breech.P_max=9 kN\n"
      "# set: spring.k = 1200\n"
      "# sigma.x_r: 0.02 mm\n"
      "# sigma.phi: 1e-4\n"
      "\n"
      "t,x_r,phi\n"
      "0,0,-0.0017\n"
      "5e-5, 1e-6, -0.0018\n",
      "data.csv");
  EXPECT_EQ(m.notes, (std::vector<std::string>{"bench 3, camera at 20 kHz"}));
  EXPECT_EQ(m.sets, (std::vector<std::string>{"breech.P_max=9 kN", "spring.k=1200"}));
  EXPECT_EQ(m.set_lines, (std::vector<int>{2, 3}));
  EXPECT_DOUBLE_EQ(m.sigma.at("x_r"), 2e-5);
  EXPECT_DOUBLE_EQ(m.sigma.at("phi"), 1e-4);
  EXPECT_EQ(m.channels, (std::vector<std::string>{"x_r", "phi"}));
  EXPECT_EQ(m.t, (std::vector<double>{0, 5e-5}));
  EXPECT_EQ(m.values[1], (std::vector<double>{-0.0017, -0.0018}));
  EXPECT_EQ(m.lines, (std::vector<int>{8, 9}));
  EXPECT_EQ(m.column("phi"), 1);
}

TEST(Measurement, WriterRoundTripsExactly) {
  config::Measurement m;
  m.name = "synth.csv";
  m.notes = {"synthetic"};
  m.sets = {"breech.P_max=9000"};
  m.sigma = {{"s", 1e-5}};
  m.channels = {"s", "F_h"};
  m.t = {0.0, 1e-5, 2e-5};
  m.values = {{0.0, 1.0 / 3.0, 2e-7}, {-1.5, 0.1, 12345.678901234}};
  const auto back = parse_measurement(config::measurement_csv(m), "synth.csv");
  EXPECT_EQ(back.notes, m.notes);
  EXPECT_EQ(back.sets, m.sets);
  EXPECT_EQ(back.sigma, m.sigma);
  EXPECT_EQ(back.channels, m.channels);
  EXPECT_EQ(back.t, m.t);
  EXPECT_EQ(back.values, m.values);
}

TEST(Measurement, RejectsEachProblemWithFileLineAndColumn) {
  EXPECT_EQ(error_of("t,x_r\n0,0\n1e-5,abc\n"), "data.csv:3:2: x_r: not a number, got \"abc\"");
  EXPECT_EQ(error_of("t,x_r\n0,nan\n"), "data.csv:2:2: x_r: must be finite, got nan");
  EXPECT_EQ(error_of("t,x_r\n0,0\n0,1\n"), "data.csv:3:1: t: must be strictly increasing, got 0 after 0");
  EXPECT_EQ(error_of("t,x_r\n0.1,0\n0.05,1\n"), "data.csv:3:1: t: must be strictly increasing, got 0.05 after 0.1");
  EXPECT_EQ(error_of("x_r,phi\n0,0\n"), "data.csv:1: no column 't' (time, s) in the header");
  EXPECT_EQ(error_of("t,x_r,xr\n0,0,0\n"),
            "data.csv:1:3: unknown channel 'xr', did you mean 'x_r'? (known: t, phi, x_r, y_r, s, "
            "x_s, F_h, F_v, M_h)");
  EXPECT_EQ(error_of("t,x_r,x_r\n0,0,0\n"), "data.csv:1:3: column 'x_r' given twice");
  EXPECT_EQ(error_of("t,x_r\n0,0\n1e-5,0,3\n"), "data.csv:3: expected 2 cells, got 3");
  EXPECT_EQ(error_of("# sgma.x_r: 1\nt,x_r\n0,0\n"),
            "data.csv:1: unknown metadata key 'sgma.x_r', did you mean 'sigma.x_r'? (keys: set, "
            "sigma.<channel>, note)");
  EXPECT_EQ(error_of("# sigma.x_r: -1\nt,x_r\n0,0\n"), "data.csv:1: sigma.x_r: must be > 0, got '-1'");
  EXPECT_EQ(error_of("# sigma.x_r: 3 N\nt,x_r\n0,0\n"),
            "data.csv:1: sigma.x_r: unit of the wrong dimension: expected m (or a unit of the same "
            "dimension), got '3 N'");
  EXPECT_EQ(error_of("# set: breech.Pmax=9000\nt,x_r\n0,0\n"),
            "data.csv:1: set: unknown key 'breech.Pmax', did you mean 'breech.P_max'?");
  EXPECT_EQ(error_of("# just a comment\nt,x_r\n0,0\n"),
            "data.csv:1: expected a metadata line '# key: value' (keys: set, sigma.<channel>, "
            "note), got 'just a comment'");
  EXPECT_EQ(error_of(""), "data.csv: empty measurement file (expected a header 't,...' and rows)");
  EXPECT_EQ(error_of("# note: only metadata\n"), "data.csv: no header line");
  EXPECT_EQ(error_of("t,x_r\n"), "data.csv: no data rows after the header (line 1)");
  EXPECT_EQ(error_of("t\n0\n"),
            "data.csv:1: no measured channel besides 't' (known: t, phi, x_r, "
            "y_r, s, x_s, F_h, F_v, M_h)");
}

TEST(Measurement, ReportsEveryProblemInLineOrder) {
  EXPECT_EQ(
      error_of("# sigma.q: 1\nt,x_r\n0,x\n0,1\n"),
      "data.csv:1: sigma: unknown channel 'q', did you mean 's'? (channels: phi, x_r, y_r, s, x_s, F_h, F_v, M_h)\n"
      "data.csv:3:2: x_r: not a number, got \"x\"");
}

TEST(Measurement, MissingFileIsAnInputError) {
  try {
    config::read_measurement("/nonexistent/data.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "cannot read measurement file '/nonexistent/data.csv': No such file or directory");
  }
}
