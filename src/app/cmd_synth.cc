// recoil synth CONFIG [--effect NAME:param=value,...]... [--noise ...] [--seed N] -o FILE.csv
// A blind synthetic measurement file from a truth model (analysis/synth.h, docs/diagnosis.md).
#include <cmath>
#include <cstdint>
#include <memory>

#include "analysis/calibrate.h"
#include "analysis/synth.h"
#include "app/commands.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/files.h"
#include "common/output_plan.h"
#include "common/text.h"
#include "common/units.h"
#include "config/measurement.h"
#include "model/channels.h"

namespace recoil::app {
namespace {

struct SynthArgs {
  std::string config;
  std::vector<std::string> sets;
  std::vector<std::string> effects;
  std::string noise;
  std::uint64_t seed = 1;
  long long noise_seed = -1;  // < 0: from --seed
  double rate = 20000.0;
  double duration = 0.5;
  std::string channels = "phi,x_r,y_r,s";
  double lag = 0.0;
  double perturb = 0.0;
  double time_offset = 0.0;
  std::vector<std::string> markers, accelerometers;
  std::vector<std::string> truth_sets, channel_sensors, declared;
  double rtol = 1e-11;
  std::string output;
  std::string truth_out;  // --truth-out: the answer key (JSON), never in the CSV
};

std::vector<std::string> split_channels(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t p = text.find(',', start);
    const std::string item = text.substr(start, p == std::string::npos ? std::string::npos : p - start);
    if (!item.empty()) out.push_back(item);
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

// The answer key of a synthetic record: the truth's perturbed coefficients (section.key as
// `--set` takes them, SI), their factors, and what else the truth had that the file does not say.
nlohmann::ordered_json truth_json(const SynthArgs& a, const analysis::SynthOutput& out) {
  nlohmann::ordered_json j;
  j["file"] = a.output;
  j["seed"] = a.seed;
  auto& params = j["params"] = nlohmann::ordered_json::object();
  auto& factors = j["factors"] = nlohmann::ordered_json::object();
  for (const auto& name : analysis::perturbed_keys()) {
    const auto f_it = out.factors.find(name);
    if (f_it == out.factors.end()) continue;
    const std::string path = analysis::resolve_fit_keys({name}).front();  // "k_c1" -> "slide.k_c1"
    params[path] = *analysis::param_value(out.truth, name);
    factors[path] = f_it->second;
  }
  j["truth_sets"] = a.truth_sets;
  j["effects"] = a.effects;
  j["sensors"] = a.channel_sensors;
  return j;
}

int synth(const SynthArgs& a) {
  // The experiment: the configuration with its sets (written as "# set:"), no library effects.
  auto truth_sets = a.sets;  // --truth-set: the truth's parameters only, never in the file
  truth_sets.insert(truth_sets.end(), a.truth_sets.begin(), a.truth_sets.end());
  const config::Config cfg = load(a.config, truth_sets);
  files::OutputPlan plan;
  if (!a.config.empty()) plan.input(a.config, "config");
  plan.file(a.output, "-o");
  if (!a.truth_out.empty()) plan.file(a.truth_out, "--truth-out");
  plan.check();  // never over the configuration it reads, nor one file over the other
  if (!cfg.effects.empty())
    throw InputError((a.config.empty() ? std::string("the configuration") : a.config) + ": [effects." +
                     cfg.effects.front().name +
                     "]: synth takes its truth effects from --effect only (the library forms are the "
                     "diagnosis' candidates, never the truth); remove the [effects.*] tables");
  analysis::SynthSpec spec;
  spec.params = cfg.params;
  spec.limits = cfg.run_limits;
  spec.sets = a.sets;
  for (const auto& e : a.effects) spec.effects.push_back(analysis::parse_effect(e));
  spec.sensor.rate = a.rate;
  spec.sensor.duration = a.duration;
  for (const auto& m : a.markers) analysis::parse_point("--marker", m, spec.sensor.markers);
  for (const auto& m : a.accelerometers) analysis::parse_point("--acc", m, spec.sensor.accelerometers);
  spec.sensor.channels = split_channels(a.channels);
  spec.sensor.lag = a.lag;
  for (const auto& c : a.channel_sensors) analysis::parse_channel_sensor("--sensor", c, spec.sensor.channel_sensors);
  for (const auto& c : a.declared) analysis::parse_channel_sensor("--declare", c, spec.sensor.declared);
  spec.sensor.time_offset = a.time_offset;
  if (!a.noise.empty()) analysis::parse_noise(a.noise, spec.sensor);
  spec.perturb = a.perturb;
  spec.seed = a.seed;
  if (a.noise_seed >= 0) spec.noise_seed = static_cast<std::uint64_t>(a.noise_seed);
  spec.rtol = a.rtol;
  spec.name = a.output;
  const auto out = analysis::synthesize(spec);
  files::write_atomic(a.output, config::measurement_csv(out.measurement));
  if (!a.truth_out.empty()) files::write_atomic(a.truth_out, truth_json(a, out).dump(2) + "\n");
  return 0;
}

}  // namespace

Command register_synth(CLI::App& cli, const std::string&) {
  auto a = std::make_shared<SynthArgs>();
  auto* sub = cli.add_subcommand(
      "synth", "write a blind synthetic measurement file (CSV) from a truth model and a sensor model");
  sub->add_option("config", a->config, "configuration TOML of the experiment (default: the embedded P-64)");
  sub->add_option("--set", a->sets,
                  "the experiment's override section.key=value (repeatable); applied to the truth and "
                  "written to the file as '# set:'");
  std::string library, outside;
  for (const auto& t : analysis::truth_specs())
    (t.in_library() ? library : outside) += (t.in_library() ? library : outside).empty() ? t.name : ", " + t.name;
  sub->add_option("--effect", a->effects,
                  "truth effect NAME:param=value,... (repeatable; values SI or with a unit). Names: the "
                  "library's (" +
                      library + ") in their truth forms, and " + outside);
  std::string noise_defaults;
  for (const auto& row : model::channel_table())
    noise_defaults += (noise_defaults.empty() ? "" : ", ") + std::string(row.name) + " " +
                      text::shortest(row.default_sigma) + " " + std::string(units::si_symbol(row.dim));
  sub->add_option("--noise", a->noise,
                  "noise: a fraction of each channel's range (0.01), per channel sigma (x_r=2e-5,phi=1e-4, "
                  "units allowed), both, or 0; default: " +
                      noise_defaults);
  sub->add_option("--seed", a->seed, "random seed (perturbation and noise); default 1");
  sub->add_option("--noise-seed", a->noise_seed,
                  "seed of the noise alone (same --seed and another --noise-seed: a second experiment of the same "
                  "pistol and hand); default: from --seed");
  sub->add_option("--rate", a->rate, "sampling rate (Hz); default 20000")
      ->check(in_range(0, HUGE_VAL, Low::Open, Whole::No, "Hz"));
  sub->add_option("--duration", a->duration, "duration (s); default 0.5")
      ->check(in_range(0, HUGE_VAL, Low::Open, Whole::No, "s"));
  sub->add_option("--channels", a->channels,
                  "comma-separated channels among " + model::channel_list() + "; default phi,x_r,y_r,s");
  sub->add_option("--marker", a->markers,
                  "a marker NAME=receiver|slide,u,v (body coordinates: u rearward along the slide axis, v up, from "
                  "the receiver's reference point; m or with a unit) for channels marker.NAME.x|y (repeatable)");
  sub->add_option("--acc", a->accelerometers,
                  "a body-fixed accelerometer NAME=receiver|slide,u,v for channels acc.NAME.u|v (repeatable)");
  sub->add_option("--lag", a->lag, "first-order sensor lag time constant (s); default 0")->check(in_range(0, HUGE_VAL));
  sub->add_option("--sensor", a->channel_sensors,
                  "one channel's faulty sensor CHANNEL:delay=S,lowpass=HZ,order=N,rate=HZ (repeatable; not written "
                  "to the file)");
  sub->add_option("--declare", a->declared,
                  "one channel's declared sensor CHANNEL:delay=S,lowpass=HZ,order=N,rate=HZ (repeatable): applied "
                  "to the truth and written to the file as its '# delay|lowpass|rate.CHANNEL:' lines");
  sub->add_option("--truth-set", a->truth_sets,
                  "section.key=value applied to the truth only and never written to the file: a parameter the "
                  "configuration has wrong (repeatable)");
  sub->add_option("--perturb", a->perturb,
                  "perturb k_c1, b_c1, b_c2 and the hand coefficients by up to +-FRACTION (seeded); default 0")
      ->check(in_range(0, 0.99));
  sub->add_option("--time-offset", a->time_offset,
                  "trigger offset (s): the file's sample at t holds the truth at t + offset; default 0");
  sub->add_option("--rtol", a->rtol, "truth tolerance, rtol = atol; default 1e-11")->check(in_range(1e-14, 1e-4));
  sub->add_option("-o,--output", a->output, "the CSV file to write")->required();
  sub->add_option("--truth-out", a->truth_out,
                  "also write the record's answer key (JSON): the truth's perturbed coefficients as section.key "
                  "values, their factors, --truth-set, --effect and --sensor; never in the CSV");
  return {sub, [a] { return synth(*a); }};
}

}  // namespace recoil::app
