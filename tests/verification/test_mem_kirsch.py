# SPDX-License-Identifier: MIT
"""test_mem_kirsch.py: Kirsch's plate with a hole (issue 19, Verification) on a membrane region.

A square SVK sheet of side 80 a (a = 1 cm) with a central circular hole of radius a, as a
`region` (four lines, one full-circle arc `hole`), cells of 4 a far away and `refine` near the
hole; E h = 1000 N/m, nu 0.3, tractions by `normal` on the named sides (dead loads per reference
length). The loads are self-equilibrated, so the sheet is free to translate and to turn; its
irregular cells excite the turn, which dead loads resist only softly (a restoring moment
2 A sigma h per radian), and dynamic relaxation then stalls near a residual of 1e-7 for about
6,000 steps at every hole size until that slow rotation's kinetic-energy peak. On the
equibiaxial runs four rollers hold only what the symmetric exact solution holds anyway: y at
the midpoints of the left and right sides, x at those of the bottom and top (the uniaxial run
stays free: its steps are the wrinkled zones', 3,570 free and 7,710 with the rollers). The cells are not symmetric, so the rollers carry
a little (measured 2e-9 to 1e-7 N, the four together, against 0.08 N on a side). Checked on every run: a point force
F on a straight edge spreads as Flamant's radial stress 2 F / (pi r h), so the four rollers
change the tension at the hole, L - a away (L the half side), by at most
3 x 2 sum|F| / (pi (L - a)) (3: the hole's concentration), which must stay below a tenth of
the finest thing each run is compared on: 1e-5 sigma h on the equibiaxial study (its finest
ring-mean error is 1.4e-4), 7e-5 on the half side 20 a run (the finite-size shift's
allowance, half of 1.47e-3). Strains stay below 3e-4, so SVK is
linear elasticity to that relative size and the Cauchy tension (per deformed length) is the
linear one to the same.

1. Equibiaxial traction sigma h on all four sides. Kirsch: sigma_r = sigma (1 - a^2/r^2),
   sigma_theta = sigma (1 + a^2/r^2), so 2 sigma at the hole. The solver's tension is constant
   over a cell, so no maximum is compared: at every cell with an edge on the hole, the larger
   principal tension (the hoop one there) is compared with sigma h (1 + a^2/r_c^2) at the cell's
   centroid r_c. Finite size: the Kirsch field leaves a residual traction sigma a^2/r^2 (cos 2th,
   sin 2th) on the square's sides; by the mean-stress theorem it raises the mean stress of the
   sheet by pi a^2 / (4 L^2) sigma (L the half side; for a circular boundary of radius b the
   same argument gives Lame's exact b^2/(b^2 - a^2)), 4.9e-4 here; the reference is multiplied by
   (1 + pi a^2/(4 L^2)), and the uncertainty of that estimate (the centre of a square is not its
   mean) is of its own size, 5e-4, far below the 1% asked. The estimate is checked: the same
   hole mesh (a/32) on a square of half side 20 a must shift the ring-mean error by
   (pi/4) a^2 (1/(20 a)^2 - 1/(40 a)^2) = 1.47e-3 to within half of that (measured 1.59e-3,
   a coefficient of 0.85 for pi/4 = 0.785).
   Meshes: cells of a/8, a/16, a/32 within 16 cells of the hole (each size a gmsh mesh of its
   own, so the study's meshes are not nested in one another; each run's levels are).
   A cell-constant tension (the cell's mean F) on an irregular mesh samples the gradient to
   first order at a point (the centroid's second order needs a regular mesh), so the per-cell
   error is first order with scatter from the cells' shapes. Asserted: the largest relative
   error over the hole's cells within 1% (issue 19) at the finest mesh, the rms error falling at
   every refinement and the largest over the study (a/8 -> a/32), and the rms's observed order
   over the study at least 0.5 (half the first order the sampling gives). The meshes are
   independent gmsh meshes, so one halving's order is noisy and only the whole study's is
   asserted; the largest error is the worst-shaped cell's (at a/32 two cells of angles 60/120
   degrees, 1.6e-3 and 1.2e-3 on bilinear cells, the other 222 below 5.1e-4), so it need not fall
   at every halving (a/16 -> a/32: 1.24e-3 -> 1.59e-3 on bilinear cells, with the rms 3.5e-4 ->
   2.1e-4). The mean error over the ring (the scatter averages out) must be below the finest
   rms.
2. Uniaxial: sigma h on left and right and 0.1 sigma h on top and bottom (a pure uniaxial sheet is
   at the taut/wrinkled border everywhere, its lateral tension exactly zero, and does not settle
   to a state; a tenth keeps the far field taut). Kirsch for (sx, sy) at r = a: hoop
   3 sx - sy = 2.9 sigma at the equator (90 deg), 3 sy - sx = -0.7 sigma at the poles (0, 180
   deg), where also sigma_r < 0 for r < 1.22 a: both compressive, so tension-field theory has
   no stress there. Asserted on the cells with an edge on the hole: those within 20 deg of the
   equator are taut with hoop tension within 5% of Kirsch at their centroid ("about 3 sigma":
   Kirsch is the linear solution, the relaxed zones at the poles change the field a little;
   measured 2.2% at a/8); those within 15 deg of a pole are not taut (wrinkled or slack), and
   wrinkled cells exist next to them; every non-taut cell of the sheet lies within 4 a of the
   hole and within 60 deg of the load axis.
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, failed, observed_order, solve_many, np  # noqa: E402

A = 0.01
HALF = 40 * A
SIGMA = 100.0    # Pa
H = 1.0e-3       # m
FAR = 4 * A
HOLE_SIZES = (A / 8, A / 16, A / 32)
FINITE = math.pi * A * A / (4 * HALF * HALF)
BAR = 0.01       # issue 19: within 1% at the finest mesh
RMS_ORDER = 0.5


def spec(h, tx, ty, half=HALF, rollers=True):
    sides = (("left", tx), ("right", tx), ("bottom", ty), ("top", ty))
    s = {"name": "kirsch plate, hole cells %g" % h, "model": "membrane",
            "geometry": {"shape": "region", "size": FAR,
                         "outline": [{"name": "bottom", "to": [half, -half]},
                                     {"name": "right", "to": [half, half]},
                                     {"name": "top", "to": [-half, half]},
                                     {"name": "left", "to": [-half, -half]}],
                         "holes": [[{"name": "hole", "type": "arc", "center": [0, 0], "to": [A, 0]}]],
                         "refine": [{"segment": "hole", "size": h, "distance": 16 * h}]},
            "material": {"law": "saint_venant_kirchhoff", "young": 1.0e6, "poisson": 0.3,
                         "thickness": H},
            "boundary": [{"point": [half, 0], "type": "fixed", "components": ["y"]},
                         {"point": [-half, 0], "type": "fixed", "components": ["y"]},
                         {"point": [0, -half], "type": "fixed", "components": ["x"]},
                         {"point": [0, half], "type": "fixed", "components": ["x"]}],
            "loads": [{"type": "traction", "edge": e, "normal": t * H} for e, t in sides if t > 0],
            "solver": {"tolerance": 1e-9, "max_steps": 200000},
            "output": {"fields": ["position", "tension", "state"], "frames": 1}}
    if not rollers:
        del s["boundary"]
    return s


def hole_cells(r):
    """Indices of the cells with an edge on the hole, and their area centroids (reference)."""
    on = np.abs(np.hypot(r.X[:, 0], r.X[:, 1]) - A) < 1e-9 * A
    idx = np.where(on[r.cells].sum(axis=1) >= 2)[0]
    return idx, centroids(r)[idx]


def centroids(r):
    P = r.X[r.cells]
    x, y = P[:, :, 0], P[:, :, 1]
    x1, y1 = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    cr = x * y1 - x1 * y
    area = cr.sum(axis=1) / 2
    return np.stack([((x + x1) * cr).sum(axis=1), ((y + y1) * cr).sum(axis=1)], axis=1) / (6 * area[:, None])


def ring_mean_error(r):
    """Mean over the hole's cells of the relative error against infinite-plate Kirsch."""
    idx, cen = hole_cells(r)
    rc = np.hypot(cen[:, 0], cen[:, 1])
    return float(np.mean(r.tension[idx, 0] / (SIGMA * H * (1 + A * A / rc ** 2)) - 1))


