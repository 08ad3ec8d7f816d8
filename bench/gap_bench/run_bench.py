#!/usr/bin/env python3
"""The blind gap-diagnosis bench: runs `recoil diagnose` on every case and prints its figures.

For every case of tests/diagnose/gap_bench_cases.tsv it runs

    recoil diagnose reports/p64.toml --data tests/data/gap_bench/caseNN/fit.csv \\
                                     --holdout tests/data/gap_bench/caseNN/holdout.csv -o WORK/caseNN

(reports/p64.toml is the embedded default configuration itself), reads WORK/caseNN/diagnosis.json
(docs/interface.md: verdict.status, verdict.effect, verdict.alternatives, verdict.params,
verdict.heldout_shrink, candidates) and checks the verdict against the case's accepted answers.

Figures, per family (docs/diagnosis.md, "How it must be checked"):
  top-1       weak / strong: share of cases with status attributed and effect = the truth
  named       weak / strong: share whose verdict names the truth at all (effect or alternative)
  false alarm none: share whose status is not no_gap
  false attr. outside: share with status attributed (ambiguous ones are counted apart)
  param error relative error |fit - equivalent| / equivalent of the attributed effect's main
              amplitude (or a product of its parameters, e.g. the impulse P_r*tau_g), where the
              equivalent is the library-form EQUIVALENT of the truth's amplitude (column
              `equivalent` of the TSV): the truth forms differ from the library's, so this is an
              equivalent amplitude, not an exact target; over the cases attributed to the truth
  shrink      median verdict.heldout_shrink (cases that have one)
  wall time   per diagnosis: the whole command (with its HTML/PDF report), and the analysis
              alone (diagnosis.json timing.wall_time_s) where reported

--check exits 1 unless: every none and outside case gets an accepted verdict (no false alarm, no
confident attribution out of the library), and at least --min-pair of the pair cases (default:
every one); top-1 >= 90 % on strong and >= 70 % on weak
cases (the bench's goals); the median held-out shrink of the cases attributed to their truth
is >= 70 %; every diagnosis ran (exit 0, diagnosis.json readable); and no data file names an
effect (blindness). `--every-case-of parameter,sensor` also requires an accepted verdict on
every case of those families (the extended bench in CI).

Draws (--draws 0,1,2): draw 0 is the committed data (--data); a draw K >= 1 is the same design
with every seed and trigger offset drawn anew (make_dataset.sh --draw K), generated into the work
folder first. The figures and the gates are over all draws pooled; every rate is printed with its
95 % Wilson interval, so that a gate can be set below the interval of what the bench reaches (a
gate at the point estimate of one draw flips on a redraw).

Usage:
  run_bench.py [--recoil BIN] [--only case01,case02] [--work DIR] [--json] [--check] [--draws 0,1]
  run_bench.py --reuse DIR [--json] [--check]     # read DIR/caseNN/diagnosis.json, run nothing

Python 3 standard library only.
"""
import argparse
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
FAMILIES = ["none", "weak", "strong", "pair", "outside", "parameter", "sensor", "compound"]
# Candidates that are not library effects (`diagnose --kinds parameter,sensor`): errors of fixed parameters (bare key names)
# and sensor faults "<fault>:<channel>".
PARAMETERS = ["m_s", "m_r", "J_r", "J_s", "a", "b", "c", "k", "s_max", "P_max", "t_m", "kappa_Q"]
SENSOR_ID = re.compile(r"(delay|lowpass|gain|offset):[A-Za-z_][A-Za-z0-9_.]*")


def library_effects():
    """The library's effect names, in order: the headings of docs/effects.md, which `recoil doc
    effects` writes from the effect registry (a ctest keeps the page equal to the registry)."""
    with open(os.path.join(ROOT, "docs", "effects.md")) as f:
        names = re.findall(r"^## `([A-Za-z0-9_]+)`$", f.read(), re.M)
    if not names:
        raise SystemExit("run_bench.py: no effect headings in docs/effects.md")
    return names


LIBRARY = library_effects()
OUTSIDE = ["barrel_whip", "grip_slip", "sensor_drift"]
STATUSES = ["attributed", "ambiguous", "partial", "not_explained", "no_gap"]


class BenchError(Exception):
    pass


# --- the expected answers ------------------------------------------------------------------

