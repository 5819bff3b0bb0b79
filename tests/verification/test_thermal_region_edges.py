#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""test_thermal_region_edges.py: thermal edge conditions on the named segments of a `region`
(issue 19 item 6; docs/job-spec.md, "Temperature"), solved on the region's gmsh mesh
(solver/thermal/conduction.c on the grid's boundary segments of each name).

Scenes: a W x H = 1 x 0.25 m rectangle drawn as a region whose right side is two segments
(right_lo, right_hi), conductance kappa = k h = 0.2 W/(m K) x 1e-3 m = 2e-4 W/K, no radiation;
the segments without a condition are insulated. Every reference below is exact in closed form.

  1. fixed T1 = 250 K on `left`, T2 = 290 K on both `right_lo` and `right_hi`, no source:
     T = T1 + (T2 - T1) x / W. The crossed linear sub-triangles reproduce an affine field exactly
     on any quadrilateral mesh (the centre node is the corners' mean in position and value), so
     the only error is the round-off of the Newton solve at tolerance 1e-13: asserted 1e-9 K at
     every node, as test_thermal_strip.py argues for the structured strip (a condition number of
     order 1e3 to 1e4 for these few hundred nodes gives ~1e-13 x 1e4 x 300 K = 3e-7 K at worst;
     measured far below). A wrong segment (a fixed value on top or bottom, or one half of the
     right side left insulated) breaks the linear profile by kelvins.
  2. fixed T1 on `left` and a flux q = 0.01 W/m into the sheet on `right_lo` and `right_hi`:
     T = T1 + q x / kappa, exact in the same way (1e-9 K); and the energy balance of the report:
     the prescribed inflow is q H (relative 1e-12: a sum of segment lengths) and the heat leaving
     through `left` equals it (relative 1e-9, the Newton tolerance with the round-off above).
  3. a source Q = 0.05 W/m^2 with T1 on `left` and T2 on the right side:
     T = T1 + (T2 - T1) x / W + Q x (W - x) / (2 kappa), a parabola of rise Q W^2 / (8 kappa) =
     31 K. Not exact on the mesh: the scheme is second order. gmsh meshes each size afresh (the
     meshes of two sizes are not refinements of one another), so the order of one pair of sizes
     scatters (1.0 to 2.8 measured); the order is the least-squares slope of log(nodal max error)
     against log(h_eff), h_eff = sqrt(area / nodes) the mean node spacing, over seven sizes W/8 to
     W/64 (an 8x range): asserted > 1.5, the bar of test_mem_region.py's heated disk (measured
     1.87). The report's balance (source in, heat out through the fixed segments) closes to 1e-9
     relative, and the source absorbed is Q W H to 1e-9 (the cells' areas sum to the rectangle's).
  4. an annulus as a region, 10 mm and 50 mm radii (segments `hole` and `rim`, arcs), the hole at
     400 K and the rim at 300 K: T = 400 - 100 ln(r / a) / ln(b / a). The mesh's boundary is a
     polygon of the circles, so the error is second order too: the same fitted order over sizes
     (b - a)/4 to (b - a)/32, > 1.5 (measured 2.02).
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, failed, solve_many, np  # noqa: E402

W, HGT = 1.0, 0.25
K, HT = 0.2, 1.0e-3
KAPPA = K * HT
T1, T2 = 250.0, 290.0
Q = 0.05
TOL_T = 1e-9
ORDER = 1.5
A, B = 0.01, 0.05


def outline():
    return [{"name": "bottom", "to": [W, 0]}, {"name": "right_lo", "to": [W, HGT / 2]},
            {"name": "right_hi", "to": [W, HGT]}, {"name": "top", "to": [0, HGT]},
            {"name": "left", "to": [0, 0]}]


def spec(geometry, edges, source=0.0):
    return {"name": "thermal edges on segments", "model": "membrane", "geometry": geometry,
            "material": {"law": "saint_venant_kirchhoff", "young": 1.0e6, "poisson": 0.3,
                         "thickness": HT, "expansion": 1e-5, "conductivity": K},
            "temperature": {"type": "conduction", "tolerance": 1e-13, "source": source,
                            "edges": edges},
            "boundary": [{"edge": "all", "type": "fixed"}], "solver": {"tolerance": 1e-9},
            "output": {"fields": ["position", "temperature"], "frames": 1}}


def fixed(name, value):
    return {"edge": name, "type": "temperature", "value": value}


def strip(h, right, source=0.0):
    g = {"shape": "region", "size": h, "outline": outline()}
    return spec(g, [fixed("left", T1), dict(right, edge="right_lo"), dict(right, edge="right_hi")],
                source)


def ring(h):
    g = {"shape": "region", "size": h,
         "outline": [{"type": "arc", "name": "rim", "to": [B, 0], "center": [0, 0]}],
         "holes": [[{"type": "arc", "name": "hole", "to": [A, 0], "center": [0, 0]}]]}
    return spec(g, [fixed("hole", 400.0), fixed("rim", 300.0)])


def temperature(r):
    return np.asarray(r.fields["temperature"]).reshape(-1)[-len(r.X):]


def check_exact(c, lin, flux, q):
    if failed(c, lin) or failed(c, flux):
        return
    err = float(np.max(np.abs(temperature(lin) - (T1 + (T2 - T1) * lin.X[:, 0] / W))))
    th = lin.report["thermal"]
    print("linear: %d nodes, max |T - T_exact| = %.3e K, Newton %d, residual %.2e"
          % (len(lin.X), err, th["iterations"], th["residual"]))
    c.check(err <= TOL_T, "left/right fixed: linear profile error %.3e K > %g" % (err, TOL_T))
    err = float(np.max(np.abs(temperature(flux) - (T1 + q * flux.X[:, 0] / KAPPA))))
    b = flux.report["thermal"]["balance"]
    print("flux: max |T - T_exact| = %.3e K (T up to %.1f K); balance %s"
          % (err, temperature(flux).max(), b))
    c.check(err <= TOL_T, "left fixed, right flux: linear profile error %.3e K > %g" % (err, TOL_T))
    c.close(b["edge_flux"], q * HGT, 1e-12, "prescribed inflow q H on right_lo + right_hi")
    c.close(-b["edge_reaction"], q * HGT, 1e-9, "heat leaving through left")


def fitted_order(area, nodes, errs):
    """Least-squares slope of log(err) against log(sqrt(area / nodes))."""
    h = np.log(np.sqrt(area / np.asarray(nodes, dtype=float)))
    return float(np.polyfit(h, np.log(np.asarray(errs)), 1)[0])


def check_parabola(c, sizes, runs):
    errs, nodes = [], []
    rise = Q * W * W / (8 * KAPPA)
    for h, r in zip(sizes, runs):
        if failed(c, r):
            return
        x = r.X[:, 0]
        ref = T1 + (T2 - T1) * x / W + Q * x * (W - x) / (2 * KAPPA)
        e = float(np.max(np.abs(temperature(r) - ref))) / rise
        b = r.report["thermal"]["balance"]
        errs.append(e)
        nodes.append(len(x))
        print("parabola W/%g: %d nodes, max error %.4e of the rise %.4g K; balance %.2e"
              % (W / h, len(x), e, rise, b["relative_error"]))
        c.close(b["absorbed"], Q * W * HGT, 1e-9, "source absorbed on the region (size W/%g)" % (W / h))
        c.check(abs(b["relative_error"]) <= 1e-9, "balance closes (%.2e)" % b["relative_error"])
    p = fitted_order(W * HGT, nodes, errs)
    print("parabola: fitted order %.3f over W/%g .. W/%g" % (p, W / sizes[0], W / sizes[-1]))
    c.check(p > ORDER, "parabola: fitted order %.3f > %g" % (p, ORDER))


def check_ring(c, sizes, runs):
    errs, nodes = [], []
    for h, r in zip(sizes, runs):
        if failed(c, r):
            return
        R = np.hypot(r.X[:, 0], r.X[:, 1])
        ref = 400.0 - 100.0 * np.log(R / A) / math.log(B / A)
        errs.append(float(np.max(np.abs(temperature(r) - ref))) / 100.0)
        nodes.append(len(R))
        print("annulus size %.4g: %d nodes, max error %.4e of 100 K" % (h, len(R), errs[-1]))
    p = fitted_order(math.pi * (B * B - A * A), nodes, errs)
    print("annulus: fitted order %.3f" % p)
    c.check(p > ORDER, "annulus hole/rim: fitted order %.3f > %g" % (p, ORDER))


def main():
    c = Checks("test_thermal_region_edges")
    q = 0.01
    par = tuple(W / n for n in (8, 12, 16, 24, 32, 48, 64))
    rng = tuple((B - A) / n for n in (4, 6, 8, 12, 16, 24, 32))
    specs = [strip(W / 16, fixed("", T2)), strip(W / 16, {"type": "flux", "value": q})]
    specs += [strip(h, fixed("", T2), Q) for h in par]
    specs += [ring(h) for h in rng]
    res = solve_many(specs)
    check_exact(c, res[0], res[1], q)
    check_parabola(c, par, res[2:9])
    check_ring(c, rng, res[9:16])
    c.done()


if __name__ == "__main__":
    main()
