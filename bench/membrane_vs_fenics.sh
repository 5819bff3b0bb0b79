#!/bin/sh
# SPDX-License-Identifier: MIT
# membrane_vs_fenics.sh (issue 6): velum's dynamic relaxation against implicit FEniCS (Newton +
# MUMPS, P1 and P2) on Hencky's disk and the inflation of a neo-Hookean disk, both codes in one
# run, one after the other; prints both work-precision tables and the ratio of wall times at
# equal error (bench/membrane_vs_fenics.py says how). Installs Debian's python3-dolfin when
# missing (as root); without it, velum rows only. Never fails on speed. About 4 minutes;
# BENCH_QUICK=1 skips the largest grids (about 2 minutes).
set -u
cd "$(dirname "$0")/.."
if ! /usr/bin/python3 -c "import dolfin" 2>/dev/null; then
    if [ "$(id -u)" = 0 ]; then
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-dolfin python3-scipy libopenblas0-pthread >/dev/null 2>&1
    fi
fi
if ! /usr/bin/python3 -c "import dolfin" 2>/dev/null; then
    echo "membrane vs FEniCS: python3-dolfin is not installed (apt-get install python3-dolfin); velum rows only"
fi
exec /usr/bin/python3 bench/membrane_vs_fenics.py
