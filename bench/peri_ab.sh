#!/bin/sh
# SPDX-License-Identifier: MIT
# peri_ab.sh: two (or more) builds of velum-solve on the bench plate of peri_vs_lammps.sh, run
# alternately (A B A B ...) ROUNDS times in one shell, wall clock, so that both see the same
# state of a shared machine; prints every run's directed bond evaluations per second (report.json:
# bonds x steps / solve phase), each build's median and the paired ratios (run k of each build
# against run k of the first). Reports, never fails on speed.
# Environment: BUILDS ("build": directories with bin/velum-solve; the first is the reference),
# ROUNDS (8), THREADS (2), N (400: N x N nodes), STEPS (1000), LAW (pmb; ves, eps).
set -u
cd "$(dirname "$0")/.."
BUILDS=${BUILDS:-build}
ROUNDS=${ROUNDS:-8}
THREADS=${THREADS:-2}
N=${N:-400}
STEPS=${STEPS:-1000}
LAW=${LAW:-pmb}
PY=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$PY bench/peri_plate_spec.py "$N" "$STEPS" "$LAW" "$STEPS" >"$tmp/spec.json"
echo "peri A/B: ${N}x$N plate ($LAW), $STEPS steps, $THREADS thread(s), $ROUNDS rounds"
echo "builds: $BUILDS"
echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
: >"$tmp/rows"
for r in $(seq "$ROUNDS"); do
    for b in $BUILDS; do
        [ -x "$b/bin/velum-solve" ] || { echo "peri_ab: $b/bin/velum-solve not built"; exit 0; }
        rm -rf "$tmp/out"
        "$b/bin/velum-solve" "$tmp/spec.json" --out "$tmp/out" --quiet --threads "$THREADS" \
            >/dev/null 2>&1
        $PY -c "import json, sys; rep = json.load(open(sys.argv[2]))
print(sys.argv[1], sys.argv[3], rep['bonds']['evaluations_per_second'])" \
            "$b" "$tmp/out/report.json" "$r" >>"$tmp/rows"
    done
done
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
$PY - "$tmp/rows" $BUILDS <<'PY'
import sys, statistics as st
rows = [l.split() for l in open(sys.argv[1])]
builds = sys.argv[2:]
rate = {b: {} for b in builds}
for b, r, x in rows:
    rate[b][int(r)] = float(x)
ref = builds[0]
for b in builds:
    xs = [rate[b][k] for k in sorted(rate[b])]
    line = "%-40s median %.3e  runs %s" % (b, st.median(xs), " ".join("%.3e" % x for x in xs))
    if b != ref:
        q = [rate[b][k] / rate[ref][k] for k in sorted(rate[b]) if k in rate[ref]]
        line += "\n%-40s paired ratio to %s: median %.3f (%s)" % ("", ref, st.median(q),
                                                               " ".join("%.2f" % v for v in q))
    print(line)
PY
