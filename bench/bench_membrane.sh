#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_membrane.sh: dynamic relaxation cost against grid size (issue 6) on the Lame annulus
# (tension-field wrinkling, physics.md B7) and Hencky's disk (B6): nodes along a side, steps to
# converge (fine grid, and on the coarser grids of the sequencing), wall time of the solve
# (median of 3 below 20 k nodes, one run above), ns per node-step, and the true error against
# the analytic reference. Steps should grow about linearly with the nodes along a side.
# BENCH_LARGE=1 adds the 512^2-node grids (minutes each).
set -eu
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sizes="16,64 32,128 64,256 128,512"
[ "${BENCH_LARGE:-0}" = 1 ] && sizes="$sizes 256,1024"
for problem in lame hencky; do
    if [ $problem = lame ]; then
        spec=bench/specs/lame_annulus.json
        echo "membrane DR, Lame annulus (R_in 0.1, R_out 0.47, T_in/T_out = 4, SVK), tolerance 1e-9, 1 thread"
    else
        spec=bench/specs/hencky_disk.json
        echo "membrane DR, Hencky disk (SVK, nu 0.3, q a/(E h) = 1e-4, dead load), tolerance 1e-10, 1 thread"
    fi
    printf '  %-10s %8s %7s %8s %8s %10s %9s %10s\n' cells nodes side steps coarse wall_s ns/n-step l2_error
    for c in $sizes; do
        /usr/bin/python3 - "$spec" "$c" "$tmp/spec.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); s["geometry"]["cells"] = [int(v) for v in sys.argv[2].split(",")]
json.dump(s, open(sys.argv[3], "w"))
PY
        walls=""
        reps=3
        n1=${c%,*}
        [ "$n1" -ge 64 ] && reps=1
        i=0
        while [ $i -lt $reps ]; do
            "$BUILD/bin/velum-solve" "$tmp/spec.json" --out "$tmp/out" --quiet
            walls="$walls $(/usr/bin/python3 -c "import json;print(json.load(open('$tmp/out/report.json'))['phases']['solve'])")"
            i=$((i + 1))
        done
        /usr/bin/python3 - "$tmp/out/report.json" "$c" $walls <<'PY'
import json, math, statistics, sys
r = json.load(open(sys.argv[1])); walls = [float(w) for w in sys.argv[3:]]
w = statistics.median(walls); n1, n2 = map(int, sys.argv[2].split(","))
nodes = r["nodes"]; side = math.sqrt(nodes)
print("  %-10s %8d %7.0f %8d %8d %10.3f %9.1f %10.2e" % ("%dx%d" % (n1, n2), nodes, side, r["steps"],
      r["sequencing"]["coarse_steps"], w, 1e9 * w / (nodes * r["steps"]), r["error"]["l2"]))
PY
    done
done
