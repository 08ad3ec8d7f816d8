// Configuration loading (docs/interface.md, "Configuration (TOML)").
//  - Every configuration starts from the embedded default (reports/p64.toml, compiled in);
//    a key left out keeps it. A number is SI; a string "30 mm" is converted to SI.
//  - --set overrides ("pistol.m_s=0.25", "slide.s_max=31 mm") apply after the file, in order;
//    the value is read as a TOML value, or else as a string.
//  - Every problem is collected; one recoil::InputError is thrown whose what() has one line
//    per problem: "p64.toml:14: pistol.m_s: must be > 0, got -0.2",
//    "--set pistol.m_x=1: unknown key 'm_x' in [pistol], did you mean 'm_s'?".
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "config/config.h"

namespace recoil::config {

/// Reads the TOML file at `path` (breech.file is relative to its directory), then applies
/// `sets`. name and title default to the file's stem.
/// Throws recoil::InputError ("cannot read config 'x.toml': No such file or directory", or
/// the list of problems).
Config load_config(const std::string& path, const std::vector<std::string>& sets = {});

/// The embedded default (reports/p64.toml) with `sets` applied. Throws recoil::InputError.
Config load_default(const std::vector<std::string>& sets = {});

/// As load_config, from `text`; `display_name` names it in errors and locates breech.file.
Config load_from_string(std::string_view text, const std::string& display_name,
                        const std::vector<std::string>& sets = {});

/// The [limits.run] values of `sets` ("limits.run.max_depth=64") over the defaults: the
/// limits that apply while a configuration file is read, before its own [limits.run].
RunLimits limits_from_sets(const std::vector<std::string>& sets);

/// Throws InputError when a run of `c` with output step `dt_out` (named `dt_out_name` in the
/// message: "--dt-out", "report.dt_out") would hold more than [limits.run] max_samples
/// samples, or when dt_out is not a finite number > 0.
void check_output_size(const Config& c, double dt_out, std::string_view dt_out_name);

/// The text of reports/p64.toml as compiled into the binary.
std::string_view default_config_text();

}  // namespace recoil::config
