#!/usr/bin/env bash
# Installs what building and testing granular-sweep needs on a fresh Debian
# machine, skipping whatever is already there. Safe to run repeatedly.
#   libhdf5-dev  - the system HDF5 that the hdf5-metno crate links against
#                  (its libhdf5.a, which sweep/build.rs links statically, and
#                  the -dev packages of what the archive needs: zlib, libaec)
#   hdf5-tools   - h5dump, for users and for inspecting files
#   h5py (pip)   - an independent reader used by the layout test
set -euo pipefail

need_apt=()
dpkg -s libhdf5-dev >/dev/null 2>&1 || need_apt+=(libhdf5-dev)
command -v h5dump >/dev/null 2>&1 || need_apt+=(hdf5-tools)
command -v pkg-config >/dev/null 2>&1 || need_apt+=(pkg-config)
if [ ${#need_apt[@]} -gt 0 ]; then
    echo "ci/setup.sh: installing ${need_apt[*]}" >&2
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${need_apt[@]}" >/dev/null
fi

if command -v python3 >/dev/null 2>&1 && ! python3 -c "import h5py" >/dev/null 2>&1; then
    echo "ci/setup.sh: installing h5py" >&2
    python3 -m pip install --quiet h5py numpy || echo "ci/setup.sh: h5py unavailable; the h5py layout test will be skipped" >&2
fi
