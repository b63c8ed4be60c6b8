#!/usr/bin/env bash
# The whole test suite: Python venv (real rclpy, rosbags) + ema_msgs built
# into it, the release build, the Rust tests, and the pytest suite that
# drives the real binaries over DDS.
#
#   scripts/test.sh            # everything
#   scripts/test.sh -k hardover  # extra arguments go to pytest
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

echo "== set-up (Python venv, ema_msgs)"
bash scripts/setup.sh

echo "== cargo build --release"
cargo build --release --workspace --all-targets

echo "== cargo test (release profile)"
cargo test --release --workspace

echo "== pytest"
export EMA_BAG_EXAMPLES="$ROOT/target/release/examples"
set +e
"$ROOT/.venv/bin/python" -m pytest tests -q -p no:cacheprovider "$@"
rc=$?
set -e
if [[ $rc -eq 5 ]]; then
    echo "pytest collected no test" >&2
    exit 1
fi
exit $rc
