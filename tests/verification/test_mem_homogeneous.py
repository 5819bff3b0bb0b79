# SPDX-License-Identifier: MIT
"""test_mem_homogeneous.py: homogeneous hyperelastic membranes against Treloar's closed forms
(physics.md B1-B3, notes/membrane-anchors.md 2.1).

Cases, each for neo-Hookean (mu = 1e5 Pa) and Mooney-Rivlin (c1 = 4e4, c2 = 1e4 Pa, so mu = 1e5 Pa
too), h = 1 mm, at lambda in {1.1, 2, 4}:

  uniaxial     specs/mem_uniaxial.json: a 1 x 0.5 strip, dead normal tractions N on left and right,
               top and bottom free. N is chosen from Treloar's formula to give lambda:
               NH N = mu h (l - l^-2); MR N = 2h (l - l^-2)(c1 + c2/l). Checked: the stretch along
               the load (cell field and end positions) = lambda; the lateral stretch; the tension
               field t1 = N/w (Cauchy resultant per current length, w = l^-1/2 the natural width),
               t2 = 0.
  equibiaxial  specs/mem_equibiaxial.json: every edge at stretch [l, l]. t1 = t2 = N/l with
               NH N = mu h (l - l^-5), MR N = 2h (l - l^-5)(c1 + c2 l^2).
  pure shear   specs/mem_pure_shear.json: every edge at stretch [l, 1]. t1 = N1 with
               NH N1 = mu h (l - l^-3), MR N1 = 2h (l - l^-3)(c1 + c2); the lateral tension
               t2 = dW/dl2 (l, 1)/l, from the energy's derivative written out here.

The Treloar forms are cross-checked against derivatives of the energies (docs/materials.md) written
out independently below, so a typo in either is caught before the solver is judged.

Lateral stretch of the uniaxial strip. With the relaxed energy (wrinkling on, the default) the
energy does not depend on the lateral stretch below the natural width, so every l2 <= w(l) is an
equilibrium of the same tension; the test asserts that l2 <= w(1 + 1e-7) and that the tension is
Treloar's, and reports l2 and the state map. The lateral stretch itself is checked against
w = l^-1/2 in a second run with `material.wrinkling: false` (the plain energy, whose equilibrium is
unique, which is Treloar's problem).

Tolerance. The issue asks for 0.1 %. Here the homogeneous state is an exact solution of the
discrete equations (Green's-theorem F reproduces an affine map exactly; edge tractions are lumped by
tributary length, consistent with a uniform P), so the only error is DR's stopping residual
(1e-10 relative) times the condition number of an 8 x 4 grid (about n^2 ~ 1e2): about 1e-8. The test
asserts 1e-6, which is inside the issue's 0.1 % and would catch any error in a law, its natural
width, the tension definition or the load lumping.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, failed, load_spec, variant, solve_many, np  # noqa: E402

TOL = 1e-6
H = 1e-3
LAWS = {
    "neo_hookean": {"law": "neo_hookean", "shear_modulus": 1.0e5, "thickness": H},
    "mooney_rivlin": {"law": "mooney_rivlin", "c1": 4.0e4, "c2": 1.0e4, "thickness": H},
}
STRETCHES = (1.1, 2.0, 4.0)


# ---- independent energy derivatives (incompressible, l3 = 1/(l1 l2)) ------------------------

def dW(law, l1, l2):
    """(dW/dl1, dW/dl2) per reference area for W = h[c1 (I1 - 3) + c2 (I2 - 3)]
    (neo-Hookean: c1 = mu/2, c2 = 0); I1 = l1^2 + l2^2 + (l1 l2)^-2, I2 = l1^-2 + l2^-2 + (l1 l2)^2."""
    if law["law"] == "neo_hookean":
        c1, c2 = law["shear_modulus"] / 2, 0.0
    else:
        c1, c2 = law["c1"], law["c2"]
    h = law["thickness"]
    W1 = h * (c1 * (2 * l1 - 2 * l1 ** -3 * l2 ** -2) + c2 * (-2 * l1 ** -3 + 2 * l1 * l2 * l2))
    W2 = h * (c1 * (2 * l2 - 2 * l2 ** -3 * l1 ** -2) + c2 * (-2 * l2 ** -3 + 2 * l2 * l1 * l1))
    return W1, W2


def natural_width(law, l):
    """Root of dW/dl2 (l, w) = 0 by bisection on (0, l] (independent of the closed form)."""
    lo, hi = 1e-6, l
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if dW(law, l, mid)[1] < 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def treloar(law, case, l):
    """Nominal tension N1 per reference length (membrane-anchors 2.1 x h)."""
    h = law["thickness"]
    if law["law"] == "neo_hookean":
        mu = law["shear_modulus"]
        return {"uniaxial": mu * h * (l - l ** -2), "equibiaxial": mu * h * (l - l ** -5),
                "pure_shear": mu * h * (l - l ** -3)}[case]
    c1, c2 = law["c1"], law["c2"]
    return {"uniaxial": 2 * h * (l - l ** -2) * (c1 + c2 / l),
            "equibiaxial": 2 * h * (l - l ** -5) * (c1 + c2 * l * l),
            "pure_shear": 2 * h * (l - l ** -3) * (c1 + c2)}[case]


def expected(law, case, l):
    """(l1, l2, t1, t2) of the homogeneous state; t = Cauchy resultant per current length."""
    if case == "uniaxial":
        w = natural_width(law, l)
        N = dW(law, l, w)[0]
        return l, w, N / w, 0.0
    if case == "equibiaxial":
        N = dW(law, l, l)[0]
        return l, l, N / l, N / l
    W1, W2 = dW(law, l, 1.0)
    t = sorted((W1 / 1.0, W2 / l), reverse=True)
    return l, 1.0, t[0], t[1]


def main():
    c = Checks("test_mem_homogeneous")
    # 1. the references agree with each other (energy derivative vs Treloar's closed forms)
    for name, law in LAWS.items():
        for l in STRETCHES:
            w = natural_width(law, l)
            c.check(abs(w - l ** -0.5) < 1e-12, "%s natural width %.15g vs l^-1/2" % (name, w))
            pairs = (("uniaxial", dW(law, l, w)[0]), ("equibiaxial", dW(law, l, l)[0]),
                     ("pure_shear", dW(law, l, 1.0)[0]))
            for case, N in pairs:
                ref = treloar(law, case, l)
                c.check(abs(N - ref) <= 1e-12 * abs(ref),
                        "%s %s l=%g: dW/dl1 %.15g vs Treloar %.15g" % (name, case, l, N, ref))

    # 2. the solver
    base = {"uniaxial": load_spec("mem_uniaxial.json"),
            "equibiaxial": load_spec("mem_equibiaxial.json"),
            "pure_shear": load_spec("mem_pure_shear.json")}
    runs = []
    for name, law in LAWS.items():
        for case in ("uniaxial", "equibiaxial", "pure_shear"):
            for l in STRETCHES:
                if case == "uniaxial":
                    N = treloar(law, case, l)
                    loads = [{"type": "traction", "edge": "left", "normal": N},
                             {"type": "traction", "edge": "right", "normal": N}]
                    s = variant(base[case], material=dict(law), loads=loads)
                    runs.append((name, case, l, True, s))
                    s2 = variant(s, **{"material.wrinkling": False,
                                       "output.fields": ["position", "tension", "stretch"]})
                    runs.append((name, case, l, False, s2))
                else:
                    v = [l, l] if case == "equibiaxial" else [l, 1.0]
                    s = variant(base[case], material=dict(law),
                                boundary=[{"edge": "all", "type": "stretch", "value": v}])
                    runs.append((name, case, l, True, s))
    labels = ["%s %s l=%g%s" % (r[0], r[1], r[2], "" if r[3] else " (wrinkling off)") for r in runs]
    results = solve_many([r[4] for r in runs], labels)

    print("%-40s %6s %6s %11s %11s %11s %11s %s" % ("case", "steps", "wall", "err l1", "err l2",
                                                   "err t1", "|t2|/t1", "states t/w/s"))
    table = []
    for (name, case, l, wrinkling, spec), lab, r in zip(runs, labels, results):
        if failed(c, r):
            continue
        l1e, l2e, t1e, t2e = expected(LAWS[name], case, l)
        st = r.stretch
        tn = r.tension
        e_l1 = np.max(np.abs(st[:, 0] - l1e)) / l1e
        e_l2 = np.max(np.abs(st[:, 1] - l2e)) / l2e
        e_t1 = np.max(np.abs(tn[:, 0] - t1e)) / t1e
        e_t2 = np.max(np.abs(tn[:, 1] - t2e)) / t1e
        state = r.state if r.state is not None else np.zeros(len(r.cells))  # wrinkling off: taut
        counts = [int(np.sum(state == k)) for k in (0, 1, 2)]
        print("%-40s %6d %6.2f %11.3e %11.3e %11.3e %11.3e %s"
              % (lab, r.steps, r.wall, e_l1, e_l2, e_t1, e_t2, "/".join(map(str, counts))))
        table.append((lab, r.steps, r.wall, e_l1, e_l2, e_t1, e_t2))
        c.check(e_l1 <= TOL, "%s: stretch l1 off by %.3e (tol %.0e)" % (lab, e_l1, TOL))
        c.check(e_t1 <= TOL, "%s: tension t1 off by %.3e (expected %.8g, got %.8g..%.8g)"
                % (lab, e_t1, t1e, tn[:, 0].min(), tn[:, 0].max()))
        c.check(e_t2 <= TOL, "%s: tension t2 off by %.3e of t1 (expected %.8g)" % (lab, e_t2, t2e))
        if case == "uniaxial":
            # the stretch along the load from the end positions as well as from the cells
            W = spec["geometry"]["width"]
            left = np.abs(r.X[:, 0]) < 1e-12
            right = np.abs(r.X[:, 0] - W) < 1e-12
            lam_ends = (r.x[right, 0].mean() - r.x[left, 0].mean()) / W
            c.check(abs(lam_ends - l) <= TOL * l, "%s: end-to-end stretch %.10g vs %g" % (lab, lam_ends, l))
            if wrinkling:
                # relaxed energy: any l2 <= w is an equilibrium (see the docstring)
                c.check(np.all(st[:, 1] <= l2e * (1 + 1e-7)),
                        "%s: lateral stretch %.8g above the natural width %.8g" % (lab, st[:, 1].max(), l2e))
                c.check(counts[2] == 0, "%s: %d slack cells in a strip under tension" % (lab, counts[2]))
            else:
                c.check(e_l2 <= TOL, "%s: lateral stretch off the natural width by %.3e" % (lab, e_l2))
        else:
            c.check(e_l2 <= TOL, "%s: stretch l2 off by %.3e" % (lab, e_l2))
            c.check(counts[0] == len(state), "%s: %d cells not taut" % (lab, len(state) - counts[0]))
    c.done()


if __name__ == "__main__":
    main()
