# SPDX-License-Identifier: MIT
# tests/api/lib.sh: helpers for the black-box API tests (sourced, POSIX sh).
# Each test starts the real velumd on a free loopback port (--listen 127.0.0.1:0; the daemon
# writes the chosen address to DATA/velumd.addr) with a temporary data folder, drives it with
# curl, and on exit kills by PID every daemon and worker it started, then removes the folder.
set -u
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${VELUM_BUILD:-build}
case $BUILD in /*) ;; *) BUILD=$ROOT/$BUILD ;; esac
VELUMD=$BUILD/bin/velumd
SOLVE=$BUILD/bin/velum-solve
SPECS=$ROOT/tests/api/specs
for tool in curl jq h5ls h5dump sha256sum; do
    command -v $tool >/dev/null 2>&1 || { echo "skip: $tool is not installed"; exit 77; }
done
if [ ! -x "$VELUMD" ] || [ ! -x "$SOLVE" ]; then
    echo "velumd or velum-solve is not built under $BUILD (run make)"
    exit 1
fi
TMP=$(mktemp -d /tmp/velum-api.XXXXXX)
PIDS=""
FAILS=0
DPID=""

cleanup() {
    for p in $PIDS; do
        kill -9 "$p" 2>/dev/null
    done
    # workers of a daemon killed here (they run in their own process groups)
    for p in $(cat "$TMP"/worker-pids 2>/dev/null); do
        kill -9 -- "-$p" 2>/dev/null
        kill -9 "$p" 2>/dev/null
    done
    rm -rf "$TMP"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

ok() { echo "ok   $*"; }
fail() { echo "FAIL $*"; FAILS=$((FAILS + 1)); }
check() { # description command...
    d=$1
    shift
    if "$@"; then ok "$d"; else fail "$d"; fi
}

# start_daemon DATA [velumd flags...]: sets DPID, ADDR, BASE.
start_daemon() {
    data=$1
    shift
    mkdir -p "$data"
    rm -f "$data/velumd.addr"
    "$VELUMD" --data "$data" --listen 127.0.0.1:0 --solver "$SOLVE" "$@" >>"$data.log" 2>&1 &
    DPID=$!
    PIDS="$PIDS $DPID"
    i=0
    while [ ! -s "$data/velumd.addr" ]; do
        i=$((i + 1))
        if [ $i -gt 100 ] || ! kill -0 $DPID 2>/dev/null; then
            echo "velumd did not start:"
            cat "$data.log"
            exit 1
        fi
        sleep 0.1
    done
    ADDR=$(cat "$data/velumd.addr")
    BASE="http://$ADDR"
}

# stop_daemon: SIGTERM and wait for the exit status (in $STOP_RC).
stop_daemon() {
    kill -TERM $DPID
    wait $DPID
    STOP_RC=$?
}

# req METHOD PATH [curl args...]: sets CODE; body in $TMP/body, headers in $TMP/hdr.
req() {
    m=$1
    p=$2
    shift 2
    rm -f "$TMP/body" "$TMP/hdr"
    : >"$TMP/body"
    if [ "$m" = HEAD ]; then
        CODE=$(curl -s --path-as-is -o "$TMP/body" -D "$TMP/hdr" -w '%{http_code}' --head "$@" "$BASE$p")
    else
        CODE=$(curl -s --path-as-is -o "$TMP/body" -D "$TMP/hdr" -w '%{http_code}' -X "$m" "$@" "$BASE$p")
    fi
}
hdr() { grep -i "^$1:" "$TMP/hdr" | head -n 1 | cut -d' ' -f2- | tr -d '\r'; }
jf() { jq -r "$1" "$TMP/body"; }
expect() { # description code
    if [ "$CODE" = "$2" ]; then
        ok "$1 -> $CODE"
    else
        fail "$1: got $CODE, expected $2: $(head -c 400 "$TMP/body")"
    fi
}
# expect_problem description code: also checks the RFC 9457 body.
expect_problem() {
    expect "$1" "$2"
    ct=$(hdr Content-Type)
    st=$(jq -r '.status' "$TMP/body" 2>/dev/null)
    ty=$(jq -r '.type' "$TMP/body" 2>/dev/null)
    if [ "$ct" = "application/problem+json" ] && [ "$st" = "$2" ] && [ -n "$ty" ] &&
        [ "$(jq -r '.title | length > 0' "$TMP/body")" = true ]; then
        :
    else
        fail "$1: not an RFC 9457 problem (Content-Type $ct, status $st)"
    fi
}
# submit SPECFILE [curl args...]: POST /v1/jobs; sets CODE and JOB.
submit() {
    f=$1
    shift
    req POST /v1/jobs -H 'Content-Type: application/json' --data-binary "@$f" "$@"
    JOB=$(jq -r '.id // empty' "$TMP/body" 2>/dev/null)
}
# wait_state ID STATE SECONDS: polls until the job is in STATE.
wait_state() {
    n=0
    limit=$(($3 * 10))
    while [ $n -lt $limit ]; do
        s=$(curl -s "$BASE/v1/jobs/$1" | jq -r .state)
        [ "$s" = "$2" ] && return 0
        n=$((n + 1))
        sleep 0.1
    done
    echo "job $1 is $s, not $2, after $3 s"
    return 1
}
# job_field ID JQ: prints a field of the job resource.
job_field() { curl -s "$BASE/v1/jobs/$1" | jq -r "$2"; }
# worker_pid ID: the pid of the job's velum-solve (from the process table); recorded for
# cleanup.
worker_pid() {
    for p in $(pgrep -f "velum-solve .*--job-id $1" 2>/dev/null); do
        echo "$p" >>"$TMP/worker-pids"
        echo "$p"
        return 0
    done
    return 1
}
finish() {
    if [ $FAILS -eq 0 ]; then
        echo "all checks passed"
        exit 0
    fi
    echo "$FAILS check(s) failed"
    exit 1
}
