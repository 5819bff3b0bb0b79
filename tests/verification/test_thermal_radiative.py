#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""test_thermal_radiative.py: a sheet in sunlight with no conduction path reaches radiative
equilibrium (issue 10; docs/thermal.md).

Every node then balances absorbed sunlight against emission from both faces,
a S = sigma (eps_f + eps_b) (T^4 - Ta^4), so T = (a S / ((eps_f + eps_b) sigma) + Ta^4)^(1/4);
the issue's form without the 3 K sink, T = (a S / ((eps_f + eps_b) sigma))^(1/4), differs from it
by (Ta / T)^4 / 4 = 4.5e-9 (checked). Sunlight at 1 AU, S = 1361 W/m^2; aluminised front a = 0.12,
eps_f = 0.04; Mylar back eps_b = 0.6 (typical values, docs/thermal.md).

Cases (each asserted against the closed form at 0.1 %, the issue's tolerance, and against the
exact balance with the sink at 1e-9 relative, the Newton tolerance 1e-12 times the problem's
scale):
  1. k = 0 (no conductivity) on a rectangle whose edges are held at 400 K: the edge nodes stay
     at 400 K, every interior node must sit at the equilibrium (Newton starts at 400 K, so it
     has to travel ~50 K).
  2. k = 200 W/(m K) (conducting) on an insulated disk: uniform, so conduction carries nothing.
  3. a laminate of two layers with conductivities (the sum k_i h_i is reported as the
     conductance) on an insulated annulus.
  4. the peridynamic lattice of an insulated rectangle;
  5. oblique sunlight (`sun_angle` 60 and 90 degrees) on the conducting disk: a S cos(theta).
The solver starts Newton at the uniform equilibrium of the absorbed power, so cases 2-4 check
the discrete balance (lumped nodal areas, both faces, the sink, the conductance sum) and case 1
also the iteration (asserted at least 3 Newton steps; measured 6).
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, np, run_or_fail, solve  # noqa: E402
from test_thermal_common import SIGMA, peri_solve  # noqa: E402

S, ABS, EF, EB, TA = 1361.0, 0.12, 0.04, 0.6, 3.0
T_ISSUE = (ABS * S / ((EF + EB) * SIGMA)) ** 0.25
T_EXACT = (ABS * S / ((EF + EB) * SIGMA) + TA**4) ** 0.25
SUN = {"type": "conduction", "solar_flux": S, "absorptivity": ABS, "emissivity_front": EF,
       "emissivity_back": EB, "ambient": TA, "tolerance": 1e-12}


def membrane(geometry, material, edges=()):
    t = dict(SUN)
    t["edges"] = list(edges)
    return {"model": "membrane", "geometry": geometry, "material": material, "temperature": t}


