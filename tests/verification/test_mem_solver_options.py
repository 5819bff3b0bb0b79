# SPDX-License-Identifier: MIT
"""test_mem_solver_options.py: the dynamic-relaxation options must not change the answer, only
the cost. Kinetic (Barnes) and viscous (Underwood) damping, grid sequencing on and off, and one
or two threads all converge to the same discrete equilibrium of the Hencky disk (B6: the
displacement) and the Lame annulus (B7: the tension field, its unique quantity); the viscous run
agrees with the independent Hencky reference as well as the default does.

Tolerance: two runs that both stopped at a relative residual below tol differ by at most
about tol x (condition of the discrete problem) in displacement; 1e-6 relative to the largest
displacement is a safe bound for tol = 1e-9 on these small grids (the discretisation error is
~1e-3, three orders larger). Thread counts must give bitwise identical results: the force
evaluation gathers each node's sum in a fixed order (docs/membrane.md)."""
import sys

import numpy as np

from test_mem_common import Checks, hencky_shoot, load_spec, solve_many, failed, variant

c = Checks("test_mem_solver_options")
hencky = variant(load_spec("mem_hencky.json"), **{"solver.tolerance": 1e-9})
lame = variant(load_spec("mem_lame.json"), **{"geometry.cells": [8, 32], "solver.tolerance": 1e-9})

cases = []
for name, spec in (("hencky", hencky), ("lame", lame)):
    cases.append((name, "kinetic", spec))
    cases.append((name, "viscous", variant(spec, **{"solver.damping": "viscous"})))
    cases.append((name, "no-sequencing", variant(spec, **{"solver.sequencing": False})))
    cases.append((name, "2 threads", variant(spec, **{"solver.threads": 2})))
runs = solve_many([s for _, _, s in cases], ["%s %s" % (a, b) for a, b, _ in cases])

base = {}
for (name, option, _), r in zip(cases, runs):
    if failed(c, r):
        continue
    # Hencky's clamped disk has a unique displacement; the free-floating Lame annulus has rigid
    # modes and an indeterminate mean surface in its wrinkled zone (tension-field theory), so
    # there the unique quantity, the tension field, is compared
    if name == "hencky":
        u = r.x - np.column_stack([r.X, np.zeros(len(r.X))])
    else:
        u = r.tension
    if option == "kinetic":
        base[name] = (u, r)
        continue
    u0, r0 = base[name]
    scale = np.abs(u0).max()
    diff = np.abs(u - u0).max() / scale
    print("%-7s %-14s steps %6d (kinetic %6d)  max |q - q_kinetic| / max|q| = %.2e"
          % (name, option, r.steps, r0.steps, diff))
    if option == "2 threads":
        c.check(diff == 0.0, "%s: 2 threads differ from 1 thread by %.3e (must be bitwise equal)" % (name, diff))
    else:
        c.check(diff < 1e-6, "%s %s: displacement differs from kinetic damping by %.3e" % (name, option, diff))

# the viscous Hencky run against the independent shooting reference (1% on [8,32], as the default)
for (name, option, spec), r in zip(cases, runs):
    if name == "hencky" and option == "viscous" and not isinstance(r, Exception):
        m = spec["material"]
        a, E, h, nu = spec["geometry"]["radius"], m["young"], m["thickness"], m["poisson"]
        p = m["density"] * h * abs(spec["loads"][0]["value"][2])
        shot = hencky_shoot(nu)
        cw = shot[0] if isinstance(shot, tuple) else shot
        w_ref = cw * a * (p * a / (E * h)) ** (1.0 / 3.0)
        X = r.X
        centre = int(np.argmin(np.hypot(X[:, 0], X[:, 1])))
        w = -r.x[centre, 2]
        c.close(w, w_ref, 0.01, "viscous-damping Hencky centre deflection")
c.done()
