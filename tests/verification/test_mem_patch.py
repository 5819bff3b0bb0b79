# SPDX-License-Identifier: MIT
"""test_mem_patch.py: patch tests and rigid rotation (physics.md B12).

1. Affine patch test (specs/mem_patch.json): every boundary node at the affine stretch
   F = diag(1.3, 0.95) (`edge: all`, `stretch`), neo-Hookean mu = 1e5 Pa, h = 1 mm, on a
   rectangle (6 x 4), an annulus (4 x 24) and a disk (4 x 24: curved, non-rectangular cells and
   the disk's centre patch).
   a. Started at the affine state (`initial.stretch` = F): a uniform F must give zero interior
      force on any grid, so DR's very first residual must be round-off: asserted <= 1e-12 relative
      (about 1e4 ulp; the residual sums ~8 cell contributions of size ~P h per node), and 0 steps.
   b. Started from the reference state (and, on the rectangle, from a 1 mm out-of-plane
      perturbation): DR must converge to the same uniform state. Stretches within 1e-8 of F and
      tensions within 1e-8 of the closed form (t1 = W1/l2, t2 = W2/l1 for W = (mu h/2)(l1^2 + l2^2
      + (l1 l2)^-2 - 3)); DR tolerance 1e-12 x condition ~1e2-1e3 of these grids gives ~1e-10.
      The sheet must end flat (|z| <= 1e-9 m).
2. Rigid rotation (specs/mem_rotation.json): `rotate` of every boundary node of an unstressed
   annulus (4 x 24) and disk (4 x 24) by 0.5 rad.
   a. Plain energy (`wrinkling: false`, a unique equilibrium): the interior must follow the
      rotation, x = R X within 1e-9 m, and carry no stress: |t| <= 1e-8 mu h (round-off of F at
      R = 0.5 m gives strains ~1e-15). DR tolerance 1e-8: with no load and no reaction the residual
      is relative to the solver's floor (modulus h h_min 1e-6), so 1e-10 would ask for forces of a
      1e-16 strain, i.e. round-off; 1e-8 asks for 1e-14.
   b. The default relaxed energy (wrinkling on), rotation 0.1 rad: the rigid rotation is a
      zero-stress equilibrium; the run must converge (DR tolerance 1e-8), with |t| <= 1e-8 mu h.
      (Any l1 <= 1 state is also stress free, so positions are not checked here.)
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, failed, load_spec, variant, solve_many, np  # noqa: E402

F = (1.3, 0.95)
MU, H = 1.0e5, 1.0e-3
GEOMS = {
    "rectangle": {"shape": "rectangle", "width": 1.0, "height": 0.6, "cells": [6, 4]},
    "annulus": {"shape": "annulus", "inner_radius": 0.2, "outer_radius": 0.5, "cells": [4, 24]},
    "disk": {"shape": "disk", "radius": 0.5, "cells": [4, 24]},
}


def nh_tension(l1, l2):
    W1 = MU * H * (l1 - l1 ** -3 * l2 ** -2)
    W2 = MU * H * (l2 - l2 ** -3 * l1 ** -2)
    return sorted((W1 / l2, W2 / l1), reverse=True)


def main():
    c = Checks("test_mem_patch")
    patch = load_spec("mem_patch.json")
    rot = load_spec("mem_rotation.json")
    t_ref = nh_tension(*F)
    runs = []
    for g, geom in GEOMS.items():
        bc = [{"edge": "all", "type": "stretch", "value": list(F)}]
        runs.append(("patch-exact", g, variant(patch, geometry=geom, boundary=bc, initial={"stretch": list(F)})))
        runs.append(("patch-relax", g, variant(patch, geometry=geom, boundary=bc)))
    runs.append(("patch-perturbed", "rectangle",
                 variant(patch, geometry=GEOMS["rectangle"], initial={"perturbation": 1e-3})))
    for g in ("annulus", "disk"):
        s = variant(rot, geometry=GEOMS[g], **{"material.wrinkling": False,
                                              "output.fields": ["position", "tension", "stretch"]})
        runs.append(("rotation-plain", g, s))
    s = variant(rot, geometry=GEOMS["annulus"], boundary=[{"edge": "all", "type": "rotate", "angle": 0.1}],
                **{"solver.tolerance": 1e-8, "solver.max_steps": 20000})
    runs.append(("rotation-relaxed", "annulus", s))
    labels = ["%s %s" % (k, g) for k, g, _ in runs]
    results = solve_many([s for _, _, s in runs], labels)
    print("%-28s %6s %11s %11s %11s %11s" % ("case", "steps", "residual", "err stretch", "err tension", "pos/z err"))
    for (kind, g, spec), lab, r in zip(runs, labels, results):
        if failed(c, r):
            continue
        if kind.startswith("patch"):
            es = np.max(np.abs(r.stretch - np.array(F))) / max(F)
            et = np.max(np.abs(r.tension - np.array(t_ref))) / t_ref[0]
            ez = np.max(np.abs(r.x[:, 2]))
            print("%-28s %6d %11.3e %11.3e %11.3e %11.3e" % (lab, r.steps, r.residual, es, et, ez))
            if kind == "patch-exact":
                c.check(r.steps == 0, "%s: %d DR steps from the exact uniform state (expected 0)" % (lab, r.steps))
                c.check(r.residual <= 1e-12, "%s: interior residual %.3e of a uniform F is not round-off (tol 1e-12)"
                        % (lab, r.residual))
                tol = 1e-12
            else:
                tol = 1e-8
            c.check(es <= tol, "%s: stretch field off F by %.3e (tol %.0e)" % (lab, es, tol))
            c.check(et <= tol, "%s: tension field off the closed form by %.3e (tol %.0e)" % (lab, et, tol))
            c.check(ez <= 1e-9, "%s: sheet not flat (|z| %.3e m)" % (lab, ez))
            c.check(np.all(r.state == 0), "%s: cells not taut under a tensile affine stretch" % lab)
        else:
            ang = spec["boundary"][0]["angle"]
            cs, sn = np.cos(ang), np.sin(ang)
            xr = np.c_[cs * r.X[:, 0] - sn * r.X[:, 1], sn * r.X[:, 0] + cs * r.X[:, 1]]
            ep = np.max(np.abs(r.x[:, :2] - xr))
            et = np.max(np.abs(r.tension)) / (MU * H)
            print("%-28s %6d %11.3e %11s %11.3e %11.3e" % (lab, r.steps, r.residual, "-", et, ep))
            c.check(et <= 1e-8, "%s: rigid rotation carries tension %.3e mu h (tol 1e-8)" % (lab, et))
            if kind == "rotation-plain":
                c.check(ep <= 1e-9, "%s: interior does not follow the rigid rotation (%.3e m)" % (lab, ep))
    c.done()


if __name__ == "__main__":
    main()
