#!/usr/bin/env bash
# bench/front_door.sh [-b BUILD] [-r RUNS]: the whole-process times a user waits for, side by
# side in one run: `recoil --version`, a 16-shot `simulate`, 120 frames at 1280x720
# (frames_demo), the p64 report, a 1000-point sweep and a diagnosis of two 0.5 s files at
# 20 kHz. Each is run RUNS times (default 5; --version 20 times) under /usr/bin/time; the table
# gives the median wall time, the median CPU time (user + sys) and the largest peak RSS, and
# the machine's load average before and after, because wall times on a shared machine
# measure the load as much as the code. /usr/bin/time counts in 10 ms, so the start-up
# (`--version`, `--help`) is also timed to the microsecond (median of 50, from python3) and,
# with valgrind installed, counted in instructions (callgrind: user space with the dynamic
# loader, the same on a loaded machine).
set -euo pipefail

build=build
runs=5
while getopts "b:r:h" opt; do
  case $opt in
    b) build=$OPTARG ;;
    r) runs=$OPTARG ;;
    *) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
  esac
done
recoil=$build/recoil
frames_demo=$build/render/gl/frames_demo
for f in "$recoil" "$frames_demo"; do
  [[ -x $f ]] || { echo "front_door.sh: $f not built (cmake --build $build)" >&2; exit 2; }
done
[[ -x /usr/bin/time ]] || { echo "front_door.sh: /usr/bin/time missing (apt-get install time)" >&2; exit 2; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
root=$(cd "$(dirname "$0")/.." && pwd)

# The inputs of the diagnosis: two 0.5 s records at 20 kHz of a pistol with a feed resistance,
# the second at another load (made once, not timed).
"$recoil" synth --effect feed_resistance:F_fd=30 --seed 3 --perturb 0.1 -o "$work/fit.csv" >/dev/null 2>&1
"$recoil" synth --effect feed_resistance:F_fd=30 --seed 3 --perturb 0.1 --noise-seed 7 --set breech.P_max=9000 \
  -o "$work/hold.csv" >/dev/null 2>&1

# measure NAME RUNS COMMAND...: prints "NAME | median wall | median CPU | max RSS".
measure() {
  local name=$1 n=$2
  shift 2
  local walls=() cpus=() rss=0
  for ((i = 0; i < n; i++)); do
    rm -rf "$work/out"
    /usr/bin/time -f "%e %U %S %M" -o "$work/t" "$@" >/dev/null 2>"$work/err" || {
      echo "front_door.sh: '$*' failed:" >&2
      cat "$work/err" >&2
      exit 1
    }
    read -r e u s m <"$work/t"
    walls+=("$e")
    cpus+=("$(echo "$u + $s" | bc -l)")
    ((m > rss)) && rss=$m
  done
  median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
  printf '| %s | %d | %.3f s | %.3f s | %.1f MiB |\n' "$name" "$n" "$(median "${walls[@]}")" "$(median "${cpus[@]}")" \
    "$(echo "$rss / 1024" | bc -l)"
}

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "build: $build ($(grep -m1 CMAKE_BUILD_TYPE: "$build/CMakeCache.txt" | cut -d= -f2))"
echo
echo "| what | runs | median wall | median CPU (user + sys) | peak RSS |"
echo "|---|---:|---:|---:|---:|"
measure "recoil --version" 20 "$recoil" --version
measure "recoil simulate, 16 shots" "$runs" "$recoil" simulate "$root/reports/p64.toml" --shots 16 -o "$work/out.csv"
measure "120 frames at 1280x720 (frames_demo)" "$runs" "$frames_demo" "$work/out" 1280x720
measure "recoil report p64 (PDF, plots, 120 frames, MP4)" "$runs" "$recoil" report "$root/reports/p64.toml" -o "$work/out" -q
ks=$(seq -s, 500 50 2450)        # 40 springs x 25 loads = 1000 points
loads=$(seq -s, 8000 100 10400)
measure "recoil sweep, 1000 one-shot points" "$runs" "$recoil" sweep "$root/reports/p64.toml" --set series.shots=1 \
  --vary "spring.k=$ks" --vary "breech.P_max=$loads" -o "$work/out" -q
measure "recoil diagnose, two 0.5 s files at 20 kHz" 1 "$recoil" diagnose "$root/reports/p64.toml" \
  --data "$work/fit.csv" --holdout "$work/hold.csv" -o "$work/out" -q
echo
echo "Start-up to the microsecond (median of 50 runs from python3; instructions from callgrind when installed):"
echo
echo "| what | median wall | fastest | instructions |"
echo "|---|---:|---:|---:|"
startup() {
  local name=$1
  shift
  local times ir="-"
  times=$(python3 - "$@" <<'PY'
import statistics, subprocess, sys, time
walls = []
for _ in range(50):
    t0 = time.perf_counter()
    subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    walls.append(time.perf_counter() - t0)
print(f"{statistics.median(walls) * 1e3:.2f} ms | {min(walls) * 1e3:.2f} ms")
PY
)
  if command -v valgrind >/dev/null; then
    ir=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null |
      sed -n 's/.*Collected : *\([0-9]*\).*/\1/p' | awk '{printf "%.2f million", $1 / 1e6}')
  fi
  echo "| $name | $times | $ir |"
}
startup "recoil --version" "$recoil" --version
startup "recoil --help" "$recoil" --help
startup "/bin/true (a C program: the floor)" /bin/true
echo
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
