# SPDX-License-Identifier: MIT
# tests/api/lib.sh: helpers for the black-box API tests (sourced, POSIX sh).
# Each test starts the real velumd on a free loopback port (--listen 127.0.0.1:0; the daemon
# writes the chosen address to DATA/velumd.addr) with a temporary data folder, drives it with
# curl, and on exit kills by PID every daemon and worker it started, then removes the folder.
# With VELUM_PROXY=1 (tests/api/test_openapi_proxy.sh) every daemon gets Prism, the validating
# proxy from npm, in front of it: BASE is then the proxy, which checks every request and answer
# against docs/openapi.json and logs each violation to $VELUM_PROXY_LOG; DBASE is always the
# daemon itself.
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
    DBASE=$BASE
    [ -n "${VELUM_PROXY:-}" ] && start_proxy
}

# start_proxy: Prism in front of the daemon at DBASE (replacing the one of an earlier daemon),
# checking against $PROXY_DOC (default docs/openapi.json); sets BASE to it.
PROXY_PID=""
start_proxy() {
    if [ -n "$PROXY_PID" ]; then
        proxy_settle
        kill "$PROXY_PID" 2>/dev/null
    fi
    # Prism's validator (ajv) refuses to compile a second schema that embeds the same $id
    # ("resolves to more than one schema") and then skips that check without a word; the job
    # spec has an $id and is in several schemas (request bodies, Job.spec). So Prism reads a
    # copy of the document whose schemas/job-spec.json has no $id, otherwise the same.
    doc=${PROXY_DOC:-$ROOT/docs/openapi.json}
    pdir=$TMP/proxy-doc.$(echo "$doc" | cksum | cut -d' ' -f1)
    if [ ! -f "$pdir/openapi.json" ]; then
        mkdir -p "$pdir/schemas"
        cp "$doc" "$pdir/openapi.json"
        jq 'del(."$id")' "$ROOT/solver/scene/job-spec.schema.json" >"$pdir/schemas/job-spec.json"
    fi
    port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
    "$ROOT/node_modules/.bin/prism" proxy --cors=false --errors=false -h 127.0.0.1 -p "$port" \
        "$pdir/openapi.json" "$DBASE" >>"${VELUM_PROXY_LOG:-$TMP/prism.log}" 2>&1 &
    PROXY_PID=$!
    PIDS="$PIDS $PROXY_PID"
    i=0
    until curl -s -o /dev/null "http://127.0.0.1:$port/health"; do
        i=$((i + 1))
        if [ $i -gt 300 ] || ! kill -0 $PROXY_PID 2>/dev/null; then
            echo "prism did not start:"
            tail -n 20 "${VELUM_PROXY_LOG:-$TMP/prism.log}"
            exit 1
        fi
        sleep 0.1
    done
    BASE="http://127.0.0.1:$port"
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
    base=$BASE
    if [ -n "${VELUM_PROXY:-}" ]; then
        proxy_route "$m" "$p" "$@"
        echo "$PROXY_ROUTE${PROXY_WHY:+: $PROXY_WHY}" >>"$TMP/proxy-routes"
        [ "$PROXY_ROUTE" = direct ] && base=$DBASE
        if [ "$PROXY_ROUTE" = both ]; then
            if [ "$m" = HEAD ]; then
                curl -s --path-as-is -o /dev/null --head "$@" "$BASE$p"
            else
                curl -s --path-as-is -o /dev/null -X "$m" "$@" "$BASE$p"
            fi
            base=$DBASE
        fi
    fi
    if [ "$m" = HEAD ]; then
        CODE=$(curl -s --path-as-is -o "$TMP/body" -D "$TMP/hdr" -w '%{http_code}' --head "$@" "$base$p")
    else
        CODE=$(curl -s --path-as-is -o "$TMP/body" -D "$TMP/hdr" -w '%{http_code}' -X "$m" "$@" "$base$p")
    fi
}

