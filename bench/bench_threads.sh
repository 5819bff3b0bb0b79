#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_threads.sh: solver.threads scaling, 1 and 2 OpenMP threads (velum-solve --threads N),
# for a membrane job (dynamic relaxation, neo-Hookean sheet under pressure, 56 x 56 cells;
# tests/api/specs/medium.json) and a peridynamic one (the elastic tearing example at a coarser
# spacing). Prints a table: steps, solve seconds (median of REPS runs, min-max), speed-up over
# 1 thread, nanoseconds per node-step, the report's
# plan.bytes, and how the result compares with the 1-thread run (max |difference| of every
# field in result.h5 over the field's max |value|: 0 = bitwise identical). A third row per
# model repeats 2 threads with OMP_WAIT_POLICY=passive.
# Timings depend on what else runs: the header prints the cores and the load average; never
# pass/fail on time. Usage: sh bench/bench_threads.sh [REPS]   (default 3)
set -eu
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
SOLVE=$BUILD/bin/velum-solve
REPS=${1:-3}
PY=/usr/bin/python3
[ -x "$SOLVE" ] || { echo "build velum-solve first (make)"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cp tests/api/specs/medium.json "$tmp/membrane.json"
jq '.geometry.spacing = 0.001 | .solver.end_time = 1.0e-4 | .output.frames = 2' \
    config/examples/peri_tear_elastic.json >"$tmp/peri.json"

echo "solver.threads scaling: $(nproc) cores online, load average $(cut -d' ' -f1-3 /proc/loadavg)," \
     "$REPS runs per row"
printf '%-12s %9s %8s %8s %16s %8s %12s %12s %14s\n' model threads steps solve_s "min-max" \
    speedup ns/node-step plan_bytes vs_1_thread

# Rows: 1 thread, 2 threads, and 2 threads with OMP_WAIT_POLICY=passive (threads sleep at a
# barrier instead of spinning: what matters when the cores are shared with other processes).
for model in membrane peri; do
    for row in 1 2 2p; do
        t=${row%p}
        policy=${OMP_WAIT_POLICY:-}
        [ "$row" = 2p ] && policy=passive
        walls=""
        for rep in $(seq 1 "$REPS"); do
            rm -rf "$tmp/out-$model-$row"
            mkdir -p "$tmp/out-$model-$row"
            if ! env ${policy:+OMP_WAIT_POLICY=$policy} "$SOLVE" "$tmp/$model.json" \
                --out "$tmp/out-$model-$row" --threads "$t" --quiet >"$tmp/err" 2>&1; then
                echo "$model --threads $t failed: $(tail -n 1 "$tmp/err")"
                continue 2
            fi
            walls="$walls $(jq '.phases.solve' "$tmp/out-$model-$row/report.json")"
        done
        $PY - "$model" "$row" "$tmp/out-$model-1" "$tmp/out-$model-$row" "$tmp/base-$model" $walls <<'PY'
import json, os, statistics, sys
import h5py, numpy as np
model, row, d1, dt, base = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5]
t = int(row.rstrip("p"))
walls = [float(w) for w in sys.argv[6:]]
r = json.load(open(os.path.join(dt, "report.json")))
if r.get("threads") != t:
    print(f"{model}: report says {r.get('threads')} threads, asked for {t}")
    sys.exit(0)
w = statistics.median(walls)
if row == "1":
    open(base, "w").write(repr(w))
w1 = float(open(base).read())
items = r.get("nodes", 0)
steps = r["steps"]
cmp = "-"
if row != "1":
    worst = 0.0
    with h5py.File(os.path.join(d1, "result.h5"), "r") as a, h5py.File(os.path.join(dt, "result.h5"), "r") as b:
        for name in a["fields"]:
            x, y = a["fields"][name][...], b["fields"][name][...]
            if x.shape != y.shape:
                worst = float("inf")
                break
            scale = float(np.max(np.abs(x))) or 1.0
            worst = max(worst, float(np.max(np.abs(x.astype(float) - y.astype(float)))) / scale)
    cmp = "bitwise" if worst == 0.0 else f"{worst:.1e}"
nsi = 1e9 * w / (items * steps) if items and steps else float("nan")
label = f"{t} passive" if row.endswith("p") else str(t)
print(f"{model:<12} {label:>9} {steps:8d} {w:8.3f} {min(walls):7.3f}-{max(walls):<8.3f} {w1 / w:8.2f} "
      f"{nsi:12.1f} {r['plan']['bytes']:12d} {cmp:>14}")
PY
    done
done
