# SPDX-License-Identifier: MIT
"""test_peri_kalthoff.py: the Kalthoff-Winkler plate (config/examples/kalthoff_winkler.json), a
velocity on part of an edge.

A maraging-steel plate 200 x 100 mm with two edge notches 50 mm long, 50 mm apart, struck on the
left edge between the notches at 32 m/s (a velocity in x on left from y = 25 to 75 mm, three
spacings deep; y free), 1 mm spacing, 90 us. Kalthoff and Winkler's experiments show a crack
leaving each notch tip at about 70 degrees to the notch, away from the struck part (Kalthoff
2000, Int. J. Fract. 101; Silling 2003 reproduced it with peridynamics).

1. The run is stable: completed, every node's position finite, the energy balance of report.json
   within 1 % (the explicit integrator's own check; measured 0.15 %).
2. Only the struck part moves at first: at the first frame the held nodes' x velocity is 32 m/s
   and no node outside the band y in [25, 75] mm within 3 mm of the edge has it.
3. The two cracks mirror each other about the plate's mid-line (the problem is symmetric; the
   lattice and the struck band are too): the damaged node sets agree within one spacing.
4. The crack angle: a least-squares line through the notch tip and the nodes with damage > 0.35
   at 4 to 40 mm from the tip. The crack is a band about two spacings wide, so its line is known
   to within about 2 dx over the fitted length l; the angle is held to
   70 deg +- atan(2 dx / l) (about 5 degrees here) and must leave the tip away from the blow.
5. Each crack runs to the free edge it heads for (the docs say so): its damaged band holds
   nodes in every lattice row from the tip's on (a row may be skipped where the band steps
   sideways) and its last row lies within two rows of the edge (a crack that has cut through
   leaves the row at dx/2 from the edge damaged; two rows allow for the last bonds, which the
   free surface leaves fewer of). The path is printed: the angle of its first 8 mm (lattice
   rows, a line fitted to the rows' mean x) and the chord from the tip to where it meets the
   edge.
6. At the issue's 16.5 m/s (the edge velocity of the finite-element literature) the crack in this
   model starts at the same angle but stops after about 11 mm (docs/examples.md and
   docs/dev/kalthoff.md say why): the example config/examples/kalthoff_winkler_16.json as
   shipped (the same plate at 16.5 m/s, 0.5 mm spacing, 50 us: the crack has stopped by 44 us)
   is the same plate as kalthoff_winkler.json but for the velocity, the spacing and the times; a
   crack leaves each notch tip, and its angle over its fitted length l is 70 deg +- atan(2 dx / l),
   as in 4 (measured 68.5 deg over 9.1 mm, +- 6.3 deg; at 1 mm spacing the fit has 8 nodes over
   5.3 mm, 58.8 +- 20.6 deg, which resolves nothing, hence 0.5 mm).

tests/verification/kalthoff_study.py runs the variants of docs/dev/kalthoff.md with the
measures defined here (crack_length, crack_path).

Exit 0 pass, 1 fail, 77 skip."""
import json
import math
import os
import sys
import tempfile

try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    print("h5py/numpy not available: %s" % e)
    sys.exit(77)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from peri_common import check, fails, solve, solver_path  # noqa: E402

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLE = os.path.join(TOP, "config", "examples", "kalthoff_winkler.json")
EXAMPLE_16 = os.path.join(TOP, "config", "examples", "kalthoff_winkler_16.json")
EXPERIMENT_DEG = 70.0


def crack_angle(X, D, tip, sign, dx):
    """Angle (degrees from +x) of the crack from tip, y measured away from the struck band."""
    r = np.hypot(X[:, 0] - tip[0], X[:, 1] - tip[1])
    dy = sign * (X[:, 1] - tip[1])
    m = (D > 0.35) & (r > 4 * dx) & (r < 40 * dx) & (dy > -2 * dx) & (X[:, 0] > tip[0] - 2 * dx)
    if m.sum() < 5:
        return None, 0.0, m
    u, w = X[m, 0] - tip[0], dy[m]
    # the line through the tip x = k y (a crack steeper than 45 degrees): k by least squares
    k = np.sum(u * w) / np.sum(w * w)
    return math.degrees(math.atan2(1.0, k)), float(r[m].max() - r[m].min()), m


