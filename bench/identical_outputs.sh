#!/usr/bin/env bash
# The machine-readable outputs of a fixed set of runs (summary.json of every shipped configuration,
# calibration.json, diagnosis.json and montecarlo.json on committed bench data, a sweep), with the
# wall times and the command line removed, into OUTDIR: run it for two builds and `diff -r` the
# two directories to show that a change left behaviour as it was (a refactoring's check).
# Usage: bench/identical_outputs.sh RECOIL_BINARY OUTDIR
set -euo pipefail
R=$(realpath "$1"); OUT=$2
cd "$(dirname "$0")/.."
SRC=$PWD
rm -rf "$OUT"; mkdir -p "$OUT"; OUT=$(realpath "$OUT")
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
D=$SRC/tests/data/gap_bench
export SOURCE_DATE_EPOCH=1700000000
for cfg in reports/*.toml; do
  n=$(basename "$cfg" .toml)
  "$R" simulate "$cfg" --dt-out 1e-3 --summary "$work/$n.summary.json" -o "$work/$n.csv"
done
"$R" calibrate reports/p64.toml --data "$D/case01/fit.csv" -j 1 -q -o "$work/cal" || true
for c in case01 case07 case20; do
  "$R" diagnose reports/p64.toml --data "$D/$c/fit.csv" --holdout "$D/$c/holdout.csv" -j 1 -q -o "$work/dg-$c" >/dev/null || true
done
"$R" montecarlo reports/p64.toml -n 64 --dist 'spring.k=normal(1000,40)' -j 1 -q -o "$work/mc"
"$R" sweep reports/p64.toml --vary spring.k=900,1000,1100 -j 1 -q -o "$work/sw"
python3 - "$work" "$OUT" <<'PY'
import json, os, re, shutil, sys
work, out = sys.argv[1], sys.argv[2]
drop = re.compile(r"wall|^command$|elapsed|per_s$")
def clean(j):
    if isinstance(j, dict):
        return {k: clean(v) for k, v in j.items() if not drop.search(k)}
    if isinstance(j, list):
        return [clean(v) for v in j]
    return j
for root, _, files in os.walk(work):
    for f in files:
        src = os.path.join(root, f)
        rel = os.path.relpath(src, work).replace("/", "__")
        if f.endswith(".json"):
            with open(src) as fh:
                j = json.load(fh, object_pairs_hook=dict)
            with open(os.path.join(out, rel), "w") as fh:
                json.dump(clean(j), fh, indent=1)
        elif f.endswith((".csv", ".toml")):
            shutil.copy(src, os.path.join(out, rel))
PY
echo "wrote $(ls "$OUT" | wc -l) files to $OUT"
