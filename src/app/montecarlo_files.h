// The files of `recoil montecarlo` and `recoil merge` (docs/montecarlo.md): samples.csv (one row
// per sample: index, inputs SI, metrics SI, status, reason), shard.json (a shard's design and
// index range), montecarlo.json (the statistics) and the report. Every number is written in its
// shortest round-trip form, so a row read back is the row that was computed, bit for bit, and
// the statistics made from a merged samples.csv equal those of a single run.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/montecarlo.h"
#include "config/config.h"
#include "config/input_file.h"

namespace recoil::app::mc {

using Json = nlohmann::ordered_json;

/// Everything needed to make the statistics and the report from samples.csv: the design as
/// given (texts, so that a shard's design can be compared and parsed again), the limits and the
/// configuration's identity. Written into shard.json; montecarlo.json repeats it.
struct Study {
  std::uint64_t samples = 0, seed = 1;
  std::string sampler = "random";
  std::vector<std::string> dists;         ///< "spring.k=normal(1000 N/m, 40 N/m)"
  std::vector<std::string> correlations;  ///< "breech.P_max,breech.t_m=0.6"
  std::vector<config::Limit> limits;
  std::string name, title, config, config_hash;
  int shots = 1;
};

Json study_json(const Study& s);
/// Throws InputError naming `where` for a malformed object.
Study study_from_json(const Json& j, const std::string& where);
/// What is wrong with a JSON input, bounded whatever the input: the parser's message names the
/// byte and the rule, never the text it read ("syntax error at byte 1483").
std::string json_problem(const nlohmann::json::exception& e);
analysis::mc::Design design_of(const Study& s);

/// A shard's index range for `--shard i/N` over `items` things (samples, grid points): the i-th
/// of N contiguous blocks [items (i-1)/N, items i/N). Sets index and count; throws InputError
/// naming the text for a malformed i/N or more shards than `what` ("samples").
std::pair<std::uint64_t, std::uint64_t> shard_range(const std::string& text, std::uint64_t items,
                                                    const std::string& what, int& index, int& count);

/// The first line of samples.csv (no newline).
std::string csv_header(const analysis::mc::Design& d);
/// One row with its newline.
std::string csv_row(const analysis::mc::Row& r);

/// One row of samples.csv; `where` is "<file>:<line>". Throws InputError naming it and the
/// column for a cell that is not a finite number, a wrong width or status.
analysis::mc::Row parse_sample(const std::string& line, const analysis::mc::Design& d, const std::string& where);

/// samples.csv at `path` opened as every input is (config::LineReader: no special files, lines
/// bounded), its header checked against the design and read.
std::unique_ptr<config::LineReader> open_samples(const std::string& path, const analysis::mc::Design& d);

/// Streams samples.csv at `path`: checks the header against the design and calls `row` for
/// every row. Throws InputError naming file and line for anything malformed.
void read_samples(const std::string& path, const analysis::mc::Design& d,
                  const std::function<void(const analysis::mc::Row&)>& row);

/// montecarlo.json: the study, counts, per input and metric statistics, limits, rank correlations.
Json summary_json(const Study& s, const analysis::mc::Design& d, const analysis::mc::Summary& m);

/// From a finished samples.csv in `dir` (a staging directory): the two statistics passes, then
/// montecarlo.json, index.html, report.pdf and plots/ beside it. Returns the summary.
analysis::mc::Summary write_results(const Study& s, const std::string& dir, const std::string& command);

}  // namespace recoil::app::mc
