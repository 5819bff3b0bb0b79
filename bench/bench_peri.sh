#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_peri.sh (make bench): the peridynamic tables of bench/peri_vs_lammps.sh (velum vs LAMMPS
# PERI, 1 and 2 threads, the memory roof, memory per node, family building against size).
cd "$(dirname "$0")/.."
sh bench/peri_vs_lammps.sh
