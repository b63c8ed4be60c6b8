#!/usr/bin/env bash
# Submits a sharded Monte Carlo campaign to Slurm: a job array of N
# `montecarlo --shard K/N` tasks and a merge job that depends on all of them.
#
#   scripts/slurm/submit.sh -n N -o OUT_DIR [-b EMA_TWIN] [--wait] -- MONTECARLO_ARGS...
#   e.g. scripts/slurm/submit.sh -n 8 -o /shared/mc -- 400 --seed 3 --holds 20
#
# Prints "ARRAY_JOB_ID MERGE_JOB_ID". OUT_DIR must be visible to every node
# (a shared filesystem); the merged result is OUT_DIR/merged.json.
# --wait blocks until the merge job has finished (sbatch --wait) and fails
# if it did not succeed.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
shards="" out="" bin="$ROOT/target/release/ema_twin" wait=0
while [[ $# -gt 0 ]]; do
    case "$1" in
        -n) shards="$2"; shift 2 ;;
        -o) out="$2"; shift 2 ;;
        -b) bin="$2"; shift 2 ;;
        --wait) wait=1; shift ;;
        --) shift; break ;;
        *) echo "submit.sh: unknown option $1" >&2; exit 2 ;;
    esac
done
if ! [[ "$shards" =~ ^[1-9][0-9]*$ ]] || [[ -z "$out" || $# -eq 0 ]]; then
    echo "usage: submit.sh -n N -o OUT_DIR [-b EMA_TWIN] [--wait] -- MONTECARLO_ARGS..." >&2
    exit 2
fi
for a in "$@"; do
    case "$a" in --shard* | --json | --plot*) echo "submit.sh: $a is set per task; leave it out" >&2; exit 2 ;; esac
done
[[ -x "$bin" ]] || { echo "submit.sh: $bin is not executable (build first)" >&2; exit 2; }
mkdir -p "$out"
out="$(cd "$out" && pwd)"
export EMA_TWIN="$bin" MC_OUT="$out" MC_SHARDS="$shards" MC_ARGS="$*"
array=$(sbatch --parsable --chdir="$out" --export=ALL --array="0-$((shards - 1))" \
    "$HERE/montecarlo-array.sbatch")
array="${array%%;*}"
merge_opts=(--parsable --chdir="$out" --export=ALL --dependency="afterok:$array" --kill-on-invalid-dep=yes)
if [[ $wait -eq 1 ]]; then
    merge_opts+=(--wait)
fi
echo "$array" >"$out/array_job_id"
if [[ $wait -eq 1 ]]; then
    merge=$(sbatch "${merge_opts[@]}" "$HERE/montecarlo-merge.sbatch")
    echo "$array ${merge%%;*}"
    [[ -s "$out/merged.json" ]] || { echo "submit.sh: merge produced no merged.json" >&2; exit 1; }
else
    merge=$(sbatch "${merge_opts[@]}" "$HERE/montecarlo-merge.sbatch")
    echo "$array ${merge%%;*}"
fi
