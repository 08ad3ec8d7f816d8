#!/usr/bin/env python3
"""Measures how large each bench case's gap is (the numbers in bench/gap_bench/README.md).

For every case of make_dataset.sh (or one ad-hoc truth given with --try) it compares, in
noise sigmas, channel by channel and phase by phase of the firing cycle:

  raw    the truth with its effect against the same truth without it (same seed: same
         perturbed hand and contact coefficients, no noise): the effect's own size;
  recal  the noiseless truth against the NOMINAL model recalibrated on the fitting file
         (`recoil calibrate --time-offset`, the paper's nine hand and contact coefficients):
         what is left of the effect once the nominal model has absorbed what it can;
         on the held-out file the recalibrated model is run with that file's own sets;
  g, z   the same residual on the noisy file itself, as the diagnosis sees it:
         g = sqrt(max(0, mean(r^2) - 1)) (excess RMS in noise units) and the largest
         cell z = (sum r^2 - n) / sqrt(2 n).

Each figure is the RMS over the samples of one channel x phase cell (both shots pooled); a
case reports its largest cell (and which one) and the pooled excess g over all channels.

Usage:
  measure_gap.py [--recoil BIN] [--cases case05,case06] [--json FILE]
  measure_gap.py [--recoil BIN] --try "feed_resistance:F_fd=40" [--seed N] [--holdout-set K=V]

Python 3 standard library only. Needs the dataset made (make_dataset.sh) for the case mode.
"""
import argparse
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
DATA = os.path.join(ROOT, "tests", "data", "gap_bench")
CONFIG = os.path.join(ROOT, "reports", "p64.toml")
PHASES = ["breech", "free_recoil", "backstop", "counter_recoil", "battery", "recovery"]


def run(cmd, ok=(0,)):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode not in ok:
        raise RuntimeError("%s: exit %d: %s" % (" ".join(cmd), r.returncode, r.stderr.strip()))
    return r.stdout


def read_csv(path):
    sigma, sets, header, rows = {}, [], None, []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                key, _, value = line[1:].partition(":")
                key, value = key.strip(), value.strip()
                if key.startswith("sigma."):
                    sigma[key[6:]] = float(value)
                elif key == "set":
                    sets.append(value)
                continue
            if header is None:
                header = line.split(",")
                continue
            rows.append([float(x) for x in line.split(",")])
    cols = list(zip(*rows))
    t = list(cols[0])
    ch = {name: list(cols[i]) for i, name in enumerate(header) if i > 0}
    return {"t": t, "ch": ch, "sigma": sigma, "sets": sets, "channels": header[1:]}


def split_args(args):
    """The synth arguments of one file: (options without --effect/-o, effects, sets, offset)."""
    rest, effects, sets, offset = [], [], [], 0.0
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--effect":
            effects += [a, args[i + 1]]
            i += 2
            continue
        if a == "--set":
            sets.append(args[i + 1])
        if a == "--time-offset":
            offset = float(args[i + 1])
        rest.append(a)
        i += 1
    return rest, effects, sets, offset


def phase_of_samples(recoil, config, sets, t, offset, tmp):
    """The phase of every sample, from the events of `config` with `sets` (model clock t + offset)."""
    summary = os.path.join(tmp, "phases.json")
    cmd = [recoil, "simulate", config, "--shots", str(1 + int((t[-1] + abs(offset)) / 0.25)),
           "-o", os.devnull, "--summary", summary]
    for s in sets:
        cmd += ["--set", s]
    run(cmd)
    events = json.load(open(summary))["events"]
    marks = []  # (time, phase starting there)
    contact = False
    for e in events:
        kind, te = e["type"], e["t"]
        if kind == "shot":
            marks.append((te, "breech"))
            contact = False
        elif kind == "bullet_exit":
            marks.append((te, "free_recoil"))
        elif kind == "backstop_contact":
            marks.append((te, "backstop"))
            contact = True
        elif kind == "backstop_release":
            marks.append((te, "counter_recoil"))
        elif kind == "max_slide_travel" and not contact:
            marks.append((te, "counter_recoil"))
        elif kind == "front_zone":
            marks.append((te, "battery"))
        elif kind == "battery":
            marks.append((te, "recovery"))
    marks.sort()
    out, j, current = [], 0, "recovery"
    for ti in t:
        tm = ti + offset
        while j < len(marks) and marks[j][0] <= tm:
            current = marks[j][1]
            j += 1
        out.append(current)
    return out


def cells(residual, phases, channels):
    """{(channel, phase): (n, sum r^2, max |r|)} of residuals in noise units."""
    acc = {}
    for c in channels:
        for r, ph in zip(residual[c], phases):
            n, ss, peak = acc.get((c, ph), (0, 0.0, 0.0))
            acc[(c, ph)] = (n + 1, ss + r * r, max(peak, abs(r)))
    return acc


def largest_rms(acc):
    (c, ph), (n, ss, _) = max(acc.items(), key=lambda kv: kv[1][1] / kv[1][0])
    (pc, pph), (_, _, peak) = max(acc.items(), key=lambda kv: kv[1][2])
    return {"rms": math.sqrt(ss / n), "cell": "%s@%s" % (c, ph), "peak": peak, "peak_cell": "%s@%s" % (pc, pph)}


def largest_z(acc):
    (c, ph), (n, ss, _) = max(acc.items(), key=lambda kv: (kv[1][1] - kv[1][0]) / math.sqrt(2 * kv[1][0]))
    return {"z": (ss - n) / math.sqrt(2 * n), "cell": "%s@%s" % (c, ph)}


