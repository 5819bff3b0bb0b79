#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_bending.sh: cost of the bond-pair bending (docs/bending.md) beside the elastic membrane:
# a 200 x 200 rectangle (40,000 nodes, m = 3.015, 28 bonds per interior node), 200 steps of a
# drum-like load, run with "bending" false and true; median of 3 solve phases. Columns: directed
# bonds, bending pairs, steps, solve seconds, directed bond evaluations per second
# (bonds x steps / solve time, the report's bonds.evaluations_per_second) and the time per step
# relative to the membrane alone. A bending pair is evaluated three times per step (at its
# centre and at each end, so that the node loop needs no atomics).
set -eu
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
THREADS=${THREADS:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "peridynamic bending vs membrane, 200 x 200 nodes, m = 3.015, 200 steps, $THREADS thread(s)"
printf '%-18s %9s %9s %6s %9s %14s %9s\n' row bonds pairs steps solve_s bond_evals/s per_step
base=""
for bend in false true; do
    cat > "$tmp/spec.json" <<JSON
{"model": "peridynamic",
 "geometry": {"shape": "rectangle", "width": 0.2, "height": 0.2, "spacing": 0.001},
 "material": {"law": "bond_based", "young": 1e9, "density": 1000, "thickness": 0.0005,
              "bending": $bend},
 "loads": [{"type": "pressure", "value": 100}],
 "boundary": [{"edge": "all", "type": "fixed"}],
 "solver": {"end_time": 1e-4, "dt": 5e-7, "threads": $THREADS},
 "output": {"fields": ["displacement"], "frames": 1}}
JSON
    walls=""
    for rep in 1 2 3; do
        "$BUILD/bin/velum-solve" "$tmp/spec.json" --out "$tmp/out" --quiet
        walls="$walls $(/usr/bin/python3 -c "import json;print(json.load(open('$tmp/out/report.json'))['phases']['solve'])")"
    done
    base=$(/usr/bin/python3 - "$tmp/out/report.json" "$bend" "$base" $walls <<'PY'
import json, statistics, sys
r = json.load(open(sys.argv[1])); bend = sys.argv[2] == "true"
base = float(sys.argv[3]) if sys.argv[3] else None
w = statistics.median(float(x) for x in sys.argv[4:])
b = r["bonds"]; steps = r["steps"]
per = w / steps
rel = "1.00" if base is None else "%.2f" % (per / base)
name = "elastic + bending" if bend else "elastic membrane"
print("%-18s %9d %9d %6d %9.3f %14.3e %9s" % (name, b["directed"], b.get("bending_pairs", 0),
      steps, w, b["directed"] * steps / w, rel), file=sys.stderr)
print(per if base is None else base)
PY
)
done 2>&1
