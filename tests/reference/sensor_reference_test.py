#!/usr/bin/python3
"""recoil's sensor readings against the independent SciPy reference (bench/scipy_sensors.py).

  samples    `recoil synth --noise 0` (the truth's instruments, analysis/truth_sensors.h; the fit's
             sensor chain is held against them at every sample by tests/analysis/truth_sensors_test.cc,
             and against this reference by the calibrate check below) against the
             reference at every sample of receiver and slide accelerometers, with declared
             low-passes and delays, on a grid with a sample exactly at bullet exit and on one read
             3.3 us late: every sample within 0.1 sigma (sigma = 10 m/s^2, the channel table's
             accelerometer noise), also the samples next to exit, backstop contact and release,
             front zone and lock-up (listed).
  calibrate  `recoil calibrate --starts 1` (started at the truth: the reference is the default
             configuration) on reference records of s, phi and both accelerometers, one with a
             declared Butterworth low-pass: noiseless, every channel x phase cell is within 0.1
             sigma of the record; with noise (seeded), every phase is at the noise level: nrmse <=
             1.05 where the phase holds >= 1800 values, else <= 1 + 3 / sqrt(2 n) (3 sd of a
             chi-square of n values; 1.05 at n = 1800).
Exit 0 when every check holds, 1 otherwise (each failure on its own line).
"""

import argparse
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REFERENCE = os.path.join(HERE, "..", "..", "bench", "scipy_sensors.py")
CONFIG = os.path.join(HERE, "..", "..", "reports", "p64.toml")
SIGMA_ACC = 10.0  # m/s^2
ACC = ["rcv=receiver,0.01,-0.05", "sld=slide,-0.05,0.015"]
ACC_CHANNELS = ["acc.rcv.u", "acc.rcv.v", "acc.sld.u", "acc.sld.v"]
EVENTS = ["bullet_exit", "backstop_contact", "backstop_release", "front_zone_entry", "battery"]


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {p.returncode}:\n{p.stderr}")
    return p


def load(path):
    rows = [line.strip() for line in open(path) if line.strip() and not line.startswith("#")]
    header = rows[0].split(",")
    data = [[float(x) for x in r.split(",")] for r in rows[1:]]
    return header, data


def reference(out, rate, duration, channels, lowpass, delay, offset=0.0, extra=()):
    cmd = [sys.executable, REFERENCE, "--rate", str(rate), "--duration", str(duration),
           "--channels", ",".join(channels), "--time-offset", repr(offset), "--events", "-o", out]
    for a in ACC:
        cmd += ["--acc", a]
    for c, (fc, n) in lowpass.items():
        cmd += ["--lowpass", f"{c}={fc},{n}"]
    for c, d in delay.items():
        cmd += ["--delay", f"{c}={d!r}"]
    p = run(cmd + list(extra))
    events = []
    for line in p.stderr.splitlines():
        if line.startswith("event "):
            _, name, t = line.split()
            events.append((name, float(t)))
    return events


