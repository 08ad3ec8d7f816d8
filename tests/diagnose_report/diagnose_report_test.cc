// The outputs of `recoil diagnose` from a hand-made Diagnosis (no simulation): diagnosis.json
// as docs/interface.md promises it, the report model, and the written directory (escaping, files).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "app/analysis_json.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "report/diagnosis.h"

namespace fs = std::filesystem;
using namespace recoil;

namespace {

analysis::GapCell cell(const std::string& ch, model::Phase ph, double share, double z, double nrmse, std::size_t n) {
  return {ch, ph, share, z, nrmse, n};
}

// A feed-resistance case as the diagnosis would report it, with names that need escaping.
analysis::Diagnosis make_diagnosis() {
  analysis::Diagnosis d;
  d.fit_files = {"fit <a&b>.csv"};
  d.scoring_files = {"hold.csv"};
  d.scoring = "holdout";
  d.start_gap = 12.5;
  d.recalibrated_gap = 4.2;
  d.nominal_heldout_gap = 11.0;
  d.recalibrated_heldout_gap = 4.0;
  d.channels = {"phi", "s"};
  using model::Phase;
  const std::vector<Phase> phases{Phase::breech, Phase::free_recoil, Phase::counter_recoil, Phase::recovery};
  for (const auto& ch : d.channels)
    for (const auto ph : phases) {
      const bool hot = ch == "s" && ph == Phase::counter_recoil;
      d.gap_before.push_back(cell(ch, ph, 0.25, 300, 9.0, 400));
      d.gap_after.push_back(cell(ch, ph, hot ? 0.7 : 0.3 / 7, hot ? 900 : 2, hot ? 6.0 : 1.05, 400));
    }
  d.gap_after[5].n = 0;  // s in free recoil: no samples
  // Deliberately not sorted: the JSON sorts by share.
  d.localization = {d.gap_after[0], d.gap_after[6], d.gap_after[1]};
  d.max_z = 900;
  d.features = {{"s_peak", "fit <a&b>.csv", "length", 0.0282, 0.0280, -0.0002, 2e-5},
                {"t_battery", "fit <a&b>.csv", "time", 0.0273, 0.0244, -0.0029, 5e-5}};
  double t = 0;
  for (const auto ph : phases) {
    const double dt = ph == Phase::breech ? 3.75e-4 : ph == Phase::recovery ? 0.2 : 0.01;
    analysis::ForceWindow fw;
    fw.coordinate = model::Coordinate::s;
    fw.phase = ph;
    fw.force = ph == Phase::counter_recoil ? 27.5 : 0.5;
    fw.se = 1.0;
    fw.duration = dt;
    fw.impulse = fw.force * dt;
    fw.t0 = t;
    fw.t1 = t + dt;
    d.forces.push_back(fw);
    d.phase_spans.push_back({ph, t, t + dt, 0});
    t += dt;
  }
  analysis::CandidateFit feed;
  feed.cause = analysis::CauseId::of_effect("feed_resistance");
  feed.params = {{"F_fd", 28.0}};
  feed.ci95 = {{"F_fd", {22.0, 34.0}}};
  feed.screen_reduction = 0.6;
  feed.refitted = true;
  feed.fit_gap = 0.5;
  feed.heldout_gap = 0.64;
  feed.heldout_shrink = 0.84;
  feed.delta_bic = -5000;
  analysis::CandidateFit rail = feed;
  rail.cause = analysis::CauseId::of_effect("rail_friction");
  rail.params = {{"F_f", 9.0}};
  rail.ci95.clear();  // not bounded by the data
  rail.heldout_gap = 2.4;
  rail.heldout_shrink = 0.4;
  rail.delta_bic = -900;
  analysis::CandidateFit bounce;
  bounce.cause = analysis::CauseId::of_effect("return_bounce");
  bounce.screen_reduction = 0.01;
  bounce.refitted = false;  // screened only
  d.candidates = {feed, rail, bounce};
  d.control = rail;
  d.control.cause =
      analysis::CauseId::of_control(analysis::ControlWindow{model::Coordinate::s, model::Phase::counter_recoil});
  d.control.params = {{"F", 15.0}};
  d.control.heldout_shrink = 0.45;
  d.control.heldout_gap = 2.2;

  analysis::Overlay o;
  o.file = "hold.csv";
  o.channels = d.channels;
  for (int i = 0; i <= 400; ++i) o.t.push_back(i * 1e-4);
  for (size_t c = 0; c < o.channels.size(); ++c) {
    std::vector<double> y, m;
    for (double ti : o.t)
      y.push_back(0.01 * std::sin(200 * ti) * (c + 1)), m.push_back(0.0101 * std::sin(200 * ti) * (c + 1));
    o.data.push_back(y);
    o.nominal.push_back(m);
    o.recalibrated.push_back(m);
    o.best.push_back(y);
  }
  d.overlays = {o};

  auto& cal = d.calibration;
  cal.params = {{"slide.b_c2", 150, 137.5, 134.5, 140.6, 1.5, 15000, true, false},
                {"hand.k_hx", 1000, 970, std::nullopt, std::nullopt, 10, 1e5, true, true}};
  analysis::FileFit ff;
  ff.name = "fit <a&b>.csv";
  ff.nrmse = 4.3;
  ff.channels = {{"phi", 4.0, 10001, 2e-4, true}, {"s", 4.5, 10001, 2e-5, false}};
  ff.time_offset = -1.2e-5;
  cal.files = {ff};
  cal.channels = ff.channels;
  cal.nrmse = 4.3;
  cal.reason = "relative cost reduction below ftol";
  cal.converged = true;
  cal.wall_time_s = 1.234;

  auto& v = d.verdict;
  v.status = analysis::VerdictStatus::Attributed;
  v.cause = analysis::CauseId::of_effect("feed_resistance");
  v.params = feed.params;
  v.ci95 = feed.ci95;
  v.heldout_shrink = 0.84;
  v.where = d.gap_after[6];  // s in counter-recoil
  d.wall_time_s = 9.87;
  return d;
}

config::Config base_config() {
  config::Config c = app::load("", {});
  c.title = "Test <script>alert(1)</script> & co";
  return c;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const report::Section* section(const report::ReportModel& m, const std::string& id) {
  for (const auto& s : m.sections)
    if (s.id == id) return &s;
  return nullptr;
}

template <class T>
std::vector<const T*> blocks(const report::Section& s) {
  std::vector<const T*> out;
  for (const auto& b : s.blocks)
    if (const auto* x = std::get_if<T>(&b)) out.push_back(x);
  return out;
}

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/recoil-diagnose-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

}  // namespace

TEST(DiagnosisJson, HasEveryFieldInterfaceMdNames) {
  const auto j = app::diagnosis_json(make_diagnosis(), {}, {{"name", "p64"}});
  const auto& v = j.at("verdict");
  EXPECT_EQ(v.at("status"), "attributed");
  EXPECT_EQ(v.at("effect"), "feed_resistance");
  EXPECT_TRUE(v.at("alternatives").is_array());
  EXPECT_DOUBLE_EQ(v.at("params").at("F_fd").get<double>(), 28.0);
  EXPECT_DOUBLE_EQ(v.at("heldout_shrink").get<double>(), 0.84);
  for (const char* k : {"sentence", "where", "ci95", "separating_experiment"}) EXPECT_TRUE(v.contains(k)) << k;

  ASSERT_TRUE(j.at("localization").is_array());
  ASSERT_EQ(j.at("localization").size(), 3u);
  for (const auto& c : j.at("localization"))
    for (const char* k : {"channel", "phase", "share", "z"}) EXPECT_TRUE(c.contains(k)) << k;

  ASSERT_EQ(j.at("candidates").size(), 3u);
  for (const auto& c : j.at("candidates"))
    for (const char* k : {"effect", "params", "heldout_shrink", "delta_bic", "screen_reduction", "refitted", "fit_gap",
                          "heldout_gap", "at_bound", "ci95"})
      EXPECT_TRUE(c.contains(k)) << k;
  EXPECT_EQ(j.at("candidates")[0].at("effect"), "feed_resistance");
  EXPECT_DOUBLE_EQ(j.at("candidates")[0].at("delta_bic").get<double>(), -5000);

  for (const char* k : {"control", "calibration", "features", "forces", "gaps", "scoring", "run", "gap_map"})
    EXPECT_TRUE(j.contains(k)) << k;
  for (const char* k : {"start", "recalibrated", "nominal_heldout", "recalibrated_heldout"})
    EXPECT_TRUE(j.at("gaps").contains(k)) << k;
  EXPECT_TRUE(j.at("calibration").contains("params"));
  EXPECT_TRUE(j.at("calibration").contains("ci95"));
  EXPECT_TRUE(j.at("calibration").contains("nrmse"));
  EXPECT_EQ(j.at("run").at("name"), "p64");
}

TEST(DiagnosisJson, ListsTheLocalizationByShareDescending) {
  const auto loc = app::diagnosis_json(make_diagnosis(), {}, {}).at("localization");
  for (size_t i = 1; i < loc.size(); ++i) EXPECT_GE(loc[i - 1].at("share"), loc[i].at("share"));
  EXPECT_EQ(loc[0].at("channel"), "s");
  EXPECT_EQ(loc[0].at("phase"), "counter_recoil");
}

TEST(DiagnosisJson, GivesNullForWhatWasNotComputed) {
  auto d = make_diagnosis();
  d.verdict = {};
  d.verdict.status = analysis::VerdictStatus::NoGap;
  const auto j = app::diagnosis_json(d, {}, {});
  EXPECT_TRUE(j.at("verdict").at("effect").is_null());
  EXPECT_TRUE(j.at("verdict").at("heldout_shrink").is_null());
  EXPECT_TRUE(j.at("verdict").at("params").is_object());
  // A screened-only candidate has no held-out score rather than a zero.
  const auto& bounce = j.at("candidates")[2];
  EXPECT_FALSE(bounce.at("refitted").get<bool>());
  EXPECT_TRUE(bounce.at("heldout_shrink").is_null());
  EXPECT_TRUE(bounce.at("delta_bic").is_null());
  // An interval the data do not bound is null.
  EXPECT_TRUE(j.at("candidates")[1].at("ci95").at("F_f").is_null());
  EXPECT_TRUE(j.at("calibration").at("ci95").at("hand.k_hx").is_null());
}

TEST(DiagnosisJson, KeepsTheClockUnderTimingOnly) {
  auto j = app::diagnosis_json(make_diagnosis(), {}, {});
  EXPECT_TRUE(j.at("timing").contains("wall_time_s"));
  j.erase("timing");
  EXPECT_EQ(j.dump().find("wall_time"), std::string::npos);
  auto other = make_diagnosis();
  other.wall_time_s = 1e3;
  other.calibration.wall_time_s = 77;
  auto k = app::diagnosis_json(other, {}, {});
  k.erase("timing");
  EXPECT_EQ(j.dump(), k.dump());
}

TEST(DiagnosisReport, OpensWithTheVerdictSentence) {
  const auto d = make_diagnosis();
  const auto m = report::build_diagnosis_report(d, {});
  ASSERT_FALSE(m.sections.empty());
  EXPECT_EQ(m.sections[0].id, "verdict");
  const auto* p = std::get_if<report::Paragraph>(&m.sections[0].blocks.at(0));
  ASSERT_NE(p, nullptr);
  EXPECT_TRUE(p->lead);
  EXPECT_EQ(p->text, report::verdict_sentence(d));
  EXPECT_EQ(m.kind, "sim-to-real gap diagnosis");
}

// A diagnosis stopped by its time budget says so in the sentence, in its own paragraph (what
// was not tried, grouped by step), in the JSON (budget, verdict.provisional) and keeps the
// clock under timing.
TEST(DiagnosisReport, AStoppedDiagnosisSaysWhatItLeftOutAndThatItsVerdictIsProvisional) {
  auto d = make_diagnosis();
  EXPECT_EQ(report::budget_sentence(d), "");
  d.budget.limit_s = 20;
  d.budget.stopped = true;
  d.budget.stopped_after_s = 20.4;
  d.budget.not_tried = {
      {"unfinished", "rail_friction"}, {"refit", "gain:s"}, {"refit", "m_s"}, {"control", "the generic control"}};
  const std::string sentence = report::verdict_sentence(d);
  EXPECT_EQ(sentence.rfind("Provisional", 0), 0u) << sentence;
  EXPECT_EQ(report::budget_sentence(d),
            "The diagnosis stopped after 20.4 s, its time budget of 20 s (--budget) spent. Stopped before converging, "
            "at their best point so far (no intervals): rail_friction. Not tried: refitting gain:s, m_s; the generic "
            "control. The verdict is decided from what was done: raise --budget for a complete diagnosis.");
  const auto m = report::build_diagnosis_report(d, {});
  const auto* p = std::get_if<report::Paragraph>(&m.sections[0].blocks.at(1));
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->text, report::budget_sentence(d));

