# SPDX-License-Identifier: MIT
"""test_mem_hybrid.py: solver.method "nonlinear_cg" on the corner-loaded square (1 x 1, SVK,
corners stretched 1.002, bench/specs/corner_square.json), grids [32, 32] and [64, 64], tolerance
1e-9: each relaxation runs dynamic relaxation until the taut/wrinkled/slack counts settle, or
until their first comparison finds the partition moving, and then the nonlinear CG from there
(solver/membrane/mem_hybrid.c), and that finishes the fine relaxation at the answer dynamic
relaxation reaches.

Per grid, one run with each method (same spec otherwise):
  - the nonlinear CG finishes the fine relaxation itself after a switch from DR
    (report.nonlinear_cg: switches >= 1, finished 1, handed_over 0), to the relative residual
    1e-9;
  - its positions agree with DR's within a hundredth of the discretisation's own change, the
    largest difference between the [32, 32] and [64, 64] answers at their common nodes (both DR):
    two states converged to the same residual differ by what the tolerance leaves (measured: DR
    at 1e-9 is 1.5e-9 of the largest displacement from a run to 1e-12, the hybrid 7e-11 and
    1.8e-10), which must lie far inside what refining the grid changes; a solver that stopped
    early or at another state would not;
  - the state map is the same cell for cell (measured: every cell on both grids);
  - it takes fewer fine force evaluations than DR's fine steps (measured 33 against 284 and 34
    against 457; 110 and 166 before the moving rule): the switch must save work, not add it;
  - the fine level's DR phase before the switch is shorter than three looks at the counts (30
    steps, the earliest a settled partition switches): the square's partition is still moving at
    the first comparison (measured: by 80 and 160 sub-triangles against settle thresholds of 16
    and 32), so the switch comes there (measured 21 DR steps on both grids; 104 and 161 when it
    waited for the counts to settle, docs/dev/membrane-history.md, ninth round).
On [128, 128], the nonlinear CG alone (no DR run beside it):
  - its fine relaxation finishes in at most TANGENT_ITERATIONS CG iterations: the tangent's
    columns are the sub-triangles' own branch's (a difference step that switches a sub-triangle
    is taken from the other side, solver/membrane/mem_ncg_local.c); with secant columns across
    the taut/wrinkled threshold the tangent's curvature along the search directions was off by
    up to 5x near the answer's marginal band and the relaxation took 21 iterations, with the
    rule 15 (docs/dev/membrane-history.md, tenth round). The bound is the midpoint: it tells the
    two apart and fails when the rule is lost.
Counts, not times: the same on a loaded machine.
Not checked: the issue's 1.2x growth of the work per grid doubling, which the method misses on
this sheet from 64^2 on (docs/dev/membrane-history.md, ninth round).
"""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, failed, variant, solve_many, np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GRIDS = (32, 64)
TOLERANCE = 1e-9
GRID_SHARE = 0.01  # position difference against the grid change, at most
SETTLED_SWITCH = 30  # DR steps before the earliest switch of a settled partition (3 looks of 10)
TANGENT_GRID = 128
TANGENT_ITERATIONS = 18  # CG iterations at most on [128, 128]: 15 with own-branch columns, 21 without


def square(n):
    with open(os.path.join(ROOT, "bench", "specs", "corner_square.json")) as f:
        spec = json.load(f)
    return variant(spec, **{"geometry.cells": [n, n], "solver.tolerance": TOLERANCE})


def main():
    c = Checks("test_mem_hybrid")
    specs, labels = [], []
    for n in GRIDS:
        for method in ("dynamic_relaxation", "nonlinear_cg"):
            specs.append(variant(square(n), **{"solver.method": method}))
            labels.append("square %d %s" % (n, method))
    specs.append(variant(square(TANGENT_GRID), **{"solver.method": "nonlinear_cg"}))
    labels.append("square %d nonlinear_cg" % TANGENT_GRID)
    res = solve_many(specs, labels, workers=1)
    if any(failed(c, r) for r in res):
        c.done()
        return
    coarse, fine = res[0], res[2]
    # the [64, 64] grid's nodes at even indices are the [32, 32] grid's (row-major, 65 a row)
    k = np.array([2 * j * (2 * GRIDS[0] + 1) + 2 * i for j in range(GRIDS[0] + 1) for i in range(GRIDS[0] + 1)])
    c.check(np.allclose(fine.X[k], coarse.X), "the common nodes of the two grids do not coincide")
    grid_change = np.max(np.linalg.norm(fine.x[k, :2] - coarse.x[:, :2], axis=1))
    print("%-8s %9s %9s %9s %12s %12s" % ("grid", "DR steps", "NCG steps", "switches", "|dx|", "grid change"))
    for g, n in enumerate(GRIDS):
        dr, ncg = res[2 * g], res[2 * g + 1]
        nc = ncg.report.get("nonlinear_cg", {})
        c.check(nc.get("switches", 0) >= 1 and nc.get("finished") == 1 and nc.get("handed_over") == 0,
                "%d^2: the nonlinear CG did not finish the relaxation after a switch (%s)" % (n, nc))
        c.check(ncg.residual < TOLERANCE, "%d^2: residual %.3g not below %g" % (n, ncg.residual, TOLERANCE))
        dx = np.max(np.linalg.norm(ncg.x[:, :2] - dr.x[:, :2], axis=1))
        print("%-8s %9d %9d %9d %12.3e %12.3e" % ("%d^2" % n, dr.steps, ncg.steps, nc.get("switches", 0), dx,
                                                 grid_change))
        c.check(dx <= GRID_SHARE * grid_change, "%d^2: positions differ by %.3g m, the grid change is %.3g m"
                % (n, dx, grid_change))
        c.check(np.array_equal(dr.state, ncg.state),
                "%d^2: %d cells change state" % (n, int(np.sum(dr.state != ncg.state))))
        c.check(ncg.steps < dr.steps, "%d^2: %d fine force evaluations against DR's %d steps"
                % (n, ncg.steps, dr.steps))
        dr_phase = ncg.steps - nc.get("force_evaluations", 0)
        c.check(dr_phase < SETTLED_SWITCH, "%d^2: %d DR steps before the switch: the moving partition "
                "did not switch at the first comparison" % (n, dr_phase))
    big = res[-1]
    nc = big.report.get("nonlinear_cg", {})
    print("%d^2: %s CG iterations, residual %.3g" % (TANGENT_GRID, nc.get("iterations"), big.residual))
    c.check(nc.get("finished") == 1 and big.residual < TOLERANCE,
            "%d^2: the nonlinear CG did not finish the relaxation (%s)" % (TANGENT_GRID, nc))
    c.check(nc.get("iterations", TANGENT_ITERATIONS + 1) <= TANGENT_ITERATIONS,
            "%d^2: %s CG iterations, more than %d: the tangent's columns are not the sub-triangles' own "
            "branch's" % (TANGENT_GRID, nc.get("iterations"), TANGENT_ITERATIONS))
    c.done()


if __name__ == "__main__":
    main()
