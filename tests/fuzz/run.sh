#!/bin/sh
# SPDX-License-Identifier: MIT
# run.sh SECONDS [TARGET...]: runs each libFuzzer target of build-fuzz/ for SECONDS from its
# seed corpus (tests/fuzz/corpus/<target>/, read only) plus a working corpus in
# build-fuzz/corpus/<target>/ that keeps what earlier runs found. Crash, leak and timeout
# inputs go to build-fuzz/artifacts/. Prints one line per target: executions, corpus size and
# crashes; exits 1 when any target found something (the input is named), else 0.
# `make fuzz` and tests/fuzz/test_fuzz_smoke.sh call this after building the targets.
set -u
cd "$(dirname "$0")/../.."
secs=${1:-60}
shift
FB=build-fuzz
targets=${*:-$(cd tests/fuzz && ls fuzz_*.c | sed 's/\.c$//')}
mkdir -p "$FB/artifacts"
bad=0
for t in $targets; do
    bin=$FB/$t
    seed=tests/fuzz/corpus/$t
    work=$FB/corpus/$t
    log=$FB/$t.log
    mkdir -p "$work"
    dict=""
    [ -f "tests/fuzz/$t.dict" ] && dict="-dict=tests/fuzz/$t.dict"
    # -rss_limit_mb: the parser needs megabytes, not gigabytes; -timeout: one input, seconds.
    ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
        "$bin" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="$FB/artifacts/$t-" $dict "$work" "$seed" >"$log" 2>&1
    rc=$?
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    corp=$(ls "$work" | wc -l)
    found=$(sed -n 's/.*Test unit written to \(.*\)$/\1/p' "$log" | tr '\n' ' ')
    if [ $rc -ne 0 ] || [ -n "$found" ]; then
        bad=1
        echo "$t: ${runs:-?} executions in ${secs} s, FOUND a failure (rc $rc): ${found:-see $log}"
        grep -m 5 -E 'ERROR|SUMMARY|contract broken|runtime error' "$log" | sed 's/^/    /'
    else
        echo "$t: ${runs:-?} executions in ${secs} s, 0 crashes (working corpus $corp inputs)"
    fi
done
exit $bad
