# SPDX-License-Identifier: MIT
"""test_mem_ncg.py: solver.method "nonlinear_cg" (solver/membrane/mem_ncg.c) reaches the answer
dynamic relaxation reaches, on the wrinkled Lame annulus (physics.md B7), grids [16, 64] and
[32, 128], tolerance 1e-9 (the bench's, bench/specs/lame_annulus.json; specs/mem_lame.json with
the tolerance tightened so that both solvers' answers are far inside the grid error).

Per grid, one run with each method (same spec otherwise):
  - the nonlinear CG finishes the fine relaxation itself (report.nonlinear_cg: finished 1,
    handed_over 0) to the same relative residual 1e-9;
  - the wrinkle radius L (test_mem_lame.analyse: where the ring-mean hoop tension of the taut
    rings extrapolates to zero) agrees with DR's within a tenth of the grid's own error |L_DR -
    L_svk| (L_svk the finite-strain SVK shooting reference): two states converged to the same
    residual differ by what the tolerance leaves, which must be far below the discretisation
    error (measured: 1e-7 of L against grid errors of 4e-4 and 1e-4), and a solver that stopped
    early or at another state would not;
  - the positions agree within 1e-4 of the largest displacement, after the mean translation is
    removed (the free sheet's translation is a gauge: the method takes it out of its directions,
    DR lets it drift): DR's
    own converged state at 1e-9 is about 1e-5 of the displacement from a run to 3e-11
    (docs/dev/membrane-history.md), so 1e-4 leaves a factor 10 for the two solvers' sum and fails
    for any state off by a visible amount (measured 4.7e-6 on both grids);
  - the state map is the same cell for cell, except in the ring of cells the wrinkle radius cuts;
  - its fine steps (every fine force evaluation: DR's before the switch, the tangent's and the
    conjugate gradient's) grow at most 1.2 times from [16, 64] to [32, 128], the issue's bound
    per grid doubling (measured 40 and 46 with the cell-wise tangent of the eighth round, 65 and
    72 before it; DR's steps grow 1.7 times), and the conjugate gradient's own force evaluations
    are fewer than a tenth of DR's fine steps on each grid (measured 9 against 712, 15 against
    1203 with the cell-wise tangent, whose differences are no force evaluations; 34 and 41
    before it, when a method that evaluated both points of every line search, as before the
    chord step of docs/dev/membrane-history.md's seventh round, took 84 and 92, 0.118 and 0.076:
    the tenth was set to fail that; with the cell-wise tangent it now has more margin):
    counts, not times, so the check is the same on a loaded machine.

The corner-loaded square (1 x 1, SVK, corners stretched 1.002, bench/specs/corner_square.json)
at [32, 32], tolerance 1e-9: the nonlinear CG finishes it itself (finished 1, handed_over 0;
before the line search refined the secant step it stalled near 1e-3 and handed over to DR), its
positions agree with DR's within the same 1e-4 of the largest displacement (measured 1.7e-9: the
corners are prescribed, no gauge) and the state map is the same cell for cell (measured: all
1024). Its step count is not checked: it grows with the grid (docs/dev/membrane-history.md).

Where the method does not apply it changes nothing: Hencky's disk (specs/mem_hencky.json, a disk
grid loaded out of plane) with "nonlinear_cg" takes DR's steps and ends at DR's positions bit for
bit, with no nonlinear CG iteration in its report.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import (Checks, failed, lame_wrinkle_radius_svk, load_spec, variant,  # noqa: E402
                             solve_many, np)
from test_mem_lame import analyse  # noqa: E402

GRIDS = ([16, 64], [32, 128])
TOLERANCE = 1e-9
L_SHARE = 0.1  # |L_NCG - L_DR| at most this share of the grid error |L_DR - L_svk|
X_SHARE = 1e-4  # position difference over the largest displacement
GROWTH = 1.2  # fine steps per grid doubling, at most (issue 20's bound)
DR_SHARE = 0.1  # force evaluations against DR's fine steps, at most


SQUARE = {"model": "membrane", "name": "corner-loaded square",
          "geometry": {"shape": "rectangle", "width": 1.0, "height": 1.0, "cells": [32, 32]},
          "material": {"law": "saint_venant_kirchhoff", "young": 1e6, "poisson": 0.3, "thickness": 1e-3},
          "boundary": [{"edge": "corners", "type": "stretch", "value": [1.002, 1.002]}],
          "solver": {"tolerance": TOLERANCE, "max_steps": 1000000}}


def check_square(c):
    """The corner-loaded square: the nonlinear CG finishes it at DR's state."""
    dr, ncg = solve_many([SQUARE, variant(SQUARE, **{"solver.method": "nonlinear_cg"})],
                         ["square DR", "square nonlinear_cg"], workers=1)
    if failed(c, dr) or failed(c, ncg):
        return
    nc = ncg.report.get("nonlinear_cg", {})
    c.check(nc.get("finished") == 1 and nc.get("handed_over") == 0,
            "square: the nonlinear CG did not finish the relaxation itself (%s)" % nc)
    c.check(ncg.residual < TOLERANCE, "square: residual %.3g not below %g" % (ncg.residual, TOLERANCE))
    u = np.max(np.linalg.norm(dr.x[:, :2] - dr.X[:, :2], axis=1))
    dxr = np.max(np.linalg.norm(ncg.x[:, :2] - dr.x[:, :2], axis=1)) / u
    c.check(dxr <= X_SHARE, "square: positions differ by %.3g of the largest displacement" % dxr)
    c.check(np.array_equal(dr.state, ncg.state),
            "square: %d cells change state" % int(np.sum(dr.state != ncg.state)))
    print("square [32, 32]: DR %d steps, NCG %d force evaluations, |dx|/|u| %.3e" % (dr.steps, ncg.steps, dxr))


