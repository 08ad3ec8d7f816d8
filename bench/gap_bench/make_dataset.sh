#!/usr/bin/env bash
# Regenerates the blind gap-diagnosis bench, tests/data/gap_bench/caseNN/{fit,holdout}.csv, with
# `recoil synth` (bench/gap_bench/README.md). Deterministic: fixed seeds and offsets per case.
#
#   bench/gap_bench/make_dataset.sh [RECOIL]          # RECOIL: the recoil binary ($RECOIL, build/recoil)
#   bench/gap_bench/make_dataset.sh --list [RECOIL]   # print each file's synth arguments, write nothing
#   bench/gap_bench/make_dataset.sh --draw K --out DIR [RECOIL]
#                                    # a fresh draw of the same design: K >= 1 shifts every seed and
#                                    # noise seed by 1000 K and scrambles the trigger offsets anew
#                                    # (draw 0 is the committed data); written to DIR
#
# The truth effect of each case comes from tests/diagnose/gap_bench_cases.tsv (column `truth`);
# the experiment design (channels, the held-out experiment's load or spring) from the table below.
# Every case has two experiments of the same pistol and hand (one --seed: the same perturbed hand
# and contact coefficients) with independent noise (--noise-seed) and their own trigger offsets:
#   fit.csv      the nominal load and spring
#   holdout.csv  another load (breech.P_max x 1.15 or x 0.9) or a stiffer spring (spring.k 1250 N/m),
#                written by synth as a '# set:' line
# Sensor: 10 kHz, 0.3 s (the second shot fires at 0.25 s), synth's default noise, no lag, trigger
# offsets within +-30 us, --perturb 0.1. The files are blind: synth writes only '# set:', '# sigma.*'
# and '# note: synthetic, seed N, noise seed M'. Afterwards every value is rounded to a tenth of its
# channel's noise sigma or finer (a sensor quantisation of < 0.03 sigma rms), to keep the files small.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
tsv="$root/tests/diagnose/gap_bench_cases.tsv"
out="$root/tests/data/gap_bench"

list=0 draw=0 out_given=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --list) list=1; shift ;;
    # --extended: the extended families (wrong parameters, sensor faults, two causes at once, more
    # no-effect cases): tests/diagnose/gap_bench_extended_cases.tsv -> tests/data/gap_bench_extended
    --extended)
      tsv="$root/tests/diagnose/gap_bench_extended_cases.tsv"
      out="$root/tests/data/gap_bench_extended"
      shift ;;
    # --rig: the rig families (accelerometers on receiver and slide, markers only, grip force
    # sensors, declared filters, delays and sampling rates, undeclared sensor faults):
    # tests/diagnose/gap_bench_rig_cases.tsv -> tests/data/gap_bench_rig
    --rig)
      tsv="$root/tests/diagnose/gap_bench_rig_cases.tsv"
      out="$root/tests/data/gap_bench_rig"
      shift ;;
    --draw)
      [[ "${2:-}" =~ ^[0-9]+$ ]] || { echo "make_dataset.sh: --draw needs a whole number, not '${2:-}'" >&2; exit 2; }
      draw=$((10#$2)); shift 2 ;;
    --out)
      [[ -n "${2:-}" ]] || { echo "make_dataset.sh: --out needs a directory" >&2; exit 2; }
      out_given=$2; shift 2 ;;
    -*) echo "make_dataset.sh: unknown option '$1' (--list, --extended, --draw K, --out DIR)" >&2; exit 2 ;;
    *) break ;;
  esac
done
if [[ $draw -gt 0 && -z $out_given && $list == 0 ]]; then
  echo "make_dataset.sh: a fresh draw (--draw $draw) goes to its own directory: give --out DIR" >&2
  exit 2
fi
[[ -n $out_given ]] && out=$(realpath -m "$out_given")
recoil="${1:-${RECOIL:-$root/build/recoil}}"
if [[ $list == 0 && ! -x "$recoil" ]]; then
  echo "make_dataset.sh: no recoil binary at '$recoil' (pass it as the first argument or set RECOIL)" >&2
  exit 2
fi

