#!/bin/sh
# SPDX-License-Identifier: MIT
# run.sh: `make bench`. Runs every bench/bench_*.sh and prints its tables. Benchmarks report;
# they never fail on speed (a benchmark that cannot run prints why and the run goes on).
set -u
cd "$(dirname "$0")/.."
export VELUM_BUILD=${VELUM_BUILD:-build}
echo "velum bench on $(uname -n), $(nproc) cores, $(date -u +%Y-%m-%dT%H:%M:%SZ), commit $(git rev-parse --short HEAD 2>/dev/null || echo none)"
grep -m1 'model name' /proc/cpuinfo | sed 's/.*: /cpu: /'
for b in bench/bench_*.sh; do
    [ -f "$b" ] || continue
    echo
    sh "$b" || echo "($b could not run: exit $?)"
done
exit 0
