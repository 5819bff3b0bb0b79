#!/bin/sh
# SPDX-License-Identifier: MIT
# test_peri_validate.sh: the peridynamic semantic checks (vl_peri_validate) through
# velum-solve --validate: a dt above the stable bound names /solver/dt and the bound; a notch
# outside the sheet, an impactor smaller than the spacing or starting inside the sheet, and a
# lattice beyond VL_MAX_NODES are each reported at their own pointer; a good spec passes.
set -u
BUILD=${VELUM_BUILD:-build}
SOLVE=$BUILD/bin/velum-solve
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
base='"model":"peridynamic","material":{"law":"bond_based","young":1e9,"density":1000,"thickness":1e-3}'
geo='"geometry":{"shape":"rectangle","width":0.02,"height":0.01,"spacing":0.001'

expect() { # name exit-code pattern spec
    printf '%s\n' "$4" >"$tmp/s.json"
    "$SOLVE" --validate "$tmp/s.json" >"$tmp/out" 2>&1
    rc=$?
    if [ $rc -ne "$2" ] || ! grep -q -- "$3" "$tmp/out"; then
        echo "FAIL $1 (exit $rc, want $2, pattern '$3'):"; sed 's/^/    /' "$tmp/out"; fail=1
    else
        echo "ok   $1"
    fi
}
expect "good spec" 0 '"peridynamic"' "{$base,$geo},\"solver\":{\"end_time\":1e-5}}"
# stable bound of this 20 x 10 lattice is 1.131e-6 s (interior node, 36 bonds)
expect "dt above the bound" 2 '/solver/dt: dt = 2e-06 s is above the stable step bound 1.131' \
    "{$base,$geo},\"solver\":{\"end_time\":1e-5,\"dt\":2e-6}}"
expect "dt below the bound" 0 '"dt"' "{$base,$geo},\"solver\":{\"end_time\":1e-5,\"dt\":1e-6}}"
expect "notch outside" 2 '/geometry/notches/0: the notch does not cut the sheet' \
    "{$base,$geo,\"notches\":[{\"from\":[0.03,0.0],\"to\":[0.04,0.01]}]},\"solver\":{\"end_time\":1e-5}}"
expect "impactor radius" 2 '/loads/0/radius: impactor radius' \
    "{$base,$geo},\"loads\":[{\"type\":\"impactor\",\"radius\":1e-4,\"mass\":1,\"position\":[0.01,0.005,0.01],\"velocity\":[0,0,-1]}],\"solver\":{\"end_time\":1e-5}}"
expect "impactor inside the sheet" 2 '/loads/0/position: the impactor starts inside' \
    "{$base,$geo},\"loads\":[{\"type\":\"impactor\",\"radius\":0.003,\"mass\":1,\"position\":[0.01,0.005,0.001],\"velocity\":[0,0,-1]}],\"solver\":{\"end_time\":1e-5}}"
expect "too many nodes" 2 '/geometry/spacing: spacing 1e-06 m gives about' \
    "{$base,\"geometry\":{\"shape\":\"disk\",\"radius\":0.1,\"spacing\":1e-6},\"solver\":{\"end_time\":1e-5}}"
exit $fail
