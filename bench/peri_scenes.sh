#!/bin/sh
# SPDX-License-Identifier: MIT
# peri_scenes.sh: the peridynamic scene matrix. The bench plate of bench/peri_plate_spec.py (N x N
# nodes, 160,000 at N = 400) bare (elastic bonds) and with each feature alone
# (bench/peri_scene_spec.py lists them), and for the features LAMMPS PERI has (fixed edge by
# fix setforce, velocity edge, gravity by fix addforce, fracture, viscoelastic, plastic) the same
# scene in LAMMPS (bench/peri_scene.lmp), in the same run. Each repetition runs every scene once,
# one after the other (so a slow phase of a shared machine hits all rows alike); per row: the
# median directed bond evaluations per second (bonds counted from both ends x steps / solve
# phase; LAMMPS: its family size x steps / Loop time), the median of the per-repetition ratios to
# bare (time of bare / time of the scene, so 1.15 means 15 % slower) and to LAMMPS, the median
# peak RSS (/usr/bin/time, setup included) per node, and 2 threads against 1. Reports, never
# fails on speed; the targets (issue 20) are printed beside the figures.
# The machine's own two-core ceiling beside the two-thread ratio: in each repetition, right after
# a scene's one-thread run, two one-thread runs of it at once, pinned one to each of the first two
# CPUs (taskset); (rate_a + rate_b) / rate_alone is what two cores give on that scene when each
# runs as it does while the other is busy (shared caches, memory, clocks, the host), the most a
# two-thread team could reach.
# Environment: N (400), STEPS (200), REPS (3), THREADS ("1 2"; LAMMPS: MPI ranks), SCENES (all),
# NO_LAMMPS=1 skips LAMMPS, NO_PAIR=1 skips the ceiling runs, VELUM_BUILD (build).
set -u
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
SOLVE="$BUILD/bin/velum-solve"
PY=/usr/bin/python3
TIME=/usr/bin/time
N=${N:-400}
STEPS=${STEPS:-200}
REPS=${REPS:-3}
THREADS=${THREADS:-"1 2"}
SCENES=${SCENES:-$($PY bench/peri_scene_spec.py | cut -f1)}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -x "$SOLVE" ] || { echo "peri_scenes: $SOLVE not built (make all)"; exit 0; }
[ -x "$TIME" ] || { echo "peri_scenes: /usr/bin/time missing (Debian package time)"; exit 0; }
LMP=""
if [ "${NO_LAMMPS:-0}" != 1 ]; then
    if command -v lmp >/dev/null 2>&1; then
        LMP=$(command -v lmp)
    else
        echo "lmp not found (Debian package lammps, config/packages/bench.txt): LAMMPS columns empty"
    fi
fi

# the LAMMPS twin of a scene: "model scene s00", or nothing
twin() {
    case $1 in
    bare | fixed | velocity | gravity) echo "pmb $1 1" ;;
    fracture) echo "pmb bare 0.0005" ;;
    viscoelastic) echo "ves bare 0.0005" ;;
    plastic) echo "eps bare 0.0005" ;;
    esac
}

# one velum run -> "rate solve_s peak_kB nodes directed kernel"
velum_run() { # scene threads
    $PY bench/peri_scene_spec.py "$1" "$N" "$STEPS" >"$tmp/spec.json"
    rm -rf "$tmp/out"
    "$TIME" -f "%M" -o "$tmp/v.time" "$SOLVE" "$tmp/spec.json" --out "$tmp/out" --quiet \
        --threads "$2" >"$tmp/v.log" 2>&1 || { echo "velum $1 failed: $(tail -2 "$tmp/v.log")" >&2; return; }
    $PY - "$tmp/out/report.json" "$(tail -1 "$tmp/v.time")" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
print(r["bonds"]["evaluations_per_second"], r["phases"]["solve"], sys.argv[2], r["nodes"],
      r["bonds"]["directed"], r["bonds"]["kernel"].replace(" ", "_"))
PY
}

