#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_membrane_ncg.sh: the `make bench` entry (bench/run.sh runs bench_*.sh) of the membrane's
# nonlinear CG (solver.method nonlinear_cg, docs/membrane.md) on bench_membrane.sh's wrinkled
# scenes, to read beside bench_membrane.sh's DR tables: the Lame annulus 16x64 to 128x512 and
# the corner-loaded square 16^2 to 256^2 (DR until the state counts settle, then the CG).
BENCH_METHOD=nonlinear_cg BENCH_SQUARE=${BENCH_SQUARE:-"16,16 32,32 64,64 128,128 256,256"} \
    exec sh "$(dirname "$0")/bench_membrane.sh"
