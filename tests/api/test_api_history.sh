#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_history.sh: GET /v1/jobs/{id}/history?format=csv through the real daemon: the CSV is
# the history.csv the solver wrote (byte for byte), its header carries the /history members and
# the reaction columns of the scene's boundary and load, it has one line per /history row of
# result.h5 (h5ls), its last reaction balances the load (the quick spec: one fixed edge, one
# traction), it is listed among the job's files with its sha256, an unknown format is a 400
# problem and an unknown job a 404.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
start_daemon "$D" --workers 1

submit "$SPECS/quick.json"
expect "submit" 202
J=$JOB
check "job succeeds" wait_state "$J" succeeded 60

req GET "/v1/jobs/$J/history?format=csv"
expect "history as csv" 200
check "content type text/csv" sh -c "echo '$(hdr Content-Type)' | grep -q '^text/csv'"
check "the body is the job's history.csv" cmp -s "$TMP/body" "$D/jobs/$J/history.csv"
HEAD=$(head -n 1 "$TMP/body")
check "header starts with the /history members" sh -c "echo '$HEAD' | grep -q '^step,time,wall_seconds,residual,kinetic_energy,strain_energy,external_work,dt,'"
check "header has the boundary's and the load's columns" sh -c "echo '$HEAD' | grep -q 'boundary_0_force_x' && echo '$HEAD' | grep -q 'load_0_force_x' && echo '$HEAD' | grep -q ',balance$'"
ROWS=$(($(wc -l <"$TMP/body") - 1))
H5ROWS=$(h5ls "$D/jobs/$J/result.h5/history" | sed -n 's/.*Dataset {\([0-9]*\).*/\1/p')
check "one line per /history row ($ROWS, h5ls: $H5ROWS)" [ "$ROWS" = "$H5ROWS" ]
# the last row: the fixed edge's x reaction balances the traction's total. R + F is minus the
# free nodes' residual sum: at most sqrt(3) x 36 free nodes x the tolerance 1e-6 x the force
# scale (a nodal force, below the total F) = 6.2e-5 F; 1e-4 F is allowed.
cp "$TMP/body" "$TMP/h.csv"
check "the last reaction balances the load" awk -F, -v OFS=, '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    { r = $(col["boundary_0_force_x"]); f = $(col["load_0_force_x"]) }
    END { d = r + f; if (d < 0) d = -d; exit !(f > 0 && d < 1e-4 * f) }' "$TMP/h.csv"
req GET "/v1/jobs/$J/history"
expect "history without a format (csv is the default)" 200
req GET "/v1/jobs/$J/history?format=xml"
expect_problem "an unknown format" 400
req GET "/v1/jobs/aaaaaaaaaaaaaaaaaaaaaaaaaa/history?format=csv"
expect_problem "an unknown job" 404
req GET "/v1/jobs/$J/files"
check "history.csv is listed with its sha256" [ "$(jf '.files[] | select(.name == "history.csv") | .sha256')" = "$(sha256sum "$D/jobs/$J/history.csv" | cut -d' ' -f1)" ]
req POST "/v1/jobs/$J/history"
expect_problem "POST is not allowed" 405
finish
