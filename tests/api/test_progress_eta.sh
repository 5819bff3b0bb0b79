#!/bin/sh
# SPDX-License-Identifier: MIT
# test_progress_eta.sh: progress as a user sees it (issue 9).
#
# 1. velumd: a peridynamic job that runs about 20 s (an elastic strip vibrating freely after an
#    initial velocity; its fraction is simulated time / end_time, so it grows at the solver's
#    step rate). The job resource is polled once a second for about 8 s: progress.fraction must
#    rise strictly between distinct updates and stay in (0, 1), progress.step must rise with it,
#    progress.message must be non-empty. The ETA is the rate so far, elapsed x (1 - f) / f: each
#    one is checked against that estimator recomputed from the job's own numbers (started_at,
#    updated_at, the fraction served), and those numbers against what the test saw itself, so
#    that nothing depends on how fast the solver runs (other sessions share this machine: a
#    stall lowers the rate so far and raises an honest ETA, and an earlier check that the ETA
#    fell by half the wall time over the window could fail on a sharp load change). The
#    fraction is the job's steps: step / fraction is the run's step count in every update (to
#    the 6 digits the fraction is sent with). started_at lies between the submission and the first sight of "running".
#    Each updated_at lies between the test's clock before the poll that still showed the update
#    before it and after the first poll that showed it (the daemon stamps a progress update
#    when it stores it, on this machine's clock). Then the job is canceled (202, then canceled)
#    and deleted.
# 2. velum-solve without a terminal (stderr to a file): no carriage return anywhere, whole lines
#    "[ t s] progress N% step M: message" at most one per 3-s window of the run, at least one in
#    every window the run spans, with N and M rising, the same lines in log.txt.
# 3. velum-solve on a terminal (script(1) from bsdutils gives it a pty): the progress bar,
#    "\r[####....]  42.0%  step 1200  message", redrawn in place.
. "$(dirname "$0")/lib.sh"

# ~110 000 steps of an 8000-node elastic strip: about 45 s on the quiet 2-core development
# machine with the vectorised bond loop (2600 steps/s), minutes when other work loads it; it is
# canceled after ~9 s anyway, so it must outlast that on the fastest machine
cat >"$TMP/long.json" <<'EOF'
{"name": "progress test: vibrating strip", "model": "peridynamic",
 "geometry": {"shape": "rectangle", "width": 0.1, "height": 0.02, "spacing": 0.0005},
 "material": {"law": "bond_based", "young": 1.0e7, "density": 1000, "thickness": 1.0e-3},
 "initial": {"velocity": [2.0, 0, 0]},
 "boundary": [{"edge": "left", "type": "fixed", "depth": 0.0015}],
 "solver": {"method": "velocity_verlet", "end_time": 5.0e-1},
 "output": {"fields": ["displacement"], "frames": 1}}
EOF
# the same strip for shorter times for the velum-solve checks: 22 000 steps, 5-12 s (at least one
# full 3-s window of plain lines even on a fast quiet machine: the kernels got 2x faster since
# 2.4e-2 s was chosen, which left runs under 3 s that checked no window) and ~2.5 s (the bar)
sed 's/"end_time": 5.0e-1/"end_time": 1.0e-1/' "$TMP/long.json" >"$TMP/plain.json"
sed 's/"end_time": 5.0e-1/"end_time": 1.2e-2/' "$TMP/long.json" >"$TMP/short.json"

# ---- 1. the job resource while the daemon runs the job ---------------------------------------
D=$TMP/d
start_daemon "$D" --workers 1 --cancel-grace 3
t_submit=$(date +%s.%N)
submit "$TMP/long.json"
expect "submit the long job" 202
J=$JOB
check "job starts" wait_state "$J" running 15
t_running=$(date +%s.%N)
n=0
# the daemon gives an ETA once the job is past 0.1 % (docs/api.md): on a loaded machine the
# first progress line can come before that
while [ $n -lt 300 ] && [ "$(job_field "$J" '.progress.fraction > 0.001')" != true ]; do
    n=$((n + 1))
    sleep 0.1
