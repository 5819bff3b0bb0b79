#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""test_mesh_ranges.py: `from`/`to` on an imported mesh's physical groups (docs/job-spec.md,
"Boundary"): the arc length along the group from its start, the node where the boundary, run
with the sheet on its left (counter-clockwise around the outline), enters the group.

1. Peridynamic: a gmsh mesh of the 20 x 10 mm rectangle (groups bottom, right, top, left, made
   here by the real gmsh) gives the built-in rectangle's lattice and node sets bitwise
   (test_peri_mesh_import.py), so parts of its groups must give the built-in edges' parts:
   bottom runs from (0, 0) in +x and right from (0.02, 0) in +y, so their arc lengths are the
   built-in edges' coordinates x and y; top runs from (0.02, 0.01) in -x, so its part 0.004 to
   0.008 is the built-in top's x from 0.012 to 0.016. Each part's ends lie a quarter spacing
   from every node, so the rounding of the chain's sums (1e-18 m) decides nothing: any
   difference in the displacements at all is a fault, and so is a run whose held nodes do not
   move as their conditions say (checked on the built-in run).
2. Membrane: the unit square of tests/specs/valid/mesh_membrane_range_parts.json (four
   triangles, splits 2: boundary nodes every 1/8 m) pulled taut in x, with z held at 0 on the
   bottom's part 0 to 0.4 m, at 2 mm on its part 0.5 to 0.875 m and on the top's part 0.125 to
   0.3 m (x from 0.7 to 0.875: top runs from (1, 1) in -x). The held nodes' z is the prescribed
   value exactly (z starts at 0: no rounding); the other nodes of those groups are free, and
   the pressure lifts each by more than 1 mm from 2 mm (the top's nodes at x = 0.125 .. 0.625
   would be held if the arc length ran in +x)."""
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np
from peri_common import check, fails, solve  # noqa: E402

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RECT_GEO = """
Point(1) = {0, 0, 0, 0.002}; Point(2) = {0.02, 0, 0, 0.002};
Point(3) = {0.02, 0.01, 0, 0.002}; Point(4) = {0, 0.01, 0, 0.002};
Line(1) = {1, 2}; Line(2) = {2, 3}; Line(3) = {3, 4}; Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4}; Plane Surface(1) = {1};
Physical Curve("bottom") = {1}; Physical Curve("right") = {2};
Physical Curve("top") = {3}; Physical Curve("left") = {4};
Physical Surface("plate") = {1};
"""


def peri(tmp):
    geo = os.path.join(tmp, "plate.geo")
    open(geo, "w").write(RECT_GEO)
    subprocess.run(["gmsh", "-2", "-format", "msh41", geo, "-o", os.path.join(tmp, "plate.msh")],
                   check=True, capture_output=True, timeout=300)
    dx = 0.0005  # nodes at (i + 1/2) dx: every part's end below is dx / 4 from a node
    base = {"name": "parts", "model": "peridynamic",
            "geometry": {"shape": "rectangle", "width": 0.02, "height": 0.01, "spacing": dx},
            "material": {"law": "bond_based", "young": 2.0e9, "density": 1200,
                         "thickness": 1.0e-4},
            "boundary": [{"edge": "left", "type": "fixed"},
                         {"edge": "bottom", "type": "fixed", "components": ["y", "z"],
                          "from": 0.005125, "to": 0.014875},
                         {"edge": "right", "type": "velocity", "value": [5, 0, 0],
                          "components": ["x"], "from": 0.002125, "to": 0.007875},
                         {"edge": "top", "type": "velocity", "value": [0, 0, 1],
                          "components": ["z"], "from": 0.012125, "to": 0.015875}],
            "solver": {"end_time": 2e-5},
            "output": {"fields": ["displacement"], "frames": 2}}
    ref = solve(base, tmp, "parts_rect")
    spec = json.loads(json.dumps(base))
    spec["geometry"] = {"shape": "mesh", "mesh": {"file": "plate.msh"}, "spacing": dx}
    spec["boundary"][3]["from"], spec["boundary"][3]["to"] = 0.02 - 0.015875, 0.02 - 0.012125
    got = solve(spec, tmp, "parts_mesh")
    with ref.h5() as a, got.h5() as b:
        X = a["mesh/reference"][()]
        ua, ub = a["fields/displacement"][-1], b["fields/displacement"][-1]
        t = float(a["time"][-1])
        same = np.array_equal(X, b["mesh/reference"][()]) and np.array_equal(ua, ub)
    check("parts of the mesh's groups hold what parts of the built-in edges hold", same,
          "max |u_mesh - u_rect| = %.3g m over %d nodes" % (np.abs(ua - ub).max(), len(X)))
    top = np.abs(X[:, 1] - (0.01 - dx / 2)) < 1e-12
    held = top & (X[:, 0] > 0.012125) & (X[:, 0] < 0.015875)
    check("the top's part moves up at its velocity, the rest of the top does not",
          held.sum() == 8 and np.allclose(ua[held, 2], 1.0 * t, rtol=1e-12, atol=0)
          and np.abs(ua[top & ~held & (X[:, 0] < 0.01), 2]).max() < 0.5 * t,
          "%d held top nodes, u_z %.6g m (v t = %.6g m)" % (held.sum(), ua[held, 2].mean(), t))


def membrane(tmp):
    spec = json.load(open(os.path.join(TOP, "tests", "specs", "valid",
                                       "mesh_membrane_range_parts.json")))
    r = solve(spec, tmp, "mem_parts")
    with r.h5() as h:
        X = h["mesh/reference"][()]
        u = h["fields/displacement"][-1]
    eighth = np.round(X[:, 0] * 8) / 8
    bottom = (np.abs(X[:, 1]) < 1e-12) & (X[:, 0] > 0) & (X[:, 0] < 1)
    top = (np.abs(X[:, 1] - 1) < 1e-12) & (X[:, 0] > 0) & (X[:, 0] < 1)
    on_grid = np.array_equal(eighth[bottom | top], X[bottom | top, 0])
    zero = bottom & (X[:, 0] <= 0.4)
    lifted = (bottom & (X[:, 0] >= 0.5) & (X[:, 0] <= 0.875)) | \
        (top & (X[:, 0] >= 0.7) & (X[:, 0] <= 0.875))
    free = top & ~lifted
    check("the membrane mesh's boundary nodes lie every 1/8 m", on_grid and bottom.sum() == 7,
          "%d bottom and %d top nodes inside the edges" % (bottom.sum(), top.sum()))
    check("the parts' nodes hold their z exactly",
          np.all(u[zero, 2] == 0.0) and np.all(u[lifted, 2] == 0.002) and zero.sum() == 3
          and lifted.sum() == 6, "%d at 0, %d at 2 mm" % (zero.sum(), lifted.sum()))
    check("the top's other nodes are free (the arc length runs in -x along top)",
          free.sum() == 5 and np.all(np.abs(u[free, 2] - 0.002) > 1e-3),
          "u_z of the free top nodes: %s m" % np.array2string(u[free, 2], precision=4))


def main():
    if shutil.which("gmsh") is None:
        print("gmsh is not installed (config/packages/test.txt)")
        return 77
    with tempfile.TemporaryDirectory() as tmp:
        peri(tmp)
        membrane(tmp)
    print("all checks passed" if not fails else "%d check(s) failed" % len(fails))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
