# SPDX-License-Identifier: MIT
"""test_mem_thermal.py: thermal slackening of a Mylar/aluminium SVK laminate held at an
equibiaxial prestretch (physics.md B9 and 1.3d, notes/membrane-anchors.md 2.7).

Scene (specs/mem_thermal_laminate.json): a 1 x 1 m square, 4 x 4 cells, laminate of 2.5 um Mylar
(E 4.8 GPa, nu 0.38, alpha 1.7e-5 /K) and 0.1 um Al (E 70 GPa, nu 0.33, alpha 2.3e-5 /K), both
layers with theta0 = 293 K; every edge at stretch [lp, lp], lp = 1 + 1e-3; uniform temperature
theta, swept over 293..343 K (below onset) and 345.0..373 K (around and above it).

Reference (computed here, test_mem_common.py): all layers share F = lp I, so each SVK layer has
Green strain E_k = (lp^2 - lt_k^2)/2 I, lt_k = 1 + alpha_k (theta - theta0), and the laminate
tension (Cauchy, per current length; equal to S for an equibiaxial state) is
    t(theta) = sum_k Q_k (lp^2 - lt_k^2)/2,   Q_k = E_k h_k/(1 - nu_k),
which is zero at the onset theta_c: sum_k Q_k (1 + alpha_k d)^2 = lp^2 sum_k Q_k, d = theta_c -
theta0 (quadratic; d = 52.346 K). physics.md B9's linearised form d = (lp - 1)/alpha*, alpha* =
sum Q_k alpha_k / sum Q_k = 1.91e-5 /K, agrees to 1e-3 and is printed too. Above theta_c the film
is slack: zero tension, state 2 everywhere.

Checks and tolerances:
  - tension at each theta below onset vs t(theta): the state is homogeneous and exact in the
    discrete equations, so only the DR residual (1e-10) x condition (~1e2 on 4 x 4) remains;
    asserted 1e-6 of t(theta0) (absolute, since t -> 0 at onset).
  - the onset from the zero crossing of a least-squares line through the computed (theta, t) below
    onset: within 1 % of d (issue 2). The exact t is quadratic in theta with curvature
    sum Q alpha^2 / 2, so a line fitted over 293..343 K misplaces the crossing by ~1e-4 of d; that
    is the only error expected, well inside 1 %.
  - the state map: all taut at every theta below theta_c (including 345.0 K, 0.35 K below it), all
    slack with zero tension at every theta above (345.7 K and up), so the map brackets the onset
    to 0.7 K (1.3 % of d; the 1 % is carried by the fitted crossing).
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import (Checks, MYLAR_AL, failed, laminate_equibiaxial_tension,  # noqa: E402
                             laminate_onset, load_spec, svk_Q, variant, solve_many, np)

BELOW = (293.0, 303.0, 313.0, 323.0, 333.0, 338.0, 343.0)
NEAR = (345.0, 345.7)
ABOVE = (350.0, 373.0)
TOL_T = 1e-6
TOL_ONSET = 0.01


def main():
    c = Checks("test_mem_thermal")
    base = load_spec("mem_thermal_laminate.json")
    layers = base["material"]["layers"]
    # the spec's laminate is physics.md's Mylar/Al (test_mem_common.MYLAR_AL, self-checked there)
    c.check(layers == MYLAR_AL, "spec layers differ from physics.md 1.3d's Mylar/Al laminate")
    lp = base["boundary"][0]["value"][0]
    th0 = layers[0]["reference_temperature"]
    th_c = laminate_onset(layers, lp)
    Q = [svk_Q(L) for L in layers]
    astar = sum(q * L["expansion"] for q, L in zip(Q, layers)) / sum(Q)
    d_lin = (lp - 1) / astar
    d_c = th_c - th0
    print("onset: theta_c = %.6f K (d = %.6f K, exact quadratic); B9 linear (lp-1)/alpha* = %.6f K "
          "(alpha* = %.5e)" % (th_c, d_c, d_lin, astar))
    c.check(abs(d_lin / d_c - 1) < 2e-3, "linear and quadratic onsets disagree: %.6f vs %.6f" % (d_lin, d_c))
    temps = BELOW + NEAR + ABOVE
    results = solve_many([variant(base, **{"temperature.value": T}) for T in temps],
                         ["laminate theta=%g" % T for T in temps])
    t0 = laminate_equibiaxial_tension(layers, lp, th0)
    print("%8s %6s %16s %16s %11s %s" % ("theta K", "steps", "tension N/m", "reference", "err/t0", "states t/w/s"))
    fit_T, fit_t = [], []
    for T, r in zip(temps, results):
        if failed(c, r):
            continue
        ref = max(0.0, laminate_equibiaxial_tension(layers, lp, T))
        counts = [int(np.sum(r.state == k)) for k in (0, 1, 2)]
        tm = r.tension.mean()
        err = np.max(np.abs(r.tension - ref)) / t0
        print("%8.2f %6d %16.10g %16.10g %11.3e %s" % (T, r.steps, tm, ref, err, "/".join(map(str, counts))))
        c.check(np.allclose(r.fields["temperature"], T, rtol=0, atol=1e-9), "theta=%g: temperature field off" % T)
        c.check(err <= TOL_T, "theta=%g: tension off the laminate formula by %.3e of t0 (tol %.0e)" % (T, err, TOL_T))
        if T < th_c:
            c.check(counts[0] == len(r.state), "theta=%g < onset %.3f: %d cells not taut" % (T, th_c, len(r.state) - counts[0]))
            if T in BELOW:
                fit_T.append(T)
                fit_t.append(tm)
        else:
            c.check(counts[2] == len(r.state), "theta=%g > onset %.3f: %d cells not slack" % (T, th_c, len(r.state) - counts[2]))
            c.check(np.all(r.tension == 0), "theta=%g > onset: nonzero tension in a slack film" % T)
    if len(fit_T) >= 3:
        slope, icpt = np.polyfit(fit_T, fit_t, 1)
        th_fit = -icpt / slope
        dslope = -sum(q * L["expansion"] for q, L in zip(Q, layers))  # d t / d theta at theta0 (lp ~ 1)
        print("fitted line: slope %.6g N/(m K) (sum Q alpha = %.6g at theta0), zero at %.6f K" % (slope, dslope, th_fit))
        c.close(th_fit - th0, d_c, TOL_ONSET, "onset temperature rise (fitted tension line = 0)")
        c.close(th_fit - th0, d_lin, TOL_ONSET, "onset vs B9's linear (lp - 1)/alpha*")
    c.done()


if __name__ == "__main__":
    main()
