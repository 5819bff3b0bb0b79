# SPDX-License-Identifier: MIT
"""test_mem_region_lame.py: the wrinkled Lame annulus as a gmsh `region` (docs/membrane.md,
"Meshes") against the tension-field reference, with its observed order, beside the structured
annulus.

Scene: specs/mem_lame.json (annulus R_in = 0.1, R_out = 0.47 m, dead normal tractions 0.4 N/m on
the inner and 0.1 N/m on the outer edge, SVK E = 1 MPa, nu = 0.3, h = 1 mm) with the geometry a
region: one full-circle arc `outer` and a hole, one arc `inner` (a concentric circle: the
`lame_annulus` reference accepts it). Reference: the finite-strain SVK wrinkle radius L_svk by our
own shooting (test_mem_common.lame_wrinkle_radius_svk, 0.262272 m; linear tension-field theory
0.262284 m), as in test_mem_lame.py.

Estimate of L from the fields, the same on every grid: in the taut zone the hoop (smaller
principal) tension is t2 = A - B/R^2 and vanishes at L = sqrt(B/A); A and B by least squares,
weighted by the square root of the cell area, R the radius of its area centroid (the cell's
tension comes from its Green's-theorem mean F, a value at the area centroid). The fit uses the
taut cells clear of the interface: those whose nodes all lie more than the cell's own diameter
outside the L of the fit before (three passes from a fit over every taut cell; no reference
enters). The cells the interface crosses, and their neighbours, carry the wrinkled zone's O(1)
relative hoop error in a band one or two cells wide; on the polar grid that band is a ring at
one radius and its errors cancel between the fit's two unknowns, on an unaligned mesh they do
not, so the all-taut fit (the estimator before, printed beside it) would favour the polar grid
for its alignment alone (16x64: 1.8e-4 all-taut, 5.4e-4 clear; the graded region below: 1.1e-3
and 2.1e-4). The solver's own report.error wrinkle_radius needs rings of cells and falls back on
a region to the wrinkled area, which moves by whole cells: not used.

1. Sizes 0.04, 0.02, 0.01 m are nested splits of one gmsh mesh. The scheme is second order: the
   L error must fall with observed order >= 1.8 on both pairs (issue 19's bar; measured 2.06 and
   1.99), and the finest be within 1 % of L_svk and of the linear L (test_mem_lame.py's bar). No
   cell is slack, every wrinkled cell's lateral tension is exactly 0, and the state map agrees
   with L_svk: a cell whose nodes all lie more than its own diameter inside L is wrinkled, one
   whose nodes lie more than its diameter outside is taut (also on the graded meshes of 2.).
2. Where the error is: a uniform region's error x nodes is 11-12 at every size, 18-27x the
   polar annulus's, because the hole (radius 2.5 to 10 cells), where sigma_rr ~ 1/r is steepest, is
   resolved as coarsely as the rim, while the polar grid's cells grow as r (4.7x smaller at the
   hole). Graded like it (GRADED: `inner` refined to h, target size h b / a; fewer nodes than
   the uniform 0.02), every one of eight such meshes must have a smaller L error than the
   uniform 0.02 mesh: if the error were spread over the annulus, a mesh with fewer nodes could
   not beat one finer everywhere (measured 13x to 210x smaller).
3. Error per degree of freedom against the structured annuli [8, 32] to [32, 128] (same
   estimator, same tolerance): for second-order 2-D methods error x nodes is constant; compared
   for the graded meshes with the 16x64 annulus (about their nodes). Issue 19 asks for within
   1.5x. On one mesh L's error is a signed sum of its cells' contributions whose cancellation
   differs between meshes a few per cent apart in size (the ratios scatter from 0.05 to 1.04 over
   these eight), so the family's rms ratio is what a user can expect per degree of freedom, and
   that is asserted <= 1.5, as is each mesh's own ratio (measured rms 0.57, largest 1.04, with the clear fit; each ratio printed, and the
   all-taut fit's, 2.2 to 15.9, which rewards the polar grid's ring-aligned interface band).
   Measured before the rim's segment count was gmsh's own (rounded up, then to even): two meshes
   of eight got 96 rim segments instead of 64 and 5.2x and 4.8x (rms 2.56); with the crossed
   sub-triangles the mesh cells had before and the tractions on the chords, rms 3.62. On the taut
   annulus (inner traction 0.15 N/m, no wrinkles) the fitted B of A + B/R^2, A - B/R^2 per node
   is 0.93-2.25x the polar grid's on these meshes (1.8-3.4x with the crossed sub-triangles),
   always low (docs/accuracy.md, "Region cells and arc loads").

DR tolerance 1e-6, not the structured test's 1e-8: at 0.02 the residual stalls between 1e-8 and
5e-8 from step 2,000 to 11,000 on the region (10,978 steps to 1e-8 against 1,016 to 1e-6: the
annulus under tractions alone is free to move rigidly, and the wrinkled zone has no hoop
stiffness: the irregular cells excite both, the polar grid's symmetry neither; docs/accuracy.md,
"Regions"), while the fitted L moves by
1.2e-7 (relative) between the two, below 1e-4 of the L error there.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import (Checks, failed, lame_wrinkle_radius, lame_wrinkle_radius_svk,  # noqa: E402
                             load_spec, observed_order, solve_many, variant, np)

SIZES = (0.04, 0.02, 0.01)
# the hole refined to h and the target size h b / a: gmsh's growth back over 8 target sizes then
# spans the annulus (8 x 0.047 = 0.376 m, b - a = 0.37 m), so the cells grow about as r, as the
# polar grid's do; eight such meshes (sizes a few per cent apart) show the spread between meshes
GRADED = ((0.047, 0.01), (0.045, 0.01), (0.05, 0.01), (0.047, 0.0105),
          (0.048, 0.01), (0.044, 0.0092), (0.052, 0.011), (0.047, 0.0095))
GRIDS = ([8, 32], [16, 64], [32, 128])
TOL = 1e-6
MIN_ORDER = 1.8
PER_DOF = 1.5  # issue 19: error per degree of freedom within 1.5x of the structured grid's
TOL_FINE = 0.01


def region(base, h, refine=None):
    g = base["geometry"]
    s = variant(base, **{"solver.tolerance": TOL})
    s["geometry"] = {"shape": "region", "size": h,
                     "outline": [{"type": "arc", "name": "outer", "to": [g["outer_radius"], 0], "center": [0, 0]}],
                     "holes": [[{"type": "arc", "name": "inner", "to": [g["inner_radius"], 0], "center": [0, 0]}]]}
    if refine:
        s["geometry"]["refine"] = [{"segment": "inner", "size": refine, "distance": 0}]
    s["reference"] = {"solution": "lame_annulus"}
    return s


def structured(base, cells):
    s = variant(base, **{"geometry.cells": list(cells), "solver.tolerance": TOL})
    s["reference"] = {"solution": "lame_annulus"}
    return s


def centroids(r):
    """Area centroids and areas of the quadrilateral cells (reference plane)."""
    P = r.X[r.cells]
    x, y = P[..., 0], P[..., 1]
    x1, y1 = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    c = x * y1 - x1 * y
    A = c.sum(axis=1) / 2
    return np.column_stack([((x + x1) * c).sum(axis=1) / (6 * A), ((y + y1) * c).sum(axis=1) / (6 * A)]), np.abs(A)


def fit(R, t2, w):
    """L = sqrt(B / A) from t2 = A - B / R^2 by weighted least squares (nan when not taut-like)."""
    M = np.vstack([np.ones(len(R)), 1 / R ** 2]).T * w[:, None]
    a, b = np.linalg.lstsq(M, t2 * w, rcond=None)[0]
    return math.sqrt(-b / a) if a > 0 and b < 0 else float("nan")


def diameters(r):
    P = r.X[r.cells]
    return np.max(np.hypot(*(P[:, :, None, :] - P[:, None, :, :]).transpose(3, 0, 1, 2)), axis=(1, 2))


def fit_L(r):
    """(L over every taut cell, L over the taut cells clear of the interface): the second fit
    keeps the cells whose nodes all lie more than the cell's diameter outside the L of the fit
    before it (three passes from the first; no reference enters)."""
    C, area = centroids(r)
    R = np.hypot(C[:, 0], C[:, 1])
    t = r.state == 0
    L_all = fit(R[t], r.tension[t, 1], np.sqrt(area[t]))
    Rmin = np.hypot(r.X[:, 0], r.X[:, 1])[r.cells].min(axis=1)
    diam = diameters(r)
    L = L_all
    for _ in range(3):
        k = t & (Rmin > L + diam)
        L = fit(R[k], r.tension[k, 1], np.sqrt(area[k]))
    return L_all, L


def check_fields(c, label, r, L_ref):
    counts = [int(np.sum(r.state == k)) for k in (0, 1, 2)]
    c.check(counts[2] == 0, "%s: %d slack cells (the whole annulus is in tension)" % (label, counts[2]))
    w = r.state == 1
    c.check(np.all(r.tension[w, 1] == 0), "%s: wrinkled cells with nonzero lateral tension" % label)
    Rn = np.hypot(r.X[:, 0], r.X[:, 1])[r.cells]
    diam = diameters(r)
    inside = Rn.max(axis=1) < L_ref - diam
    outside = Rn.min(axis=1) > L_ref + diam
    c.check(np.all(r.state[inside] == 1), "%s: %d cells well inside L not wrinkled"
            % (label, int(np.sum(r.state[inside] != 1))))
    c.check(np.all(r.state[outside] == 0), "%s: %d cells well outside L not taut"
            % (label, int(np.sum(r.state[outside] != 0))))


def row(label, r, L_svk):
    L_all, L = fit_L(r)
    e_all, e = L_all / L_svk - 1, L / L_svk - 1
    rep = r.report["error"]
    n = r.report["nodes"]
    print("%-24s %6d %6d %6d %11.8f %11.3e %9.3g %11.3e %9.3g %10.3e %9.3g"
          % (label, r.report["cells"], n, r.steps, L, e, abs(e) * n, e_all, abs(e_all) * n,
             rep["l2"], rep["l2"] * n))
    return L, abs(e), abs(e_all)


def main():
    c = Checks("test_mem_region_lame")
    base = load_spec("mem_lame.json")
    g, m = base["geometry"], base["material"]
    args = (g["inner_radius"], g["outer_radius"], base["loads"][0]["normal"], base["loads"][1]["normal"])
    L_lin = lame_wrinkle_radius(*args)
    L_svk = lame_wrinkle_radius_svk(*args, m["young"], m["poisson"], m["thickness"])
    print("reference: L_svk %.8f m (finite-strain SVK shooting), L_lin %.8f m (linear)" % (L_svk, L_lin))
    specs = [region(base, h) for h in SIZES] + [region(base, h, f) for h, f in GRADED]
    specs += [structured(base, cells) for cells in GRIDS]
    labels = ["region %g" % h for h in SIZES] + ["region %g/inner %g" % hf for hf in GRADED]
    labels += ["annulus %dx%d" % tuple(cells) for cells in GRIDS]
    res = solve_many(specs, labels)
    if any(failed(c, r) for r in res):
        c.done()
    print("%-24s %6s %6s %6s %11s %11s %9s %11s %9s %10s %9s" % (
        "grid", "cells", "nodes", "steps", "L (clear)", "err L", "|err|*N", "err L (all)", "|err|*N",
        "tension l2", "l2*N"))
    rows = [row(lab, r, L_svk) for lab, r in zip(labels, res)]
    n_reg = len(SIZES) + len(GRADED)
    for lab, r in zip(labels[:n_reg], res[:n_reg]):
        check_fields(c, lab, r, L_svk)
    errs = [r[1] for r in rows[:3]]
    for k in range(2):
        p = observed_order(errs[k], errs[k + 1])
        print("region %g -> %g: observed order of L %.3f" % (SIZES[k], SIZES[k + 1], p))
        c.check(p >= MIN_ORDER, "region Lame annulus: order of L %.3f >= %g (size %g -> %g)"
                % (p, MIN_ORDER, SIZES[k], SIZES[k + 1]))
    c.close(rows[2][0], L_svk, TOL_FINE, "region %g: wrinkle radius vs SVK shooting" % SIZES[2])
    c.close(rows[2][0], L_lin, TOL_FINE, "region %g: wrinkle radius vs linear theory" % SIZES[2])
    gi = len(SIZES)
    for i in range(gi, n_reg):
        c.check(res[i].report["nodes"] < res[1].report["nodes"] and rows[i][1] < rows[1][1],
                "%s (%d nodes, L error %.3e) beats the uniform %g mesh (%d nodes, %.3e)"
                % (labels[i], res[i].report["nodes"], rows[i][1], SIZES[1], res[1].report["nodes"], rows[1][1]))
    ref = n_reg + 1  # the annulus 16x64, of about the graded meshes' nodes

    def cost(i, k):
        return rows[i][k] * res[i].report["nodes"]
    print("error x nodes of L, region / annulus 16x64 (issue 19: <= %g, the rms over the graded meshes):" % PER_DOF)
    rms = {}
    for k, name in ((1, "clear fit"), (2, "all-taut fit")):
        ratios = [cost(i, k) / cost(ref, k) for i in range(gi, n_reg)]
        rms[k] = math.sqrt(sum(x * x for x in ratios) / len(ratios))
        print("  %-12s graded meshes %s, rms %.2f; uniform %g / annulus 32x128: %.1f" % (
            name, " ".join("%.2f" % x for x in ratios), rms[k], SIZES[2], cost(2, k) / cost(n_reg + 2, k)))
    c.check(rms[1] <= PER_DOF, "graded regions: rms of L's error x nodes over the 16x64 annulus's %.2f <= %g"
            % (rms[1], PER_DOF))
    # the bar also holds mesh by mesh on this family (its largest ratio 1.04)
    for i in range(gi, n_reg):
        ratio = cost(i, 1) / cost(ref, 1)
        c.check(ratio <= PER_DOF, "%s: L's error x nodes over the 16x64 annulus's %.2f <= %g"
                % (labels[i], ratio, PER_DOF))
    c.done()


if __name__ == "__main__":
    main()