def read_cases(path):
    cases, header = [], None
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.rstrip("\n")
            if not line.strip() or line.startswith("#"):
                continue
            cols = line.split("\t")
            if header is None:
                header = cols
                for need in ("case", "family", "effect", "truth", "equivalent", "expected"):
                    if need not in header:
                        raise BenchError("%s:%d: header lacks column '%s'" % (path, n, need))
                continue
            if len(cols) < len(header):
                cols += [""] * (len(header) - len(cols))
            row = dict(zip(header, cols))
            row["line"] = n
            if row["family"] not in FAMILIES:
                raise BenchError("%s:%d: family '%s' is not one of %s" % (path, n, row["family"], FAMILIES))
            row["accepted"] = [parse_expected(a, path, n) for a in row["expected"].split("|")]
            row["equiv"] = parse_equivalent(row["equivalent"], path, n)
            cases.append(row)
    if not cases:
        raise BenchError("%s: no cases" % path)
    return cases


def parse_expected(text, path, n):
    status, _, effect = text.strip().partition(":")
    if status not in STATUSES:
        raise BenchError("%s:%d: expected '%s': status must be one of %s" % (path, n, text, STATUSES))
    if effect and effect not in LIBRARY and effect not in PARAMETERS and not SENSOR_ID.fullmatch(effect):
        raise BenchError("%s:%d: expected '%s': '%s' is not a library effect, a parameter or a sensor fault" % (
            path, n, text, effect))
    return (status, effect or None)


def parse_equivalent(text, path, n):
    """'F_fd=11.05' -> (['F_fd'], 11.05); 'P_r*tau_g=0.16' -> (['P_r', 'tau_g'], 0.16); '-' -> None."""
    text = text.strip()
    if text in ("", "-"):
        return None
    m = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_]*(?:\*[A-Za-z_][A-Za-z0-9_]*)*)=([-+0-9.eE]+)", text)
    if not m:
        raise BenchError("%s:%d: equivalent '%s': expected NAME=value or A*B=value" % (path, n, text))
    value = float(m.group(2))
    if not (value != 0 and math.isfinite(value)):
        raise BenchError("%s:%d: equivalent '%s': value must be finite and non-zero" % (path, n, text))
    return (m.group(1).split("*"), value)


# --- one diagnosis -------------------------------------------------------------------------

def read_diagnosis(path):
    try:
        with open(path) as f:
            d = json.load(f)
    except (OSError, ValueError) as e:
        raise BenchError("%s: %s" % (path, e))
    v = d.get("verdict")
    if not isinstance(v, dict) or v.get("status") not in STATUSES:
        raise BenchError("%s: verdict.status missing or not one of %s" % (path, STATUSES))
    return d


def matches(verdict, accepted, compound=False):
    """Whether the verdict is one of the accepted ones. For a compound truth (compound=True), an
    attributed or partial verdict names every cause it kept (verdict.effects), not only the first."""
    status, effect = verdict.get("status"), verdict.get("effect")
    named = ([effect] if effect else []) + list(verdict.get("alternatives") or [])
    kept = [e.get("effect") for e in (verdict.get("effects") or []) if isinstance(e, dict)]
    for want_status, want_effect in accepted:
        if status != want_status:
            continue
        if want_effect is None:
            return True
        if status == "ambiguous" and want_effect in named:
            return True
        if effect == want_effect:
            return True
        if compound and status in ("attributed", "partial") and want_effect in kept:
            return True
    return False


def fitted_params(d, effect):
    """The attributed effect's fitted parameters: verdict.params, else its candidates entry."""
    params = dict(d["verdict"].get("params") or {})
    for c in d.get("candidates") or []:
        if c.get("effect") == effect:
            for k, val in (c.get("params") or {}).items():
                params.setdefault(k, val)
    return params


def param_error(case, d):
    """Relative error of the equivalent amplitude, or None when not applicable."""
    v = d["verdict"]
    if case["equiv"] is None or v.get("effect") != case["effect"] or v.get("status") not in ("attributed",
                                                                                              "ambiguous",
                                                                                              "partial"):
        return None
    names, target = case["equiv"]
    params = fitted_params(d, case["effect"])
    if any(not isinstance(params.get(k), (int, float)) for k in names):
        return None
    value = 1.0
    for k in names:
        value *= params[k]
    return abs(value - target) / abs(target)


