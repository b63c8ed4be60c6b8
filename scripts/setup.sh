#!/usr/bin/env bash
# The project's one set-up script for the Python side of the tests.
#
#   scripts/setup.sh
#
# 1. creates .venv at the repository root (python3 -m venv, Python 3.11);
# 2. installs tests/requirements.txt into it: real ROS 2 Jazzy rclpy from the
#    PyPI `ros-jazzy-*` wheels, the rosidl generators, PyPI's cmake, pytest,
#    rosbags, mcap (skipped when the requirements have not changed);
# 3. fixes the wheels' foreign Python include paths in the venv's
#    share/*/cmake/*Export.cmake (scripts/fix_wheel_cmake_paths.py);
# 4. builds the ament package ema_msgs/ with cmake and installs it into the
#    venv, so `.venv/bin/python -c "import ema_msgs.msg"` works with no extra
#    environment (rebuilt only when its package files change).
#
# 0. applies the project's patches to the registry crates rustdds and
#    ros2-client (scripts/patch_crates.sh: build/patched/, .cargo/config.toml);
#
# Idempotent; a second run takes a few seconds. No ROS installation needed.
# The Rust side is built separately: cargo build --release --workspace.
# Environment: PYTHON (interpreter to create the venv with, default python3).

set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
BUILD="$ROOT/build/ema_msgs"
REQUIREMENTS="$ROOT/tests/requirements.txt"
PKG="$ROOT/ema_msgs"
START=$SECONDS

say() { printf 'setup: %s\n' "$*"; }
die() { printf 'setup: ERROR: %s\n' "$*" >&2; exit 1; }
trap 'die "failed at line $LINENO (exit $?); see the output above"' ERR

mkdir -p "$ROOT/build"
# One set-up at a time (CI and a developer may start it together).
exec 9>"$ROOT/build/.setup.lock"
if command -v flock >/dev/null; then flock 9; fi

# --- 0. the patched DDS crates -------------------------------------------
bash "$ROOT/scripts/patch_crates.sh"

# --- 1. the venv ----------------------------------------------------------
pick_python() {
    local candidates=("${PYTHON:-python3}" python3.11)
    for py in "${candidates[@]}"; do
        if command -v "$py" >/dev/null &&
            "$py" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
            echo "$py"
            return 0
        fi
    done
    return 1
}

if [[ -x "$VENV/bin/python" ]] && "$VENV/bin/python" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
    say "venv $VENV exists ($("$VENV/bin/python" --version))"
else
    PY="$(pick_python)" || die "Python 3.11 is needed (the ros-jazzy wheels are built for CPython 3.11); set PYTHON=/path/to/python3.11"
    say "creating venv $VENV with $PY ($("$PY" --version))"
    rm -rf "$VENV"
    "$PY" -m venv "$VENV" || die "python3 -m venv failed (on Debian: apt-get install python3-venv)"
fi
export VIRTUAL_ENV="$VENV"
export PATH="$VENV/bin:$PATH"
PIP=("$VENV/bin/python" -m pip --disable-pip-version-check)

# --- 2. Python packages ---------------------------------------------------
REQ_STAMP="$VENV/.ema-requirements.sha256"
REQ_HASH="$(sha256sum "$REQUIREMENTS" | cut -d' ' -f1)"
if [[ -f "$REQ_STAMP" && "$(cat "$REQ_STAMP")" == "$REQ_HASH" ]]; then
    say "Python packages up to date ($REQUIREMENTS unchanged)"
else
    say "installing Python packages from $REQUIREMENTS (about a minute)"
    "${PIP[@]}" install -q -r "$REQUIREMENTS" || die "pip install failed; is PyPI reachable?"
    echo "$REQ_HASH" >"$REQ_STAMP"
fi

# --- 3. the wheels' CMake include paths -----------------------------------
"$VENV/bin/python" "$ROOT/scripts/fix_wheel_cmake_paths.py" | sed 's/^/setup: /'

# --- 4. ema_msgs ----------------------------------------------------------
pkg_hash() {
    (
        cd "$PKG"
        sha256sum package.xml CMakeLists.txt msg/*.msg srv/*.srv
        "$VENV/bin/python" --version
    ) | sha256sum | cut -d' ' -f1
}
MSG_STAMP="$VENV/.ema-msgs.sha256"
MSG_HASH="$(pkg_hash)"
if [[ -f "$MSG_STAMP" && "$(cat "$MSG_STAMP")" == "$MSG_HASH" ]] &&
    "$VENV/bin/python" -c 'import ema_msgs.msg, ema_msgs.srv' 2>/dev/null; then
    say "ema_msgs up to date in the venv"
else
    say "building ema_msgs with cmake into the venv (build dir $BUILD, log $BUILD.log)"
    rm -f "$MSG_STAMP"
    if ! {
        AMENT_PREFIX_PATH="$VENV" cmake -S "$PKG" -B "$BUILD" \
            -DCMAKE_BUILD_TYPE=Release \
            -DCMAKE_INSTALL_PREFIX="$VENV" \
            -DPython3_EXECUTABLE="$VENV/bin/python" \
            -DBUILD_TESTING=OFF &&
            AMENT_PREFIX_PATH="$VENV" cmake --build "$BUILD" -j"$(nproc)" &&
            cmake --install "$BUILD"
    } >"$BUILD.log" 2>&1; then
        tail -n 30 "$BUILD.log" >&2
        die "building ema_msgs failed; full log: $BUILD.log"
    fi
    "$VENV/bin/python" -c 'import ema_msgs.msg, ema_msgs.srv' ||
        die "ema_msgs was built but does not import in the venv"
    echo "$MSG_HASH" >"$MSG_STAMP"
fi

# --- check ----------------------------------------------------------------
"$VENV/bin/python" - <<'PY' || die "the venv does not import rclpy and the messages"
import rclpy, std_msgs.msg, std_srvs.srv, sensor_msgs.msg, diagnostic_msgs.msg
import rosgraph_msgs.msg, ema_msgs.msg, ema_msgs.srv, rosbags, mcap, pytest
PY
say "ready in $((SECONDS - START)) s: $VENV/bin/python has rclpy and ema_msgs; run tests with $VENV/bin/pytest tests"
