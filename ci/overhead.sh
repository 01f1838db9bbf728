#!/usr/bin/env bash
# Time outside the engine on a sweep of 200 tiny jobs (2D free cooling, about
# 1.5 ms of engine CPU each; T_MAX=60 makes them about 1 ms), as `sweep run`
# reports it in its summary line:
#   CPU share  = 1 - (engine CPU of the jobs' threads) / (CPU of the whole process)
#   wall share = 1 - (engine wall time of the jobs) / (workers x wall time from main)
# Runs RUNS times into fresh directories and prints every run and the medians.
# The CPU share does not depend on other load; the wall share does (measure on
# an idle machine). Usage: [T_MAX=200] bash ci/overhead.sh [RUNS] [--jobs N]
#
# Creating files on ext4 is several times slower for about half a minute
# after many files were deleted nearby (inode allocation skips recently
# deleted inodes): the writer's CPU time, printed per run, shows it. This
# script deletes its runs only at the end; leave a minute between two calls.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-9}
shift || true
cargo build --release -p sweep >/dev/null 2>&1
S="$(cd "${CARGO_TARGET_DIR:-target}" && pwd)/release/sweep" # where cargo put it
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/tiny200.json" <<EOF
{
  "name": "tiny200", "scene": "free_cooling", "dim": 2, "L": [20, 24], "phi": 0.15,
  "r": [0.9, 0.7], "delta": 1e-4, "t_max": ${T_MAX:-200}, "samples": 20, "seeds": 50
}
EOF
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
for i in $(seq "$runs"); do
    # A fresh directory each time, none deleted in between (deleting many
    # files just before makes ext4's inode allocation slower).
    SWEEP_TIMING=1 "$S" run "$tmp/tiny200.json" --out "$tmp/out$i" --plain "$@" 2>&1 |
        grep -E "outside the engine|writer thread CPU" | tr '\n' ' '
    echo
done | python3 -c '
import re, statistics, sys
cpu, wall, per_job = [], [], []
for line in sys.stdin:
    m = re.search(r"([\d.]+)% of the CPU time \(([\d.]+) of ([\d.]+) s.*?([\d.]+)% of the workers. wall time", line)
    wr = re.search(r"writer thread CPU ([\d.]+) s", line)
    if not m:
        continue
    c, out, total, w = (float(x) for x in m.groups())
    cpu.append(c); wall.append(w); per_job.append(1e3 * (total - out) / 200)
    writer = f", writer {1e3 * float(wr.group(1)):4.1f} ms" if wr else ""
    print(f"  CPU outside {c:5.1f}% ({1e3 * out:5.1f} ms of {1e3 * total:6.1f} ms{writer}), wall outside {w:5.1f}%, engine {per_job[-1]:.2f} ms CPU per job")
print(f"median of {len(cpu)}: CPU outside {statistics.median(cpu):.1f}%, wall outside {statistics.median(wall):.1f}%, "
      f"engine {statistics.median(per_job):.2f} ms CPU per job")
'
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
