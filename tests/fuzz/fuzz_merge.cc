// The mutation fuzzer driving `recoil merge` (the binary, as a user runs it): the shards of a
// real two-shard Monte Carlo run and of a two-shard sweep, with shard.json, samples.csv or
// sweep.csv mutated (mutate.h, a fixed seed). Oracles: exit 0 or 2 only (never a crash, an
// output error or a hang: each run under `timeout 20`), every stderr line bounded (at most 600
// bytes) and valid UTF-8, and the shards themselves never changed by the merge.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "mutate.h"

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Valid UTF-8, checked here on its own (not with the program's code).
bool valid_utf8(const std::string& s) {
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const size_t n = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 2) return false;
    i += n;
  }
  return true;
}

int sh(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Shards {
  fs::path dir;
  Shards() {
    char tmpl[] = "/tmp/recoil-fuzz-merge-XXXXXX";
    dir = mkdtemp(tmpl);
    const std::string in = "cd '" + dir.string() + "' && ";
    std::ofstream(dir / "p.toml") << "name = \"p\"\n";
    for (int i = 1; i <= 2; ++i) {
      const std::string k = std::to_string(i);
      EXPECT_EQ(sh(in + RECOIL_BINARY " montecarlo -n 16 --dist 'spring.k=normal(1000,40)' -q --shard " + k +
                   "/2 -o mc" + k + " >/dev/null 2>&1"),
                0);
      EXPECT_EQ(sh(in + RECOIL_BINARY " sweep p.toml --vary spring.k=900,1000,1100,1200 -q --shard " + k + "/2 -o sw" +
                   k + " >/dev/null 2>&1"),
                0);
    }
  }
  ~Shards() { fs::remove_all(dir); }
};

TEST(FuzzMerge, MutatedShardsMergeOrGiveAnInputErrorWithABoundedMessage) {
  Shards s;
  ASSERT_EQ(sh("cd '" + s.dir.string() + "' && " RECOIL_BINARY " merge mc1 mc2 -o mc >/dev/null 2>&1"), 0);
  std::mt19937_64 rng(20261222);
  const char* kinds[] = {"mc", "sw"};
  const char* files[] = {"shard.json", "samples.csv", "sweep.csv"};
  int failures = 0;
  const long iterations =
      std::getenv("RECOIL_FUZZ_ITERATIONS") ? std::atol(std::getenv("RECOIL_FUZZ_ITERATIONS")) : 150;
  for (long i = 0; i < iterations && failures < 5; ++i) {
    const std::string kind = kinds[i % 2];
    const std::string file = kind == "mc" ? files[rng() % 2] : (rng() % 2 ? files[0] : files[2]);
    const fs::path work = s.dir / ("case" + std::to_string(i));
    fs::create_directories(work);
    for (int k = 1; k <= 2; ++k)
      fs::copy(s.dir / (kind + std::to_string(k)), work / (kind + std::to_string(k)), fs::copy_options::recursive);
    const fs::path victim = work / (kind + std::to_string(1 + rng() % 2)) / file;
    const std::string mutated = recoil::fuzz::mutate(slurp(victim), rng);
    std::ofstream(victim, std::ios::binary) << mutated;
    const int code = sh("cd '" + work.string() + "' && timeout 20 " RECOIL_BINARY " merge " + kind + "1 " + kind +
                        "2 -o merged >/dev/null 2>err.txt");
    const std::string err = slurp(work / "err.txt");
    std::string why;
    if (code != 0 && code != 2) why = "exit " + std::to_string(code);
    std::istringstream lines(err);
    for (std::string line; std::getline(lines, line);)
      if (line.size() > 600) why += " a stderr line of " + std::to_string(line.size()) + " bytes";
    if (!valid_utf8(err)) why += " stderr not valid UTF-8";
    if (slurp(victim) != mutated) why += " the shard was changed";
    if (!why.empty()) {
      ++failures;
      ADD_FAILURE() << "input " << i << " (" << victim.filename() << " of " << kind << "):" << why << "\n"
                    << err.substr(0, 2000);
    }
    fs::remove_all(work);
  }
}

}  // namespace
