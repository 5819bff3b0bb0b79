#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_sweeps.sh: parameter sweeps. A product sweep of Hencky's clamped disk over load and
# thickness (3 x 2 = 6 jobs) is queued in one transaction, its jobs show in /v1/jobs with the
# sweep id, they run to success, and the results table (JSON and CSV, read back with Python's
# csv module) has one row per job in product order with its parameter values, state, wall
# time, steps and the reference's centre deflection. Hencky's solution scales the centre
# deflection as (p a / (E h))^(1/3), so the reference column of the rows at p = 200 and
# p = 50 (same h) must be in the ratio 4^(1/3) to rounding (1e-12 relative: the reference is
# one dimensionless shooting solution scaled per row). A zip sweep pairs values. Bad sweeps
# (a pointer the base lacks, over max_sweep_jobs, one generated spec invalid, zip lengths that
# differ, a priority out of bounds, an unknown member, not JSON) are refused with pointers
# into the body and nothing is queued or written. A sweep that does not fit max_queued is 503
# with nothing queued; a whole sweep is canceled at once, its running job too.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
printf 'max_sweep_jobs = 8\n' >"$TMP/conf"
start_daemon "$D" --workers 2 --config "$TMP/conf"
HEN=$ROOT/tests/specs/valid/membrane_hencky_pressure.json
jq -n --slurpfile b "$HEN" '{name:"hencky load x thickness", base:$b[0], mode:"product",
    parameters:[{pointer:"/loads/0/value", values:[50,100,200]},
                {pointer:"/material/thickness", values:[5e-5,1e-4]}]}' >"$TMP/sweep.json"
post_sweep() { req POST /v1/sweeps -H 'Content-Type: application/json' --data-binary "@$1"; }
post_sweep "$TMP/sweep.json"
expect "submit a 3 x 2 sweep" 202
S=$(jf .id)
check "Location names the sweep" [ "$(hdr Location)" = "/v1/sweeps/$S" ]
check "6 jobs" [ "$(jf .jobs)" = 6 ]
check "links" [ "$(jf .links.table)/$(jf .links.jobs)" = "/v1/sweeps/$S/table//v1/jobs?sweep=$S" ]
check "6 rows in the database with the sweep id" [ "$(sqlite3 "$D/velum.db" "SELECT count(*) FROM jobs WHERE sweep_id='$S'")" = 6 ]
req GET /v1/jobs
check "the sweep's jobs show in /v1/jobs" [ "$(jq "[.jobs[] | select(.sweep_id == \"$S\")] | length" "$TMP/body")" = 6 ]
req GET "/v1/jobs?sweep=$S&limit=4"
check "?sweep= lists only its jobs, paged" [ "$(jq -c "[.jobs[].sweep_index]" "$TMP/body")" = '[5,4,3,2]' ] && [ -n "$(jf .next_page_token)" ]
req GET "/v1/jobs?sweep=$S&limit=4&page_token=$(jf .next_page_token)"
check "the second page has the rest" [ "$(jq -c "[.jobs[].sweep_index]" "$TMP/body")" = '[1,0]' ]
req GET "/v1/jobs?sweep=nonsense"
expect_problem "?sweep= with a bad id" 400
n=0
while [ "$(curl -s "$BASE/v1/sweeps/$S" | jq -r .terminal)" != true ] && [ $n -lt 600 ]; do
    n=$((n + 1))
    sleep 0.1
done
req GET "/v1/sweeps/$S"
expect "the sweep resource" 200
check "all 6 succeeded" [ "$(jf .counts.succeeded)" = 6 ]
req GET "/v1/sweeps/$S/table"
expect "the table as JSON" 200
cp "$TMP/body" "$TMP/table.json"
check "6 rows in index order" [ "$(jq -c '[.rows[].index]' "$TMP/table.json")" = '[0,1,2,3,4,5]' ]
check "product order, last parameter fastest" [ "$(jq -c '[.rows[] | [."/loads/0/value", ."/material/thickness"]]' "$TMP/table.json")" = '[[50,5e-05],[50,0.0001],[100,5e-05],[100,0.0001],[200,5e-05],[200,0.0001]]' ]
check "every row succeeded with steps and wall time" [ "$(jq '[.rows[] | select(.state == "succeeded" and .steps > 0 and .wall_seconds > 0 and .termination == "converged")] | length' "$TMP/table.json")" = 6 ]
check "the row's job id is the sweep's job" [ "$(jq -r '.rows[3].job_id' "$TMP/table.json" | xargs -I{} sqlite3 "$D/velum.db" "SELECT sweep_index FROM jobs WHERE id='{}'")" = 3 ]
check "headline column from report.json" sh -c "jq -e '.columns | index(\"error.quantities.centre_deflection_reference\") != null' '$TMP/table.json' >/dev/null"
ratio=$(jq '.rows[4]."error.quantities.centre_deflection_reference" / .rows[0]."error.quantities.centre_deflection_reference"' "$TMP/table.json")
check "reference deflection ratio p=200/p=50 is 4^(1/3) ($ratio)" /usr/bin/python3 -c "import sys; r=float(sys.argv[1]); sys.exit(0 if abs(r/4**(1/3)-1) < 1e-12 else 1)" "$ratio"
req GET "/v1/sweeps/$S/table?format=csv"
expect "the table as CSV" 200
check "CSV content type" [ "$(hdr Content-Type)" = "text/csv; charset=utf-8" ]
cp "$TMP/body" "$TMP/table.csv"
check "CSV reads back as the JSON table" /usr/bin/python3 - "$TMP/table.csv" "$TMP/table.json" <<'PY'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1], newline="")))
t = json.load(open(sys.argv[2]))
assert list(rows[0].keys()) == t["columns"], (list(rows[0].keys()), t["columns"])
assert len(rows) == len(t["rows"]) == 6
for r, j in zip(rows, t["rows"]):
    for c in t["columns"]:
        v = j[c]
        if v is None:
            assert r[c] == "", (c, r[c])
        elif isinstance(v, float):
            assert float(r[c]) == v, (c, r[c], v)  # 17 digits: the same double
        else:
            assert r[c] == str(v), (c, r[c], v)
