#!/bin/sh
# SPDX-License-Identifier: MIT
# service.sh: velumd service figures (issue 4), on loopback, bounded in time: status GETs per
# second with latency percentiles at 64 connections while two jobs run, and durable submissions
# per second (every 202 is on disk). wrk from Debian. Prints; never fails on speed.
set -u
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
SECS=${BENCH_SECONDS:-10}
command -v wrk >/dev/null 2>&1 || { echo "service bench: wrk is not installed (apt-get install wrk)"; exit 0; }
T=$(mktemp -d /tmp/velum-bench.XXXXXX)
DPID=""
cleanup() {
    [ -n "$DPID" ] && kill -TERM "$DPID" 2>/dev/null && sleep 1 && kill -9 "$DPID" 2>/dev/null
    # the two long jobs' workers run in their own process groups: stop them too
    pkill -9 -f "$T/data/jobs" 2>/dev/null
    rm -rf "$T"
}
trap cleanup EXIT
"$BUILD/bin/velumd" --data "$T/data" --listen 127.0.0.1:0 --solver "$BUILD/bin/velum-solve" \
    --workers 2 --max-queued 1000000 ${VELUMD_ARGS:-} >"$T/velumd.log" 2>&1 &
DPID=$!
i=0
while [ ! -s "$T/data/velumd.addr" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
BASE="http://$(cat "$T/data/velumd.addr")"
post() {
    curl -s -X POST -H 'Content-Type: application/json' --data-binary @"$1" "$BASE/v1/jobs"
}
# two long jobs keep both workers busy while we measure
ID=$(post tests/api/specs/slow.json | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
post tests/api/specs/slow.json >/dev/null
sleep 1
echo "velumd service, loopback, wrk -t2 -c64 -d${SECS}s, two jobs running ($(nproc) cores shared with them)"
echo "status GETs (GET /v1/jobs/ID):"
wrk -t2 -c64 -d"${SECS}s" --latency "$BASE/v1/jobs/$ID" | sed -n '/Latency Distribution/,/Requests\/sec/p;/Requests\/sec/p' | sed 's/^/  /' | uniq
cat > "$T/post.lua" <<LUA
local f = io.open("tests/api/specs/quick.json", "r")
wrk.body = f:read("*a")
f:close()
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
LUA
echo "durable submissions (POST /v1/jobs, 202 after the commit is on disk):"
wrk -t2 -c64 -d"${SECS}s" --latency -s "$T/post.lua" "$BASE/v1/jobs" | sed -n '/Latency Distribution/,/Requests\/sec/p' | sed 's/^/  /' | uniq
n=$(curl -s "$BASE/v1/service-info" | /usr/bin/python3 -c 'import json,sys; d=json.load(sys.stdin); print(sum(d.get("counts", d.get("jobs", {})).values()) if isinstance(d.get("counts", d.get("jobs")), dict) else "?")' 2>/dev/null)
echo "jobs recorded after the run: $n"
