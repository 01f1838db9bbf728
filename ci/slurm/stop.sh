#!/bin/bash
# Stops the daemons ci/slurm/start.sh started, by the PIDs it recorded
# (never by name: other Slurm or munge instances on the machine are left alone).
set -u
STATE=${SWEEP_SLURM_STATE:-/tmp/granular-sweep-slurm}
[ -f "$STATE/pids" ] || { echo "slurm: nothing to stop ($STATE/pids missing)" >&2; exit 0; }

# Reverse start order: slurmd, slurmctld, munged.
pids=$(tac "$STATE/pids")
while read -r name pid; do
    [ -n "$pid" ] || continue
    if kill -0 "$pid" 2>/dev/null; then
        kill -TERM "$pid" 2>/dev/null
        for _ in $(seq 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        if kill -0 "$pid" 2>/dev/null; then
            kill -KILL "$pid" 2>/dev/null
        fi
        echo "slurm: stopped $name (pid $pid)" >&2
    fi
done <<<"$pids"
rm -f "$STATE/pids" "$STATE/available"
