#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_membrane_fenics.sh: the `make bench` entry (bench/run.sh runs bench_*.sh) of
# bench/membrane_vs_fenics.sh, velum DR against implicit FEniCS (issue 6).
exec sh "$(dirname "$0")/membrane_vs_fenics.sh"
