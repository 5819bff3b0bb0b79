# SPDX-License-Identifier: MIT
# service_common.sh: sourced by bench/service.sh and bench/service_syscalls.sh. Needs T (the
# run's temporary folder) and DPID (velumd's pid, "" when none). Stops the daemon of the run
# (SIGTERM, then SIGKILL after 5 s) and the workers it started (their process groups, listed in
# $T/workers), removes T on exit, and writes $T/post.lua: wrk's POST of tests/api/specs/quick.json.
# daemon_base and alternate_runs: the address of a started daemon, and the runs of the builds
# alternated (the sourcing script's one_run and RUNS).
stop_daemon() {
    [ -n "$DPID" ] || return 0
    kill -TERM "$DPID" 2>/dev/null
    i=0
    while kill -0 "$DPID" 2>/dev/null && [ $i -lt 50 ]; do sleep 0.1; i=$((i + 1)); done
    kill -9 "$DPID" 2>/dev/null
    wait "$DPID" 2>/dev/null
    for p in $(cat "$T/workers" 2>/dev/null); do
        kill -9 -- "-$p" 2>/dev/null
        kill -9 "$p" 2>/dev/null
    done
    rm -f "$T/workers"
    DPID=""
}
# daemon_base DATA: waits up to 10 s for the velumd on DATA to write its address; prints its
# base URL.
daemon_base() {
    i=0
    while [ ! -s "$1/velumd.addr" ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
    echo "http://$(cat "$1/velumd.addr")"
}
# alternate_runs BUILD...: RUNS rounds of one_run BUILD ROUND for each build in turn (A/B
# alternated, so a change in the machine's load falls on every build alike).
alternate_runs() {
    r=1
    while [ $r -le "$RUNS" ]; do
        for b in "$@"; do
            one_run "$b" "$r"
        done
        r=$((r + 1))
    done
}
cleanup() {
    stop_daemon
    rm -rf "$T"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

cat > "$T/post.lua" <<LUA
local f = io.open("tests/api/specs/quick.json", "r")
wrk.body = f:read("*a")
f:close()
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
LUA
