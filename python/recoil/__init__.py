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
import numbers as _numbers
import os as _os
import shutil as _shutil
import tempfile as _tempfile

from ._errors import Error, InputError, OutputError, SimulationError
from . import _recoil

__version__ = _recoil.__version__
__all__ = ["simulate", "load_config", "calibrate", "diagnose", "report", "schema",
           "Error", "InputError", "SimulationError", "OutputError"]


def _fs(name, path):
    # A path as the C++ side reads it: the bytes of the file name (os.fsencode), so that any name
    # the file system can hold gets through and anything else is an InputError naming the argument.
    if isinstance(path, bool) or not isinstance(path, (str, bytes, _os.PathLike)):
        raise InputError(f"{name}: expected a path, got {type(path).__name__}")
    try:
        word = _os.fsencode(path)
    except (TypeError, UnicodeError):
        raise InputError(f"{name}: not a file name this system can hold") from None
    return _no_nul(name, word)


def _no_nul(name, word):
    # A command line cannot hold a NUL character; neither can the words the module passes on.
    if b"\0" in word:
        raise InputError(f"{name}: must not contain a NUL character")
    return word


def _config_path(config):
    return b"" if config is None else _fs("config", config)


def _value_text(key, v, inner=False):
    # --set reads the value as TOML (or, failing that, as a string).
    if isinstance(v, bool):
        raise InputError(f"--set {key}: expected a number or a string with a unit, got {v!r}")
    if isinstance(v, int):
        try:
            return str(v)
        except ValueError:  # more digits than Python prints: as far out of range as inf
            return _value_text(key, (_math.inf if v > 0 else -_math.inf))
    if isinstance(v, float):
        return repr(v) if _math.isfinite(v) else _json.dumps(str(v))  # the loader names the rule
    if isinstance(v, str):
        return _json.dumps(v)  # ASCII, every control character escaped
    if isinstance(v, (list, tuple)) and not inner:
        return "[" + ", ".join(_value_text(key, x, inner=True) for x in v) + "]"
    if isinstance(v, _numbers.Real):  # NumPy scalars
        try:
            return _value_text(key, float(v))
        except (TypeError, ValueError, OverflowError):
            pass
    what = "a list inside a list" if isinstance(v, (list, tuple)) else f"a value of type {type(v).__name__}"
    raise InputError(f"--set {key}: cannot use {what} (a number, a string with a unit, or a list of numbers)")


def _set_word(s, name="set"):
    if not isinstance(s, (str, bytes)):
        raise InputError(f"{name}: expected 'section.key=value' strings, got {type(s).__name__}")
    # A word of bytes, whatever the string holds.
    return _no_nul(name, s if isinstance(s, bytes) else s.encode("utf-8", "surrogatepass"))


def _sets(set, shots=None):
    # {"spring.k": 1200} or ["spring.k=1200"] -> the --set words of the CLI.
    out = []
    if set is not None:
        if hasattr(set, "items"):
            for k, v in set.items():
                if not isinstance(k, str):
                    raise InputError(f"set: expected 'section.key' names, got a key of type {type(k).__name__}")
                out.append(_set_word(f"{k}=") + _value_text(k, v).encode())
        elif isinstance(set, (list, tuple)):
            out += [_set_word(s) for s in set]
        else:
            raise InputError(f"set: expected a dict {{'section.key': value}} or a list of 'section.key=value' "
                             f"strings, got {type(set).__name__}")
    if shots is not None:
        out.append(f"series.shots={shots}".encode())
    return out


def _shots(shots):
    # An integer; its range is series.shots's rule, checked by the loader.
    if shots is None:
        return None
    if isinstance(shots, bool) or not isinstance(shots, _numbers.Integral):
        raise InputError(f"shots: expected an integer, got {type(shots).__name__}")
    return _value_text("series.shots", int(shots))


