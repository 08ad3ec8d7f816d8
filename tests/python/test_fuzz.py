"""Seeded fuzzing of the Python module (issue 23: the fuzz harness also drives the module):
mutated configurations (TOML files and `set=`) and hostile keyword values. The oracle: every call
succeeds or raises a recoil.Error subclass whose message has at most a bounded number of bounded
lines (one per problem), never another exception, a crash or memory past a bound. The cases run
in one fresh interpreter under an address-space limit."""
import json
import os

from conftest import isolated

SEED = 23
CASES = 300
MEMORY_MB = 1500

FUZZ = r'''
import json, math, os, random, sys, tempfile, traceback
import recoil

rng = random.Random(SEED)
base = open(os.path.join(SOURCE, "reports", "p64.toml")).read().splitlines()
keys = [k["path"] for k in json.loads(sys.argv[1])] if len(sys.argv) > 1 else []
schema = recoil.load_config()
paths = sorted(p for p in schema["provenance"])

HOSTILE = [float("inf"), float("-inf"), float("nan"), 1e-300, -1, 0, 10**400, -10**30, 2**63, True, None,
           "", "31 mm", "1e999 mm", "nan", "\x1b[31m\x00\r\n", "\ud800", "x" * 5000, [1.0, float("nan")], [[1]],
           {"a": 1}, b"\xff", object(), 1.5, 1e-7, 3, "-o", "--help"]

def mutate_text(lines):
    lines = list(lines)
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(6)
        i = rng.randrange(len(lines))
        if op == 0:
            lines[i] = lines[i][: rng.randrange(len(lines[i]) + 1)]
        elif op == 1 and "=" in lines[i]:
            k = lines[i].split("=")[0]
            lines[i] = k + "= " + rng.choice(["inf", "nan", "-1", "1e308", "1e-300", '"3 kg"', "[]", "{", '"\\u0000"',
                                               "999999999999999999999", '"' + "y" * 3000 + '"'])
        elif op == 2:
            lines.insert(i, rng.choice(["[x]", "[[a]]", "a.b.c = 1", "=", "[pistol", "\x00", "\xff", "k = 1"]))
        elif op == 3:
            del lines[i]
        elif op == 4:
            lines.insert(i, lines[rng.randrange(len(lines))])
        else:
            lines[i] = "".join(rng.sample(lines[i], len(lines[i])))
    return "\n".join(lines) + "\n"

def hostile_sets():
    out = {}
    for _ in range(rng.randint(1, 3)):
        key = rng.choice(paths) if rng.random() < 0.8 else rng.choice(["x.y", "", "pistol", "a\x00b", "pistol.m_s.x"])
        out[key] = rng.choice(HOSTILE) if rng.random() < 0.7 else rng.uniform(-1e3, 1e3)
    # Small runs: the fuzzer is about the front door, not about long simulations.
    out.setdefault("limits.run.max_sim_time", 2.0)
    return out

def case(tmp):
    kind = rng.randrange(4)
    if kind == 0:
        path = os.path.join(tmp, "c.toml")
        with open(path, "w", errors="surrogateescape") as f:
            f.write(mutate_text(base))
        return "simulate", lambda: recoil.simulate(path, set={"limits.run.max_sim_time": 2.0}, dt_out=1e-3)
    if kind == 1:
        s = hostile_sets()
        return "simulate", lambda: recoil.simulate(set=s, dt_out=rng.choice([1e-3, 1e-4] + HOSTILE))
    if kind == 2:
        kw = {rng.choice(["config", "set", "shots", "dt_out"]): rng.choice(HOSTILE)}
        return "simulate", lambda: recoil.simulate(**kw) if "dt_out" in kw else recoil.simulate(dt_out=1e-3, **kw)
    s = hostile_sets()
    return "load_config", lambda: recoil.load_config(set=s)

results = {"ok": 0, "errors": 0, "bad": []}
with tempfile.TemporaryDirectory() as tmp:
    for n in range(CASES):
        name, call = case(tmp)
        try:
            call()
            results["ok"] += 1
        except recoil.Error as e:
            lines = str(e).splitlines()
            if not lines or len(lines) > 20 or any(len(l) > 1200 or not l.strip() for l in lines):
                results["bad"].append([n, name, "unbounded message", str(e)[:300]])
            else:
                results["errors"] += 1
        except BaseException as e:
            results["bad"].append([n, name, type(e).__name__, "".join(traceback.format_exception(e))[-600:]])
print(json.dumps(results))
'''


def test_the_module_under_fuzzed_configurations_and_arguments():
    source = os.environ.get("RECOIL_SOURCE", os.getcwd())
    code = f"SEED = {SEED}\nCASES = {CASES}\nSOURCE = {source!r}\n" + FUZZ
    rc, out, err = isolated(code, timeout=120, memory_mb=MEMORY_MB)
    assert rc is not None, "the fuzzed calls did not finish in 120 s"
    assert rc == 0, f"the interpreter ended with {rc} (a crash?): {err[-2000:]}"
    r = json.loads(out.splitlines()[-1])
    assert r["ok"] + r["errors"] + len(r["bad"]) == CASES
    # Both outcomes occur: the fuzzer reaches past the argument checks.
    assert r["ok"] > 0 and r["errors"] > 0, r
    assert r["bad"] == [], json.dumps(r["bad"][:5], indent=1)
