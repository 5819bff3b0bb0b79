#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""axisym_error_profile.py: where the l2 error of a clamped disk against its exact axisymmetric
reference lives (issue 24). For each grid it runs velum-solve on issue 24's SVK disk (hencky_svk:
a 0.2 m, E 3 GPa, nu 0.3, h 50 um, 50 Pa follower) or the neo-Hookean inflation (inflated_disk,
p a/(mu h) = Q), solver tolerance 1e-10, reads the final displacement of every node from
result.h5 and compares it with the test suite's own Python shooting (tests/verification/
test_mem_common.py, no code shared with the solver) evaluated at each node's own reference
radius (the radii are grid points of the shooting: no interpolation). It prints the l2 error
recomputed here with the solver's weights (the polygon's consistent nodal areas; it must equal
report.error.l2), then per band of R/a the largest |e_w|/w0 and |e_r|/w0 and the band's share
of l2^2, and the ring means of e_w/w0 on the last rings before the clamp.

    /usr/bin/python3 bench/axisym_error_profile.py svk 16x64 32x128
    /usr/bin/python3 bench/axisym_error_profile.py rubber 1.0 16x64 32x128

VELUM_SOLVE selects the binary (default build/bin/velum-solve)."""

import json
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "verification"))
import h5py  # noqa: E402
import numpy as np  # noqa: E402
from test_mem_common import axisym_disk, inflated_disk  # noqa: E402

SOLVE = os.environ.get("VELUM_SOLVE", os.path.join(HERE, "..", "build", "bin", "velum-solve"))


def spec(kind, q, cells):
    if kind == "svk":
        mat = {"law": "saint_venant_kirchhoff", "young": 3e9, "poisson": 0.3, "thickness": 5e-5}
        a, p, ref = 0.2, 50.0, "hencky_svk"
    else:
        mat = {"law": "neo_hookean", "shear_modulus": 4e5, "thickness": 1e-3}
        a, p, ref = 0.1, q * 4e5 * 1e-3 / 0.1, "inflated_disk"
    return a, {"model": "membrane", "name": "error profile",
               "geometry": {"shape": "disk", "radius": a, "cells": cells}, "material": mat,
               "loads": [{"type": "pressure", "value": p}],
               "boundary": [{"edge": "outer", "type": "fixed"}],
               "solver": {"tolerance": 1e-10, "max_steps": 2000000}, "reference": {"solution": ref}}


def node_areas(X, cells):
    """The solver's consistent nodal areas of the polygon (grid.c cell_geometry)."""
    A = np.zeros(len(X))
    for c in cells:
        P = X[c]
        C = P.mean(0)
        for q in range(4):
            a, b = P[q], P[(q + 1) % 4]
            ar = 0.5 * ((b[0] - a[0]) * (C[1] - a[1]) - (C[0] - a[0]) * (b[1] - a[1]))
            A[c[q]] += ar / 3
            A[c[(q + 1) % 4]] += ar / 3
            A[c] += ar / 12
    return A


def solve(kind, q, cells):
    a, sp = spec(kind, q, cells)
    with tempfile.TemporaryDirectory(prefix="velum-profile-") as tmp:
        with open(os.path.join(tmp, "spec.json"), "w") as f:
            json.dump(sp, f)
        subprocess.run([SOLVE, os.path.join(tmp, "spec.json"), "--out", os.path.join(tmp, "o"),
                        "--quiet"], check=True)
        with open(os.path.join(tmp, "o", "report.json")) as f:
            rep = json.load(f)
        with h5py.File(os.path.join(tmp, "o", "result.h5"), "r") as f:
            X, U, cl = f["/mesh/reference"][...], f["/fields/displacement"][-1], f["/mesh/cells"][...]
    return a, rep, X, U, cl


def analyse(kind, q, cells):
    a, rep, X, U, cl = solve(kind, q, cells)
    R = np.round(np.hypot(X[:, 0], X[:, 1]) / a, 15)
    radii = sorted(set(R) - {0.0})
    if kind == "svk":
        own = axisym_disk(("svk", 0.3), 50 * 0.2 / (3e9 * 5e-5), True, radii=radii)
    else:
        own = inflated_disk(("neo_hookean",), q, radii=radii)
    idx = np.clip(np.searchsorted(own.R, R), 0, len(own.R) - 1)
    assert np.max(np.abs(own.R[idx] - R)) < 1e-14
    Rs = np.maximum(np.hypot(X[:, 0], X[:, 1]), 1e-300)
    ur, w = a * own.ur[idx], a * own.w[idx]
    er = (U[:, 0] * X[:, 0] + U[:, 1] * X[:, 1]) / Rs - ur
    et = (U[:, 1] * X[:, 0] - U[:, 0] * X[:, 1]) / Rs
    ew = U[:, 2] - w
    A = node_areas(X, cl)
    den = np.sum(A * (ur ** 2 + w ** 2))
    num = A * (ew ** 2 + er ** 2 + et ** 2)
    l2 = math.sqrt(num.sum() / den)
    w0 = abs(w).max()
    print("%s %s: l2 %.4e (report.error.l2 %.4e), centre e_w/w0 %+.3e, %d DR steps"
          % (kind, cells, l2, rep["error"]["l2"], ew[np.argmin(R)] / w0, rep["steps"]))
    return dict(R=R, ew=ew / w0, er=er / w0, share=num / num.sum(), l2=l2, cells=cells)


def main():
    kind = sys.argv[1]
    args = sys.argv[2:]
    q = float(args.pop(0)) if kind != "svk" else None
    res = [analyse(kind, q, [int(v) for v in g.split("x")]) for g in args]
    print("\nR/a band   " + "".join("| %-8s max|e_w|/w0 max|e_r|/w0 share " % ("%dx%d" % tuple(d["cells"]))
                                    for d in res))
    edges = np.linspace(0, 1, 21)
    for k in range(20):
        row = "%.2f-%.2f " % (edges[k], edges[k + 1])
        for d in res:
            m = (d["R"] >= edges[k]) & ((d["R"] < edges[k + 1]) if k < 19 else (d["R"] <= 1))
            row += "| %8s %10.2e %10.2e %6.3f " % ("", np.abs(d["ew"][m]).max(), np.abs(d["er"][m]).max(),
                                                  d["share"][m].sum())
        print(row)
    for d in res:
        n1, n2 = d["cells"]
        core = (n2 // 4 + 1) ** 2
        rings = ["%.4f: %+.3e" % (d["R"][core + (k - 1) * n2: core + k * n2].mean(),
                                  d["ew"][core + (k - 1) * n2: core + k * n2].mean()) for k in range(n1 - 3, n1 + 1)]
        print("%dx%d ring mean R/a: e_w/w0 on the last rings: %s" % (n1, n2, ", ".join(rings)))
    for d1, d2 in zip(res[:-1], res[1:]):
        print("l2 %s -> %s: ratio %.2f" % (d1["cells"], d2["cells"], d1["l2"] / d2["l2"]))


if __name__ == "__main__":
    main()