def main():
    c = Checks("test_mem_ncg")
    base = variant(load_spec("mem_lame.json"), **{"solver.tolerance": TOLERANCE})
    g, m = base["geometry"], base["material"]
    L_svk = lame_wrinkle_radius_svk(g["inner_radius"], g["outer_radius"], base["loads"][0]["normal"],
                                    base["loads"][1]["normal"], m["young"], m["poisson"], m["thickness"])
    specs, labels = [], []
    for cells in GRIDS:
        for method in ("dynamic_relaxation", "nonlinear_cg"):
            specs.append(variant(base, **{"geometry.cells": list(cells), "solver.method": method}))
            labels.append("Lame %s %s" % (cells, method))
    results = solve_many(specs, labels, workers=1)
    evals = []
    print("%-10s %8s %8s %8s %12s %12s %10s %10s" % ("grid", "DR steps", "steps", "NCG f.e.", "L DR", "L NCG", "|dL|/err",
                                                 "|dx|/|u|"))
    for k, cells in enumerate(GRIDS):
        dr, ncg = results[2 * k], results[2 * k + 1]
        if failed(c, dr) or failed(c, ncg):
            continue
        nc = ncg.report.get("nonlinear_cg", {})
        c.check(nc.get("finished") == 1 and nc.get("handed_over") == 0,
                "%s: the nonlinear CG did not finish the relaxation itself (%s)" % (cells, nc))
        c.check(ncg.residual < TOLERANCE and dr.residual < TOLERANCE,
                "%s: residuals %.3g (NCG), %.3g (DR) not below %g" % (cells, ncg.residual, dr.residual, TOLERANCE))
        a_dr, a_ncg = analyse(dr, specs[2 * k]), analyse(ncg, specs[2 * k + 1])
        grid_err = abs(a_dr["L"] - L_svk)
        dL = abs(a_ncg["L"] - a_dr["L"])
        u = np.max(np.linalg.norm(dr.x[:, :2] - dr.X[:, :2], axis=1))
        dx = (ncg.x[:, :2] - ncg.x[:, :2].mean(axis=0)) - (dr.x[:, :2] - dr.x[:, :2].mean(axis=0))
        dxr = np.max(np.linalg.norm(dx, axis=1)) / u
        print("%-10s %8d %8d %8d %12.9f %12.9f %10.3e %10.3e" % (cells, dr.steps, ncg.steps, nc.get("force_evaluations", -1),
                                                           a_dr["L"], a_ncg["L"], dL / grid_err, dxr))
        c.check(dL <= L_SHARE * grid_err, "%s: wrinkle radius %.9f (NCG) vs %.9f (DR): %.3g of the grid error"
                % (cells, a_ncg["L"], a_dr["L"], dL / grid_err))
        c.check(dxr <= X_SHARE, "%s: positions differ by %.3g of the largest displacement" % (cells, dxr))
        rows_cut = [q for q in a_dr["rows"] if abs(q["R"] - L_svk) < a_dr["dr"]]
        cut = np.zeros(len(dr.state), bool)
        Rc = np.hypot(dr.X[:, 0], dr.X[:, 1])[dr.cells].mean(axis=1)
        for q in rows_cut:
            cut |= np.abs(Rc - q["R"]) < a_dr["dr"] / 2
        c.check(np.array_equal(dr.state[~cut], ncg.state[~cut]),
                "%s: %d cells away from the wrinkle radius change state" % (cells, int(np.sum(dr.state[~cut] != ncg.state[~cut]))))
        fe = nc.get("force_evaluations", 0)
        evals.append(ncg.steps)
        c.check(fe <= DR_SHARE * dr.steps, "%s: %d force evaluations against DR's %d steps" % (cells, fe, dr.steps))
    check_square(c)
    disk = load_spec("mem_hencky.json")
    d_dr, d_ncg = solve_many([disk, variant(disk, **{"solver.method": "nonlinear_cg"})],
                             ["Hencky DR", "Hencky nonlinear_cg"], workers=1)
    if not (failed(c, d_dr) or failed(c, d_ncg)):
        c.check(d_ncg.steps == d_dr.steps and np.array_equal(d_ncg.x, d_dr.x),
                "Hencky disk: nonlinear_cg changed the run (%d steps against %d)" % (d_ncg.steps, d_dr.steps))
        c.check(d_ncg.report.get("nonlinear_cg", {}).get("iterations") == 0,
                "Hencky disk: nonlinear CG iterations on a grid it does not apply to")
        print("Hencky disk (not applicable): %d steps with either method" % d_dr.steps)
    if len(evals) == 2:
        c.check(evals[1] <= GROWTH * evals[0], "fine steps grew %d -> %d (more than %.1fx per doubling)"
                % (evals[0], evals[1], GROWTH))
    c.done()


if __name__ == "__main__":
    main()
