// The measurement-file reader: what it accepts, and the exact message of every rejection.
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>

#include "common/error.h"
#include "common/text.h"
#include "config/measurement.h"
#include "model/channels.h"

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
  // The list of channels is the channel table's (a new channel is one row there).
  const std::string known = "(known: t, " + model::channel_list() + ")";
  EXPECT_TRUE(known.starts_with("(known: t, phi, x_r, y_r, s, x_s, F_h, F_v, M_h, ")) << known;
  EXPECT_EQ(error_of("t,x_r,xr\n0,0,0\n"), "data.csv:1:3: unknown channel 'xr', did you mean 'x_r'? " + known);
  EXPECT_EQ(error_of("t,x_r,x_r\n0,0,0\n"), "data.csv:1:3: column 'x_r' given twice");
  EXPECT_EQ(error_of("t,x_r\n0,0\n1e-5,0,3\n"), "data.csv:3: expected 2 cells, got 3");
  EXPECT_EQ(error_of("# sgma.x_r: 1\nt,x_r\n0,0\n"),
            "data.csv:1: unknown metadata key 'sgma.x_r', did you mean 'sigma.x_r'? "
            "(keys: set, note, sigma.<channel>, marker.<name>, acc.<name>, rate.<channel>, lowpass.<channel>, "
            "delay.<channel>, separator, decimal)");
  EXPECT_EQ(error_of("# sigma.x_r: -1\nt,x_r\n0,0\n"), "data.csv:1: sigma.x_r: must be > 0, got '-1'");
  EXPECT_EQ(error_of("# sigma.x_r: 3 N\nt,x_r\n0,0\n"),
            "data.csv:1: sigma.x_r: unit of the wrong dimension: expected m (or a unit of the same "
            "dimension), got '3 N'");
  EXPECT_EQ(error_of("# set: breech.Pmax=9000\nt,x_r\n0,0\n"),
            "data.csv:1: set: unknown key 'breech.Pmax', did you mean 'breech.P_max'?");
  EXPECT_EQ(error_of("# just a comment\nt,x_r\n0,0\n"),
            "data.csv:1: expected a metadata line '# key: value' "
            "(keys: set, note, sigma.<channel>, marker.<name>, acc.<name>, rate.<channel>, lowpass.<channel>, "
            "delay.<channel>, separator, decimal), got 'just a comment'");
  EXPECT_EQ(error_of(""), "data.csv: empty measurement file (expected a header 't,...' and rows)");
  EXPECT_EQ(error_of("# note: only metadata\n"), "data.csv: no header line");
  EXPECT_EQ(error_of("t,x_r\n"), "data.csv: no data rows after the header (line 1)");
  EXPECT_EQ(error_of("t\n0\n"), "data.csv:1: no measured channel besides 't' " + known);
}

TEST(Measurement, ReportsEveryProblemInLineOrder) {
  EXPECT_EQ(error_of("# sigma.q: 1\nt,x_r\n0,x\n0,1\n"),
            "data.csv:1: sigma: unknown channel 'q', did you mean 's'? (channels: " + model::channel_list() +
                ")\ndata.csv:3:2: x_r: not a number, got \"x\"");
}

// A record in which nothing moves is no shot (a dead sensor, a broken export): one error line
// naming each channel's value, before any fit runs; one channel that changes is enough.
TEST(Measurement, ARecordInWhichNoChannelChangesIsRejected) {
  EXPECT_EQ(error_of("t,s,phi\n0,0,0.1\n1e-4,0,0.1\n2e-4,,0.1\n3e-4,0,0.1\n"),
            "data.csv:1: every channel is constant (s = 0, phi = 0.1 over 4 rows): nothing moves, so there is no shot "
            "to fit (a dead sensor or a broken export?); a record needs at least one channel that changes");
  EXPECT_EQ(error_of("t,s,phi\n0,0,0.1\n1e-4,0,0.1\n2e-4,0,0.1\n3e-4,0,0.2\n"), "");
}