# Experiment design per case: channels | the held-out experiment's --set.
declare -A channels holdout_set
default_channels="phi,x_r,y_r,s"
design() { channels[$1]="$2"; holdout_set[$1]="$3"; }
design case01 "$default_channels" breech.P_max=9890
design case02 "$default_channels" spring.k=1250
design case03 "$default_channels" breech.P_max=7740
design case04 "$default_channels" breech.P_max=9890
design case05 "$default_channels" spring.k=1250
design case06 "$default_channels" breech.P_max=7740
design case07 "$default_channels" breech.P_max=9890
design case08 "phi,x_r,y_r"       spring.k=1250     # measured without the slide channel
design case09 "$default_channels" breech.P_max=7740
design case10 "$default_channels" breech.P_max=9890
design case11 "$default_channels" spring.k=1250
design case12 "$default_channels" breech.P_max=7740
design case13 "$default_channels" breech.P_max=9890
design case14 "s"                 spring.k=1250     # measured on the slide only
design case15 "$default_channels" breech.P_max=7740
design case16 "$default_channels" breech.P_max=9890
design case17 "$default_channels" spring.k=1250
design case18 "$default_channels" breech.P_max=7740
design case19 "$default_channels" breech.P_max=9890
design case20 "$default_channels" spring.k=1250
design case21 "$default_channels" breech.P_max=7740
design case22 "$default_channels" breech.P_max=9890
design case23 "$default_channels" spring.k=1250
design case24 "$default_channels" breech.P_max=7740
design case25 "$default_channels" breech.P_max=9890
# The extended families (--extended).
design case26 "$default_channels" breech.P_max=9890
design case27 "$default_channels" breech.P_max=7740
design case28 "$default_channels" breech.P_max=9890
design case29 "$default_channels" spring.k=1250   # the truth's P_max is wrong: the held-out file varies the spring
design case30 "$default_channels" breech.P_max=7740
design case31 "$default_channels" breech.P_max=9890
design case32 "$default_channels" breech.P_max=7740
design case33 "$default_channels" breech.P_max=9890
design case34 "$default_channels" breech.P_max=7740
design case35 "$default_channels" breech.P_max=9890
design case36 "$default_channels" spring.k=1250
design case37 "$default_channels" breech.P_max=7740
design case38 "$default_channels" breech.P_max=9890
design case39 "phi,s"             breech.P_max=9890 # video of slide and muzzle only
design case40 "$default_channels" spring.k=1250

# The rig families (--rig): their instruments, as synth arguments (one word each, no spaces).
declare -A rig_args
rig() { design "$1" "$2" "$3"; rig_args[$1]="$4"; }
front="--marker front=slide,-90mm,12mm" frame="--marker frame=receiver,-20mm,-30mm"
grip="--acc grip=receiver,10mm,-50mm" sld="--acc sld=slide,-50mm,15mm"
rig case41 "marker.front.x,marker.front.y,marker.frame.x,marker.frame.y,acc.grip.u,acc.grip.v" \
  breech.P_max=9890 "$front $frame $grip"
rig case42 "s,acc.grip.u,acc.grip.v,acc.sld.u" spring.k=1250 \
  "$grip $sld --declare acc.grip.u:lowpass=5kHz,order=2 --declare acc.sld.u:delay=20us"
rig case43 "s,phi,acc.sld.u,acc.sld.v" breech.P_max=9890 "$sld"
rig case44 "marker.front.x,marker.front.y,marker.frame.x,marker.frame.y" spring.k=1250 "$front $frame"
rig case45 "marker.front.x,marker.front.y,acc.grip.u,acc.grip.v" breech.P_max=7740 "$front $grip"
rig case46 "s,phi,acc.grip.u" breech.P_max=9890 "$grip"
rig case47 "s,F_h,F_v,M_h" spring.k=1250 ""
rig case48 "s,phi,acc.grip.u,acc.grip.v" breech.P_max=7740 \
  "$grip --declare acc.grip.u:lowpass=5kHz,order=2 --declare acc.grip.v:rate=2kHz"
rig case49 "marker.front.x,marker.front.y,acc.sld.u,acc.sld.v" breech.P_max=9890 "$front $sld"
rig case50 "s,F_h,M_h,acc.grip.u" spring.k=1250 "$grip --declare acc.grip.u:lowpass=3kHz"
# Replays: a case made exactly as another case's fresh draw K (its seeds and trigger offsets; a
# draw D of the bench shifts it to draw K + D), so that a record a redraw found hard stays in the
# committed bench CI runs.
declare -A replay_of replay_draw
replay() { design "$1" "${channels[$2]}" "${holdout_set[$2]}"; rig_args[$1]="${rig_args[$2]:-}"; replay_of[$1]=$2; replay_draw[$1]=$3; }
replay case51 case41 1   # the false alarm of issue 26: held-out gap 0.30 from k_c1's uncertainty alone
replay case52 case42 1   # the false alarm of issue 26: a misfit recalibration from an offset started at 0

