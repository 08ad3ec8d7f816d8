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

/// The samples of a grid of step `dt` from t = 0 to `t_end`: floor(t_end / dt) + 1 (the count
/// check_output_size and check_grid_size check; +inf when dt is not a finite number > 0).
double grid_samples(double t_end, double dt);

/// Throws InputError "<what>: t = 0 .. <t_end> s at a step of <dt> s: N output samples, more
/// than the limit of ..." when such a grid (a run the program sets up itself: a fit's
/// observation of a measurement file, synth's samples) would hold more than `limits`
/// max_samples samples. The one rule of check_output_size, for a grid not given by an option.
void check_grid_size(const RunLimits& limits, std::string_view what, double t_end, double dt);

/// Throws InputError "<what>: N bytes (<how>), more than the limit of ... max_memory ..." when
/// the memory model's estimate `bytes` of what a command holds at once (docs/limits.md, "Memory
/// model") exceeds [limits.run] max_memory.
void check_memory(const RunLimits& limits, std::string_view what, double bytes);

/// The text of reports/p64.toml as compiled into the binary.
std::string_view default_config_text();

}  // namespace recoil::config
