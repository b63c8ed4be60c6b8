#!/usr/bin/env bash
# One shard of a Monte Carlo campaign, as a Slurm job array task:
#   task K of N runs `ema_twin montecarlo RUNS --shard K/N --json` and writes
#   $MC_OUT/shard-K.json. Submit with --array=0-(N-1) (scripts/slurm/submit.sh
#   does it and chains the merge job).
#
# Environment (exported by submit.sh, or set with sbatch --export):
#   EMA_TWIN   path of the ema_twin binary
#   MC_OUT     output directory (shared by every task and the merge)
#   MC_SHARDS  N, the number of shards (= the array size)
#   MC_ARGS    the montecarlo arguments, e.g. "200 --seed 1 --holds 20"
#              (without --shard and --json)
#SBATCH --job-name=ema-mc
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%A_%a.log
set -euo pipefail
: "${EMA_TWIN:?}" "${MC_OUT:?}" "${MC_SHARDS:?}" "${MC_ARGS:?}"
K="${SLURM_ARRAY_TASK_ID:?not an array task}"
# One thread per task: Slurm gives each task its own CPU.
export RAYON_NUM_THREADS="${SLURM_CPUS_PER_TASK:-1}"
# shellcheck disable=SC2086  # MC_ARGS is a word list on purpose
"$EMA_TWIN" montecarlo $MC_ARGS --shard "$K/$MC_SHARDS" --json >"$MC_OUT/shard-$K.json.part"
mv "$MC_OUT/shard-$K.json.part" "$MC_OUT/shard-$K.json"