# Trigger offset (s) of file `role` of case number n: a fixed scramble within [-30, 30] us, never 0
# (another one per draw).
offset() {
  local n=$1 role=$2 d=${3:-$draw} k m
  m=$((n + 17 * d))
  if [[ $role == fit ]]; then k=$(( (m * 37 + 11) % 59 - 29 )); else k=$(( (m * 53 + 29) % 59 - 29 )); fi
  [[ $k == 0 ]] && k=7
  printf '%se-06' "$k"
}

# The synth arguments of one file (one word per line).
synth_args() {
  local case=$1 role=$2 truth=$3 n=$((10#${1#case})) d=$draw
  if [[ -n ${replay_of[$case]:-} ]]; then n=$((10#${replay_of[$case]#case})); d=$((draw + replay_draw[$case])); fi
  local seed=$((100 + n + 1000 * d)) noise_seed=$((1000 + 2 * n + 1000 * d))
  [[ $role == holdout ]] && noise_seed=$((noise_seed + 1))
  printf '%s\n' --rate 10000 --duration 0.3 --channels "${channels[$case]}" --perturb 0.1 \
    --seed "$seed" --noise-seed "$noise_seed" --time-offset "$(offset "$n" "$role" "$d")"
  [[ $role == holdout ]] && printf '%s\n' --set "${holdout_set[$case]}"
  local w
  for w in ${rig_args[$case]:-}; do printf '%s\n' "$w"; done
  local e
  # Truth tokens: an effect (NAME:p=v,...), "set:K=V" (a parameter the configuration has wrong:
  # the truth's only, never in the file) or "sensor:CH:delay=S,lowpass=HZ,order=N" (a faulty sensor).
  if [[ $truth != - ]]; then
    for e in $truth; do
      case $e in
        set:*) printf '%s\n' --truth-set "${e#set:}" ;;
        sensor:*) printf '%s\n' --sensor "${e#sensor:}" ;;
        *) printf '%s\n' --effect "$e" ;;
      esac
    done
  fi
}

# Rounds each value to 10^-d with d = ceil(-log10(sigma / 10)) of its channel (t and channels
# without a sigma line are copied as written).
quantise() {
  LC_ALL=C awk -F, '
    /^#/ {
      if (match($0, /^# sigma\.[A-Za-z0-9_.-]+:/)) {
        name = substr($0, 9, RLENGTH - 9); value = substr($0, RLENGTH + 1) + 0
        if (value > 0) { d = -log(value / 10) / log(10) - 1e-9; dec[name] = (d == int(d)) ? d : int(d) + (d > 0) }
      }
      print; next
    }
    !header { header = 1; for (i = 1; i <= NF; i++) col[i] = $i; print; next }
    {
      line = $1
      for (i = 2; i <= NF; i++) line = line "," ((col[i] in dec) ? sprintf("%." dec[col[i]] "f", $i) : $i)
      print line
    }' "$1"
}

cases=()
declare -A truth_of
while IFS=$'\t' read -r case family effect truth rest; do
  [[ -z "$case" || "$case" == \#* || "$case" == case ]] && continue
  [[ -n "${channels[$case]:-}" ]] || { echo "make_dataset.sh: $case: not in the design table" >&2; exit 2; }
  cases+=("$case")
  truth_of[$case]="$truth"
done < "$tsv"

if [[ $list == 1 ]]; then
  for case in "${cases[@]}"; do
    for role in fit holdout; do
      mapfile -t args < <(synth_args "$case" "$role" "${truth_of[$case]}")
      printf '%s %s' "$case" "$role"; printf ' %q' "${args[@]}"; printf '\n'
    done
  done
  exit 0
fi

mkdir -p "$(dirname "$out")"
tmp="$(mktemp -d "$(dirname "$out")/.gap_bench.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
for case in "${cases[@]}"; do
  mkdir -p "$tmp/$case"
  for role in fit holdout; do
    mapfile -t args < <(synth_args "$case" "$role" "${truth_of[$case]}")
    "$recoil" synth "${args[@]}" -o "$tmp/$case/$role.raw.csv"
    quantise "$tmp/$case/$role.raw.csv" > "$tmp/$case/$role.csv"
    rm "$tmp/$case/$role.raw.csv"
  done
done
rm -rf "$out"
mv "$tmp" "$out"
chmod 755 "$out"
trap - EXIT
echo "make_dataset.sh: ${#cases[@]} cases in $out ($(du -sh "$out" | cut -f1))"
