#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_membrane_ncg.sh: the `make bench` entry (bench/run.sh runs bench_*.sh) of the membrane's
# nonlinear CG (solver.method nonlinear_cg, docs/membrane.md) on bench_membrane.sh's wrinkled
# scenes, to read beside bench_membrane.sh's DR tables: the Lame annulus 16x64 to 128x512 and
# the corner-loaded square 32^2 to 128^2 (at 128^2 it hands over to DR; 256^2 is left out).
BENCH_METHOD=nonlinear_cg BENCH_SQUARE=${BENCH_SQUARE:-"32,32 64,64 128,128"} \
    exec sh "$(dirname "$0")/bench_membrane.sh"
