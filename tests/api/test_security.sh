#!/bin/sh
# SPDX-License-Identifier: MIT
# test_security.sh: the security checks of issue 8 against the real daemon and its sources.
# - Bearer token: compared in constant time (a request's token is compared with every
#   configured secret by srv_auth_find, only through srv_ct_equal, which hashes both sides
#   and compares the digests without an early exit, and no early exit across the secrets);
#   a token that differs in its first or its last byte, a prefix and a longer string are 401.
# - Loopback by default (the built-in listen address and the shipped config).
# - No path traversal in any file route: ../, %2e%2e%2f, double-encoded %252e, NUL (%00),
#   backslashes, a 4000-byte name, an id that is a path, and a symlink planted in a job folder
#   (O_NOFOLLOW) all give 404 and never a byte of the file outside.
# - No shell anywhere: no system(, popen(, /bin/sh or sh -c in server/ or solver/.
# - JSON limits: a body over max_body is 413 (and the daemon keeps serving); nesting past 32
#   levels is 422, past jansson's parser limit 400; NaN, Infinity and 1e999 are 400 (not
#   JSON); huge numbers in sizes are 422 naming their pointer (cells, spacing, horizon, frames,
#   end_time, dt); and with memory_limit set, a spec whose run needs more memory is 422 before
#   it is queued.
. "$(dirname "$0")/lib.sh"

# --- sources ---
# (the one /bin/sh is the first line of the batch script srv_slurm.c writes for sbatch: Slurm
# runs it; every word in it is the daemon's own and quoted by srv_slurm_quote)
check "no system()/popen()/shell in server/ and solver/" sh -c "! grep -rnE '\\b(system|popen)\\(|/bin/(ba)?sh|\"sh\", *\"-c\"|exec[lv]p?e?\\(\"(/bin/)?sh\"' '$ROOT/server' '$ROOT/solver' --include='*.c' --include='*.h' | grep -v 'srv_slurm.c:[0-9]*: *\"#!/bin/sh'"
check "the Slurm script quotes every word it interpolates" sh -c "sed -n '/^int srv_slurm_write_script/,/^}/p' '$ROOT/server/srv_slurm.c' | grep -q 'addq(b, SCRIPT_MAX, j->dir)'"
check "the token is compared only by srv_ct_equal" sh -c "! grep -n 'cfg->token[^s]' '$ROOT'/server/*.c && grep -q 'r->tok = srv_auth_find(cfg->tokens, cfg->n_tokens, t, n);' '$ROOT/server/srv_http.c' && sed -n '/^int srv_auth_find/,/^}/p' '$ROOT/server/srv_auth.c' | grep -q 'srv_ct_equal(s, len, t\\[i\\].secret' && ! sed -n '/^int srv_auth_find/,/^}/p' '$ROOT/server/srv_auth.c' | grep -q 'break\\|return i\\|strcmp\\|memcmp'"
check "srv_ct_equal has no early exit" sh -c "sed -n '/^int srv_ct_equal/,/^}/p' '$ROOT/server/srv_util.c' | grep -q 'diff |=' && ! sed -n '/^int srv_ct_equal/,/^}/p' '$ROOT/server/srv_util.c' | grep -q 'memcmp\\|strcmp\\|return 0'"
check "loopback is the built-in listen address" grep -q '#define SRV_DEFAULT_LISTEN "127.0.0.1:8080"' "$ROOT/server/srv_config.h"
check "the shipped config listens on loopback" sh -c "! grep -E '^[[:space:]]*listen[[:space:]]*=' '$ROOT/config/velumd.conf' | grep -vq '127.0.0.1\\|localhost\\|\\[::1\\]'"
"$VELUMD" --help >"$TMP/help" 2>&1
check "--help names the loopback default" grep -q '127.0.0.1:8080' "$TMP/help"

# --- token ---
D=$TMP/d
printf 'secret-token-0123456789\n' >"$TMP/token"
printf 'file_size_limit = 64M\nmemory_limit = 1G\nmax_body = 64K\n' >"$TMP/sec.conf"
start_daemon "$D" --workers 1 --token-file "$TMP/token" --config "$TMP/sec.conf"
A='Authorization: Bearer secret-token-0123456789'
for bad in Xecret-token-0123456789 secret-token-012345678X secret-token-012345678 \
    secret-token-0123456789X 'secret-token-0123456789 x'; do
    req GET /v1/service-info -H "Authorization: Bearer $bad"
    expect_problem "token '$bad' refused" 401
