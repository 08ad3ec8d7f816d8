#!/usr/bin/python3
"""Side by side: the scipy reference model (bench/scipy_model.py) against the C++ program.

(a) times the Python model for one shot and for the 4-shot series at the C++ default
    tolerance (reports/p64.toml [solver], else rtol = 1e-8), median of --runs runs, with
    DOP853 (the reference's default) and with RK45 (Dormand-Prince 5(4), the C++ method);
(b) runs build/recoil simulate (and build/bench/recoil_bench for timing, if built: the median
    of --bench-reps repetitions of BM_OneShot and BM_FourShotSeries);
(c) prints case, Python median ms, C++ median ms, ratio, RHS evaluations;
(d) runs both at rtol 1e-10 and compares the trajectories on the common output grid:
    max |difference| / range per channel. Exit 1 if any channel differs by more than
    --fail-rel (1e-4) of its range, or if the C++ program fails. Exit 0 without C++.
    --agreement-only runs (d) alone as a check (the ctest scipy_reference_agrees_with_recoil):
    exit 1 past --fail-rel of a channel's range, past --fail-event s on an event time, or when
    an event type's count differs.
(e) whole process (--whole-process, or --only-whole-process to skip (a)-(d)): `recoil simulate`
    of --process-shots (16) shots writing its CSV, against `scipy_model.py` doing the same as a
    process (interpreter start and imports included), at the same tolerance and method pair,
    runs interleaved so that both see the same load; medians of --runs.
Run from the repository root:  /usr/bin/python3 bench/compare_scipy.py [--runs 5]
The build tree is --build DIR, else $RECOIL_BUILD, else build/.
Tolerance semantics differ slightly: the C++ atol is a fraction of each coordinate's scale
(src/sim/simulator.h kScale: 0.1 rad, 0.01 m, 0.01 m, 0.03 m, 10 rad/s, 1 m/s, 1 m/s, 10 m/s),
solve_ivp's atol here is the same number in SI units for every component.
"""

import os
import sys

try:
    import numpy as np
    import scipy  # noqa: F401
