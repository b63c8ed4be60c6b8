#!/usr/bin/env bash
# ema_suite.sh — start the EMA node suite (the twin `ema_twin run` and the
# monitor `ema_monitor`) with one command, and stop all of it cleanly.
#
# Usage:
#   launch-scripts/ema_suite.sh [--params FILE] [--ns /NS] [--domain N]
#                               [--bin-dir DIR] [--no-monitor]
#                               [--twin-arg ARG]... [--monitor-arg ARG]...
#                               [-- ROS_ARG...]
#
#   --params FILE     ROS 2 parameter file given to both nodes (--params-file):
#                     model groups (monitors.*, ...) under `/**` configure the
#                     twin's MON lane and the monitor alike; node.* under each
#                     node's own section (`ema_twin:` / `ema_monitor:`, or with
#                     the namespace, `/left/ema_twin:`)
#   --ns /NS          namespace of both nodes (-r __ns:=/NS): /NS/joint_states,
#                     /NS/ema/..., /NS/ema_monitor/monitor_flags, /NS/diagnostics
#   --domain N        ROS_DOMAIN_ID for both (default: the environment's, else 0)
#   --bin-dir DIR     where ema_twin and ema_monitor are (default: the
#                     workspace's target/release)
#   --no-monitor      start the twin only
#   --twin-arg ARG    one more ROS argument for the twin only (repeatable), e.g.
#                     --twin-arg -p --twin-arg node.time_mode:=fast
#   --monitor-arg ARG one more ROS argument for the monitor only (repeatable)
#   -- ROS_ARG...     ROS arguments for both nodes, e.g. -- -p monitors.osm_filter_hz:=0.5
#                     (a parameter for one node only: -p ema_twin:node.publish_rate:=100)
#
# Stopping: Ctrl-C (SIGINT), SIGTERM or SIGHUP to this script forwards SIGTERM
# to both nodes and waits for them (SIGKILL after EMA_SUITE_GRACE s, default
# 5). If one node exits by itself, the other is stopped too. The nodes run in
# their own process groups, so signal the script (not its children): a
# SIGKILL of the script itself cannot be forwarded and leaves them running.
# Exit status: 0 when stopped by a signal and both nodes stopped cleanly; 2
# for a usage error; otherwise the status of the node that failed first.
set -u

usage() { sed -n '2,/^set -u$/p' "$0" | sed -e '/^set -u$/d' -e 's/^# \{0,1\}//'; }
die() { echo "ema_suite: $*" >&2; echo "ema_suite: see --help" >&2; exit 2; }

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN_DIR="$ROOT/target/release"
PARAMS=""
NS=""
DOMAIN="${ROS_DOMAIN_ID:-}"
MONITOR=1
TWIN_ARGS=()
MONITOR_ARGS=()
COMMON_ARGS=()
GRACE="${EMA_SUITE_GRACE:-5}"

while [ $# -gt 0 ]; do
    case "$1" in
        -h|--help) usage; exit 0 ;;
        --params) [ $# -ge 2 ] || die "--params needs a file"; PARAMS="$2"; shift 2 ;;
        --ns) [ $# -ge 2 ] || die "--ns needs a namespace"; NS="$2"; shift 2 ;;
        --domain) [ $# -ge 2 ] || die "--domain needs a number"; DOMAIN="$2"; shift 2 ;;
        --bin-dir) [ $# -ge 2 ] || die "--bin-dir needs a directory"; BIN_DIR="$2"; shift 2 ;;
        --no-monitor) MONITOR=0; shift ;;
        --twin-arg) [ $# -ge 2 ] || die "--twin-arg needs an argument"; TWIN_ARGS+=("$2"); shift 2 ;;
        --monitor-arg) [ $# -ge 2 ] || die "--monitor-arg needs an argument"; MONITOR_ARGS+=("$2"); shift 2 ;;
        --) shift; COMMON_ARGS=("$@"); break ;;
        *) die "unknown option \`$1'" ;;
    esac
done

if [ -n "$PARAMS" ]; then
    [ -r "$PARAMS" ] || die "--params: cannot read \`$PARAMS'"
    PARAMS="$(cd "$(dirname "$PARAMS")" && pwd)/$(basename "$PARAMS")"