done
req GET /v1/jobs -H 'Authorization: bearer secret-token-0123456789'
expect "scheme name is case-insensitive" 200

# a finished job to aim at
submit "$SPECS/quick.json" -H "$A"
J=$JOB
n=0
while [ "$(curl -s -H "$A" "$BASE/v1/jobs/$J" | jq -r .state)" != succeeded ] && [ $n -lt 300 ]; do
    sleep 0.1
    n=$((n + 1))
done
check "the target job succeeded" [ "$(curl -s -H "$A" "$BASE/v1/jobs/$J" | jq -r .state)" = succeeded ]

# --- path traversal ---
LONG=$(head -c 4000 /dev/zero | tr '\0' a)
for p in "files/../../velum.db" "files/..%2f..%2fvelum.db" "files/%2e%2e/%2e%2e/velum.db" \
    "files/%252e%252e%252fvelum.db" "files/spec.json%00" "files/spec.json%00.txt" \
    "files/..%5c..%5cvelum.db" "files/%2fetc%2fpasswd" "files//etc/passwd" "files/./spec.json" \
    "files/$LONG" "files/result.h5/../../../velum.db" "files/.result.h5.tmp" "files/stderr.txt/"; do
    req GET "/v1/jobs/$J/$p" -H "$A"
    case "$CODE" in
        404 | 400 | 414 | 431) ok "traversal ${p%"${p#????????????????????????????????????????}"} -> $CODE" ;;
        *) fail "traversal $p: got $CODE" ;;
    esac
    if grep -q 'SQLite format\|root:' "$TMP/body"; then
        fail "traversal $p served a file outside the job"
    fi
done
for id in "..%2f..%2fvelum.db" "..%252f..%252fvelum.db" "%2e%2e" "$J%00" "$LONG"; do
    req GET "/v1/jobs/$id/files/spec.json" -H "$A"
    case "$CODE" in
        404 | 414 | 431) ok "id ${id%"${id#????????????????????????}"} -> $CODE" ;;
        *) fail "id $id: got $CODE" ;;
    esac
done
req GET "/v1/jobs/$J/files/spec.json" -H "$A"
expect "a listed file is served" 200

# a symlink planted in a job folder is not followed
submit "$SPECS/quick.json" -H "$A" -H 'Idempotency-Key: sym'
K=$JOB
n=0
while [ "$(curl -s -H "$A" "$BASE/v1/jobs/$K" | jq -r .terminal)" != true ] && [ $n -lt 300 ]; do
    sleep 0.1
    n=$((n + 1))
done
rm -f "$D/jobs/$K/log.txt" "$D/jobs/$K/preview.svg"
ln -s /etc/passwd "$D/jobs/$K/log.txt"
ln -s /etc/passwd "$D/jobs/$K/preview.svg"
req GET "/v1/jobs/$K/log" -H "$A"
check "a symlinked log.txt is not followed" sh -c "! grep -q 'root:' '$TMP/body'"
req GET "/v1/jobs/$K/files/preview.svg" -H "$A"
check "a symlinked preview.svg is not served ($CODE)" sh -c "[ $CODE = 404 ] && ! grep -q 'root:' '$TMP/body'"
req GET "/v1/jobs/$K/files" -H "$A"
check "the listing leaves symlinks out" sh -c "! jq -r '.files[].name' '$TMP/body' | grep -q 'preview.svg\\|log.txt'"

# --- JSON limits ---
val() { # description file expected-code
    req POST /v1/validate -H "$A" -H 'Content-Type: application/json' --data-binary "@$2"
    expect_problem "$1" "$3"
}
head -c 70000 /dev/zero | tr '\0' ' ' >"$TMP/big.json"
printf '{}' >>"$TMP/big.json"
val "body over max_body (64 KiB here)" "$TMP/big.json" 413
req GET /health
expect "serving after the 413" 200
/usr/bin/python3 -c "
import json, sys
base = json.load(open('$SPECS/quick.json'))
def w(name, obj=None, text=None):
    open('$TMP/' + name + '.json', 'w').write(text if text is not None else json.dumps(obj))
deep = {}
cur = deep
for i in range(40):
    cur['a'] = {}
    cur = cur['a']