def samples(args):
    cases = [
        {"name": "40 kHz, a sample on bullet exit", "rate": 40000, "offset": 0.0,
         "lowpass": {"acc.rcv.u": (5000, 2)}, "delay": {"acc.sld.v": 2e-5}},
        {"name": "50 kHz, read 3.3 us late", "rate": 50000, "offset": 3.3e-6,
         "lowpass": {"acc.sld.u": (8000, 4), "acc.rcv.v": (3000, 1)}, "delay": {"acc.rcv.u": 1.7e-5}},
    ]
    failures = []
    tol = 0.1 * SIGMA_ACC
    for k, case in enumerate(cases):
        ref_path = os.path.join(args.work, f"reference{k}.csv")
        syn_path = os.path.join(args.work, f"synth{k}.csv")
        events = reference(ref_path, case["rate"], 0.03, ACC_CHANNELS, case["lowpass"], case["delay"],
                           case["offset"])
        cmd = [args.recoil, "synth", "--noise", "0", "--rate", str(case["rate"]), "--duration", "0.03",
               "--time-offset", repr(case["offset"]), "--channels", ",".join(ACC_CHANNELS), "-o", syn_path]
        for a in ACC:
            cmd += ["--acc", a]
        for c, (fc, n) in case["lowpass"].items():
            cmd += ["--sensor", f"{c}:lowpass={fc},order={n}"]
        for c, d in case["delay"].items():
            cmd += ["--sensor", f"{c}:delay={d!r}"]
        run(cmd)
        h_ref, ref = load(ref_path)
        h_syn, syn = load(syn_path)
        if h_ref != h_syn or len(ref) != len(syn):
            failures.append(f"{case['name']}: the files differ in shape ({h_ref} x {len(ref)}, {h_syn} x {len(syn)})")
            continue
        print(f"{case['name']}:")
        for c, name in enumerate(h_ref[1:], 1):
            errs = [abs(a[c] - b[c]) for a, b in zip(ref, syn)]
            worst = max(range(len(errs)), key=errs.__getitem__)
            print(f"  {name}: max |recoil - reference| {errs[worst]:.3g} m/s^2 = {errs[worst] / SIGMA_ACC:.2g} sigma"
                  f" at t = {ref[worst][0]:.6g} s")
            for i, e in enumerate(errs):
                if not e <= tol:
                    failures.append(f"{case['name']}: {name} at t = {ref[i][0]:.9g} s: recoil {syn[i][c]:.9g}, "
                                    f"reference {ref[i][c]:.9g} (|diff| {e:.3g} > {tol:.3g} m/s^2)")
        # The samples next to each event: the one before it and the one at or after it.
        dt = 1.0 / case["rate"]
        for ev in EVENTS:
            times = [t for name, t in events if name == ev]
            if not times or times[0] > 0.03:
                failures.append(f"{case['name']}: the reference has no {ev} in the record")
                continue
            i = min(int(math.floor((times[0] - case["offset"]) / dt)), len(ref) - 2)  # read at t + offset
            worst = max(abs(ref[j][c] - syn[j][c]) for j in (i, i + 1) for c in range(1, len(h_ref)))
            print(f"  {ev} at {times[0]:.9g} s: samples {ref[i][0]:.6g}, {ref[i + 1][0]:.6g} s within "
                  f"{worst / SIGMA_ACC:.2g} sigma")
    return failures


def calibrate_case(args, name, extra):
    path = os.path.join(args.work, f"{name}.csv")
    channels = ["s", "phi"] + ACC_CHANNELS
    reference(path, 50000, 0.03, channels, {"acc.rcv.u": (5000, 2)}, {},
              extra=["--declare", "--sigma", f"acc={SIGMA_ACC!r}", "--sigma", "s=2e-5", "--sigma", "phi=2e-4", *extra])
    out = os.path.join(args.work, f"{name}.out")
    cmd = [args.recoil, "calibrate", CONFIG, "--data", path, "--starts", "1", "--fix-time-offset", "-q", "-j", "2",
           "-o", out]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 3):  # 3: written, but not converged (the checks below say how far off)
        raise SystemExit(f"{' '.join(cmd)} exited {p.returncode}:\n{p.stderr}")
    with open(os.path.join(out, "calibration.json")) as f:
        return json.load(f)


def calibrate(args):
    failures = []
    exact = calibrate_case(args, "noiseless", [])
    if exact["status"] != "converged":
        failures.append(f"noiseless record: calibration status {exact['status']} ({exact['reason']})")
    for c in exact["chi2_cells"]:
        print(f"  noiseless {c['channel']} {c['phase']}: nrmse {c['nrmse']:.3g} (n {c['n']})")
        if not c["nrmse"] <= 0.1:
            failures.append(f"noiseless record: {c['channel']} in {c['phase']}: nrmse {c['nrmse']:.3g} > 0.1")
    noisy = calibrate_case(args, "noisy", ["--noise-seed", "1"])
    phases = {}
    for c in noisy["chi2_cells"]:
        chi2, n = phases.get(c["phase"], (0.0, 0))
        phases[c["phase"]] = (chi2 + c["chi2"], n + c["n"])
    for phase, (chi2, n) in phases.items():
        nrmse, bound = math.sqrt(chi2 / n), max(1.05, 1.0 + 3.0 / math.sqrt(2.0 * n))
        print(f"  noisy {phase}: nrmse {nrmse:.3f} over {n} values (bound {bound:.3f})")
        if not nrmse <= bound:
            failures.append(f"noisy record: phase {phase}: nrmse {nrmse:.3f} > {bound:.3f} over {n} values")
    if noisy["status"] != "converged":
        failures.append(f"noisy record: calibration status {noisy['status']}")
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["samples", "calibrate"])
    ap.add_argument("--recoil", required=True)
    ap.add_argument("--work", required=True, help="directory for the records (created)")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    failures = samples(args) if args.what == "samples" else calibrate(args)
    for f in failures[:50]:
        print("FAIL " + f)
    if len(failures) > 50:
        print(f"FAIL ... and {len(failures) - 50} more")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
