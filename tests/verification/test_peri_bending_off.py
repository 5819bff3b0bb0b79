# SPDX-License-Identifier: MIT
"""test_peri_bending_off.py: without bending the peridynamic membrane is what it was.

The same drum (a clamped disk under a ramped pressure, with damping) and a notched sheet torn
apart (fracture) run three ways: the material without the key, with "bending": false, and
(the drum only) with "bending": true. Checks:
  * without the key and with false the displacement fields are equal bit for bit (the same code
    path: no pairs, no loop; round-off cannot differ), and so are energies and steps;
  * neither plan lists a bending term or array, and their bytes are equal;
  * with bending the plan gains exactly the term "bending" and the arrays bending_partner and
    bending_far (4 bytes per directed bond each) and bending_window (each thread's force window:
    6 doubles for each bond of the 2 R + 1 nodes around a node, at most, R the largest index
    distance of a bond; recomputed here from the lattice), and the drum deflects less (it is
    stiffer);
    the one other array that changes is external_force_and_step, by 3 doubles a node: without
    bending the bond kernel makes the drum's pressure force, with it the pressure has its own
    pass, which keeps the nodes' pressure forces (3 doubles each) apart from the bonds'."""
import copy, os, sys, tempfile
import numpy as np
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bending_common import run
from peri_common import check, fails  # noqa: E402


DRUM = {"model": "peridynamic",
        "geometry": {"shape": "disk", "radius": 0.02, "spacing": 1e-3},
        "material": {"law": "bond_based", "young": 1e9, "density": 1000.0, "thickness": 1e-3},
        "loads": [{"type": "pressure", "value": 2e4, "ramp": 2e-4}],
        "boundary": [{"edge": "outer", "type": "fixed", "depth": 4e-3}],
        "solver": {"end_time": 5e-4, "damping": 2e3},
        "output": {"fields": ["displacement"], "frames": 3}}
TEAR = {"model": "peridynamic",
        "geometry": {"shape": "rectangle", "width": 0.03, "height": 0.03, "spacing": 1e-3,
                     "notches": [{"from": [0.0, 0.015], "to": [0.01, 0.015]}]},
        "material": {"law": "bond_based", "young": 1e9, "density": 1000.0, "thickness": 1e-3,
                     "critical_stretch": 0.01},
        "boundary": [{"edge": "bottom", "type": "velocity", "value": [0, -2, 0]},
                     {"edge": "top", "type": "velocity", "value": [0, 2, 0]}],
        "solver": {"end_time": 1e-4},
        "output": {"fields": ["displacement"], "frames": 3}}


def window_bytes(X, spacing, horizon_factor, threads):
    """Bytes of the bending force windows (solver/peri/bending.c make_window) of a square lattice
    with nodes X in plan order and no notches: bonds join nodes closer than m + 1/2 spacings (a
    partial-area factor above 0); R = the largest |j - i| of a bond, window = the most bonds of
    the nodes i - R .. i + R. Also returns the number of directed bonds."""
    g = np.rint((X - X.min(axis=0)) / spacing).astype(np.int64)
    cell = {(int(a), int(b)): i for i, (a, b) in enumerate(g)}
    r = int(np.ceil(horizon_factor + 0.5))
    offs = [(di, dj) for dj in range(-r, r + 1) for di in range(-r, r + 1)
            if (di or dj) and np.hypot(di, dj) < horizon_factor + 0.5]
    count = np.zeros(len(X), dtype=np.int64)
    R = 0
    for i, (a, b) in enumerate(g):
        for di, dj in offs:
            j = cell.get((int(a) + di, int(b) + dj))
            if j is not None:
                count[i] += 1
                R = max(R, abs(j - i))
    off = np.concatenate(([0], np.cumsum(count)))
    n = len(X)
    lo = np.maximum(np.arange(n) - R, 0)
    hi = np.minimum(np.arange(n) + R + 1, n)
    return threads * 48 * int((off[hi] - off[lo]).max()), int(off[-1])


def variant(spec, bending):
    s = copy.deepcopy(spec)
    if bending is not None:
        s["material"]["bending"] = bending
    return s


with tempfile.TemporaryDirectory() as tmp:
    for name, spec in (("drum", DRUM), ("tear", TEAR)):
        r0, X0, u0 = run(variant(spec, None), tmp, name + "_absent")
        r1, X1, u1 = run(variant(spec, False), tmp, name + "_false")
        check(name + ": displacement bitwise equal", np.array_equal(u0, u1),
              "max |du| = %.3g m" % np.abs(u0 - u1).max())
        check(name + ": energies and steps equal",
              r0["energy"] == r1["energy"] and r0["steps"] == r1["steps"],
              "strain %.9g / %.9g J" % (r0["energy"]["strain"], r1["energy"]["strain"]))
        p0, p1 = r0["plan"], r1["plan"]
        nob = all("bending" not in t for t in p0["terms"] + p1["terms"]) and \
            not any(k.startswith("bending") for k in list(p0["arrays"]) + list(p1["arrays"]))
        check(name + ": no bending term or array", nob and p0["bytes"] == p1["bytes"],
              "plan bytes %d / %d" % (p0["bytes"], p1["bytes"]))
        if name == "drum":
            r2, X2, u2 = run(variant(spec, True), tmp, name + "_true")
            p2 = r2["plan"]
            extra = sorted(set(p2["arrays"]) - set(p0["arrays"]))
            nb = r2["bonds"]["directed"]
            changed = sorted(k for k in p0["arrays"] if p2["arrays"][k] != p0["arrays"][k])
            ext = "external_force_and_step"
            grown = p2["arrays"][ext] - p0["arrays"][ext]
            win, nb_lattice = window_bytes(X2, spec["geometry"]["spacing"], 3.015, r2["threads"])
            check("drum with bending: its term and arrays only",
                  sorted(set(p2["terms"]) - set(p0["terms"])) == ["bending"] and
                  extra == ["bending_far", "bending_partner", "bending_window"] and
                  p2["arrays"]["bending_far"] + p2["arrays"]["bending_partner"] == 8 * nb and
                  nb_lattice == nb and p2["arrays"]["bending_window"] == win and
                  changed in ([], [ext]) and grown in (0, 24 * r2["nodes"]) and
                  p2["bytes"] - p0["bytes"] == 8 * nb + win + grown,
                  "extra %s, +%d bytes for %d bonds (%d in the lattice), window %d bytes "
                  "(expected %d), %s +%d bytes for %d nodes"
                  % (extra, p2["bytes"] - p0["bytes"], nb, nb_lattice,
                     p2["arrays"].get("bending_window", -1), win, ext, grown, r2["nodes"]))
            c = np.argmin(np.hypot(X0[:, 0], X0[:, 1]))
            check("drum with bending is stiffer", 0 < u2[c, 2] < u0[c, 2],
                  "centre w %.4g m -> %.4g m" % (u0[c, 2], u2[c, 2]))
if fails:
    print("failed:", ", ".join(fails))
    sys.exit(1)
print("all bending-off checks passed")