  auto j = app::diagnosis_json(d, {}, {});
  EXPECT_TRUE(j.at("verdict").at("provisional").get<bool>());
  EXPECT_DOUBLE_EQ(j.at("budget").at("limit_s").get<double>(), 20.0);
  ASSERT_EQ(j.at("budget").at("not_tried").size(), 4u);
  EXPECT_EQ(j.at("budget").at("not_tried")[1].at("step"), "refit");
  EXPECT_EQ(j.at("budget").at("not_tried")[1].at("subject"), "gain:s");
  EXPECT_DOUBLE_EQ(j.at("timing").at("budget_spent_after_s").get<double>(), 20.4);
  j.erase("timing");
  d.budget.stopped_after_s = 31;
  auto k = app::diagnosis_json(d, {}, {});
  k.erase("timing");
  EXPECT_EQ(j.dump(), k.dump()) << "the clock only under timing";
}

TEST(DiagnosisReport, SaysTheVerdictInDisplayUnitsWithItsInterval) {
  const auto d = make_diagnosis();
  EXPECT_EQ(report::verdict_where(d.verdict), "counter recoil, in s");
  EXPECT_EQ(report::verdict_sentence(d),
            "The gap lies in counter recoil, in s; feed resistance with F_fd = 28 N (95 %: 22 to 34) explains it; "
            "adding it shrinks the held-out gap by 84 %.");
  auto none = d;
  none.verdict = {};
  none.verdict.status = analysis::VerdictStatus::NoGap;
  EXPECT_EQ(report::verdict_sentence(none).rfind("No gap: the recalibrated nominal model explains the fitting and "
                                                 "the held-out data to their noise (gap 4.2 noise RMS)",
                                                 0),
            0u)
      << report::verdict_sentence(none);
}

