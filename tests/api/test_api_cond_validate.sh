#!/bin/sh
# SPDX-License-Identifier: MIT
# test_api_cond_validate.sh: conditions checked at submission, not when the job runs, and a
# peridynamic region's conduction field through velumd (docs/job-spec.md, "Boundary",
# "Regions", "Imported meshes"; docs/thermal.md).
#
# POST /v1/jobs answers 422 problem+json, with the pointer and the message the run would give,
# for: two conditions fighting over a corner node of a membrane's imported mesh (the node named),
# two parts (from/to) of one mesh group that share a node, from/to on a group that is a closed loop,
# a point condition on a node of a mesh's group that another condition holds, two conditions
# fighting at a region's vertex, two parts of one region segment that touch (gmsh's nodes there
# are unknown before the job runs), a point beside a peridynamic rectangle too large to build at
# validation, two conditions fighting over a node of such a lattice (a rectangle's corner, parts
# of a region's segment); nothing is queued, and the valid neighbours of these validate. Then a peridynamic region in sunlight (conduction on gmsh's mesh
# of the region, interpolated to the lattice) runs to success, and result.h5 read back with h5py
# holds /fields/temperature at every node equal to the radiative equilibrium
# T^4 = T_amb^4 + a S / (sigma (e_f + e_b)) of the sheet, which has no thermal edge conditions.
. "$(dirname "$0")/lib.sh"

D=$TMP/d
start_daemon "$D" --workers 1
S=$ROOT/tests/specs/semantic

# refused SPEC POINTER TEXT...: a 422 whose error at POINTER has a message holding every TEXT
refused() {
    f=$1 ptr=$2
    shift 2
    name=$(basename "$f" .json)
    submit "$f"
    expect_problem "$name" 422
    msg=$(jq -r --arg p "$ptr" '[.errors[] | select(.pointer == $p) | .message][0] // ""' "$TMP/body")
    check "$name: an error at $ptr" [ -n "$msg" ]
    for t in "$@"; do
        case $msg in
        *"$t"*) ok "$name: the message says '$t'" ;;
        *) fail "$name: the message at $ptr lacks '$t': $msg" ;;
        esac
    done
}

refused "$S/mesh_membrane_groups_fight.json" /boundary/1 \
    "component x of the node at (0, 0) m" "/boundary/0 prescribes too"
refused "$S/mesh_membrane_point_fights_group.json" /boundary/1 \
    "component z of the node at (1, 0.375) m" "/boundary/0 prescribes too"
refused "$S/mesh_membrane_ranges_fight.json" /boundary/2 \
    "component z of the node at (0.5, 0) m" "/boundary/1 prescribes too"
refused "$S/mesh_range_closed_group.json" /boundary/0/from \
    "lines of group rim are not one open chain"
refused "$S/region_membrane_vertex_fight.json" /boundary/1 \
    "component x of the node at (0.2, 0) m" "/boundary/0 prescribes too"
refused "$S/region_membrane_parts_touch.json" /boundary/2 \
    "component z along segment top from 0.1 to 0.1 m" "/boundary/1 prescribes too"
refused "$S/region_membrane_parts_overlap.json" /boundary/2 \
    "along segment bottom from 0.1 to 0.12 m" "/boundary/1 prescribes too"
refused "$S/cond_peri_large_rectangle_point_misses.json" /boundary/1/point \
    "no node lies within 0.0005 m of (0.6, 0.1) m" "every node is at least 0.1 m away"
refused "$S/cond_peri_large_annulus_point_in_hole.json" /loads/0/point \
    "the nearest is (0, -0.05) m, 0.05 m away"
refused "$S/cond_peri_large_rectangle_fight.json" /boundary/1 \
    "component x of the node at (0.0005, 0.0005) m" "/boundary/0 prescribes too"
refused "$S/region_peri_large_parts_fight.json" /boundary/2 \
    "component z of the node at (5e-05, -0.01995) m" "/boundary/1 prescribes too"
check "nothing refused was queued (no job folder)" [ "$(ls "$D/jobs" 2>/dev/null | wc -l)" = 0 ]
req GET /v1/jobs
expect "list the jobs" 200
check "nothing refused was queued (no job listed)" [ "$(jf '.jobs | length')" = 0 ]

# the valid neighbours of the refused ones are accepted (validation only)
for v in region_membrane_parts_apart mesh_membrane_components_apart mesh_membrane_range_parts \
    peri_large_partial_conditions; do
    req POST /v1/validate -H 'Content-Type: application/json' \
        --data-binary "@$ROOT/tests/specs/valid/$v.json"
    expect "$v validates" 200
done

# a peridynamic region in sunlight: the temperature field read back from result.h5
submit "$ROOT/tests/api/specs/region_conduction_peri.json"
expect "submit a peridynamic region with conduction" 202
check "the conduction job succeeds" wait_state "$JOB" succeeded 120
req GET "/v1/jobs/$JOB/files/report.json"
expect "report.json" 200
NODES=$(jf .nodes)
check "report.thermal: converged" [ "$(jf .thermal.converged)" = true ]
req GET "/v1/jobs/$JOB/result"
expect "result.h5" 200
cp "$TMP/body" "$TMP/result.h5"
# Newton stops at a nodal heat imbalance of 1e-10 of the gross heat flow (docs/thermal.md), so
# a uniform field is within about 1e-10 / 4 of its root relatively (T^4 is fourth order in T);
# 1e-9 leaves room for the rounding of T^4 and of the interpolation's weights (which sum to 1).
check "/fields/temperature is the radiative equilibrium at every node" \
    /usr/bin/python3 - "$TMP/result.h5" "$NODES" "$ROOT/tests/api/specs/region_conduction_peri.json" <<'PY'
import json, sys
import h5py
import numpy as np
f = h5py.File(sys.argv[1], "r")
n = int(sys.argv[2])
spec = json.load(open(sys.argv[3]))
t = spec["temperature"]
T = np.asarray(f["fields/temperature"])
if T.shape != (n,) or f["mesh/reference"].shape[0] != n:
    sys.exit("temperature has shape %s, the lattice %d nodes" % (T.shape, n))
sigma, amb = 5.670374419e-8, 3.0
eps = t["emissivity_front"] + t["emissivity_back"]
Teq = (amb ** 4 + t["absorptivity"] * t["solar_flux"] / (sigma * eps)) ** 0.25
err = np.max(np.abs(T / Teq - 1))
print("T in [%.9g, %.9g] K, equilibrium %.9g K, largest relative difference %.2e"
      % (T.min(), T.max(), Teq, err))
sys.exit(0 if np.all(np.isfinite(T)) and err < 1e-9 else 1)
PY
finish
