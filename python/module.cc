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
#include <new>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/pipeline.h"
#include "common/error.h"
#include "common/limits.h"
#include "config/schema.h"
#include "results/ballistics.h"
#include "results/output.h"

namespace py = pybind11;

namespace {

using namespace recoil;

// Text from the C++ side as a Python str: a byte that is not UTF-8 (a file name's, an echoed
// input's) comes through as its surrogate escape, as os.fsdecode would give it, never as an error.
py::str text(const std::string& s) {
  PyObject* o = PyUnicode_DecodeUTF8(s.data(), static_cast<py::ssize_t>(s.size()), "surrogateescape");
  if (!o) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(o);
}

py::object from_json(const nlohmann::ordered_json& j) {
  // Through Python's json module: exact for numbers (round-trip text), keeps key order; a string
  // that is not UTF-8 (a file name's) gets U+FFFD rather than failing the whole result.
  return py::module_::import("json").attr("loads")(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

py::object value_object(const config::Value& v) {
  if (const auto* d = std::get_if<double>(&v)) return py::float_(*d);
  if (const auto* s = std::get_if<std::string>(&v)) return text(*s);
  return py::cast(std::get<std::vector<double>>(v));
}

// The columns of the time-series CSV (results/output.h), as arrays of the full precision.
py::dict series_arrays(const model::Params& p, const sim::Result& r) {
  const auto& columns = results::timeseries_columns();  // the CSV's and the .npy's columns
  const auto n = static_cast<py::ssize_t>(r.samples.size());
  std::vector<py::array_t<double>> cols;
  for (size_t c = 0; c < columns.size(); ++c) cols.emplace_back(n);
  py::array_t<int> mode(n);
  std::vector<double*> ptr;
  for (auto& c : cols) ptr.push_back(c.mutable_data());
  int* m = mode.mutable_data();
  std::vector<double> row(columns.size());
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& s = r.samples[static_cast<size_t>(i)];
    results::timeseries_row(p, s, row.data());
    for (size_t c = 0; c < row.size(); ++c) ptr[c][i] = row[c];
    m[i] = s.free ? 1 : 0;
  }
  py::dict out;
  for (size_t c = 0; c < columns.size(); ++c) out[std::string(columns[c].name).c_str()] = cols[c];
  // pistol.action = "short_recoil": the barrel's columns, as in the CSV (s_b, theta_b, lambda, ...).
  if (!r.barrel.empty() && r.barrel.size() == r.samples.size())
    for (const auto& c : results::barrel_columns()) {
      py::array_t<double> a(n);
      double* v = a.mutable_data();
      for (py::ssize_t i = 0; i < n; ++i) {
        const auto k = static_cast<size_t>(i);
        v[i] = c.get(p, r.samples[k], r.barrel[k]);
      }
      out[std::string(c.name).c_str()] = a;
    }
  out[std::string(results::kModeColumn).c_str()] = mode;
  return out;
}

// The CLI's simulate (app::simulate_run): the same loading, the same check of the output step
// against [limits.run] (named "dt_out"), the same run. The C++ work runs without the GIL, so
// that threads calling simulate run side by side; the Python objects are made with it.
py::tuple simulate(const std::string& config, const std::vector<std::string>& sets, double dt_out,
                   const std::string& command) {
  app::Run r;
  nlohmann::ordered_json summary;
  {
    py::gil_scoped_release unlocked;
    app::SimulateArgs a;
    a.config = config;
    a.sets = sets;
    a.dt_out = dt_out;
    r = app::simulate_run(a, "dt_out");
    summary = results::summary_json(r.config.params, r.result, r.metrics, app::run_meta(r.config, command));
  }
  return py::make_tuple(series_arrays(r.config.params, r.result), from_json(summary));
}

// The CLI's ballistics (app::ballistics_run): ballistics.json as a dict and the columns of
// ballistics.csv as NumPy arrays.
py::tuple ballistics(const std::string& config, const std::vector<std::string>& sets, double rtol, double dt_out,
                     const std::string& command) {
  app::BallisticsRun r;
  nlohmann::ordered_json figures;
  {
    py::gil_scoped_release unlocked;
    r = app::ballistics_run(config, sets, rtol, dt_out);
    figures = results::ballistics_json(r.config.params.ballistics, r.result, app::run_meta(r.config, command));
  }
  const auto n = static_cast<py::ssize_t>(r.result.samples.size());
  py::dict series;
  const std::array<std::pair<const char*, double sim::BallisticsSample::*>, 7> columns{
      {{"t", &sim::BallisticsSample::t},
       {"p", &sim::BallisticsSample::p},
       {"p_b", &sim::BallisticsSample::p_b},
       {"p_s", &sim::BallisticsSample::p_s},
       {"v", &sim::BallisticsSample::v},
       {"l", &sim::BallisticsSample::l},
       {"psi", &sim::BallisticsSample::psi}}};
  for (const auto& [name, member] : columns) {
    py::array_t<double> a(n);
    auto v = a.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) v(i) = r.result.samples[static_cast<size_t>(i)].*member;
    series[name] = a;
  }
  return py::make_tuple(series, from_json(figures));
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
    origin["where"] = text(it == c.provenance.end() ? "" : it->second.where);
    provenance[k.path().c_str()] = origin;
  }
  out["provenance"] = provenance;
  out["source"] = text(c.source_path);
  return out;
}