// A compound gap: the verdict is decided from the pair, the first's parameters are those of
// the joint fit (not of the first alone), and look-alikes of either cause are named beside it.
TEST(DiagnosisReport, NamesBothCausesOfACompoundGapWithTheJointFitsParametersAndTheirLookAlikes) {
  auto d = make_diagnosis();
  d.candidates[0].heldout_shrink = 0.4;  // the first alone leaves most of the gap
  d.candidates[0].heldout_gap = 2.4;
  d.candidates[1].heldout_shrink = 0.1;  // no rival of the first
  d.control.heldout_shrink = 0.1;
  analysis::CandidateFit first = d.candidates[0];
  first.params = {{"F_fd", 11.5}};
  first.ci95 = {{"F_fd", {11.0, 12.0}}};
  analysis::CandidateFit gas;
  gas.cause = analysis::CauseId::of_effect("gas_aftereffect");
  gas.refitted = true;
  gas.params = {{"P_r", 1500.0}, {"tau_g", 1.5e-4}};
  gas.heldout_gap = 0.2;
  gas.heldout_shrink = 1.0 - 0.2 / 2.4;
  d.second = gas;
  d.first_in_pair = first;
  d.second_alternatives = {analysis::CauseId::of_parameter("breech.t_m")};
  d.first_alternatives = {analysis::CauseId::of_effect("rail_friction")};
  d.verdict = analysis::decide(d, analysis::Thresholds{}, false, true);
  EXPECT_EQ(d.verdict.status, analysis::VerdictStatus::Attributed);
  ASSERT_EQ(d.verdict.effects.size(), 2u);
  EXPECT_EQ(d.verdict.effects[0].params.at("F_fd"), 11.5);  // the joint fit's, not 28
  EXPECT_EQ(d.verdict.effects[0].heldout_shrink, 0.4);      // the first's own
  EXPECT_EQ(d.verdict.params.at("F_fd"), 11.5);
  const std::string s = report::verdict_sentence(d);
  EXPECT_NE(s.find("feed resistance with F_fd = 11.5 N (95 %: 11 to 12) and gas aftereffect with P_r = 1.5e+03 N"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("rail friction in place of the first explains the data about as well; t_m"), std::string::npos) << s;
  const auto j = app::diagnosis_json(d, {}, {});
  EXPECT_EQ(j.at("verdict").at("second_alternatives"), nlohmann::ordered_json::array({"t_m"}));
  EXPECT_EQ(j.at("verdict").at("first_alternatives"), nlohmann::ordered_json::array({"rail_friction"}));
  // The cover names both causes; the verdict table has the second and the look-alikes.
  const auto m = report::build_diagnosis_report(d, {});
  bool cover = false;
  for (const auto& [key, value] : m.title_block)
    cover |= key == "verdict" && value == "attributed: feed_resistance + gas_aftereffect";
  EXPECT_TRUE(cover);
  std::set<std::string> rows;
  for (const auto* t : blocks<report::Table>(m.sections.at(0)))
    for (const auto& r : t->rows) rows.insert(r.at(0).text + " = " + r.at(1).text);
  EXPECT_TRUE(rows.count("second cause = gas aftereffect (gas_aftereffect)")) << testing::PrintToString(rows);
  EXPECT_TRUE(rows.count("look-alikes of the first = rail friction (rail_friction)")) << testing::PrintToString(rows);
  EXPECT_TRUE(rows.count("with both causes, feed resistance and gas aftereffect = held-out files"))
      << testing::PrintToString(rows);
}

// Look-alikes that are not library effects get an experiment too: a check of the sensor alone
// for two lag forms of one channel, a direct measurement for two parameters.
TEST(DiagnosisReport, NamesTheExperimentThatSeparatesTwoSensorOrTwoParameterLookAlikes) {
  auto d = make_diagnosis();
  auto& lowpass = d.candidates[0];
  lowpass.cause = analysis::CauseId::of_sensor(*analysis::find_sensor_fault("lowpass"), "x_r");
  lowpass.params = {{"tau", 1.06e-4}};
  auto& delay = d.candidates[1];
  delay = lowpass;
  delay.cause = analysis::CauseId::of_sensor(*analysis::find_sensor_fault("delay"), "x_r");
  delay.params = {{"delay", 1.06e-4}};
  delay.heldout_shrink = lowpass.heldout_shrink - 0.03;
  auto v = analysis::decide(d, analysis::Thresholds{}, false, true);
  EXPECT_EQ(v.status, analysis::VerdictStatus::Ambiguous);
  const auto experiment = [](const analysis::Verdict& w) {
    return w.separate ? report::separating_experiment(w.separate->first, w.separate->second) : std::string();
  };
  EXPECT_NE(experiment(v).find("x_r sensor alone"), std::string::npos) << experiment(v);
  EXPECT_NE(experiment(v).find("a low-pass rounds it off"), std::string::npos) << experiment(v);
  for (auto* c : {&lowpass, &delay}) c->params = {{"factor", 1.1}};
  lowpass.cause = analysis::CauseId::of_parameter("pistol.J_s");
  delay.cause = analysis::CauseId::of_parameter("pistol.J_r");
  v = analysis::decide(d, analysis::Thresholds{}, false, true);
  EXPECT_EQ(experiment(v).rfind("a direct measurement of pistol.J_s and pistol.J_r", 0), 0u) << experiment(v);
}

TEST(DiagnosisReport, ListsWhatCouldNotBeComputedAndMarksTheFailedCandidate) {
  auto d = make_diagnosis();
  d.candidates[2].failure = analysis::Failure{"screen", "return_bounce", "step limit reached"};
  d.failures = {*d.candidates[2].failure};
  const auto m = report::build_diagnosis_report(d, {});
  const auto tables = blocks<report::Table>(*section(m, "candidates"));
  ASSERT_GE(tables.size(), 2u);
  EXPECT_EQ(tables[0]->rows[2][8].text, "screen failed: step limit reached");
  EXPECT_EQ(tables[1]->rows.at(0)[1].text, "return_bounce");
  const auto j = app::diagnosis_json(d, {}, {});
  EXPECT_EQ(j.at("failures")[0].at("step"), "screen");
  EXPECT_EQ(j.at("candidates")[2].at("failure").at("message"), "step limit reached");
  EXPECT_FALSE(j.at("candidates")[0].contains("failure"));
}

TEST(DiagnosisReport, HasEverySectionTheIssueAsksFor) {
  const auto m = report::build_diagnosis_report(make_diagnosis(), {});
  for (const char* id : {"verdict", "data", "where", "features", "force", "candidates", "calibration", "overlays"})
    EXPECT_NE(section(m, id), nullptr) << id;
}

TEST(DiagnosisReport, DrawsTheGapMapBeforeAndAfterCalibration) {
  const auto d = make_diagnosis();
  const auto m = report::build_diagnosis_report(d, {});
  const auto figs = blocks<report::Figure>(*section(m, "where"));
  ASSERT_FALSE(figs.empty());
  const auto& spec = figs[0]->spec;
  ASSERT_GE(spec.panels.size(), 2u);
  const auto* before = std::get_if<plot::HeatMapPanel>(&spec.panels[0]);
  const auto* after = std::get_if<plot::HeatMapPanel>(&spec.panels[1]);
  ASSERT_TRUE(before && after);
  EXPECT_EQ(before->rows, d.channels);
  EXPECT_EQ(after->columns, (std::vector<std::string>{"breech", "free recoil", "counter recoil", "recovery"}));
  EXPECT_DOUBLE_EQ(after->values[1][2], 6.0);    // s in counter recoil
  EXPECT_TRUE(std::isnan(after->values[1][1]));  // no samples: no value
  EXPECT_EQ(before->max, after->max);            // one colour scale for both
}

TEST(DiagnosisReport, RanksTheCandidatesWithTheControlLast) {
  const auto m = report::build_diagnosis_report(make_diagnosis(), {});
  const auto tables = blocks<report::Table>(*section(m, "candidates"));
  ASSERT_FALSE(tables.empty());
  const auto& t = *tables[0];
  ASSERT_EQ(t.rows.size(), 4u);  // three candidates and the control
  EXPECT_EQ(t.rows[0][1].text, "feed resistance");
  EXPECT_NE(t.rows[0][2].text.find("F_fd = 28 N (22\u201334)"), std::string::npos) << t.rows[0][2].text;
  EXPECT_EQ(t.rows[0][6].text, "84.0 %");
  EXPECT_EQ(t.rows[2][6].text, "-");  // screened only
  EXPECT_EQ(t.rows[3][1].text, "control: constant force on s in counter recoil");
}

TEST(DiagnosisReport, ShowsTheReconstructedForceWithPhasesShaded) {
  const auto m = report::build_diagnosis_report(make_diagnosis(), {});
  const auto figs = blocks<report::Figure>(*section(m, "force"));
  bool shaded = false;
  for (const auto* f : figs)
    for (const auto& p : f->spec.panels)
      if (const auto* xy = std::get_if<plot::XYPanel>(&p)) shaded |= xy->spans.size() >= 3;
  EXPECT_TRUE(shaded);
  const auto tables = blocks<report::Table>(*section(m, "force"));
  ASSERT_FALSE(tables.empty());
  EXPECT_EQ(tables[0]->rows.size(), 4u);
}

TEST(DiagnosisReport, OverlaysDataAsMarkersAndModelsAsLines) {
  const auto m = report::build_diagnosis_report(make_diagnosis(), {});
  const auto figs = blocks<report::Figure>(*section(m, "overlays"));
  ASSERT_FALSE(figs.empty());
  const auto* xy = std::get_if<plot::XYPanel>(&figs[0]->spec.panels.at(0));
  ASSERT_NE(xy, nullptr);
  int markers = 0, lines = 0;
  for (const auto& s : xy->series) (s.style == plot::SeriesStyle::Markers ? markers : lines)++;
  EXPECT_EQ(markers, 1);
  EXPECT_EQ(lines, 3);  // nominal, recalibrated, best
}

TEST(DiagnosisOutput, WritesTheWholeDirectoryWithEscapedText) {
  TempDir tmp;
  const auto d = make_diagnosis();
  const auto base = base_config();
  const fs::path out = tmp.path / "diagnosis";
  app::write_diagnosis({&d, &base, nullptr, nullptr, {}, "recoil diagnose x <y>", "2024-01-02"}, out.string());
  for (const char* f :
       {"diagnosis.json", "index.html", "report.pdf", "plots/gap_map.png", "plots/force.png", "plots/overlay_1.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  for (const auto& e : fs::directory_iterator(tmp.path))
    EXPECT_EQ(e.path().filename().string().find(".recoil-"), std::string::npos) << e.path();

  const std::string html = slurp(out / "index.html");
  EXPECT_EQ(html.find("<script>alert"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt; &amp; co"), std::string::npos);
  EXPECT_NE(html.find("fit &lt;a&amp;b&gt;.csv"), std::string::npos);
  EXPECT_NE(html.find("class=\"lead\""), std::string::npos);
  // Every image the page shows is in the directory.
  for (size_t at = html.find("src=\"plots/"); at != std::string::npos; at = html.find("src=\"plots/", at + 1)) {
    const size_t end = html.find('"', at + 5);
    EXPECT_TRUE(fs::exists(out / html.substr(at + 5, end - at - 5))) << html.substr(at + 5, end - at - 5);
  }

  const auto j = nlohmann::json::parse(slurp(out / "diagnosis.json"));
  EXPECT_EQ(j.at("verdict").at("sentence"), report::verdict_sentence(d));
  EXPECT_EQ(j.at("scoring").at("fit_files")[0], "fit <a&b>.csv");
  EXPECT_EQ(j.at("run").at("command"), "recoil diagnose x <y>");

  // The PDF holds the verdict sentence (poppler, as the report's own tests use).
  const std::string cmd = "pdftotext '" + (out / "report.pdf").string() + "' '" + (tmp.path / "r.txt").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::string text = slurp(tmp.path / "r.txt");
  for (auto& ch : text)
    if (ch == '\n') ch = ' ';
  EXPECT_NE(text.find("feed resistance with F_fd = 28 N"), std::string::npos) << text;
  EXPECT_NE(text.find("SIM-TO-REAL GAP DIAGNOSIS"), std::string::npos);
}

TEST(DiagnosisOutput, AFailedWriteKeepsTheEarlierDirectory) {
  TempDir tmp;
  const auto d = make_diagnosis();
  const auto base = base_config();
  const fs::path out = tmp.path / "diagnosis";
  fs::create_directories(out);
  std::ofstream(out / ".recoil-output") << "";  // an earlier result of ours
  std::ofstream(out / "earlier.txt") << "kept";
  // A path below a regular file cannot be created: OutputError, and nothing changes.
  std::ofstream(tmp.path / "file") << "x";
  EXPECT_THROW(app::write_diagnosis({&d, &base, nullptr, nullptr, {}, "", ""}, (tmp.path / "file" / "d").string()),
               OutputError);
  EXPECT_TRUE(fs::exists(out / "earlier.txt"));
  app::write_diagnosis({&d, &base, nullptr, nullptr, {}, "", ""}, out.string());
  EXPECT_FALSE(fs::exists(out / "earlier.txt"));  // replaced whole
  EXPECT_TRUE(fs::exists(out / "diagnosis.json"));
}

TEST(DiagnosisReport, PrintsAOneSidedIntervalAsABoundAndNeverAsHugeNumbers) {
  auto d = make_diagnosis();
  const double inf = std::numeric_limits<double>::infinity();
  d.verdict.ci95 = d.candidates[0].ci95 = {{"F_fd", {-inf, 34.0}}};
  EXPECT_NE(report::verdict_sentence(d).find("F_fd = 28 N (95 %: < 34)"), std::string::npos)
      << report::verdict_sentence(d);
  d.verdict.ci95 = d.candidates[0].ci95 = {{"F_fd", {22.0, inf}}};
  EXPECT_NE(report::verdict_sentence(d).find("F_fd = 28 N (95 %: > 22)"), std::string::npos)
      << report::verdict_sentence(d);
  const auto j = app::diagnosis_json(d, {}, {{"name", "p64"}});
  const auto& ci = j.at("verdict").at("ci95").at("F_fd");
  EXPECT_EQ(ci.at(0).get<double>(), 22.0);
  EXPECT_TRUE(ci.at(1).is_null());
  // The calibration table: an interval bounded on one side only reads "< x"; neither: "not bounded".
  d.calibration.params[0].lo95.reset();
  const auto m = report::build_diagnosis_report(d, {});
  std::string all;
  for (const auto& s : m.sections)
    for (const auto* t : blocks<report::Table>(s))
      for (const auto& row : t->rows)
        for (const auto& c : row) all += c.text + "|";
  EXPECT_NE(all.find("< 140.6|"), std::string::npos) << all;
  EXPECT_NE(all.find("not bounded|"), std::string::npos);
  EXPECT_EQ(all.find("e+"), std::string::npos);
}

// A cause is a type; diagnosis.json's spelling and the report's words are made from it.
TEST(DiagnosisCauses, EveryKindIsSpeltAsDiagnosisJsonSpellsItAndLabelledInWords) {
  using analysis::CauseId;
  const auto* delay = analysis::find_sensor_fault("delay");
  const auto* lowpass = analysis::find_sensor_fault("lowpass");
  ASSERT_TRUE(delay && lowpass);
  EXPECT_EQ(to_string(CauseId::of_effect("feed_resistance")), "feed_resistance");
  EXPECT_EQ(to_string(CauseId::of_parameter("pistol.m_s")), "m_s");
  EXPECT_EQ(to_string(CauseId::of_sensor(*delay, "s")), "delay:s");
  EXPECT_EQ(to_string(CauseId::of_control(analysis::ControlWindow{model::Coordinate::s, model::Phase::counter_recoil})),
            "control:s@counter_recoil");
  const auto pair = CauseId::of_pair(CauseId::of_effect("spring_preload"), CauseId::of_parameter("breech.t_m"));
  EXPECT_EQ(to_string(pair), "spring_preload+t_m");
  EXPECT_EQ(pair.json_kind(), analysis::CauseKind::Effect);  // diagnosis.json: the first's kind
  EXPECT_EQ(CauseId::of_parameter("pistol.m_s").subject(), "pistol.m_s");
  EXPECT_EQ(CauseId::of_sensor(*lowpass, "x_r").subject(), "x_r");
  EXPECT_EQ(report::candidate_label(CauseId::of_effect("feed_resistance")), "feed resistance");
  EXPECT_EQ(report::candidate_label(CauseId::of_sensor(*lowpass, "x_r")), "low-pass on x_r");
  EXPECT_EQ(report::candidate_label(CauseId::of_parameter("pistol.m_s")).rfind("m_s (", 0), 0u);
  EXPECT_FALSE(CauseId::of_sensor(*delay, "s") == CauseId::of_sensor(*lowpass, "s"));
}

TEST(DiagnosisCauses, EverySensorFaultRowIsFoundByNameAndItsLagSiblingNamesItBack) {
  for (const auto& row : analysis::sensor_fault_table()) {
    EXPECT_EQ(analysis::find_sensor_fault(row.name), &row) << row.name;
    EXPECT_LE(row.lower, row.start) << row.name;
    EXPECT_LE(row.start, row.upper) << row.name;
    if (!row.lag_sibling) continue;
    const auto* sibling = analysis::find_sensor_fault(row.lag_sibling);
    ASSERT_TRUE(sibling) << row.name;
    ASSERT_TRUE(sibling->lag_sibling) << row.name;
    EXPECT_EQ(std::string(sibling->lag_sibling), row.name);
  }
}