def evaluate(case, d, wall, error=None):
    r = {"case": case["case"], "family": case["family"], "truth": case["effect"], "expected": case["expected"],
         "wall_time_s": wall}
    if error is not None:
        r.update({"status": "error", "effect": None, "alternatives": [], "heldout_shrink": None, "pass": False,
                  "top1": False, "named": False, "param_error": None, "analysis_wall_time_s": None, "error": error})
        return r
    v = d["verdict"]
    named = ([v["effect"]] if v.get("effect") else []) + list(v.get("alternatives") or [])
    # A compound truth ("a+b"): both named, by verdict.effects (the ordered causes) or as alternatives.
    truths = case["effect"].split("+")
    listed = (named + [e.get("effect") for e in (v.get("effects") or []) if isinstance(e, dict)] +
              list(v.get("first_alternatives") or []) + list(v.get("second_alternatives") or []))
    shrink = v.get("heldout_shrink")
    r.update({
        "status": v["status"],
        "effect": v.get("effect"),
        "alternatives": list(v.get("alternatives") or []),
        "params": v.get("params") or {},
        "heldout_shrink": shrink if isinstance(shrink, (int, float)) else None,
        "pass": matches(v, case["accepted"], compound=len(truths) > 1),
        "top1": v["status"] == "attributed" and v.get("effect") in truths,
        "named": any(t in named for t in truths),
        "all_named": all(t in listed for t in truths),
        "kind": v.get("kind"),
        "param_error": param_error(case, d),
        "best_candidate": (d.get("candidates") or [{}])[0].get("effect"),
        "analysis_wall_time_s": (d.get("timing") or {}).get("wall_time_s"),
    })
    if case["equiv"] is not None:
        r["equivalent"] = case["equivalent"]
    return r


def run_case(recoil, config, data_dir, work, case, extra):
    case_dir = os.path.join(data_dir, case["case"])
    out = os.path.join(work, case["case"])
    cmd = [recoil, "diagnose", config, "--data", os.path.join(case_dir, "fit.csv"),
           "--holdout", os.path.join(case_dir, "holdout.csv"), "-o", out] + extra
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        last = (p.stderr.strip().splitlines() or ["(no message)"])[-1]
        return evaluate(case, None, wall, error="exit %d: %s" % (p.returncode, last))
    try:
        d = read_diagnosis(os.path.join(out, "diagnosis.json"))
    except BenchError as e:
        return evaluate(case, None, wall, error=str(e))
    return evaluate(case, d, wall)


