#!/usr/bin/env bash
# The test command of the README: installs what is missing, starts a
# single-node Slurm for the cluster tests (skipped visibly if it cannot be
# installed), then runs every test of the workspace. Run from the repo root.
set -euo pipefail
cd "$(dirname "$0")/.."

bash ci/setup.sh

slurm_started=0
if [ -x ci/slurm/start.sh ] || [ -f ci/slurm/start.sh ]; then
    if bash ci/slurm/start.sh; then
        slurm_started=1
    fi
fi
cleanup() {
    if [ "$slurm_started" = 1 ] && [ -f ci/slurm/stop.sh ]; then
        bash ci/slurm/stop.sh || true
    fi
}
trap cleanup EXIT

cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace
