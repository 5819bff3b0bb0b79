# SPDX-License-Identifier: MIT
"""test_frames_steps.py: output.frames against the number of steps the run takes.

Peridynamic (explicit dynamics, dt auto): a 100 x 100 plate pulled at its top edge at 1 m/s.
When output.frames exceeds the states the run has (steps + 1, the initial one included), the
solver writes one frame per step: steps + 1 frames, frame k at step k, report.json's `frames`
says requested/written with a note and log.txt says so. Before, frames past the steps were left
NaN with /time 0. Checked for 80 frames over the issue's case (dt auto, ~78 steps), for exactly
steps + 1 frames (no note) and for fewer frames than steps (spacing unchanged).
The frame-by-step check uses the velocity edge: its nodes move with y = X + v t exactly, so the
top edge's displacement in frame k must be v t_k (to rounding: the positions are sums of dt v,
relative 1e-12), which a repeated, shifted or zero-filled frame fails.

Membrane (dynamic relaxation over load points): frames are placed at load factors j/(F-1) and
every one is added to the load schedule, so F frames over 2 load steps are F converged states
whose /time is j/(F-1) exactly; the inner edge's rotation in frame j must be angle * j/(F-1)
(the rotate condition is imposed exactly, to rounding of cos/sin: 1e-12 rad).

In every case: /time strictly increasing and every float dataset of result.h5 finite."""
import json, math, os, subprocess, sys, tempfile
import h5py, numpy as np

BUILD = os.environ.get("VELUM_BUILD", "build")
SOLVE = os.path.join(BUILD, "bin", "velum-solve")
FAILS = []


def check(desc, cond):
    print(("ok   " if cond else "FAIL ") + desc)
    if not cond:
        FAILS.append(desc)


def run(spec, tmp, tag):
    path = os.path.join(tmp, tag + ".json")
    json.dump(spec, open(path, "w"))
    out = os.path.join(tmp, tag)
    p = subprocess.run([SOLVE, path, "--out", out, "--quiet"], capture_output=True, text=True,
                       timeout=300)
    if p.returncode != 0:
        print(p.stdout, p.stderr)
        check("%s: velum-solve exits 0" % tag, False)
        return None, None, None
    rep = json.load(open(os.path.join(out, "report.json")))
    log = open(os.path.join(out, "log.txt")).read()
    return out, rep, log


def finite_and_increasing(tag, out, frames):
    bad = []
    with h5py.File(os.path.join(out, "result.h5"), "r") as f:
        t = f["time"][:]
        check("%s: /time has %d entries (%d)" % (tag, frames, len(t)), len(t) == frames)
        check("%s: /time strictly increasing" % tag, len(t) < 2 or bool(np.all(np.diff(t) > 0)))
        n = [0]

        def visit(path, obj):
            if not isinstance(obj, h5py.Dataset):
                return
            a = obj[()]
            cols = [a[c] for c in a.dtype.names] if a.dtype.names else [a]
            for c in cols:
                if np.asarray(c).dtype.kind == "f":
                    n[0] += 1
                    if not np.all(np.isfinite(c)):
                        bad.append(path)
            if path.startswith("fields/") and obj.ndim >= 2 and obj.shape[0] != frames \
                    and path != "fields/temperature":
                bad.append("%s has %d frames" % (path, obj.shape[0]))
        f.visititems(visit)
    check("%s: every float dataset finite, every frame dataset %d frames (%d checked)%s"
          % (tag, frames, n[0], ": " + ", ".join(bad) if bad else ""), not bad and n[0] >= 4)