def _seconds(name, v):
    # A number of seconds; its rule (finite, > 0, within [limits.run] max_samples) is the CLI's,
    # checked on the C++ side.
    if isinstance(v, bool) or not isinstance(v, _numbers.Real):
        raise InputError(f"{name}: expected a number of seconds, got {type(v).__name__}")
    try:
        return float(v)
    except OverflowError:  # an integer past the largest float: as far out as inf
        return (_math.inf if v > 0 else -_math.inf)


def simulate(config=None, set=None, shots=None, dt_out=1e-5):
    """Simulates one configuration, like `recoil simulate CONFIG --set ... --shots N --dt-out S`.

    config: path of a TOML configuration, or None for the embedded P-64 default.
    set: {"section.key": value} overrides (numbers SI, or strings with a unit, "31 mm").
    dt_out: the output step (s); as for --dt-out it must be finite, > 0, and give no more than
    [limits.run] max_samples samples.
    Returns summary.json as a dict (run, metrics, shots, events, solver, energy) with one more
    key, "timeseries": {column: numpy array} in the CSV's columns (t, phi, x_r, ..., mode).
    """
    dt = _seconds("dt_out", dt_out)
    path, words = _config_path(config), _sets(set, _shots(shots))
    command = f"recoil.simulate(config={_os.fsdecode(path) or None!r}, set={[_os.fsdecode(w) for w in words]!r}, " \
              f"dt_out={dt!r})"
    series, summary = _recoil.simulate(path, words, dt, command)
    summary["timeseries"] = series
    return summary


def ballistics(config=None, set=None, rtol=1e-12, dt_out=1e-6):
    """Fixed-breech interior ballistics of the configuration's [ballistics] section, like
    `recoil ballistics CONFIG --set ... --rtol R --dt-out S`: what a proof barrel measures.

    Returns ballistics.json as a dict (figures v_e, t_e, p_max, p_b_max, p_s_max, t_m, l_m, psi_e,
    ... in SI; burnout, shot_start, after_effect, energy, checks) with one more key, "timeseries":
    {t, p, p_b, p_s, v, l, psi} as numpy arrays (s, Pa, Pa, Pa, m/s, m, -).
    """
    path, words = _config_path(config), _sets(set)
    if not (isinstance(rtol, (int, float)) and 1e-14 <= rtol <= 1e-4):
        raise InputError(f"rtol: must be a number in [1e-14, 0.0001], got {rtol!r}")
    if not (isinstance(dt_out, (int, float)) and 0 <= dt_out <= 1e-3):
        raise InputError(f"dt_out: must be a number in [0, 0.001] (s), got {dt_out!r}")
    command = f"recoil.ballistics(config={_os.fsdecode(path) or None!r}, set={[_os.fsdecode(w) for w in words]!r}, " \
              f"rtol={rtol!r}, dt_out={dt_out!r})"
    series, result = _recoil.ballistics(path, words, float(rtol), float(dt_out), command)
    result["timeseries"] = series
    return result


def load_config(config=None, set=None):
    """The validated configuration, as the commands see it: {section: {key: value}} in SI, plus
    "provenance" ({"pistol.m_s": {"origin": "default"|"file"|"set", "where": ...}}) and "source"."""
    return _recoil.load_config(_config_path(config), _sets(set))


def schema():
    """The JSON Schema of the configuration (what `recoil schema` prints), as a dict."""
    return _json.loads(_recoil.schema_json())


def _run(words):
    code = _recoil.run(words)
    if code != 0:
        raise Error(f"recoil {_os.fsdecode(words[0])} exited with code {code}")
    return code


def _option_text(name, v):
    # An option's value as its word on the command line; the CLI checks what it says.
    if isinstance(v, (list, tuple)):
        return ",".join(_option_text(name, x) for x in v)
    if isinstance(v, bool) or not isinstance(v, (str, bytes, _numbers.Real)):
        raise InputError(f"{name}: cannot use a value of type {type(v).__name__}")
    if isinstance(v, (str, bytes)):
        return _os.fsdecode(v)
    if isinstance(v, _numbers.Integral):
        try:
            return str(int(v))
        except ValueError:  # more digits than Python prints
            v = (_math.inf if v > 0 else -_math.inf)
    return repr(float(v))


