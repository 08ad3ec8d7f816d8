#!/bin/bash
# A Monte Carlo study of recoil on a Slurm cluster without MPI: one array task per shard, then
# one dependent job that merges them (docs/montecarlo.md). The merged montecarlo.json and
# samples.csv are byte-identical to a single `recoil montecarlo` run of the same design.
#
#   sbatch --array=1-16 ci/examples/slurm_montecarlo.sh            # the shards
#   sbatch --dependency=afterok:<jobid> --export=MERGE=1 ci/examples/slurm_montecarlo.sh
#
# Each task runs on one node with its cores (-j); RECOIL, CONFIG and OUT may be overridden.
#SBATCH --job-name=recoil-mc
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
#SBATCH --output=recoil-mc-%A_%a.log
set -euo pipefail

RECOIL=${RECOIL:-build/recoil}
CONFIG=${CONFIG:-reports/p64.toml}
OUT=${OUT:-mc-study}
SHARDS=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:-16}}

# The design: every task must pass exactly the same one (merge checks it).
DESIGN=(
  --samples 1000000 --seed 20261217 --sampler lhs
  --dist 'hand.k_hx=lognormal(1000 N/m, 1.3)' --dist 'hand.k_hy=lognormal(5000 N/m, 1.3)'
  --dist 'hand.k_hphi=lognormal(20 N m/rad, 1.3)' --dist 'hand.b_hx=lognormal(200 N s/m, 1.3)'
  --dist 'hand.b_hy=lognormal(150 N s/m, 1.3)' --dist 'hand.b_hphi=lognormal(0.5 N m s/rad, 1.3)'
  --dist 'breech.P_max=normal(8.6 kN, 0.25 kN)' --dist 'breech.t_m=normal(0.11 ms, 0.005 ms)'
  --corr 'breech.P_max,breech.t_m=0.5'
  --dist 'spring.k=normal(1000 N/m, 40 N/m)' --dist 'spring.F_0=normal(40 N, 4 N)'
)

if [[ "${MERGE:-0}" == 1 ]]; then
  shards=()
  for i in $(seq 1 "$SHARDS"); do shards+=("$OUT/shard-$i"); done
  exec "$RECOIL" merge "${shards[@]}" -o "$OUT/merged"
fi

i=${SLURM_ARRAY_TASK_ID:?run as an array job: sbatch --array=1-N}
exec "$RECOIL" montecarlo "$CONFIG" "${DESIGN[@]}" -j "${SLURM_CPUS_PER_TASK:-0}" -q \
  --shard "$i/$SHARDS" -o "$OUT/shard-$i"