def crack_mask(X, D, tip, sign, dx, damage=0.35):
    """The crack band of the notch tip at `tip`: nodes with more than `damage` on the side away
    from the struck band (sign +1: the upper tip, y up; -1: the lower one) and right of the
    tip."""
    dy = sign * (X[:, 1] - tip[1])
    return (D > damage) & (dy > -2 * dx) & (X[:, 0] > tip[0] - 2 * dx)


def crack_length(X, D, tip, sign, dx, damage=0.35):
    """The distance from the tip to the farthest node of its crack band (0 without one)."""
    m = crack_mask(X, D, tip, sign, dx, damage)
    return float(np.hypot(X[m, 0] - tip[0], X[m, 1] - tip[1]).max()) if m.any() else 0.0


def crack_path(X, D, tip, sign, dx):
    """The crack band as a path: per lattice row beyond the tip, (distance from the tip's row,
    the band's mean x less the tip's x). Returns (rows as an N x 2 array, the angle in degrees
    of a line fitted to the rows of the first 8 mm, the chord's angle from the tip to the last
    row); angles None without enough rows."""
    m = crack_mask(X, D, tip, sign, dx)
    dy = sign * (X[:, 1] - tip[1])
    rows = np.unique(np.round(dy[m & (dy > 0)] / dx - 0.5)) if m.any() else []
    path = np.array([[(r + 0.5) * dx, X[m & (np.abs(dy - (r + 0.5) * dx) < 0.25 * dx), 0].mean()
                      - tip[0]] for r in rows]).reshape(-1, 2)
    first = path[path[:, 0] <= 0.008]
    if len(first) < 3:
        return path, None, None
    k = np.polyfit(first[:, 0], first[:, 1], 1)[0]
    return (path, math.degrees(math.atan2(1.0, k)),
            math.degrees(math.atan2(path[-1, 0], path[-1, 1])))


def reaches_edge(path, distance, dx):
    """Whether a crack path (crack_path's rows) runs unbroken from its tip to a free edge at
    `distance` from the tip's row: every lattice row holds damaged nodes (at most one row missing
    in a row, where the band steps sideways) and the last lies within two rows of the edge.
    Returns (it does, the last row's distance from the edge, the largest step between rows)."""
    dy = np.concatenate([[0.0], path[:, 0]])
    step = float(np.max(np.diff(dy))) if len(path) else distance
    gap = distance - (float(path[-1, 0]) if len(path) else 0.0)
    return gap < 2 * dx and step <= 2.5 * dx, gap, step


def check_edges(X, D, dx, H):
    """5: each crack's band runs unbroken from its tip to the free edge it heads for."""
    for name, tip, sign, edge in (("upper", (0.05, 0.075), 1, H),
                                  ("lower", (0.05, 0.025), -1, 0.0)):
        path, first, chord = crack_path(X, D, tip, sign, dx)
        ok, gap, step = reaches_edge(path, abs(edge - tip[1]), dx)
        check("%s crack runs to the free edge" % name, ok,
              "its band ends %.1f mm from the edge (< %.1f), its largest step between rows "
              "%.1f mm (<= %.1f); path: %s deg over its first 8 mm, chord %s deg to x = %.1f mm" %
              (1e3 * gap, 2e3 * dx, 1e3 * step, 2.5e3 * dx, "%.1f" % first if first else "-",
               "%.1f" % chord if chord else "-", 1e3 * (tip[0] + path[-1, 1]) if len(path) else 0))


