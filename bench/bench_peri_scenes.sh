#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_peri_scenes.sh (make bench): the peridynamic scene matrix, bench/peri_scenes.sh, at its
# defaults (160,000 nodes, 200 steps, 3 repetitions, 1 and 2 threads, LAMMPS twins).
exec sh "$(dirname "$0")/peri_scenes.sh"
