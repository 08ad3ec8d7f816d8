"""The module goes through the CLI's front door (issue 23): the same checks and limits on every
argument, the CLI's own code for what it writes, its errors as recoil's exceptions, and threads
that neither deadlock nor hold the GIL through the C++ work."""
import json
import os
import threading

import pytest

import recoil
from conftest import cli, isolated
from test_module import cli_error

# Enough for the module and a simulation; a run that grows without bound fails inside it.
MEMORY_MB = 1500


def simulate_isolated(kwargs_code):
    """recoil.simulate(**kwargs) in a fresh, memory-bounded interpreter: ('ok', samples) or
    (exception type, message, exit_code)."""
    code, out, err = isolated(f"""
        import json, recoil
        try:
            r = recoil.simulate(**{kwargs_code})
            print(json.dumps(["ok", len(r["timeseries"]["t"])]))
        except BaseException as e:
            print(json.dumps([type(e).__name__, str(e), getattr(e, "exit_code", None)]))
        """, timeout=120, memory_mb=MEMORY_MB)
    assert code == 0, f"exit {code}: {err[-2000:]}"
    return json.loads(out)


@pytest.mark.parametrize("dt_out", ["float('inf')", "float('nan')", "1e-300", "0.0", "-1e-5", "10**400", "-10**400"])
def test_a_dt_out_that_is_not_finite_and_positive_is_an_input_error(dt_out):
    r = simulate_isolated(f"dict(dt_out={dt_out})")
    assert r[0] == "InputError" and r[2] == 2, r
    assert r[1].startswith("dt_out") and "\n" not in r[1], r


def test_dt_out_is_held_to_max_samples_with_the_message_of_the_cli():
    # The CLI's message for --dt-out, with the argument named as the module names it.
    limit = 1000
    code, message, _ = cli_error("simulate", "--dt-out", "1e-7", "--set", f"limits.run.max_samples={limit}")
    assert code == 2
    r = simulate_isolated(f"dict(dt_out=1e-7, set={{'limits.run.max_samples': {limit}}})")
    assert r[0] == "InputError" and r[2] == 2, r
    assert r[1] == message.replace("--dt-out", "dt_out")
    # Within the limit the run is made, with the number of samples the limit counts.
    step = 0.25 / (limit - 1)
    r = recoil.simulate(dt_out=step, set={"limits.run.max_samples": limit, "series.interval": 0.25})
    assert len(r["timeseries"]["t"]) <= limit


def test_eight_threads_calling_simulate_first_do_not_deadlock():
    # A fresh interpreter that has not imported numpy: the first NumPy arrays are made by eight
    # threads at once.
    code, out, err = isolated("""
        import sys, threading
        assert "numpy" not in sys.modules
        import recoil
        barrier = threading.Barrier(8)
        results = []
        def work():
            barrier.wait()
            results.append(len(recoil.simulate(dt_out=1e-4)["timeseries"]["t"]))
        threads = [threading.Thread(target=work) for _ in range(8)]
        for t in threads: t.start()
        for t in threads: t.join()
        assert len(results) == 8 and len(set(results)) == 1, results
        print("ok")
        """, timeout=120)
    assert code is not None, "eight threads calling recoil.simulate deadlocked (no exit in 120 s)"
    assert code == 0 and out.strip() == "ok", err[-2000:]


def test_the_c_plus_plus_work_runs_without_the_gil():
    # With a switch interval of 1000 s, a thread waiting for the GIL gets it only when its holder
    # gives it up. The other thread is woken just before simulate() and needs the GIL to take its
    # time stamp, so the stamp falls inside the run only if the run released it. It must also be
    # given a CPU during the run: on a loaded machine (CI, two test jobs on two cores) it was not,
    # twice in this stop's runs (its stamp after `after`), so the trial is repeated, up to 5 times.
    # A run that keeps the GIL fails every trial. Setting the event can give the GIL away too (its
    # lock contended by the waking thread): the thread then finds `armed` empty and hands the GIL
    # back (sleep(0) releases it) until the main thread has taken `before`.
    import sys, time

    def trial():
        go = threading.Event()
        armed, stamp = [], []

        def other():
            go.wait()
            while not armed:
                time.sleep(0)
            stamp.append(time.perf_counter_ns())

        t = threading.Thread(target=other)
        t.start()
        go.set()
        before = time.perf_counter_ns()
        armed.append(True)
        recoil.simulate(shots=16, dt_out=1e-4)
        after = time.perf_counter_ns()
        t.join()
        return before, stamp[0], after

    old = sys.getswitchinterval()
    sys.setswitchinterval(1000)
    try:
        trials = []
        for _ in range(5):
            trials.append(trial())
            if trials[-1][0] < trials[-1][1] < trials[-1][2]:
                break
    finally:
        sys.setswitchinterval(old)
    assert any(b < s < a for b, s, a in trials), f"the other thread ran only after the simulation: {trials}"


