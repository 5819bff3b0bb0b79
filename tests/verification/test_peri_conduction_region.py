#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""test_peri_conduction_region.py: heat conduction on a peridynamic region and imported mesh
(docs/job-spec.md, "Temperature"; docs/thermal.md). The steady field is solved on gmsh's mesh
of the region (cells of about the lattice spacing; an imported mesh: its own cells split to
about the spacing), thermal edge conditions on the named segments, and interpolated to the
clipped lattice's nodes, which /fields/temperature holds.

References and checks (no radiation or source, conductance 0.2 W/(m K) x 1e-4 m):
  - annulus region (an outer and an inner arc, a = 0.1 m at Ti = 350 K, b = 0.5 m at
    To = 290 K): T(r) = Ti + (To - Ti) ln(r/a) / ln(b/a), the exact steady radial conduction.
    The nodal error over the lattice at spacings b/10, b/20, b/40, b/80: its rms has an observed
    order of at least 1.8 on every pair, and the largest error falls at each step, with an order
    of at least 1.5 fitted by least squares over b/20 to b/80, and is below 0.05 K of the 60 K
    range at b/80. The discretisation is second order (sub-triangles or bilinear cells and a
    polygon for the circles, both O(h^2), as test_thermal_annulus.py measures on the structured
    annulus: 1.93 and 1.98; lattice nodes between a chord and its arc take the nearest cell's
    clamped value, also O(h^2)), and the rms shows it (measured 1.93, 1.87, 1.99). But each
    spacing is a new gmsh mesh, not a refinement of the last, so the constant of the largest
    error, which sits at single nodes by the circles, moves from mesh to mesh: measured 0.304,
    0.137, 0.0355, 0.0135 K, pairwise orders 1.15, 1.95, 1.39 (1.19, 1.91, 1.64 on the meshes
    before gmsh's arcs got their segment counts set), fitted over the finer three 1.67; hence the
    fit over three meshes for the largest error and the pairwise bound on the rms;
  - a region square with 300 K on its left segment and 400 K on its right (top and bottom
    insulated): the exact field is linear in x, which linear sub-triangles hold exactly, so
    every node is within 1e-6 K of it (the Newton tolerance 1e-10 times the scale, far below;
    a wrong edge or a lost segment name is O(10) K), as the built-in rectangle is;
  - the same square imported as a gmsh mesh with physical groups left and right: the same
    linear field within 1e-6 K at every node;
  - a segment that is not a fixed temperature is insulated: swapping the conditions onto top
    and bottom gives the field linear in y."""
import json, math, os, shutil, subprocess, sys, tempfile
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, np, observed_order  # noqa: E402
from test_thermal_common import peri_solve  # noqa: E402

A, B, TI, TO = 0.1, 0.5, 350.0, 290.0
MAT = {"law": "bond_based", "young": 2e9, "density": 1200, "thickness": 1e-4,
       "conductivity": 0.2}


def cond(edges):
    return {"type": "conduction", "emissivity_front": 0.0, "emissivity_back": 0.0,
            "edges": [{"edge": e, "type": "temperature", "value": v} for e, v in edges]}


def peri(geometry, temperature):
    return {"model": "peridynamic", "geometry": geometry, "material": MAT,
            "temperature": temperature, "solver": {"end_time": 1e-7},
            "output": {"fields": ["temperature"], "frames": 1}}


def field(r):
    return r["T"][-1] if r["T"].ndim > 1 else r["T"]


def annulus(c, n):
    dx = B / n
    geo = {"shape": "region", "spacing": dx,
           "outline": [{"name": "outer", "type": "arc", "center": [0, 0], "to": [B, 0]}],
           "holes": [[{"name": "inner", "type": "arc", "center": [0, 0], "to": [A, 0]}]]}
    r = peri_solve(peri(geo, cond([("inner", TI), ("outer", TO)])), "annulus %d" % n)
    rr = np.hypot(r["X"][:, 0], r["X"][:, 1])
    exact = TI + (TO - TI) * np.log(rr / A) / np.log(B / A)
    e = np.abs(field(r) - exact)
    err, rms = e.max(), float(np.sqrt(np.mean(e * e)))
    th = r["report"]["thermal"]
    print("     annulus b/dx = %d: %d lattice nodes, %d grid cells, max error %.3e K, rms %.3e K"
          % (n, len(rr), th["cells"][0], err, rms))
    c.check(th["converged"], "annulus b/dx = %d: the thermal solve converged" % n)
    return err, rms


def squares(c, tmp):
    W, dx = 0.2, 0.01
    pts = [[0, 0], [W, 0], [W, W], [0, W]]
    names = ["bottom", "right", "top", "left"]
    geo = {"shape": "region", "spacing": dx,
           "outline": [{"name": names[k], "to": pts[(k + 1) % 4]} for k in range(4)]}
    rect = {"shape": "rectangle", "width": W, "height": W, "spacing": dx}
    for tag, g in (("region", geo), ("rectangle", rect)):
        r = peri_solve(peri(g, cond([("left", 300.0), ("right", 400.0)])), tag)
        X = r["X"]
        e = np.abs(field(r) - (300.0 + 100.0 * X[:, 0] / W)).max()
        c.check(e < 1e-6, "%s square, 300 K left, 400 K right: linear in x within 1e-6 K "
                "(largest difference %.2e K)" % (tag, e))
        print("     %s square: %d nodes, largest difference from the linear field %.2e K"
              % (tag, len(X), e))
    r = peri_solve(peri(geo, cond([("bottom", 300.0), ("top", 400.0)])), "region y")
    e = np.abs(field(r) - (300.0 + 100.0 * r["X"][:, 1] / W)).max()
    c.check(e < 1e-6, "region square, 300 K bottom, 400 K top: linear in y within 1e-6 K "
            "(largest difference %.2e K)" % e)
    geo_txt = ("Point(1) = {0, 0, 0, 0.04}; Point(2) = {%g, 0, 0, 0.04};\n"
               "Point(3) = {%g, %g, 0, 0.04}; Point(4) = {0, %g, 0, 0.04};\n"
               "Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};\n"
               "Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};\n"
               'Physical Curve("right") = {2}; Physical Curve("left") = {4};\n'
               'Physical Surface("plate") = {1};\n') % (W, W, W, W)
    open(os.path.join(tmp, "sq.geo"), "w").write(geo_txt)
    msh = os.path.join(tmp, "sq.msh")
    subprocess.run(["gmsh", "-2", "-format", "msh41", os.path.join(tmp, "sq.geo"), "-o", msh],
                   check=True, capture_output=True, timeout=120)
    r = peri_solve(peri({"shape": "mesh", "mesh": {"file": msh}, "spacing": dx},
                        cond([("left", 300.0), ("right", 400.0)])), "mesh")
    e = np.abs(field(r) - (300.0 + 100.0 * r["X"][:, 0] / W)).max()
    c.check(e < 1e-6, "mesh square, 300 K left, 400 K right: linear in x within 1e-6 K "
            "(largest difference %.2e K, %d grid cells)" % (e, r["report"]["thermal"]["cells"][0]))


def main():
    if shutil.which("gmsh") is None and os.environ.get("CI") != "true":
        print("gmsh is not installed (config/packages/test.txt)")
        sys.exit(77)
    c = Checks("test_peri_conduction_region")
    both = [annulus(c, n) for n in (10, 20, 40, 80)]
    errs = [m for m, _ in both]
    rmss = [q for _, q in both]
    p = [observed_order(errs[k], errs[k + 1]) for k in range(3)]
    print("     observed orders %s" % ", ".join("%.2f" % q for q in p))
    c.check(all(errs[k + 1] < errs[k] for k in range(3)),
            "annulus region: the largest error falls at every spacing")
    q = [observed_order(rmss[k], rmss[k + 1]) for k in range(3)]
    c.check(min(q) >= 1.8, "annulus region: rms error orders %s, at least 1.8"
            % ", ".join("%.2f" % x for x in q))
    fit = np.polyfit(np.log([1.0, 0.5, 0.25]), np.log(errs[1:]), 1)[0]  # h relative to b/20
    c.check(fit >= 1.5, "annulus region: largest error's order %.2f fitted over b/20, b/40, b/80, "
            "at least 1.5" % fit)
    c.check(errs[3] < 0.05, "annulus region: max error %.3e K at b/80 below 0.05 K" % errs[3])
    with tempfile.TemporaryDirectory() as tmp:
        squares(c, tmp)
    c.done()


if __name__ == "__main__":
    main()