PY
req GET "/v1/sweeps/$S"
cp "$TMP/body" "$TMP/sweep_res.json"
check "the sweep resource and table match docs/openapi/service.json" /usr/bin/python3 - "$ROOT/docs/openapi/service.json" "$TMP/sweep_res.json" "$TMP/table.json" <<'PY'
import json, sys
from jsonschema import Draft202012Validator, RefResolver
doc = json.load(open(sys.argv[1]))
res = RefResolver.from_schema(doc)
for name, path in (("SweepResource", sys.argv[2]), ("SweepTable", sys.argv[3])):
    Draft202012Validator({"$ref": "#/components/schemas/" + name}, resolver=res).validate(json.load(open(path)))
PY
req GET "/v1/sweeps/$S/table" -H 'Accept: text/csv'
check "Accept: text/csv also gives CSV" [ "$(hdr Content-Type)" = "text/csv; charset=utf-8" ]

jq -n --slurpfile b "$HEN" '{base:$b[0], mode:"zip",
    parameters:[{pointer:"/loads/0/value", values:[50,200]}, {pointer:"/geometry/cells", values:[[6,24],[8,32]]}]}' >"$TMP/zip.json"
post_sweep "$TMP/zip.json"
expect "a zip sweep" 202
Z=$(jf .id)
check "zip pairs values: 2 jobs" [ "$(jf .jobs)/$(jf .mode)" = 2/zip ]
check "second zip job has the second of each" [ "$(sqlite3 "$D/velum.db" "SELECT sweep_values FROM jobs WHERE sweep_id='$Z' AND sweep_index=1")" = '[200,[8,32]]' ]