def pooled_gap(acc):
    n = sum(v[0] for v in acc.values())
    ss = sum(v[1] for v in acc.values())
    return math.sqrt(max(0.0, ss / n - 1.0))


def normalised(a, b, sigma, channels):
    return {c: [(x - y) / sigma[c] for x, y in zip(a["ch"][c], b["ch"][c])] for c in channels}


def synth(recoil, config, args, out):
    cmd = [recoil, "synth"] + ([config] if config else []) + args + ["-o", out]
    run(cmd)
    return read_csv(out)


def measure_case(recoil, name, files, tmp):
    """files: {"fit": (data_path or None, synth_args), "holdout": (...)}."""
    result = {"case": name}
    fit_path = files["fit"][0]
    cal_dir = os.path.join(tmp, "cal")
    cal = None
    for role in ("fit", "holdout"):
        path, args = files[role]
        rest, effects, sets, offset = split_args(args)
        if path is None:  # ad hoc: make the noisy file here
            path = os.path.join(tmp, role + ".csv")
            synth(recoil, None, args, path)
            if role == "fit":
                fit_path = path
        data = read_csv(path)
        chans, sigma = data["channels"], data["sigma"]
        truth = synth(recoil, None, rest + effects + ["--noise", "0"], os.path.join(tmp, "truth.csv"))
        base = synth(recoil, None, rest + ["--noise", "0"], os.path.join(tmp, "base.csv"))
        if role == "fit":
            # exit 3 "did not converge ... written to": the best point found is still the answer here
            run([recoil, "calibrate", CONFIG, "--data", fit_path, "--time-offset", "-o", cal_dir], ok=(0, 3))
            cal = json.load(open(os.path.join(cal_dir, "calibration.json")))
            model_offset = cal["files"][0]["time_offset"]
        else:
            model_offset = offset  # the true trigger offset (no refit of the held-out file here)
        margs = ["--rate", str(round(1.0 / (data["t"][1] - data["t"][0]))), "--duration", repr(data["t"][-1]),
                 "--channels", ",".join(chans), "--time-offset", repr(model_offset), "--noise", "0"]
        for s in sets:
            margs += ["--set", s]
        model = synth(recoil, os.path.join(cal_dir, "calibrated.toml"), margs, os.path.join(tmp, "model.csv"))
        phases = phase_of_samples(recoil, os.path.join(cal_dir, "calibrated.toml"), sets, data["t"], model_offset, tmp)
        raw = cells(normalised(truth, base, sigma, chans), phases, chans)
        recal = cells(normalised(truth, model, sigma, chans), phases, chans)
        noisy = cells(normalised(data, model, sigma, chans), phases, chans)
        result[role] = {
            "raw": largest_rms(raw),
            "recal": largest_rms(recal),
            "recal_pooled": math.sqrt(sum(v[1] for v in recal.values()) / sum(v[0] for v in recal.values())),
            "g": pooled_gap(noisy),
            "z": largest_z(noisy),
        }
    return result


def listed_cases(recoil):
    out = run(["bash", os.path.join(HERE, "make_dataset.sh"), "--list", recoil])
    cases = {}
    for line in out.splitlines():
        words = shlex.split(line)
        case, role, args = words[0], words[1], words[2:]
        cases.setdefault(case, {})[role] = (os.path.join(DATA, case, role + ".csv"), args)
    return cases


def fmt(r):
    def one(x):
        return "%7.1f %7.1f %-20s %6.1f %6.1f %-20s %5.2f %6.2f %8.1f %-18s" % (
            x["raw"]["rms"], x["raw"]["peak"], x["raw"]["cell"], x["recal"]["rms"], x["recal"]["peak"],
            x["recal"]["cell"], x["recal_pooled"], x["g"], x["z"]["z"], x["z"]["cell"])
    return "%-8s fit     %s\n%-8s holdout %s" % (r["case"], one(r["fit"]), "", one(r["holdout"]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--recoil", default=os.environ.get("RECOIL", os.path.join(ROOT, "build", "recoil")))
    ap.add_argument("--cases", default="", help="comma-separated case names (default: all)")
    ap.add_argument("--try", dest="try_effects", default=None,
                    help="ad hoc: space-separated truth effects NAME:k=v,... (or '' for none)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--holdout-set", default="breech.P_max=9890")
    ap.add_argument("--json", default=None, help="also write the figures here")
    a = ap.parse_args()
    print("%-8s %-7s %7s %7s %-20s %6s %6s %-20s %5s %6s %8s %-18s" % (
        "case", "file", "raw", "peak", "(cell)", "recal", "peak", "(cell)", "pool", "g", "z", "(cell)"))
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        if a.try_effects is not None:
            common = ["--rate", "10000", "--duration", "0.3", "--channels", "phi,x_r,y_r,s", "--perturb", "0.1",
                      "--seed", str(a.seed)]
            eff = []
            for e in a.try_effects.split():
                eff += ["--effect", e]
            files = {"fit": (None, common + ["--noise-seed", str(a.seed * 10 + 1), "--time-offset", "1.2e-05"] + eff),
                     "holdout": (None, common + ["--noise-seed", str(a.seed * 10 + 2), "--time-offset", "-1.7e-05",
                                                 "--set", a.holdout_set] + eff)}
            results.append(measure_case(a.recoil, "try", files, tmp))
            print(fmt(results[-1]))
        else:
            wanted = set(filter(None, a.cases.split(",")))
            for name, files in sorted(listed_cases(a.recoil).items()):
                if wanted and name not in wanted:
                    continue
                results.append(measure_case(a.recoil, name, files, tmp))
                print(fmt(results[-1]), flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