done
: >"$TMP/samples"
k=0
while [ $k -lt 9 ] && [ "$(job_field "$J" .state)" = running ]; do
    # the test's clock just before and just after the poll (seconds, as updated_at's)
    pa=$(date +%s.%N)
    curl -s "$BASE/v1/jobs/$J" >"$TMP/poll"
    pb=$(date +%s.%N)
    jq -c --argjson pa "$pa" --argjson pb "$pb" \
        '{state, f: .progress.fraction, step: .progress.step, msg: .progress.message,
          eta: .progress.eta_seconds, at: .progress.updated_at, started: .started_at,
          pa: $pa, pb: $pb}' "$TMP/poll" >>"$TMP/samples"
    k=$((k + 1))
    sleep 1
done
echo "samples (one a second):"
cat "$TMP/samples"
# distinct updates only (the daemon writes progress at most once a second)
jq -s 'unique_by(.at) | sort_by(.at)' "$TMP/samples" >"$TMP/updates"
nu=$(jq 'length' "$TMP/updates")
check "at least 4 distinct progress updates in 9 s (got $nu)" [ "$nu" -ge 4 ]
check "running in every sample" [ "$(jq -s 'all(.state == "running")' "$TMP/samples")" = true ]
check "fraction in (0, 1)" [ "$(jq 'all(.f > 0 and .f < 1)' "$TMP/updates")" = true ]
check "fraction rises strictly" \
    [ "$(jq '[range(1; length) as $i | .[$i].f > .[$i - 1].f] | all' "$TMP/updates")" = true ]
check "step rises strictly" \
    [ "$(jq '[range(1; length) as $i | .[$i].step > .[$i - 1].step] | all' "$TMP/updates")" = true ]
check "message non-empty" [ "$(jq 'all(.msg | type == "string" and length > 0)' "$TMP/updates")" = true ]
check "eta_seconds is a number while running" [ "$(jq 'all(.eta | type == "number" and . >= 0)' "$TMP/updates")" = true ]
# updated_at and started_at in seconds (RFC 3339 with milliseconds), every sample in poll order
jq -s 'def secs: (sub("\\.(?<ms>[0-9]+)Z$"; "Z") | fromdateiso8601) +
                   ((capture("\\.(?<ms>[0-9]+)Z$").ms | tonumber) / 1000);
       [.[] | .t = (.at | secs) | .s = (.started | secs)]' "$TMP/samples" >"$TMP/polls"
# distinct updates, each with the first poll that showed it and the poll before that
jq '[range(0; length) as $i | select($i == 0 or .[$i].at != .[$i - 1].at) |
     .[$i] + {before: (if $i > 0 then .[$i - 1].pa else null end)}]' "$TMP/polls" >"$TMP/timed"
span=$(jq '.[-1].t - .[0].t' "$TMP/timed")
echo "updates over $span s (ETA first $(jq '.[0].eta' "$TMP/timed") s, last $(jq '.[-1].eta' "$TMP/timed") s)"
check "updates span some wall time ($span s)" [ "$(jq '.[-1].t > .[0].t' "$TMP/timed")" = true ]
# f = step / steps in the solver, sent to the daemon with 6 significant digits (relative error
# at most 5e-6), so step / f is the run's step count within 5e-6 in every update: any two agree
# within 1e-5 of the larger
check "fraction = step / the run's step count, one count in every update" \
    [ "$(jq '[.[] | .step / .f] | min > 0 and (max - min) <= 1e-5 * max' "$TMP/timed")" = true ]
# started_at in [submission, first "running"], updated_at in [before, first showing], each
# widened by 1 ms: the daemon's times are whole milliseconds, rounded down
check "started_at between the submission and the first running state" \
    [ "$(jq --argjson a "$t_submit" --argjson b "$t_running" \
             'all(.s >= $a - 0.001 and .s <= $b + 0.001)' "$TMP/timed")" = true ]
check "each updated_at between the poll before it and the first poll that showed it" \
    [ "$(jq 'all(.t <= .pb + 0.001 and (.before == null or .t >= .before - 0.001))' "$TMP/timed")" = true ]
# the documented estimator, recomputed from the resource: (updated_at - started_at) x (1 - f) / f
# (both times in milliseconds, f as served; 1e-6 relative + 2 ms for the printing)
check "eta_seconds = elapsed x (1 - f) / f from started_at and updated_at" \
    [ "$(jq '[.[] | ((.t - .s) * (1 - .f) / .f) as $e | ((.eta - $e) | fabs) <= 1e-6 * $e + 0.002] | all' "$TMP/timed")" = true ]