def check_angles(label, X, D, dx):
    for name, tip, sign in (("upper", (0.05, 0.075), 1), ("lower", (0.05, 0.025), -1)):
        ang, length, m = crack_angle(X, D, tip, sign, dx)
        if ang is None:
            check("%s%s crack" % (label, name), False, "no crack from the notch tip")
            continue
        tol = math.degrees(math.atan(2 * dx / length))
        check("%s%s crack angle" % (label, name), abs(ang - EXPERIMENT_DEG) <= tol,
              "%.1f deg over %.1f mm (%d nodes); experiments %.0f +- %.1f deg" %
              (ang, 1e3 * length, int(m.sum()), EXPERIMENT_DEG, tol))


def check_16(spec):
    """The example kalthoff_winkler_16.json as shipped: the plate of `spec` at 16.5 m/s on a
    0.5 mm lattice; the crack's starting angle."""
    with open(EXAMPLE_16) as f:
        s = json.load(f)
    dx = s["geometry"]["spacing"]
    differ = [k for k in ("model", "material") if s[k] != spec[k]]
    if dict(s["geometry"], spacing=None) != dict(spec["geometry"], spacing=None):
        differ.append("geometry (other than its spacing)")
    if len(s["boundary"]) != 1 or dict(s["boundary"][0], value=None) != \
            dict(spec["boundary"][0], value=None):
        differ.append("boundary (other than its velocity)")
    v = s["boundary"][0]["value"]
    check("16.5 m/s: the example is kalthoff_winkler.json's plate struck at 16.5 m/s",
          not differ and v == [16.5, 0, 0], "velocity %s, spacing %g m; differs in: %s" %
          (v, dx, ", ".join(differ) or "nothing else"))
    with tempfile.TemporaryDirectory() as tmp:
        with solve(s, tmp, "slow").h5() as h5:
            X = h5["/mesh/reference"][...]
            D = h5["/fields/damage"][-1]
    check_angles("16.5 m/s: ", X, D, dx)
    print("     16.5 m/s: cracks %.1f and %.1f mm long at %.0f us (docs/examples.md: they stop)" %
          (1e3 * crack_length(X, D, (0.05, 0.075), 1, dx),
           1e3 * crack_length(X, D, (0.05, 0.025), -1, dx), 1e6 * s["solver"]["end_time"]))


def main():
    solver_path()  # skips when velum-solve is not built
    with open(EXAMPLE) as f:
        spec = json.load(f)
    dx = spec["geometry"]["spacing"]
    with tempfile.TemporaryDirectory() as tmp:
        r = solve(spec, tmp, "example")
        rep = r.report
        with r.h5() as h5:
            X = h5["/mesh/reference"][...]
            Y = h5["/fields/position"][...]
            V = h5["/fields/velocity"][...]
            D = h5["/fields/damage"][-1]
    bal = rep["energy"]["balance_error"]
    check("stable", rep["termination"]["reason"] == "completed" and np.all(np.isfinite(Y)) and
          abs(bal) < 0.01, "%s, energy balance error %.3g" % (rep["termination"]["reason"], bal))
    band = (X[:, 0] < 3 * dx) & (X[:, 1] >= 0.025) & (X[:, 1] <= 0.075)
    v0 = V[1][:, 0]
    check("only the band between the notches is struck",
          np.allclose(v0[band], 32.0, rtol=0, atol=1e-12) and
          not np.any(np.isclose(v0[~band], 32.0, rtol=0, atol=1e-9)),
          "%d nodes at 32 m/s, the band has %d" % (int(np.sum(np.isclose(v0, 32.0))),
                                                  int(band.sum())))
    H = spec["geometry"]["height"]
    upper = (D > 0.35) & (X[:, 1] > H / 2)
    lower = (D > 0.35) & (X[:, 1] < H / 2)
    mirror = np.column_stack([X[lower, 0], H - X[lower, 1]])
    gap = max(np.min(np.hypot(*(X[upper] - q).T)) for q in mirror) if lower.any() else 1.0
    check("the cracks mirror each other", upper.sum() == lower.sum() and gap < dx,
          "%d and %d damaged nodes, farthest mirror image %.3g m" %
          (upper.sum(), lower.sum(), gap))
    check_angles("", X, D, dx)
    check_edges(X, D, dx, H)
    check_16(spec)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
