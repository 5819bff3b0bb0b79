# SPDX-License-Identifier: MIT
"""test_reactions_membrane.py: support reactions of membrane runs (docs/results.md, "Reactions")
against closed forms, read back from result.h5 (/reactions, the /history columns), report.json and
history.csv.

1. Pure-shear strip under `displace`: a neo-Hookean rectangle W x H whose left edge is fixed, whose
   right edge is displaced by [u, 0, 0] and whose top and bottom edges follow the same affine map
   (`stretch` [1 + u/W, 1]). At every load factor t the exact solution is the homogeneous state
   F = diag(l, 1), l = 1 + t u/W, so the right edge's reaction is the nominal force
   N H = mu h (l - l^-3) H (W = mu h/2 (l1^2 + l2^2 + (l1 l2)^-2 - 3)), and the left edge's is its
   opposite. On an affine state the discrete nodal forces are exact (the Green's-theorem gradients
   integrate a uniform stress exactly), so what is left is DR's residual: at tolerance 1e-11 the
   reaction carries at most (edge nodes) x 1e-11 x the force scale, far below the 1e-6 (relative)
   asked at every load step (one frame per load step).
2. Annulus fixed on its outer edge with a dead traction [tx, 0, 0] N/m on its inner edge: the outer
   edge's reaction balances the load, R + F = minus the free nodes' residual sum, so
   |R + F| <= n_free x residual x force scale (the residual is the largest free-node component over
   that scale). The load's total is also tx times the inner polygon's perimeter, from the mesh.
3. Hencky's clamped disk under a follower pressure q: the pressure's resultant on a surface whose
   edge is held is q times the area vector of the edge polygon (a closed-surface identity that the
   sub-triangles' area vectors satisfy exactly), so the edge's reaction has z part -q A_polygon,
   again to the residual bound above.
The balance number of report.reactions and /reactions/balance must stay within the same bound.

Exit 0 pass, 1 fail, 77 skip."""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, solver_path, h5py, np  # noqa: E402

MU, H_T = 4.0e5, 1.0e-4


def run(spec, tmp, name):
    path = os.path.join(tmp, name + ".json")
    with open(path, "w") as f:
        json.dump(spec, f)
    out = os.path.join(tmp, name)
    p = subprocess.run([solver_path(), path, "--out", out, "--quiet"], capture_output=True,
                       text=True)
    if p.returncode != 0:
        raise RuntimeError("%s: exit %d: %s" % (name, p.returncode, p.stderr[-2000:]))
    with open(os.path.join(out, "report.json")) as f:
        rep = json.load(f)
    return out, rep


def residual_bound(rep, force):
    """sqrt(3) n_free x residual x force_scale / force: the free nodes' residuals sum to R + F,
    and each free node's is at most sqrt(3) x residual x force_scale (the relative residual is
    the largest free component over force_scale, which report.reactions gives)."""
    n_free = rep["dof"] / 3
    return math.sqrt(3) * n_free * rep["residual"] * rep["reactions"]["force_scale"] / force


def strip(c, tmp):
    W, HH, u, steps = 1.0, 0.5, 0.5, 4
    spec = {"model": "membrane",
            "geometry": {"shape": "rectangle", "width": W, "height": HH, "cells": [8, 4]},
            "material": {"law": "neo_hookean", "shear_modulus": MU, "thickness": H_T},
            "boundary": [{"edge": "bottom", "type": "stretch", "value": [1 + u / W, 1]},
                         {"edge": "top", "type": "stretch", "value": [1 + u / W, 1]},
                         {"edge": "left", "type": "fixed"},
                         {"edge": "right", "type": "displace", "value": [u, 0, 0]}],
            "solver": {"load_steps": steps, "tolerance": 1e-11},
            "output": {"frames": steps + 1}}
    out, rep = run(spec, tmp, "strip")
    with h5py.File(os.path.join(out, "result.h5"), "r") as f:
        t = f["/time"][...]
        Fr = f["/reactions/3/force"][...]
        Fl = f["/reactions/2/force"][...]
        ur = f["/reactions/3/displacement"][...]
        hist = f["/history"][...]
    worst = 0.0
    for k in range(1, steps + 1):
        lam = 1 + t[k] * u / W
        N = MU * H_T * (lam - lam ** -3) * HH
        e = max(abs(Fr[k, 0] / N - 1), abs(Fl[k, 0] / N + 1))
        worst = max(worst, e)
        c.check(abs(ur[k, 0] - t[k] * u) < 1e-12, "strip: right edge mean displacement %g at "
                "load factor %g (prescribed %g)" % (ur[k, 0], t[k], t[k] * u))
    c.check(worst < 1e-6, "strip: reaction against mu h (l - l^-3) H at every load step, worst "
            "relative error %.2e (< 1e-6)" % worst)
    print("strip: worst relative reaction error over %d load steps %.2e" % (steps, worst))
    # the history columns and history.csv carry the same last reaction as the report
    last = rep["reactions"]["boundaries"][3]["force"][0]
    c.check(hist["boundary_3_force_x"][-1] == last, "strip: /history boundary_3_force_x ends "
            "at the report's value")
    with open(os.path.join(out, "history.csv")) as f:
        rows = list(csv.DictReader(f))
    c.check(len(rows) == len(hist) and float(rows[-1]["boundary_3_force_x"]) == last,
            "strip: history.csv has the /history rows and the same last reaction")
    bal = rep["reactions"]["balance_error"]
    c.check(bal < residual_bound(rep, last), "strip: balance %.2e within the residual bound %.2e"
            % (bal, residual_bound(rep, last)))


