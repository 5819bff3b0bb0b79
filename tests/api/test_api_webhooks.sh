#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_webhooks.sh: callbacks on job events, to a real receiver on loopback
# (webhook_receiver.py, Python's http.server). A job with callback_url and
# callback_events=started gets job.started then job.succeeded, each a JSON body signed with
# HMAC-SHA256 under the configured secret (checked by the receiver with Python's hmac), and
# its resource lists both deliveries. A receiver that answers 500 twice gets the event on the
# third attempt, after the backoff; a receiver that is down gets it once it is up on the same
# port (the log shows the refused attempts, then the delivery); with every attempt used the
# delivery is failed. A sweep's callback reports each of its jobs with the sweep id. A host
# outside webhook_hosts, https, a malformed URL and webhooks without a secret are 422 before
# anything is queued.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
printf 'hook-secret-0123456789\n' >"$TMP/secret"
cat >"$TMP/conf" <<CONF
webhook_secret_file = $TMP/secret
webhook_retry_base = 0.2
webhook_retry_max = 0.5
webhook_max_attempts = 30
CONF
start_daemon "$D" --workers 2 --config "$TMP/conf"
# receiver LOG PORTFILE [args]: starts one; sets RPID and RPORT
receiver() {
    rm -f "$2"
    /usr/bin/python3 "$ROOT/tests/api/webhook_receiver.py" "$@" --secret-file "$TMP/secret" &
    RPID=$!
    PIDS="$PIDS $RPID"
    i=0
    while [ ! -s "$2" ] && [ $i -lt 100 ]; do i=$((i + 1)); sleep 0.05; done
    RPORT=$(cat "$2")
}
# events LOG: the events received, in order
events() { jq -r '.event' "$1" 2>/dev/null | tr '\n' ' ' | sed 's/ $//'; }
wait_lines() { # LOG N SECONDS
    n=0
    while [ "$(cat "$1" 2>/dev/null | wc -l)" -lt "$2" ] && [ $n -lt $(($3 * 10)) ]; do
        n=$((n + 1))
        sleep 0.1
    done
    [ "$(cat "$1" 2>/dev/null | wc -l)" -ge "$2" ]
}

receiver "$TMP/r1.log" "$TMP/r1.port"
URL="http://127.0.0.1:$RPORT/hook?who=test"
req POST "/v1/jobs?callback_url=http://127.0.0.1:$RPORT/hook&callback_events=started" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
expect "submit with a callback" 202
J=$(jf .id)
check "the job names its callback" [ "$(jf .callback.url)/$(jf '.callback.events | join(",")')" = "http://127.0.0.1:$RPORT/hook/started,finished" ]
check "the job succeeds" wait_state "$J" succeeded 20
check "two events arrive" wait_lines "$TMP/r1.log" 2 10
check "started, then succeeded" [ "$(events "$TMP/r1.log")" = "job.started job.succeeded" ]
check "every signature verifies" [ "$(jq -s 'all(.signature_ok)' "$TMP/r1.log")" = true ]
check "JSON bodies, to the path" [ "$(jq -rs 'map(.content_type + " " + .path) | unique | join(",")' "$TMP/r1.log")" = "application/json /hook" ]
check "the body names job and state" [ "$(jq -r 'select(.event == "job.succeeded") | .body | fromjson | .job_id + "/" + .state + "/" + .job' "$TMP/r1.log")" = "$J/succeeded//v1/jobs/$J" ]
# the receiver logs before it answers: the results are recorded after the lines arrive
wait_field "$J" '[.deliveries[].state] | join(",")' delivered,delivered 10
req GET "/v1/jobs/$J"
check "the resource lists both deliveries, delivered on the first attempt" [ "$(jq -c '[.deliveries[] | [.event, .state, .attempts, .last_status]]' "$TMP/body")" = '[["job.started","delivered",1,204],["job.succeeded","delivered",1,204]]' ]
check "delivery ids as sent" [ "$(jq -c '[.deliveries[].id | tostring]' "$TMP/body")" = "$(jq -sc 'map(.delivery)' "$TMP/r1.log")" ]
kill "$RPID"

# a receiver that fails twice, then accepts
receiver "$TMP/r2.log" "$TMP/r2.port" --fail 2
req POST "/v1/jobs?callback_url=http://127.0.0.1:$RPORT/x" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
J2=$(jf .id)
check "three attempts reach the failing receiver" wait_lines "$TMP/r2.log" 3 10
check "answered 500, 500, 204 with one delivery id" [ "$(jq -sc '[map(.answered), (map(.delivery) | unique | length)]' "$TMP/r2.log")" = '[[500,500,204],1]' ]
wait_field "$J2" '.deliveries[0].state' delivered 10
check "the log shows 3 attempts, delivered" [ "$(job_field "$J2" '.deliveries[0].state + "/" + (.deliveries[0].attempts | tostring)')" = delivered/3 ]
kill "$RPID"

