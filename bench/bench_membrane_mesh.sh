#!/bin/sh
# SPDX-License-Identifier: MIT
# bench_membrane_mesh.sh: the membrane's cost per cell-step on a gmsh mesh of a region against the
# structured grid on the same problem (issue 19: within 1.5x). An SVK disk (a = 0.05 m) whose rim
# and start are stretched by 1.01 (every sub-triangle taut throughout, so both grids evaluate
# the same branch of the law) under 2 Pa: the O-grid disk [16, 64] (1,280 cells) and the same disk as a region at size a/20
# (1,984 quadrilaterals), each run for a fixed number of DR steps (no sequencing, a tolerance
# it cannot reach), alternated A/B, REPS runs each; the table gives the median solve seconds per
# cell-step (report.phases.solve / (steps x cells)). With CALLGRIND=1 it also counts instructions
# per cell-step (valgrind --tool=callgrind, the difference of a 200- and a 600-step run, so
# setup and gmsh drop out; repeatable under load, about 10 minutes).
#   sh bench/bench_membrane_mesh.sh            REPS=5 STEPS=2000 CALLGRIND=1 override
set -eu
cd "$(dirname "$0")/.."
SOLVE=${VELUM_BUILD:-build}/bin/velum-solve
REPS=${REPS:-3}
STEPS=${STEPS:-1500}
CALLGRIND=${CALLGRIND:-0}
command -v gmsh >/dev/null 2>&1 || { echo "bench_membrane_mesh: gmsh is not installed"; exit 0; }
TMP=$(mktemp -d /tmp/velum-bench-mesh.XXXXXX)
trap 'rm -rf "$TMP"' EXIT
/usr/bin/python3 - "$SOLVE" "$TMP" "$REPS" "$STEPS" "$CALLGRIND" <<'PY'
import json, os, re, statistics, subprocess, sys
solve, tmp, reps, steps, cg = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5] == "1"
A = 0.05
CASES = {
    "structured disk [16, 64]": ({"shape": "disk", "radius": A, "cells": [16, 64]}, "outer"),
    "region mesh, size a/20": ({"shape": "region", "size": A / 20,
                                "outline": [{"type": "arc", "name": "rim", "to": [A, 0], "center": [0, 0]}]}, "rim"),
}

def spec(geom, edge, n):
    return {"name": "bench", "model": "membrane", "geometry": geom,
            "material": {"law": "saint_venant_kirchhoff", "young": 1.0e6, "poisson": 0.3, "thickness": 1.0e-3},
            "loads": [{"type": "pressure", "value": 2.0}],
            "boundary": [{"edge": edge, "type": "stretch", "value": [1.01, 1.01]}],
            "initial": {"stretch": [1.01, 1.01]},
            "solver": {"tolerance": 1e-14, "max_steps": n, "sequencing": False},
            "output": {"fields": ["position"], "frames": 1}}

def run(name, n, prefix=()):
    geom, edge = CASES[name]
    d = os.path.join(tmp, "%s-%d" % (abs(hash(name)), n))
    path = d + ".json"
    with open(path, "w") as f:
        json.dump(spec(geom, edge, n), f)
    subprocess.run(["rm", "-rf", d])
    p = subprocess.run(list(prefix) + [solve, path, "--out", d, "--quiet"], capture_output=True, text=True)
    with open(os.path.join(d, "report.json")) as f:
        r = json.load(f)
    return r, p.stderr

times = {k: [] for k in CASES}
cells = {}
for _ in range(reps):
    for name in CASES:  # alternated A/B
        r, _ = run(name, steps)
        cells[name] = r["cells"]
        times[name].append(r["phases"]["solve"] / (r["steps"] * r["cells"]))
print("membrane cost per cell-step: structured grid against a gmsh mesh of a region (%d steps, %d runs each, median)" % (steps, reps))
print("%-28s %8s %16s %10s" % ("grid", "cells", "ns / cell-step", "ratio"))
base = statistics.median(times["structured disk [16, 64]"])
for name in CASES:
    m = statistics.median(times[name])
    print("%-28s %8d %16.1f %10.3f" % (name, cells[name], 1e9 * m, m / base))
if cg:
    print("instructions per cell-step (callgrind, 600 - 200 steps)")
    ir = {}
    for name in CASES:
        got = []
        for n in (200, 600):
            out = os.path.join(tmp, "cg.out")
            r, err = run(name, n, ["valgrind", "--tool=callgrind", "--callgrind-out-file=" + out])
            got.append((int(re.search(r"Collected : (\d+)", err).group(1)), r["steps"], r["cells"]))
        ir[name] = (got[1][0] - got[0][0]) / ((got[1][1] - got[0][1]) * got[0][2])
    for name in CASES:
        print("%-28s %16.1f %10.3f" % (name, ir[name], ir[name] / ir["structured disk [16, 64]"]))
PY
