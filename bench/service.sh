#!/bin/sh
# SPDX-License-Identifier: MIT
# service.sh [BUILD ...]: velumd service figures (issues 4 and 20), on loopback, bounded in time.
# For each build directory (default: build), alternated run by run, BENCH_RUNS times (default
# 3): status GETs per second at 64 connections while two jobs run, and durable submissions per
# second at 64 connections (POST /v1/jobs; every 202 is sent after its group's COMMIT is on
# disk: WAL, synchronous=FULL, the spec inside the committed row). Besides wrk's rate and
# latency percentiles it prints velumd's CPU time per accepted submission (utime + stime from
# /proc, which a loaded machine changes much less than the rate) and the submissions per
# write transaction (one fsync each, from /metrics). Then the medians per build. wrk from
# Debian (config/packages/bench.txt). Prints; never fails on speed. The instructions per
# submission, which the machine's load does not change: bench/service_profile.sh; the system
# calls per submission: bench/service_syscalls.sh.
#   sh bench/service.sh                          # this tree's build
#   sh bench/service.sh ../base/build build      # A/B, side by side in the same run
set -u
cd "$(dirname "$0")/.."
SECS=${BENCH_SECONDS:-10}
RUNS=${BENCH_RUNS:-3}
[ $# -gt 0 ] || set -- "${VELUM_BUILD:-build}"
command -v wrk >/dev/null 2>&1 || { echo "service bench: wrk is not installed (apt-get install wrk)"; exit 0; }
T=$(mktemp -d /tmp/velum-bench.XXXXXX)
DPID=""
TICK=$(getconf CLK_TCK)

# Stops the daemon of this run (SIGTERM, then SIGKILL) and the workers it started, by pid: they
# run in their own process groups, whose ids the database records.
. bench/service_common.sh  # stop_daemon, cleanup, $T/post.lua, daemon_base, alternate_runs

cpu_ticks() { # utime + stime of a process, in clock ticks
    sed 's/^.*) //' "/proc/$1/stat" | awk '{print $12 + $13}'
}
metric() { # NAME: a counter of /metrics
    curl -s "$BASE/metrics" | awk -v n="$1" '$1 == n {print $2}'
}
# wrk's "Requests/sec", the 50% and 99% latencies in ms, and the non-2xx count, on one line
wrk_summary() {
    awk '/Requests\/sec/ {r = $2}
         $1 == "50%" {p50 = $2} $1 == "99%" {p99 = $2}
         /Non-2xx/ {bad = $NF}
         function ms(x) { if (x ~ /us$/) return x / 1000; if (x ~ /ms$/) return x + 0;
                          if (x ~ /s$/) return x * 1000; return x }
         END {printf "%s %.2f %.2f %d\n", r, ms(p50), ms(p99), bad}'
}

one_run() { # BUILD RUN: one daemon, both figures; appends a line to $T/results
    b=$1
    data="$T/data-$2"
    rm -rf "$data"
    "$b/bin/velumd" --data "$data" --listen 127.0.0.1:0 --solver "$b/bin/velum-solve" \
        --workers 2 --max-queued 10000000 ${VELUMD_ARGS:-} >"$T/velumd.log" 2>&1 &
    DPID=$!
    BASE=$(daemon_base "$data")
    # two long jobs keep both workers busy while we measure
    ID=$(curl -s -X POST -H 'Content-Type: application/json' \
        --data-binary @tests/api/specs/slow.json "$BASE/v1/jobs" |
        /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
    curl -s -X POST -H 'Content-Type: application/json' \
        --data-binary @tests/api/specs/slow.json "$BASE/v1/jobs" >/dev/null
    sleep 1
    sqlite3 "$data/velum.db" "SELECT worker_pid FROM jobs WHERE worker_pid IS NOT NULL" \
        >"$T/workers" 2>/dev/null
    get=$(wrk -t2 -c64 -d"${SECS}s" --latency "$BASE/v1/jobs/$ID" | wrk_summary)
    c0=$(cpu_ticks "$DPID")
    t0=$(metric velum_db_write_transactions_total)
    o0=$(metric velum_db_write_operations_total)
    post=$(wrk -t2 -c64 -d"${SECS}s" --latency -s "$T/post.lua" "$BASE/v1/jobs" | wrk_summary)
    c1=$(cpu_ticks "$DPID")
    t1=$(metric velum_db_write_transactions_total)
    o1=$(metric velum_db_write_operations_total)
    n=$(sqlite3 "$data/velum.db" "SELECT count(*) FROM jobs" 2>/dev/null)
    stop_daemon
    rm -rf "$data"
    # raw: build run GET/s GETp50 GETp99 GETbad POST/s POSTp50 POSTp99 POSTbad us/sub sub/commit
    echo "$b $2 $get $post $c0 $c1 $t0 $t1 $o0 $o1 $n" | awk -v tick="$TICK" '{
        acc = $17 - 2; ops = $16 - $15; tx = $14 - $13
        us = acc > 0 ? ($12 - $11) / tick * 1e6 / acc : 0
        per = tx > 0 ? ops / tx : 0
        print $1, $2, $3, $4, $5, $6, $7, $8, $9, $10, us, per }' \
        >>"$T/raw"
    tail -n 1 "$T/raw" | awk '{
        printf "%s run %s: GET %.0f/s p99 %.2f ms | POST %.0f/s p50 %.2f ms p99 %.2f ms " \
               "non-202 %d | %.1f us CPU/submission | %.1f submissions/commit\n",
               $1, $2, $3, $5, $7, $8, $9, $10, $11, $12 }'
}

echo "velumd service, loopback, wrk -t2 -c64 -d${SECS}s, two jobs running, $RUNS runs per build"
echo "($(nproc) cores, shared; load average at start: $(cut -d' ' -f1-3 /proc/loadavg))"
alternate_runs "$@"
echo "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "medians of $RUNS runs:"
for b in "$@"; do
    awk -v b="$b" '$1 == b' "$T/raw" | /usr/bin/python3 -c '
import sys, statistics
rows = [l.split() for l in sys.stdin]
f = lambda i: statistics.median(float(r[i]) for r in rows)
print("  %s: GET %.0f/s | POST %.0f/s p50 %.2f ms p99 %.2f ms | %.1f us CPU/submission | "
      "%.1f submissions/commit" % (sys.argv[1], f(2), f(6), f(7), f(8), f(10), f(11)))' "$b"
done