# proxy_route METHOD PATH [curl args...]: how req sends a request under VELUM_PROXY, in
# PROXY_ROUTE: "prism" (through the proxy, which checks request and answer); "both" (a GET of a
# file, or with Range, or a HEAD: through the proxy to check it, and again to the daemon for the
# bytes and headers, since Prism passes bodies on as text, so that binary and partial bodies
# would not survive, and answers a HEAD without Content-Length); "direct"
# (to the daemon only, PROXY_WHY says why) for what Prism would change on its way: a HEAD of a
# JSON resource (Prism reads the empty body as JSON), a path with dot segments, escapes or
# doubled slashes (Prism normalizes it), an Authorization scheme spelled other than "Bearer"
# (Prism compares it case-sensitively, RFC 9110 and velumd do not), a body that JavaScript's JSON.parse/stringify would
# change (tests/api/js_json.py: Prism re-serializes JSON bodies), and a body whose bytes the
# test checks (the test says so with `direct`).
PROXY_DIRECT=""
proxy_route() {
    PROXY_ROUTE=direct
    PROXY_WHY=""
    if [ -n "$PROXY_DIRECT" ]; then
        PROXY_WHY="the test checks the bytes sent"
        return
    fi
    if [ "$1" = HEAD ]; then
        case $2 in
        / | /ui/* | /metrics | */log | */result | *.txt | *.h5 | *.xdmf | *.svg)
            PROXY_ROUTE=both
            return
            ;;
        *)
            PROXY_WHY="HEAD of a JSON resource"
            return
            ;;
        esac
    fi
    case $2 in
    *//* | */./* | */. | */../* | */.. | *%* | *\\*)
        PROXY_WHY="path Prism would normalize"
        return
        ;;
    esac
    pm=$1 pp=$2
    shift 2
    prev="" body="" range=""
    for a in "$@"; do
        case $prev in
        --data-binary | --data | -d) body=$a ;;
        -H)
            case $a in
            [Rr]ange:*) range=1 ;;
            [Aa]uthorization:\ Bearer\ *) ;;
            [Aa]uthorization:*)
                PROXY_WHY="auth scheme not spelled Bearer"
                return
                ;;
            esac
            ;;
        esac
        prev=$a
    done
    if [ -n "$body" ]; then
        case $body in
        @*) bf=${body#@} ;;
        *) bf=$TMP/proxy-body && printf '%s' "$body" >"$bf" ;;
        esac
        if ! why=$(/usr/bin/python3 "$ROOT/tests/api/js_json.py" "$bf"); then
            PROXY_WHY="body $why"
            return
        fi
    fi
    PROXY_ROUTE=prism
    [ "$pm" = GET ] || return 0
    case $pp in
    */files/* | */result | */report | */log) PROXY_ROUTE=both ;;
    esac
    [ -n "$range" ] && PROXY_ROUTE=both
    return 0
}
# proxy_settle: waits until Prism's log has stopped growing (it logs the violations of an
# exchange after answering it, asynchronously), at most 5 s.
proxy_settle() {
    pl=${VELUM_PROXY_LOG:-$TMP/prism.log}
    last=-1
    i=0
    while [ $i -lt 25 ]; do
        now=$(stat -c %s "$pl" 2>/dev/null || echo 0)
        [ "$now" = "$last" ] && return 0
        last=$now
        i=$((i + 1))
        sleep 0.2
    done
}
# direct CMD...: runs a req or submit whose sent bytes the test checks straight to the daemon.
direct() {
    PROXY_DIRECT=1
    "$@"
    PROXY_DIRECT=""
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
# submit_refused SPECFILE...: submits each corpus spec, which must be refused with a 422 that
# names every pointer of its .expect file with a message; sets N_REFUSED to how many were tried.
submit_refused() {
    N_REFUSED=0
    for f in "$@"; do
        name=$(basename "$f" .json)
        submit "$f"
        expect_problem "$name" 422
        while read -r ptr; do
            got=$(jq --arg p "$ptr" '[.errors[] | select(.pointer == $p and (.message | length) > 0)] | length' "$TMP/body")
            check "$name names $ptr" [ "$got" -ge 1 ]
        done <"${f%.json}.expect"
        N_REFUSED=$((N_REFUSED + 1))
    done
}
# wait_state ID STATE SECONDS: polls until the job is in STATE.
wait_state() { wait_field "$1" .state "$2" "$3"; }
# job_field ID JQ: prints a field of the job resource.
job_field() { curl -s "$BASE/v1/jobs/$1" | jq -r "$2"; }
# wait_field ID JQ VALUE SECONDS: polls (SECONDS x 10 looks, 0.1 s apart) until job_field ID JQ
# prints VALUE.
wait_field() {
    wf_n=0
    while [ $wf_n -lt $(($4 * 10)) ]; do
        wf_v=$(job_field "$1" "$2")
        [ "$wf_v" = "$3" ] && return 0
        wf_n=$((wf_n + 1))
        sleep 0.1
    done
    echo "job $1: $2 is $wf_v, not $3, after $4 s"
    return 1
}
# worker_pid ID: the pid of the job's velum-solve (from the process table); recorded for
# cleanup. The job is "running" from its claim, before the worker has exec'd velum-solve, so
# this looks for up to 10 s.
worker_pid() {
    wp_n=0
    while [ $wp_n -lt 100 ]; do
        for p in $(pgrep -f "velum-solve .*--job-id $1" 2>/dev/null); do
            echo "$p" >>"$TMP/worker-pids"
            echo "$p"
            return 0
        done
        wp_n=$((wp_n + 1))
        sleep 0.1
    done
    return 1
}
finish() {
    [ -n "$PROXY_PID" ] && proxy_settle
    if [ -n "${VELUM_PROXY:-}" ] && [ -f "$TMP/proxy-routes" ]; then
        echo "proxy: requests of req by route:"
        sort "$TMP/proxy-routes" | uniq -c
    fi
    if [ $FAILS -eq 0 ]; then
        echo "all checks passed"
        exit 0
    fi
    echo "$FAILS check(s) failed"
    exit 1
}
