#!/usr/bin/env bash
# The whole test suite: Python venv (real rclpy, rosbags) + ema_msgs built
# into it, the release build, the Rust tests, and the pytest suite that
# drives the real binaries over DDS.
#
#   scripts/test.sh                # everything
#   scripts/test.sh -k hardover    # extra arguments go to pytest
#   scripts/test.sh --load         # the same, with the pytest suite run while
#                                  # two busy loops compete for the cores
#   EMA_TEST_LOAD=1 scripts/test.sh  # as --load (two busy loops)
#   EMA_TEST_LOAD=3 scripts/test.sh  # three busy loops
#
# Under --load the live tests must pass as they do on an idle machine: the
# busy loops (one per core of a 2-core machine, at the tests' priority) are
# started just before pytest and always stopped when this script ends,
# whether pytest passes, fails or is interrupted.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

LOAD="${EMA_TEST_LOAD:-0}"
if [[ ! "$LOAD" =~ ^[0-9]+$ ]]; then
    echo "EMA_TEST_LOAD=$LOAD: expected 0 (off), 1 (on: two busy loops) or a number of busy loops" >&2
    exit 2
fi
[[ "$LOAD" == 1 ]] && LOAD=2
PYTEST_ARGS=()
for arg in "$@"; do
    case "$arg" in
        --load) [[ "$LOAD" -gt 0 ]] || LOAD=2 ;;
        *) PYTEST_ARGS+=("$arg") ;;
    esac
done

echo "== set-up (Python venv, ema_msgs)"
bash scripts/setup.sh

echo "== cargo build --release"
cargo build --release --workspace --all-targets

echo "== cargo test (release profile)"
cargo test --release --workspace

LOADERS=()
stop_load() {
    for pid in "${LOADERS[@]}"; do
        kill "$pid" 2>/dev/null || true
    done
    for pid in "${LOADERS[@]}"; do
        wait "$pid" 2>/dev/null || true
    done
    LOADERS=()
}
trap stop_load EXIT
trap 'stop_load; exit 130' INT
trap 'stop_load; exit 143' TERM
if [[ "$LOAD" -gt 0 ]]; then
    for _ in $(seq "$LOAD"); do
        bash -c 'while :; do :; done' &
        LOADERS+=($!)
    done
    echo "== pytest under load: $LOAD busy loops (pids ${LOADERS[*]}) on $(nproc) cores"
else
    echo "== pytest"
fi
export EMA_BAG_EXAMPLES="$ROOT/target/release/examples"
set +e
"$ROOT/.venv/bin/python" -m pytest tests -q -p no:cacheprovider ${PYTEST_ARGS[@]+"${PYTEST_ARGS[@]}"}
rc=$?
set -e
stop_load
if [[ $rc -eq 5 ]]; then
    echo "pytest collected no test" >&2
    exit 1
fi
exit $rc