def check_finite_size(c, near, far):
    if failed(c, near) or failed(c, far):
        return
    shift = ring_mean_error(near) - ring_mean_error(far)
    est = math.pi / 4 * A * A * (1 / (HALF / 2) ** 2 - 1 / HALF ** 2)
    print("finite size: ring-mean error shift from half side 40 a to 20 a %.4e, estimate %.4e"
          " (coefficient %.3f, pi/4 %.3f)" % (shift, est, shift / est * math.pi / 4, math.pi / 4))
    c.check(abs(shift / est - 1) < 0.5, "finite-size shift %.3e within half of the estimate %.3e" % (shift, est))


def check_rollers(c, r, name, half, limit):
    """The four symmetry rollers' largest effect on the tension at the hole (Flamant's point
    force on an edge, times the hole's concentration 3) within limit x sigma h."""
    if failed(c, r):
        return
    F = sum(math.hypot(*b["force"][:2]) for b in r.report["reactions"]["boundaries"])
    effect = 3 * 2 * F / (math.pi * (half - A)) / (SIGMA * H)
    print("%s: %d fine steps (+%.1f coarse work); rollers' reactions %.2e N in all, their "
          "effect at the hole %.2e sigma h" % (name, r.steps, r.report["sequencing"].get(
              "coarse_work_fine_steps", 0.0), F, effect))
    c.check(effect < limit, "%s: the rollers' effect at the hole %.2e sigma h below %g"
            % (name, effect, limit))


