// The seeded mutations of the fuzzers (fuzz_inputs.cc: the readers in-process; fuzz_merge.cc:
// `recoil merge` on shard directories): byte flips, insertions of TOML and CSV tokens, deletions,
// duplicated chunks, deep nesting, long runs, extreme numbers, truncation, swapped lines.
#pragma once
#include <algorithm>
#include <random>
#include <string>
#include <vector>

namespace recoil::fuzz {

// Tokens that the readers treat specially, so that mutations reach past the first check.
inline const std::vector<std::string> kTokens{
    "[",           "]",
    "{",           "}",
    "[[",          "]]",
    "\"",          "'",
    "\"\"\"",      "'''",
    "=",           ".",
    ",",           "#",
    "\n",          "\r\n",
    "\\",          "\\u",
    "nan",         "inf",
    "-inf",        "1e308",
    "-0",          "0x1",
    "1e-320",      "true",
    "[]",          "{}",
    "a.b.",        "[a.b]",
    "\t",          "\0",
    "\xff",        "\xc3",
    "# set: ",     "t,",
    "tau",         "P_s",
    "Q",           "s_max",
    "mm",          "\"30 mm\"",
    "[effects.",   "rail_friction",
    "breech.file", "series.shots",
    "# sigma.s: ", "1e999",
    "+",           "--",
};

inline std::string mutate(std::string s, std::mt19937_64& rng) {
  auto pick = [&](size_t n) { return n == 0 ? size_t(0) : static_cast<size_t>(rng() % n); };
  const int edits = 1 + static_cast<int>(rng() % 6);
  for (int e = 0; e < edits; ++e) {
    const size_t at = pick(s.size() + 1);
    switch (rng() % 9) {
      case 0:  // flip a byte
        if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << (rng() % 8));
        break;
      case 1:  // insert a token
        s.insert(at, kTokens[pick(kTokens.size())]);
        break;
      case 2:  // delete a run
        if (!s.empty()) s.erase(pick(s.size()), 1 + pick(16));
        break;
      case 3: {  // duplicate a chunk
        if (s.empty()) break;
        const size_t from = pick(s.size()), len = 1 + pick(std::min<size_t>(64, s.size() - from));
        s.insert(at, s.substr(from, len));
        break;
      }
      case 4: {  // deep nesting of one kind
        static const std::vector<std::string> opens{"[", "{a=", "a.", "[a", "[[", "\"\\"};
        const std::string& o = opens[pick(opens.size())];
        std::string deep;
        for (size_t i = 0, n = 10 + pick(5000); i < n; ++i) deep += o;
        s.insert(at, deep);
        break;
      }
      case 5: {  // a long run of one character (lines, cells, strings)
        s.insert(at, std::string(1 + pick(100000), "a,.9\"#\n["[pick(9)]));
        break;
      }
      case 6: {  // replace a number by an extreme one
        static const std::vector<std::string> nums{
            "nan", "inf", "1e308", "-1e308", "4.9e-324", "0", "-0", "1e-300", "99999999999999999999", "1000", "-1"};
        const size_t d = s.find_first_of("0123456789", at);
        if (d != std::string::npos) s.replace(d, 1, nums[pick(nums.size())]);
        break;
      }
      case 7:  // truncate
        s.resize(at);
        break;
      default: {  // swap two lines
        const size_t a = s.find('\n', at);
        if (a == std::string::npos) break;
        const size_t b = s.find('\n', a + 1);
        if (b == std::string::npos) break;
        const std::string line = s.substr(a + 1, b - a);
        s.erase(a + 1, b - a);
        s.insert(pick(s.size() + 1), line);
      }
    }
  }
  return s;
}

}  // namespace recoil::fuzz
