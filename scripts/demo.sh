#!/usr/bin/env bash
# Main demo on the embedded default configuration: builds the release
# binaries and runs the MODEL.md §7.3 failure transient (control hardover at
# +0.14 rad under -100 N m + harmonics, BEMF damper fitted), printing its
# figures and writing out/transient.png and out/transient.csv.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
cargo build --release -p ema_twin
mkdir -p out
./target/release/ema_twin transient --plot out/transient.png --csv out/transient.csv "$@"
echo "wrote out/transient.png and out/transient.csv"
