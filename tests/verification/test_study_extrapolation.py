# SPDX-License-Identifier: MIT
"""test_study_extrapolation.py: the two extrapolation levels of a `study` over geometry.cells
(report.study.extrapolated and extrapolated.second, docs/results.md "report.study"), on Hencky's
clamped SVK disk (specs/mem_hencky.json: q = p a/(E h) = 1e-4, nu 0.3, a dead gravity load).

Three studies with `reference: hencky` (so each row carries the centre deflection as
quantity_value): four rows [8,32] .. [64,256] (the second level observes q over three first-level
values), three rows [16,64] .. [64,256] (q = 4, formal), and [4,16], [16,64] .. [64,256], whose
first ratio (4) differs from the others (2), so the second level uses the last three rows. Checked:

1. The report's numbers are the formulas applied to its rows (relative 1e-12; the report writes
   17 digits): h = (n1 n2)^-1/2, r = 2; first level Q1 + (Q1 - Q0)/(r^p - 1) with p observed over
   the last three rows when in [1, 3], else 2; second level R_k = Q_k + (Q_k - Q_k-1)/(r^2 - 1) per
   pair, S = R1 + (R1 - R0)/(r^q - 1), q = 4 or the order observed over three R_k when in [3, 5];
   `error` = |value - reference| / |reference|.
2. Accuracy against the SVK shooting (test_mem_common.hencky_svk_shoot, independent of the
   solver), not against the report's reference: that is Foeppl-Hencky, which differs from the SVK
   membrane the solver models by 2.1e-5 at this load, a thousand times the second level's
   error. Measured at commit e74d991 (the curved rim cell, docs/membrane.md "Curved prescribed
   edges"; relative errors of the centre deflection):
     plain      [4,16] +3.07e-3, [8,32] +7.56e-4, [16,64] +1.89e-4, [32,128] +4.72e-5,
                [64,256] +1.18e-5 (4.0x per halving: C2 h^2 with a small remainder)
     order 2    pairs ending at 16/32/64 rings: -5.13e-7, +9.74e-8, +2.14e-8 (ratio 4.5 at the
                end: the remainder after h^2 is not C4 h^4 on these grids)
     first level in the report (p observed 1.998 over the last three rows): -3.95e-9 (at DR's
                share, below)
     second (q = 4 assumed, also with 4 rows: the observed q is outside [3, 5]): +1.64e-8
   Asserted:
     |first level| < |finest plain| / 2          (measured 3000)
     |second| < |order-2 value of the last pair| (measured 1.3): with the order-2 values
        R0, R1 of one sign and R0 / R1 = rho in (1, 31), S = R1 + (R1 - R0) / 15 has
        |S| = |R1| |1 - (rho - 1) / 15| < |R1|: the second level can only gain on them. That it
        gains 10x or more, as it did when the remainder was C4 h^4 (the one-point curved-edge
        term before e74d991: order-2 values falling 14.5x, second level 26-45x under the first),
        is a property of the expansion, not of the formulas, and no longer asserted.
     |second| < 2e-7                             (measured 1.6e-8)
   DR tolerance 1e-10 for every row: going from 1e-9 to 1e-10 moves the finest row by 1e-8 and the
   second level by 4e-10 (relative), so at 1e-10 DR's share is well under 1e-9, a hundredth of the
   smallest error asserted (1e-11 is below the residual's rounding floor at [64,256]: no
   convergence).

Run time about 6 s (one solver process at a time). Exit 0 pass, 77 skip, 1 fail.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, failed, hencky_svk_shoot, load_spec, solve_many, variant  # noqa: E402

STUDIES = {"four rows": [[8, 32], [16, 64], [32, 128], [64, 256]],
           "three rows": [[16, 64], [32, 128], [64, 256]],
           # ratios 4, 2, 2: the second level falls back to the last three rows
           "unequal ratios": [[4, 16], [16, 64], [32, 128], [64, 256]]}
DR_TOL = 1e-10
EXACT = 1e-12          # report vs formulas (17 digits written)
FIRST_OVER_PLAIN = 2.0
SECOND_OVER_ORDER2 = 1.0
SECOND_MAX = 2e-7


def formulas(rows):
    """The first and second levels from the rows' values, as docs/results.md defines them."""
    Q = [r["quantity_value"] for r in rows]
    h = [1 / math.sqrt(r["value"][0] * r["value"][1]) for r in rows]
    n = len(rows)
    p = 2.0
    if n >= 3:
        d1, d2 = Q[-2] - Q[-3], Q[-1] - Q[-2]
        if d1 != 0 and d2 != 0 and d1 / d2 > 0:
            po = math.log(d1 / d2) / math.log(h[-2] / h[-1])
            if 1 <= po <= 3:
                p = po
    first = Q[-1] + (Q[-1] - Q[-2]) / ((h[-2] / h[-1]) ** p - 1)
    m = 3
    if n >= 4:  # four rows when their three ratios agree within 3 %, else the last three
        rs = [h[k] / h[k + 1] for k in range(n - 4, n - 1)]
        m = 4 if all(abs(x / rs[-1] - 1) <= 0.03 for x in rs) else 3
    Qm, hm = Q[-m:], h[-m:]
    R = [Qm[k + 1] + (Qm[k + 1] - Qm[k]) / ((hm[k] / hm[k + 1]) ** 2 - 1) for k in range(m - 1)]
    r = hm[-2] / hm[-1]
    q = 4.0
    if m == 4:
        d1, d2 = R[1] - R[0], R[2] - R[1]
        if d1 != 0 and d2 != 0 and d1 / d2 > 0 and 3 <= math.log(d1 / d2) / math.log(r) <= 5:
            q = math.log(d1 / d2) / math.log(r)
    second = R[-1] + (R[-1] - R[-2]) / (r ** q - 1)
    return p, first, R, q, second, m


