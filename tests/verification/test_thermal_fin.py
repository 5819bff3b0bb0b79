#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""test_thermal_fin.py: a strip heated at one edge, in sunlight, cooled by radiation from both faces
(issue 10; docs/thermal.md), against the 1-D finite-difference reference of test_thermal_common.

Scene: a 0.5 x 0.05 m rectangle, conductance kappa = 200 W/(m K) x 1e-3 m = 0.2 W/K (an
aluminium fin), left edge held at 400 K, the other edges insulated, absorbed sunlight
q = 0.3 x 1361 W/m^2, emissivities 0.5 + 0.5, sink 3 K. The field does not depend on y, so the
strip obeys kappa T'' = sigma (eps_f + eps_b) (T^4 - Ta^4) - q, T(0) = 400 K, T'(L) = 0: T falls
from 400 K to ~303 K over a decay length sqrt(kappa / (4 sigma eps T^3)) ~ 0.12 m.
Reference: fin_reference (N = 8000 central differences, good to ~4e-7 K; self-checked by
test_thermal_common.py).

Checks:
  - max nodal error on [32, 2], [64, 2], [128, 2] cells; linear triangles with lumped radiation
    are second order, so the observed order from the two finer pairs must be 2 +- 0.2, and the
    error on [128, 2] below 0.02 K (measured 1.6e-3 K, orders 1.997 and 1.999; O(h^2) with
    h = L/128).
  - the Newton solve converged to its tolerance (1e-10) in at most 12 iterations (it starts
    above the solution at 400 K; measured 4).
  - the energy balance of the solved field: absorbed + heat in at the fixed edge = emitted,
    relative 1e-8 (it holds to the Newton residual).
  - the heat entering at the fixed edge (its nodes' reactions) vs the reference's -kappa T'(0) x H
    = 6.8914 W: 1 % on [128, 2] (a boundary flux converges at least to first order; measured
    1.3e-4).
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, np, observed_order, run_or_fail, solve  # noqa: E402
from test_thermal_common import SIGMA, fin_reference  # noqa: E402

L, H = 0.5, 0.05
KAPPA = 200.0 * 1e-3
Q = 0.3 * 1361.0
EPS = 1.0
T0, TA = 400.0, 3.0


def fin(n):
    return {
        "model": "membrane",
        "geometry": {"shape": "rectangle", "width": L, "height": H, "cells": [n, 2]},
        "material": {"law": "neo_hookean", "shear_modulus": 1e9, "thickness": 1e-3,
                     "conductivity": 200.0},
        "temperature": {"type": "conduction", "solar_flux": 1361.0, "absorptivity": 0.3,
                        "emissivity_front": 0.5, "emissivity_back": 0.5, "ambient": TA,
                        "edges": [{"edge": "left", "type": "temperature", "value": T0}]},
    }


def main():
    c = Checks("test_thermal_fin")
    xr, Tr = fin_reference(L, KAPPA, SIGMA * EPS, Q, T0, TA)
    h = xr[1] - xr[0]
    flux_ref = -KAPPA * (-3 * Tr[0] + 4 * Tr[1] - Tr[2]) / (2 * h) * H
    errs = []
    for n in (32, 64, 128):
        r = run_or_fail(c, solve, fin(n), "fin %d" % n)
        th = r.report["thermal"]
        T = r.fields["temperature"]
        err = np.abs(T - np.interp(r.X[:, 0], xr, Tr)).max()
        errs.append(err)
        b = th["balance"]
        print("fin [%d, 2]: max error %.3e K, T %.3f .. %.3f K, Newton %d (CG %d), residual %.2e, "
              "edge heat %.6f W (reference %.6f W), balance %.2e"
              % (n, err, th["min"], th["max"], th["iterations"], th["linear_iterations"],
                 th["residual"], b["edge_reaction"], flux_ref, b["relative_error"]))
        c.check(th["converged"] and th["residual"] <= 1e-10 and th["iterations"] <= 12,
                "fin %d: Newton %s" % (n, th))
        c.check(b["relative_error"] < 1e-8, "fin %d: energy balance off by %.2e" % (n, b["relative_error"]))
        if n == 128:
            c.check(err < 0.02, "fin 128: max error %.3e K >= 0.02 K" % err)
            c.close(b["edge_reaction"], flux_ref, 1e-2, "fin 128: heat in at the fixed edge")
    p = observed_order(errs[1], errs[2])
    print("observed order (64 -> 128): %.3f; (32 -> 64): %.3f" % (p, observed_order(errs[0], errs[1])))
    c.check(abs(p - 2) <= 0.2, "fin: observed order %.3f not 2 +- 0.2" % p)
    c.done()


if __name__ == "__main__":
    main()