def peri(tmp):
    V = 1.0
    base = {"model": "peridynamic",
            "geometry": {"shape": "rectangle", "width": 0.1, "height": 0.1, "spacing": 0.001},
            "material": {"law": "bond_based", "young": 2e9, "density": 1200, "thickness": 1e-4},
            "boundary": [{"edge": "bottom", "type": "fixed", "depth": 0.0015},
                         {"edge": "top", "type": "velocity", "value": [0, V, 0], "depth": 0.0015}],
            "solver": {"end_time": 5.4e-5},
            "output": {"fields": ["position", "displacement", "velocity"], "frames": 80}}
    out, rep, log = run(base, tmp, "peri80")
    if out is None:
        return
    steps = rep["steps"]
    print("peridynamic: dt auto %.6g s, %d steps, 80 frames requested" % (rep["stability"]["dt"], steps))
    check("peri80: the case has more frames than states (80 > %d + 1)" % steps, 80 > steps + 1)
    fr = rep.get("frames", {})
    check("peri80: report.frames = requested 80, written %d, with a note (%s)" % (steps + 1, fr),
          fr.get("requested") == 80 and fr.get("written") == steps + 1 and "note" in fr)
    check("peri80: log.txt says one frame per step",
          ("output.frames 80 exceeds the %d steps: writing one frame per step" % steps) in log)
    finite_and_increasing("peri80", out, steps + 1)
    with h5py.File(os.path.join(out, "result.h5"), "r") as f:
        t = f["time"][:]
        X = f["mesh/reference"][:]
        u = f["fields/displacement"][:]
    dt = base["solver"]["end_time"] / steps
    if len(t) != steps + 1:
        return  # failed above: the frame-by-step checks need one frame per step
    check("peri80: frame k at t = k dt (max |t_k - k dt| = %.2e s)"
          % np.max(np.abs(t - dt * np.arange(steps + 1))),
          np.allclose(t, dt * np.arange(steps + 1), rtol=0, atol=1e-12 * base["solver"]["end_time"]))
    top = X[:, 1] > 0.1 - 0.0015
    uy = u[:, top, 1].mean(axis=1)
    err = np.max(np.abs(uy - V * t)) / (V * t[-1])
    check("peri80: top edge displacement = v t_k in every frame (relative %.1e <= 1e-12)" % err,
          err <= 1e-12)

    exact = dict(base, output=dict(base["output"], frames=steps + 1))
    out, rep, _ = run(exact, tmp, "peri_exact")
    if out is not None:
        fr = rep.get("frames", {})
        check("peri_exact: steps + 1 = %d frames requested, all written, no note (%s)" % (steps + 1, fr),
              fr.get("requested") == steps + 1 and fr.get("written") == steps + 1 and "note" not in fr)
        finite_and_increasing("peri_exact", out, steps + 1)

    few = dict(base, output=dict(base["output"], frames=11))
    out, rep, _ = run(few, tmp, "peri11")
    if out is not None:
        fr = rep.get("frames", {})
        check("peri11: 11 frames over %d steps written as asked (%s)" % (steps, fr),
              fr.get("requested") == 11 and fr.get("written") == 11 and "note" not in fr)
        finite_and_increasing("peri11", out, 11)
        with h5py.File(os.path.join(out, "result.h5"), "r") as f:
            t = f["time"][:]
        kk = np.rint(np.arange(11) * steps / 10.0)
        check("peri11: frames at steps round(k steps / 10)",
              np.allclose(t, kk * dt, rtol=0, atol=1e-12 * base["solver"]["end_time"]))


def membrane(tmp):
    F, ANGLE = 9, 0.05
    spec = {"model": "membrane",
            "geometry": {"shape": "annulus", "inner_radius": 0.1, "outer_radius": 0.5, "cells": [8, 32]},
            "material": {"law": "neo_hookean", "shear_modulus": 4.0e5, "thickness": 1.0e-4, "density": 950},
            "boundary": [{"edge": "outer", "type": "fixed"},
                         {"edge": "inner", "type": "rotate", "angle": ANGLE}],
            "solver": {"tolerance": 1e-8, "load_steps": 2},
            "output": {"fields": ["position", "displacement", "state", "tension", "stretch"], "frames": F}}
    out, rep, _ = run(spec, tmp, "mem9")
    if out is None:
        return
    check("mem9: converged (%s)" % rep["termination"]["reason"], rep["termination"]["reason"] == "converged")
    finite_and_increasing("mem9", out, F)
    with h5py.File(os.path.join(out, "result.h5"), "r") as f:
        t = f["time"][:]
        X = f["mesh/reference"][:]
        x = f["fields/position"][:]
    check("mem9: /time = j/(F-1), 9 frames over 2 load steps",
          np.allclose(t, np.arange(F) / (F - 1), rtol=0, atol=1e-15))
    r = np.hypot(X[:, 0], X[:, 1])
    inner = np.abs(r - 0.1) < 1e-9
    a0 = np.arctan2(X[inner, 1], X[inner, 0])
    worst = 0.0
    for j in range(F):
        a = np.arctan2(x[j][inner, 1], x[j][inner, 0])
        d = np.angle(np.exp(1j * (a - a0)))
        worst = max(worst, float(np.max(np.abs(d - ANGLE * t[j]))))
    check("mem9: inner edge turned by angle * t_j in every frame (max %.1e rad <= 1e-12)" % worst,
          inner.sum() > 0 and worst <= 1e-12)


with tempfile.TemporaryDirectory() as tmp:
    peri(tmp)
    membrane(tmp)
if FAILS:
    print("%d check(s) failed" % len(FAILS))
    sys.exit(1)
print("all checks passed")
