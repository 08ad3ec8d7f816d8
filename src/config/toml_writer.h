// Writing a configuration back as TOML (e.g. calibrated.toml).
#pragma once
#include <string>

#include "config/config.h"

namespace recoil::config {

/// Every key that has a value, in schema order, in SI, each with a comment giving meaning
/// and unit; breech.file is written as an absolute path. load_from_string(to_toml(c))
/// gives back c's values.
std::string to_toml(const Config& c);

}  // namespace recoil::config