def check_equibiaxial(c, runs):
    rows = []
    print("%-6s %6s %6s %6s %10s %10s %10s %10s" % ("hole", "cells", "at", "steps", "r_c/a", "max err", "rms err", "mean err"))
    for h, r in zip(HOLE_SIZES, runs):
        if failed(c, r):
            return
        idx, cen = hole_cells(r)
        rc = np.hypot(cen[:, 0], cen[:, 1])
        ref = SIGMA * H * (1 + A * A / rc ** 2) * (1 + FINITE)
        err = r.tension[idx, 0] / ref - 1
        c.check(bool(np.all(r.state[idx] == 0)), "equibiaxial a/%g: the hole's cells are taut" % (A / h))
        rows.append((float(np.max(np.abs(err))), float(np.sqrt(np.mean(err ** 2))), float(np.mean(err))))
        print("a/%-4g %6d %6d %6d %10.4f %10.3e %10.3e %10.3e" % (A / h, r.report["cells"], len(idx), r.steps,
                                                              rc.mean() / A, *rows[-1]))
    for k in range(len(rows) - 1):
        print("a/%g -> a/%g: order max %.2f, rms %.2f" % (A / HOLE_SIZES[k], A / HOLE_SIZES[k + 1],
              observed_order(rows[k][0], rows[k + 1][0]), observed_order(rows[k][1], rows[k + 1][1])))
        c.check(rows[k + 1][1] < rows[k][1],
                "equibiaxial: rms error falls from a/%g to a/%g" % (A / HOLE_SIZES[k], A / HOLE_SIZES[k + 1]))
    c.check(rows[-1][0] < rows[0][0], "equibiaxial: max error falls from a/%g to a/%g"
            % (A / HOLE_SIZES[0], A / HOLE_SIZES[-1]))
    p = observed_order(rows[0][1], rows[-1][1], ratio=HOLE_SIZES[0] / HOLE_SIZES[-1])
    print("study a/8 -> a/32: rms order %.2f (finite-size factor 1 + %.2e applied)" % (p, FINITE))
    c.check(p >= RMS_ORDER, "equibiaxial: rms order over the study %.2f >= %g" % (p, RMS_ORDER))
    c.check(rows[-1][0] <= BAR, "equibiaxial: finest max error %.3e within %g (issue 19)" % (rows[-1][0], BAR))
    c.check(abs(rows[-1][2]) < rows[-1][1], "equibiaxial: finest mean error %.2e below its rms %.2e"
            % (rows[-1][2], rows[-1][1]))


