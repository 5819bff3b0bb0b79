# SPDX-License-Identifier: MIT
"""test_peri_pressure_held_work.py: the external work of a follower pressure on a plate with held
edges, summed by the drift's lanes (the bond kernel makes the pressure force, the held nodes'
share is added apart, solver/peri/dynamics.c), against an independent sum of the same work.

The plate (40 x 40 nodes, undamped, one node mass) carries a ramped pressure of 1 kPa, its left
edge fixed and its right edge moved at a harmonic velocity, so that the grips put in work of the
order of the pressure's (checked: the moving grip's work, the trapezoid of R . v over the history
samples, is at least a tenth of the total). Run B is the same scene with a second pressure of 0 Pa:
that load adds nothing to any force, but with two loads the solver takes its general path, which
keeps the external force and the step's displacement per node and sums F_ext . dy over every node
in its own pass (the independent sum). Checks:

0. the paths: B keeps the external force and displacement per node (6 n doubles more in the
   plan's ledger than A, which uses the kernel's pressure force array);
1. the same motion: position and velocity of every frame bitwise equal, and the edges' reactions
   (their forces, per frame) bitwise equal;
2. every history row's external work equal within the rounding of two orders of one sum: a row's
   work adds N = 2 x 3 n x steps terms, and two orders of a sum of N terms differ by at most
   2 N u sum |term| (u = 2^-53); the terms here are of one sign within a step on most nodes, so
   sum |term| is bounded by 10 max |W| (the grip's work alternates in sign with the harmonic
   edge: the factor 10 allows the grips' terms to cancel nine tenths of the sum), giving
   |W_A - W_B| <= 20 N u max |W|. A held node's share left out or counted twice would be an
   error of the grips' work, more than a tenth of W: far outside this bound.

Exit 0 pass, 1 fail, 77 skip."""
import json
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    print("h5py/numpy not available: %s" % e)
    sys.exit(77)

from peri_common import check, fails, solve  # noqa: E402

N_SIDE, DX, DT, STEPS = 40, 5e-4, 1e-7, 300
V_EDGE, PERIOD = 0.05, 1e-5


def scene(extra_load):
    loads = [{"type": "pressure", "value": 1e3, "ramp": 1e-5}]
    if extra_load:
        loads.append({"type": "pressure", "value": 0.0})
    return {"model": "peridynamic",
            "geometry": {"shape": "rectangle", "width": N_SIDE * DX, "height": N_SIDE * DX,
                         "spacing": DX},
            "material": {"law": "bond_based", "young": 1e10, "density": 2200,
                         "thickness": 5e-4},
            "initial": {"perturbation": 1e-6},
            "loads": loads,
            "boundary": [{"edge": "left", "type": "fixed"},
                         {"edge": "right", "type": "velocity", "value": [V_EDGE, 0, 0.2 * V_EDGE],
                          "period": PERIOD}],
            "solver": {"end_time": STEPS * DT, "dt": DT},
            "output": {"frames": 7, "fields": ["position", "velocity"]}}


def read(run):
    with run.h5() as f:
        return {"position": f["/fields/position"][...], "velocity": f["/fields/velocity"][...],
                "r0": f["/reactions/0/force"][...], "r1": f["/reactions/1/force"][...],
                "hist": f["/history"][...]}


def grip_work(hist):
    """The moving grip's work: the trapezoid of R . v over the history samples (v the edge's
    velocity, R boundary 1's force columns of /history, docs/results.md)."""
    t = hist["time"]
    w = 2.0 * np.pi / PERIOD
    vel = np.outer(np.cos(w * t), [V_EDGE, 0.0, 0.2 * V_EDGE])
    r = np.stack([hist["boundary_1_force_" + c] for c in "xyz"], axis=1)
    p = np.sum(r * vel, axis=1)
    return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))


def main():
    with tempfile.TemporaryDirectory() as tmp:
        ra = solve(scene(False), tmp, "kernel_path")
        rb = solve(scene(True), tmp, "general_path")
        a, b = read(ra), read(rb)
        n = ra.report["nodes"]
        # which path each run took: the plan's ledger of the per-node external force arrays
        la = ra.report["plan"]["arrays"]["external_force_and_step"]
        lb = rb.report["plan"]["arrays"]["external_force_and_step"]
    check("run B keeps the per-node external force and step (6 n doubles) that A does not",
          lb - la == 6 * n * 8, "%d and %d bytes, %d nodes" % (la, lb, n))
    for k in ("position", "velocity", "r0", "r1"):
        check("%s bitwise the general path's" % k,
              a[k].tobytes() == b[k].tobytes(), "%s of shape %s" % (k, a[k].shape))
    wa, wb = a["hist"]["external_work"], b["hist"]["external_work"]
    steps = a["hist"]["step"]
    wmax = float(np.max(np.abs(wb)))
    u = 2.0 ** -53
    worst = 0.0
    ok = len(wa) == len(wb) and wmax > 0.0
    for k in range(len(wa)):
        bound = 20.0 * (2 * 3 * n * max(steps[k], 1)) * u * wmax
        worst = max(worst, abs(wa[k] - wb[k]) / bound)
        ok = ok and abs(wa[k] - wb[k]) <= bound
    check("external work of every row within 20 N u max|W| of the independent sum", ok,
          "largest |dW| / bound %.3g, max |W| %.6g J, %d rows" % (worst, wmax, len(wa)))
    grip = grip_work(a["hist"])
    check("the grips' work is at least a tenth of the total (the held share matters)",
          abs(grip) >= 0.1 * abs(float(wa[-1])), "grip %.6g J, total %.6g J" % (grip, wa[-1]))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