def main():
    c = Checks("test_study_extrapolation")
    base = load_spec("mem_hencky.json")
    a, m = base["geometry"]["radius"], base["material"]
    q_load = m["density"] * m["thickness"] * -base["loads"][0]["value"][2] * a / (m["young"] * m["thickness"])
    w_svk = hencky_svk_shoot(q_load, m["poisson"]) * a
    print("q = %.6g, SVK centre deflection %.10e m (own shooting)" % (q_load, w_svk))
    specs = [variant(base, **{"reference": {"solution": "hencky"}, "solver.tolerance": DR_TOL,
                              "output": {"fields": ["position"], "frames": 1},
                              "study": {"parameter": "geometry.cells", "values": v}})
             for v in STUDIES.values()]
    results = solve_many(specs, list(STUDIES), workers=1)

    def err(value):  # quantity_value is z of the centre node: negative under the load
        return -value / w_svk - 1

    for name, res in zip(STUDIES, results):
        if failed(c, res):
            continue
        st = res.report["study"]
        rows, ex = st["rows"], st.get("extrapolated")
        print("%s:" % name)
        for row in rows:
            print("  %-10s plain %+.3e" % (row["value"], err(row["quantity_value"])))
        if not c.check(ex is not None and "second" in ex, "%s: no extrapolated.second in the report" % name):
            continue
        sec = ex["second"]
        p, first, R, q, second, m_used = formulas(rows)
        print("  first level p %.3f: %+.3e; order-2 values %s; second q %.3f (%s): %+.3e"
              % (ex["order_used"], err(ex["value"]), " ".join("%+.3e" % err(x) for x in R),
                 sec["orders_used"][1], sec["basis"], err(sec["value"])))
        # 1. the report is the formulas applied to its rows
        c.close(ex["order_used"], p, EXACT, "%s: first-level order used" % name)
        c.close(ex["value"], first, EXACT, "%s: first-level value" % name)
        c.check(len(sec["first_level"]) == len(R), "%s: %d first-level values, expected %d"
                % (name, len(sec["first_level"]), len(R)))
        for k, (x, y) in enumerate(zip(sec["first_level"], R)):
            c.close(x, y, EXACT, "%s: order-2 first-level value %d" % (name, k))
        c.check(sec["orders_used"][0] == 2.0, "%s: second level's first order %r, not 2" % (name, sec["orders_used"][0]))
        c.close(sec["orders_used"][1], q, EXACT, "%s: second level's order q" % name)
        c.close(sec["value"], second, EXACT, "%s: second-level value" % name)
        c.check(sec["rows_used"] == m_used, "%s: rows_used %r, expected %d" % (name, sec["rows_used"], m_used))
        c.check(name != "unequal ratios" or m_used == 3, "%s: the test's own rule did not fall back" % name)
        ref = rows[-1]["quantity_reference"]
        c.close(sec["error"], abs(second - ref) / abs(ref), EXACT, "%s: second level's error field" % name)
        if m_used == 3:
            c.check(sec["basis"].startswith("formal order 4"), "%s: basis %r" % (name, sec["basis"]))
        # 2. each level beats the one below it, against the independent SVK reference
        e_plain, e_first = abs(err(rows[-1]["quantity_value"])), abs(err(ex["value"]))
        e_o2, e_second = abs(err(R[-1])), abs(err(sec["value"]))
        c.check(e_first < e_plain / FIRST_OVER_PLAIN, "%s: first level %.3e not %g times under plain %.3e"
                % (name, e_first, FIRST_OVER_PLAIN, e_plain))
        c.check(e_second < e_o2 / SECOND_OVER_ORDER2, "%s: second level %.3e not %g times under the order-2 "
                "value %.3e" % (name, e_second, SECOND_OVER_ORDER2, e_o2))
        c.check(e_second < SECOND_MAX, "%s: second level error %.3e >= %.1e" % (name, e_second, SECOND_MAX))
    c.done()


if __name__ == "__main__":
    main()
