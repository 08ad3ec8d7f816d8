#!/bin/sh
# Whole-program throughput and peak memory of `recoil montecarlo` against the number of samples:
# for each N, RUNS runs of the same study (single shot per sample, -j JOBS), each under
# /usr/bin/time -v; prints a markdown table of the median wall time, the median samples/s
# (N / wall time of the whole command: sampling, simulation, samples.csv, statistics, report)
# and the largest peak RSS of the runs. Memory flat in N is the streaming statistics' claim.
#
#   bench/montecarlo_scaling.sh [-b BUILD] [-j JOBS] [-r RUNS] [N ...]     (default N: 1000 10000 100000)
#
# Times depend on the machine and its load: report them with the machine and how loaded it was.
set -eu
build=${RECOIL_BUILD:-build}
jobs=2
runs=3
while getopts b:j:r: opt; do
  case $opt in
    b) build=$OPTARG ;;
    j) jobs=$OPTARG ;;
    r) runs=$OPTARG ;;
    *) echo "usage: $0 [-b BUILD] [-j JOBS] [-r RUNS] [N ...]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
[ $# -gt 0 ] || set -- 1000 10000 100000
recoil=$build/recoil
[ -x "$recoil" ] || { echo "$0: no $recoil (build it, or give -b BUILD)" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "$0: needs /usr/bin/time (Debian package time)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM

# The design of recoil_montecarlo_bench (the issue's): the shooter (six hand coefficients), the
# ammunition lot (P_max, t_m correlated) and the spring (k, F_0); one shot per sample.
run_mc() {
  /usr/bin/time -v -o "$tmp/time" "$recoil" montecarlo --samples "$1" --seed 1 --sampler random \
    --set series.shots=1 \
    --dist 'hand.k_hx=lognormal(1000 N/m, 1.3)' --dist 'hand.k_hy=lognormal(5000 N/m, 1.3)' \
    --dist 'hand.k_hphi=lognormal(20 N m/rad, 1.3)' --dist 'hand.b_hx=lognormal(200 N s/m, 1.3)' \
    --dist 'hand.b_hy=lognormal(150 N s/m, 1.3)' --dist 'hand.b_hphi=lognormal(0.5 N m s/rad, 1.3)' \
    --dist 'breech.P_max=normal(8.6 kN, 0.25 kN)' --dist 'breech.t_m=normal(0.11 ms, 0.005 ms)' \
    --corr 'breech.P_max,breech.t_m=0.6' \
    --dist 'spring.k=normal(1000 N/m, 40 N/m)' --dist 'spring.F_0=normal(40 N, 4 N)' \
    -j "$jobs" -q -o "$tmp/out" 2> "$tmp/err"
}

median() { sort -g | awk '{v[NR] = $1} END {print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }

echo "| N | runs | median wall (s) | median samples/s | peak RSS (MiB) |"
echo "|---:|---:|---:|---:|---:|"
for n in "$@"; do
  : > "$tmp/wall"
  : > "$tmp/rss"
  i=0
  while [ $i -lt "$runs" ]; do
    rm -rf "$tmp/out"
    run_mc "$n" || { cat "$tmp/err" >&2; exit 1; }
    awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (k = 1; k <= n; k++) s = s * 60 + p[k]; print s}' \
      "$tmp/time" >> "$tmp/wall"
    awk -F': ' '/Maximum resident set size/ {print $2}' "$tmp/time" >> "$tmp/rss"
    i=$((i + 1))
  done
  wall=$(median < "$tmp/wall")
  rss=$(sort -g "$tmp/rss" | tail -1)
  awk -v n="$n" -v r="$runs" -v w="$wall" -v kb="$rss" \
    'BEGIN {printf "| %d | %d | %.2f | %.0f | %.1f |\n", n, r, w, n / w, kb / 1024}'
done