# two one-thread runs of a scene at once, one pinned to each of CPUs 0 and 1 -> "rate_a rate_b"
pair_run() { # scene
    $PY bench/peri_scene_spec.py "$1" "$N" "$STEPS" >"$tmp/pspec.json"
    rm -rf "$tmp/pa" "$tmp/pb"
    taskset -c 0 "$SOLVE" "$tmp/pspec.json" --out "$tmp/pa" --quiet --threads 1 >/dev/null 2>&1 &
    pa=$!
    taskset -c 1 "$SOLVE" "$tmp/pspec.json" --out "$tmp/pb" --quiet --threads 1 >/dev/null 2>&1
    wait "$pa" || return
    $PY - "$tmp/pa/report.json" "$tmp/pb/report.json" <<'PY'
import json, sys
print(*(json.load(open(f))["bonds"]["evaluations_per_second"] for f in sys.argv[1:]))
PY
}
PAIR=0
if [ "${NO_PAIR:-0}" != 1 ] && [ "$(nproc)" -ge 2 ] && command -v taskset >/dev/null 2>&1; then
    case " $THREADS " in *" 1 "*) PAIR=1 ;; esac
fi

# one LAMMPS run -> "rate loop_s peak_kB atoms bonds"
lammps_run() { # np model scene s00
    np=$1
    shift
    set -- -in "$PWD/bench/peri_scene.lmp" -log log.l -var N "$N" -var steps "$STEPS" \
        -var model "$1" -var scene "$2" -var s00 "$3"
    rm -f "$tmp/log.l"
    if [ "$np" = 1 ]; then
        (cd "$tmp" && "$TIME" -f "%M" -o l.time "$LMP" "$@" >/dev/null 2>&1)
    else
        (cd "$tmp" && "$TIME" -f "%M" -o l.time mpirun --allow-run-as-root --oversubscribe \
            -np "$np" --bind-to core "$LMP" "$@" >/dev/null 2>&1)
    fi
    loop=$(grep "Loop time" "$tmp/log.l" 2>/dev/null | awk '{print $4}')
    bonds=$(grep "total # of bonds" "$tmp/log.l" 2>/dev/null | awk '{print $NF}')
    atoms=$(grep "Loop time" "$tmp/log.l" 2>/dev/null | awk '{print $12}')
    [ -n "$loop" ] && [ -n "$bonds" ] &&
        awk -v l="$loop" -v b="$bonds" -v s="$STEPS" -v a="$atoms" -v m="$(tail -1 "$tmp/l.time")" \
            'BEGIN {printf "%.6e %s %s %s %s\n", b * s / l, l, m, a, b}'
}

