#!/bin/sh
# SPDX-License-Identifier: MIT
# peri_vs_lammps.sh: the LAMMPS PERI plate (bench/anchors/lammps/in.plate.bench: one layer,
# spacing 0.5 mm, horizon 3.015 spacings, dt 1e-7 s, velocity Verlet) and the same plate in velum,
# one after the other in the same run, for peri/pmb vs elastic+fracture bonds (40,000 and 160,000
# particles), peri/ves vs viscoelastic and peri/eps vs plastic bonds (40,000), 1 and 2 threads
# (LAMMPS: 1 and 2 MPI ranks; Debian's build has no OPENMP package). For each: directed bond
# evaluations per second (particles x bonds per particle x steps / loop time, every bond counted
# from both ends, as LAMMPS counts its family), seconds per step, peak memory, the ratio, and the
# STREAM-like triad bandwidth beside it (bench/stream.c). Medians of REPS runs. Reports, never fails
# on speed. Environment: REPS (3), SIZES ("200 400"), THREADS ("1 2"), LAWS ("pmb ves eps"),
# SCALING ("200 400 800 1600": family-building cost per node), NO_LAMMPS=1 to skip LAMMPS.
set -u
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
SOLVE="$BUILD/bin/velum-solve"
PY=/usr/bin/python3
TIME=/usr/bin/time
REPS=${REPS:-3}
SIZES=${SIZES:-"200 400"}
THREADS=${THREADS:-"1 2"}
LAWS=${LAWS:-"pmb ves eps"}
SCALING=${SCALING:-"200 400 800 1600"}
IN=""
[ -f bench/anchors/lammps/in.plate.bench ] && IN=$(pwd)/bench/anchors/lammps/in.plate.bench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
[ -x "$SOLVE" ] || { echo "peri_vs_lammps: $SOLVE not built (make all)"; exit 0; }
[ -x "$TIME" ] || { echo "peri_vs_lammps: /usr/bin/time missing (Debian package time)"; exit 0; }

LMP=""
if [ "${NO_LAMMPS:-0}" != 1 ]; then
    if ! command -v lmp >/dev/null 2>&1; then
        echo "installing Debian's lammps (config/packages/bench.txt) ..."
        if [ "$(id -u)" = 0 ]; then
            apt-get install -y lammps >"$tmp/apt.log" 2>&1 || echo "apt-get install lammps failed (see below)"
        else
            echo "not root: cannot apt-get install lammps"
        fi
    fi
    command -v lmp >/dev/null 2>&1 && LMP=$(command -v lmp)
    [ -n "$IN" ] || { echo "in.plate.bench not found (bench/anchors/lammps): LAMMPS rows skipped"; LMP=""; }
fi

echo "peridynamic plate, velum vs LAMMPS PERI ($(uname -n), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'))"
echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
cc -O2 -fopenmp bench/stream.c -o "$tmp/stream" 2>/dev/null || echo "(bench/stream.c did not build)"
for t in $THREADS; do
    [ -x "$tmp/stream" ] && "$tmp/stream" "$t" 20 | tee -a "$tmp/stream.txt"
done

# the velum spec of the LAMMPS plate: same lattice, horizon, micromodulus (thickness = spacing,
# so V = a^3 and c = 9E/(pi h delta^3) = 18K/(pi delta^4) with E = 2K/3.015), critical stretch,
# dt, steps; the pulse: LAMMPS gives a Gaussian velocity of 0.2 m/s, velum an out-of-plane bump
# of the displacement that pulse makes over the run (0.2 m/s x steps x dt)
spec() { # N steps law -> stdout
    $PY bench/peri_plate_spec.py "$1" "$2" "$3"
}

# one velum run: prints "loop_s steps directed_bonds nodes peak_kb setup_s cpu_s"
velum_run() { # spec threads
    "$TIME" -f "%M %U %S" -o "$tmp/v.time" "$SOLVE" "$1" --out "$tmp/vout" --quiet --threads "$2" >/dev/null 2>&1
    $PY - "$tmp/vout/report.json" "$tmp/v.time" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); m, u, s = open(sys.argv[2]).read().split()[-3:]
print(r["phases"]["solve"], r["steps"], r["bonds"]["directed"], r["nodes"], m, r["phases"]["setup"],
      float(u) + float(s))
PY
}

# one LAMMPS run: prints "loop_s steps directed_bonds atoms peak_kb"
lammps_run() { # np N steps model
    if [ "$1" = 1 ]; then
        (cd "$tmp" && "$TIME" -f "%M" -o l.time "$LMP" -in "$IN" -log log.l -var N "$2" -var L 1 \
            -var steps "$3" -var model "$4" >/dev/null 2>&1)
    else
        (cd "$tmp" && "$TIME" -f "%M" -o l.time mpirun --allow-run-as-root --oversubscribe -np "$1" \
            --bind-to core "$LMP" -in "$IN" -log log.l -var N "$2" -var L 1 -var steps "$3" \
            -var model "$4" >/dev/null 2>&1)
    fi
    loop=$(grep "Loop time" "$tmp/log.l" | awk '{print $4}')
    bonds=$(grep "total # of bonds" "$tmp/log.l" | awk '{print $NF}')
    atoms=$(grep "Loop time" "$tmp/log.l" | awk '{print $12}')
    [ -n "$loop" ] && echo "$loop $3 $bonds $atoms $(tail -1 "$tmp/l.time")"
}

median() { sort -g | awk '{a[NR]=$1} END {if (NR) print a[int((NR+1)/2)]}'; }