except ImportError:  # a pyenv python without scipy may come first on PATH
    if os.path.exists("/usr/bin/python3") and os.path.realpath(sys.executable) != os.path.realpath("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    raise

import argparse
import json
import math
import statistics
import subprocess
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import scipy_model as sm  # noqa: E402

ROOT = os.path.dirname(HERE)
EVENT_TYPES = ["shot", "unlock", "bullet_exit", "backstop_contact", "backstop_release", "battery"]


def solver_tolerances():
    """rtol, atol, note: from reports/p64.toml [solver] if present."""
    rtol, atol, note = 1e-8, None, "no reports/p64.toml [solver]: rtol = 1e-8"
    path = os.path.join(ROOT, "reports", "p64.toml")
    if os.path.exists(path):
        import tomllib
        with open(path, "rb") as fh:
            cfg = tomllib.load(fh)
        check_config_against_defaults(cfg)
        sol = cfg.get("solver", {})
        if "rtol" in sol:
            rtol = float(sol["rtol"])
            note = "rtol from reports/p64.toml"
        if "atol" in sol:
            atol = float(sol["atol"])
            note += ", atol from reports/p64.toml"
    if atol is None:
        atol = rtol * 1e-2
        note += f", atol = rtol/100 = {atol:g}"
    return rtol, atol, note


def check_config_against_defaults(cfg):
    """Warn when reports/p64.toml states a value other than docs/parameters.md (the Python side
    always uses docs/parameters.md, the C++ side its embedded default, which should equal p64.toml)."""
    ref = sm.default_params()
    for sec, vals in cfg.items():
        if sec not in ref or not isinstance(vals, dict) or sec in ("solver", "series"):
            continue
        for key, v in vals.items():
            if key not in ref[sec] or isinstance(ref[sec][key], str):
                continue
            p = sm.default_params()
            try:
                sm.set_param(p, f"{sec}.{key}={v}")
            except ValueError:
                continue
            if not math.isclose(p[sec][key], ref[sec][key], rel_tol=1e-12):
                print(f"warning: reports/p64.toml {sec}.{key} = {v} differs from docs/parameters.md "
                      f"({ref[sec][key]})", file=sys.stderr)


def time_python(shots, rtol, atol, runs, method="DOP853"):
    params = sm.default_params()
    walls, nfev = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        r = sm.simulate(params, shots=shots, rtol=rtol, atol=atol, dt_out=1e-5, method=method)
        walls.append(time.perf_counter() - t0)
        nfev = r["nfev"]
    return statistics.median(walls) * 1e3, nfev


def run_cpp(exe, shots, rtol, atol, workdir, tag):
    csv = os.path.join(workdir, f"cpp_{tag}.csv")
    summ = os.path.join(workdir, f"cpp_{tag}.json")
    cmd = [exe, "simulate", "--shots", str(shots), "--set", f"solver.rtol={rtol:.17g}",
           "--set", f"solver.atol={atol:.17g}", "--dt-out", "1e-5", "-o", csv, "--summary", summ]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed with exit {p.returncode}: {p.stderr.strip()}")
    with open(summ) as fh:
        return csv, json.load(fh)


def bench_cpp(bench_exe, runs):
    """Median real_time (ms) of BM_OneShot and BM_FourShotSeries, or {} on failure."""
    cmd = [bench_exe, "--benchmark_format=json", "--benchmark_filter=^(BM_OneShot|BM_FourShotSeries)$",
           f"--benchmark_repetitions={runs}", "--benchmark_report_aggregates_only=true"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        print(f"warning: {bench_exe} failed ({p.returncode}): {p.stderr.strip()[:300]}", file=sys.stderr)
        return {}
    data = json.loads(p.stdout)
    scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
    samples, medians = {}, {}
    for b in data.get("benchmarks", []):
        base = b.get("run_name", b["name"]).split("/")[0]
        if base not in ("BM_OneShot", "BM_FourShotSeries"):
            continue
        ms = b["real_time"] * scale.get(b.get("time_unit", "ns"), 1e-6)
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") == "median":
                medians[base] = ms
        else:
            samples.setdefault(base, []).append(ms)
    for k, v in samples.items():
        medians.setdefault(k, statistics.median(v))
    return medians


def whole_process(exe, shots, rtol, atol, runs, workdir):
    """Median wall ms of `recoil simulate` and of `scipy_model.py` (DOP853 and RK45) as processes,
    each writing its CSV of `shots` shots on the 1e-5 s grid; runs interleaved."""
    tol = ["--rtol", f"{rtol:.17g}", "--atol", f"{atol:.17g}"]
    cmds = {
        "recoil simulate": [exe, "simulate", "--shots", str(shots), "--set", f"solver.rtol={rtol:.17g}",
                            "--set", f"solver.atol={atol:.17g}", "--dt-out", "1e-5",
                            "-o", os.path.join(workdir, "proc_cpp.csv")],
        "scipy_model.py DOP853": ["/usr/bin/python3", os.path.join(HERE, "scipy_model.py"), "--shots", str(shots),
                                  *tol, "--dt-out", "1e-5", "--method", "DOP853",
                                  "-o", os.path.join(workdir, "proc_py853.csv")],
        "scipy_model.py RK45": ["/usr/bin/python3", os.path.join(HERE, "scipy_model.py"), "--shots", str(shots),
                                *tol, "--dt-out", "1e-5", "--method", "RK45",
                                "-o", os.path.join(workdir, "proc_py45.csv")],
        # The same series as NumPy arrays (no text to format): what a script or notebook would load.
        "recoil simulate .npy": [exe, "simulate", "--shots", str(shots), "--set", f"solver.rtol={rtol:.17g}",
                                 "--set", f"solver.atol={atol:.17g}", "--dt-out", "1e-5",
                                 "-o", os.path.join(workdir, "proc_cpp.npy")],
        "scipy_model.py DOP853 .npy": ["/usr/bin/python3", os.path.join(HERE, "scipy_model.py"), "--shots",
                                       str(shots), *tol, "--dt-out", "1e-5", "--method", "DOP853",
                                       "-o", os.path.join(workdir, "proc_py853.npy")],
    }
    walls = {k: [] for k in cmds}
    for _ in range(runs):
        for name, cmd in cmds.items():
            t0 = time.perf_counter()
            p = subprocess.run(cmd, capture_output=True, text=True)
            walls[name].append(time.perf_counter() - t0)
            if p.returncode != 0:
                raise RuntimeError(f"{' '.join(cmd)} failed with exit {p.returncode}: {p.stderr.strip()[:300]}")
    med = {k: 1e3 * statistics.median(v) for k, v in walls.items()}
    _, summ = run_cpp(exe, shots, rtol, atol, workdir, "proc_summary")
    sim_ms = 1e3 * summ["solver"]["wall_time_s"]
    load = os.getloadavg()[0]
    print(f"\nwhole process, {shots} shots on the 1e-5 s grid, CSV or .npy written, rtol = {rtol:g}, atol = {atol:g}; "
          f"median of {runs} interleaved runs, load average {load:.1f} on {os.cpu_count()} cores")
    print(f"  {'process':28s} {'wall ms':>9s} {'ratio':>8s}  (ratio: to recoil writing the same format)")
    for name, ms in med.items():
        cpp = med["recoil simulate .npy" if name.endswith(".npy") else "recoil simulate"]
        ratio = "" if name.startswith("recoil") else f"{ms / cpp:8.1f}"
        print(f"  {name:28s} {ms:9.1f} {ratio:>8s}")
    print(f"  (of the recoil process, the simulation itself: {sim_ms:.2f} ms, summary.json wall_time_s)")
    return med


def read_cpp_csv(path, t_grid, dt):
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    if header != sm.COLUMNS:
        raise RuntimeError(f"{path}: header {header} is not {sm.COLUMNS}")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    # Keep the rows on the output grid (event rows in between are dropped); for a grid
    # time that appears twice (an event on a grid point) the last row wins.
    idx = np.rint(data[:, 0] / dt).astype(np.int64)
    on_grid = (np.abs(data[:, 0] - idx * dt) <= 1e-3 * dt) & (idx >= 0) & (idx < len(t_grid))
    out = np.full((len(t_grid), len(sm.COLUMNS)), np.nan)
    out[idx[on_grid]] = data[on_grid]
    return out


def compare(py, cpp_rows, mask_times, window):
    t = py["t"]
    ok_rows = ~np.isnan(cpp_rows[:, 0])
    keep = ok_rows.copy()
    for te in mask_times:  # discontinuities (lock-up): a grid point between the two event times
        keep &= np.abs(t - te) > window
    print(f"\ntrajectory comparison on {int(ok_rows.sum())} of {len(t)} grid points "
          f"({int((ok_rows & ~keep).sum())} within {window:g} s of a lock-up left out)")
    if ok_rows.sum() < len(t):
        print(f"  note: {len(t) - int(ok_rows.sum())} grid points missing from the C++ CSV")
    print(f"  {'channel':8s} {'range':>12s} {'max|diff|':>12s} {'rel':>10s}  at t (s)")
    worst = 0.0
    for j, name in enumerate(sm.COLUMNS[1:], start=1):
        a, b = py[name][keep], cpp_rows[keep, j]
        rng = float(np.ptp(py[name])) or 1.0
        d = np.abs(a - b)
        i = int(np.argmax(d)) if len(d) else 0
        rel = float(d[i] / rng) if len(d) else float("nan")
        worst = max(worst, rel)
        print(f"  {name:8s} {rng:12.5g} {d[i] if len(d) else float('nan'):12.4g} {rel:10.2e}  {t[keep][i] if len(d) else float('nan'):.6f}")
    return worst


def compare_events(py_events, summary):
    """Prints each event type's count and max |t_C++ - t_Python|; returns (worst |dt| in s,
    the event types whose counts differ)."""
    cpp = summary.get("events", [])
    print("\nevents (C++ minus Python, s):")
    worst, count_differs = 0.0, []
    for typ in EVENT_TYPES:
        a = [te for n, te in py_events if n == typ]
        b = [e["t"] for e in cpp if e.get("type") == typ]
        if len(a) != len(b):
            print(f"  {typ:18s} count differs: Python {len(a)}, C++ {len(b)}")
            count_differs.append(typ)
            continue
        d = max((abs(x - y) for x, y in zip(a, b)), default=0.0)
        worst = max(worst, d)
        print(f"  {typ:18s} {len(a)} events, max |dt| = {d:.3e}")
    return worst, count_differs


TIGHT_RTOL, TIGHT_ATOL = 1e-10, 1e-12


def side_by_side(exe, shots, workdir):
    """(d): both implementations at rtol 1e-10 on the 1e-5 s grid, compared and printed. Returns
    (Python result, C++ summary, worst channel difference / range, worst event |dt|, the event
    types whose counts differ, grid points missing from the C++ CSV)."""
    py = sm.simulate(sm.default_params(), shots=shots, rtol=TIGHT_RTOL, atol=TIGHT_ATOL, dt_out=1e-5)
    cpp_csv, summary = run_cpp(exe, shots, TIGHT_RTOL, TIGHT_ATOL, workdir, "cmp")
    rows = read_cpp_csv(cpp_csv, py["columns"]["t"], 1e-5)
    locks = [te for n, te in py["events"] if n == "battery"]
    worst = compare(py["columns"], rows, locks, 1e-7)
    worst_event, count_differs = compare_events(py["events"], summary)
    return py, summary, worst, worst_event, count_differs, int(np.isnan(rows[:, 0]).sum())


def agreement(exe, shots, workdir, fail_rel, fail_event):
    """(d) alone, as a check (the ctest of tests/sim): exit 1 if a channel differs by more than
    fail_rel of its range, an event by more than fail_event s, an event type's count differs or
    a grid point is missing. Returns the exit code."""
    _, _, worst, worst_event, count_differs, missing = side_by_side(exe, shots, workdir)
    failed = [f"{missing} grid points missing from the C++ CSV"] if missing else []
    if not worst <= fail_rel:
        failed.append(f"a channel differs by {worst:.3e} of its range (limit {fail_rel:g})")
    if not worst_event <= fail_event:
        failed.append(f"an event differs by {worst_event:.3e} s (limit {fail_event:g} s)")
    if count_differs:
        failed.append("event counts differ: " + ", ".join(count_differs))
    for f in failed:
        print("FAIL: " + f)
    if not failed:
        print(f"OK: {shots} shots, every channel within {worst:.2e} of its range (limit {fail_rel:g}), "
              f"every event within {worst_event:.2e} s (limit {fail_event:g} s)")
    return 1 if failed else 0


def main():
    ap = argparse.ArgumentParser(description="scipy reference vs. C++ recoil")
    ap.add_argument("--runs", type=int, default=5, help="timing runs (median)")
    ap.add_argument("--build", default=os.environ.get("RECOIL_BUILD", os.path.join(ROOT, "build")),
                    help="build tree with recoil and bench/recoil_bench (default $RECOIL_BUILD, else build/)")
    ap.add_argument("--bench-reps", type=int, default=10, help="recoil_bench repetitions (median)")
    ap.add_argument("--shots", type=int, default=4, help="shots of the series and the comparison")
    ap.add_argument("--fail-rel", type=float, default=1e-4)
    ap.add_argument("--keep", default=None, help="directory for the CSV/JSON files (default: temporary)")
    ap.add_argument("--whole-process", action="store_true",
                    help="also time recoil simulate and scipy_model.py as whole processes")
    ap.add_argument("--only-whole-process", action="store_true", help="only the whole-process timing")
    ap.add_argument("--process-shots", type=int, default=16, help="shots of the whole-process runs")
    ap.add_argument("--agreement-only", action="store_true",
                    help="only (d), as a check: trajectories within --fail-rel, events within --fail-event")
    ap.add_argument("--fail-event", type=float, default=1e-9, help="event time limit (s) of --agreement-only")
    args = ap.parse_args()

    if args.agreement_only:
        exe = os.path.join(args.build, "recoil")
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            raise RuntimeError(f"{exe} does not exist: build it first (make program)")
        with tempfile.TemporaryDirectory(prefix="recoil_cmp_") as tmp:
            if args.keep:
                os.makedirs(args.keep, exist_ok=True)
            return agreement(exe, args.shots, args.keep or tmp, args.fail_rel, args.fail_event)
    rtol, atol, note = solver_tolerances()
    if args.only_whole_process:
        exe = os.path.join(args.build, "recoil")
        if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
            raise RuntimeError(f"{exe} does not exist: build it first (make program)")
        workdir = args.keep or tempfile.mkdtemp(prefix="recoil_cmp_")
        os.makedirs(workdir, exist_ok=True)
        whole_process(exe, args.process_shots, rtol, atol, args.runs, workdir)
        return 0
    print(f"timing tolerance: rtol = {rtol:g}, atol = {atol:g} ({note}); median of {args.runs} runs")
    cases = [("one shot (0.25 s)", 1, "BM_OneShot"),
             (f"{args.shots}-shot series", args.shots, "BM_FourShotSeries")]
    py_t = {c[0]: time_python(c[1], rtol, atol, args.runs) for c in cases}
    py_rk45 = {c[0]: time_python(c[1], rtol, atol, args.runs, method="RK45") for c in cases}

    exe = os.path.join(args.build, "recoil")
    bench_exe = os.path.join(args.build, "bench", "recoil_bench")
    have_cpp = os.path.isfile(exe) and os.access(exe, os.X_OK)
    workdir = args.keep or tempfile.mkdtemp(prefix="recoil_cmp_")
    os.makedirs(workdir, exist_ok=True)

    cpp_t = {}
    if have_cpp:
        bm = bench_cpp(bench_exe, args.bench_reps) if os.path.isfile(bench_exe) else {}
        for label, shots, bm_name in cases:
            walls, nfev = [], None
            for _ in range(1 if bm_name in bm else args.runs):
                _, s = run_cpp(exe, shots, rtol, atol, workdir, f"time{shots}")
                walls.append(1e3 * s["solver"]["wall_time_s"])
                nfev = s["solver"].get("rhs_evaluations")
            src = "recoil_bench" if bm_name in bm else "summary wall_time_s"
            cpp_t[label] = (bm.get(bm_name, statistics.median(walls)), nfev, src)

    print(f"\n{'case':22s} {'Python':7s} {'Python ms':>10s} {'C++ ms':>10s} {'ratio':>8s} {'RHS Python':>11s} {'RHS C++':>9s}  C++ timing")
    for label, _, _ in cases:
        for meth, table in (("DOP853", py_t), ("RK45", py_rk45)):
            pm, pn = table[label]
            if label in cpp_t:
                cm, cn, src = cpp_t[label]
                print(f"{label:22s} {meth:7s} {pm:10.1f} {cm:10.3f} {pm / cm:8.1f} {pn:11d} {str(cn):>9s}  {src}")
            else:
                print(f"{label:22s} {meth:7s} {pm:10.1f} {'-':>10s} {'-':>8s} {pn:11d} {'-':>9s}")

    if not have_cpp:
        print(f"\n{exe} does not exist yet: C++ side skipped (build it with `make build`).")
        return 0

    # (d) trajectories at tight tolerance.
    py, summary, worst, _, _, _ = side_by_side(exe, args.shots, workdir)
    print(f"\nRHS evaluations at rtol {TIGHT_RTOL:g}: Python {py['nfev']}, C++ "
          f"{summary.get('solver', {}).get('rhs_evaluations')}")
    if args.whole_process:
        whole_process(exe, args.process_shots, rtol, atol, args.runs, workdir)
    print(f"files in {workdir}")
    if not worst <= args.fail_rel:
        print(f"FAIL: a channel differs by {worst:.3e} of its range (limit {args.fail_rel:g})")
        return 1
    print(f"OK: every channel agrees to {worst:.2e} of its range (limit {args.fail_rel:g})")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(1)
