"""recoil: the recoil of a semi-automatic pistol (4-DOF planar model of the P-64), from Python.

The same program as the `recoil` command, in-process:

    import recoil
    r = recoil.simulate(set={"spring.k": 1200}, shots=4)
    r["metrics"]["phi_max"]          # summary.json, as a dict (SI units)
    r["timeseries"]["s"]             # the time series, one NumPy array per CSV column

`load_config`, `calibrate`, `diagnose` and `report` mirror the commands of the same names and
return what their JSON files hold. Errors are the CLI's, as exceptions with the same message:
InputError (exit code 2), SimulationError (3), OutputError (4), all subclasses of Error.
"""

import json as _json
import math as _math
import os as _os
import shutil as _shutil
import tempfile as _tempfile

from ._errors import Error, InputError, OutputError, SimulationError
from . import _recoil

__version__ = _recoil.__version__
__all__ = ["simulate", "load_config", "calibrate", "diagnose", "report", "schema",
           "Error", "InputError", "SimulationError", "OutputError"]


def _config_path(config):
    if config is None:
        return ""
    if isinstance(config, (str, _os.PathLike)):
        return _os.fspath(config)
    raise InputError(f"config: expected a path or None, got {type(config).__name__}")


def _value_text(key, v):
    # --set reads the value as TOML (or, failing that, as a string).
    if isinstance(v, bool):
        raise InputError(f"--set {key}: expected a number or a string with a unit, got {v!r}")
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if _math.isfinite(v) else _json.dumps(str(v))  # the loader names the rule
    if isinstance(v, str):
        return _json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value_text(key, x) for x in v) + "]"
    try:  # NumPy scalars
        return repr(float(v))
    except (TypeError, ValueError):
        raise InputError(f"--set {key}: cannot use a value of type {type(v).__name__}") from None


def _sets(set, shots=None):
    # {"spring.k": 1200} or ["spring.k=1200"] -> the --set words of the CLI.
    out = []
    if set:
        if hasattr(set, "items"):
            out += [f"{k}={_value_text(k, v)}" for k, v in set.items()]
        else:
            out += [str(s) for s in set]
    if shots is not None:
        out.append(f"series.shots={shots}")
    return out


def simulate(config=None, set=None, shots=None, dt_out=1e-5):
    """Simulates one configuration, like `recoil simulate CONFIG --set ... --shots N --dt-out S`.

    config: path of a TOML configuration, or None for the embedded P-64 default.
    set: {"section.key": value} overrides (numbers SI, or strings with a unit, "31 mm").
    Returns summary.json as a dict (run, metrics, shots, events, solver, energy) with one more
    key, "timeseries": {column: numpy array} in the CSV's columns (t, phi, x_r, ..., mode).
    """
    if isinstance(dt_out, bool) or not isinstance(dt_out, (int, float)) or not dt_out > 0:
        raise InputError(f"dt_out: must be > 0 (s), got {dt_out!r}")
    if shots is not None and (isinstance(shots, bool) or not isinstance(shots, int) or not 1 <= shots <= 1000):
        raise InputError(f"shots: must be an integer in [1, 1000], got {shots!r}")
    command = f"recoil.simulate(config={config!r}, set={set!r}, shots={shots!r}, dt_out={dt_out!r})"
    series, summary = _recoil.simulate(_config_path(config), _sets(set, shots), float(dt_out), command)
    summary["timeseries"] = series
    return summary


def load_config(config=None, set=None):
    """The validated configuration, as the commands see it: {section: {key: value}} in SI, plus
    "provenance" ({"pistol.m_s": {"origin": "default"|"file"|"set", "where": ...}}) and "source"."""
    return _recoil.load_config(_config_path(config), _sets(set))


def schema():
    """The JSON Schema of the configuration (what `recoil schema` prints), as a dict."""
    return _json.loads(_run_capture(["schema"]))


def _run_capture(words):
    # `recoil schema` prints to stdout; read it back through a file descriptor.
    import sys
    sys.stdout.flush()
    with _tempfile.TemporaryFile(mode="w+b") as f:
        saved = _os.dup(1)
        try:
            _os.dup2(f.fileno(), 1)
            _run(words)
        finally:
            _os.dup2(saved, 1)
            _os.close(saved)
        f.seek(0)
        return f.read().decode()


