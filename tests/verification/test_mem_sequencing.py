# SPDX-License-Identifier: MIT
"""test_mem_sequencing.py: grid sequencing through every load point changes the cost, never the
answer. The inflation of a clamped neo-Hookean disk (p a/(mu h) = 1.5, [16,64], frames at
p = 0.5, 1.0, 1.5; the path has no limit point) relaxed in three load steps with sequencing on
(every load point starts from its previous state plus the prolonged coarse increment), off, and
on with two threads, and in one load step from the flat sheet.

- Every frame of the sequenced run equals the unsequenced one: two runs that both stopped at a
  relative residual below tol differ by about tol x (condition of the discrete problem) in
  displacement; 1e-6 of the largest displacement is a safe bound for tol = 1e-9 on this grid
  (as in test_mem_solver_options.py; the discretisation error is ~2e-3, three orders larger).
- One load step reaches the same final state (the equilibrium is unique below the limit point).
- Two threads give the same bits in every frame (the gather runs in a fixed order).
- The coarse levels relaxed at every load point: the three-step run spent more coarse steps than
  the one-step run (steps are deterministic), and its fine grid needed fewer steps than without
  sequencing. The sequenced runs applied multigrid (FAS) coarse-grid corrections
  (report.sequencing.corrections > 0), so the comparisons above cover them too.
- The final centre height is within the grid's discretisation error of the exact axisymmetric
  (shooting) value 0.7190609 (bench/membrane_vs_fenics.py: 2.34e-3 at [16,64], second order;
  bound 3e-3)."""
import numpy as np

from test_mem_common import Checks, failed, solve_many

H_EXACT = 0.7190609  # bench/anchors/fenics/ref_values.json, B_p1.5
c = Checks("test_mem_sequencing")
base = {"model": "membrane", "geometry": {"shape": "disk", "radius": 1.0, "cells": [16, 64]},
        "material": {"law": "neo_hookean", "shear_modulus": 1.0, "thickness": 1.0, "density": 1.0},
        "loads": [{"type": "pressure", "value": 1.5}], "boundary": [{"edge": "outer", "type": "fixed"}],
        "solver": {"tolerance": 1e-9, "max_steps": 400000, "load_steps": 3},
        "output": {"fields": ["position"], "frames": 4}}


def variant(frames=4, **solver):
    import copy
    s = copy.deepcopy(base)
    s["solver"].update(solver)
    s["output"]["frames"] = frames
    return s


names = ["sequenced", "unsequenced", "2 threads", "one load step"]
# (the frames are load points too: the one-step run keeps only the first and the last)
specs = [variant(), variant(sequencing=False), variant(threads=2), variant(frames=2, load_steps=1)]
runs = solve_many(specs, names)
if not any(failed(c, r) for r in runs):
    seq, plain, two, one = runs
    X = np.column_stack([seq.X, np.zeros(len(seq.X))])
    P = seq.fields["position"]
    scale = np.abs(P[-1] - X).max()
    for f in range(1, P.shape[0]):
        d = np.abs(P[f] - plain.fields["position"][f]).max() / scale
        print("frame %d (p = %.2f): max |x_seq - x_plain| / max|u| = %.2e" % (f, 1.5 * f / 3, d))
        c.check(d < 1e-6, "frame %d: sequenced and unsequenced runs differ by %.3e" % (f, d))
    d1 = np.abs(one.x - seq.x).max() / scale
    print("one load step against three: %.2e" % d1)
    c.check(d1 < 1e-6, "one load step ends %.3e away from three" % d1)
    c.check(np.array_equal(two.fields["position"], P), "2 threads differ from 1 thread (must be bitwise equal)")
    cs3 = seq.report["sequencing"]["coarse_steps"]
    cs1 = one.report["sequencing"]["coarse_steps"]
    print("fine steps: sequenced %d, unsequenced %d, one load step %d; coarse steps %d (one load step %d)"
          % (seq.steps, plain.steps, one.steps, cs3, cs1))
    c.check(cs3 > cs1, "coarse steps with three load points (%d) not above one (%d): sequencing ran "
            "only at the first" % (cs3, cs1))
    c.check(seq.steps < plain.steps, "sequencing took %d fine steps, not fewer than %d without"
            % (seq.steps, plain.steps))
    # the answers above were compared with multigrid corrections in the sequenced runs
    ncor = seq.report["sequencing"]["corrections"]
    print("multigrid corrections on the fine grid: %d (unsequenced %d)" % (ncor, plain.report["sequencing"]["corrections"]))
    c.check(ncor > 0, "no multigrid correction in the sequenced run: the comparison did not cover them")
    c.check(plain.report["sequencing"]["corrections"] == 0, "corrections without a coarse level")
    centre = int(np.argmin(np.hypot(seq.X[:, 0], seq.X[:, 1])))
    err = abs(seq.x[centre, 2] - H_EXACT) / H_EXACT
    print("centre height %.7f, relative error %.2e against the shooting reference" % (seq.x[centre, 2], err))
    c.check(err < 3e-3, "centre height error %.3e above the grid's discretisation error" % err)
c.done()