TEST(Measurement, MissingFileIsAnInputError) {
  try {
    config::read_measurement("/nonexistent/data.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "cannot read measurement file '/nonexistent/data.csv': No such file or directory");
  }
}

TEST(Measurement, ReadsASpreadsheetExportWithBomCrlfSemicolonsAndUnitsInTheHeader) {
  const auto m = parse_measurement(
      "\xEF\xBB\xBF# note: exported\r\n"
      "time [ms];phi [deg];s [mm];F_h [kN]\r\n"
      "0;0.5;0;0.001\r\n"
      "0.05;-1.5;2.5;-0.25\r\n",
      "export.csv");
  EXPECT_EQ(m.notes, (std::vector<std::string>{"exported"}));
  EXPECT_EQ(m.channels, (std::vector<std::string>{"phi", "s", "F_h"}));
  ASSERT_EQ(m.t.size(), 2u);
  EXPECT_DOUBLE_EQ(m.t[1], 5e-5);
  EXPECT_DOUBLE_EQ(m.values[0][0], 0.5 * std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(m.values[1][1], 2.5e-3);
  EXPECT_DOUBLE_EQ(m.values[2][1], -250.0);
}

TEST(Measurement, ReadsTabsAndADeclaredSeparator) {
  const auto tabs = parse_measurement("t\tx_r [um]\n0\t1\n1e-5\t2\n", "tabs.csv");
  EXPECT_EQ(tabs.channels, (std::vector<std::string>{"x_r"}));
  EXPECT_DOUBLE_EQ(tabs.values[0][1], 2e-6);
  // Declared: ';' although the header has more commas (a free-text unit would be odd, but a
  // declaration always wins over detection).
  const auto declared = parse_measurement("# separator: ;\nt;s\n0;0\n1e-5;1e-6\n", "semi.csv");
  EXPECT_EQ(declared.channels, (std::vector<std::string>{"s"}));
  EXPECT_EQ(error_of("# separator: |\nt,s\n0,0\n"), "data.csv:1: separator: expected ',', ';' or tab, got '|'");
}

TEST(Measurement, ReadsMarkerAndAccelerometerDeclarationsAndSensors) {
  const auto m = parse_measurement(
      "# marker.front: slide -90 mm, 12 mm\n"
      "# marker.frame: receiver -0.02 -0.03\n"
      "# acc.grip: receiver 10 mm, -50 mm\n"
      "# rate.acc.grip.u: 5 kHz\n"
      "# lowpass.acc.grip.u: 2 kHz, order 4\n"
      "# lowpass.marker.front.x: 3 kHz\n"
      "# delay.marker.front.x: 20 us\n"
      "t,marker.front.x [mm],marker.frame.y,acc.grip.u [g],acc.grip.v [m/s^2]\n"
      "0,1,2,1,3\n",
      "rig.csv");
  EXPECT_EQ(m.channels, (std::vector<std::string>{"marker.front.x", "marker.frame.y", "acc.grip.u", "acc.grip.v"}));
  EXPECT_EQ(m.markers.at("front").body, model::Body::Slide);
  EXPECT_DOUBLE_EQ(m.markers.at("front").u, -0.09);
  EXPECT_DOUBLE_EQ(m.markers.at("front").v, 0.012);
  EXPECT_DOUBLE_EQ(m.point("marker.frame.y").v, -0.03);
  EXPECT_DOUBLE_EQ(m.point("acc.grip.v").v, -0.05);
  EXPECT_DOUBLE_EQ(m.values[2][0], 9.80665);
  EXPECT_DOUBLE_EQ(m.values[0][0], 1e-3);
  EXPECT_EQ(m.sensor("acc.grip.u").rate, 5000.0);
  EXPECT_EQ(m.sensor("acc.grip.u").lowpass, 2000.0);
  EXPECT_EQ(m.sensor("acc.grip.u").order, 4);
  EXPECT_EQ(m.sensor("marker.front.x").order, 1);
  EXPECT_DOUBLE_EQ(m.sensor("marker.front.x").delay, 2e-5);
  EXPECT_EQ(m.sensor("acc.grip.v"), config::SensorSpec{});

  // Written back (SI) and read again: the same declarations and values.
  const auto back = parse_measurement(config::measurement_csv(m), "rig.csv");
  EXPECT_EQ(back.channels, m.channels);
  EXPECT_EQ(back.values, m.values);
  EXPECT_EQ(back.sensors, m.sensors);
  EXPECT_EQ(back.markers.size(), 2u);
  EXPECT_EQ(back.markers.at("front").u, m.markers.at("front").u);
  EXPECT_EQ(back.accelerometers.at("grip").v, m.accelerometers.at("grip").v);
}

TEST(Measurement, RejectsSensorChannelsWithoutTheirDeclarationAndBadUnits) {
  EXPECT_EQ(error_of("t,marker.m1.x\n0,0\n"),
            "data.csv:1:2: marker.m1.x: no '# marker.m1: receiver|slide u v' line declares where the marker is");
  EXPECT_EQ(error_of("t,x_r [N]\n0,0\n"), "data.csv:1:2: x_r: unit 'N' is not a unit of m");
  EXPECT_EQ(error_of("t [parsec],x_r\n0,0\n"), "data.csv:1:1: t: unknown unit 'parsec'");
  EXPECT_EQ(error_of("# marker.m1: barrel 0 0\nt,x_r\n0,0\n"),
            "data.csv:1: marker.m1: expected 'receiver|slide u v' (body coordinates, m or with a unit), got "
            "'barrel 0 0'");
  EXPECT_EQ(error_of("# lowpass.s: 2 kHz, order 11\nt,s\n0,0\n"),
            "data.csv:1: lowpass.s: order: expected an integer in [1, 8], got '11'");
}

// A bad column, an unsorted or reversed time axis, a missing column: one line each.
TEST(Measurement, OneBadColumnOrTimeAxisIsOneErrorLineHoweverLongTheFile) {
  std::string bad_column = "t,x_r,s\n", reversed = "t,x_r\n", narrow = "t,x_r,s\n";
  for (int i = 0; i < 3000; ++i) {
    const std::string t = std::to_string(i * 1e-5);
    bad_column += t + ",abc,0\n";
    reversed += std::to_string((3000 - i) * 1e-5) + ",0\n";
    narrow += t + ",0\n";
  }
  EXPECT_EQ(error_of(bad_column),
            "data.csv:2:2: x_r: not a number, got \"abc\" (and 2999 more bad cells in this column)");
  EXPECT_EQ(error_of(reversed),
            "data.csv:3:1: t: must be strictly increasing, got 0.02999 after 0.03 (and 2998 more rows out of "
            "order); the rows are in reverse order");
  EXPECT_EQ(error_of(narrow), "data.csv:2: expected 3 cells, got 2 (and 2999 more rows of the wrong width)");
}

TEST(Measurement, NonFiniteCellsAreRejectedAndLongCellsClipped) {
  EXPECT_EQ(error_of("t,x_r\n0,inf\n"), "data.csv:2:2: x_r: must be finite, got inf");
  EXPECT_EQ(error_of("t,x_r\n0,1e999\n"), "data.csv:2:2: x_r: must be finite, got 1e999");
  EXPECT_EQ(error_of("t,x_r\n0,\n"), "data.csv:1:2: x_r: no values (every cell of the column is empty)");
  const std::string secret(5000, 'S');
  const std::string e = error_of("t,x_r\n0," + secret + "\n");
  EXPECT_EQ(e,
            "data.csv:2:2: x_r: not a number, got \"" + secret.substr(0, text::kEchoChars) + "... (5000 characters)\"");
  const std::string m = error_of("# note: x\n# " + secret + "\nt,x_r\n0,0\n");
  EXPECT_LT(m.size(), 300u) << m;
}

TEST(Measurement, ListsAtMostAFewProblemsAndCountsTheRest) {
  std::string text;
  for (int i = 0; i < 100; ++i) text += "# bogus" + std::to_string(i) + ": 1\n";
  text += "t,x_r\n0,0\n";
  const std::string e = error_of(text);
  EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), static_cast<long>(config::kMaxProblems));
  EXPECT_TRUE(e.ends_with("data.csv: 95 more problems not listed")) << e;
}
