#!/bin/sh
# SPDX-License-Identifier: MIT
# service_syscalls.sh [BUILD ...]: system calls and CPU time of velumd per durable submission
# (issue 20, target 4). For each build directory (default: build), alternated run by run,
# BENCH_RUNS times (default 3): velumd with two jobs running, a wrk POST burst of
# tests/api/specs/quick.json at 64 connections for BENCH_SECONDS (default 5), with
# `perf stat -p` counting velumd's system calls by kind (the syscalls:sys_enter_* tracepoints)
# and its task-clock. Prints, per run, the rate and, per accepted submission, the CPU time and
# the system calls (all, then each kind above 0.05); then the medians per build. The system
# calls per submission hardly depend on the machine's load, unlike the rate; the
# instructions: bench/service_profile.sh. perf from Debian (linux-perf,
# config/packages/bench.txt); it needs the tracepoints (root, or perf_event_paranoid <= -1).
#   sh bench/service_syscalls.sh ../base/build build
set -u
cd "$(dirname "$0")/.."
SECS=${BENCH_SECONDS:-5}
RUNS=${BENCH_RUNS:-3}
[ $# -gt 0 ] || set -- "${VELUM_BUILD:-build}"
command -v wrk >/dev/null 2>&1 || { echo "service syscalls: wrk is not installed"; exit 0; }
command -v perf >/dev/null 2>&1 || { echo "service syscalls: perf is not installed"; exit 0; }
perf stat -e raw_syscalls:sys_enter -- true >/dev/null 2>&1 ||
    { echo "service syscalls: perf cannot read the syscall tracepoints here"; exit 0; }
T=$(mktemp -d /tmp/velum-sysc.XXXXXX)
DPID=""
KINDS="epoll_ctl epoll_wait write read recvfrom sendmsg sendto pwrite64 pread64 fdatasync futex
    poll mprotect brk madvise getrandom"
EV="task-clock,raw_syscalls:sys_enter"
for k in $KINDS; do EV="$EV,syscalls:sys_enter_$k"; done

. bench/service_common.sh  # stop_daemon, cleanup, $T/post.lua, daemon_base, alternate_runs

jobs_count() { sqlite3 "$1/velum.db" "SELECT count(*) FROM jobs" 2>/dev/null; }

one_run() { # BUILD RUN: appends "build run load rate p99 us/sub all/sub kind=n ..." to $T/raw
    b=$1
    data="$T/data-$2"
    rm -rf "$data"
    "$b/bin/velumd" --data "$data" --listen 127.0.0.1:0 --solver "$b/bin/velum-solve" \
        --workers 2 --max-queued 10000000 >"$T/velumd.log" 2>&1 &
    DPID=$!
    base=$(daemon_base "$data")
    for k in 1 2; do
        curl -s -X POST -H 'Content-Type: application/json' \
            --data-binary @tests/api/specs/slow.json "$base/v1/jobs" >/dev/null
    done
    sleep 1
    sqlite3 "$data/velum.db" "SELECT worker_pid FROM jobs WHERE worker_pid IS NOT NULL" \
        >"$T/workers" 2>/dev/null
    n0=$(jobs_count "$data")
    perf stat -x, -e "$EV" -p "$DPID" -o "$T/perf" &
    ppid=$!
    sleep 0.2
    load=$(cut -d' ' -f1 /proc/loadavg)
    wrk -t2 -c64 -d"${SECS}s" --latency -s "$T/post.lua" "$base/v1/jobs" >"$T/wrk"
    kill -INT "$ppid"
    wait "$ppid"
    n=$(($(jobs_count "$data") - n0))
    stop_daemon
    rm -rf "$data"
    rate=$(awk '/Requests\/sec/ {print $2}' "$T/wrk")
    p99=$(awk '$1 == "99%" {print $2}' "$T/wrk")
    awk -F, -v n="$n" -v head="$b $2 $load $rate $p99" '
        /^[0-9]/ { name = $3; sub(/^syscalls:sys_enter_/, "", name)
                   if (name == "task-clock") us = $1 * 1000 / n
                   else if (name == "raw_syscalls:sys_enter") all = $1 / n
                   else if ($1 / n >= 0.05) kinds = kinds sprintf(" %s=%.2f", name, $1 / n) }
        END { printf "%s %.1f %.2f%s\n", head, us, all, kinds }' "$T/perf" >>"$T/raw"
    tail -n 1 "$T/raw" | awk '{
        printf "%s run %s (load %s): POST %.0f/s p99 %s | %s us CPU, %s system calls per " \
               "submission:", $1, $2, $3, $4, $5, $6, $7
        for (i = 8; i <= NF; i++) printf " %s", $i
        printf "\n" }'
}

echo "velumd system calls per submission: wrk -t2 -c64 -d${SECS}s POST, two jobs running," \
    "$RUNS runs per build ($(nproc) cores, shared)"
alternate_runs "$@"
echo "medians of $RUNS runs:"
for b in "$@"; do
    awk -v b="$b" '$1 == b' "$T/raw" | /usr/bin/python3 -c '
import sys, statistics
rows = [l.split() for l in sys.stdin]
med = lambda xs: statistics.median(xs)
kinds = {}
for r in rows:
    for kv in r[7:]:
        k, v = kv.split("=")
        kinds.setdefault(k, []).append(float(v))
print("  %s: POST %.0f/s | %.1f us CPU | %.2f system calls per submission: %s" % (
    sys.argv[1], med(float(r[3]) for r in rows), med(float(r[5]) for r in rows),
    med(float(r[6]) for r in rows),
    " ".join("%s %.2f" % (k, med(v + [0.0] * (len(rows) - len(v)))) for k, v in kinds.items())))
' "$b"
done
