#!/usr/bin/env bash
# Main demo: the live node suite over ROS 2, driven from rclpy.
#
#   ./scripts/demo.sh [demo_live.py options]    # e.g. --move 0.08 --out /tmp/demo
#
# 1. set-up: the Python venv with real rclpy and ema_msgs (scripts/setup.sh),
#    and the release build of ema_twin and ema_monitor;
# 2. scripts/demo_live.py: starts twin and monitor (launch-scripts/ema_suite.sh)
#    and a recorder on a free ROS_DOMAIN_ID, commands a move from rclpy,
#    injects the control hardover through /demo/ema/inject_fault, prints both
#    lanes' detections (the twin's MON lane and ema_monitor) with their times,
#    stops everything cleanly, and draws the run from the bag
#    (ema_twin plot) into out/demo/run.png (bag in out/demo/bag).
#
# The offline failure transient (no ROS) is the README's next example:
#   mkdir -p out && ./target/release/ema_twin transient --plot out/transient.png
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

echo "== set-up (Python venv, ema_msgs)"
bash scripts/setup.sh
echo "== cargo build --release -p ema_twin -p ema_monitor"
cargo build --release -p ema_twin -p ema_monitor
echo "== live demo"
exec "$ROOT/.venv/bin/python" scripts/demo_live.py "$@"
