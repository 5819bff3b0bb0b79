# SPDX-License-Identifier: MIT
"""test_mem_axisym_refs.py: the solver's exact axisymmetric references `hencky_svk` and
`inflated_disk` (solver/reference/axisym_refs.c) against the test suite's own shooting
(test_mem_common.axisym_disk and inflated_disk: Python, written separately, sharing no code with
the C), and the 422 past the inflation's limit point.

1. Reference values. Each case is one velum-solve run stopped after one step (solver.max_steps 1;
   the reference is built before the solve and written to report.json whatever the termination):
   error.quantities.centre_deflection_reference and error.reference_profile (21 radii: radial
   displacement, deflection, meridional and hoop Cauchy tensions, centre stretch) are compared
   with the Python shooting at the same radii.
   - hencky_svk: q = p a/(E h) in {1e-5, 1e-3, 3e-2} x nu in {0, 0.3, 0.49}, follower pressure,
     and the dead load (vertical gravity) at nu 0.3 for each q;
   - inflated_disk: neo-Hookean at p a/(mu h) in {0.25, 1.0, 1.5, 1.85} (the last just below the
     maximum 1.879), Mooney-Rivlin c2/c1 = 0.1 at 1.0, c2/c1 = 0.3 at 3.0 (a curve without a
     maximum up to there) and c2/c1 = 0.05 at 2.2, past its maximum 2.1605: the stiffening
     branch beyond the snap-through at centre stretch 6.66, which the test's own continuation in
     the pressure (not the solver's scan of the centre stretch) must reach too.
   Tolerance 1e-9 relative (deflection and radial displacement relative to the largest of each,
   tensions relative to the largest tension; centre stretch relative): both codes are RK4 with
   the step graded towards the centre, the C on 4000 steps, the Python on 1000 (its own
   refinement to 2000 moves its values by < 1e-11 on these cases), so the codes should agree to
   ~1e-11; 1e-9 leaves room for the conditioning of the clamp near the limit point, not for a
   wrong equation, which moves these values by > 1e-4. The C's own tolerance (change between
   its 2000- and 4000-step solves) is asserted < 1e-10.
2. The limit point: a neo-Hookean disk at p a/(mu h) = 2.0 is refused by `velum-solve
   --validate` (exit 2) with the problem at /loads/0/value, and the maximum it names agrees with
   the test's own: q(lam0) by bisection on the Python shooting on a golden-section search, to
   1e-6 (the C finds the maximum on 200-step shots: ~1e-9; 1e-6 allows for both searches'
   flat optimum, where q moves by ~(d lam)^2).
3. Studies over geometry.cells [8,32] .. [64,256] with hencky_svk (issue 24's SVK disk:
   a 0.2 m, E 3 GPa, nu 0.3, h 50 um, 50 Pa), and over [8,32] .. [32,128] with inflated_disk at
   p a/(mu h) = 1.0 and 1.5 (the full [4,16]..[64,256] studies are in bench/accuracy.sh,
   docs/accuracy.md; the inflation's 64x256 row, order 1.97 there at both loads, would add 25 s and
   no check the 32x128 row does not make). Asserted: the centre
   deflection's error against the exact value falls > 3x per halving of the cells (order > 1.58:
   the scheme is second order, 4x; a reference with a modelling floor, as `hencky` is, makes the
   ratio fall towards 1), and every observed l2 order is >= 1.8 (issue 24's requirement for the
   three finest steps of its [4,16] .. [64,256] study: the test's orders are those steps'). Why
   1.8 is the bound a second-order scheme must meet here and a defect must fail: the error is
   e(h) = C h^2 (1 + c h + ...), so the order observed between h and h/2 is
   2 - log2((1 + c h) / (1 + c h / 2)) = 2 - c h / (2 ln 2) + O(h^2), a deficit that halves with
   every halving of the cells; the curved rim cell (docs/membrane.md, "Curved prescribed edges")
   gives 1.70, 1.85, 1.93, 1.96 on [4,16] .. [64,256] (deficits 0.30, 0.15, 0.07, 0.04: the
   halving), so >= 1.8 holds from [16,64] on with the 16x64 step's margin 0.05 and the later
   steps' 0.13, 0.16. A defect in a strip of cells, as the one-point curved-edge term of the
   sub-triangle scheme had (the rim slope scaled by h_T / (h_T + 4 s / 3): relative O(h) in a
   strip one cell wide), competes with the interior error and showed 1.07, 1.56, 1.79 on the same
   steps: it fails the bound.
"""

import json
import math
import os
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import (Checks, axisym_disk, inflated_disk, _axisym_law,  # noqa: E402
                             _axisym_shoot, solver_path, np)

TOL = 1e-9
TOL_SELF = 1e-10
RADII = [k / 20 for k in range(21)]


