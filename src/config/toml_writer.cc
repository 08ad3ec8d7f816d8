#include "config/toml_writer.h"

#include <toml++/toml.h>

#include <filesystem>
#include <sstream>

#include "common/text.h"
#include "config/schema.h"

namespace recoil::config {
namespace {

// A real number that reads back as a TOML float: "0.42", "1000.0", "1e-08".
std::string toml_float(double v) {
  std::string s = text::shortest(v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

std::string toml_string(const std::string& s) {
  std::ostringstream out;
  out << toml::value<std::string>(s);
  return out.str();
}

std::string toml_value(const Key& k, const Value& v) {
  switch (k.kind) {
    case Kind::Text:
    case Kind::Choice:
      return toml_string(std::get<std::string>(v));
    case Kind::Path: {
      const auto& path = std::get<std::string>(v);
      return toml_string(path.empty() ? path : std::filesystem::absolute(path).lexically_normal().string());
    }
    case Kind::Integer:
      return text::shortest(std::get<double>(v));
    case Kind::Number:
      return toml_float(std::get<double>(v));
    case Kind::NumberList: {
      std::string out = "[";
      for (double x : std::get<std::vector<double>>(v)) out += (out.size() > 1 ? ", " : "") + toml_float(x);
      return out + "]";
    }
  }
  return "\"\"";
}

std::string unit_note(const Key& k) {
  if (k.dim == units::Dim::None || k.kind == Kind::Text || k.kind == Kind::Choice || k.kind == Kind::Path) return "";
  return " (" + std::string(units::si_symbol(k.dim)) + ")";
}

}  // namespace

std::string to_toml(const Config& c) {
  std::ostringstream out;
  out << "# Written by recoil " RECOIL_VERSION ": every value in SI units.\n";
  const std::string* section = nullptr;
  for (const auto& k : schema()) {
    const auto v = k.get(c);
    if (!v) continue;
    // A section header before its first key that has a value.
    if (!section || *section != k.section) {
      if (!k.section.empty()) out << "\n[" << k.section << "]\n";
      section = &k.section;
    }
    out << k.name << " = " << toml_value(k, *v) << "  # " << k.meaning << unit_note(k) << "\n";
  }
  return out.str();
}

}  // namespace recoil::config
