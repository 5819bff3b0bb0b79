#!/bin/sh
# SPDX-License-Identifier: MIT
# peri_step_cpu.sh: what one velum-solve step of the LAMMPS PERI plate costs end to end (the spec
# of bench/peri_vs_lammps.sh, elastic+fracture bonds unless LAW says, one thread) in CPU time, so that a shared
# machine's time slices do not count: the CPU time (user + sys) of an S2-step run less that of an
# S1-step run of the same plate, over S2 - S1 steps. Setup and output cancel; both runs sample
# the history every 10th step (S1 >= 200), so the per-step cost includes the samples. The solve
# phase's wall time of the S1-step run is printed beside it. Builds are interleaved (A B A B ...)
# REPS times; prints the minimum and median per step and the directed bond evaluations per
# second they give. Reports, never fails on speed.
# Environment: BUILDS ("build": directories with bin/velum-solve), REPS (3), SIZES ("200 400"),
# S1 (200), S2 (1000), LAW (pmb; ves or eps: peri_vs_lammps.sh's viscoelastic or plastic bonds).
set -u
cd "$(dirname "$0")/.."
BUILDS=${BUILDS:-build}
REPS=${REPS:-3}
SIZES=${SIZES:-"200 400"}
S1=${S1:-200}
S2=${S2:-1000}
LAW=${LAW:-pmb}
PY=/usr/bin/python3
TIME=/usr/bin/time
[ -x "$TIME" ] || { echo "peri_step_cpu: /usr/bin/time missing (Debian package time)"; exit 0; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

spec() { # N steps -> stdout (peri_vs_lammps.sh's plate and pulse, the pulse of S1 steps)
    $PY bench/peri_plate_spec.py "$1" "$2" "$LAW" "$S1"
}

echo "end-to-end step of the peridynamic plate ($LAW bonds) in CPU time ($(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')), one thread"
echo "per step = (CPU(S2 = $S2 steps) - CPU(S1 = $S1 steps)) / (S2 - S1); wall = solve phase of the S1-step run / S1"
echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
: >"$tmp/rows"
for N in $SIZES; do
    spec "$N" "$S1" >"$tmp/s1_$N.json"
    spec "$N" "$S2" >"$tmp/s2_$N.json"
done
for rep in $(seq "$REPS"); do
    for N in $SIZES; do
        for b in $BUILDS; do
            [ -x "$b/bin/velum-solve" ] || { echo "peri_step_cpu: $b/bin/velum-solve not built"; continue; }
            line="$b $N"
            for s in 1 2; do
                rm -rf "$tmp/out"
                "$TIME" -f "%U %S" -o "$tmp/time" "$b/bin/velum-solve" "$tmp/s${s}_$N.json" --out "$tmp/out" \
                    --quiet --threads 1 >/dev/null 2>&1
                line="$line $($PY -c "import json,sys; r=json.load(open('$tmp/out/report.json')); u,t=open('$tmp/time').read().split()[-2:]; print(float(u)+float(t), r['phases']['solve'], r['bonds']['directed'])")"
            done
            echo "$line" >>"$tmp/rows"
        done
    done
done
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
$PY - "$tmp/rows" "$S1" "$S2" <<'PY'
import sys, statistics as st
s1, s2 = int(sys.argv[2]), int(sys.argv[3])
d = {}
for l in open(sys.argv[1]):
    b, N, c1, w1, nb, c2, w2, _ = l.split()
    d.setdefault((b, int(N)), []).append(((float(c2) - float(c1)) / (s2 - s1), float(w1) / s1, int(nb)))
print("%-28s %9s %22s %24s %22s" % ("build", "particles", "CPU ms/step min / med", "bond evals/s min / med", "wall ms/step min / med"))
for (b, N), v in d.items():
    c = [x[0] for x in v]; w = [x[1] for x in v]; nb = v[0][2]
    print("%-28s %9d %10.3f / %8.3f %12.3g / %9.3g %10.3f / %8.3f" % (b, N * N, 1e3 * min(c), 1e3 * st.median(c),
          nb / min(c), nb / st.median(c), 1e3 * min(w), 1e3 * st.median(w)))
PY
