#include "config/loader.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>

#include "common/error.h"
#include "config/schema.h"
#include "config_support.h"

namespace recoil::config {
namespace {

namespace fs = std::filesystem;
using testing::error_of;
using testing::load_error;
using testing::test_dir;

void write_file(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// --- The embedded default ----------------------------------------------------------------

TEST(ConfigDefault, EqualsTheParamsDefaultsOfParametersMd) {
  const Config c = load_default();
  Config expected;
  expected.name = "p64";
  expected.title = "P-64, 9x18 mm Makarov: nominal model";
  for (const auto& k : schema()) EXPECT_EQ(k.get(c), k.get(expected)) << k.path();
  EXPECT_TRUE(c.limits.empty());
  EXPECT_TRUE(c.params.table.tau.empty());
  EXPECT_EQ(c.source_path, "");
}

TEST(ConfigDefault, IsTheTextOfReportsP64Toml) {
  EXPECT_EQ(default_config_text(), read_file(fs::path(RECOIL_SOURCE_DIR) / "reports/p64.toml"));
}

TEST(ConfigDefault, GivesEveryKeyOnALineOfItsOwn) {
  const Config c = load_default();
  for (const auto& k : schema()) {
    if (k.section.starts_with("limits") || k.section.starts_with("effects.")) continue;
    const Provenance& p = c.provenance.at(k.path());
    EXPECT_EQ(p.origin, Origin::Default) << k.path();
    EXPECT_TRUE(p.where.starts_with("p64.toml:")) << k.path() << " is missing from p64.toml";
  }
}

TEST(ConfigDefault, LoadsFromReportsP64TomlWithTheSameValues) {
  const Config file = load_config(std::string(RECOIL_SOURCE_DIR) + "/reports/p64.toml");
  const Config embedded = load_default();
  for (const auto& k : schema()) EXPECT_EQ(k.get(file), k.get(embedded)) << k.path();
  EXPECT_EQ(file.name, "p64");
  EXPECT_EQ(file.provenance.at("pistol.m_s").origin, Origin::File);
}

// --- Values ------------------------------------------------------------------------------

TEST(ConfigLoader, KeepsTheDefaultForEveryKeyLeftOut) {
  const Config c = load_from_string("[pistol]\nm_s = 0.25\n", "light.toml");
  EXPECT_EQ(c.params.m_s, 0.25);
  EXPECT_EQ(c.params.m_r, model::Params{}.m_r);
  EXPECT_EQ(c.params.k_hphi, model::Params{}.k_hphi);
  EXPECT_EQ(c.provenance.at("pistol.m_s").origin, Origin::File);
  EXPECT_EQ(c.provenance.at("pistol.m_s").where, "light.toml:2");
  EXPECT_EQ(c.provenance.at("pistol.m_r").origin, Origin::Default);
  EXPECT_EQ(c.source_text, "[pistol]\nm_s = 0.25\n");
}

TEST(ConfigLoader, NamesAConfigWithoutNameAfterItsFile) {
  const Config c = load_from_string("", "reports/p64_light.toml");
  EXPECT_EQ(c.name, "p64_light");
  EXPECT_EQ(c.title, "p64_light");
  EXPECT_EQ(load_from_string("name = \"x\"\n", "y.toml").name, "x");
}

TEST(ConfigLoader, ConvertsUnitStringsToSi) {
  const Config c = load_from_string(R"(
[slide]
s_max = "30 mm"
[breech]
P_max = "8.6 kN"
t_e = "0.375 ms"
[pistol]
m_s = "240 g"
J_r = "7000 g cm^2"
[hand]
k_hphi = "0.5 N m/deg"
[limits]
phi_max = "5 deg"
)",
                                    "u.toml");
  EXPECT_DOUBLE_EQ(c.params.s_max, 0.030);
  EXPECT_DOUBLE_EQ(c.params.P_max, 8600.0);
  EXPECT_DOUBLE_EQ(c.params.t_e, 3.75e-4);
  EXPECT_DOUBLE_EQ(c.params.m_s, 0.240);
  EXPECT_DOUBLE_EQ(c.params.J_r, 7.0e-4);
  EXPECT_DOUBLE_EQ(c.params.k_hphi, 0.5 * 180.0 / std::numbers::pi);
  ASSERT_EQ(c.limits.size(), 1u);
  EXPECT_EQ(c.limits[0].metric, "phi_max");
  EXPECT_DOUBLE_EQ(c.limits[0].value, 5.0 * std::numbers::pi / 180.0);
}

TEST(ConfigLoader, AcceptsIntegersWhereRealsAreExpected) {
  const Config c = load_from_string("[spring]\nk = 1200\n[report]\nt_start = 0\n", "i.toml");
  EXPECT_EQ(c.params.k, 1200.0);
  EXPECT_EQ(c.report.t_start, 0.0);
}

TEST(ConfigLoader, KeepsLimitsInMetricOrderWhateverTheFileOrder) {
  const Config c = load_from_string("[limits]\nF_h_max = 300\nphi_max = 0.2\ns_peak = \"29 mm\"\n", "l.toml",
                                    {"limits.phi_max=0.1"});
  ASSERT_EQ(c.limits.size(), 3u);
  EXPECT_EQ(c.limits[0].metric, "phi_max");
  EXPECT_EQ(c.limits[0].value, 0.1);
  EXPECT_EQ(c.limits[1].metric, "s_peak");
  EXPECT_EQ(c.limits[2].metric, "F_h_max");
}

TEST(ConfigLoader, ReadsStudyArraysWithUnits) {
  const Config c = load_from_string("[study]\nk_values = [\"0.5 N/mm\", 1000, 2.5e3]\nP_max_scale = [1]\n", "s.toml");
  EXPECT_EQ(c.study.k_values, (std::vector<double>{500.0, 1000.0, 2500.0}));
  EXPECT_EQ(c.study.P_max_scale, (std::vector<double>{1.0}));
}

TEST(ConfigLoader, LoadsTheBreechTableRelativeToTheConfigFile) {
  const fs::path dir = test_dir();
  write_file(dir / "breech.csv", "# measured\ntau,P_s,Q\n0,0,0\n1e-4,8000,900\n3e-4,+100,10\n");
  write_file(dir / "table.toml", "[breech]\nmodel = \"table\"\nfile = \"breech.csv\"\n");
  const Config c = load_config((dir / "table.toml").string());
  EXPECT_EQ(c.params.breech_model, model::BreechModel::Table);
  EXPECT_EQ(c.params.table_file, (dir / "breech.csv").string());
  EXPECT_EQ(c.params.table.tau, (std::vector<double>{0.0, 1e-4, 3e-4}));
  EXPECT_EQ(c.params.table.P_s, (std::vector<double>{0.0, 8000.0, 100.0}));
  EXPECT_EQ(c.params.table.Q, (std::vector<double>{0.0, 900.0, 10.0}));
}

// --- --set -------------------------------------------------------------------------------

TEST(ConfigSet, OverridesTheFileAndRecordsWhereEachValueCameFrom) {
  const Config c = load_from_string("[pistol]\nm_s = 0.25\nm_r = 0.4\n", "f.toml", {"pistol.m_s=0.26"});
  EXPECT_EQ(c.params.m_s, 0.26);
  EXPECT_EQ(c.provenance.at("pistol.m_s").origin, Origin::Set);
  EXPECT_EQ(c.provenance.at("pistol.m_s").where, "--set pistol.m_s=0.26");
  EXPECT_EQ(c.provenance.at("pistol.m_r").origin, Origin::File);
  EXPECT_EQ(c.provenance.at("hand.k_hx").origin, Origin::Default);
  EXPECT_STREQ(to_string(Origin::Set), "set");
  EXPECT_EQ(c.sets, (std::vector<std::string>{"pistol.m_s=0.26"}));
}

TEST(ConfigSet, ReadsUnitsQuotedOrBareAndTheLastOverrideWins) {
  EXPECT_DOUBLE_EQ(load_default({"slide.s_max=\"31 mm\""}).params.s_max, 0.031);
  EXPECT_DOUBLE_EQ(load_default({"slide.s_max=31 mm"}).params.s_max, 0.031);
  EXPECT_DOUBLE_EQ(load_default({"slide.s_max=31 mm", "slide.s_max=0.032"}).params.s_max, 0.032);
}

TEST(ConfigSet, ReadsStringsArraysAndTopLevelKeys) {
  const Config c = load_default({"name=my_pistol", "study.k_values=[700, 1400]", "series.shots=4"});
  EXPECT_EQ(c.name, "my_pistol");
  EXPECT_EQ(c.study.k_values, (std::vector<double>{700.0, 1400.0}));
  EXPECT_EQ(c.params.shots, 4);
}

// --- Bad configurations: the exact message -------------------------------------------------

TEST(ConfigLoader, RejectsNegativeSlideMassNamingFileLineAndKey) {
  EXPECT_EQ(load_error("name = \"x\"\n[pistol]\nm_s = -0.2\n"), "t.toml:3: pistol.m_s: must be > 0, got -0.2");
}

TEST(ConfigLoader, RejectsUnknownKeyWithTheNearestKeyOfItsSection) {
  EXPECT_EQ(load_error("[hand]\nk_hpi = 20\n"), "t.toml:2: unknown key 'k_hpi' in [hand], did you mean 'k_hphi'?");
}

TEST(ConfigLoader, RejectsUnknownKeyWithoutNearKeyByListingTheSection) {
  EXPECT_EQ(load_error("[spring]\nrate = 20\n"), "t.toml:2: unknown key 'rate' in [spring] (valid keys: k, F_0)");
}

TEST(ConfigLoader, RejectsKeyInTheWrongSectionNamingItsSection) {
  EXPECT_EQ(load_error("[spring]\nm_s = 0.2\n"), "t.toml:2: unknown key 'm_s' in [spring]; 'm_s' belongs in [pistol]");
  EXPECT_EQ(load_error("m_s = 0.2\n"), "t.toml:1: unknown top-level key 'm_s'; 'm_s' belongs in [pistol]");
}

TEST(ConfigLoader, RejectsUnknownSectionWithTheNearestSection) {
  EXPECT_EQ(load_error("\n[pistl]\nm_s = 0.2\n"), "t.toml:2: unknown section [pistl], did you mean [pistol]?");
}

TEST(ConfigLoader, RejectsUnknownEffectsAndTheirUnknownParameters) {
  EXPECT_EQ(load_error("[effects.rail_friction]\nmu = 0.1\n"),
            "t.toml:2: unknown key 'mu' in [effects.rail_friction] (valid keys: F_f)");
  EXPECT_EQ(load_error("[effects.rail_frction]\nF_f = 4\n"),
            "t.toml:1: unknown section [effects.rail_frction], did you mean [effects.rail_friction]?");
}

TEST(ConfigLoader, RejectsWrongTypeNamingWhatTheKeyTakes) {
  EXPECT_EQ(load_error("[pistol]\nm_s = true\n"),
            "t.toml:2: pistol.m_s: must be a number (kg) or a string with a unit, got true");
  EXPECT_EQ(load_error("title = 5\n"), "t.toml:1: title: must be a string, got 5");
  EXPECT_EQ(load_error("pistol = 5\n"), "t.toml:1: pistol: must be a table (section [pistol]), got 5");
}

TEST(ConfigLoader, RejectsUnknownUnit) {
  EXPECT_EQ(load_error("[pistol]\nm_s = \"240 gr\"\n"), "t.toml:2: pistol.m_s: unknown unit 'gr', got \"240 gr\"");
}

TEST(ConfigLoader, RejectsUnitOfTheWrongDimension) {
  EXPECT_EQ(load_error("[slide]\ns_max = \"30 g\"\n"),
            "t.toml:2: slide.s_max: unit of the wrong dimension: expected m (or a unit of the same "
            "dimension), got \"30 g\"");
  EXPECT_EQ(load_error("[slide]\ns_max = \"5 %\"\n"),
            "t.toml:2: slide.s_max: unit of the wrong dimension: expected m (or a unit of the same "
            "dimension), got \"5 %\"");
}

TEST(ConfigLoader, ShowsTheSiValueWhenAUnitStringBreaksARule) {
  EXPECT_EQ(load_error("[pistol]\nm_s = \"-5 g\"\n"), "t.toml:2: pistol.m_s: must be > 0, got \"-5 g\" (-0.005 kg)");
}

TEST(ConfigLoader, RejectsBackstopElementAsLongAsTheSlideTravel) {
  EXPECT_EQ(load_error("[slide]\ns_max = 0.03\ne_1 = 0.03\n"),
            "t.toml:3: slide.e_1: must be < slide.s_max (0.03), got 0.03");
}

TEST(ConfigLoader, ReportsARuleAcrossKeysWhereTheOffendingValueWasGiven) {
  EXPECT_EQ(load_error("", {"slide.s_max=3 mm"}),
            "--set slide.s_max=3 mm: slide.e_2: must be < slide.s_max - slide.e_1 (0.001), got 0.002");
  EXPECT_EQ(load_error("[report]\nt_start = \"40 ms\"\n"),
            "t.toml:2: report.t_end: must be > report.t_start (0.04), got 0.03");
}

TEST(ConfigLoader, RejectsRtolOutOfRange) {
  EXPECT_EQ(load_error("[solver]\nrtol = 0.1\n"), "t.toml:2: solver.rtol: must be in [1e-14, 0.01], got 0.1");
}

TEST(ConfigLoader, RejectsFractionalShotCount) {
  EXPECT_EQ(load_error("[series]\nshots = 2.5\n"), "t.toml:2: series.shots: must be an integer in [1, 1000], got 2.5");
}

TEST(ConfigLoader, RejectsUnknownBreechModel) {
  EXPECT_EQ(load_error("[breech]\nmodel = \"puls\"\n"),
            "t.toml:2: breech.model: must be one of \"pulse\", \"table\", \"ballistics\", got \"puls\"");
}

TEST(ConfigLoader, RejectsTableModelWithoutFile) {
  EXPECT_EQ(load_error("[breech]\nmodel = \"table\"\n"),
            "t.toml:2: breech.file: must name a CSV file when breech.model = \"table\", got \"\"");
}

TEST(ConfigLoader, RejectsStudyScaleNamingTheElement) {
  EXPECT_EQ(load_error("[study]\nP_max_scale = [1.0, 0]\n"), "t.toml:2: study.P_max_scale[1]: must be > 0, got 0");
  EXPECT_EQ(load_error("[study]\nP_max_scale = []\n"),
            "t.toml:2: study.P_max_scale: must be a non-empty array of numbers, got []");
}

TEST(ConfigLoader, ReportsTomlSyntaxErrorWithLineAndColumn) {
  EXPECT_EQ(load_error("[pistol]\nm_s = = 0.2\n"),
            "t.toml:2:7: Error while parsing value: could not determine value type");
}

TEST(ConfigLoader, ReportsMissingFile) {
  EXPECT_EQ(error_of([] { load_config("no/such/x.toml"); }),
            "cannot read config 'no/such/x.toml': No such file or directory");
}

TEST(ConfigLoader, ReportsEveryErrorAtOnceInFileOrder) {
  EXPECT_EQ(
      load_error("[solver]\nrtol = 1\n[pistol]\nm_s = -1\nm_x = 0\n[slide]\ns_max = \"3 mmm\"\n", {"series.shots=0"}),
      "t.toml:2: solver.rtol: must be in [1e-14, 0.01], got 1\n"
      "t.toml:4: pistol.m_s: must be > 0, got -1\n"
      "t.toml:5: unknown key 'm_x' in [pistol], did you mean 'm_s'?\n"
      "t.toml:7: slide.s_max: unknown unit 'mmm', got \"3 mmm\"\n"
      "--set series.shots=0: series.shots: must be an integer in [1, 1000], got 0");
}

TEST(ConfigSet, RejectsUnknownKeyWithTheNearestKey) {
  EXPECT_EQ(error_of([] { load_default({"pistol.m_x=1"}); }),
            "--set pistol.m_x=1: unknown key 'm_x' in [pistol], did you mean 'm_s'?");
  EXPECT_EQ(error_of([] { load_default({"pistl.m_s=1"}); }),
            "--set pistl.m_s=1: unknown section [pistl], did you mean [pistol]?");
}

TEST(ConfigSet, RejectsBadValueAndMissingEqualsSign) {
  EXPECT_EQ(error_of([] { load_default({"pistol.m_s=-1"}); }), "--set pistol.m_s=-1: pistol.m_s: must be > 0, got -1");
  EXPECT_EQ(error_of([] { load_default({"pistol.m_s"}); }), "--set pistol.m_s: expected section.key=value");
}

TEST(ConfigLoader, RejectsBreechTableCellsNamingFileLineAndColumn) {
  const fs::path dir = test_dir();
  write_file(dir / "bad.csv", "tau,P_s,Q\n0,0,0\n1e-4,abc,0\n0,1,2\n2e-4,nan,1\n3e-4,1\n");
  const std::string csv = (dir / "bad.csv").string();
  EXPECT_EQ(load_error("[breech]\nmodel = \"table\"\nfile = \"" + csv + "\"\n"),
            csv + ":3:2: P_s: not a number, got \"abc\"\n" + csv +
                ":4:1: tau: must be > the previous tau (0), got 0\n" + csv + ":5:2: P_s: must be finite, got nan\n" +
                csv + ":6: expected 3 cells, got 2");
}

TEST(ConfigLoader, RejectsBreechTableWithWrongHeaderOrMissingFile) {
  const fs::path dir = test_dir();
  write_file(dir / "head.csv", "t,P,Q\n0,0,0\n1,1,1\n");
  write_file(dir / "c.toml", "[breech]\nfile = \"head.csv\"\n");
  write_file(dir / "d.toml", "[breech]\nfile = \"none.csv\"\n");
  EXPECT_EQ(error_of([&] { load_config((dir / "c.toml").string()); }),
            (dir / "head.csv").string() + ":1: expected the header tau,P_s,Q, got \"t,P,Q\"");
  EXPECT_EQ(error_of([&] { load_config((dir / "d.toml").string()); }),
            (dir / "d.toml").string() + ":2: breech.file: cannot read '" + (dir / "none.csv").string() +
                "': No such file or directory");
}

TEST(ConfigLoader, ReadsTheLockedBreechAndRefusesAnInconsistentCam) {
  const Config c = load_from_string("[pistol]\naction = \"short_recoil\"\n[barrel]\nd_free = \"2 mm\"\n", "sr.toml");
  EXPECT_EQ(c.params.action, model::Action::ShortRecoil);
  EXPECT_EQ(c.params.barrel.d_free, 0.002);
  EXPECT_EQ(load_error("[pistol]\naction = \"short_recoil\"\n[barrel]\nd_free = 0.006\n"),
            "t.toml:4: barrel.d_stop: must be > barrel.d_free (0.006) with barrel.d_free > 0, or barrel.d_free = "
            "barrel.d_stop = barrel.th_max = 0 (the blowback limit), got 0.005");
  EXPECT_EQ(load_error("[pistol]\naction = \"short_recoil\"\n[breech]\nmodel = \"ballistics\"\n"),
            "t.toml:2: pistol.action: \"short_recoil\" takes breech.model = \"pulse\" or \"table\", got "
            "\"ballistics\"");
  // Under blowback the barrel's keys are not in force: a blowback file may carry any cam.
  EXPECT_NO_THROW(load_from_string("[barrel]\nd_free = 0.006\n", "b.toml"));
}

}  // namespace
}  // namespace recoil::config