# a receiver that is down, then up on the same port
receiver "$TMP/r3.log" "$TMP/r3.port"
PORT3=$RPORT
kill "$RPID"
wait "$RPID" 2>/dev/null
req POST "/v1/jobs?callback_url=http://localhost:$PORT3/down" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
J3=$(jf .id)
check "the job succeeds while the receiver is down" wait_state "$J3" succeeded 20
wait_field "$J3" '.deliveries[0].attempts >= 2' true 10
req GET "/v1/jobs/$J3"
check "pending, retried, refused" [ "$(jq -r '.deliveries[0].state' "$TMP/body")" = pending ] && [ "$(jq '.deliveries[0].attempts' "$TMP/body")" -ge 2 ]
check "the error says the connection was refused" sh -c "jq -r '.deliveries[0].last_error' '$TMP/body' | grep -q 'Connection refused'"
rm -f "$TMP/r3.log"
receiver "$TMP/r3.log" "$TMP/r3.port" --port "$PORT3"
check "once up, the event arrives" wait_lines "$TMP/r3.log" 1 10
check "it is job.succeeded of that job" [ "$(jq -r '.body | fromjson | .job_id' "$TMP/r3.log")" = "$J3" ]
wait_field "$J3" '.deliveries[0].state' delivered 10
check "the log then says delivered" [ "$(job_field "$J3" '.deliveries[0].state')" = delivered ]

# a sweep's callback: every job's event, with the sweep id
jq -n --slurpfile b "$SPECS/quick.json" --arg u "http://127.0.0.1:$PORT3/sweep" '{base:$b[0], callback_url:$u,
    parameters:[{pointer:"/loads/0/normal", values:[100, 300]}]}' >"$TMP/sweep.json"
req POST /v1/sweeps -H 'Content-Type: application/json' --data-binary "@$TMP/sweep.json"
expect "a sweep with a callback" 202
S=$(jf .id)
check "both jobs' events arrive" wait_lines "$TMP/r3.log" 3 20
check "they carry the sweep id" [ "$(jq -r 'select(.path == "/sweep") | .body | fromjson | .sweep_id' "$TMP/r3.log" | sort -u)" = "$S" ]
check "two sweep events, both succeeded" [ "$(jq -r 'select(.path == "/sweep") | .event' "$TMP/r3.log" | sort | uniq -c | awk '{print $1, $2}')" = "2 job.succeeded" ]
kill "$RPID"

# refusals before anything is queued
NJ=$(sqlite3 "$D/velum.db" "SELECT count(*) FROM jobs")
for u in http://example.com/hook https://127.0.0.1/hook ftp://127.0.0.1/ "http://127.0.0.1:99999/" http://user@127.0.0.1/; do
    req POST "/v1/jobs?callback_url=$u" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
    expect_problem "callback $u" 422
    check "callback $u: names the parameter" [ "$(jf '.errors[0].parameter')" = callback_url ]
done
check "the host refusal says why" sh -c "curl -s -X POST '$BASE/v1/jobs?callback_url=http://example.com/x' -H 'Content-Type: application/json' --data-binary @'$SPECS/quick.json' | jq -r '.errors[0].message' | grep -q 'not in webhook_hosts'"
jq '.callback_url = "http://10.0.0.1/hook"' "$TMP/sweep.json" >"$TMP/bad.json"
req POST /v1/sweeps -H 'Content-Type: application/json' --data-binary "@$TMP/bad.json"
expect_problem "a sweep with a host not allowed" 422
check "pointer /callback_url" [ "$(jf '.errors[0].pointer')" = /callback_url ]
check "nothing queued by a refused callback" [ "$(sqlite3 "$D/velum.db" "SELECT count(*) FROM jobs")" = "$NJ" ]
req GET /metrics
check "metrics count the attempts" grep -q '^velum_webhook_attempts_total{result="delivered"} [0-9]' "$TMP/body"
stop_daemon

# every attempt used: failed; and no secret: webhooks off
printf 'webhook_secret_file = %s\nwebhook_retry_base = 0.1\nwebhook_max_attempts = 2\n' "$TMP/secret" >"$TMP/conf2"
start_daemon "$TMP/e" --config "$TMP/conf2"
req POST "/v1/jobs?callback_url=http://127.0.0.1:$PORT3/gone" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
J4=$(jf .id)
wait_state "$J4" succeeded 20
n=0
while [ "$(job_field "$J4" '.deliveries[0].state')" != failed ] && [ $n -lt 50 ]; do n=$((n + 1)); sleep 0.1; done
check "after webhook_max_attempts the delivery is failed" [ "$(job_field "$J4" '.deliveries[0].state + "/" + (.deliveries[0].attempts | tostring)')" = failed/2 ]
stop_daemon
start_daemon "$TMP/f"
req POST "/v1/jobs?callback_url=http://127.0.0.1:$PORT3/x" -H 'Content-Type: application/json' --data-binary "@$SPECS/quick.json"
expect_problem "webhooks without a secret" 422
check "says webhooks are off" sh -c "jq -r '.errors[0].message' '$TMP/body' | grep -q 'webhooks are off'"
stop_daemon
finish
