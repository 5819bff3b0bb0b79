#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""test_thermal_annulus.py: steady conduction in an annulus with fixed inner and outer temperatures
(issue 10; docs/thermal.md).

Scene: inner radius a = 0.1 m at Ti = 350 K, outer radius b = 0.5 m at To = 290 K, conductance
0.2 W/(m K) x 1e-4 m, no radiation or source. Exact: T(r) = Ti + (To - Ti) ln(r/a) / ln(b/a).
The grid's nodes lie on the circles; its cells are straight-sided, so the discrete domain is a
polygon and the error is O(h^2) from both the linear sub-triangles and the polygonal edges.

Checks:
  - max nodal error on [8, 32], [16, 64], [32, 128] cells: the observed order from the two finer
    pairs is 2 +- 0.2 (and from the coarse pair 2 +- 0.3: the coarse grid is not yet asymptotic),
    and the error on [32, 128] is below 0.05 K (measured 8.2e-3 K; orders 1.93 and 1.98).
  - Newton: one iteration of the linear problem reaches the tolerance 1e-10.
  - coupling: the mechanics driven by the solved field agrees with the mechanics driven by the
    prescribed `radial` field (the exact log profile at each sub-triangle) on [16, 64]
    (neo-Hookean, alpha 1e-4 /K, outer edge fixed, cooled to 250 K inside and 280 K outside, so
    the sheet is taut everywhere and its displacement unique): the two temperature fields differ
    by the conduction error (~1e-2 K of a 30 K range at [16, 64]), so the displacements may differ
    by about 1e-3 relative (measured 8e-4); asserted 2e-3 of max |u|.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, np, observed_order, run_or_fail, solve  # noqa: E402

A, B, TI, TO = 0.1, 0.5, 350.0, 290.0


def annulus(cells, temperature, expansion=0.0, fixed=False):
    s = {
        "model": "membrane",
        "geometry": {"shape": "annulus", "inner_radius": A, "outer_radius": B, "cells": cells},
        "material": {"law": "neo_hookean", "shear_modulus": 4e5, "thickness": 1e-4,
                     "expansion": expansion, "conductivity": 0.2},
        "temperature": temperature,
    }
    if fixed:
        s["boundary"] = [{"edge": "outer", "type": "fixed"}]
    return s


def cond(ti, to):
    return {"type": "conduction", "edges": [{"edge": "inner", "type": "temperature", "value": ti},
                                            {"edge": "outer", "type": "temperature", "value": to}]}


COND = cond(TI, TO)


def exact(X):
    r = np.hypot(X[:, 0], X[:, 1])
    return TI + (TO - TI) * np.log(r / A) / np.log(B / A)


def main():
    c = Checks("test_thermal_annulus")
    errs = []
    for cells in ([8, 32], [16, 64], [32, 128]):
        r = run_or_fail(c, solve, annulus(cells, COND), "annulus %s" % cells)
        th = r.report["thermal"]
        err = np.abs(r.fields["temperature"] - exact(r.X)).max()
        errs.append(err)
        print("annulus %s: max nodal error %.4e K, Newton %d (CG %d), residual %.2e"
              % (cells, err, th["iterations"], th["linear_iterations"], th["residual"]))
        c.check(th["converged"] and th["iterations"] == 1, "annulus %s: Newton %s" % (cells, th))
    p_fine = observed_order(errs[1], errs[2])
    p_coarse = observed_order(errs[0], errs[1])
    print("observed order: %.3f (8x32 -> 16x64), %.3f (16x64 -> 32x128)" % (p_coarse, p_fine))
    c.check(abs(p_fine - 2) <= 0.2, "observed order %.3f (fine pair) not 2 +- 0.2" % p_fine)
    c.check(abs(p_coarse - 2) <= 0.3, "observed order %.3f (coarse pair) not 2 +- 0.3" % p_coarse)
    c.check(errs[2] < 0.05, "annulus [32, 128]: error %.3e K >= 0.05 K" % errs[2])

    rc = run_or_fail(c, solve, annulus([16, 64], cond(250.0, 280.0), 1e-4, True), "coupled conduction")
    rr = run_or_fail(c, solve, annulus([16, 64], {"type": "radial", "inner": 250.0, "outer": 280.0}, 1e-4, True),
                     "coupled radial")
    c.check(rc.report["states"]["taut"] == 1.0 and rr.report["states"]["taut"] == 1.0,
            "coupling: the cooled annulus is not taut everywhere (%s, %s)"
            % (rc.report["states"], rr.report["states"]))
    uc = rc.x - np.c_[rc.X, np.zeros(len(rc.X))]
    ur = rr.x - np.c_[rr.X, np.zeros(len(rr.X))]
    d = np.abs(uc - ur).max() / np.abs(ur).max()
    print("coupling: displacement from the conduction field vs the radial field: %.3e of max |u| = %.3e m"
          % (d, np.abs(ur).max()))
    c.check(d < 2e-3, "coupling: displacements differ by %.3e of max |u|" % d)
    c.done()


if __name__ == "__main__":
    main()
