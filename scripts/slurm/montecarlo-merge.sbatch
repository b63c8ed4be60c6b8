#!/usr/bin/env bash
# Merge job of a sharded Monte Carlo campaign: runs after every array task
# succeeded (submit.sh submits it with --dependency=afterok:ARRAY_JOB_ID) and
# writes $MC_OUT/merged.json, byte-identical to the unsharded run's JSON.
#
# Environment: EMA_TWIN, MC_OUT, MC_SHARDS (see montecarlo-array.sbatch).
#SBATCH --job-name=ema-mc-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%j.log
set -euo pipefail
: "${EMA_TWIN:?}" "${MC_OUT:?}" "${MC_SHARDS:?}"
files=()
for ((k = 0; k < MC_SHARDS; k++)); do
    files+=("$MC_OUT/shard-$k.json")
done
"$EMA_TWIN" montecarlo-merge "${files[@]}" --json >"$MC_OUT/merged.json.part"
mv "$MC_OUT/merged.json.part" "$MC_OUT/merged.json"
