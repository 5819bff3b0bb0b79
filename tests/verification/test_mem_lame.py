# SPDX-License-Identifier: MIT
"""test_mem_lame.py: the Lame annulus under radial tractions with tension-field wrinkling
(physics.md B7, notes/membrane-anchors.md 2.4), on three grids.

Scene (specs/mem_lame.json): annulus R_in = 0.1, R_out = 0.47 m, dead normal tractions T_in = 0.4
(inner edge, pulling inwards) and T_out = 0.1 N/m (outer), SVK E = 1e6 Pa, nu = 0.3, h = 1 mm
(strains ~3e-4: small strain). Grids [8, 32], [16, 64], [32, 128] (radial x circumferential).

References (computed here, test_mem_common.py):
  - L_lin: linear tension-field theory. Wrinkled for R_in < r < L with sigma_rr = T_in R_in/r,
    sigma_tt = 0; taut Lame outside with sigma_tt(L) = 0; L = 0.262284 m.
  - L_svk: the same problem for the finite-strain SVK membrane the solver models, by our own RK4
    shooting (test_mem_common.lame_wrinkle_radius_svk); it differs from L_lin by -4.6e-5 (relative),
    linear in the load, as it must. The grid errors and orders are measured against L_svk.
  - In the wrinkled zone, R P_r = T_in R_in exactly (Div P = 0 with radial tension rays, dead loads
    per reference length), P_r the nominal radial tension; from the output, P_r = t1 w(l1) since the
    wrinkled-cell tension is t1 = P_r / w(l1) (force per current length of the relaxed surface,
    w(l1)^2 = 1 - nu (l1^2 - 1) the SVK natural width).

Estimates from the fields (reference ring radius R of each ring of cells, ring means of the
principal tensions t1 >= t2):
  - L: in the taut zone the hoop tension is t2 = A - B/R^2 and vanishes at L, so L = sqrt(B/A) from
    a least-squares fit of t2 against 1/R^2 over every fully taut ring ("where the ring-mean hoop
    tension extrapolates to zero"). The state map must agree: every ring whose outer edge is inside
    L - h is wrinkled, every ring whose inner edge is beyond L + h is taut (h the ring width).
  - r sigma_rr: max over the fully wrinkled rings of |R P_r / (T_in R_in) - 1|.

Tolerances: both within 1 % on the finest grid (issue 2). The order of the L error over the three
grids (least-squares slope of log|error| against log h) is expected near 2 (second-order Green's-
theorem scheme; the wrinkled/taut interface cuts cells, which perturbs it, see docs/verification.md),
asserted > 1.5. The DR tolerance 1e-8 was chosen after checking that 1e-9 changes L by < 1e-6
(relative) on every grid, far below the grid errors (>= 1e-4).

Prints the steps and wall seconds per grid (the grids run one after another, so that the times are
not of two runs sharing the machine).
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import (Checks, failed, lame_wrinkle_radius, lame_wrinkle_radius_svk,  # noqa: E402
                             load_spec, variant, solve_many, np)

GRIDS = ([8, 32], [16, 64], [32, 128])
TOL_FINE = 0.01
MIN_ORDER = 1.5


def analyse(r, spec):
    g = spec["geometry"]
    r_in, r_out = g["inner_radius"], g["outer_radius"]
    nr = g["cells"][0]
    t_in = spec["loads"][0]["normal"]
    nu = spec["material"]["poisson"]
    Rn = np.hypot(r.X[:, 0], r.X[:, 1])
    Rc = Rn[r.cells].mean(axis=1)  # every cell spans two node rings; their mean radius
    dr = (r_out - r_in) / nr
    ring = np.rint((Rc - r_in) / dr - 0.5).astype(int)
    rows = []
    for k in range(nr):
        m = ring == k
        rows.append({"R": r_in + (k + 0.5) * dr, "t1": r.tension[m, 0].mean(), "t2": r.tension[m, 1].mean(),
                     "taut": bool(np.all(r.state[m] == 0)), "wrinkled": bool(np.all(r.state[m] == 1)),
                     "cells": int(m.sum()),
                     "P1R": (r.tension[m, 0] * np.sqrt(1 - nu * (r.stretch[m, 0] ** 2 - 1)) * Rc[m])})
    taut = [q for q in rows if q["taut"]]
    A = np.vstack([np.ones(len(taut)), [1 / q["R"] ** 2 for q in taut]]).T
    a, b = np.linalg.lstsq(A, np.array([q["t2"] for q in taut]), rcond=None)[0]
    L = math.sqrt(-b / a) if a > 0 and b < 0 else float("nan")
    wr = [q for q in rows if q["wrinkled"]]
    rs_dev = max(np.max(np.abs(q["P1R"] / (t_in * r_in) - 1)) for q in wr) if wr else float("nan")
    return {"L": L, "rows": rows, "dr": dr, "rs_dev": rs_dev, "A": a}


def main():
    c = Checks("test_mem_lame")
    base = load_spec("mem_lame.json")
    g = base["geometry"]
    r_in, r_out = g["inner_radius"], g["outer_radius"]
    t_in, t_out = base["loads"][0]["normal"], base["loads"][1]["normal"]
    m = base["material"]
    L_lin = lame_wrinkle_radius(r_in, r_out, t_in, t_out)
    L_svk = lame_wrinkle_radius_svk(r_in, r_out, t_in, t_out, m["young"], m["poisson"], m["thickness"])
    print("reference: L_lin = %.8f m (linear TFT), L_svk = %.8f m (finite-strain SVK shooting), "
          "difference %.2e" % (L_lin, L_svk, L_svk / L_lin - 1))
    c.check(abs(L_svk / L_lin - 1) < 1e-3, "SVK shooting L %.8f far from the linear %.8f" % (L_svk, L_lin))

    specs = [variant(base, **{"geometry.cells": list(cells)}) for cells in GRIDS]
    results = solve_many(specs, ["Lame %s" % cells for cells in GRIDS], workers=1)
    print("%-10s %6s %8s %8s %10s %11s %11s %11s %s" % ("grid", "steps", "wall s", "cpu s", "L", "err L",
                                                       "err L_lin", "max|rS/TR-1|", "states t/w"))
    errs, hs, table = [], [], []
    for cells, spec, r in zip(GRIDS, specs, results):
        if failed(c, r):
            continue
        a = analyse(r, spec)
        L = a["L"]
        eL = L / L_svk - 1
        counts = [int(np.sum(r.state == k)) for k in (0, 1, 2)]
        print("%-10s %6d %8.2f %8.2f %10.6f %11.3e %11.3e %11.3e %d/%d (%.4f wrinkled)"
              % (cells, r.steps, r.report.get("wall_seconds", r.wall), r.report.get("cpu_seconds", float("nan")),
                 L, eL, L / L_lin - 1, a["rs_dev"], counts[0], counts[1], r.report["states"]["wrinkled"]))
        errs.append(abs(eL))
        hs.append(a["dr"])
        table.append((cells, r.steps, r.report.get("wall_seconds", r.wall), L, eL, a["rs_dev"]))
        c.check(math.isfinite(L), "%s: no hoop-tension fit (a %.3g)" % (cells, a["A"]))
        c.check(counts[2] == 0, "%s: %d slack cells (the whole annulus is in tension)" % (cells, counts[2]))
        # the state map agrees with L (within a ring either side of it)
        for q in a["rows"]:
            if q["R"] + a["dr"] / 2 < L_svk - a["dr"]:
                c.check(q["wrinkled"], "%s: ring at R = %.4f (inside L = %.4f) not wrinkled" % (cells, q["R"], L_svk))
            if q["R"] - a["dr"] / 2 > L_svk + a["dr"]:
                c.check(q["taut"], "%s: ring at R = %.4f (outside L = %.4f) not taut" % (cells, q["R"], L_svk))
        # and every wrinkled cell's smaller tension is exactly 0 (uniaxial tension field)
        w = r.state == 1
        c.check(np.all(r.tension[w, 1] == 0), "%s: wrinkled cells with nonzero lateral tension" % cells)
    if len(errs) == 3:
        print("finest grid %s:" % (GRIDS[-1],))
        c.close(table[-1][3], L_svk, TOL_FINE, "wrinkle radius L (vs finite-strain SVK shooting)")
        c.close(table[-1][3], L_lin, TOL_FINE, "wrinkle radius L (vs linear tension-field theory)")
        c.check(table[-1][5] <= TOL_FINE, "r sigma_rr in the wrinkled zone off T_in R_in by %.3e > %.0e"
                % (table[-1][5], TOL_FINE))
        print("  %-58s max rel dev %.3e (tol %.0e)" % ("R P_r = T_in R_in in the wrinkled zone", table[-1][5], TOL_FINE))
        p12 = math.log(errs[0] / errs[1]) / math.log(hs[0] / hs[1])
        p23 = math.log(errs[1] / errs[2]) / math.log(hs[1] / hs[2])
        slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
        ds = [t[5] for t in table]
        prs = np.polyfit(np.log(hs), np.log(ds), 1)[0]
        print("observed order of the L error: %.2f (8->16), %.2f (16->32), least-squares %.2f (assert > %.1f)"
              % (p12, p23, slope, MIN_ORDER))
        print("observed order of the r sigma_rr error: least-squares %.2f" % prs)
        c.check(slope > MIN_ORDER, "observed order of L %.2f <= %.1f" % (slope, MIN_ORDER))
    c.done()


if __name__ == "__main__":
    main()
