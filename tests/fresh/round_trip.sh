#!/bin/sh
# SPDX-License-Identifier: MIT
# round_trip.sh SPEC [ADDR]: the README's curl walkthrough against a running velumd, with
# nothing but curl, sed and h5dump (the service packages): submit SPEC, poll the job until it
# succeeded (fails on failed/canceled or after 300 s), download result.h5 and open it with
# h5dump (its /time and /fields/displacement must be there). ADDR defaults to the one velumd
# wrote to var/velumd.addr. tests/fresh/fresh_debian.sh runs it in the fresh root after
# `make run`.
set -eu
spec=$1
addr=${2:-$(cat var/velumd.addr)}
V=http://$addr
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
field() { # NAME FILE: the value of the first "NAME":"value" in a JSON document
    grep -o "\"$1\":\"[^\"]*\"" "$2" | head -n 1 | sed 's/.*:"\(.*\)"$/\1/'
}
code=$(curl -s -o "$T/job" -w '%{http_code}' -X POST -H 'Content-Type: application/json' \
    --data-binary @"$spec" "$V/v1/jobs")
[ "$code" = 202 ] || { cat "$T/job"; echo "round trip: POST /v1/jobs answered $code, not 202"; exit 1; }
id=$(field id "$T/job")
[ -n "$id" ] || { echo "round trip: no job id in the answer"; exit 1; }
echo "round trip: submitted $spec as job $id"
i=0
while :; do
    curl -sf -o "$T/job" "$V/v1/jobs/$id"
    state=$(field state "$T/job")
    case $state in
        succeeded) break ;;
        failed | canceled) cat "$T/job"; echo "round trip: job $id ended $state"; exit 1 ;;
    esac
    i=$((i + 1))
    [ $i -le 600 ] || { echo "round trip: job $id still $state after 300 s"; exit 1; }
    sleep 0.5
done
echo "round trip: job $id succeeded"
curl -sf -o "$T/result.h5" "$V/v1/jobs/$id/result"
h5dump -H "$T/result.h5" >"$T/h5dump.txt"
for d in '/time' '/fields/displacement'; do
    grep -q "DATASET \"${d##*/}\"" "$T/h5dump.txt" ||
        { echo "round trip: result.h5 has no $d"; exit 1; }
done
h5dump -d /time "$T/result.h5" >/dev/null
echo "round trip: result.h5 ($(wc -c <"$T/result.h5") bytes) opens with h5dump; /time and /fields/displacement present"
