#!/usr/bin/env python3
"""The wall time of `recoil diagnose` on two 0.5 s files at 20 kHz, channel set by channel set.

Issue 11's figure: "a diagnosis stays <= 15 s on 2 cores for two 0.5 s files, whatever the
channels". Each case is a fitting file and a held-out file made by `recoil synth` (the held-out
one at another noise seed and another load), diagnosed with every kind of cause. Prints one
markdown row per case: median, min and max wall time of the whole command over --runs, the
analysis' own steps (diagnosis.json timing.steps, of the median run) and the verdict.

Usage (Python 3 standard library only):
  bench/diagnose_time.py [--recoil build/recoil] [--runs 3] [--only fr_all,gas_ps] [--limit 15]
Exits 1 when --limit is given and a case's median passes it.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

# A feed resistance on the default pistol (hand and contact perturbed by 10 %), and a gas
# after-effect on a stiff backstop under a firm grip (perturbed by 30 %, a 10 us trigger offset).
FEED = ["--effect", "feed_resistance:F_fd=30", "--seed", "3", "--perturb", "0.1"]
GAS = ["--truth-set", "slide.k_c1=3e7", "--truth-set", "slide.b_c1=2000", "--truth-set", "slide.b_c2=120",
       "--truth-set", "hand.b_hx=600", "--perturb", "0.3", "--seed", "11", "--time-offset", "10e-6",
       "--effect", "gas_aftereffect:P_r=800,tau_g=2e-4,n=2.5"]
CASES = [
    ("fr_all", FEED, "phi,x_r,y_r,s"),
    ("fr_phi_s", FEED, "phi,s"),
    ("fr_x_phi", FEED, "x_r,phi"),
    ("fr_s", FEED, "s"),
    ("fr_phi_s_Fh", FEED, "phi,s,F_h"),
    ("gas_all", GAS, "phi,x_r,y_r,s"),
    ("gas_phi_s", GAS, "phi,s"),
    ("gas_x_phi", GAS, "x_r,phi"),
]


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit("diagnose_time.py: '%s' exited %d:\n%s" % (" ".join(cmd), p.returncode, p.stderr))
    return p


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recoil", default=os.path.join(ROOT, "build", "recoil"))
    ap.add_argument("--config", default=os.path.join(ROOT, "reports", "p64.toml"))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--only", default="", help="comma-separated case names (default: all)")
    ap.add_argument("--limit", type=float, default=None, help="exit 1 if a case's median wall time passes it (s)")
    a = ap.parse_args(argv)
    if not os.access(a.recoil, os.X_OK):
        sys.exit("diagnose_time.py: no recoil binary at '%s' (--recoil)" % a.recoil)
    wanted = [c for c in a.only.split(",") if c]
    cases = [c for c in CASES if not wanted or c[0] in wanted]
    if wanted and len(cases) != len(wanted):
        sys.exit("diagnose_time.py: unknown case in --only (cases: %s)" % ", ".join(c[0] for c in CASES))

    work = tempfile.mkdtemp(prefix="diagnose_time.")
    try:
        with open("/proc/loadavg") as f:
            load = " ".join(f.read().split()[:3])
        print("machine: %d cores; load average before: %s; %d run(s) per case" % (os.cpu_count(), load, a.runs))
        print()
        print("| case | channels | median wall | min | max | steps of the median run (s) | verdict |")
        print("|---|---|---:|---:|---:|---|---|")
        over = []
        for name, truth, channels in cases:
            fit, hold = os.path.join(work, name + "_fit.csv"), os.path.join(work, name + "_hold.csv")
            synth = [a.recoil, "synth"] + truth + ["--channels", channels]
            run(synth + ["--noise-seed", "1", "-o", fit])
            run(synth + ["--noise-seed", "2", "--set", "breech.P_max=9000", "-o", hold])
            walls, steps = [], []
            for _ in range(a.runs):
                out = os.path.join(work, name + "_out")
                shutil.rmtree(out, ignore_errors=True)
                t0 = time.perf_counter()
                run([a.recoil, "diagnose", a.config, "--data", fit, "--holdout", hold, "-o", out, "-q"])
                walls.append(time.perf_counter() - t0)
                with open(os.path.join(out, "diagnosis.json")) as f:
                    d = json.load(f)
                steps.append((walls[-1], d["timing"]["steps"], d["verdict"]))
            med = statistics.median(walls)
            _, st, verdict = min(steps, key=lambda s: abs(s[0] - med))
            step_text = ", ".join("%s %.1f" % (s["step"], s["wall_time_s"]) for s in st if s["wall_time_s"] >= 0.05)
            v = verdict["status"] + (":" + verdict["effect"] if verdict.get("effect") else "")
            print("| %s | %s | %.1f s | %.1f | %.1f | %s | %s |" % (name, channels, med, min(walls), max(walls),
                                                                 step_text, v), flush=True)
            if a.limit is not None and med > a.limit:
                over.append("%s (%.1f s)" % (name, med))
        if over:
            print("\nover %.1f s: %s" % (a.limit, ", ".join(over)))
            return 1
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
