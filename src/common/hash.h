// A stable content hash (FNV-1a, 64 bit) for identifying configurations in reports.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace recoil {

inline std::string content_hash(std::string_view text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace recoil