# bad sweeps: 422 with pointers into the body; nothing queued, no folder written
NJ=$(sqlite3 "$D/velum.db" "SELECT count(*) FROM jobs")
ND=$(ls "$D/jobs" | wc -l)
bad() { # description jq-filter-on-sweep.json expected-code expected-first-pointer
    jq "$2" "$TMP/sweep.json" >"$TMP/bad.json"
    post_sweep "$TMP/bad.json"
    expect_problem "$1" "$3"
    [ -z "$4" ] || check "$1: pointer $4" [ "$(jf '.errors[0].pointer')" = "$4" ]
}
bad "a pointer the base lacks" '.parameters[1].pointer = "/material/thicknes"' 422 /parameters/1/pointer
check "the message names the missing pointer" sh -c "jq -r '.errors[0].message' '$TMP/body' | grep -q '/material/thicknes does not exist'"
check "type invalid-sweep" [ "$(jf .type)" = urn:velum:problem:invalid-sweep ]
check "the problem matches SweepProblem" /usr/bin/python3 -c "
import json, sys
from jsonschema import Draft202012Validator, RefResolver
doc = json.load(open(sys.argv[1]))
Draft202012Validator({'\$ref': '#/components/schemas/SweepProblem'}, resolver=RefResolver.from_schema(doc)).validate(json.load(open(sys.argv[2])))
" "$ROOT/docs/openapi/service.json" "$TMP/body"
bad "over max_sweep_jobs (3 x 3 = 9 > 8)" '.parameters[1].values = [5e-5, 1e-4, 2e-4]' 422 /parameters
check "the message gives the count and the limit" sh -c "jq -r '.errors[0].message' '$TMP/body' | grep -q '9 jobs; the limit is 8'"
bad "one generated spec invalid" '.parameters[1].values = [5e-5, -1]' 422 /base/material/thickness
check "problems name the jobs (1, 3, 5)" [ "$(jq -c '[.errors[].job]' "$TMP/body")" = '[1,3,5]' ]
bad "zip lengths differ" '.mode = "zip"' 422 /parameters/1/values
bad "priority out of bounds" '.priority = 5000' 422 /priority
bad "an unknown member" '.bogus = 1' 422 /bogus
bad "overlapping pointers" '.parameters[1].pointer = "/loads/0"' 422 /parameters/1/pointer
printf '{"base": ' >"$TMP/bad.json"
post_sweep "$TMP/bad.json"
expect_problem "not JSON" 400
check "nothing queued by a bad sweep" [ "$(sqlite3 "$D/velum.db" "SELECT count(*) FROM jobs")" = "$NJ" ]
check "no job folder written by a bad sweep" [ "$(ls "$D/jobs" | wc -l)" = "$ND" ]
req GET /v1/sweeps/aaaaaaaaaaaaaaaaaaaaaaaaaa
expect_problem "unknown sweep" 404
stop_daemon

# all or none against max_queued; cancel of a whole sweep with a job running
start_daemon "$TMP/e" --workers 1 --max-queued 3
jq -n --slurpfile b "$SPECS/slow.json" '{base:$b[0], parameters:[{pointer:"/solver/tolerance", values:[1e-14,2e-14,3e-14,4e-14]}]}' >"$TMP/slow4.json"
post_sweep "$TMP/slow4.json"
expect_problem "4 jobs do not fit max_queued 3" 503
check "queue-full" [ "$(jf .type)" = urn:velum:problem:queue-full ]
check "nothing of it queued" [ "$(sqlite3 "$TMP/e/velum.db" "SELECT count(*) FROM jobs")" = 0 ]
check "no folder of it left" [ "$(ls "$TMP/e/jobs" | wc -l)" = 0 ]
jq '.parameters[0].values = [1e-14,2e-14,3e-14]' "$TMP/slow4.json" >"$TMP/slow3.json"
post_sweep "$TMP/slow3.json"
expect "3 jobs fit" 202
C=$(jf .id)
FIRST=$(sqlite3 "$TMP/e/velum.db" "SELECT id FROM jobs WHERE sweep_index=0")
check "its first job runs" wait_state "$FIRST" running 10
req POST "/v1/sweeps/$C/cancel"
expect "cancel the whole sweep" 202
check "queued ones canceled at once" [ "$(jf .counts.canceled)" = 2 ]
check "the running one ends canceled" wait_state "$FIRST" canceled 20
req GET "/v1/sweeps/$C"
check "the sweep is terminal, 3 canceled" [ "$(jf .terminal)/$(jf .counts.canceled)" = true/3 ]
stop_daemon
finish
