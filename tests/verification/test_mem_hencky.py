# SPDX-License-Identifier: MIT
"""test_mem_hencky.py: Hencky's clamped circular membrane under a uniform dead transverse load
(physics.md B6, notes/membrane-anchors.md 2.2).

Scene (specs/mem_hencky.json): disk a = 0.05 m, SVK E = 1e6 Pa, h = 1 mm, density 1000 kg/m^3,
gravity -2 m/s^2 along z, so the dead load per reference area is p = rho h g = 2 Pa and
q = p a/(E h) = 1e-4 (w0/a ~ 0.03, the small-rotation range of Foeppl's theory). Outer edge
fixed. Poisson ratios 0.3 (grids [4, 16] to [64, 256]) and 0.45 ([4, 16] to [32, 128]).

Reference: the finite-strain SVK membrane the solver models, by our own RK4 shooting
(test_mem_common.hencky_svk_shoot; it gives the anchors' scipy value w0/a = 3.0329498e-2 at
nu 0.3 to 1e-10, which is checked here, and Foeppl-Hencky's C_w in the small-load limit q = 1e-9,
also checked). Foeppl's w0 = C_w(nu) a q^(1/3) (test_mem_common.hencky_shoot) is printed beside it:
at q = 1e-4 the two models differ by -2.1e-5 (nu 0.3) and +1.8e-5 (nu 0.45), which is the size of
the error on [32, 128] now that the clamped edge has its true circular geometry
(docs/membrane.md, "Curved prescribed edges"), so orders are measured against the SVK value.
Centre stress sigma(0) = C_sigma E q^(2/3) from Foeppl's shooting is printed for information.

Tolerance: 1 % on [8, 32] and finer (issue 2). The scheme is second order on this smooth problem,
with the clamped rim in curved cells (docs/membrane.md, "Curved prescribed edges"): asserted, the
observed order of the centre deflection is above 1.8 between every pair of successive grids from
[4, 16] on. Why 1.8: an error C h^2 (1 + c h + ...) shows the order 2 - c h / (2 ln 2) + O(h^2)
between h and h/2, and the measured 2.00-2.03 (docs/verification.md has the table) leave room for
|c h| up to 0.28 on the coarsest pair, while a first-order defect in a strip of cells (the
one-point curved-edge term before the curved cells: 2.06, 1.11, 1.80, 1.95 on the same pairs)
fails it. DR tolerance 1e-9: changing it to 1e-10 moves w0 by
< 1e-7 (relative).
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import (Checks, failed, hencky_shoot, hencky_svk_shoot, load_spec,  # noqa: E402
                             variant, solve_many, np)

NUS = (0.3, 0.45)
GRIDS = {0.3: ([4, 16], [8, 32], [16, 64], [32, 128], [64, 256]), 0.45: ([4, 16], [8, 32], [16, 64], [32, 128])}
ACCURACY_GRIDS = ([8, 32], [16, 64], [32, 128], [64, 256])  # the 1 % applies from [8, 32] up
ORDER_FROM = [4, 16]  # orders asserted between successive grids from here on (see above)
TOL = 0.01
MIN_ORDER = 1.8
ANCHOR_W0 = 3.0329498418e-2  # w0/a, SVK, q = 1e-4, nu = 0.3: bench/anchors/fenics/ref_values.json


def main():
    c = Checks("test_mem_hencky")
    base = load_spec("mem_hencky.json")
    a = base["geometry"]["radius"]
    m = base["material"]
    E, h, rho = m["young"], m["thickness"], m["density"]
    g = -base["loads"][0]["value"][2]
    p = rho * h * g
    q = p * a / (E * h)
    print("q = p a/(E h) = %.6g" % q)
    runs = [(nu, cells) for nu in NUS for cells in GRIDS[nu]]
    specs = [variant(base, **{"material.poisson": nu, "geometry.cells": list(cells)}) for nu, cells in runs]
    results = solve_many(specs, ["Hencky nu=%g %s" % r for r in runs])
    refs = {}
    for nu in NUS:
        cw, cs = hencky_shoot(nu)
        w_svk = hencky_svk_shoot(q, nu) * a
        refs[nu] = (w_svk, cs * E * h * q ** (2 / 3), cw)
        print("nu %.2f: SVK w0 = %.8e m (own shooting); Foeppl C_w = %.7f, w0 = %.8e m (SVK - Foeppl: %+.2e); "
              "C_sigma = %.6f, centre tension %.6g N/m"
              % (nu, w_svk, cw, cw * a * q ** (1 / 3), w_svk / (cw * a * q ** (1 / 3)) - 1, cs, refs[nu][1]))
        # the SVK shooting tends to Foeppl's C_w as q -> 0 (w0/a = C_w q^(1/3) at q = 1e-9; the
        # models differ by O(q^(2/3)) = 1e-6 there)
        c.close(hencky_svk_shoot(1e-9, nu) / 1e-3, cw, 1e-6, "nu %.2f SVK shooting at q = 1e-9 vs Foeppl C_w" % nu)
    c.close(refs[0.3][0] / a, ANCHOR_W0, 1e-8, "SVK shooting vs the anchors' w0/a (scipy, nu 0.3, q 1e-4)")
    print("%-6s %-9s %6s %7s %14s %11s %14s %11s" % ("nu", "grid", "steps", "cpu s", "w0", "err w0",
                                                   "t(centre)", "err t"))
    errs = {}
    for (nu, cells), r in zip(runs, results):
        if failed(c, r):
            continue
        R = np.hypot(r.X[:, 0], r.X[:, 1])
        i = int(np.argmin(R))
        c.check(R[i] < 1e-12, "%s: no node at the centre of the disk (nearest at R = %g)" % (cells, R[i]))
        w0 = -r.x[i, 2]
        w0_ref, t0_ref, _ = refs[nu]
        e = w0 / w0_ref - 1
        Rc = R[r.cells].mean(axis=1)
        inner = Rc <= Rc.min() + 1e-12
        t0 = r.tension[inner].mean()
        print("%-6.2f %-9s %6d %7.2f %14.8e %11.3e %14.6g %11.3e"
              % (nu, cells, r.steps, r.report.get("cpu_seconds", r.wall), w0, e, t0, t0 / t0_ref - 1))
        errs[(nu, tuple(cells))] = e
        c.check(np.all(r.x[:, 2] <= 1e-15), "%s: part of the membrane deflects against the load" % cells)
        if list(cells) in [list(x) for x in ACCURACY_GRIDS]:
            c.close(w0, w0_ref, TOL, "nu %.2f %s centre deflection vs the SVK shooting" % (nu, cells))
    for nu in NUS:
        gs = [tuple(x) for x in GRIDS[nu]]
        for g1, g2 in zip(gs[:-1], gs[1:]):
            k1, k2 = (nu, g1), (nu, g2)
            if k1 in errs and k2 in errs:
                order = math.log(abs(errs[k1]) / abs(errs[k2])) / math.log(2)
                rich = errs[k2] + (errs[k2] - errs[k1]) / 3
                asserted = gs.index(g1) >= gs.index(tuple(ORDER_FROM))
                print("nu %.2f %s -> %s: observed order %.2f (%s); Richardson-extrapolated error %.2e"
                      % (nu, list(g1), list(g2), order,
                         "assert > %.1f" % MIN_ORDER if asserted else "pre-asymptotic, not asserted", rich))
                if asserted:
                    c.check(order > MIN_ORDER, "nu %.2f %s -> %s: observed order %.2f <= %.1f"
                            % (nu, list(g1), list(g2), order, MIN_ORDER))
    c.done()


if __name__ == "__main__":
    main()
