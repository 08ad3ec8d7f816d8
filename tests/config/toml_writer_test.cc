#include "config/toml_writer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "config/loader.h"
#include "config/schema.h"

namespace recoil::config {
namespace {

TEST(TomlWriter, WritesEveryKeyOfTheDefault) {
  const std::string text = to_toml(load_default());
  for (const auto& k : schema()) {
    if (k.section.starts_with("limits")) continue;    // no limits by default, run limits at their defaults
    if (k.section.starts_with("effects.")) continue;  // no effects by default
    if (k.section == "ballistics") continue;          // in force with breech.model = "ballistics" only
    if (k.section == "barrel") continue;              // in force with pistol.action = "short_recoil" only
    EXPECT_NE(text.find("\n" + k.name + " = "), std::string::npos) << k.path();
  }
  EXPECT_EQ(text.find("[limits]"), std::string::npos);
  EXPECT_EQ(text.find("[effects."), std::string::npos);
  EXPECT_EQ(text.find("\n[ballistics]\n"), std::string::npos);
  EXPECT_EQ(text.find("\n[barrel]\n"), std::string::npos);
}

TEST(TomlWriter, WritesAndRoundTripsTheBarrelOfTheLockedBreech) {
  const Config c = load_default({"pistol.action=\"short_recoil\"", "barrel.b_cam=55"});
  const std::string text = to_toml(c);
  for (const auto& k : schema()) {
    if (k.section == "barrel") {
      EXPECT_NE(text.find("\n" + k.name + " = "), std::string::npos) << k.path();
    }
  }
  const Config again = load_from_string(text, "again.toml");
  EXPECT_EQ(again.params.action, model::Action::ShortRecoil);
  EXPECT_EQ(again.params.barrel.b_cam, 55.0);
  EXPECT_EQ(again.params.barrel.d_free, c.params.barrel.d_free);
}

TEST(TomlWriter, WritesAndRoundTripsTheCartridgeUnderTheBallisticsBreechModel) {
  const Config c =
      load_default({"breech.model=\"ballistics\"", "ballistics.omega=0.000271", "ballistics.shape=\"tube\""});
  const std::string text = to_toml(c);
  for (const auto& k : keys_with(Group::Breech)) {
    if (k->section != "ballistics") continue;
    EXPECT_NE(text.find("\n" + k->name + " = "), std::string::npos) << k->path();
  }
  const Config again = load_from_string(text, "again.toml");
  EXPECT_EQ(again.params.ballistics.omega, 0.000271);
  EXPECT_EQ(again.params.ballistics.shape, model::GrainShape::Tube);
  EXPECT_EQ(again.params.breech_model, model::BreechModel::Ballistics);
}

TEST(TomlWriter, RoundTripsEveryValueThroughTheLoader) {
  const Config original = load_default({
      "name=round_trip",
      "title=\"Title with 'quotes', \\\"more\\\", a \\\\ backslash\\nand a new line\"",
      "pistol.m_s=0.2345678901234567",
      "pistol.b=-1e-3",
      "spring.k=1234.5",
      "hand.k_hphi=21.25",
      "solver.rtol=3e-9",
      "series.shots=4",
      "limits.s_peak=29.5 mm",
      "limits.phi_max=10 deg",
      "study.k_values=[600, 1200.5]",
      "study.P_max_scale=[0.9]",
      "report.frames=7",
      "report.t_end=25 ms",
      "report.magnify=20",
  });
  const Config again = load_from_string(to_toml(original), "calibrated.toml");
  for (const auto& k : schema()) EXPECT_EQ(k.get(again), k.get(original)) << k.path();
  ASSERT_EQ(again.limits.size(), 2u);
  EXPECT_EQ(again.limits[0].metric, "phi_max");
  EXPECT_EQ(again.provenance.at("pistol.m_s").origin, Origin::File);
}

TEST(TomlWriter, RoundTripsTheBreechTableFromAnywhere) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("recoil_writer_test_" + std::to_string(getpid()));
  fs::create_directories(dir / "sub");
  std::ofstream(dir / "sub/breech.csv") << "tau,P_s,Q\n0,0,0\n1e-4,8000,900\n3e-4,0,0\n";
  std::ofstream(dir / "sub/t.toml") << "[breech]\nmodel = \"table\"\nfile = \"breech.csv\"\n";
  const Config original = load_config((dir / "sub/t.toml").string());
  const Config again = load_from_string(to_toml(original), (dir / "elsewhere.toml").string());
  EXPECT_EQ(again.params.breech_model, model::BreechModel::Table);
  EXPECT_EQ(again.params.table.tau, original.params.table.tau);
  EXPECT_EQ(again.params.table.P_s, original.params.table.P_s);
  EXPECT_EQ(again.params.table.Q, original.params.table.Q);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace recoil::config