req POST "/v1/jobs/$J/cancel"
expect "cancel the running job" 202
check "job canceled" wait_state "$J" canceled 20
check "no ETA once canceled" [ "$(job_field "$J" '.progress.eta_seconds')" = null ]
req DELETE "/v1/jobs/$J"
expect "delete the canceled job" 204
stop_daemon
check "velumd stops cleanly" [ "$STOP_RC" = 0 ]

# ---- 2. velum-solve without a terminal: plain lines -----------------------------------------
"$SOLVE" "$TMP/plain.json" --out "$TMP/plain" 2>"$TMP/plain.err" >/dev/null &
SP=$!
PIDS="$PIDS $SP"
wait $SP
check "velum-solve (plain) exit 0" [ $? = 0 ]
echo "stderr without a terminal:"
cat "$TMP/plain.err"
check "no carriage return on a non-terminal stderr" [ "$(tr -cd '\r' <"$TMP/plain.err" | wc -c)" = 0 ]
grep ' progress [0-9]*% step [0-9]*: .' "$TMP/plain.err" |
    sed 's/^\[ *\([0-9.]*\) s\] progress \([0-9]*\)% step \([0-9]*\):.*/\1 \2 \3/' >"$TMP/plain.lines"
np=$(wc -l <"$TMP/plain.lines")
end=$(sed -n 's/^\[ *\([0-9.]*\) s\] termination:.*/\1/p' "$TMP/plain.err")
windows=$(awk -v e="${end:-0}" 'BEGIN { print int(e / 3) }')
# each condition its own check (a chain after one check would be ignored), and no progress line
# at all fails here: the gap checks below pass on an empty list
check "the plain run ended with a termination line (at ${end:-?} s)" [ -n "$end" ]
check "the plain run spans at least one full 3-s window ($windows)" [ "$windows" -ge 1 ]
check "at least 2 plain progress lines ($np)" [ "$np" -ge 2 ]
check "a plain progress line per full 3-s window ($np lines, $windows windows)" [ "$np" -ge "$windows" ]
# The windows count from the program's start, the log's clock from the log's opening a little
# later, so the checks use gaps, which do not depend on that offset: two lines never share a
# window, so any line and the one two after it are more than 3 s apart; a line is due in every
# window, so consecutive lines are less than two windows apart plus the time between two progress
# calls (0.25 s, or one solver step if that is longer: about 0.03 s here), allowed 1 s.
check "at most one plain line per 3-s window (line k+2 - line k > 3 s)" \
    awk '{ t[NR] = $1 } END { for (i = 3; i <= NR; i++) if (t[i] - t[i - 2] <= 3) exit 1 }' "$TMP/plain.lines"
check "a plain line in every 3-s window (consecutive lines < 7 s apart)" \
    awk 'NR > 1 && $1 - p >= 7 { bad = 1 } { p = $1 } END { exit bad }' "$TMP/plain.lines"
check "percent and step rise" \
    awk 'NR > 1 && ($2 < pc || $3 <= ps) { bad = 1 } { pc = $2; ps = $3 } END { exit bad }' "$TMP/plain.lines"
check "log.txt has the same progress lines" \
    [ "$(grep ' progress [0-9]*% step ' "$TMP/plain/log.txt" | sed 's/^\[[^]]*\] //')" = \
      "$(grep ' progress [0-9]*% step ' "$TMP/plain.err" | sed 's/^\[[^]]*\] //')" ]

# ---- 3. velum-solve on a terminal: the bar --------------------------------------------------
if command -v script >/dev/null 2>&1; then
    script -qec "$SOLVE $TMP/short.json --out $TMP/tty" /dev/null >"$TMP/tty.out" 2>&1 &
    TP=$!
    PIDS="$PIDS $TP"
    wait $TP
    check "velum-solve (terminal) exit 0" [ $? = 0 ]
    check "terminal: the bar is redrawn in place (\\r[#...])" grep -q "$(printf '\r')\[#*\.*\] *[0-9.]*%  step " "$TMP/tty.out"
    bars=$(tr '\r' '\n' <"$TMP/tty.out" | grep -c '^\[[#.]*\] ')
    check "terminal: bar drawn several times ($bars)" [ "$bars" -ge 3 ]
    check "terminal: no plain progress lines" [ "$(grep -c ' progress [0-9]*% step ' "$TMP/tty.out")" = 0 ]
    check "terminal: bar ends at 100%" grep -q '\[#\{40\}\] 100.0%' "$TMP/tty.out"
else
    fail "script(1) not installed (Debian package bsdutils): the terminal bar is untested"
fi
finish
