#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""checkpoint_cost.py: what checkpoints cost (docs/results.md, "Checkpoints"), on the peridynamic
bench plate (bench/peri_plate_spec.py, N x N nodes, STEPS steps), on a membrane run (a disk
under pressure in load steps, MEM_CELLS cells) and on a membrane run of one load step of about a
minute (a disk under pressure, LONG_CELLS cells; every checkpoint inside its relaxation). Each
scene runs with checkpoints off (checkpoint_interval 0), at the default interval (120 s) and
often: the plate at every chance (1e-6 s: every history sample), a membrane every EVERY_MEM
seconds (inside a relaxation every chance would be every step), alternated (off, default, every;
off, default, every; ...) ROUNDS times (the minute run LONG_ROUNDS times) so that all three see
the same state of a shared machine. Prints per run the solve
run time (report.json wall_seconds), the checkpoints written and the wall time spent writing them
(report.json checkpoint.seconds: the frame journal's fsync, the state's copy, the atomic write);
per mode the median; the cost of one checkpoint (seconds / written of the "every" runs, and the
run-time difference every - off per checkpoint, which the machine's noise blurs); and the cost at
the default interval, one checkpoint per 120 s of run, that one checkpoint's time / 120 s (the
default-interval runs, shorter than 120 s, write none: their difference to "off" is noise). Reports, never
fails. Environment: VELUM_BUILD (build), N (400), STEPS (1000), THREADS (1), MEM_CELLS (64),
MEM_STEPS (8), ROUNDS (3), EVERY_MEM (0.5), LONG_CELLS (96; 0 leaves the minute run out),
LONG_ROUNDS (1)."""
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
BUILD = os.environ.get("VELUM_BUILD", "build")
SOLVE = os.path.join(BUILD, "bin", "velum-solve")
N = int(os.environ.get("N", "400"))
STEPS = int(os.environ.get("STEPS", "1000"))
THREADS = int(os.environ.get("THREADS", "1"))
MEM_CELLS = int(os.environ.get("MEM_CELLS", "64"))
MEM_STEPS = int(os.environ.get("MEM_STEPS", "8"))
ROUNDS = int(os.environ.get("ROUNDS", "3"))
EVERY_MEM = float(os.environ.get("EVERY_MEM", "0.5"))
LONG_CELLS = int(os.environ.get("LONG_CELLS", "96"))
LONG_ROUNDS = int(os.environ.get("LONG_ROUNDS", "1"))
DEFAULT = 120.0
MODES = (("off", 0.0), ("default", DEFAULT), ("every", 1e-6))
MEM_MODES = (("off", 0.0), ("default", DEFAULT), ("every", EVERY_MEM))


def peri_spec():
    out = subprocess.run([sys.executable, os.path.join(HERE, "peri_plate_spec.py"), str(N),
                          str(STEPS), "pmb"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def mem_spec(cells=None, load_steps=None):
    """The disk; with load_steps 1 also one frame at the end, so that the run has one load
    point (frames add load points of their own)."""
    cells = cells or MEM_CELLS
    load_steps = load_steps or MEM_STEPS
    return {"model": "membrane", "name": "disk under pressure, %d load steps" % load_steps,
            "geometry": {"shape": "disk", "radius": 0.05, "cells": [cells, 4 * cells]},
            "material": {"law": "neo_hookean", "shear_modulus": 4.0e5, "thickness": 1.0e-4},
            "loads": [{"type": "pressure", "value": 100.0}],
            "boundary": [{"edge": "outer", "type": "fixed"}],
            "initial": {"perturbation": 1e-6},
            "solver": {"tolerance": 1e-10, "load_steps": load_steps},
            "output": {"frames": 5 if load_steps > 1 else 2}}


def run(spec, interval, tmp):
    s = json.loads(json.dumps(spec))
    s["solver"]["checkpoint_interval"] = interval
    path = os.path.join(tmp, "spec.json")
    with open(path, "w") as f:
        json.dump(s, f)
    out = os.path.join(tmp, "out")
    subprocess.run(["rm", "-rf", out])
    p = subprocess.run([SOLVE, path, "--out", out, "--quiet", "--threads", str(THREADS)],
                       capture_output=True, text=True)
    if p.returncode != 0:
        return None, None
    with open(os.path.join(out, "report.json")) as f:
        rep = json.load(f)
    ck = rep.get("checkpoint", {})
    return rep["wall_seconds"], (ck.get("written", 0), ck.get("seconds", 0.0))


def scene(name, spec, tmp, modes=MODES, rounds=ROUNDS):
    print("%s: %d thread(s), %d rounds" % (name, THREADS, rounds))
    times = {m: [] for m, _ in modes}
    written = {m: [] for m, _ in modes}
    for r in range(rounds):
        for m, interval in modes:
            t, w = run(spec, interval, tmp)
            if t is None:
                print("  %s could not run" % m)
                return
            times[m].append(t)
            written[m].append(w)
            print("  round %d  %-8s wall %8.3f s  checkpoints %d in %.4f s" % (r + 1, m, t, w[0],
                                                                              w[1]))
    med = {m: statistics.median(times[m]) for m in times}
    for m, _ in modes:
        print("  median %-8s %8.3f s" % (m, med[m]))
    every = [w for w in written["every"] if w[0] > 0]
    if every:
        per = statistics.median([s / n for n, s in every])
        n = statistics.median([n for n, _ in every])
        print("  one checkpoint: %.4f s written (median of seconds/written), %.4f s by the run "
              "times ((every - off) / %g)" % (per, (med["every"] - med["off"]) / n, n))
        nd = statistics.median([n for n, _ in written["default"]])
        print("  at the default interval (%g s): %.4f %% of the run time; default against off "
              "measured: %+.2f %% (%g written per run; %s)"
              % (DEFAULT, 100.0 * per / DEFAULT, 100.0 * (med["default"] / med["off"] - 1.0), nd,
                 "the difference is noise" if nd == 0 else "within the machine's noise"))


def main():
    if not os.access(SOLVE, os.X_OK):
        print("checkpoint cost: %s not built" % SOLVE)
        return
    with tempfile.TemporaryDirectory(prefix="velum-bench-ckpt-") as tmp:
        print("load average at start: %s" % open("/proc/loadavg").read().split()[:3])
        scene("peridynamic bench plate %dx%d, %d steps" % (N, N, STEPS), peri_spec(), tmp)
        scene("membrane disk [%d, %d], %d load steps" % (MEM_CELLS, 4 * MEM_CELLS, MEM_STEPS),
              mem_spec(), tmp, MEM_MODES)
        if LONG_CELLS > 0:
            scene("membrane disk [%d, %d], one load step (about a minute)"
                  % (LONG_CELLS, 4 * LONG_CELLS), mem_spec(LONG_CELLS, 1), tmp, MEM_MODES,
                  LONG_ROUNDS)
        print("load average at end: %s" % open("/proc/loadavg").read().split()[:3])


if __name__ == "__main__":
    main()