def draw_data(a, work, k):
    """The data of draw k >= 1, generated once into WORK/data-drawK by make_dataset.sh --draw k."""
    out = os.path.join(work, "data-draw%d" % k)
    if not os.path.isdir(out):
        cmd = [os.path.join(HERE, "make_dataset.sh"), "--draw", str(k), "--out", out]
        base = os.path.basename(a.cases)
        if base.startswith("gap_bench_extended"):
            cmd.insert(1, "--extended")
        elif base.startswith("gap_bench_rig"):
            cmd.insert(1, "--rig")
        p = subprocess.run(cmd + [a.recoil], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if p.returncode != 0:
            raise BenchError("draw %d: make_dataset.sh failed: %s" % (k, p.stderr.strip()))
    return out


def reuse_case(reuse, case):
    try:
        d = read_diagnosis(os.path.join(reuse, case["case"], "diagnosis.json"))
    except BenchError as e:
        return evaluate(case, None, None, error=str(e))
    return evaluate(case, d, None)


# --- blindness -------------------------------------------------------------------------------

def blindness_problems(data_dir, cases):
    words = LIBRARY + OUTSIDE + ["effect", "truth"]
    problems = []
    for c in cases:
        for role in ("fit", "holdout"):
            path = os.path.join(data_dir, c["case"], role + ".csv")
            try:
                with open(path) as f:
                    for n, line in enumerate(f, 1):
                        if not line.startswith("#"):
                            break
                        low = line.lower()
                        for w in words:
                            if w in low:
                                problems.append("%s:%d: names '%s'" % (path, n, w))
            except OSError as e:
                problems.append("%s: %s" % (path, e))
    return problems


# --- figures ---------------------------------------------------------------------------------

def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def rate(flags):
    flags = list(flags)
    return (sum(1 for f in flags if f) / len(flags)) if flags else None


def wilson(flags, z=1.959964):
    """The 95 % Wilson score interval of a rate: [lo, hi], or None without cases."""
    flags = list(flags)
    n = len(flags)
    if n == 0:
        return None
    p = sum(1 for f in flags if f) / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [max(0.0, centre - half), min(1.0, centre + half)]


def figures(results):
    fam = {}
    for f in FAMILIES:
        rs = [r for r in results if r["family"] == f]
        if not rs:
            continue
        e = {"cases": len(rs), "passed": sum(1 for r in rs if r["pass"]),
             "errors": sum(1 for r in rs if r["status"] == "error"),
             "statuses": {s: sum(1 for r in rs if r["status"] == s) for s in STATUSES + ["error"]},
             "heldout_shrink_median": median(r["heldout_shrink"] for r in rs)}
        e["passed_ci95"] = wilson(r["pass"] for r in rs)
        if f in ("weak", "strong", "pair", "parameter", "sensor", "compound"):
            e["top1_rate"] = rate(r["top1"] for r in rs)
            e["top1_hits"] = sum(1 for r in rs if r["top1"])
            e["top1_ci95"] = wilson(r["top1"] for r in rs)
            e["named_rate"] = rate(r["named"] for r in rs)
            errs = [r["param_error"] for r in rs if r["param_error"] is not None]
            e["param_error_median"] = median(errs)
            e["param_error_max"] = max(errs) if errs else None
            e["param_error_cases"] = len(errs)
            e["heldout_shrink_attributed_median"] = median(r["heldout_shrink"] for r in rs if r["top1"])
        if f == "compound":
            e["all_named_rate"] = rate(r.get("all_named") for r in rs)
        if f == "none":
            e["false_alarms"] = sum(1 for r in rs if r["status"] not in ("no_gap", "error"))
            e["false_alarm_rate"] = rate(r["status"] != "no_gap" for r in rs)
            e["false_alarm_ci95"] = wilson(r["status"] != "no_gap" for r in rs)
        if f == "outside":
            e["false_attributions"] = sum(1 for r in rs if r["status"] == "attributed")
            e["false_attribution_rate"] = rate(r["status"] == "attributed" for r in rs)
            e["ambiguous"] = sum(1 for r in rs if r["status"] == "ambiguous")
        fam[f] = e
    walls = [r["wall_time_s"] for r in results if r["wall_time_s"] is not None]
    analysis = [r["analysis_wall_time_s"] for r in results if r.get("analysis_wall_time_s") is not None]
    attributed_shrinks = [r["heldout_shrink"] for r in results if r["top1"] and r["heldout_shrink"] is not None]
    return {
        "families": fam,
        "overall": {
            "cases": len(results),
            "draws": sorted({r.get("draw", 0) for r in results}),
            "passed": sum(1 for r in results if r["pass"]),
            "heldout_shrink_attributed_median": median(attributed_shrinks),
            "heldout_shrink_attributed_min": min(attributed_shrinks) if attributed_shrinks else None,
            "wall_time_s_median": median(walls), "wall_time_s_max": max(walls) if walls else None,
            "analysis_wall_time_s_median": median(analysis),
            "analysis_wall_time_s_max": max(analysis) if analysis else None,
        },
    }


def check(results, fig, blind, limits):
    problems = list(blind)
    for r in results:
        if r["status"] == "error":
            problems.append("%s: diagnosis failed: %s" % (label(r), r["error"]))
        elif r["family"] in ("none", "outside", *limits.get("every", ())) and not r["pass"]:
            problems.append("%s (%s, truth %s): verdict %s%s, expected %s" % (
                label(r), r["family"], r["truth"], r["status"], ":" + r["effect"] if r["effect"] else "",
                r["expected"]))
    pair = fig["families"].get("pair")
    if pair and pair["passed"] < limits.get("pair", 1.0) * pair["cases"] - 1e-9:
        missed = [label(r) for r in results if r["family"] == "pair" and not r["pass"]]
        problems.append("pair: %d of %d as expected < %.0f %% (missed: %s)" % (
            pair["passed"], pair["cases"], 100 * limits.get("pair", 1.0), ", ".join(missed)))
    for f, need in (("strong", limits["strong"]), ("weak", limits["weak"])):
        e = fig["families"].get(f)
        if e and e["top1_rate"] is not None and e["top1_rate"] < need:
            missed = [label(r) for r in results if r["family"] == f and not r["top1"]]
            problems.append("%s: top-1 %.0f %% < %.0f %% (missed: %s)" % (f, 100 * e["top1_rate"], 100 * need,
                                                                         ", ".join(missed)))
    for f, cap in limits.get("max_param_error", {}).items():
        e = fig["families"].get(f)
        if e and e.get("param_error_max") is not None and e["param_error_max"] > cap:
            worst = max((r for r in results if r["family"] == f and r["param_error"] is not None),
                        key=lambda r: r["param_error"])
            problems.append("%s: parameter error up to %.1f %% > %.1f %% (%s)" % (
                f, 100 * e["param_error_max"], 100 * cap, label(worst)))
    for f, need in limits.get("min_pass", {}).items():
        e = fig["families"].get(f)
        if e and e["passed"] < need * e["cases"] - 1e-9:
            missed = [label(r) for r in results if r["family"] == f and not r["pass"]]
            problems.append("%s: %d of %d as expected < %.0f %% (missed: %s)" % (
                f, e["passed"], e["cases"], 100 * need, ", ".join(missed)))
    for f, need in limits.get("min_all_named", {}).items():
        e = fig["families"].get(f)
        if e and e.get("all_named_rate") is not None and e["all_named_rate"] < need - 1e-9:
            missed = [label(r) for r in results if r["family"] == f and not r.get("all_named")]
            problems.append("%s: every cause named in %.0f %% < %.0f %% (missed: %s)" % (
                f, 100 * e["all_named_rate"], 100 * need, ", ".join(missed)))
    s = fig["overall"]["heldout_shrink_attributed_median"]
    if s is not None and s < limits["shrink"]:
        problems.append("held-out shrink where attributed: median %.0f %% < %.0f %%" % (100 * s,
                                                                                         100 * limits["shrink"]))
    return problems


# --- output --------------------------------------------------------------------------------------

def pct(x):
    return "-" if x is None else "%.0f %%" % (100 * x)


def interval(ci):
    return "" if ci is None else " (95 %%: %.0f-%.0f %%)" % (100 * ci[0], 100 * ci[1])


def label(r):
    """A case's name with its draw (case01, or case01/d2 for draw 2)."""
    return r["case"] if not r.get("draw") else "%s/d%d" % (r["case"], r["draw"])


def num(x, f="%.1f"):
    return "-" if x is None else f % x


def print_table(results, fig, out=sys.stdout):
    w = out.write
    w("%-7s %-8s %-16s %-14s %-16s %7s %7s %6s %s\n" % ("case", "family", "truth", "status", "effect", "shrink",
                                                      "p.err", "wall", "ok"))
    for r in results:
        w("%-7s %-8s %-16s %-14s %-16s %7s %7s %6s %s\n" % (
            label(r), r["family"], r["truth"], r["status"], r["effect"] or "-", pct(r["heldout_shrink"]),
            pct(r["param_error"]), num(r["wall_time_s"]), "ok" if r["pass"] else "MISS (expected %s)" % r["expected"]))
        if r["status"] == "error":
            w("        %s\n" % r["error"])
    w("\nper family:\n")
    fam = fig["families"]
    for f in FAMILIES:
        e = fam.get(f)
        if not e:
            continue
        line = "  %-8s %2d cases, %2d as expected%s" % (f, e["cases"], e["passed"], interval(e["passed_ci95"]))
        if "top1_rate" in e:
            line += "; top-1 %s%s, named %s; parameter error (equivalent amplitude) median %s, max %s over %d" % (
                pct(e["top1_rate"]), interval(e["top1_ci95"]), pct(e["named_rate"]), pct(e["param_error_median"]), pct(e["param_error_max"]),
                e["param_error_cases"])
        if "all_named_rate" in e:
            line += "; all causes named %s" % pct(e["all_named_rate"])
        if "false_alarms" in e:
            line += "; false alarms %d (%s)" % (e["false_alarms"], pct(e["false_alarm_rate"]))
        if "false_attributions" in e:
            line += "; false attributions %d (%s), ambiguous %d" % (e["false_attributions"],
                                                                    pct(e["false_attribution_rate"]), e["ambiguous"])
        line += "; held-out shrink median %s" % pct(e["heldout_shrink_median"])
        statuses = ", ".join("%s %d" % (s, n) for s, n in e["statuses"].items() if n)
        w(line + " [" + statuses + "]\n")
    o = fig["overall"]
    w("  draws    %s\n" % ", ".join(str(k) for k in o["draws"]))
    w("  overall  %d of %d as expected; held-out shrink where attributed to the truth: median %s, min %s\n" % (
        o["passed"], o["cases"], pct(o["heldout_shrink_attributed_median"]), pct(o["heldout_shrink_attributed_min"])))
    w("  wall time per diagnosis: median %s s, max %s s (whole command); analysis median %s s, max %s s\n" % (
        num(o["wall_time_s_median"]), num(o["wall_time_s_max"]), num(o["analysis_wall_time_s_median"]),
        num(o["analysis_wall_time_s_max"])))


GATES_FILE = os.path.join(ROOT, "tests", "diagnose", "gap_bench_gates.json")
DEFAULT_GATES = {"min_top1_strong": 0.9, "min_top1_weak": 0.7, "min_shrink": 0.7, "min_pair": 1.0,
                 "every_case_of": "", "diagnose_args": [],
                 # File only: per family, the largest parameter error of a case attributed to its
                 # truth, and the least share of compound cases whose verdict names every cause.
                 "max_param_error": {}, "min_all_named": {},
                 # File only: per family, the least share of its cases with an accepted verdict.
                 "min_pass": {}}
FILE_ONLY = ("diagnose_args", "max_param_error", "min_all_named", "min_pass")


def apply_gates(a):
    """Fills the gates not given on the command line from bench a.gates of a.gates_file (else the
    defaults) and adds its diagnose arguments before the ones given."""
    gates = dict(DEFAULT_GATES)
    if a.gates is not None:
        try:
            with open(a.gates_file) as f:
                table = json.load(f)
        except (OSError, ValueError) as e:
            raise BenchError("--gates-file %s: %s" % (a.gates_file, e))
        if a.gates not in table.get("benches", {}):
            raise BenchError("--gates %s: no such bench in %s (benches: %s)" % (
                a.gates, a.gates_file, ", ".join(sorted(table.get("benches", {})))))
        bench = table["benches"][a.gates]
        unknown = set(bench) - set(DEFAULT_GATES) - {"why"}
        if unknown:
            raise BenchError("%s: bench %s: unknown keys %s" % (a.gates_file, a.gates, ", ".join(sorted(unknown))))
        gates.update({k: v for k, v in bench.items() if k != "why"})
    for key in DEFAULT_GATES:
        if key not in FILE_ONLY and getattr(a, key) is None:
            setattr(a, key, gates[key])
    a.diagnose_arg = list(gates["diagnose_args"]) + a.diagnose_arg
    a.max_param_error = dict(gates["max_param_error"])
    a.min_all_named = dict(gates["min_all_named"])
    a.min_pass = dict(gates["min_pass"])


def main(argv=None):
    ap = argparse.ArgumentParser(description="the blind gap-diagnosis bench (bench/gap_bench/README.md)")
    ap.add_argument("--recoil", default=os.environ.get("RECOIL", os.path.join(ROOT, "build", "recoil")),
                    help="the recoil binary (default: $RECOIL, else build/recoil)")
    ap.add_argument("--config", default=os.path.join(ROOT, "reports", "p64.toml"),
                    help="nominal configuration (default: reports/p64.toml, the embedded default)")
    ap.add_argument("--data", default=os.path.join(ROOT, "tests", "data", "gap_bench"), help="dataset folder")
    ap.add_argument("--cases", default=os.path.join(ROOT, "tests", "diagnose", "gap_bench_cases.tsv"),
                    help="expected answers (TSV)")
    ap.add_argument("--only", default="", help="comma-separated case names (default: all)")
    ap.add_argument("--work", default=None, help="keep the diagnosis outputs here (default: a temporary folder)")
    ap.add_argument("--reuse", default=None, help="read DIR/caseNN/diagnosis.json instead of running diagnose")
    ap.add_argument("--diagnose-arg", action="append", default=[],
                    help="extra argument passed to recoil diagnose (repeatable, e.g. --diagnose-arg=-j2)")
    ap.add_argument("--json", action="store_true", help="print the per-case results and figures as JSON")
    ap.add_argument("--check", action="store_true", help="exit 1 unless the bench passes (see above)")
    ap.add_argument("--gates", default=None, metavar="NAME",
                    help="the gates and diagnose arguments of bench NAME from --gates-file (gap_bench, "
                         "gap_bench_extended); a --min-* or --every-case-of given as well overrides it")
    ap.add_argument("--gates-file", default=GATES_FILE, help="the gates' one home (default: %(default)s)")
    ap.add_argument("--min-top1-strong", type=float, default=None, help="(default 0.9)")
    ap.add_argument("--min-top1-weak", type=float, default=None, help="(default 0.7)")
    ap.add_argument("--min-shrink", type=float, default=None, help="(default 0.7)")
    ap.add_argument("--min-pair", type=float, default=None,
                    help="share of the pair cases that must get an accepted verdict (default: every one)")
    ap.add_argument("--draws", default="0",
                    help="comma-separated draws: 0 = the data in --data, K >= 1 = a fresh draw of the same design "
                         "(make_dataset.sh --draw K, generated into the work folder); figures and gates pool them")
    ap.add_argument("--every-case-of", default=None,
                    help="with --check: families (comma-separated) every case of which must get an accepted verdict")
    a = ap.parse_args(argv)
    try:
        apply_gates(a)
    except BenchError as e:
        print("run_bench.py: %s" % e, file=sys.stderr)
        return 2

    try:
        cases = read_cases(a.cases)
    except (OSError, BenchError) as e:
        print("run_bench.py: %s" % e, file=sys.stderr)
        return 2
    wanted = [c for c in a.only.split(",") if c]
    unknown = set(wanted) - {c["case"] for c in cases}
    if unknown:
        print("run_bench.py: unknown case(s): %s" % ", ".join(sorted(unknown)), file=sys.stderr)
        return 2
    if wanted:
        cases = [c for c in cases if c["case"] in wanted]
    try:
        draws = [int(k) for k in a.draws.split(",") if k.strip()]
    except ValueError:
        draws = []
    if not draws or any(k < 0 for k in draws) or len(set(draws)) != len(draws):
        print("run_bench.py: --draws: distinct whole numbers >= 0, comma-separated, not '%s'" % a.draws,
              file=sys.stderr)
        return 2
    if a.reuse is not None and draws != [0]:
        print("run_bench.py: --reuse reads one set of diagnoses: no --draws with it", file=sys.stderr)
        return 2
    if a.reuse is None and not (os.path.isfile(a.recoil) and os.access(a.recoil, os.X_OK)):
        print("run_bench.py: no recoil binary at '%s' (--recoil or $RECOIL)" % a.recoil, file=sys.stderr)
        return 2

    results = []
    tmp = None
    try:
        if a.reuse is None:
            work = a.work or tempfile.mkdtemp(prefix="gap_bench.")
            tmp = None if a.work else work
            os.makedirs(work, exist_ok=True)
        todo = [(k, c) for k in draws for c in cases]
        for i, (k, c) in enumerate(todo, 1):
            if a.reuse is not None:
                r = reuse_case(a.reuse, c)
            else:
                data = a.data if k == 0 else draw_data(a, work, k)
                out = os.path.join(work, "draw%d" % k) if k else work
                os.makedirs(out, exist_ok=True)
                r = run_case(a.recoil, a.config, data, out, c, a.diagnose_arg)
            r["draw"] = k
            results.append(r)
            if not a.json:
                print("[%d/%d] %s %s: %s%s (%s s)" % (i, len(todo), label(r), c["family"], r["status"],
                                                     ":" + r["effect"] if r["effect"] else "", num(r["wall_time_s"])),
                      file=sys.stderr, flush=True)
        blind = blindness_problems(a.data, cases) if a.reuse is None or os.path.isdir(a.data) else []
        for k in draws:
            if k:
                blind += ["draw %d: %s" % (k, p) for p in blindness_problems(draw_data(a, work, k), cases)]
    except BenchError as e:
        print("run_bench.py: %s" % e, file=sys.stderr)
        return 2
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)

    fig = figures(results)
    problems = check(results, fig, blind, {"strong": a.min_top1_strong, "weak": a.min_top1_weak,
                                           "shrink": a.min_shrink, "pair": a.min_pair,
                                           "max_param_error": a.max_param_error, "min_all_named": a.min_all_named,
                                           "min_pass": a.min_pass,
                                           "every": tuple(f for f in a.every_case_of.split(",") if f)})
    if a.json:
        json.dump({"cases": results, "figures": fig, "problems": problems}, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print_table(results, fig)
        if a.check:
            print("\ncheck: " + ("passed" if not problems else "FAILED"))
            for p in problems:
                print("  " + p)
    return 1 if (a.check and problems) else 0


if __name__ == "__main__":
    sys.exit(main())
