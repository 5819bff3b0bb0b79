#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""membrane_grid_errors.py: the signed discretisation error of the centre value on the two issue-6
problems (bench/membrane_vs_fenics.py's specs: A, Hencky's SVK disk under a dead load,
q a/(E h) = 1e-4; B, the neo-Hookean inflation to p a/(mu h) = 1.5, one load step), per O-grid,
at a DR tolerance well below the discretisation error (default 1e-9), against the exact
axisymmetric references of bench/anchors/fenics/ref_values.json. Prints one line per grid.

Usage: bench/membrane_grid_errors.py A|B nr,ntheta [nr,ntheta ...]
Environment: VELUM_SOLVE (default build/bin/velum-solve), TOL, VELUM_ANCHORS."""
import json, os, subprocess, sys, tempfile

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ANCHORS = os.environ.get("VELUM_ANCHORS", os.path.join(ROOT, "bench", "anchors", "fenics"))
SOLVE = os.environ.get("VELUM_SOLVE", os.path.join(ROOT, "build", "bin", "velum-solve"))
REF = json.load(open(os.path.join(ANCHORS, "ref_values.json")))
TOL = float(os.environ.get("TOL", "1e-9"))


def main():
    prob = sys.argv[1]
    for g in sys.argv[2:]:
        cells = [int(v) for v in g.split(",")]
        if prob == "A":
            mat = {"law": "saint_venant_kirchhoff", "young": 1.0, "poisson": 0.3, "thickness": 1.0, "density": 1.0}
            loads, ref, sign = [{"type": "gravity", "value": [0, 0, -1e-4]}], REF["A_q1e-04"]["w0"], -1
        else:
            mat = {"law": "neo_hookean", "shear_modulus": 1.0, "thickness": 1.0, "density": 1.0}
            loads, ref, sign = [{"type": "pressure", "value": 1.5}], REF["B_p1.5"]["H"], 1
        spec = {"model": "membrane", "geometry": {"shape": "disk", "radius": 1.0, "cells": cells},
                "material": mat, "loads": loads, "boundary": [{"edge": "outer", "type": "fixed"}],
                "solver": {"tolerance": TOL, "max_steps": 2000000, "load_steps": 1},
                "output": {"fields": ["position"], "frames": 1}}
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "spec.json")
            json.dump(spec, open(path, "w"))
            out = os.path.join(tmp, "out")
            subprocess.run([SOLVE, path, "--out", out, "--quiet", "--threads", "1"], check=True)
            rep = json.load(open(os.path.join(out, "report.json")))
            with h5py.File(os.path.join(out, "result.h5"), "r") as f:
                X = f["/mesh/reference"][...]
                x = f["/fields/position"][-1]
        c = int(np.argmin(np.hypot(X[:, 0], X[:, 1])))
        v = sign * x[c][2]
        print("%s [%d,%d] dofs %d steps %d solve %.3f s  signed error %+.3e"
              % (prob, cells[0], cells[1], rep["dof"], rep["steps"], rep["phases"]["solve"], (v - ref) / ref),
              flush=True)


if __name__ == "__main__":
    main()
