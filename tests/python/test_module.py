"""The Python module against the CLI on the same inputs: same numbers, same errors."""
import csv
import io
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import recoil
from conftest import RECOIL, cli

COLUMNS = "t,phi,x_r,y_r,s,x_s,y_s,dphi,dx_r,dy_r,ds,F_h,F_v,M_h,P_s,Q,mode".split(",")
# Everything in summary.json that is not a record of how or when it was run.
VOLATILE = {"run", "solver"}


def cli_simulate(tmp_path, *args):
    summary = tmp_path / "summary.json"
    p = cli("simulate", *args, "--summary", summary)
    rows = list(csv.reader(io.StringIO(p.stdout)))
    return rows, json.loads(summary.read_text())


def stable(summary):
    return {k: v for k, v in summary.items() if k not in VOLATILE and k != "timeseries"}


def test_simulate_of_the_default_gives_the_summary_of_the_cli(tmp_path):
    rows, expected = cli_simulate(tmp_path)
    r = recoil.simulate()
    assert r["metrics"]["phi_max"] == expected["metrics"]["phi_max"]
    assert stable(r) == stable(expected)
    assert r["solver"]["steps"] == expected["solver"]["steps"]


def test_simulate_gives_the_time_series_of_the_cli_as_arrays(tmp_path):
    rows, _ = cli_simulate(tmp_path, "--shots", "2", "--dt-out", "1e-4")
    assert rows[0] == COLUMNS
    data = np.array(rows[1:], dtype=float)
    series = recoil.simulate(shots=2, dt_out=1e-4)["timeseries"]
    assert list(series) == COLUMNS
    for i, name in enumerate(COLUMNS):
        assert isinstance(series[name], np.ndarray) and series[name].shape == (len(data),)
        # The CSV has 10 significant digits; the arrays have all of them.
        scale = max(np.max(np.abs(data[:, i])), 1e-300)
        assert np.max(np.abs(series[name] - data[:, i])) <= 1e-9 * scale, name
    assert series["mode"].dtype.kind == "i" and set(np.unique(series["mode"])) == {0, 1}


def test_simulate_to_an_npy_file_gives_the_time_series_at_full_precision(tmp_path):
    out = tmp_path / "series.npy"
    cli("simulate", "--shots", "2", "--dt-out", "1e-4", "-o", out)
    a = np.load(out)
    series = recoil.simulate(shots=2, dt_out=1e-4)["timeseries"]
    assert list(a.dtype.names) == COLUMNS and a.shape == (len(series["t"]),)
    for name in COLUMNS:
        # Every bit of every value, not the CSV's 10 digits.
        assert np.array_equal(a[name], series[name]), name
    assert a["mode"].dtype == np.int8


def test_simulate_with_a_file_and_overrides_gives_what_the_cli_gives(tmp_path, source):
    paper = os.path.join(source, "reports", "paper.toml")
    _, expected = cli_simulate(tmp_path, paper, "--set", "spring.k=1500", "--set", "slide.s_max=31 mm",
                               "--shots", "3")
    r = recoil.simulate(paper, set={"spring.k": 1500, "slide.s_max": "31 mm"}, shots=3)
    assert stable(r) == stable(expected)
    assert len(r["shots"]) == 3 and r["metrics"] != recoil.simulate(paper, shots=3)["metrics"]


def cli_error(*args):
    p = cli(*args, check=False)
    lines = p.stderr.strip().splitlines()
    prefix = lines[0].split(": ")[0] + ": " + lines[0].split(": ")[1] + ": "
    return p.returncode, "\n".join(line[len(prefix):] for line in lines), p.stdout


@pytest.mark.parametrize("sets", [{"pistol.m_s": -0.2}, {"pistol.m_x": 1}, {"slide.s_max": "30 kg"},
                                  {"slide.e_1": 0.04}])
def test_a_bad_configuration_raises_input_error_with_the_cli_message(sets):
    args = [a for k, v in sets.items() for a in ("--set", f"{k}={recoil._value_text(k, v)}")]
    code, message, stdout = cli_error("simulate", *args)
    assert code == 2 and stdout == ""
    with pytest.raises(recoil.InputError) as e:
        recoil.simulate(set=sets)
    assert str(e.value) == message
    assert e.value.exit_code == 2 and isinstance(e.value, recoil.Error) and isinstance(e.value, ValueError)


