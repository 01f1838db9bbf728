#!/bin/bash
# Starts a real single-node Slurm (munged, slurmctld, slurmd) for the
# cluster tests of granular-sweep, installing Debian's packages if needed.
#
#   ci/slurm/start.sh            # then: source "$STATE/env"  (exports SLURM_CONF)
#   cargo test -p sweep --test slurm_array
#   ci/slurm/stop.sh
#
# State lives in $SWEEP_SLURM_STATE (default /tmp/granular-sweep-slurm):
#   slurm.conf   generated from ci/slurm/slurm.conf.in
#   env          `export SLURM_CONF=...` (source it)
#   pids         "name pid" of every daemon this script started (stop.sh kills these)
#   available    marker: Slurm is up; holds the path of slurm.conf
#   unavailable  marker: the packages could not be installed; holds the reason
#   log/         daemon logs
# Exit status: 0 when Slurm is up or when it is unavailable (a visible SKIP
# line is printed and the `unavailable` marker written, so tests skip);
# 1 when the packages are there but the daemons do not come up (a real failure).
set -u

STATE=${SWEEP_SLURM_STATE:-/tmp/granular-sweep-slurm}
CTLD_PORT=${SWEEP_SLURM_CTLD_PORT:-6817}
SLURMD_PORT=${SWEEP_SLURM_SLURMD_PORT:-6818}
HERE=$(cd "$(dirname "$0")" && pwd)
CONF=$STATE/slurm.conf

mkdir -p "$STATE"
rm -f "$STATE/unavailable"

skip() {
    echo "SKIP: slurm unavailable ($1)" >&2
    rm -f "$STATE/available"
    echo "$1" >"$STATE/unavailable"
    exit 0
}

alive() { [ -n "${1:-}" ] && kill -0 "$1" 2>/dev/null; }

# Already running (from an earlier start.sh)?
if [ -f "$STATE/available" ] && [ -f "$STATE/pids" ]; then
    all=1
    while read -r name pid; do alive "$pid" || all=0; done <"$STATE/pids"
    if [ "$all" = 1 ] && SLURM_CONF=$CONF sinfo -h >/dev/null 2>&1; then
        echo "slurm: already running (state $STATE)" >&2
        exit 0
    fi
    echo "slurm: stale state in $STATE; restarting" >&2
    "$HERE/stop.sh" >/dev/null 2>&1 || true
fi

# --- packages -----------------------------------------------------------------
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    if [ "$(id -u)" != 0 ]; then
        skip "slurm-wlm/munge not installed and not root"
    fi
    echo "slurm: installing slurm-wlm munge" >&2
    export DEBIAN_FRONTEND=noninteractive
    if ! apt-get install -y --no-install-recommends slurm-wlm munge >"$STATE/apt.log" 2>&1; then
        apt-get update >>"$STATE/apt.log" 2>&1 || true
        apt-get install -y --no-install-recommends slurm-wlm munge >>"$STATE/apt.log" 2>&1 ||
            skip "apt-get install slurm-wlm munge failed: $(tail -n 1 "$STATE/apt.log")"
    fi
    command -v slurmctld >/dev/null || skip "slurmctld not found after install"
fi
if [ "$(id -u)" != 0 ]; then
    skip "the daemons must be started as root"
fi

: >"$STATE/pids"
mkdir -p "$STATE/ctld" "$STATE/spool" "$STATE/log"

fail() {
    echo "slurm: FAILED: $1" >&2
    for f in "$STATE"/log/*.log; do
        [ -f "$f" ] && { echo "--- $f" >&2; tail -n 20 "$f" >&2; }
    done
    "$HERE/stop.sh" >&2 || true
    exit 1
}

# --- munge ----------------------------------------------------------------------
if [ ! -s /etc/munge/munge.key ]; then
    mkdir -p /etc/munge
    if command -v mungekey >/dev/null; then
        mungekey --create --keyfile=/etc/munge/munge.key >/dev/null 2>&1
    fi
    [ -s /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    chown munge:munge /etc/munge/munge.key
    chmod 400 /etc/munge/munge.key
fi
mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
chmod 755 /run/munge
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    echo "slurm: reusing the running munged" >&2
else
    # setpriv execs munged directly, so $! is munged's own PID.
    setpriv --reuid=munge --regid=munge --init-groups /usr/sbin/munged --foreground \
        >"$STATE/log/munged.log" 2>&1 &
    echo "munged $!" >>"$STATE/pids"
    for _ in $(seq 50); do
        munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break
        sleep 0.1
    done
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 || fail "munged did not start"
fi

# --- slurm ----------------------------------------------------------------------
sed -e "s|@STATE@|$STATE|g" -e "s|@CTLD_PORT@|$CTLD_PORT|g" -e "s|@SLURMD_PORT@|$SLURMD_PORT|g" \
    "$HERE/slurm.conf.in" >"$CONF"
export SLURM_CONF=$CONF
echo "export SLURM_CONF=$CONF" >"$STATE/env"

slurmctld -D -f "$CONF" >"$STATE/log/slurmctld.out" 2>&1 &
echo "slurmctld $!" >>"$STATE/pids"
slurmd -D -N localhost -f "$CONF" >"$STATE/log/slurmd.out" 2>&1 &
echo "slurmd $!" >>"$STATE/pids"

# Bounded wait (30 s) for the node to be idle.
state=
for _ in $(seq 150); do
    state=$(sinfo -h -N -n localhost -o %t 2>/dev/null | head -n 1)
    [ "$state" = idle ] && break
    sleep 0.2
done
[ "$state" = idle ] || fail "node localhost not idle after 30 s (state: ${state:-none})"

echo "$CONF" >"$STATE/available"
echo "slurm: up (node localhost idle; SLURM_CONF=$CONF; pids: $(awk '{printf "%s=%s ", $1, $2}' "$STATE/pids"))" >&2
