#!/usr/bin/env bash
# Benchmark table of the README: collisions per second (set-up excluded) and
# memory per particle for elastic and inelastic (r = 0.1, delta = 1e-4)
# hard spheres and disks at phi = 0.2, and rough particles. Prints Markdown.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p sweep >/dev/null 2>&1
S="${CARGO_TARGET_DIR:-target}/release/sweep" # where cargo put it
# Each row is run REPS times (default 3) and reports the fastest run and the
# range: this VM's speed drifts by up to 40% with the host's load, and the
# best of a few runs is the least disturbed.
REPS=${REPS:-3}
row() { # dim n r delta collisions [beta]
    local extra=""
    [ -n "${6:-}" ] && extra="--beta $6"
    for _ in $(seq "$REPS"); do
        $S bench --dim "$1" --n "$2" --phi 0.2 --r "$3" --delta "$4" --collisions "$5" $extra --json
    done | python3 ci/bench_row.py
}
echo "| dim | N | r | law | collisions/s (best of $REPS) | range | bytes/particle (peak RSS / N) | above baseline | state bytes/particle | set-up (s) |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for dim in 3 2; do
    for n in 10000 100000 1000000; do
        c=3000000; [ "$n" = 1000000 ] && c=5000000
        row $dim $n 1.0 0 $c
        row $dim $n 0.1 0.0001 $c
    done
done
row 3 100000 1.0 0 3000000 0.5
row 2 100000 1.0 0 3000000 0.5
row 3 8000000 1.0 0 5000000