def test_a_missing_file_and_a_bad_file_raise_the_cli_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[pistol]\nm_s = -0.2\n[sprng]\nk = 1\n")
    for path in [tmp_path / "missing.toml", bad]:
        code, message, _ = cli_error("simulate", path)
        assert code == 2
        with pytest.raises(recoil.InputError) as e:
            recoil.simulate(path)
        assert str(e.value) == message
        with pytest.raises(recoil.InputError):
            recoil.load_config(path)
    assert "bad.toml:2: pistol.m_s: must be > 0, got -0.2" in message


def test_a_simulation_failure_raises_simulation_error_like_the_cli():
    # A spring too weak to return the slide before the next shot: out of battery (exit 3).
    sets = {"spring.k": 0, "spring.F_0": 0, "series.interval": 0.01}
    args = [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    code, message, _ = cli_error("simulate", *args, "--shots", "2")
    assert code == 3
    with pytest.raises(recoil.SimulationError) as e:
        recoil.simulate(set=sets, shots=2)
    assert str(e.value) == message and e.value.exit_code == 3


def test_bad_arguments_raise_input_error():
    with pytest.raises(recoil.InputError):
        recoil.simulate(shots=0)
    with pytest.raises(recoil.InputError):
        recoil.simulate(dt_out=-1)
    with pytest.raises(recoil.InputError):
        recoil.calibrate(None, data=[])


def test_load_config_returns_si_values_and_where_each_came_from(source):
    paper = os.path.join(source, "reports", "paper.toml")
    c = recoil.load_config(paper, set={"slide.s_max": "31 mm"})
    assert c["spring"]["F_0"] == 0.0
    assert c["slide"]["s_max"] == pytest.approx(0.031, rel=1e-15)
    assert c["provenance"]["slide.s_max"]["origin"] == "set"
    assert c["provenance"]["spring.F_0"]["origin"] == "file"
    assert c["provenance"]["pistol.m_r"]["origin"] == "default"
    assert "limits" not in c or all(v > 0 for v in c["limits"].values())
    # The embedded default is reports/p64.toml.
    d, f = recoil.load_config(), recoil.load_config(os.path.join(source, "reports", "p64.toml"))
    assert {k: v for k, v in d.items() if k not in ("provenance", "source")} == \
           {k: v for k, v in f.items() if k not in ("provenance", "source")}


def test_schema_is_what_the_cli_prints():
    assert recoil.schema() == json.loads(cli("schema").stdout)


def test_calibrate_returns_the_calibration_json_of_the_cli(tmp_path, measured, source):
    cfg = os.path.join(source, "reports", "p64.toml")
    out = tmp_path / "cli"
    data = [a for f in measured for a in ("--data", f)]
    cli("calibrate", cfg, *data, "--fit", "k_hx,b_hx,k_hphi", "-j", "1", "-o", out)
    expected = json.loads((out / "calibration.json").read_text())
    r = recoil.calibrate(cfg, measured, fit=["k_hx", "b_hx", "k_hphi"], jobs=1)
    assert r["params"] == expected["params"]
    assert r["nrmse"] == expected["nrmse"]
    assert r["calibrated_toml"] == (out / "calibrated.toml").read_text()
    kept = tmp_path / "kept"
    recoil.calibrate(cfg, measured[:1], fit="k_hx", output=kept)
    assert (kept / "calibration.json").exists() and (kept / "fit.png").exists()


def test_calibrate_with_a_missing_data_file_raises_the_cli_error(tmp_path, source):
    cfg = os.path.join(source, "reports", "p64.toml")
    code, message, _ = cli_error("calibrate", cfg, "--data", tmp_path / "none.csv")
    assert code == 2
    with pytest.raises(recoil.InputError) as e:
        recoil.calibrate(cfg, tmp_path / "none.csv")
    assert str(e.value) == message


def test_diagnose_returns_the_diagnosis_json_of_the_cli(tmp_path, measured, source):
    cfg = os.path.join(source, "reports", "p64.toml")
    opts = ["--candidates", "spring_preload,rail_friction", "--refit", "2", "-j", "1"]
    cli("diagnose", cfg, "--data", measured[0], "--holdout", measured[1], *opts, "-o", tmp_path / "cli")
    expected = json.loads((tmp_path / "cli" / "diagnosis.json").read_text())
    r = recoil.diagnose(cfg, measured[0], holdout=measured[1], candidates=["spring_preload", "rail_friction"],
                        refit=2, jobs=1)
    for key in ("verdict", "localization", "candidates"):
        assert r[key] == expected[key], key
    assert r["verdict"]["status"] in {"no_gap", "attributed", "ambiguous", "partial", "not_explained"}


def test_report_writes_the_report_and_returns_its_summary(tmp_path, source):
    sets = {"report.frames": 2, "report.width": 160, "report.height": 90}
    args = [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    paper = os.path.join(source, "reports", "paper.toml")
    cli("report", paper, *args, "-o", tmp_path / "cli")
    expected = json.loads((tmp_path / "cli" / "paper" / "summary.json").read_text())
    r = recoil.report(paper, set=sets, output=tmp_path / "py")
    assert r["directory"] == os.path.join(str(tmp_path / "py"), "paper")
    assert {k: v for k, v in stable(r).items() if k != "directory"} == stable(expected)
    for f in ("index.html", "report.pdf", "summary.json"):
        assert (tmp_path / "py" / "paper" / f).exists()


def test_the_spring_sweep_example_runs_and_plots(tmp_path, source):
    script = os.path.join(source, "examples", "spring_sweep.py")
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, script, "--points", "3", "-o", str(tmp_path / "sweep.png")],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    png = tmp_path / "sweep.png"
    assert png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The printed table agrees with the CLI at the same spring rate.
    first = [line for line in p.stdout.splitlines() if line.strip() and line.split()[0][0].isdigit()][0].split()
    k = float(first[0])
    cli("simulate", "--set", f"spring.k={k}", "--shots", "1", "--summary", tmp_path / "s.json", "-o",
        tmp_path / "s.csv")
    s = json.loads((tmp_path / "s.json").read_text())
    assert float(first[1]) == pytest.approx(np.degrees(s["metrics"]["phi_max"]), abs=1e-3)


def test_ballistics_gives_the_figures_and_the_history_of_the_cli(tmp_path):
    cli("ballistics", "--set", "ballistics.omega=0.27 g", "-o", tmp_path / "b")
    expected = json.loads((tmp_path / "b" / "ballistics.json").read_text())
    r = recoil.ballistics(set={"ballistics.omega": "0.27 g"})
    assert r["figures"] == expected["figures"]
    with open(tmp_path / "b" / "ballistics.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t", "p", "p_b", "p_s", "v", "l", "psi"]
    assert len(r["timeseries"]["p"]) == len(rows) - 1
    assert np.array_equal(r["timeseries"]["v"], np.array([float(row[4]) for row in rows[1:]]))


def test_ballistics_of_a_load_that_cannot_fire_raises_input_error():
    with pytest.raises(recoil.InputError, match="cannot reach the shot-start pressure"):
        recoil.ballistics(set={"ballistics.p_0": "5000 MPa"})
    with pytest.raises(recoil.InputError, match="rtol"):
        recoil.ballistics(rtol=0.5)


def test_a_locked_breech_gives_the_barrels_columns(source):
    """reports/g17-class.toml: the barrel's columns beside the others, as the CSV has them, and
    consistent with the mechanism: locked to the slide while coupled, tilted by the cam only past
    the locked travel, the coupling force zero outside the coupled state."""
    r = recoil.simulate(os.path.join(source, "reports", "g17-class.toml"), shots=1)
    ts = r["timeseries"]
    for c in ("s_b", "theta_b", "ds_b", "x_b", "y_b", "lambda", "lock_state"):
        assert c in ts and len(ts[c]) == len(ts["t"]), c
    coupled = ts["lock_state"] == 1  # model::Mode: battery 0, coupled 1, unlocked 2, parked 3
    assert coupled.any() and (ts["lock_state"] == 3).any()
    np.testing.assert_array_equal(ts["s_b"][coupled], ts["s"][coupled])
    assert np.all(ts["lambda"][~coupled] == 0.0)
    assert np.all(ts["theta_b"][ts["s_b"] <= 0.003] == 0.0)  # d_free = 3 mm
    assert ts["theta_b"].max() == pytest.approx(0.018, abs=1e-12)  # th_max, parked on the stop
    assert -ts["lambda"].min() == pytest.approx(r["metrics"]["lock_load"], rel=2e-3)