// A command of the CLI, in-process. `words` are the arguments after "recoil". The same front
// door as main(): app::register_all (the commands, their --max-<name> limit options and their
// checks of every value), then the chosen command's action, all without the GIL (nothing here
// touches a Python object).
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
    if (*c.sub) {
      const std::string results = "the results of 'recoil " + c.sub->get_name() + "'";
      Building whole(results.c_str());
      return c.action();
    }
  return 1;
}

// The text `recoil schema` prints (no standard output to capture: threads may print meanwhile).
std::string schema_json() {
  py::gil_scoped_release unlocked;
  return app::schema_json();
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
  // NumPy imported here, once, under the GIL and the import lock: pybind11's NumPy API table is
  // a function-local static (npy_api::get()) whose first use imports numpy; made lazily by
  // threads, its initialization guard and the GIL deadlock (pybind/pybind11#4877). Making an
  // array of each element type the module returns initializes every such static now.
  py::module_::import("numpy");
  (void)py::array_t<double>(0);
  (void)py::array_t<int>(0);
  // The exception classes live in recoil/_errors.py (so that they carry exit_code); the
  // translator raises them by name. The CLI's errors keep their kind; an allocation failure is
  // the CLI's "out of memory while building ..." (exit code 1), any other C++ error a
  // recoil.Error with its message: nothing from the C++ side comes out as another type.
  py::register_exception_translator([](std::exception_ptr p) {
    auto raise = [](const char* kind, const std::string& what) {
      const py::object errors = py::module_::import("recoil._errors");
      // A message is printed: a byte that is not UTF-8 shows as \xNN, never fails to print.
      PyObject* message = PyUnicode_DecodeUTF8(what.data(), static_cast<py::ssize_t>(what.size()), "backslashreplace");
      if (!message) return;  // the decoding's own error stands
      PyErr_SetObject(errors.attr(kind).ptr(), message);
      Py_DECREF(message);
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      raise("InputError", e.what());
    } catch (const SimulationError& e) {
      raise("SimulationError", e.what());
    } catch (const OutputError& e) {
      raise("OutputError", e.what());
    } catch (const std::bad_alloc&) {
      raise("Error", app::out_of_memory_message());
    } catch (const std::length_error&) {
      raise("Error", app::out_of_memory_message());
    } catch (const py::error_already_set&) {
      throw;  // a Python exception on its way back: pybind11 restores it
    } catch (const py::builtin_exception&) {
      throw;  // pybind11's own (py::cast_error, ...), raised as their Python types
    } catch (const std::exception& e) {
      raise("Error", e.what());
    }
  });
  m.def("simulate", &simulate, py::arg("config"), py::arg("sets"), py::arg("dt_out"), py::arg("command"),
        "One run: (time series columns as NumPy arrays, summary.json as a dict).");
  m.def("ballistics", &ballistics, py::arg("config"), py::arg("sets"), py::arg("rtol"), py::arg("dt_out"),
        py::arg("command"), "Fixed-breech interior ballistics: (ballistics.csv columns, ballistics.json as a dict).");
  m.def("load_config", &load_config, py::arg("config"), py::arg("sets"),
        "The validated configuration: nested dict of SI values, plus 'provenance' and 'source'.");
  m.def("run", &run, py::arg("words"), "Runs a CLI command in-process; returns its exit code.");
  m.def("schema", &schema, "The configuration keys (path, unit, meaning, origin of the default).");
  m.def("schema_json", &schema_json, "The JSON Schema of the configuration: the text `recoil schema` prints.");
}