def run_ref(spec):
    """velum-solve on spec; returns report.json (exit 3: the step limit of the one-step runs)."""
    with tempfile.TemporaryDirectory(prefix="velum-axisym-") as tmp:
        path = os.path.join(tmp, "spec.json")
        with open(path, "w") as f:
            json.dump(spec, f)
        out = os.path.join(tmp, "out")
        p = subprocess.run([solver_path(), path, "--out", out, "--quiet"], capture_output=True,
                           text=True)
        if p.returncode not in (0, 3):
            raise RuntimeError("velum-solve exited %d: %s" % (p.returncode, p.stderr[-1000:]))
        with open(os.path.join(out, "report.json")) as f:
            return json.load(f)


def svk_spec(q, nu, follower):
    a, E, h = 0.2, 3e9, 5e-5
    p = q * E * h / a
    load = ({"type": "pressure", "value": p} if follower else
            {"type": "gravity", "value": [0, 0, -p / (1000 * h)]})
    return {"model": "membrane", "name": "hencky_svk reference",
            "geometry": {"shape": "disk", "radius": a, "cells": [4, 16]},
            "material": {"law": "saint_venant_kirchhoff", "young": E, "poisson": nu,
                         "thickness": h, "density": 1000},
            "loads": [load], "boundary": [{"edge": "outer", "type": "fixed"}],
            "solver": {"max_steps": 1}, "reference": {"solution": "hencky_svk"}}


def rubber_spec(q, ratio=None, cells=(4, 16)):
    a, h, mu = 0.1, 1e-3, 4e5
    mat = {"law": "neo_hookean", "shear_modulus": mu, "thickness": h}
    if ratio is not None:
        c1 = mu / (2 * (1 + ratio))
        mat = {"law": "mooney_rivlin", "c1": c1, "c2": ratio * c1, "thickness": h}
    return {"model": "membrane", "name": "inflated_disk reference",
            "geometry": {"shape": "disk", "radius": a, "cells": list(cells)},
            "material": mat, "loads": [{"type": "pressure", "value": q * mu * h / a}],
            "boundary": [{"edge": "outer", "type": "fixed"}],
            "solver": {"max_steps": 1}, "reference": {"solution": "inflated_disk"}}


def compare(c, label, rep, own, a, G, sign):
    """The C reference in report.json against the Python solution own (units a, G)."""
    e = rep["error"]
    prof = e["reference_profile"]
    c.check(prof["tolerance"] < TOL_SELF, "%s: the solver's own tolerance %.2e >= %.0e"
            % (label, prof["tolerance"], TOL_SELF))
    idx = [int(np.argmin(abs(own.R - r))) for r in RADII]
    c.check(max(abs(own.R[i] - r) for i, r in zip(idx, RADII)) < 1e-15, "%s: radii" % label)
    worst = {}
    for key, mine, scale in (("deflection", sign * a * own.w, a * abs(own.w0)),
                             ("radial_displacement", a * own.ur, a * max(abs(own.ur).max(), 1e-300)),
                             ("tension_meridional", G * own.tm, G * own.tm.max()),
                             ("tension_hoop", G * own.th, G * own.tm.max())):
        d = max(abs(prof[key][k] - mine[i]) for k, i in enumerate(idx)) / scale
        worst[key] = d
        c.check(d <= TOL, "%s: %s differs from the own shooting by %.2e of its largest value (> %.0e)"
                % (label, key, d, TOL))
    cd = e["quantities"]["centre_deflection_reference"]
    dw0 = abs(cd - sign * a * own.w0) / (a * abs(own.w0))
    dl0 = abs(prof["centre_stretch"] - own.lam0) / own.lam0
    c.check(dw0 <= TOL, "%s: centre deflection %.12e vs own %.12e (rel %.2e)" % (label, cd, sign * a * own.w0, dw0))
    c.check(dl0 <= TOL, "%s: centre stretch %.12f vs own %.12f (rel %.2e)" % (label, prof["centre_stretch"], own.lam0, dl0))
    print("  %-44s w0/a %.10f lam0 %.10f | rel diff w0 %.1e lam0 %.1e w %.1e ur %.1e tm %.1e th %.1e"
          " | own tol %.1e" % (label, own.w0, own.lam0, dw0, dl0, worst["deflection"],
                               worst["radial_displacement"], worst["tension_meridional"],
                               worst["tension_hoop"], prof["tolerance"]))