def test_schema_does_not_take_what_other_threads_print():
    # recoil.schema() must not read the process's standard output: another thread printing
    # meanwhile is not part of the schema.
    expected = json.loads(cli("schema").stdout)
    stop = threading.Event()
    def noise():
        while not stop.is_set():
            os.write(1, b"noise\n")
    t = threading.Thread(target=noise)
    t.start()
    try:
        results = [recoil.schema() for _ in range(20)]
    finally:
        stop.set()
        t.join()
    assert all(r == expected for r in results)


HOSTILE = [
    # (call, the argument its message must name)
    (lambda: recoil.simulate(set=5), "set"),
    (lambda: recoil.simulate(set="spring.k=1200"), "set"),
    (lambda: recoil.simulate(set=[5]), "set"),
    (lambda: recoil.simulate(set={5: 1}), "set"),
    (lambda: recoil.simulate(set={"spring.k": 10**5000}), "spring.k"),
    (lambda: recoil.simulate(set={"spring.k": [[1.0]]}), "spring.k"),
    (lambda: recoil.simulate(set={"spring.k": object()}), "spring.k"),
    (lambda: recoil.simulate(set={"spring.k\0": 1}), "set"),
    (lambda: recoil.simulate(shots=10**5000), "shots"),
    (lambda: recoil.simulate(shots=2.5), "shots"),
    (lambda: recoil.simulate(dt_out="1e-5"), "dt_out"),
    (lambda: recoil.simulate(dt_out=None), "dt_out"),
    (lambda: recoil.simulate(config="\ud800.toml"), "config"),
    (lambda: recoil.simulate(config="p64\0.toml"), "config"),
    (lambda: recoil.simulate(config=b"/nonexistent/\xff.toml"), "config"),
    (lambda: recoil.load_config(set=3.5), "set"),
    (lambda: recoil.load_config(config=1), "config"),
    (lambda: recoil.report(config=5, output="unused"), "config"),
    (lambda: recoil.report(output=5), "output"),
    (lambda: recoil.calibrate(None, data=5), "data"),
    (lambda: recoil.calibrate(None, data=[5]), "data"),
    (lambda: recoil.calibrate(None, data="m.csv", jobs=object()), "-j"),
    (lambda: recoil.diagnose(None, data="m.csv", holdout=3), "holdout"),
]


@pytest.mark.parametrize("call,argument", HOSTILE, ids=range(len(HOSTILE)))
def test_a_bad_argument_is_an_input_error_naming_it(call, argument, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(recoil.Error) as e:
        call()
    assert isinstance(e.value, recoil.InputError) and e.value.exit_code == 2, repr(e.value)
    message = str(e.value)
    assert argument in message and len(message) < 500 and "\n" not in message, message
    assert os.listdir(tmp_path) == []


def test_a_message_with_bytes_that_are_not_utf8_is_still_raised():
    with pytest.raises(recoil.InputError) as e:
        recoil.simulate(config=b"/nonexistent/\xff.toml")
    assert "\\xff" in str(e.value)


def test_an_option_that_says_nothing_is_refused_as_by_the_cli(tmp_path, measured, source):
    # The CLI's check of every option value applies to the module's commands too.
    cfg = os.path.join(source, "reports", "p64.toml")
    code, message, _ = cli_error("calibrate", cfg, "--data", measured[0], "--fit", "", "-o", tmp_path / "cli")
    assert code == 2
    with pytest.raises(recoil.InputError) as e:
        recoil.calibrate(cfg, measured[0], fit="", output=tmp_path / "py")
    assert str(e.value) == message.splitlines()[0] == "--fit: must not be empty"
    assert not (tmp_path / "py").exists()


def test_a_configuration_whose_name_starts_with_a_dash_is_a_file(tmp_path, source, monkeypatch):
    # On the command line it would be an option; the module passes it as the file it is.
    monkeypatch.chdir(tmp_path)
    with open(os.path.join(source, "reports", "p64.toml")) as f:
        (tmp_path / "-p.toml").write_text(f.read())
    r = recoil.report("-p.toml", set={"report.frames": 2, "report.width": 160, "report.height": 90}, output="out")
    assert r["run"]["config"] == "-p.toml"
    assert os.path.exists(os.path.join(r["directory"], "summary.json"))


def test_report_into_the_file_system_root_is_refused():
    before = set(os.listdir("/"))
    try:
        with pytest.raises(recoil.InputError):
            recoil.report(set={"report.frames": 2, "report.width": 160, "report.height": 90}, output="/")
        assert set(os.listdir("/")) == before
    finally:
        # What this test made in / on a build without the policy: only new entries, only recoil's.
        import shutil
        for name in set(os.listdir("/")) - before:
            if name in ("p64", "index.html") or name.startswith(".recoil"):
                path = os.path.join("/", name)
                shutil.rmtree(path) if os.path.isdir(path) else os.remove(path)