def annulus(c, tmp):
    a, b, tx = 0.1, 0.3, 2.0
    spec = {"model": "membrane",
            "geometry": {"shape": "annulus", "inner_radius": a, "outer_radius": b,
                         "cells": [8, 32]},
            "material": {"law": "neo_hookean", "shear_modulus": MU, "thickness": H_T},
            "loads": [{"type": "traction", "edge": "inner", "value": [tx, 0, 0]}],
            "boundary": [{"edge": "outer", "type": "fixed"}],
            "solver": {"tolerance": 1e-10},
            "output": {"frames": 1}}
    out, rep = run(spec, tmp, "annulus")
    with h5py.File(os.path.join(out, "result.h5"), "r") as f:
        X = f["/mesh/reference"][...]
        R = f["/reactions/0/force"][-1]
        F = f["/reactions/loads/0/force"][-1]
        bal = f["/reactions/balance"][-1]
    inner = np.abs(np.hypot(X[:, 0], X[:, 1]) - a) < 1e-9 * a
    ang = np.sort(np.arctan2(X[inner, 1], X[inner, 0]))
    n = len(ang)
    perim = n * 2 * a * math.sin(math.pi / n)  # the regular inner polygon (equal angles)
    c.check(abs(F[0] / (tx * perim) - 1) < 1e-12 and abs(F[1]) < 1e-12 * tx * perim,
            "annulus: load total %r against tx x inner perimeter %g" % (list(F), tx * perim))
    bound = residual_bound(rep, abs(F[0]))
    imb = np.linalg.norm(R + F) / abs(F[0])
    c.check(imb < bound, "annulus: |R_outer + F_inner| / |F| = %.2e within n_free x residual "
            "= %.2e" % (imb, bound))
    c.check(bal < bound, "annulus: /reactions/balance %.2e within %.2e" % (bal, bound))
    print("annulus: R %s, F %s, imbalance %.2e (bound %.2e)" % (R, F, imb, bound))


def hencky(c, tmp):
    q, R0 = 100.0, 0.05
    spec = {"model": "membrane",
            "geometry": {"shape": "disk", "radius": R0, "cells": [8, 32]},
            "material": {"law": "saint_venant_kirchhoff", "young": 1.0e6, "poisson": 0.3,
                         "thickness": 1.0e-3},
            "loads": [{"type": "pressure", "value": q}],
            "boundary": [{"edge": "outer", "type": "fixed"}],
            "initial": {"perturbation": 1e-6},
            "solver": {"tolerance": 1e-10, "max_steps": 400000},
            "output": {"frames": 1}}
    out, rep = run(spec, tmp, "hencky")
    with h5py.File(os.path.join(out, "result.h5"), "r") as f:
        X = f["/mesh/reference"][...]
        x = f["/fields/position"][-1]
        Rz = f["/reactions/0/force"][-1][2]
        Fz = f["/reactions/loads/0/force"][-1][2]
    rim = np.abs(np.hypot(X[:, 0], X[:, 1]) - R0) < 1e-9 * R0
    ang = np.arctan2(x[rim, 1], x[rim, 0])
    P = x[rim][np.argsort(ang)]
    area = 0.5 * abs(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))
    c.check(abs(Fz / (q * area) - 1) < 1e-12, "hencky: pressure resultant %.15g against q x "
            "edge polygon area %.15g" % (Fz, q * area))
    bound = residual_bound(rep, q * area)
    e = abs(-Rz / (q * area) - 1)
    c.check(e < bound, "hencky: edge reaction z %.12g against -q A = %.12g (relative %.2e, "
            "bound %.2e)" % (Rz, -q * area, e, bound))
    print("hencky: R_z %.12g, -q A %.12g, relative %.2e (bound %.2e)" % (Rz, -q * area, e, bound))


def main():
    c = Checks("test_reactions_membrane")
    with tempfile.TemporaryDirectory(prefix="velum-react-") as tmp:
        for f in (strip, annulus, hencky):
            try:
                f(c, tmp)
            except RuntimeError as e:
                c.check(False, str(e))
    c.done()


if __name__ == "__main__":
    main()