def check_references(c):
    print("1. reference values, solver vs own shooting (tolerance %.0e)" % TOL)
    for q in (1e-5, 1e-3, 3e-2):
        for nu, follower in [(0.0, True), (0.3, True), (0.49, True), (0.3, False)]:
            label = "hencky_svk q %g nu %g %s" % (q, nu, "follower" if follower else "dead")
            spec = svk_spec(q, nu, follower)
            own = axisym_disk(("svk", nu), q, follower, radii=RADII)
            rep = run_ref(spec)
            compare(c, label, rep, own, 0.2, 3e9 * 5e-5, 1 if follower else -1)
    for q, ratio in [(0.25, None), (1.0, None), (1.5, None), (1.85, None), (1.0, 0.1), (3.0, 0.3),
                     (2.2, 0.05)]:
        law = ("neo_hookean",) if ratio is None else ("mooney_rivlin", ratio)
        label = "inflated_disk %s q %g" % ("neo-Hookean" if ratio is None else "MR c2/c1 %g" % ratio, q)
        own = inflated_disk(law, q, radii=RADII)
        rep = run_ref(rubber_spec(q, ratio))
        compare(c, label, rep, own, 0.1, 4e5 * 1e-3, 1)
        # c2/c1 = 0.05 at 2.2: past its maximum (2.1605), on the branch that stiffens again
        want = "stiffening" if ratio == 0.05 else "first branch"
        c.check(rep["error"]["reference_profile"]["branch"].startswith(want),
                "%s: branch %s, not %s" % (label, rep["error"]["reference_profile"]["branch"], want))


def own_limit():
    """The neo-Hookean inflation maximum by the Python shooting: q(lam0) by bisection on q for the
    clamp (400 steps), maximised by golden section on [1.9, 2.5]."""
    T = _axisym_law(("neo_hookean",))

    def q_of(lam0):
        lo, hi = 0.0, 4.0
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            f = _axisym_shoot(T, mid, True, lam0, 400, 1e-6)[0]
            lo, hi = (mid, hi) if f is not None and f > 0 else (lo, mid)
        return 0.5 * (lo + hi)
    g = 0.5 * (math.sqrt(5) - 1)
    a, b = 1.9, 2.5
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = q_of(x1), q_of(x2)
    while b - a > 1e-5:
        if f1 > f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = q_of(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = q_of(x2)
    return max(f1, f2), 0.5 * (a + b)


def check_limit(c):
    print("2. the limit point")
    qmax, lmax = own_limit()
    print("  own: neo-Hookean inflation maximum p a/(mu h) = %.8f at centre stretch %.5f" % (qmax, lmax))
    with tempfile.TemporaryDirectory(prefix="velum-axisym-") as tmp:
        path = os.path.join(tmp, "spec.json")
        with open(path, "w") as f:
            json.dump(rubber_spec(2.0), f)
        p = subprocess.run([solver_path(), "--validate", path], capture_output=True, text=True)
    msg = p.stdout + p.stderr
    print("  " + msg.strip().replace("\n", "\n  "))
    c.check(p.returncode == 2, "--validate past the limit point exited %d, not 2" % p.returncode)
    c.check("/loads/0/value" in msg and "limit point" in msg,
            "the problem names /loads/0/value and the limit point: %s" % msg)
    m = re.search(r"p a/\(mu h\) = ([0-9.]+)\) at centre stretch ([0-9.]+)", msg)
    if c.check(m is not None, "the message gives the maximum p a/(mu h): %s" % msg):
        c.close(float(m.group(1)), qmax, 1e-6, "the solver's maximum p a/(mu h) vs own")


def check_studies(c):
    print("3. studies (the full ones: bench/accuracy.sh)")
    svk = svk_spec(50 * 0.2 / (3e9 * 5e-5), 0.3, True)
    cases = [("hencky_svk", svk, 1.8, [[8, 32], [16, 64], [32, 128], [64, 256]])] + [
        ("inflated_disk q %g" % q, rubber_spec(q), 1.8, [[8, 32], [16, 64], [32, 128]])
        for q in (1.0, 1.5)]
    specs = []
    for label, spec, _, grids in cases:
        spec["solver"] = {"tolerance": 1e-10, "max_steps": 2000000}
        spec["study"] = {"parameter": "geometry.cells", "values": grids}
        specs.append(spec)
    with ThreadPoolExecutor(max_workers=2) as ex:
        reports = list(ex.map(run_ref, specs))
    for (label, spec, min_order, grids), rep in zip(cases, reports):
        rows = rep["study"]["rows"]
        errs = []
        for row in rows:
            qe = abs(row["quantity_value"] / row["quantity_reference"] - 1)
            errs.append(qe)
            print("  %-20s %-10s steps %5d  l2 %.3e  order %s  centre deflection error %.3e"
                  % (label, row["value"], row["steps"], row["error"],
                     "-" if row["order"] is None else "%.2f" % row["order"], qe))
        for e1, e2, g in zip(errs[:-1], errs[1:], grids[1:]):
            c.check(e1 / e2 > 3, "%s: the centre deflection error falls only %.2fx to %s"
                    % (label, e1 / e2, g))
        orders = [row["order"] for row in rows[1:]]
        for o, g in zip(orders, grids[1:]):
            c.check(o >= min_order, "%s: observed l2 order %.2f < %.1f at %s" % (label, o, min_order, g))


def main():
    c = Checks("test_mem_axisym_refs")
    check_references(c)
    check_limit(c)
    check_studies(c)
    c.done()


if __name__ == "__main__":
    main()
