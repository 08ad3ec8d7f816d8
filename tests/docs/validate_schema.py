#!/usr/bin/env python3
"""Validates configurations against the JSON Schema that `recoil schema` prints.

Every file given must validate, and the schema must reject what the loader rejects (an unknown
key, a value out of its bounds, a unit of the wrong dimension, a bad choice) while accepting the
forms the loader accepts (strings with a unit, integers, lists, effect sections)."""
import argparse
import os
import subprocess
import tempfile
import sys
import tomllib

import jsonschema

ap = argparse.ArgumentParser()
ap.add_argument("--recoil", required=True)
ap.add_argument("configs", nargs="+")
args = ap.parse_args()

schema = __import__("json").loads(subprocess.run([args.recoil, "schema"], check=True, capture_output=True,
                                                  text=True).stdout)
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)
failures = 0

for path in args.configs:
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.path))
    for e in errors:
        print(f"{path}: {'.'.join(map(str, e.path)) or '(top)'}: {e.message}")
    failures += bool(errors)
    print(f"{path}: {'invalid' if errors else 'valid'}")


def loader_accepts(text):
    # The program is the reference: the schema must agree with it on every sample.
    # A regular file: recoil refuses pipes and devices as configuration files.
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "sample.toml")
        with open(path, "w") as f:
            f.write(text)
        p = subprocess.run([args.recoil, "simulate", path, "--dt-out", "0.01", "--set", "series.shots=1"],
                           capture_output=True, text=True)
    return p.returncode == 0


samples = {
    'name = "x"\n[pistol]\nm_s = "240 g"\n': True,
    '[pistol]\nm_s = 0.24\n[series]\nshots = 2\n': True,
    '[slide]\ns_max = "31 mm"\n[breech]\nmodel = "pulse"\nt_e = "0.375 ms"\n': True,
    '[study]\nk_values = [500, "1.5 kN/m"]\n': True,
    '[effects.rail_friction]\nF_f = 5\n': True,
    '[limits]\nphi_max = "8 deg"\n': True,
    '[pistol]\nm_x = 0.24\n': False,  # unknown key
    '[pistl]\nm_s = 0.24\n': False,  # unknown section
    '[pistol]\nm_s = -0.2\n': False,  # out of bounds
    '[pistol]\nm_s = "240 mm"\n': False,  # wrong dimension
    '[pistol]\nm_s = "240 parsecs"\n': False,  # unknown unit
    '[breech]\nmodel = "gas"\n': False,  # bad choice
    '[series]\nshots = 2.5\n': False,  # not an integer
    '[effects.rail_friction]\nF_f = 1e6\n': False,  # out of the effect's bounds
    '[effects.no_such_effect]\nx = 1\n': False,
}
for text, expected in samples.items():
    by_schema = validator.is_valid(tomllib.loads(text))
    by_loader = loader_accepts(text)
    if by_schema != expected or by_loader != expected:
        failures += 1
        print(f"sample {text!r}: expected {'valid' if expected else 'invalid'}, "
              f"schema says {by_schema}, loader says {by_loader}")

print("schema check:", "FAILED" if failures else "ok")
sys.exit(1 if failures else 0)