b = dict(base); b['x'] = deep; w('deep40', b)
w('deep3000', text='[' * 3000 + ']' * 3000)
t = json.dumps(base)
w('nan', text=t.replace('300.0', 'NaN'))
w('inf', text=t.replace('300.0', 'Infinity'))
w('e999', text=t.replace('300.0', '1e999'))
def mod(name, path, v, src=base):
    s = json.loads(json.dumps(src)); o = s
    for k in path[:-1]: o = o[k]
    o[path[-1]] = v; w(name, s)
mod('cells_huge', ['geometry', 'cells'], [10**12, 4])
mod('cells_int64', ['geometry', 'cells'], [9223372036854775807, 4])
mod('frames_huge', ['output', 'frames'], 10**9)
mod('width_huge', ['geometry', 'width'], 1e308)
mod('steps_huge', ['solver', 'max_steps'], 1e300)
mod('mem_2048', ['geometry', 'cells'], [2048, 2048])
peri = {'model': 'peridynamic', 'geometry': {'shape': 'rectangle', 'width': 0.1, 'height': 0.05, 'spacing': 0.005},
        'material': {'law': 'bond_based', 'young': 1e9, 'density': 1000, 'thickness': 1e-3, 'horizon_factor': 3.015},
        'boundary': [{'edge': 'left', 'type': 'fixed'}], 'solver': {'end_time': 1e-5}}
w('peri_ok', peri)
mod('spacing_tiny', ['geometry', 'spacing'], 1e-300, peri)
mod('horizon_huge', ['material', 'horizon_factor'], 1e6, peri)
mod('end_time_huge', ['solver', 'end_time'], 1e300, peri)
mod('dt_huge', ['solver', 'dt'], 1e300, peri)
mod('spacing_mem', ['geometry', 'spacing'], 2e-5, peri)
"
val "nesting 40 levels" "$TMP/deep40.json" 422
check "nesting problem says so" sh -c "jq -r '.errors[].message' '$TMP/body' | grep -q 'nested more than 32'"
val "nesting 3000 levels" "$TMP/deep3000.json" 400
val "NaN" "$TMP/nan.json" 400
val "Infinity" "$TMP/inf.json" 400
val "1e999" "$TMP/e999.json" 400
# every one of these sizes is a 422 that names its pointer
sized() { # description file pointer
    val "$1" "$2" 422
    check "$1 names $3" sh -c "jq -r '.errors[].pointer' '$TMP/body' | grep -qx '$3'"
}
sized "cells 1e12" "$TMP/cells_huge.json" /geometry/cells/0
sized "cells 2^63-1" "$TMP/cells_int64.json" /geometry/cells/0
sized "frames 1e9" "$TMP/frames_huge.json" /output/frames
sized "max_steps 1e300" "$TMP/steps_huge.json" /solver/max_steps
sized "spacing 1e-300" "$TMP/spacing_tiny.json" /geometry/spacing
sized "horizon_factor 1e6" "$TMP/horizon_huge.json" /material/horizon_factor
sized "end_time 1e300" "$TMP/end_time_huge.json" /solver/end_time
sized "dt 1e300" "$TMP/dt_huge.json" /solver/dt
req POST /v1/validate -H "$A" -H 'Content-Type: application/json' --data-binary "@$TMP/width_huge.json"
check "width 1e308: refused or sized safely ($CODE)" sh -c "[ $CODE = 422 ] || [ $CODE = 200 ]"
req POST /v1/validate -H "$A" -H 'Content-Type: application/json' --data-binary "@$TMP/peri_ok.json"
expect "a small peridynamic spec is valid" 200
# memory estimate against memory_limit = 1 GiB: 2048 x 2048 cells (~3 GiB, under the model's own 16 GiB ceiling) and a 2e-5 m lattice
sized "2048 x 2048 membrane over memory_limit" "$TMP/mem_2048.json" /geometry/cells
check "the problem names the memory limit" sh -c "jq -r '.errors[].message' '$TMP/body' | grep -q 'memory_limit'"
sized "fine lattice over memory_limit" "$TMP/spacing_mem.json" /geometry/spacing
req GET /v1/jobs -H "$A"
N=$(jq '.jobs | length' "$TMP/body")
submit "$TMP/mem_2048.json" -H "$A"
expect_problem "submitting it is refused before queueing" 422
req GET /v1/jobs -H "$A"
check "nothing was queued" [ "$(jq '.jobs | length' "$TMP/body")" = "$N" ]
req GET /health
expect "daemon still serving" 200
stop_daemon
check "clean stop" [ "$STOP_RC" = 0 ]
finish
