#!/usr/bin/env bash
# The main job of the README: a small 2D free-cooling sweep (about a minute
# on 2 cores) and its picture of T(t). Installs what is missing first.
set -euo pipefail
cd "$(dirname "$0")/.."

bash ci/setup.sh
cargo build --release -p sweep
./target/release/sweep run manifests/quickstart.json
./target/release/sweep plot results/quickstart/quickstart.h5 --observable T
echo "figure: results/quickstart/quickstart_T.png (and .svg)"