def check_uniaxial(c, r, sx, sy):
    if failed(c, r):
        return
    idx, cen = hole_cells(r)
    rho = A * A / np.sum(cen ** 2, axis=1)
    th = np.arctan2(cen[:, 1], cen[:, 0])
    hoop = 0.5 * (sx + sy) * (1 + rho) - 0.5 * (sx - sy) * (1 + 3 * rho * rho) * np.cos(2 * th)
    eq = np.abs(np.cos(th)) < math.sin(math.radians(20))
    pole = np.abs(np.cos(th)) > math.cos(math.radians(15))
    T1, st = r.tension[idx, 0], r.state[idx]
    dev = np.abs(T1[eq] / (hoop[eq] * H) - 1)
    print("uniaxial: %d hole cells, equator %d: T1/(sigma h) %.4f .. %.4f, Kirsch %.4f .. %.4f, max deviation %.3e"
          % (len(idx), eq.sum(), T1[eq].min() / (sx * H), T1[eq].max() / (sx * H), hoop[eq].min() / sx,
             hoop[eq].max() / sx, dev.max()))
    print("uniaxial: pole cells' states %s; sheet states (taut, wrinkled, slack) %s"
          % (np.bincount(st[pole], minlength=3).tolist(), np.bincount(r.state, minlength=3).tolist()))
    c.check(eq.sum() >= 4 and bool(np.all(st[eq] == 0)), "uniaxial: the equator's hole cells are taut")
    c.check(float(dev.max()) <= 0.05, "uniaxial: equator hoop tension within 5%% of Kirsch (%.3e)" % dev.max())
    c.check(pole.sum() >= 4 and bool(np.all(st[pole] != 0)), "uniaxial: the poles' hole cells are not taut")
    cc = centroids(r)
    loose = r.state != 0
    rr, ang = np.hypot(cc[:, 0], cc[:, 1]), np.abs(np.cos(np.arctan2(cc[:, 1], cc[:, 0])))
    c.check(bool(np.any((r.state == 1) & (rr < 2 * A) & (ang > math.cos(math.radians(45))))),
            "uniaxial: wrinkled cells beside the poles")
    c.check(bool(np.all(rr[loose] < 4 * A)) and bool(np.all(ang[loose] > math.cos(math.radians(60)))),
            "uniaxial: every non-taut cell within 4 a of the hole and 60 deg of the load axis (max r %.2f a)"
            % (rr[loose].max() / A))


def main():
    c = Checks("test_mem_kirsch")
    specs = [spec(h, SIGMA, SIGMA) for h in HOLE_SIZES]
    specs += [spec(A / 8, SIGMA, 0.1 * SIGMA, rollers=False)]
    specs += [spec(HOLE_SIZES[-1], SIGMA, SIGMA, half=HALF / 2)]
    res = solve_many(specs[::-1])[::-1]
    names = ["equibiaxial a/8", "equibiaxial a/16", "equibiaxial a/32",
             "equibiaxial a/32, half side 20 a"]
    for r, name, half, limit in zip(res[:3] + res[4:], names, [HALF] * 3 + [HALF / 2],
                                    [1e-5] * 3 + [7e-5]):
        check_rollers(c, r, name, half, limit)
    check_equibiaxial(c, res[:3])
    check_finite_size(c, res[4], res[2])
    check_uniaxial(c, res[3], SIGMA, 0.1 * SIGMA)
    c.done()


if __name__ == "__main__":
    main()
