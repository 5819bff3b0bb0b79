#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""test_sail_quadrant.py: the solar-sail quadrant of config/examples/solar_sail_quadrant.json.

A region (hub at the origin, booms along x and y to the corners (1, 0) and (0, 1), an inward
circular-arc scallop between the corners) of Mylar/Al laminate, held at three nodes (the hub
fixed, each corner pulled outward along its boom), in sunlight with a conduction temperature and
insulated edges. Checks what the physics fixes:

1. The temperature is the radiative equilibrium everywhere: with no edge condition and even
   sunlight every node absorbs a S cos(theta) and emits sigma (eps_f + eps_b) (T^4 - Ta^4), so
   T = (a S cos(theta) / (sigma (eps_f + eps_b)) + Ta^4)^(1/4). The Newton solve stops at a
   heat imbalance of temperature.tolerance (1e-10) times the gross flow; dT / T = dq / (4 q),
   so 10 x that tolerance bounds the relative error with room for rounding.
2. The three reactions balance: their sum is the residual force the relaxation leaves, at most
   solver.tolerance times the force scale at each of the nodes.
3. Wrinkles fan from the corners: in tension-field theory a point load sends straight tension
   rays out of the load point (the wrinkles run along them). In every wrinkled cell between one
   and twenty cell sizes h from a corner, the major principal stretch direction (from the
   cell's deformation gradient; the thermal contraction is isotropic and does not turn it)
   must point at the corner within atan(h / r): the load point is resolved only to the cells
   around the corner node, a spot of size h seen from r. Each corner must have such a fan (at
   least 20 wrinkled cells in that ring: the example has about 175 in each).

Exit 0 pass, 1 fail, 77 skip."""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import ROOT, Checks, np, solve  # noqa: E402

EXAMPLE = os.path.join(ROOT, "config", "examples", "solar_sail_quadrant.json")
SIGMA = 5.670374419e-8  # Stefan-Boltzmann, W/(m^2 K^4), CODATA 2018 (exact in SI)
C = Checks("test_sail_quadrant")


def check(name, ok, detail):
    print(("ok   " if ok else "FAIL ") + name + ": " + detail)
    C.check(ok, name + ": " + detail)


def major_directions(X, x, cells):
    """Unit major principal directions of C = F^T F per quadrilateral, in the reference plane;
    F from the cell's two diagonals."""
    a, b, c, d = cells.T
    dX = np.stack([X[c] - X[a], X[d] - X[b]], axis=2)
    dx = np.stack([x[c] - x[a], x[d] - x[b]], axis=2)
    F = dx @ np.linalg.inv(dX)
    _, v = np.linalg.eigh(np.transpose(F, (0, 2, 1)) @ F)
    return v[:, :, 1]


def check_fans(spec, X, x, cells, state):
    h = spec["geometry"]["size"]
    e1 = major_directions(X, x, cells)
    cen = X[cells].mean(axis=1)
    for name, corner in (("(1, 0)", (1.0, 0.0)), ("(0, 1)", (0.0, 1.0))):
        r = np.asarray(corner) - cen
        dist = np.hypot(r[:, 0], r[:, 1])
        m = (state == 1) & (dist > h) & (dist < 20 * h)
        cosang = np.abs(np.sum(e1[m] * r[m], axis=1)) / dist[m]
        ang = np.degrees(np.arccos(np.clip(cosang, 0.0, 1.0)))
        tol = np.degrees(np.arctan(h / dist[m]))
        worst = float(np.max(ang - tol)) if m.any() else 0.0
        check("wrinkles fan from the corner " + name, m.sum() >= 20 and worst <= 0.0,
              "%d wrinkled cells within 20 h, tension rays at most %.2f deg off the corner "
              "(median %.2f), largest excess over atan(h / r) %.2f deg" %
              (int(m.sum()), float(ang.max()) if m.any() else 0.0,
               float(np.median(ang)) if m.any() else 0.0, worst))


def main():
    with open(EXAMPLE) as f:
        spec = json.load(f)
    th = spec["temperature"]
    r = solve(spec, "solar_sail_quadrant")
    rep, cells, state = r.report, r.cells, r.state
    X, x, T = r.X[:, :2], r.x[:, :2], r.fields["temperature"]
    check("converged", rep["termination"]["reason"] == "converged", rep["termination"]["detail"])
    q = th["absorptivity"] * th["solar_flux"] * math.cos(math.radians(th.get("sun_angle", 0.0)))
    eps = th["emissivity_front"] + th["emissivity_back"]
    t_eq = (q / (SIGMA * eps) + th["ambient"] ** 4) ** 0.25
    dev = float(np.max(np.abs(T - t_eq)) / t_eq)
    check("radiative equilibrium", dev <= 10 * 1e-10,
          "T %.6f .. %.6f K, equilibrium %.6f K (largest relative deviation %.2e)" %
          (float(T.min()), float(T.max()), t_eq, dev))
    forces = np.array([b["force"] for b in rep["reactions"]["boundaries"]])
    scale = rep["reactions"]["force_scale"]
    bound = spec["solver"]["tolerance"] * scale * rep["nodes"]
    net = float(np.linalg.norm(forces.sum(axis=0)))
    check("reactions balance", net <= bound,
          "net %.3g N of %.3g N at a corner (bound %.3g N)" % (net, scale, bound))
    check_fans(spec, X, x, cells, state)
    C.done()


if __name__ == "__main__":
    sys.exit(main())
