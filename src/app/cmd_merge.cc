// recoil merge DIR... -o DIR
// Combines the shards of one Monte Carlo study (`recoil montecarlo --shard i/N`) or of one
// sweep (`recoil sweep --shard i/N`; the kind is read from shard.json, a mix is refused):
// checks that they are of the same study (design or grid, configuration hash, limits) and
// together cover every sample or grid point once, concatenates their samples.csv / sweep.csv
// in index order, and writes what a single run would: for Monte Carlo the statistics and the
// report (montecarlo.json and samples.csv byte-identical), for a sweep sweep.csv (byte-
// identical) with the sensitivity.json and sensitivity.png of shard 1.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include "app/commands.h"
#include "app/montecarlo_files.h"
#include "common/error.h"
#include "common/files.h"
#include "common/output_plan.h"
#include "common/staged_dir.h"
#include "common/text.h"
#include "config/input_file.h"

namespace recoil::app {
namespace {

struct MergeArgs {
  std::vector<std::string> dirs;
  std::string out_dir;
  bool quiet = false;
  std::string command;
};

struct Shard {
  std::string dir;
  std::string kind;  ///< "montecarlo" or "sweep"
  mc::Study study;   ///< Monte Carlo only
  mc::Json study_json;
  int index = 0, count = 0;
  std::uint64_t first = 0, last = 0;
};

Shard read_shard(const std::string& dir) {
  namespace fs = std::filesystem;
  const std::string path = (fs::path(dir) / "shard.json").string();
  if (!fs::exists(path))
    throw InputError(dir + ": no shard.json (not a directory written by recoil montecarlo|sweep --shard i/N)");
  // Read as every input is: no FIFO or device, at most max_input_bytes (docs/limits.md).
  std::string why;
  const auto text = config::read_text_file(path, &why);
  if (!text) throw InputError("cannot read shard file '" + path + "': " + why);
  mc::Json j;
  try {
    j = mc::Json::parse(*text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not JSON: " + mc::json_problem(e));
  }
  Shard s;
  s.dir = dir;
  if (!j.is_object() || !j.contains("study") || !j.contains("shard"))
    throw InputError(path + ": missing 'study' or 'shard'");
  try {
    s.kind = j.value("kind", std::string("montecarlo"));  // Monte Carlo shards came first, without a kind
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": kind: " + mc::json_problem(e));
  }
  if (s.kind == "montecarlo")
    s.study = mc::study_from_json(j["study"], path);
  else if (s.kind != "sweep")
    throw InputError(path + ": kind: expected montecarlo or sweep, got '" + text::echo(s.kind) + "'");
  s.study_json = j["study"];
  try {
    s.index = j["shard"].at("index").get<int>();
    s.count = j["shard"].at("count").get<int>();
    s.first = j["shard"].at("first").get<std::uint64_t>();
    s.last = j["shard"].at("last").get<std::uint64_t>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": shard: " + mc::json_problem(e));
  }
  return s;
}

// Sweep shards: sweep.csv rows concatenated in grid order (each shard's row count checked
// against its range), sensitivity.json and sensitivity.png copied from shard 1 (they do not
// depend on the grid).
int merge_sweep(const MergeArgs& a, const std::map<int, const Shard*>& by_index,
                std::chrono::steady_clock::time_point wall0) {
  namespace fs = std::filesystem;
  files::StagedDirectory out(a.out_dir);
  std::string csv, header;
  std::uint64_t expected = 0;
  for (const auto& [index, s] : by_index) {
    const std::string path = (fs::path(s->dir) / "sweep.csv").string();
    if (s->first != expected)
      throw InputError(s->dir + ": shard starts at grid point " + std::to_string(s->first) + ", expected " +
                       std::to_string(expected));
    std::string why, line;
    const auto in = config::LineReader::open(path, &why);
    if (!in) throw InputError("cannot read '" + path + "': " + why);
    if (!in->next(line)) throw InputError(path + ":1: empty (no header)");
    if (header.empty()) header = line, csv = line + "\n";
    if (line != header) throw InputError(path + ":1: the header does not match that of the first shard");
    for (; expected <= s->last && in->next(line); ++expected) csv += line + "\n";
    if (expected != s->last)
      throw InputError(path + ": " + std::to_string(expected - s->first) + " rows, the shard has grid points " +
                       std::to_string(s->first) + ".." + std::to_string(s->last - 1) + " (incomplete shard?)");
  }
  files::write_atomic(out.path("sweep.csv"), csv);
  const Shard& one = *by_index.at(1);
  for (const char* name : {"sensitivity.json", "sensitivity.png"}) {
    const std::string from = (fs::path(one.dir) / name).string();
    if (!fs::exists(from)) throw InputError(one.dir + ": no " + name + " (shard 1 of a sweep writes it)");
    std::error_code ec;
    fs::copy_file(from, out.path(name), ec);
    if (ec) throw OutputError("cannot write '" + out.path(name) + "': " + ec.message());
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  mc::Json run = {{"command", a.command}, {"merged", a.dirs}, {"wall_time_s", wall}};
  files::write_atomic(out.path("run.json"), run.dump(2) + "\n");
  out.commit();
  if (!a.quiet)
    std::fprintf(stderr, "recoil: merge: %zu sweep shards, %llu grid points; wrote %s\n", by_index.size(),
                 static_cast<unsigned long long>(expected), a.out_dir.c_str());
  return 0;
}

int merge(const MergeArgs& a) {
  namespace fs = std::filesystem;
  const auto wall0 = std::chrono::steady_clock::now();
  {
    // The shards are inputs: the output may neither be one of them nor hold one.
    files::OutputPlan plan;
    for (const auto& d : a.dirs) plan.input(d, "a shard");
    plan.directory(a.out_dir, "-o").check();
  }
  std::vector<Shard> shards;
  for (const auto& d : a.dirs) shards.push_back(read_shard(d));
  const Shard& ref = shards.front();
  std::map<int, const Shard*> by_index;
  for (const auto& s : shards) {
    if (s.kind != ref.kind)
      throw InputError(s.dir + ": a " + s.kind + " shard, " + ref.dir + " is a " + ref.kind + " shard (cannot mix)");
    if (s.study_json != ref.study_json)
      throw InputError(
          s.dir + ": a shard of another study than " + ref.dir +
          (ref.kind == "sweep" ? " (grid or configuration differ)" : " (design, configuration or limits differ)"));
    if (s.count != ref.count)
      throw InputError(s.dir + ": shard of " + std::to_string(s.count) + ", " + ref.dir + " of " +
                       std::to_string(ref.count));
    if (!by_index.emplace(s.index, &s).second)
      throw InputError(s.dir + ": shard " + std::to_string(s.index) + "/" + std::to_string(s.count) + " given twice");
  }
  std::string missing;
  for (int i = 1; i <= ref.count; ++i)
    if (!by_index.count(i)) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  if (!missing.empty()) throw InputError("merge: missing shard(s) " + missing + " of " + std::to_string(ref.count));

  if (ref.kind == "sweep") return merge_sweep(a, by_index, wall0);

  const analysis::mc::Design design = mc::design_of(ref.study);
  const std::string header = mc::csv_header(design);
  files::StagedDirectory out(a.out_dir);
  std::ofstream csv(out.path("samples.csv"), std::ios::binary);
  if (!csv) throw OutputError("cannot write '" + out.path("samples.csv") + "'");
  csv << header << "\n";
  std::uint64_t expected = 0;
  for (const auto& [index, s] : by_index) {
    const std::string path = (fs::path(s->dir) / "samples.csv").string();
    if (s->first != expected)
      throw InputError(s->dir + ": shard starts at sample " + std::to_string(s->first) + ", expected " +
                       std::to_string(expected));
    // Each row checked here, so that a bad cell is named by its shard file, line and column;
    // no more rows read than the shard has (a runaway file stops one row past its range).
    const auto in = mc::open_samples(path, design);
    for (std::string line; expected <= s->last && in->next(line); ++expected) {
      const std::string where = path + ":" + std::to_string(in->line_no());
      if (mc::parse_sample(line, design, where).index != expected)
        throw InputError(where + ": expected sample " + std::to_string(expected));
      csv << line << "\n";
    }
    if (expected != s->last)
      throw InputError(path + ": ends at sample " + std::to_string(expected) + ", the shard ends at " +
                       std::to_string(s->last) + " (incomplete shard?)");
  }
  csv.close();
  if (!csv) throw OutputError("cannot write '" + out.path("samples.csv") + "'");
  const auto s = mc::write_results(ref.study, out.path(""), a.command);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  mc::Json run = {{"command", a.command}, {"merged", a.dirs}, {"wall_time_s", wall}};
  files::write_atomic(out.path("run.json"), run.dump(2) + "\n");
  out.commit();
  if (!a.quiet)
    std::fprintf(stderr, "recoil: merge: %zu shards, %llu samples (%llu failed); wrote %s\n", shards.size(),
                 static_cast<unsigned long long>(s.rows), static_cast<unsigned long long>(s.failed), a.out_dir.c_str());
  return 0;
}

}  // namespace

Command register_merge(CLI::App& cli, const std::string& command_line) {
  auto a = std::make_shared<MergeArgs>();
  a->command = command_line;
  auto* sub = cli.add_subcommand("merge",
                                 "combine the shards of a Monte Carlo study or a sweep (montecarlo|sweep --shard i/N)");
  sub->add_option("dirs", a->dirs, "shard directories (any order)")->required()->check(CLI::ExistingDirectory);
  sub->add_option("-o,--output", a->out_dir, "output directory")->required();
  sub->add_flag("-q,--quiet", a->quiet, "no summary line on stderr");
  return {sub, [a] { return merge(*a); }};
}

}  // namespace recoil::app
