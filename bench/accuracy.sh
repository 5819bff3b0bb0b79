#!/bin/sh
# SPDX-License-Identifier: MIT
# accuracy.sh (make accuracy): work-precision tables of the verification set (issue 5; tables in
# docs/accuracy.md). Each problem is one velum-solve job with a `study` of four resolutions; the
# job is run REPS times (default 3) and each row's wall time is the median over the runs (the
# machine is shared). Error, dof, steps and observed order come from report.json study.rows;
# error and steps are deterministic, so they are the same in every run.
#
#   membrane: lame_annulus, hencky (Foeppl) and hencky_svk (exact) on the same disk, hencky_svk
#   under a follower pressure, inflated_disk (neo-Hookean, two pressures), uniaxial,
#   thermal_slack (geometry.cells)
#   peridynamic: wave_speed (geometry.spacing at a fixed horizon factor, and at a fixed horizon)
#
# Usage: sh bench/accuracy.sh [problem ...]    (default: all; REPS=1 for a quick look)
set -eu
cd "$(dirname "$0")/.."
BUILD=${VELUM_BUILD:-build}
REPS=${REPS:-3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
PY=/usr/bin/python3

echo "# accuracy.sh: $(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, load average$(cut -d' ' -f1-3 /proc/loadavg | sed 's/^/ /'), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $REPS runs per job, 1 thread"

$PY - "$tmp" <<'PY'
import json, os, sys
tmp = sys.argv[1]
specs = {
  # B7: SVK annulus, T_in/T_out = 4, tension-field wrinkling (Davidovitch et al. 2011)
  "lame_annulus": {"model": "membrane", "name": "accuracy: Lame annulus",
     "geometry": {"shape": "annulus", "inner_radius": 0.1, "outer_radius": 0.47, "cells": [16, 64]},
     "material": {"law": "saint_venant_kirchhoff", "young": 1e6, "poisson": 0.3, "thickness": 1e-3},
     "loads": [{"type": "traction", "edge": "inner", "normal": 0.4},
               {"type": "traction", "edge": "outer", "normal": 0.1}],
     "solver": {"tolerance": 1e-10, "max_steps": 2000000},
     "reference": {"solution": "lame_annulus"},
     "study": {"parameter": "geometry.cells", "values": [[4, 16], [8, 32], [16, 64], [32, 128]]}},
  # B6: clamped SVK disk under a dead vertical load, q = p a/(E h) = 1e-4 (w0/a = 0.03)
  "hencky": {"model": "membrane", "name": "accuracy: Hencky disk",
     "geometry": {"shape": "disk", "radius": 0.05, "cells": [8, 32]},
     "material": {"law": "saint_venant_kirchhoff", "young": 1e6, "poisson": 0.3, "thickness": 1e-3,
                  "density": 1000},
     "loads": [{"type": "gravity", "value": [0, 0, -2.0]}],
     "boundary": [{"edge": "outer", "type": "fixed"}],
     "solver": {"tolerance": 1e-10, "max_steps": 2000000},
     "reference": {"solution": "hencky"},
     "study": {"parameter": "geometry.cells", "values": [[4, 16], [8, 32], [16, 64], [32, 128], [64, 256]]}},
  # B1: neo-Hookean strip under equal dead normal tractions (Treloar); homogeneous
  "uniaxial": {"model": "membrane", "name": "accuracy: uniaxial strip",
     "geometry": {"shape": "rectangle", "width": 1.0, "height": 0.5, "cells": [8, 4]},
     "material": {"law": "neo_hookean", "shear_modulus": 1e5, "thickness": 1e-3},
     "loads": [{"type": "traction", "edge": "left", "normal": 100.0},
               {"type": "traction", "edge": "right", "normal": 100.0}],
     "solver": {"tolerance": 1e-10, "max_steps": 2000000},
     "reference": {"solution": "uniaxial"},
     "study": {"parameter": "geometry.cells", "values": [[2, 1], [4, 2], [8, 4], [16, 8]]}},
  # B9: prestretched SVK film heated by 20 K, still taut (t = Q (l^2 - lt^2) / 2); homogeneous
  "thermal_slack": {"model": "membrane", "name": "accuracy: heated prestretched film",
     "geometry": {"shape": "rectangle", "width": 0.1, "height": 0.1, "cells": [8, 8]},
     "material": {"law": "saint_venant_kirchhoff", "young": 4.8e9, "poisson": 0.38,
                  "thickness": 2.5e-6, "expansion": 1.7e-5},
     "temperature": {"type": "uniform", "value": 313.15},
     "boundary": [{"edge": "all", "type": "stretch", "value": [1.001, 1.001]}],
     "solver": {"tolerance": 1e-10, "max_steps": 2000000},
     "reference": {"solution": "thermal_slack"},
     "study": {"parameter": "geometry.cells", "values": [[2, 2], [4, 4], [8, 8], [16, 16]]}},
  # P3: plate P-wave speed sqrt(9E/(8 rho)) from a piston-driven step wave, horizon 3.015 dx
  "wave_speed": {"model": "peridynamic", "name": "accuracy: P-wave speed, m = 3.015",
     "geometry": {"shape": "rectangle", "width": 0.12, "height": 0.16, "spacing": 0.001},
     "material": {"law": "bond_based", "young": 1e9, "density": 1000, "thickness": 1e-3},
     "boundary": [{"edge": "left", "type": "velocity", "value": [0.1, 0, 0], "depth": 0.003}],
     "solver": {"end_time": 9e-5}, "output": {"fields": ["velocity"], "frames": 1},
     "reference": {"solution": "wave_speed"},
     "study": {"parameter": "geometry.spacing", "values": [0.002, 0.0014142, 0.001, 0.00070711]}},
}
# the Hencky disk against the exact finite-strain SVK equilibrium (hencky_svk: the same dead load)
hs = json.loads(json.dumps(specs["hencky"]))
hs["name"] = "accuracy: Hencky disk, exact SVK"
hs["reference"] = {"solution": "hencky_svk"}
specs["hencky_svk"] = hs
# issue 24's SVK disk under a follower pressure: a 0.2 m, E 3 GPa, nu 0.3, h 50 um, 50 Pa
specs["hencky_svk_pressure"] = {"model": "membrane", "name": "accuracy: SVK disk, follower pressure",
     "geometry": {"shape": "disk", "radius": 0.2, "cells": [8, 32]},
     "material": {"law": "saint_venant_kirchhoff", "young": 3e9, "poisson": 0.3, "thickness": 5e-5},
     "loads": [{"type": "pressure", "value": 50.0}],
     "boundary": [{"edge": "outer", "type": "fixed"}],
     "solver": {"tolerance": 1e-10, "max_steps": 2000000},
     "reference": {"solution": "hencky_svk"},
     "study": {"parameter": "geometry.cells", "values": [[4, 16], [8, 32], [16, 64], [32, 128], [64, 256]]}}
# neo-Hookean disk inflated by a follower pressure, p a/(mu h) = 1.0 and 1.5 (maximum 1.879)
for key, q in (("inflated_disk_1", 1.0), ("inflated_disk_15", 1.5)):
    specs[key] = {"model": "membrane", "name": "accuracy: inflated disk, p a/(mu h) = %g" % q,
     "geometry": {"shape": "disk", "radius": 0.1, "cells": [8, 32]},
     "material": {"law": "neo_hookean", "shear_modulus": 4e5, "thickness": 1e-3},
     "loads": [{"type": "pressure", "value": q * 4e5 * 1e-3 / 0.1}],
     "boundary": [{"edge": "outer", "type": "fixed"}],
     "solver": {"tolerance": 1e-10, "max_steps": 2000000},
     "reference": {"solution": "inflated_disk"},
     "study": {"parameter": "geometry.cells", "values": [[4, 16], [8, 32], [16, 64], [32, 128], [64, 256]]}}
# the same wave at a fixed horizon of 6 mm: the spacing shrinks under it (m = 3 .. 8.5)
w = json.loads(json.dumps(specs["wave_speed"]))
w["name"] = "accuracy: P-wave speed, horizon 6 mm"
w["material"]["horizon"] = 0.006
specs["wave_speed_fixed_horizon"] = w
for k, s in specs.items():
    json.dump(s, open(os.path.join(tmp, k + ".json"), "w"), indent=1)
PY

problems=${*:-"lame_annulus hencky hencky_svk hencky_svk_pressure inflated_disk_1 inflated_disk_15 uniaxial thermal_slack wave_speed wave_speed_fixed_horizon"}
for p in $problems; do
    rep=1
    while [ "$rep" -le "$REPS" ]; do
        "$BUILD/bin/velum-solve" "$tmp/$p.json" --out "$tmp/out_${p}_$rep" --quiet || {
            echo "velum-solve failed on $p (exit $?)"; exit 1; }
        rep=$((rep + 1))
    done
    $PY - "$tmp" "$p" "$REPS" <<'PY'
import json, statistics, sys
tmp, p, reps = sys.argv[1], sys.argv[2], int(sys.argv[3])
reports = [json.load(open("%s/out_%s_%d/report.json" % (tmp, p, k + 1))) for k in range(reps)]
spec = json.load(open("%s/%s.json" % (tmp, p)))
rows = [r["study"]["rows"] for r in reports]
param = spec["study"]["parameter"].split(".")[-1]
print()
print("### %s (%s; %s)" % (p, spec["name"].split(": ", 1)[1], spec["reference"]["solution"]))
print()
# the headline quantity's relative error (centre deflection, ...), where the reference has one
quant = rows[0][0].get("quantity")
qcol = " %s error |" % quant.replace("_", " ") if quant else ""
print("| %s | dof | steps | wall s (median of %d) | error (l2) | observed order |%s" % (param, reps, qcol))
print("|---|---|---|---|---|---|" + ("---|" if quant else ""))
for i, row in enumerate(rows[0]):
    wall = statistics.median(rr[i]["wall_seconds"] for rr in rows)
    assert all(rr[i]["error"] == row["error"] for rr in rows), "error not deterministic"
    v = row["value"]
    if isinstance(v, list):
        v = "x".join(str(x) for x in v)
    elif param == "spacing":
        hf = spec["material"].get("horizon")
        v = "%.3g mm" % (1e3 * v) + (" (m = %.2f)" % (hf / v) if hf else "")
    order = "-" if row["order"] is None else "%.2f" % row["order"]
    qe = ""
    if quant:
        qe = " %.2e |" % abs(row["quantity_value"] / row["quantity_reference"] - 1)
    print("| %s | %d | %d | %.3f | %.2e | %s |%s" % (v, row["dof"], row["steps"], wall,
                                                     row["error"], order, qe))
PY
done
