#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_membrane.sh: dynamic relaxation cost against grid size (issue 6) on the Lame annulus
# (tension-field wrinkling, physics.md B7), Hencky's disk (B6) and a square sheet pulled at its
# four corners (wrinkled along the edges; no reference): nodes along a side, steps to converge
# (fine grid, and on the coarser grids of the sequencing), the work in fine-grid steps (fine steps
# plus the coarse levels' cell-steps over the fine grid's cells; issue 20 asks for at most 1.2x
# per doubling on the wrinkled sheets), wall time of the solve (median of 3 below 16,384 cells, one
# run above), ns per node-step, and the true error against the analytic reference; after each
# problem's table, the growth of the work per doubling of the cells along a side.
# BENCH_LARGE=1 adds the 512^2-node grids (minutes each); BENCH_POLAR and BENCH_SQUARE replace
# the lists of cells (e.g. BENCH_POLAR="8,32 16,64"). BENCH_METHOD=nonlinear_cg runs every spec with
# that solver.method (docs/membrane.md) and adds the fine level's preconditioner work (its CPU
# time in mean force evaluations, report.nonlinear_cg.preconditioner_fine_steps) to the work.
set -eu
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
polar=${BENCH_POLAR:-"16,64 32,128 64,256 128,512"}
square=${BENCH_SQUARE:-"32,32 64,64 128,128 256,256"}
[ "${BENCH_LARGE:-0}" = 1 ] && polar="$polar 256,1024" && square="$square 512,512"
label=DR
[ "${BENCH_METHOD:-dynamic_relaxation}" = nonlinear_cg ] && label="nonlinear CG (solver.method nonlinear_cg)"
for problem in lame hencky corners; do
    sizes=$polar
    if [ $problem = corners ]; then
        sizes=$square
        spec=bench/specs/corner_square.json
        echo "membrane $label, square sheet 1 x 1 pulled at its corners (stretch 1.002, SVK), tolerance 1e-9, 1 thread"
    elif [ $problem = lame ]; then
        spec=bench/specs/lame_annulus.json
        echo "membrane $label, Lame annulus (R_in 0.1, R_out 0.47, T_in/T_out = 4, SVK), tolerance 1e-9, 1 thread"
    else
        spec=bench/specs/hencky_disk.json
        echo "membrane $label, Hencky disk (SVK, nu 0.3, q a/(E h) = 1e-4, dead load), tolerance 1e-10, 1 thread"
    fi
    printf '  %-10s %8s %7s %8s %8s %8s %10s %9s %10s\n' cells nodes side steps coarse work wall_s ns/n-step l2_error
    : > "$tmp/works"
    for c in $sizes; do
        /usr/bin/python3 - "$spec" "$c" "$tmp/spec.json" "${BENCH_METHOD:-dynamic_relaxation}" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); s["geometry"]["cells"] = [int(v) for v in sys.argv[2].split(",")]
if sys.argv[4] != "dynamic_relaxation": s["solver"]["method"] = sys.argv[4]
json.dump(s, open(sys.argv[3], "w"))
PY
        walls=""
        reps=3
        n1=${c%,*}
        n2=${c#*,}
        [ $((n1 * n2)) -ge 16384 ] && reps=1
        i=0
        while [ $i -lt $reps ]; do
            "$BUILD/bin/velum-solve" "$tmp/spec.json" --out "$tmp/out" --quiet
            walls="$walls $(/usr/bin/python3 -c "import json;print(json.load(open('$tmp/out/report.json'))['phases']['solve'])")"
            i=$((i + 1))
        done
        /usr/bin/python3 - "$tmp/out/report.json" "$c" "$tmp/works" $walls <<'PY'
import json, math, statistics, sys
r = json.load(open(sys.argv[1])); walls = [float(w) for w in sys.argv[4:]]
w = statistics.median(walls); n1, n2 = map(int, sys.argv[2].split(","))
nodes = r["nodes"]; side = math.sqrt(nodes); sq = r["sequencing"]
l2 = "%10.2e" % r["error"]["l2"] if "error" in r else "%10s" % "-"
work = r["steps"] + sq.get("coarse_work_fine_steps", 0) + r.get("nonlinear_cg", {}).get("preconditioner_fine_steps", 0)
print("  %-10s %8d %7.0f %8d %8d %8.0f %10.3f %9.1f %s" % ("%dx%d" % (n1, n2), nodes, side, r["steps"],
      sq["coarse_steps"], work, w, 1e9 * w / (nodes * r["steps"]), l2))
open(sys.argv[3], "a").write("%.6g\n" % work)
PY
    done
    /usr/bin/python3 - "$tmp/works" <<'PY'
import sys
w = [float(v) for v in open(sys.argv[1]).read().split()]
print("  growth per doubling of the work: " + "  ".join("%.2f" % (b / a) for a, b in zip(w, w[1:])))
PY
done
