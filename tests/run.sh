#!/bin/sh
# SPDX-License-Identifier: MIT
# run.sh: the test runner behind `make test` (and `make check` with --unit-only).
# Every test is a program or script under tests/ that exits 0 on success, 77 when it skips
# (with its reason on its last output line), anything else on failure. The runner prints one line
# per test and ends with "N passed, N failed" (and skips, when any).
# Under CI=true (as .ci/run and CI run it) a skip is a failure: it is printed as
# "FAIL  name: skipped under CI=true: reason" and named in the "failed:" line, so that nothing a
# test needs can be missing from the project's own install steps without the run going red.
set -u
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
export VELUM_BUILD=$BUILD
unit_only=0
[ "${1:-}" = "--unit-only" ] && unit_only=1
pass=0; fail=0; skip=0; failed=""
logdir=$BUILD/test-logs
rm -rf "$logdir"; mkdir -p "$logdir"

run_one() { # name command...
    name=$1; shift
    log=$logdir/$(echo "$name" | tr '/ ' '__').log
    t0=$(date +%s.%N)
    "$@" >"$log" 2>&1
    rc=$?
    t1=$(date +%s.%N)
    dt=$(echo "$t1 $t0" | awk '{printf "%.1f", $1-$2}')
    if [ $rc -eq 0 ]; then
        pass=$((pass+1)); echo "PASS  $name (${dt}s)"
    elif [ $rc -eq 77 ] && [ "${CI:-}" = true ]; then
        fail=$((fail+1)); failed="$failed $name"
        echo "FAIL  $name: skipped under CI=true: $(tail -n 1 "$log")"
    elif [ $rc -eq 77 ]; then
        skip=$((skip+1)); echo "SKIP  $name: $(tail -n 1 "$log")"
    else
        fail=$((fail+1)); failed="$failed $name"
        echo "FAIL  $name (rc $rc, ${dt}s)"; tail -n 25 "$log" | sed 's/^/      /'
    fi
}

for t in "$BUILD"/tests/test_*; do
    [ -x "$t" ] || continue
    run_one "unit/$(basename "$t")" "$t"
done
if [ $unit_only -eq 0 ]; then
    for dir in specs verification stability api fuzz examples; do
        for t in tests/$dir/test_*.sh tests/$dir/test_*.py; do
            [ -f "$t" ] || continue
            case "$t" in
                *.py) run_one "$dir/$(basename "$t")" /usr/bin/python3 "$t" ;;
                *) run_one "$dir/$(basename "$t")" sh "$t" ;;
            esac
        done
    done
fi
[ -n "$failed" ] && echo "failed:$failed"
if [ $skip -gt 0 ]; then
    echo "$pass passed, $fail failed, $skip skipped"
else
    echo "$pass passed, $fail failed"
fi
[ $fail -eq 0 ]