echo "peridynamic scene matrix: ${N}x$N plate, $STEPS steps, $REPS repetitions, threads: $THREADS"
echo "($(uname -n), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'); build $BUILD)"
echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
: >"$tmp/rows"
for t in $THREADS; do
    for rep in $(seq "$REPS"); do
        for sc in $SCENES; do
            set -- $(velum_run "$sc" "$t")
            [ $# -ge 6 ] && echo "velum $sc $t $rep $*" >>"$tmp/rows"
            if [ "$PAIR" = 1 ] && [ "$t" = 1 ]; then
                set -- $(pair_run "$sc")
                [ $# -ge 2 ] && echo "pair $sc $t $rep $*" >>"$tmp/rows"
            fi
            tw=$(twin "$sc")
            if [ -n "$LMP" ] && [ -n "$tw" ]; then
                set -- $(lammps_run "$t" $tw)
                [ $# -ge 5 ] && echo "lammps $sc $t $rep $*" >>"$tmp/rows"
            fi
        done
    done
done
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
$PY - "$tmp/rows" "$SCENES" <<'PY'
import statistics as st, sys, subprocess
rows = [l.split() for l in open(sys.argv[1])]
scenes = sys.argv[2].split()
feat = dict(l.split("\t", 1) for l in subprocess.run(
    [sys.executable, "bench/peri_scene_spec.py"], capture_output=True, text=True).stdout.splitlines())
rate, peak, nodes, kern, pair = {}, {}, {}, {}, {}
for r in rows:
    code, sc, t, rep = r[0], r[1], int(r[2]), int(r[3])
    if code == "pair":
        pair[(sc, rep)] = float(r[4]) + float(r[5]); continue
    rate[(code, sc, t, rep)] = float(r[4])
    peak[(code, sc, t, rep)] = float(r[6])
    if code == "velum":
        nodes[sc] = int(r[7]); kern[sc] = r[9]
threads = sorted({k[2] for k in rate})
def reps(code, sc, t):
    return sorted(k[3] for k in rate if k[:3] == (code, sc, t))
def med(code, sc, t, d=rate):
    v = [d[(code, sc, t, k)] for k in reps(code, sc, t)]
    return st.median(v) if v else None
def paired(a, b, t):  # median over repetitions of rate(a) / rate(b)
    q = [rate[a + (t, k)] / rate[b + (t, k)] for k in reps(*a, t) if b + (t, k) in rate]
    return st.median(q) if q else None
ELASTIC = {"fixed", "velocity", "harmonic", "traction", "gravity", "impactor", "notch"}
print()
print("rate: directed bond evaluations per second, median; x bare: bare's rate / the scene's (slowdown"
      " per bond),\nmedian of the paired repetitions; x LAMMPS: velum's rate / LAMMPS's; B/node: peak"
      " RSS / nodes")
print("%-12s %2s %8s %10s %7s %10s %8s %8s  %s" % ("scene", "th", "nodes", "rate", "x bare",
      "LAMMPS", "x LAMMPS", "B/node", "features (kernel)"))
for t in threads:
    for sc in scenes:
        v = med("velum", sc, t)
        if v is None:
            print("%-12s %2d  (no result)" % (sc, t)); continue
        rb = paired(("velum", "bare"), ("velum", sc), t)
        lm = med("lammps", sc, t)
        rl = paired(("velum", sc), ("lammps", sc), t)
        pk = med("velum", sc, t, peak)
        print("%-12s %2d %8d %10.3e %7s %10s %8s %8.0f  %s (%s)" % (sc, t, nodes[sc], v,
              "%.3f" % rb if rb else "-", "%.3e" % lm if lm else "-", "%.1f" % rl if rl else "-",
              pk * 1024 / nodes[sc], feat.get(sc, ""), kern[sc]))
if len(threads) > 1:
    t1, t2 = threads[0], threads[-1]
    print()
    print("%d threads / %d thread (ratio of the medians; target >= 1.85 at 160k nodes); ceiling: two"
          " one-thread runs at once, one per CPU,\n(rate_a + rate_b) / the one-thread rate of the same"
          " repetition, median; share: the ratio / the ceiling" % (t2, t1))
    for sc in scenes:
        a, b = med("velum", sc, t1), med("velum", sc, t2)
        if not (a and b):
            continue
        q = [pair[(sc, k)] / rate[("velum", sc, t1, k)] for k in reps("velum", sc, t1)
             if (sc, k) in pair]
        cl = st.median(q) if q else None
        print("  %-12s %.2f%s" % (sc, b / a, "   ceiling %.2f   share %.3f" % (cl, b / a / cl)
                                 if cl else ""))
print()
print("targets (issue 20): elastic features (%s) <= 1.15 x bare; pressure, press_held <= 1.3;"
      " x LAMMPS >= 20;"
      % ", ".join(sorted(ELASTIC)))
print("peak RSS of the elastic-brittle plate (fracture row, 1 thread) <= 486 B/node")
for t in threads:
    for sc in scenes:
        rb = paired(("velum", "bare"), ("velum", sc), t)
        if rb is None or sc == "bare":
            continue
        lim = 1.15 if sc in ELASTIC else 1.3 if sc in ("pressure", "press_held") else None
        if lim:
            print("  %-12s %d th: %.3f x bare (<= %.2f) %s" % (sc, t, rb, lim,
                  "met" if rb <= lim else "missed"))
        rl = paired(("velum", sc), ("lammps", sc), t)
        if rl:
            print("  %-12s %d th: %.1f x LAMMPS (>= 20) %s" % (sc, t, rl, "met" if rl >= 20 else "missed"))
pk = med("velum", "fracture", threads[0], peak)
if pk:
    b = pk * 1024 / nodes["fracture"]
    print("  fracture     peak RSS %.0f B/node (<= 486) %s" % (b, "met" if b <= 486 else "missed"))
PY
exit 0
