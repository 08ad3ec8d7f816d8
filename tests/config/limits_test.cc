// Hostile and extreme configurations: every limit of [limits.run] is enforced before work
// starts, with a message that names the key, the value, the limit and how to raise it; errors
// stay a screenful; no file's contents are echoed; special files are refused.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "common/error.h"
#include "common/limits.h"
#include "common/metric_info.h"
#include "common/text.h"
#include "config/input_file.h"
#include "config/loader.h"
#include "config/schema.h"
#include "config_support.h"
#include "tests/utf8_check.h"

namespace recoil::config {
namespace {

namespace fs = std::filesystem;
using testing::error_of;
using testing::load_error;
using testing::test_dir;

size_t lines_of(const std::string& s) { return std::count(s.begin(), s.end(), '\n') + 1; }

TEST(Limits, ATableHeaderNestedAHundredThousandDeepIsRefusedBeforeParsing) {
  std::string header = "[a";
  for (int i = 0; i < 100000; ++i) header += ".a";
  const std::string e = load_error("title = \"x\"\n" + header + "]\nk = 1\n");
  EXPECT_NE(e.find("t.toml:2: nesting depth 100001"), std::string::npos) << e;
  EXPECT_NE(e.find("limits.run.max_depth"), std::string::npos) << e;
  EXPECT_EQ(lines_of(e), 1u) << e;
}

TEST(Limits, DeepArraysInlineTablesAndDottedKeysAreRefusedAlike) {
  for (const std::string open : {"[", "{a=", "a."}) {
    std::string deep = open == "a." ? "" : "v = ";
    for (int i = 0; i < 50000; ++i) deep += open;
    const std::string e = load_error(deep + (open == "a." ? "b = 1" : "1") + "\n");
    EXPECT_NE(e.find("nesting depth"), std::string::npos) << open << ": " << e.substr(0, 200);
  }
}

TEST(Limits, BracketsAndDotsInsideStringsAndCommentsDoNotCountAsNesting) {
  const std::string deep(200, '[');
  const Config c = load_from_string(
      "title = \"" + deep + "...\"  # " + deep + "\n# '" + std::string(100, '{') + "'\n[pistol]\nm_s = \"0.25 kg\"\n",
      "t.toml");
  EXPECT_EQ(c.params.m_s, 0.25);
}

TEST(Limits, TheDepthLimitIsRaisedWithSetBecauseItIsCheckedBeforeTheFileIsRead) {
  std::string text = "v = ";
  for (int i = 0; i < 40; ++i) text += "[";
  for (int i = 0; i < 40; ++i) text += "]";
  EXPECT_NE(load_error(text).find("nesting depth 41"), std::string::npos);
  // Raised, the document parses and the unknown key is the only problem left.
  const std::string e = load_error(text, {"limits.run.max_depth=64"});
  EXPECT_NE(e.find("unknown top-level key 'v'"), std::string::npos) << e;
}

TEST(Limits, AMillionCharacterTitleIsRefusedWithoutEchoingIt) {
  const std::string e = load_error("title = \"" + std::string(1000000, 'T') + "\"\n");
  EXPECT_NE(e.find("t.toml:1: title: 1000000 characters, more than the limit of 256"), std::string::npos) << e;
  EXPECT_LT(e.size(), 300u);
}

TEST(Limits, SimulatedTimeAndStudySizeAreBoundedBeforeAnythingRuns) {
  std::string e = load_error("[series]\ninterval = 1e308\n");
  EXPECT_NE(e.find("series.shots x series.interval"), std::string::npos) << e;
  EXPECT_NE(e.find("limits.run.max_sim_time"), std::string::npos) << e;
  e = load_error("[series]\nshots = 1000\ninterval = \"1e6 s\"\n");
  EXPECT_NE(e.find("1e+09 s of simulated time"), std::string::npos) << e;
  std::string ks = "[study]\nk_values = [";
  for (int i = 0; i < 20000; ++i) ks += std::to_string(500 + i) + ",";
  ks.back() = ']';
  e = load_error(ks + "\n");
  EXPECT_NE(e.find("20003 variants, more than the limit of 100"), std::string::npos) << e;
  // The limits are the configuration's own: raised, the same study loads.
  EXPECT_EQ(load_from_string(ks + "\n[limits.run]\nmax_study_runs = 30000\n", "t.toml").study.k_values.size(), 20000u);
}

TEST(Limits, OutputSamplesAreEstimatedFromTheOutputStepAndCheckedAgainstTheLimit) {
  const Config c = load_default({"series.shots=4"});
  check_output_size(c, 1e-5, "--dt-out");  // the paper's series: 1e5 samples
  const std::string e = error_of([&] { check_output_size(c, 1e-9, "--dt-out"); });
  EXPECT_NE(e.find("--dt-out = 1e-09 s over series.shots x series.interval = 1 s: 1e+09 output samples"),
            std::string::npos)
      << e;
  EXPECT_NE(error_of([&] { check_output_size(c, 1e-300, "--dt-out"); }).find("max_samples"), std::string::npos);
  EXPECT_NE(error_of([&] { check_output_size(c, std::nan(""), "--dt-out"); }).find("finite number > 0"),
            std::string::npos);
  const Config raised = load_default({"series.shots=4", "limits.run.max_samples=2e9"});
  check_output_size(raised, 1e-9, "--dt-out");
}

TEST(Limits, RunLimitsKeepTheirDefaultsOutOfWrittenConfigurations) {
  const auto* k = find_key("limits.run", "max_samples");
  ASSERT_NE(k, nullptr);
  EXPECT_FALSE(k->get(load_default()));
  EXPECT_TRUE(k->get(load_default({"limits.run.max_samples=5e6"})));
  EXPECT_EQ(limits_from_sets({"pistol.m_s=0.3", "limits.run.max_config_bytes=100"}).max_config_bytes, 100);
}

TEST(Limits, NonFiniteNumbersAndEmptyListsAreRejectedForEveryKind) {
  EXPECT_NE(load_error("[pistol]\nm_s = nan\n").find("pistol.m_s: must be > 0, got nan"), std::string::npos);
  EXPECT_NE(load_error("[pistol]\nm_s = inf\n").find("pistol.m_s"), std::string::npos);
  EXPECT_NE(load_error("", {"pistol.a=-inf"}).find("must be finite"), std::string::npos);
  EXPECT_NE(load_error("[study]\nk_values = []\n").find("non-empty array"), std::string::npos);
  EXPECT_NE(load_error("[study]\nk_values = [1, nan]\n").find("study.k_values[1]"), std::string::npos);
  EXPECT_NE(load_error("", {"limits.run.max_samples=nan"}).find("limits.run.max_samples"), std::string::npos);
}

TEST(Limits, AHundredThousandUnknownKeysGiveAScreenfulAndACount) {
  std::string text;
  for (int i = 0; i < 100000; ++i) text += "key_" + std::to_string(i) + " = 1\n";
  const std::string e = load_error(text);
  EXPECT_LE(lines_of(e), ErrorList::kMaxLines + 1) << e.substr(0, 2000);
  EXPECT_NE(e.find("... and 99990 more problems not shown"), std::string::npos) << e.substr(e.size() - 200);
}

TEST(Limits, ABreechFileThatIsNotATableShowsAFewCharactersOfItAtMost) {
  const fs::path dir = test_dir();
  std::ofstream(dir / "shadow") << "root:$y$j9T$SECRETSALT$SECRETHASH:19000:0:99999:7:::\n"
                                << "daemon:*:19000:0:99999:7:::\nuser:$y$j9T$OTHERSECRET:19000:0:99999:7:::\n";
  const std::string e = load_error("[breech]\nmodel = \"table\"\nfile = \"" + (dir / "shadow").string() + "\"\n");
  EXPECT_NE(e.find("expected the header tau,P_s,Q"), std::string::npos) << e;
  // Its first characters only: the user and the start of the salt, never the hash or a second line.
  EXPECT_EQ(e.find("SECRETHASH"), std::string::npos) << e;
  EXPECT_EQ(e.find("OTHERSECRET"), std::string::npos) << e;
  EXPECT_EQ(e.find("daemon"), std::string::npos) << e;
  EXPECT_EQ(lines_of(e), 1u) << e;
}

TEST(Limits, ABadCellIsQuotedByItsFirstCharactersOnly) {
  const fs::path dir = test_dir();
  const std::string cell = "password" + std::string(text::kEchoChars, '9');
  std::ofstream(dir / "b.csv") << "tau,P_s,Q\n0,0,0\n1e-4," << cell << ",0\n";
  const std::string e = load_error("[breech]\nmodel = \"table\"\nfile = \"" + (dir / "b.csv").string() + "\"\n");
  EXPECT_NE(e.find("P_s: not a number, got \"" + cell.substr(0, text::kEchoChars) + "... (" +
                   std::to_string(cell.size()) + " characters)\""),
            std::string::npos)
      << e;
}

TEST(Limits, AnUnsortedBreechTableOfThousandsOfRowsIsOneLine) {
  const fs::path dir = test_dir();
  {
    std::ofstream f(dir / "b.csv");
    f << "tau,P_s,Q\n";
    for (int i = 3000; i > 0; --i) f << i * 1e-6 << ",1000,100\n";
  }
  const std::string e = load_error("[breech]\nmodel = \"table\"\nfile = \"" + (dir / "b.csv").string() + "\"\n");
  EXPECT_EQ(lines_of(e), 1u) << e.substr(0, 1000);
  EXPECT_NE(e.find("and 2998 more rows not above the previous"), std::string::npos) << e;
}

TEST(Limits, AThousandBadRowsGiveAScreenfulAndACount) {
  const fs::path dir = test_dir();
  {
    std::ofstream f(dir / "b.csv");
    f << "tau,P_s,Q\n";
    for (int i = 0; i < 3000; ++i) f << i * 1e-6 << ";1000;100\n";
  }
  const std::string e = load_error("[breech]\nmodel = \"table\"\nfile = \"" + (dir / "b.csv").string() + "\"\n");
  EXPECT_LE(lines_of(e), ErrorList::kMaxLines + 1) << e.substr(0, 1000);
  EXPECT_NE(e.find("... and 2990 more problems"), std::string::npos) << e;
}

TEST(Limits, DevicesFifosAndDirectoriesAreRefusedWithoutReading) {
  const fs::path dir = test_dir();
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);  // no writer: a read would block for ever
  std::string why;
  EXPECT_FALSE(read_text_file("/dev/zero", &why));
  EXPECT_EQ(why, "is a character device, not a regular file");
  EXPECT_FALSE(read_text_file((dir / "fifo").string(), &why));
  EXPECT_EQ(why, "is a FIFO, not a regular file");
  EXPECT_FALSE(read_text_file(dir.string(), &why));
  EXPECT_EQ(why, "is a directory, not a regular file");
  EXPECT_NE(error_of([] { load_config("/dev/zero"); }).find("cannot read config '/dev/zero': is a character device"),
            std::string::npos);
  EXPECT_NE(load_error("[breech]\nfile = \"/dev/zero\"\n").find("breech.file: cannot read '/dev/zero'"),
            std::string::npos);
}

TEST(Limits, AFileOverItsSizeLimitIsRefusedAndReadingStopsAtTheLimit) {
  const fs::path dir = test_dir();
  std::ofstream(dir / "big.toml") << "title = \"" << std::string(5 << 20, 'x') << "\"\n";
  const std::string e = error_of([&] { load_config((dir / "big.toml").string()); });
  EXPECT_NE(e.find("5242891 bytes, more than the limit of 4194304"), std::string::npos) << e;
  EXPECT_NE(e.find("--set limits.run.max_config_bytes=N"), std::string::npos) << e;
  // Raised from the command line, the file is read (and its title is then too long).
  const std::string raised =
      error_of([&] { load_config((dir / "big.toml").string(), {"limits.run.max_config_bytes=1e7"}); });
  EXPECT_NE(raised.find("title: 5242880 characters"), std::string::npos) << raised;
  std::string why;
  EXPECT_FALSE(read_text_file((dir / "big.toml").string(), &why, 1000));
  EXPECT_NE(why.find("more than the limit of 1000"), std::string::npos) << why;
}

TEST(Limits, ALineLongerThanTheLimitIsOneProblemAndIsNotSplit) {
  const NumericCsv csv = parse_numeric_csv("tau,P_s,Q\n" + std::string(100, '1') + "\n0,1,2\n", "b.csv", 50);
  ASSERT_EQ(csv.problems.size(), 1u);
  EXPECT_EQ(csv.problems[0].text.find("b.csv:2: 100 characters, more than the limit of 50"), 0u)
      << csv.problems[0].text;
  EXPECT_EQ(csv.rows.size(), 1u);
}

// The characters of a valid UTF-8 string.
size_t characters(std::string_view s) {
  return static_cast<size_t>(std::count_if(s.begin(), s.end(), [](char c) { return (c & 0xC0) != 0x80; }));
}

TEST(Echo, ShowsTheFirstCharactersAndTheLengthAndNeverCutsACharacterInTwo) {
  EXPECT_EQ(text::echo("short"), "short");
  const std::string n(text::kEchoChars, 'n');
  EXPECT_EQ(text::echo(n), n);
  EXPECT_EQ(text::echo(n + "xyz"), n + "... (" + std::to_string(text::kEchoChars + 3) + " characters)");
  // A two-byte character on the cut is shown whole or not at all, and counts as one character.
  const std::string e = std::string(text::kEchoChars - 1, 'a') + "\xc3\xa9\xc3\xa9zz";
  EXPECT_EQ(text::echo(e), std::string(text::kEchoChars - 1, 'a') + "\xc3\xa9... (" +
                               std::to_string(text::kEchoChars + 3) + " characters)");
}

TEST(Echo, EscapesControlCharactersAndBytesThatAreNotUtf8) {
  EXPECT_EQ(text::echo("\x1b[31mred\x1b[0m"), "\\x1b[31mred\\x1b[0m");
  EXPECT_EQ(text::echo("a\nb\tc\x7f"), "a\\x0ab\\x09c\\x7f");
  EXPECT_EQ(text::echo("m_\xe9"), "m_\\xe9");                // Latin-1, not UTF-8
  EXPECT_EQ(text::echo("\xc0\xaf"), "\\xc0\\xaf");           // an overlong '/'
  EXPECT_EQ(text::echo("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
  EXPECT_EQ(text::echo("\xc2\x9b"
                       "2J"),
            "\\u009b2J");  // C1 CSI
  EXPECT_EQ(text::echo("abc\xe2\x80\xae"
                       "fed"),
            "abc\\u202efed");                                       // right-to-left override
  EXPECT_EQ(text::echo("\xc3\xa9t\xc3\xa9"), "\xc3\xa9t\xc3\xa9");  // valid UTF-8 stays
  EXPECT_EQ(text::visible(text::visible("\x1b\xe9")), text::visible("\x1b\xe9"));
}

TEST(Echo, RandomBytesGiveBoundedValidUtf8WithoutControlCharacters) {
  std::mt19937 rng(23);
  std::uniform_int_distribution<int> byte(0, 255), length(0, 200);
  for (int trial = 0; trial < 20000; ++trial) {
    std::string s(static_cast<size_t>(length(rng)), '\0');
    for (auto& c : s) c = static_cast<char>(byte(rng));
    if (trial % 2) s = std::string(static_cast<size_t>(trial % 40), 'a') + "\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80" + s;
    const std::string out = text::echo(s);
    ASSERT_TRUE(test_utf8::valid(out)) << trial;
    for (char c : out) ASSERT_FALSE(static_cast<unsigned char>(c) < 0x20 || c == 0x7f) << trial;
    // The quoted part: at most kEchoChars input characters, each at most 6 visible ones ("\u202e").
    const size_t cut = out.rfind("... (");
    const std::string shown = cut == std::string::npos ? out : out.substr(0, cut);
    ASSERT_LE(characters(shown), 6 * text::kEchoChars) << trial;
    ASSERT_LE(out.size(), 6 * text::kEchoChars + 24) << trial;
    ASSERT_TRUE(test_utf8::valid(text::visible(s))) << trial;
  }
}

TEST(MetricTable, EveryLimitableMetricHasALimitsKeyWithTheSameMeaning) {
  size_t limitable = 0;
  for (const auto& m : metric_table()) {
    const Key* k = find_key("limits", m.name);
    if (!m.limitable) {
      EXPECT_EQ(k, nullptr) << m.name;
      continue;
    }
    ++limitable;
    ASSERT_NE(k, nullptr) << m.name;
    EXPECT_EQ(k->dim, m.dim) << m.name;
    EXPECT_EQ(k->meaning, "upper design limit: " + std::string(m.meaning));
  }
  EXPECT_GE(limitable, 10u);
}

TEST(Schema, EveryRuleAcrossKeysNamesNumericKeysThatExist) {
  const Config c = load_default();
  for (const auto& rule : cross_rules()) {
    const size_t dot = rule.key.rfind('.');
    const std::string section = dot == std::string::npos ? "" : rule.key.substr(0, dot);
    EXPECT_NE(find_key(section, dot == std::string::npos ? rule.key : rule.key.substr(dot + 1)), nullptr) << rule.key;
    EXPECT_NO_THROW(rule.check(c)) << rule.key;
  }
}

}  // namespace
}  // namespace recoil::config
