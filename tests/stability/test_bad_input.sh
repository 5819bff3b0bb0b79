#!/bin/sh
# SPDX-License-Identifier: MIT
# test_bad_input.sh: what velum-solve does with bad input and a hostile file system
# (issue 2, "Bad input"): an invalid spec exits 2 listing every problem; a missing or unreadable
# spec, an output path that cannot be a folder, and a file-size limit hit while writing the
# result all exit 4 with a clear message and leave no result.h5 (and no temporary) behind.
set -u
cd "$(dirname "$0")/../.."
BUILD=${VELUM_BUILD:-build}
S=$BUILD/bin/velum-solve
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
check() { # description, condition (a shell expression)
    if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fail=1; fi
}

# 1. invalid spec: exit 2, all three problems, one line each
cat > "$T/bad.json" <<'J'
{"model": "membrane", "bogus": 1,
 "geometry": {"shape": "disk", "radius": -1, "cells": [4, 16]},
 "material": {"law": "neo_hookean", "shear_modulus": 1e5}}
J
"$S" "$T/bad.json" --out "$T/o1" 2>"$T/err1"; rc=$?
check "invalid spec exits 2" "[ $rc -eq 2 ]"
check "unknown key named by pointer" "grep -q '^/bogus: unknown key' '$T/err1'"
check "range problem named" "grep -q '^/geometry/radius: must be > 0' '$T/err1'"
check "missing key named" "grep -q '^/material/thickness: is required' '$T/err1'"
check "no output folder made for an invalid spec" "[ ! -e '$T/o1' ]"

# 1b. structural and cross-field problems in one answer (contract 2: every problem at once)
cat > "$T/mixed.json" <<'J'
{"model": "membrane", "bogus": 1,
 "geometry": {"shape": "annulus", "inner_radius": 0.5, "outer_radius": 0.2, "cells": [4, 16]},
 "material": {"law": "neo_hookean", "shear_modulus": -1e5, "thickness": 1e-3},
 "boundary": [{"edge": "outer", "type": "fixed"}, {"edge": "outer", "type": "fixed"}]}
J
"$S" --validate "$T/mixed.json" 2>"$T/errm" >/dev/null; rc=$?
check "mixed problems exit 2" "[ $rc -eq 2 ]"
check "structural problem listed" "grep -q '^/material/shear_modulus: must be > 0' '$T/errm'"
check "cross-field radius problem listed with it" "grep -q '^/geometry/inner_radius: must be < outer_radius' '$T/errm'"
check "conflicting edges listed with it" "grep -q '^/boundary/1/edge: edge outer already has a condition' '$T/errm'"

# 2. missing spec file: exit 4 and the path in the message
"$S" "$T/nope.json" --out "$T/o2" 2>"$T/err2"; rc=$?
check "missing spec exits 4" "[ $rc -eq 4 ]"
check "missing spec message names the file" "grep -q 'nope.json' '$T/err2'"

# 3. output path under a regular file: exit 4, clear message
GOOD=config/examples/twisted_annulus.json
: > "$T/afile"
"$S" "$GOOD" --out "$T/afile/out" --quiet 2>"$T/err3"; rc=$?
check "unusable output folder exits 4" "[ $rc -eq 4 ]"
check "unusable output folder message" "grep -qi 'not a directory\|cannot create' '$T/err3'"

# 4. file-size limit while writing result.h5 (like a full disk): exit 4, nothing half-written
mkdir -p "$T/o4"
( ulimit -f 8; exec "$S" "$GOOD" --out "$T/o4" --quiet ) 2>"$T/err4"; rc=$?
check "file-size limit exits 4" "[ $rc -eq 4 ]"
check "no result.h5 after a failed write" "[ ! -e '$T/o4/result.h5' ]"
check "no temporary left" "[ -z \"\$(ls -A '$T/o4' | grep tmp)\" ]"
check "the message says why" "grep -qi 'file too large\|no space\|cannot write' '$T/err4'"

# 5. a load past the limit point (a flat rubber disk under p a/(mu h) = 5): diverged, exit 3,
#    the reason in report.json, no result.h5
"$S" tests/stability/specs/balloon_burst.json --out "$T/o5" --quiet 2>"$T/err5"; rc=$?
check "no equilibrium exits 3" "[ $rc -eq 3 ]"
check "reported as diverged with the limit point named" \
      "/usr/bin/python3 -c \"import json,sys; t=json.load(open('$T/o5/report.json'))['termination']; sys.exit(not (t['reason']=='diverged' and 'limit point' in t['detail']))\""
check "no result.h5 for a diverged run" "[ ! -e '$T/o5/result.h5' ]"

# 6. step limit: not_converged, exit 3
/usr/bin/python3 -c "
import json; s=json.load(open('$GOOD')); s['solver']['max_steps']=20; json.dump(s, open('$T/short.json','w'))"
"$S" "$T/short.json" --out "$T/o6" --quiet; rc=$?
check "step limit exits 3" "[ $rc -eq 3 ]"
check "step limit reported as not_converged" "grep -q '\"not_converged\"' '$T/o6/report.json'"
exit $fail
