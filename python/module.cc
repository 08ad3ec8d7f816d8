// recoil._recoil: the C++ side of the Python module (python/recoil/__init__.py wraps it).
//  - simulate(): one in-process run, the time series as NumPy arrays and summary.json as a dict;
//  - load_config(): the validated configuration (SI values and where each came from);
//  - run(): any command of the CLI in-process, by its command-line words (calibrate,
//    diagnose, report, ...), with the CLI's own options, checks and outputs;
//  - schema(): the configuration keys.
// Errors are the CLI's: InputError, SimulationError and OutputError become recoil.InputError,
// recoil.SimulationError and recoil.OutputError (subclasses of recoil.Error, with `exit_code`)
// with the same message the CLI prints after "recoil: <kind>: ".
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "config/schema.h"
#include "results/output.h"

namespace py = pybind11;

namespace {

using namespace recoil;

py::object from_json(const nlohmann::ordered_json& j) {
  // Through Python's json module: exact for numbers (round-trip text), keeps key order.
  return py::module_::import("json").attr("loads")(j.dump());
}

py::object value_object(const config::Value& v) {
  if (const auto* d = std::get_if<double>(&v)) return py::float_(*d);
  if (const auto* s = std::get_if<std::string>(&v)) return py::str(*s);
  return py::cast(std::get<std::vector<double>>(v));
}

// The columns of the time-series CSV (results/output.h), as arrays of the full precision.
py::dict series_arrays(const model::Params& p, const sim::Result& r) {
  constexpr std::array kColumns{"t",    "phi", "x_r", "y_r", "s",   "x_s", "y_s", "dphi", "dx_r",
                                "dy_r", "ds",  "F_h", "F_v", "M_h", "P_s", "Q",   "mode"};
  const auto n = static_cast<py::ssize_t>(r.samples.size());
  std::vector<py::array_t<double>> cols;
  for (size_t c = 0; c + 1 < kColumns.size(); ++c) cols.emplace_back(n);
  py::array_t<int> mode(n);
  std::vector<double*> ptr;
  for (auto& c : cols) ptr.push_back(c.mutable_data());
  int* m = mode.mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& s = r.samples[static_cast<size_t>(i)];
    const auto d = sim::derive(p, s.x);
    const std::array<double, 16> row{s.t,    s.x[0], s.x[1], s.x[2], s.x[3], d.x_s, d.y_s,      s.x[4],
                                     s.x[5], s.x[6], s.x[7], d.F_h,  d.F_v,  d.M_h, s.load.P_s, s.load.Q};
    for (size_t c = 0; c < row.size(); ++c) ptr[c][i] = row[c];
    m[i] = s.free ? 1 : 0;
  }
  py::dict out;
  for (size_t c = 0; c + 1 < kColumns.size(); ++c) out[kColumns[c]] = cols[c];
  out["mode"] = mode;
  return out;
}

py::tuple simulate(const std::string& config, const std::vector<std::string>& sets, double dt_out,
                   const std::string& command) {
  app::Run r;
  {
    py::gil_scoped_release unlocked;
    const config::Config cfg = app::load(config, sets);
    sim::Options o;
    o.dt_out = dt_out;
    r = app::run(cfg, o);
  }
  const auto summary = results::summary_json(r.config.params, r.result, r.metrics, app::run_meta(r.config, command));
  return py::make_tuple(series_arrays(r.config.params, r.result), from_json(summary));
}

py::dict load_config(const std::string& config, const std::vector<std::string>& sets) {
  config::Config c;
  {
    py::gil_scoped_release unlocked;
    c = app::load(config, sets);
  }
  py::dict out, provenance;
  for (const auto& k : config::schema()) {
    const auto v = k.get(c);
    if (!v) continue;
    py::dict node = out;
    std::string part, rest = k.section;
    while (!rest.empty()) {
      const size_t dot = rest.find('.');
      part = rest.substr(0, dot);
      rest = dot == std::string::npos ? "" : rest.substr(dot + 1);
      if (!node.contains(part)) node[part.c_str()] = py::dict();
      node = node[part.c_str()].cast<py::dict>();
    }
    node[k.name.c_str()] = value_object(*v);
    const auto it = c.provenance.find(k.path());
    py::dict origin;
    origin["origin"] = it == c.provenance.end() ? "default" : config::to_string(it->second.origin);
    origin["where"] = it == c.provenance.end() ? "" : it->second.where;
    provenance[k.path().c_str()] = origin;
  }
  out["provenance"] = provenance;
  out["source"] = c.source_path;
  return out;
}

// A command of the CLI, in-process. `words` are the arguments after "recoil".
int run(const std::vector<std::string>& words) {
  py::gil_scoped_release unlocked;
  std::string command = "recoil";
  for (const auto& w : words) command += " " + w;
  CLI::App cli{"recoil"};
  cli.require_subcommand(1);
  const std::vector<app::Command> commands = app::register_all(cli, command);
  std::vector<std::string> reversed(words.rbegin(), words.rend());
  try {
    cli.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw InputError(e.what());
  }
  for (const auto& c : commands)
    if (*c.sub) return c.action();
  return 1;
}

py::list schema() {
  py::list out;
  for (const auto& k : config::schema()) {
    py::dict d;
    d["path"] = k.path();
    d["section"] = k.section;
    d["name"] = k.name;
    d["unit"] = std::string(units::si_symbol(k.dim));
    d["meaning"] = k.meaning;
    d["origin"] = k.default_origin;
    out.append(d);
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(_recoil, m) {
  m.doc() = "recoil: semi-automatic pistol recoil simulator (C++ core)";
  m.attr("__version__") = RECOIL_VERSION;
  // The exception classes live in recoil/__init__.py (so that they carry exit_code); the
  // translator raises them by name.
  py::register_exception_translator([](std::exception_ptr p) {
    auto raise = [](const char* kind, const std::exception& e) {
      const py::object errors = py::module_::import("recoil._errors");
      PyErr_SetObject(errors.attr(kind).ptr(), py::str(e.what()).ptr());
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      raise("InputError", e);
    } catch (const SimulationError& e) {
      raise("SimulationError", e);
    } catch (const OutputError& e) {
      raise("OutputError", e);
    }
  });
  m.def("simulate", &simulate, py::arg("config"), py::arg("sets"), py::arg("dt_out"), py::arg("command"),
        "One run: (time series columns as NumPy arrays, summary.json as a dict).");
  m.def("load_config", &load_config, py::arg("config"), py::arg("sets"),
        "The validated configuration: nested dict of SI values, plus 'provenance' and 'source'.");
  m.def("run", &run, py::arg("words"), "Runs a CLI command in-process; returns its exit code.");
  m.def("schema", &schema, "The configuration keys (path, unit, meaning, origin of the default).");
}