def _run(words):
    code = _recoil.run([str(w) for w in words])
    if code != 0:
        raise Error(f"recoil {words[0]} exited with code {code}")
    return code


def _words(name, config, data=(), sets=None, options=None):
    words = [name]
    if config is not None:
        words.append(_config_path(config))
    for d in data:
        words += ["--data", _os.fspath(d)]
    for s in _sets(sets):
        words += ["--set", s]
    for k, v in (options or {}).items():
        if v is None or v is False:
            continue
        words.append(k)
        if v is not True:
            words.append(",".join(map(str, v)) if isinstance(v, (list, tuple)) else str(v))
    return words


class _Output:
    """The output directory: the caller's, or a temporary one removed afterwards."""

    def __init__(self, output):
        self.keep = output is not None
        self.base = None if self.keep else _tempfile.mkdtemp(prefix="recoil-")
        self.path = _os.fspath(output) if self.keep else _os.path.join(self.base, "out")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.base:
            _shutil.rmtree(self.base, ignore_errors=True)


def _as_list(x):
    return [] if x is None else [x] if isinstance(x, (str, _os.PathLike)) else list(x)


def calibrate(config, data, fit=None, set=None, time_offset=False, solver=None, max_iterations=None, jobs=None,
              output=None):
    """Fits model parameters to measurement files, like `recoil calibrate CONFIG --data ...`.

    Returns calibration.json as a dict, with "calibrated_toml" (the text of calibrated.toml) added.
    output: directory to keep the files in (calibration.json, calibrated.toml, fit.png, fit.pdf);
    None writes them to a temporary directory. A fit that does not converge raises
    SimulationError (exit code 3 in the CLI); its `result` attribute holds the JSON anyway.
    """
    with _Output(output) as out:
        words = _words("calibrate", config, _as_list(data), set,
                       {"--fit": fit, "--time-offset": time_offset, "--solver": solver,
                        "--max-iterations": max_iterations, "-j": jobs, "-o": out.path})
        code = _recoil.run(words)
        result = _read_json(_os.path.join(out.path, "calibration.json"))
        with open(_os.path.join(out.path, "calibrated.toml")) as f:
            result["calibrated_toml"] = f.read()
    if code == 3:
        e = SimulationError("calibration did not converge: " + str(result.get("reason", "")))
        e.result = result
        raise e
    if code != 0:
        raise Error(f"recoil calibrate exited with code {code}")
    return result


def diagnose(config, data, holdout=None, set=None, candidates=None, refit=None, max_iterations=None, jobs=None,
             output=None):
    """The sim-to-real gap diagnosis, like `recoil diagnose CONFIG --data ... --holdout ...`.

    Returns diagnosis.json as a dict (verdict, localization, candidates, ...). output: directory
    to keep diagnosis.json, index.html, report.pdf and plots/ in; None uses a temporary one.
    """
    with _Output(output) as out:
        words = _words("diagnose", config, _as_list(data), set,
                       {"--candidates": candidates, "--refit": refit, "--max-iterations": max_iterations,
                        "-j": jobs, "-o": out.path})
        for h in _as_list(holdout):
            words += ["--holdout", _os.fspath(h)]
        _run(words)
        return _read_json(_os.path.join(out.path, "diagnosis.json"))


def report(config=None, set=None, output="reports/out"):
    """Writes the engineering report(s), like `recoil report CONFIG... -o DIR`.

    config: a path, a list of paths, or None (the embedded default). Returns summary.json of the
    report as a dict (a list of them for a list of configurations), each with "directory" added.
    """
    configs = _as_list(config)
    words = ["report", *map(_os.fspath, configs)]
    for s in _sets(set):
        words += ["--set", s]
    words += ["-o", _os.fspath(output)]
    names = [load_config(c, set)["name"] for c in configs] or [load_config(None, set)["name"]]
    _run(words)
    out = []
    for n in names:
        d = _os.path.join(_os.fspath(output), n)
        s = _read_json(_os.path.join(d, "summary.json"))
        s["directory"] = d
        out.append(s)
    return out if isinstance(config, (list, tuple)) else out[0]


def _read_json(path):
    with open(path) as f:
        return _json.load(f)
