// An in-tree mutation fuzzer for the three text readers a user can aim at the program: the
// configuration loader (TOML), the measurement reader and the breech table. From a corpus
// of valid files (corpus/<target>/), it applies seeded mutations (byte flips, insertions of
// TOML and CSV tokens, deletions, duplicated chunks, deep nesting, huge numbers) and checks
// that each input either loads or ends in recoil::InputError: any other exception, a crash
// or a sanitizer report fails. Beyond that, two oracles: what loads round-trips (a
// configuration written by config::to_toml loads again to the same text; a measurement written
// by config::measurement_csv parses again to the same channels, times and values), and an
// error is a message a person can read: well-formed UTF-8, at most kMaxMessage bytes however
// long the input, naming the file. Inputs that once failed live in regressions/<target>-*.
// Fixed seed, so a ctest run is repeatable; RECOIL_FUZZ_ITERATIONS and RECOIL_FUZZ_SEED
// change the run, RECOIL_FUZZ_SAVE=dir keeps any failing input for regressions/.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../utf8_check.h"
#include "common/error.h"
#include "config/loader.h"
#include "config/measurement.h"
#include "config/toml_writer.h"
#include "mutate.h"

namespace {

namespace fs = std::filesystem;
using recoil::InputError;
using recoil::fuzz::mutate;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

long env_or(const char* name, long fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtol(v, nullptr, 10) : fallback;
}

const fs::path kDir = fs::path(RECOIL_SOURCE_DIR) / "tests" / "fuzz";

std::vector<std::string> files_in(const fs::path& dir, const std::string& prefix = "") {
  std::vector<fs::path> paths;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && e.path().filename().string().starts_with(prefix)) paths.push_back(e.path());
  std::sort(paths.begin(), paths.end());
  std::vector<std::string> out;
  for (const auto& p : paths) out.push_back(slurp(p));
  return out;
}

// One reader applied to one input: "" if it loaded and round-tripped, else what went wrong
// (an InputError is thrown on: its message is checked by outcome()).
using Reader = std::string (*)(const std::string& text, const fs::path& scratch);

// A message longer than this hides its point (the longest legitimate one lists every key of a
// section with its nearest match: under 1 kB).
constexpr size_t kMaxMessage = 4096;

std::string read_config(const std::string& text, const fs::path&) {
  const auto c = recoil::config::load_from_string(text, "fuzz.toml");
  const std::string once = recoil::config::to_toml(c);
  std::string twice;
  try {
    twice = recoil::config::to_toml(recoil::config::load_from_string(once, "written.toml"));
  } catch (const InputError& e) {
    return std::string("the written configuration does not load again: ") + e.what();
  }
  return once == twice ? "" : "the written configuration loads to another one";
}

bool same_value(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

std::string read_measurement(const std::string& text, const fs::path&) {
  const auto m = recoil::config::parse_measurement(text, "fuzz.csv");
  recoil::config::Measurement again;
  try {
    again = recoil::config::parse_measurement(recoil::config::measurement_csv(m), "written.csv");
  } catch (const InputError& e) {
    return std::string("the written measurement does not parse again: ") + e.what();
  }
  if (again.channels != m.channels || again.t.size() != m.t.size() || again.values.size() != m.values.size())
    return "the written measurement parses to other channels or rows";
  for (size_t i = 0; i < m.t.size(); ++i)
    if (!same_value(again.t[i], m.t[i])) return "the written measurement changes t at row " + std::to_string(i);
  for (size_t c = 0; c < m.values.size(); ++c)
    for (size_t i = 0; i < m.values[c].size(); ++i)
      if (!same_value(again.values[c][i], m.values[c][i]))
        return "the written measurement changes " + m.channels[c] + " at row " + std::to_string(i);
  return "";
}

std::string read_breech(const std::string& text, const fs::path& scratch) {
  { std::ofstream(scratch / "breech.csv", std::ios::binary) << text; }
  recoil::config::load_from_string("[breech]\nmodel = \"table\"\nfile = \"breech.csv\"\n",
                                   (scratch / "fuzz.toml").string());
  return "";
}

std::string outcome(Reader reader, const std::string& input, const fs::path& scratch, const std::string& file) {
  try {
    return reader(input, scratch);
  } catch (const InputError& e) {
    const std::string_view what = e.what();
    if (what.empty()) return "an empty error message";
    if (what.size() > kMaxMessage) return "an error message of " + std::to_string(what.size()) + " bytes";
    if (!test_utf8::valid(what)) return "an error message that is not UTF-8: " + std::string(what.substr(0, 200));
    if (what.find(file) == std::string_view::npos)
      return "an error message that does not name " + file + ": " + std::string(what.substr(0, 200));
  } catch (const std::exception& e) {
    return std::string("unexpected exception: ") + e.what();
  }
  return "";
}

void fuzz(const std::string& target, Reader reader, const std::string& file) {
  const fs::path scratch = fs::temp_directory_path() / ("recoil-fuzz-" + target + "-" + std::to_string(::getpid()));
  fs::create_directories(scratch);
  // Every kept regression input first, as it is.
  for (const auto& input : files_in(kDir / "regressions", target + "-"))
    EXPECT_EQ(outcome(reader, input, scratch, file), "") << "regression input of " << target;

  const auto corpus = files_in(kDir / "corpus" / target);
  ASSERT_FALSE(corpus.empty()) << "no corpus in " << (kDir / "corpus" / target);
  const long iterations = env_or("RECOIL_FUZZ_ITERATIONS", 1500);
  std::mt19937_64 rng(static_cast<uint64_t>(env_or("RECOIL_FUZZ_SEED", 20261217)));
  const char* save = std::getenv("RECOIL_FUZZ_SAVE");
  const double slow = static_cast<double>(env_or("RECOIL_FUZZ_SLOW_MS", 1000)) / 1000.0;
  int failures = 0;
  for (long i = 0; i < iterations && failures < 5; ++i) {
    const std::string input = mutate(corpus[i % corpus.size()], rng);
    const auto t0 = std::chrono::steady_clock::now();
    const std::string why = outcome(reader, input, scratch, file);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (seconds > slow) {  // not a failure (the machine may be loaded), but worth a look
      std::printf("fuzz: %s input %ld took %.2f s (%zu bytes)\n", target.c_str(), i, seconds, input.size());
      if (save) std::ofstream(fs::path(save) / (target + "-slow-" + std::to_string(i)), std::ios::binary) << input;
    }
    if (why.empty()) continue;
    ++failures;
    ADD_FAILURE() << target << " input " << i << ": " << why;
    if (save) std::ofstream(fs::path(save) / (target + "-" + std::to_string(i)), std::ios::binary) << input;
  }
  fs::remove_all(scratch);
}

TEST(Fuzz, MutatedConfigurationsLoadOrGiveAnInputError) { fuzz("config", read_config, "fuzz.toml"); }
TEST(Fuzz, MutatedMeasurementFilesParseOrGiveAnInputError) { fuzz("measurement", read_measurement, "fuzz.csv"); }
TEST(Fuzz, MutatedBreechTablesLoadOrGiveAnInputError) { fuzz("breech", read_breech, "breech.csv"); }

}  // namespace
