#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for one sharded Monte Carlo
# campaign: installs Debian's slurm-wlm and munge if missing (root, apt),
# starts munged, slurmctld and slurmd on localhost with a private
# configuration (this machine's hostname, CPUs and memory; state, logs and
# sockets in a private run directory), submits the job array and the
# dependent merge (submit.sh), waits for the merge, leaves OUT_DIR/merged.json
# and stops the daemons it started.
#
#   scripts/slurm/local-cluster.sh -n N -o OUT_DIR [-b EMA_TWIN] -- MONTECARLO_ARGS...
#   e.g. scripts/slurm/local-cluster.sh -n 3 -o /tmp/mc -- 12 --seed 5 --holds 2 --hold-time 0.3 --t-end 0.1
#
# Exit codes: 0 merged.json written; 1 the campaign failed; 2 bad usage;
# 3 Slurm cannot be installed or started here (no root, no apt, ...).
# The daemons run on ports 6917/6918 (override with EMA_SLURM_PORT_BASE) so
# they do not meet a system Slurm.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
args=("$@")
out=""
for ((i = 0; i < ${#args[@]}; i++)); do
    [[ "${args[i]}" == "--" ]] && break
    [[ "${args[i]}" == "-o" ]] && out="${args[i + 1]:-}"
done
[[ -n "$out" ]] || { echo "local-cluster.sh: -o OUT_DIR is required (see the header)" >&2; exit 2; }

unavailable() { echo "local-cluster.sh: Slurm unavailable: $*" >&2; exit 3; }

# --- install ------------------------------------------------------------
need=()
for b in munged slurmctld slurmd sbatch; do
    command -v "$b" >/dev/null 2>&1 || [[ -x "/usr/sbin/$b" ]] || need+=("$b")
done
if [[ ${#need[@]} -gt 0 ]]; then
    [[ $(id -u) -eq 0 ]] || unavailable "not root, cannot install slurm-wlm/munge (missing: ${need[*]})"
    command -v apt-get >/dev/null || unavailable "no apt-get to install slurm-wlm/munge"
    echo "== installing slurm-wlm and munge (apt-get)" >&2
    apt-get update -q >&2 || unavailable "apt-get update failed"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends slurm-wlm munge >&2 \
        || unavailable "apt-get install slurm-wlm munge failed"
fi
[[ $(id -u) -eq 0 ]] || unavailable "the daemons run as root here (SlurmUser=root)"
PATH="/usr/sbin:$PATH"

# --- private configuration ----------------------------------------------
RUN="$(mktemp -d /tmp/ema-slurm.XXXXXX)"
chmod 755 "$RUN"
mkdir -p "$RUN/munge" "$RUN/state" "$RUN/spool" "$RUN/log"
chmod 700 "$RUN/munge"
pids=()
stop() {
    local rc=$?
    # Stop only the daemons this script started, by their PIDs.
    for ((j = ${#pids[@]} - 1; j >= 0; j--)); do
        kill "${pids[j]}" 2>/dev/null || true
    done
    for p in "${pids[@]}"; do
        for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$p" 2>/dev/null || true
    done
    if [[ $rc -ne 0 && -d "$RUN/log" ]]; then
        tail -n 20 "$RUN"/log/* >&2 2>/dev/null || true
    fi
    rm -rf "$RUN"
    exit $rc
}
trap stop EXIT
trap 'exit 130' INT TERM

host="$(hostname -s)"
cpus="$(nproc)"
mem_mb=$(( $(awk '/^MemTotal:/ {print $2}' /proc/meminfo) / 1024 * 9 / 10 ))
base="${EMA_SLURM_PORT_BASE:-6917}"
dd if=/dev/urandom of="$RUN/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$RUN/munge/munge.key"
sock="$RUN/munge/munge.socket"
cat >"$RUN/slurm.conf" <<CONF
ClusterName=ema
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$base
SlurmdPort=$((base + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$RUN/state
SlurmdSpoolDir=$RUN/spool/%n
SlurmctldPidFile=$RUN/slurmctld.pid
SlurmdPidFile=$RUN/slurmd.pid
SlurmctldLogFile=$RUN/log/slurmctld.log
SlurmdLogFile=$RUN/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SchedulerType=sched/backfill
SlurmctldTimeout=30
SlurmdTimeout=30
MinJobAge=300
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=ema Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$RUN/slurm.conf"

# --- start ----------------------------------------------------------------
munged --force --foreground --key-file="$RUN/munge/munge.key" --socket="$sock" \
    --pid-file="$RUN/munge/munged.pid" --log-file="$RUN/log/munged.log" \
    --seed-file="$RUN/munge/munged.seed" >"$RUN/log/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [[ -S "$sock" ]] && break; sleep 0.1; done
[[ -S "$sock" ]] || unavailable "munged did not start"
slurmctld -D -f "$SLURM_CONF" >"$RUN/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$RUN/log/slurmd.out" 2>&1 &
pids+=($!)
ready=0
for _ in $(seq 100); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then ready=1; break; fi
    sleep 0.2
done
[[ $ready -eq 1 ]] || unavailable "the node did not come up ($(sinfo -h -o '%T' 2>&1 | head -1))"
echo "== single-node Slurm up: $host, $cpus CPUs, $mem_mb MB" >&2

# --- the campaign ---------------------------------------------------------
"$HERE/submit.sh" --wait "$@" >&2
out="$(cd "$out" && pwd)"
[[ -s "$out/merged.json" ]] || { echo "local-cluster.sh: no merged.json" >&2; exit 1; }
echo "$out/merged.json"
