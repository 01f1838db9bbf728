#!/usr/bin/env bash
# The main job of the README: a small 2D free-cooling sweep (about a minute
# on 2 cores) and its picture of T(t). Installs what is missing first.
# Arguments go to `sweep run` (e.g. `--jobs 1`, `--plain`).
set -euo pipefail
cd "$(dirname "$0")/.."

bash ci/setup.sh
cargo build --release -p sweep
# Where cargo put it: CARGO_TARGET_DIR when set (./target/release/sweep is
# then missing, or an older build).
S="${CARGO_TARGET_DIR:-target}/release/sweep"
"$S" run manifests/quickstart.json "$@"
"$S" plot results/quickstart/quickstart.h5 --observable T
echo "figure: results/quickstart/quickstart_T.png (and .svg)"
