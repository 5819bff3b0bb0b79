# SPDX-License-Identifier: MIT
"""test_mem_gough_joule.py: Gough-Joule effect of the entropic rubber law: tension of a strip
held at fixed length against temperature, and the thermoelastic inversion (physics.md 1.3c, B11).

Scene (specs/mem_gough_joule.json): a 1 x 0.25 strip, 8 x 4 cells, entropic neo-Hookean
mu0 = 0.4 MPa at theta0 = 293 K, h = 0.1 mm, alpha = 2.2e-4 /K; uniform temperature theta.
The strip is held at a fixed length: left and right edges at stretch [l, w], top and bottom free,
where w = lt^(3/2) l^(-1/2) is the law's natural width at theta (physics.md 2.2). The
homogeneous uniaxial state (l1 = l, l2 = w) is then an exact equilibrium of the free-sided strip;
the test checks that the solver's stretch field is that state (l1 = l, l2 = w within 1e-6 for the
taut cells and l2 <= w(1 + 1e-6) for the wrinkled ones, to which a free side may relax at no energy),
so the clamped ends impose nothing the strip would not do by itself.

Reference (test_mem_common.entropic_N): N(l, theta) = (theta/theta0) mu0 h lt^2 (le - le^-2),
le = l/lt, lt = 1 + alpha (theta - theta0), the nominal tension per reference length. From the
output N = t1 w (the tension field is the force per current length of the relaxed surface, whose
width is w in a taut or a wrinkled cell alike).

Stretches 1.03 and 1.05 (below the inversion stretch 1.0572, computed here from dN/dtheta = 0), and
1.065, 1.1 and 2 (above it), each at theta = 283, 293 and 303 K. Checks:
  - N against the formula at every (l, theta): 1e-6 relative; the state is homogeneous and exact
    in the discrete equations, so only DR's stopping residual 1e-10 x condition ~1e2 remains.
  - the sign of N(303) - N(283) at fixed l: negative below the inversion (thermal expansion slackens
    the strip), positive above it (the entropic stiffening wins), as the formula says; the sign
    changes between 1.05 and 1.065, which brackets the inversion stretch 1.0572.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import (Checks, entropic_N, entropic_inversion, failed,  # noqa: E402
                             load_spec, variant, solve_many, np)

STRETCHES = (1.03, 1.05, 1.065, 1.1, 2.0)
TEMPS = (283.0, 293.0, 303.0)
TOL = 1e-6


def main():
    c = Checks("test_mem_gough_joule")
    base = load_spec("mem_gough_joule.json")
    m = base["material"]
    mu0h, alpha, th0 = m["shear_modulus"] * m["thickness"], m["expansion"], m["reference_temperature"]
    lam_inv = entropic_inversion(alpha, th0)
    print("inversion stretch (dN/dtheta = 0 at theta0): %.6f" % lam_inv)
    c.check(STRETCHES[1] < lam_inv < STRETCHES[2], "inversion %.5f not between the stretches %g and %g"
            % (lam_inv, STRETCHES[1], STRETCHES[2]))
    runs, specs = [], []
    for l in STRETCHES:
        for T in TEMPS:
            lt = 1 + alpha * (T - th0)
            w = lt ** 1.5 * l ** -0.5
            bc = [{"edge": e, "type": "stretch", "value": [l, w]} for e in ("left", "right")]
            specs.append(variant(base, **{"temperature.value": T, "boundary": bc}))
            runs.append((l, T, w))
    results = solve_many(specs, ["entropic l=%g theta=%g" % (l, T) for l, T, _ in runs])
    N = {}
    print("%6s %7s %6s %16s %16s %11s %11s %s" % ("l", "theta", "steps", "N = t1 w", "reference", "rel err",
                                                 "l2/w - 1", "states t/w/s"))
    for (l, T, w), r in zip(runs, results):
        if failed(c, r):
            continue
        Nref = entropic_N(l, T, mu0h, alpha, th0)
        Nc = r.tension[:, 0] * w
        err = np.max(np.abs(Nc - Nref)) / Nref
        counts = [int(np.sum(r.state == k)) for k in (0, 1, 2)]
        dl2 = r.stretch[:, 1] / w - 1
        print("%6.3f %7.1f %6d %16.10g %16.10g %11.3e %11.2e %s" % (l, T, r.steps, Nc.mean(), Nref, err,
                                                                 np.max(np.abs(dl2)), "/".join(map(str, counts))))
        N[(l, T)] = Nc.mean()
        c.check(err <= TOL, "l=%g theta=%g: N off the entropic formula by %.3e (tol %.0e)" % (l, T, err, TOL))
        c.check(np.max(np.abs(r.stretch[:, 0] / l - 1)) <= TOL, "l=%g theta=%g: l1 not uniform at l" % (l, T))
        taut = r.state == 0
        c.check(np.all(np.abs(dl2[taut]) <= TOL), "l=%g theta=%g: taut cells off the natural width" % (l, T))
        c.check(np.all(dl2 <= TOL), "l=%g theta=%g: lateral stretch above the natural width" % (l, T))
        c.check(counts[2] == 0, "l=%g theta=%g: slack cells in a strip under tension" % (l, T))
        c.check(np.all(r.tension[:, 1] <= TOL * r.tension[:, 0]), "l=%g theta=%g: lateral tension not 0" % (l, T))
    print("%6s %14s %14s %s" % ("l", "dN computed", "dN formula", "sign (303 K - 283 K)"))
    for l in STRETCHES:
        if (l, TEMPS[0]) in N and (l, TEMPS[-1]) in N:
            d = N[(l, TEMPS[-1])] - N[(l, TEMPS[0])]
            dref = entropic_N(l, TEMPS[-1], mu0h, alpha, th0) - entropic_N(l, TEMPS[0], mu0h, alpha, th0)
            want = -1 if l < lam_inv else 1
            print("%6.3f %14.6e %14.6e %s" % (l, d, dref, "+" if d > 0 else "-"))
            c.check(np.sign(dref) == want, "formula's dN/dtheta at l=%g has the wrong sign" % l)
            c.check(np.sign(d) == want, "l=%g: heating %s the tension; below the inversion %.4f it must fall, above it rise"
                    % (l, "raises" if d > 0 else "lowers", lam_inv))
            c.check(abs(d - dref) <= 1e-4 * abs(dref), "l=%g: dN %.6e vs formula %.6e" % (l, d, dref))
    c.done()


if __name__ == "__main__":
    main()
