#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""membrane_ab.py: two (or more) velum-solve binaries on the two problems of
bench/membrane_vs_fenics.py (A: Hencky's SVK disk under a dead load; B: the inflation of a
neo-Hookean disk in one load step), alternating binary by binary within each repetition
(A B A B ...), so that a shared machine's load falls on all of them alike. Prints, per problem
and binary, the medians of the solve time (report phases.solve, wall) and of the process's CPU
time (user, setup and output included), the fine steps, the coarse steps, the work in fine-grid
steps (fine steps plus the coarse levels' cell-steps over the fine grid's cells) and the cost of
a cell-step (CPU time over cells x work), with the load average at the start and the end.
Never fails on speed.

Usage: membrane_ab.py [--reps N] PROBLEM... -- BINARY...
  PROBLEM is A:RINGS:TOL or B:RINGS:TOL, e.g. A:32:1e-8 (a disk of RINGS x 4 RINGS cells)
Example (docs/dev/membrane-history.md, "Cost of a step"):
  python3 bench/membrane_ab.py --reps 3 A:32:1e-8 B:32:1e-8 -- /tmp/old/velum-solve build/bin/velum-solve
"""
import json, os, resource, statistics, subprocess, sys, tempfile


def spec(problem, rings, tol):
    if problem == "A":
        material = {"law": "saint_venant_kirchhoff", "young": 1.0, "poisson": 0.3, "thickness": 1.0, "density": 1.0}
        loads = [{"type": "gravity", "value": [0, 0, -1e-4]}]
    else:
        material = {"law": "neo_hookean", "shear_modulus": 1.0, "thickness": 1.0, "density": 1.0}
        loads = [{"type": "pressure", "value": 1.5}]
    return {"model": "membrane", "geometry": {"shape": "disk", "radius": 1.0, "cells": [rings, 4 * rings]},
            "material": material, "loads": loads, "boundary": [{"edge": "outer", "type": "fixed"}],
            "solver": {"tolerance": tol, "max_steps": 2000000, "load_steps": 1},
            "output": {"fields": ["position"], "frames": 1}}


def loadavg():
    try:
        return " ".join(open("/proc/loadavg").read().split()[:3])
    except OSError:
        return "?"


def main(argv):
    reps = 3
    if argv[:1] == ["--reps"]:
        reps = int(argv[1])
        argv = argv[2:]
    if "--" not in argv:
        sys.exit(__doc__)
    k = argv.index("--")
    problems, binaries = argv[:k], argv[k + 1:]
    print("membrane A/B: load average %s at the start; %d repetitions, binaries alternating" % (loadavg(), reps))
    res = {}
    with tempfile.TemporaryDirectory() as tmp:
        for pr in problems:
            name, rings, tol = pr.split(":")
            path = os.path.join(tmp, "spec.json")
            json.dump(spec(name, int(rings), float(tol)), open(path, "w"))
            for _ in range(reps):
                for b in binaries:
                    out = os.path.join(tmp, "out")
                    t0 = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
                    subprocess.run([b, path, "--out", out, "--quiet", "--threads", "1"], check=True)
                    cpu = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - t0
                    rep = json.load(open(os.path.join(out, "report.json")))
                    seq = rep.get("sequencing") or {}
                    d = res.setdefault((pr, b), dict(solve=[], cpu=[], steps=rep["steps"], cells=rep["cells"],
                                                     coarse=seq.get("coarse_steps", 0),
                                                     work=rep["steps"] + seq.get("coarse_work_fine_steps", 0)))
                    d["solve"].append(rep["phases"]["solve"])
                    d["cpu"].append(cpu)
    print("%-12s %-32s %6s %7s %7s %9s %9s %12s" % ("problem", "binary", "steps", "coarse", "work", "solve s",
                                                    "cpu s", "cpu ns/c-s"))
    for (pr, b), d in res.items():
        cpu = statistics.median(d["cpu"])
        print("%-12s %-32s %6d %7d %7.1f %9.4f %9.4f %12.1f" % (pr, b[-32:], d["steps"], d["coarse"], d["work"],
                                                              statistics.median(d["solve"]), cpu,
                                                              cpu / d["cells"] / d["work"] * 1e9))
    print("load average %s at the end" % loadavg())


if __name__ == "__main__":
    main(sys.argv[1:])
