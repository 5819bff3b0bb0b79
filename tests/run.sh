#!/bin/sh
# SPDX-License-Identifier: MIT
# run.sh: the test runner behind `make test` (and `make check` with --unit-only).
# Every test is a program or script under tests/ that exits 0 on success, 77 when it skips
# (with its reason on its last output line), anything else on failure. The runner prints one line
# per test as it ends and finishes with "N passed, N failed" (and skips, when any).
# Under CI=true (as .ci/run and CI run it) a skip is a failure: it is printed as
# "FAIL  name: skipped under CI=true: reason" and named in the "failed:" line, so that nothing a
# test needs can be missing from the project's own install steps without the run going red.
# Tests run VELUM_TEST_JOBS at a time (default: the number of cores, at most 2): most of them
# wait on a daemon or run one solver thread, and each keeps its files in its own temporary
# directory and its daemon on a port of its own, so two lanes halve the wall time on two cores.
set -u
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
export VELUM_BUILD=$BUILD
unit_only=0
[ "${1:-}" = "--unit-only" ] && unit_only=1
cores=$(nproc 2>/dev/null || echo 1)
[ "$cores" -gt 2 ] && cores=2
jobs=${VELUM_TEST_JOBS:-$cores}
logdir=$BUILD/test-logs
rm -rf "$logdir"; mkdir -p "$logdir/queue"
list=$logdir/queue/list

# The list: one "name kind path" line per test, in the order they are taken.
: >"$list"
for t in "$BUILD"/tests/test_*; do
    [ -x "$t" ] && echo "unit/$(basename "$t") bin $t" >>"$list"
done
if [ $unit_only -eq 0 ]; then
    for dir in specs verification stability api fuzz examples; do
        for t in tests/$dir/test_*.sh tests/$dir/test_*.py; do
            [ -f "$t" ] || continue
            case "$t" in
                *.py) echo "$dir/$(basename "$t") py $t" >>"$list" ;;
                *) echo "$dir/$(basename "$t") sh $t" >>"$list" ;;
            esac
        done
    done
fi

# The longest tests start first, longest first (by their CPU times in the lines below), so that
# the lanes end together instead of one lane running a long test alone at the end (their order
# in the list is otherwise by directory and name).
first="api/test_openapi_proxy.sh api/test_api_resume.sh verification/test_peri_bending_wrinkle.py
verification/test_checkpoint_resume.py fuzz/test_fuzz_smoke.sh
verification/test_peri_clamp_partial.py stability/test_fault_queue.py examples/test_examples.py
verification/test_xdmf_paraview.py"
: >"$list.first"
for f in $first; do
    grep "^$f " "$list" >>"$list.first"
done
grep -v -F -f "$list.first" "$list" >>"$list.first"
mv "$list.first" "$list"

run_one() { # index name kind path: runs the test, prints its line, leaves its outcome in res.I
    i=$1; name=$2; kind=$3; path=$4
    log=$logdir/$(echo "$name" | tr '/ ' '__').log
    t0=$(date +%s.%N)
    times >"$log.cpu" # the lane's children's CPU so far (second line), the test's is the rise
    case $kind in
        py) /usr/bin/python3 "$path" </dev/null >"$log" 2>&1 ;;
        sh) sh "$path" </dev/null >"$log" 2>&1 ;;
        *) "$path" </dev/null >"$log" 2>&1 ;;
    esac
    rc=$?
    t1=$(date +%s.%N)
    dt=$(echo "$t1 $t0" | awk '{printf "%.1f", $1-$2}')
    times >>"$log.cpu"
    cpu=$(awk 'NR % 2 == 0 { gsub(/[ms]/, " "); c[NR] = $1 * 60 + $2 + $3 * 60 + $4 }
               END { printf "%.1f", c[4] - c[2] }' "$log.cpu")
    if [ $rc -eq 0 ]; then
        out=pass; line="PASS  $name (${dt}s, cpu ${cpu}s)"
    elif [ $rc -eq 77 ] && [ "${CI:-}" = true ]; then
        out=fail; line="FAIL  $name: skipped under CI=true: $(tail -n 1 "$log")"
    elif [ $rc -eq 77 ]; then
        out=skip; line="SKIP  $name: $(tail -n 1 "$log")"
    else
        out=fail
        line="FAIL  $name (rc $rc, ${dt}s, cpu ${cpu}s)
$(tail -n 25 "$log" | sed 's/^/      /')"
    fi
    echo "$out $name $cpu" >"$logdir/queue/res.$i"
    echo "$line"
}

lane() { # takes the next unclaimed test (mkdir is atomic) until the list is done
    i=0
    while read -r name kind path; do
        i=$((i+1))
        mkdir "$logdir/queue/claim.$i" 2>/dev/null || continue
        run_one "$i" "$name" "$kind" "$path"
    done <"$list"
}

n=1
while [ $n -lt "$jobs" ]; do
    lane &
    n=$((n+1))
done
lane
wait

pass=0; fail=0; skip=0; failed=""; cpus=""
total=$(wc -l <"$list")
i=1
while [ $i -le "$total" ]; do
    if [ -f "$logdir/queue/res.$i" ]; then
        read -r out name cpu <"$logdir/queue/res.$i"
        cpus="$cpus $cpu"
    else
        out=fail; name="(test $i ended without an outcome)"
    fi
    case $out in
        pass) pass=$((pass+1)) ;;
        skip) skip=$((skip+1)) ;;
        *) fail=$((fail+1)); failed="$failed $name" ;;
    esac
    i=$((i+1))
done
echo "$cpus" | awk '{ for (i = 1; i <= NF; i++) s += $i; printf "CPU time of the tests: %.1f s\n", s }'
[ -n "$failed" ] && echo "failed:$failed"
if [ $skip -gt 0 ]; then
    echo "$pass passed, $fail failed, $skip skipped"
else
    echo "$pass passed, $fail failed"
fi
[ $fail -eq 0 ]
