#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""test_thermal_strip.py: steady conduction in a strip with fixed edges (issue 10; docs/thermal.md).

Scenes: a 1 x 0.25 m rectangle, conductance kappa = k h = 0.2 W/(m K) x 1e-4 m = 2e-5 W/K, no
radiation, no source, insulated top and bottom.

  1. left at 250 K, right at 290 K: T(x) = 250 + 40 x / W. The discretisation (linear
     sub-triangles) reproduces affine fields exactly, so the only error is round-off of the Newton
     solve at temperature.tolerance 1e-13: asserted 1e-9 K at every node (~4e-12 relative; the
     system of 17 x 5 nodes has a condition number of order 1e3, so round-off is ~1e-13 x 1e3 x
     300 K = 3e-8 K at worst; measured far below). Also on a skewed grid count ([13, 7]).
  2. left at 250 K, right edge a fixed flux q = 0.01 W/m into the sheet: T(x) = 250 + q x / kappa
     (250 .. 750 K), exact in the same way, 1e-9 K; and the energy balance: the heat that leaves
     through the fixed left edge equals q H (relative 1e-9).
  3. the same strip on the peridynamic lattice (spacing 1/80 m): the lattice nodes sit between the
     thermal grid's nodes and take linearly interpolated values, still exact for an affine
     field: 1e-9 K.
  4. coupling: case 1 drives the mechanics (Saint Venant-Kirchhoff, alpha = 1e-5 /K, plain energy,
     no boundary condition): a free strip with an affine temperature is stress-free to first
     order, so its length changes by alpha int_0^W (T - T0) dx = alpha W ((250 + 290)/2 - T0).
     The corrections are second order, (alpha dT)^2 ~ 2e-7, plus the DR residual (1e-10):
     asserted 1e-4 relative.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, np, run_or_fail, solve  # noqa: E402
from test_thermal_common import peri_solve  # noqa: E402

W, H = 1.0, 0.25
K, HT = 0.2, 1e-4
T0 = 293.15
TOL_T = 1e-9


def strip(cells, right):
    return {
        "model": "membrane",
        "geometry": {"shape": "rectangle", "width": W, "height": H, "cells": cells},
        "material": {"law": "saint_venant_kirchhoff", "young": 4.8e9, "poisson": 0.38,
                     "thickness": HT, "expansion": 1e-5, "conductivity": K, "wrinkling": False},
        "temperature": {"type": "conduction", "tolerance": 1e-13,
                        "edges": [{"edge": "left", "type": "temperature", "value": 250.0}, right]},
        "solver": {"tolerance": 1e-10},
    }


def main():
    c = Checks("test_thermal_strip")
    fixed = {"edge": "right", "type": "temperature", "value": 290.0}
    for cells in ([16, 4], [13, 7]):
        r = run_or_fail(c, solve, strip(cells, fixed), "strip %s" % cells)
        th = r.report["thermal"]
        T = r.fields["temperature"]
        ref = 250.0 + 40.0 * r.X[:, 0] / W
        err = np.abs(T - ref).max()
        print("strip %s: max |T - T_exact| = %.3e K, Newton %d (CG %d), residual %.2e"
              % (cells, err, th["iterations"], th["linear_iterations"], th["residual"]))
        c.check(err <= TOL_T, "strip %s: linear profile error %.3e K > %g" % (cells, err, TOL_T))
        c.check(th["converged"] and th["residual"] <= 1e-13, "strip %s: thermal report %s" % (cells, th))
        if cells == [16, 4]:
            right, left = np.isclose(r.X[:, 0], W), np.isclose(r.X[:, 0], 0.0)
            u = r.x[right, 0].mean() - r.x[left, 0].mean() - W
            u_ref = 1e-5 * W * (270.0 - T0)
            c.close(u, u_ref, 1e-4, "coupling: change of length vs alpha W (mean T - T0)")

    q = 0.01
    r = run_or_fail(c, solve, strip([16, 4], {"edge": "right", "type": "flux", "value": q}), "flux strip")
    T = r.fields["temperature"]
    ref = 250.0 + q * r.X[:, 0] / (K * HT)
    err = np.abs(T - ref).max()
    th = r.report["thermal"]
    print("flux strip: max |T - T_exact| = %.3e K (T up to %.1f K); balance %s" % (err, T.max(), th["balance"]))
    c.check(err <= TOL_T, "flux strip: linear profile error %.3e K > %g" % (err, TOL_T))
    b = th["balance"]
    c.close(b["edge_flux"], q * H, 1e-12, "flux strip: prescribed edge inflow q H")
    c.close(-b["edge_reaction"], q * H, 1e-9, "flux strip: heat leaving through the fixed edge")

    spec = {
        "model": "peridynamic",
        "geometry": {"shape": "rectangle", "width": W, "height": H, "spacing": W / 80},
        "material": {"law": "bond_based", "young": 3e9, "density": 1200, "thickness": HT,
                     "expansion": 1e-5, "conductivity": K},
        "temperature": {"type": "conduction", "tolerance": 1e-13, "edges": [
            {"edge": "left", "type": "temperature", "value": 250.0}, fixed]},
        "solver": {"end_time": 1e-6},
    }
    r = run_or_fail(c, peri_solve, spec, "peridynamic strip")
    err = np.abs(r["T"] - (250.0 + 40.0 * r["X"][:, 0] / W)).max()
    print("peridynamic strip: %d lattice nodes, thermal grid %s, max error %.3e K"
          % (len(r["T"]), r["report"]["thermal"]["cells"], err))
    c.check(err <= TOL_T, "peridynamic strip: linear profile error %.3e K > %g" % (err, TOL_T))
    c.done()


if __name__ == "__main__":
    main()