def main():
    c = Checks("test_thermal_radiative")
    print("equilibrium: %.6f K (issue's form, no sink), %.6f K (with the 3 K sink)" % (T_ISSUE, T_EXACT))
    nh = {"law": "neo_hookean", "shear_modulus": 1e6, "thickness": 1e-5}
    cases = [
        ("k = 0, edges at 400 K",
         membrane({"shape": "rectangle", "width": 1.0, "height": 0.5, "cells": [10, 6]}, dict(nh),
                  [{"edge": "all", "type": "temperature", "value": 400.0}])),
        ("k = 200, insulated disk",
         membrane({"shape": "disk", "radius": 0.3, "cells": [4, 16]}, dict(nh, conductivity=200.0))),
        ("laminate, insulated annulus",
         membrane({"shape": "annulus", "inner_radius": 0.1, "outer_radius": 0.3, "cells": [4, 16]},
                  {"law": "laminate", "layers": [
                      {"law": "saint_venant_kirchhoff", "young": 4.8e9, "poisson": 0.38,
                       "thickness": 2.5e-6, "conductivity": 0.15},
                      {"law": "saint_venant_kirchhoff", "young": 7e10, "poisson": 0.33,
                       "thickness": 1e-7, "conductivity": 237.0}]})),
    ]
    for label, spec in cases:
        r = run_or_fail(c, solve, spec, label)
        T = r.fields["temperature"]
        th = r.report["thermal"]
        inner = np.ones(len(T), bool)
        if "edges" in spec["temperature"] and spec["temperature"]["edges"]:
            inner = np.abs(T - 400.0) > 1e-9
            c.check(inner.sum() == 9 * 5, "%s: %d interior nodes off 400 K (expected 45)" % (label, inner.sum()))
        dev_issue = np.abs(T[inner] / T_ISSUE - 1).max()
        dev_exact = np.abs(T[inner] / T_EXACT - 1).max()
        print("%s: T %.6f .. %.6f K, relative to the issue's form %.2e, to the exact balance %.2e; "
              "Newton %d, conductance %.4g W/K" % (label, T[inner].min(), T[inner].max(), dev_issue,
                                                  dev_exact, th["iterations"], th["conductance"]))
        c.check(dev_issue < 1e-3, "%s: %.2e off the issue's equilibrium" % (label, dev_issue))
        c.check(dev_exact < 1e-9, "%s: %.2e off the exact equilibrium" % (label, dev_exact))
        if label.startswith("laminate"):
            c.close(th["conductance"], 0.15 * 2.5e-6 + 237.0 * 1e-7, 1e-12, "laminate conductance sum k_i h_i")
        if label.startswith("k = 0"):
            c.check(th["iterations"] >= 3, "k = 0: Newton took %d iterations from 400 K" % th["iterations"])
    spec = {"model": "peridynamic",
            "geometry": {"shape": "rectangle", "width": 0.02, "height": 0.01, "spacing": 0.001},
            "material": {"law": "bond_based", "young": 3e9, "density": 1200, "thickness": 1e-4,
                         "expansion": 1e-5},
            "temperature": dict(SUN, edges=[]), "solver": {"end_time": 1e-6}}
    r = run_or_fail(c, peri_solve, spec, "peridynamic")
    dev = np.abs(r["T"] / T_EXACT - 1).max()
    print("peridynamic lattice: %d nodes, relative to the exact balance %.2e" % (len(r["T"]), dev))
    c.check(dev < 1e-9, "peridynamic: %.2e off the exact equilibrium" % dev)
    # oblique sunlight: the absorbed flux is a S cos(theta) (Lambert's cosine law on the flat
    # sheet), so at 60 degrees the sheet balances half the power and at 90 degrees (grazing) none,
    # settling at the sink temperature
    for ang in (60.0, 90.0):
        t = dict(SUN, sun_angle=ang)
        t["edges"] = []
        spec = {"model": "membrane", "geometry": {"shape": "disk", "radius": 0.3, "cells": [4, 16]},
                "material": dict(nh, conductivity=200.0), "temperature": t}
        r = run_or_fail(c, solve, spec, "sun at %g degrees" % ang)
        T = r.fields["temperature"]
        cosang = 0.5 if ang == 60.0 else 0.0
        want = (ABS * S * cosang / ((EF + EB) * SIGMA) + TA**4) ** 0.25
        dev = np.abs(T / want - 1).max()
        print("sun at %g degrees: T %.6f K, closed form %.6f K, relative %.2e" % (ang, T.max(), want, dev))
        c.check(dev < 1e-9, "sun at %g degrees: %.2e off a S cos(theta) = sigma eps (T^4 - Ta^4)" % (ang, dev))
    c.check(math.isclose(T_EXACT / T_ISSUE - 1, (TA / T_ISSUE)**4 / 4, rel_tol=1e-3),
            "the sink changes T by %.3e, not (Ta/T)^4/4" % (T_EXACT / T_ISSUE - 1))
    c.done()


if __name__ == "__main__":
    main()