row() { # code law threads N steps runner...
    code=$1 law=$2 t=$3 N=$4 steps=$5
    : >"$tmp/rows"
    for rep in $(seq "$REPS"); do
        if [ "$code" = velum ]; then
            spec "$N" "$steps" "$law" >"$tmp/spec.json"
            velum_run "$tmp/spec.json" "$t" >>"$tmp/rows"
        else
            lammps_run "$t" "$N" "$steps" "$law" >>"$tmp/rows"
        fi
    done
    [ -s "$tmp/rows" ] || { printf '%-6s %-4s %2s %8s  (no result)\n' "$code" "$law" "$t" "$((N * N))"; return; }
    loop=$(awk '{print $1}' "$tmp/rows" | median)
    peak=$(awk '{print $5}' "$tmp/rows" | median)
    set -- $(head -1 "$tmp/rows")
    awk -v c="$code" -v l="$law" -v t="$t" -v loop="$loop" -v st="$2" -v nb="$3" -v n="$4" \
        -v pk="$peak" -v reps="$(wc -l <"$tmp/rows")" -v all="$(awk '{printf "%s%.3g", (NR > 1 ? "," : ""), $1}' "$tmp/rows")" 'BEGIN {
        r = nb * st / loop
        printf "%-6s %-4s %2d %8d %6.2f %5d %8.3f %10.3e %9.3e %8.1f %9.1f  %s\n", c, l, t, n, nb / n, st, loop, loop / st, r, pk / 1024, 1e3 * pk / n, all }' | tee -a "$tmp/table"
}

echo
echo "directed bond evaluations per second = bonds (both ends) x steps / loop time (velum: solve phase; LAMMPS: Loop time); median of $REPS (all runs in the last column)"
printf '%-6s %-4s %2s %8s %6s %5s %8s %10s %9s %8s %9s  %s\n' code law th particles b/part steps loop_s s/step bondev/s peak_MB B/part loop_s_all
: >"$tmp/table"
for N in $SIZES; do
    steps=500
    [ "$N" -ge 400 ] && steps=200
    for t in $THREADS; do
        [ -n "$LMP" ] && row lammps pmb "$t" "$N" "$steps"
        row velum pmb "$t" "$N" "$steps"
    done
done
for law in $LAWS; do
    [ "$law" = pmb ] && continue
    for t in $THREADS; do
        [ -n "$LMP" ] && row lammps "$law" "$t" 200 200
        row velum "$law" "$t" 200 200
    done
done

echo
echo "ratio velum / LAMMPS (bond evaluations per second, same law, particles and threads)"
awk '$1 == "lammps" {l[$2" "$3" "$4] = $9} $1 == "velum" {v[$2" "$3" "$4] = $9}
     END {for (k in v) if (k in l) printf "  %-18s %8.1fx\n", k, v[k] / l[k]}' "$tmp/table" | sort
bw1=$(awk '$3 == 1 {print $(NF-3)}' "$tmp/stream.txt" 2>/dev/null | head -1)
bw2=$(awk '$3 == 2 {print $(NF-3)}' "$tmp/stream.txt" 2>/dev/null | head -1)
echo
echo "fraction of the memory roof (roof = triad bandwidth / bytes per bond: elastic 9 B = index, 1/|xi|, alive flag"
echo "of a CSR loop; viscoelastic 25 B = + d read and written (the previous stretch comes from the previous"
echo "positions, 24 B per node); plastic 9 B: no bond of this plate yields, so the yield summary leaves s_p and"
echo "kappa unread (a yielded bond adds 8 B read, 32 B where it yields again); anchors section 3)"
awk -v b1="${bw1:-0}" -v b2="${bw2:-0}" '$1 == "velum" {bw = ($3 == 1 ? b1 : b2); B = ($2 == "ves" ? 25 : 9);
     if (bw > 0) printf "  velum %-4s %2d threads %8d: %.3e of roof %.3e = %.2f\n", $2, $3, $4, $9, bw * 1e9 / B, $9 / (bw * 1e9 / B)}' "$tmp/table"

echo
echo "velum memory against the target 200 B/node + 8 B/directed bond (elastic-brittle): peak RSS minus a 16x16 plate's"
spec 16 1 pmb >"$tmp/tiny.json"
set -- $(velum_run "$tmp/tiny.json" 1)
base=$5
awk -v base="$base" '$1 == "velum" && $2 == "pmb" && $3 == 1 {n = $4; nb = $5 * n; pk = $10 * 1024;
     printf "  %8d nodes: (peak - base) %.1f MB = %.0f B/node; target %.1f MB; %s\n", n, (pk - base) / 1024,
     (pk - base) * 1024 / n, (200 * n + 8 * nb) / 1048576, ((pk - base) * 1024 <= 200 * n + 8 * nb) ? "met" : "missed"}' "$tmp/table"

echo
echo "family building (velum setup phase: lattice, bond families, blocks, state, stable step; minus the"
echo "16x16 plate's setup, which is the fixed cost of opening the result file) per node, 1 thread"
set -- $(velum_run "$tmp/tiny.json" 1)
setup0=$6
: >"$tmp/scal"
for N in $SCALING; do
    spec "$N" 1 pmb >"$tmp/spec.json"
    set -- $(velum_run "$tmp/spec.json" 1)
    awk -v n="$4" -v s="$6" -v s0="$setup0" -v pk="$5" 'BEGIN {printf "  %9d nodes: setup %.3f s, %.0f ns/node, peak %.0f MB\n", n, s, 1e9 * (s - s0) / n, pk / 1024}' | tee -a "$tmp/scal"
done
awk '{v = $6 + 0; if (NR == 1 || v < lo) lo = v; if (v > hi) hi = v} END {if (NR) printf "  largest / smallest ns per node: %.2f (target <= 1.3)\n", hi / lo}' "$tmp/scal"
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
exit 0
