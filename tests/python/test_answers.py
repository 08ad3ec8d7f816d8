"""The module's answers against independent expectations, not against the CLI: the SciPy
implementation of the model (bench/scipy_model.py, written from docs/model.md alone) for
simulate and report, and the truth a record was made from for calibrate and diagnose (the record
made by `recoil synth`, whose truth the test sets)."""
import json
import os
import sys

import pytest

import recoil
from conftest import cli


@pytest.fixture(scope="module")
def scipy_model(source):
    sys.path.insert(0, os.path.join(source, "bench"))
    import scipy_model as m
    return m


@pytest.fixture(scope="module")
def reference(scipy_model):
    """Two shots of the default pistol by the SciPy model, at a tight tolerance."""
    params = scipy_model.default_params()
    res = scipy_model.simulate(params, shots=2, rtol=1e-10, atol=1e-12, dt_out=1e-5)
    return scipy_model.metrics(res, params, 2)


TIGHT = {"solver.rtol": 1e-10, "solver.atol": 1e-10}
SHOT_FIGURES = ("phi_max", "x_r_max", "s_peak", "t_battery")


def test_simulate_gives_the_figures_of_the_independent_scipy_model(reference):
    r = recoil.simulate(shots=2, set=TIGHT)
    for k in range(2):
        for key in SHOT_FIGURES:
            got, want = r["shots"][k][key], reference[k][key]
            assert abs(got - want) <= 1e-8 * abs(want), (k, key, got, want)


def test_report_summarises_the_figures_of_the_independent_scipy_model(tmp_path, reference):
    sets = dict(TIGHT, **{"series.shots": 2, "report.frames": 2, "report.width": 160, "report.height": 90})
    r = recoil.report(set=sets, output=tmp_path / "out")
    for k in range(2):
        for key in SHOT_FIGURES:
            got, want = r["shots"][k][key], reference[k][key]
            assert abs(got - want) <= 1e-8 * abs(want), (k, key, got, want)


def test_calibrate_recovers_the_truth_and_its_intervals_cover_it_as_often_as_they_claim(tmp_path, source):
    # Eight records of one truth with independent noise: each fit within 2 % of the truth, and the
    # 95 % intervals holding the truth in at least 13 of the 16 (the chance of 12 or fewer with
    # intervals that are right is 0.7 %; seeds 1-12 measured 22 of 24).
    truth = {"hand.k_hx": 1300.0, "hand.b_hphi": 0.6}
    covered, intervals = 0, 0
    for noise_seed in range(1, 9):
        f = tmp_path / f"rig{noise_seed}.csv"
        cli("synth", *[a for k, v in truth.items() for a in ("--truth-set", f"{k}={v}")], "--rate", "5000",
            "--duration", "0.3", "--seed", "4", "--noise-seed", str(noise_seed), "-o", f)
        r = recoil.calibrate(os.path.join(source, "reports", "p64.toml"), [f], fit=["k_hx", "b_hphi"], jobs=2)
        for key, value in truth.items():
            lo, hi = r["ci95"][key]
            assert abs(r["params"][key] - value) <= 0.02 * value, (noise_seed, key, r["params"][key])
            assert hi - lo <= 0.1 * value, (noise_seed, key, lo, hi)  # an interval that says something
            covered += lo <= value <= hi
            intervals += 1
    assert covered >= 13, f"the truth inside {covered} of {intervals} 95 % intervals"


def test_diagnose_names_the_effect_a_record_was_made_with(tmp_path, source):
    files = []
    for i, k in enumerate(["1000", "1250"]):
        f = tmp_path / f"rig{i}.csv"
        cli("synth", "--set", f"spring.k={k}", "--effect", "feed_resistance:F_fd=20", "--rate", "5000",
            "--duration", "0.3", "--seed", "6", "--noise-seed", str(20 + i), "--perturb", "0.05", "-o", f)
        files.append(f)
    r = recoil.diagnose(os.path.join(source, "reports", "p64.toml"), files[0], holdout=files[1],
                        candidates=["feed_resistance", "rail_friction", "spring_preload"], jobs=2)
    v = r["verdict"]
    assert v["status"] == "attributed", json.dumps(v)
    assert v["effect"] == "feed_resistance", json.dumps(v)
    assert v["heldout_shrink"] > 0.7, json.dumps(v)