def _words(name, positional=(), data=(), sets=None, options=None):
    # The command line of `recoil NAME`: options first, then "--" and the configurations, so
    # that a file name that starts with "-" is a file name.
    words = [name]
    for d in data:
        words += ["--data", _fs("data", d)]
    for s in _sets(sets):
        words += ["--set", s]
    for k, v in (options or {}).items():
        if v is None or v is False:
            continue
        words.append(k)
        if v is not True:
            words.append(_fs(k, v) if k == "-o" else _set_word(_option_text(k, v), k))
    return words + ["--", *positional] if positional else words


def _output_dir(output):
    return _os.fsdecode(_fs("output", output))


class _Output:
    """The output directory: the caller's, or a temporary one removed afterwards."""

    def __init__(self, output):
        self.keep = output is not None
        self.base = None if self.keep else _tempfile.mkdtemp(prefix="recoil-")
        self.path = _output_dir(output) if self.keep else _os.path.join(self.base, "out")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.base:
            _shutil.rmtree(self.base, ignore_errors=True)


def _as_list(name, x):
    if x is None:
        return []
    if isinstance(x, (str, bytes, _os.PathLike)):
        return [x]
    if not isinstance(x, (list, tuple)):
        raise InputError(f"{name}: expected a path or a list of paths, got {type(x).__name__}")
    return list(x)


def _configs(config):
    return [_config_path(c) for c in _as_list("config", config)]


def calibrate(config, data, fit=None, set=None, time_offset=False, solver=None, max_iterations=None, jobs=None,
              output=None):
    """Fits model parameters to measurement files, like `recoil calibrate CONFIG --data ...`.

    Returns calibration.json as a dict, with "calibrated_toml" (the text of calibrated.toml) added.
    output: directory to keep the files in (calibration.json, calibrated.toml, fit.png, fit.pdf);
    None writes them to a temporary directory. A fit that does not converge raises
    SimulationError (exit code 3 in the CLI); its `result` attribute holds the JSON anyway.
    """
    with _Output(output) as out:
        words = _words("calibrate", _configs(config), _as_list("data", data), set,
                       {"--fit": fit, "--time-offset": time_offset, "--solver": solver,
                        "--max-iterations": max_iterations, "-j": jobs, "-o": out.path})
        code = _recoil.run(words)  # an error of the CLI is raised as its exception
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
        words = _words("diagnose", _configs(config), _as_list("data", data), set,
                       {"--candidates": candidates, "--refit": refit, "--max-iterations": max_iterations,
                        "-j": jobs, "-o": out.path})
        words[1:1] = [w for h in _as_list("holdout", holdout) for w in ("--holdout", _fs("holdout", h))]
        _run(words)
        return _read_json(_os.path.join(out.path, "diagnosis.json"))


def report(config=None, set=None, output="reports/out"):
    """Writes the engineering report(s), like `recoil report CONFIG... -o DIR`.

    config: a path, a list of paths, or None (the embedded default). Returns summary.json of the
    report as a dict (a list of them for a list of configurations), each with "directory" added.
    """
    # The CLI's command line, run by the CLI's code: its checks, its limits and its rules for
    # where it may write apply as they do to `recoil report`.
    configs = _configs(config)
    output = _output_dir(output)
    _run(_words("report", configs, sets=set, options={"-o": output}))
    names = [load_config(c, set)["name"] for c in configs] or [load_config(None, set)["name"]]
    out = []
    for n in names:
        d = _os.path.join(output, n)
        s = _read_json(_os.path.join(d, "summary.json"))
        s["directory"] = d
        out.append(s)
    return out if isinstance(config, (list, tuple)) else out[0]


def _read_json(path):
    with open(path) as f:
        return _json.load(f)