fi
if [ -n "$NS" ]; then
    case "$NS" in /*) ;; *) die "--ns: \`$NS' must be absolute (start with /)" ;; esac
fi
if [ -n "$DOMAIN" ]; then
    case "$DOMAIN" in ''|*[!0-9]*) die "--domain: \`$DOMAIN' is not a number 0..232" ;; esac
    [ "$DOMAIN" -le 232 ] || die "--domain: $DOMAIN is not in 0..232"
    export ROS_DOMAIN_ID="$DOMAIN"
fi
export ROS_DISTRO="${ROS_DISTRO:-jazzy}"
for b in ema_twin ema_monitor; do
    [ "$b" = ema_monitor ] && [ "$MONITOR" = 0 ] && continue
    [ -x "$BIN_DIR/$b" ] || die "$BIN_DIR/$b not found: run \`cargo build --release -p $b' (or give --bin-dir)"
done

ros_args() {  # the ROS arguments both nodes share
    ARGS=(--ros-args)
    [ -n "$NS" ] && ARGS+=(-r "__ns:=$NS")
    [ -n "$PARAMS" ] && ARGS+=(--params-file "$PARAMS")
    ARGS+=("${COMMON_ARGS[@]}")
}

NAMES=()
PIDS=()
STOPPING=0
SIGNALLED=""

stop_all() {
    for pid in "${PIDS[@]}"; do
        kill -TERM "$pid" 2>/dev/null
    done
}

on_signal() {
    SIGNALLED="$1"
    if [ "$STOPPING" = 0 ]; then
        STOPPING=1
        echo "ema_suite: $1 received: stopping ${NAMES[*]}" >&2
        stop_all
    fi
}
trap 'on_signal SIGINT' INT
trap 'on_signal SIGTERM' TERM
trap 'on_signal SIGHUP' HUP

# Each node in its own process group (job control on): a Ctrl-C at the
# terminal, or a signal to this script's group, reaches the script only, and
# each node gets exactly one SIGTERM from it (a second signal would make the
# nodes exit at once instead of shutting down in order).
set -m
ros_args
"$BIN_DIR/ema_twin" run "${ARGS[@]}" "${TWIN_ARGS[@]}" &
PIDS+=($!); NAMES+=(ema_twin)
if [ "$MONITOR" = 1 ]; then
    ros_args
    "$BIN_DIR/ema_monitor" "${ARGS[@]}" "${MONITOR_ARGS[@]}" &
    PIDS+=($!); NAMES+=(ema_monitor)
fi
set +m
echo "ema_suite: started ${NAMES[*]} (pids ${PIDS[*]}) on domain ${ROS_DOMAIN_ID:-0}${NS:+ in $NS}" >&2

# Wait until a signal arrives or a node exits; remember each node's status.
declare -A STATUS=()
FIRST_FAILURE=""
while [ "${#STATUS[@]}" -lt "${#PIDS[@]}" ]; do
    DONE=""
    wait -n -p DONE "${PIDS[@]}"
    st=$?
    if [ -z "${DONE:-}" ]; then
        # Interrupted by a trapped signal (the trap already forwarded it).
        if [ "$STOPPING" = 1 ]; then break; fi
        continue
    fi
    STATUS[$DONE]=$st
    for i in "${!PIDS[@]}"; do
        if [ "${PIDS[$i]}" = "$DONE" ]; then
            name="${NAMES[$i]}"
        fi
    done
    if [ "$STOPPING" = 0 ]; then
        echo "ema_suite: $name exited by itself with status $st: stopping the rest" >&2
        FIRST_FAILURE="${FIRST_FAILURE:-$st}"
        [ "$st" = 0 ] && FIRST_FAILURE=1
        STOPPING=1
        stop_all
    fi
done

# Reap the rest, with a deadline.
deadline=$(( $(date +%s) + GRACE ))
for i in "${!PIDS[@]}"; do
    pid="${PIDS[$i]}"
    [ -n "${STATUS[$pid]+x}" ] && continue
    while kill -0 "$pid" 2>/dev/null && [ "$(date +%s)" -lt "$deadline" ]; do
        sleep 0.05
    done
    if kill -0 "$pid" 2>/dev/null; then
        echo "ema_suite: ${NAMES[$i]} did not stop within ${GRACE} s: SIGKILL" >&2
        kill -KILL "$pid" 2>/dev/null
    fi
    wait "$pid"
    STATUS[$pid]=$?
done

RESULT=0
for i in "${!PIDS[@]}"; do
    st="${STATUS[${PIDS[$i]}]}"
    if [ "$st" != 0 ]; then
        echo "ema_suite: ${NAMES[$i]} exited with status $st" >&2
        [ "$RESULT" = 0 ] && RESULT="$st"
    fi
done
if [ -n "$FIRST_FAILURE" ]; then
    RESULT="$FIRST_FAILURE"
fi
echo "ema_suite: stopped${SIGNALLED:+ on $SIGNALLED} (status $RESULT)" >&2
exit "$RESULT"
