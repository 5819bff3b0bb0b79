#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""membrane_vs_fenics.py: velum's dynamic relaxation against the implicit finite-element peer
(legacy FEniCS, Newton + MUMPS) on the two anchor problems of bench/anchors/fenics/, in one
run on one machine, one code at a time: A, Hencky's clamped SVK disk under a dead load
(q a/(E h) = 1e-4, nu = 0.3; in velum `gravity` on the sheet's mass); B, the inflation of a
clamped neo-Hookean disk to p a/(mu h) = 1.5. Both codes start from their usual first guess:
velum from the flat sheet, FEniCS from the scripts' parabolic cap (Newton fails from flat).

Errors are the relative error of the centre deflection (A) or height (B) against the exact
axisymmetric shooting references of ref_values.json. Times are solve times: velum's report
phases.solve (grid sequencing included), the minimum of BENCH_REPS runs (default 3; 1 for runs
over 2 s); FEniCS the scripts' t_solve / t_cum, the minimum of their --reps. Both the minimum:
on the shared machine a run's wall time is its CPU time stretched by whatever else runs, and the
minimum is the least stretched (velum used the median before, which counted that against it
alone). Prints both work-precision tables, then for each error level from 1e-3 to 1e-5 the
wall time each code needs to reach it (log-log interpolation along its table) and the ratio
FEniCS / velum (issue 6 asks for >= 2 at every level), for plain DR and for DR with Richardson
extrapolation over two nested grids (what a velum `study` over geometry.cells reports as
study.extrapolated; its cost is both runs) and over three (the second level, Romberg with q = 4,
study.extrapolated.second; its cost is the three runs), those also at the finer levels 1e-5 to
1e-7 against FEniCS P2; on B also the [n,16n] family's extrapolations. Plain DR runs at tol_plain(), Richardson combines
runs at the tighter tol(): each at the tolerance its own error needs. Three grid families. Never fails
on speed.

Environment: BENCH_REPS (velum repeats), BENCH_FENICS_REPS (FEniCS repeats for the small
meshes, default 3; meshes n >= 128, and P2 n = 32, run once), BENCH_QUICK=1 (skip the largest grids of both
codes), VELUM_BUILD, VELUM_ANCHORS."""
import json, math, os, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ANCHORS = os.environ.get("VELUM_ANCHORS", os.path.join(ROOT, "bench", "anchors", "fenics"))
SOLVE = os.path.join(ROOT, os.environ.get("VELUM_BUILD", "build"), "bin", "velum-solve")
REF = json.load(open(os.path.join(ANCHORS, "ref_values.json")))
REPS = int(os.environ.get("BENCH_REPS", "3"))
FREPS = int(os.environ.get("BENCH_FENICS_REPS", "3"))
QUICK = os.environ.get("BENCH_QUICK", "") not in ("", "0")
LEVELS = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5)
# the levels of the extrapolated rows against FEniCS P2 (Romberg reaches 1e-8 on A)
LEVELS_FINE = (1e-5, 3e-6, 1e-6, 3e-7, 1e-7)


def tol(cells):
    """DR tolerance (relative residual) for the Richardson rows: 1e-6 up to 8 rings, a decade
    tighter per halving of the cells (1e-7 at 16, 1e-8 at 32, 1e-9 at 64). Measured on both
    problems at [32,128], the centre value moves with the tolerance about one to one (1e-5:
    1.1e-5, 1e-6: 2.3e-6, 1e-7: 2e-7), and Richardson's error falls 10-14 times per halving
    (observed order 3.5-3.8), so DR's share of a Richardson value, at most 5/3 of the shift, stays
    under a tenth of its error at every grid (and far under plain DR's)."""
    return 1e-6 * 10.0 ** -max(0.0, math.log2(cells[0] / 8.0))


def tol_plain(cells):
    """DR tolerance of the plain-DR rows, matched to plain DR's own (discretisation) error, 30
    times looser than tol(): 3e-5 up to 8 rings, a decade tighter per halving. Measured against
    the same grids at tol() (commit of this rule, both problems, [4,16] to [128,512] for A and to
    [64,256] for B), the centre value it stops at differs from the tight one by at most 0.3% of
    the discretisation error (A [8,32]: 1.0e-5 against 3.5e-3; A [32,128], 3e-7: 6e-8 against
    2.2e-4; A [64,256], 3e-8: 1.1e-8 against 5.5e-5; A [128,512], 3e-9: 3.2e-9 against 1.4e-5;
    B at most 3.1e-5 against 9.3e-3 at [8,32], 2.7e-8 against 1.5e-4 at [64,256]), so it moves
    plain DR's error by a third of a percent at most. (The Richardson rows keep tol(): their
    error is 10-100 times smaller.) docs/membrane.md has the table."""
    return 30.0 * tol(cells)



def loadavg():
    try:
        return open("/proc/loadavg").read().split()[0]
    except OSError:
        return "?"


def velum(spec, measure):
    import h5py
    import numpy as np
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "spec.json")
        json.dump(spec, open(path, "w"))
        for k in range(REPS):
            out = os.path.join(tmp, "out%d" % k)
            subprocess.run([SOLVE, path, "--out", out, "--quiet", "--threads", "1"], check=True)
            rep = json.load(open(os.path.join(out, "report.json")))
            times.append(rep["phases"]["solve"])
            if times[-1] > 2.0:
                break  # long runs are not noisy in relative terms; one is enough
        with h5py.File(os.path.join(out, "result.h5"), "r") as f:
            X = f["/mesh/reference"][...]
            x = f["/fields/position"][-1]
    c = int(np.argmin(np.hypot(X[:, 0], X[:, 1])))
    seq = rep.get("sequencing") or {}
    return dict(dofs=rep["dof"], tol=spec["solver"]["tolerance"], steps=rep["steps"], coarse=seq.get("coarse_steps", 0),
                t=min(times), value=measure(x[c]))


def disk(cells, material, loads, steps, tolerance):
    return {"model": "membrane", "geometry": {"shape": "disk", "radius": 1.0, "cells": cells},
            "material": material, "loads": loads, "boundary": [{"edge": "outer", "type": "fixed"}],
            "solver": {"tolerance": tolerance(cells), "max_steps": 2000000, "load_steps": steps},
            "output": {"fields": ["position"], "frames": 1}}


def family(grids, material, loads, measure, ref, tolerance, steps=1, label="velum"):
    """One velum run per grid of a family, all with the same tolerance rule."""
    rows = []
    for c in grids:
        r = velum(disk(c, material, loads, steps, tolerance), measure)
        r.update(name="%s %dx%d" % ((label,) + tuple(c)), err=abs(r["value"] - ref) / abs(ref))
        rows.append(r)
    return rows


def fenics(script, deg, ns, reps):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
               LD_LIBRARY_PATH="/usr/lib/x86_64-linux-gnu/openblas-pthread")
    with tempfile.TemporaryDirectory() as tmp:
        js = os.path.join(tmp, "out.json")
        p = subprocess.run(["/usr/bin/python3", os.path.join(ANCHORS, script), "--deg", str(deg), "--ns", ns,
                            "--reps", str(max(reps, 1)), "--json", js], env=env, capture_output=True, text=True)
        if p.returncode != 0 or not os.path.exists(js):
            print("  (FEniCS %s could not run: %s)" % (script, p.stderr.strip()[-300:]))
            return []
        return json.load(open(js))


def fenics_rows(script, deg, small, large):
    rows = fenics(script, deg, small, FREPS)
    if large and not QUICK:
        rows += fenics(script, deg, large, 1)
    return rows


def time_to_reach(rows, err):
    """Wall time to reach a relative error along a work-precision polyline (points sorted by
    time): log-log interpolation between the last point above and the first point at or below
    err; when even the cheapest point is already below err, its time (an upper bound, flagged).
    A slower point that is no more accurate than a faster one is skipped (the envelope). None
    when no point reaches err."""
    pts = sorted((r["t"], r["err"]) for r in rows if r["err"] > 0 and r["t"] > 0)
    prev = None
    for t, e in pts:
        if e <= err:
            if prev is None:
                return t, True
            t0, e0 = prev
            f = math.log(err / e0) / math.log(e / e0)
            return math.exp(math.log(t0) + f * (math.log(t) - math.log(t0))), False
        if prev is None or e < prev[1]:
            prev = (t, e)
    return None, False


def table(title, rows):
    print(title)
    print("  %-24s %9s %8s %7s %7s %10s %11s" % ("run", "dofs", "DR tol", "steps", "coarse", "solve s", "rel error"))
    for r in rows:
        print("  %-24s %9s %8s %7s %7s %10.4f %11.2e" % (r["name"], r["dofs"], "%.0e" % r["tol"] if "tol" in r else "-",
                                                       r.get("steps", "-"), r.get("coarse", "-"), r["t"], r["err"]))


def compare(label, ours, theirs, peer="FEniCS P1", levels=LEVELS):
    print("  %s against %s: wall time to reach each error, ratio %s / velum (target >= 2)" % (label, peer, peer))
    print("    %-8s %12s %12s %9s  %s" % ("error", "velum s", "peer s", "ratio", "target"))
    for err in levels:
        (a, abound), (b, bbound) = time_to_reach(ours, err), time_to_reach(theirs, err)
        if a and b:
            r = b / a
            exact = not abound and not bbound
            lower = abound and not bbound
            verdict = ("met" if r >= 2 else "NOT met") if (exact or (lower and r >= 2)) else "?"
            print("    %-8.0e %12s %12s %9s  %s" % (err, ("<= " if abound else "") + "%.4f" % a,
                                                  ("<= " if bbound else "") + "%.4f" % b,
                                                  (">= " if lower else "") + "%.2f" % r, verdict))
        else:
            print("    %-8.0e %12s %12s %9s  %s" % (err, "%.4f" % a if a else "not reached",
                                                  "%.4f" % b if b else "not reached", "-",
                                                  "NOT met" if not a else "(peer did not reach it)"))


def richardson(rows, ref):
    """Richardson over consecutive nested grids (formal order 2, observed 1.98-2.01 in
    tests/verification/test_mem_hencky.py): v = (4 v_h - v_2h) / 3; the cost is both runs'."""
    out = []
    for r0, r1 in zip(rows, rows[1:]):
        v = (4 * r1["value"] - r0["value"]) / 3
        out.append(dict(name="Richardson " + r1["name"].split()[-1], dofs=r1["dofs"],
                        steps=r0["steps"] + r1["steps"], coarse=r0["coarse"] + r1["coarse"],
                        t=r0["t"] + r1["t"], err=abs(v - ref) / abs(ref)))
    return out


def romberg(rows, ref):
    """The second level over three consecutive nested grids (what a velum `study` of three rows
    reports as study.extrapolated.second): the order-2 values R of the two pairs, then
    (16 R_h - R_2h) / 15, q = 4, the next term of a second-order symmetric scheme. That is an
    assumption: on B [n,4n] the order-2 values fall ~8 times per halving (an h^3 part), and
    observed_q() prints what the rows say. The cost is the three runs'."""
    out = []
    for r0, r1, r2 in zip(rows, rows[1:], rows[2:]):
        ra = (4 * r1["value"] - r0["value"]) / 3
        rb = (4 * r2["value"] - r1["value"]) / 3
        v = (16 * rb - ra) / 15
        out.append(dict(name="Romberg " + r2["name"].split()[-1], dofs=r2["dofs"],
                        steps=r0["steps"] + r1["steps"] + r2["steps"],
                        coarse=r0["coarse"] + r1["coarse"] + r2["coarse"],
                        t=r0["t"] + r1["t"] + r2["t"], err=abs(v - ref) / abs(ref)))
    return out


def observed_q(label, rows):
    """The order observed over each three consecutive order-2 values (what the second level of a
    four-row study uses as q when it lies in [3, 5])."""
    R = [(4 * r1["value"] - r0["value"]) / 3 for r0, r1 in zip(rows, rows[1:])]
    qs = []
    for a, b, c in zip(R, R[1:], R[2:]):
        d1, d2 = b - a, c - b
        qs.append("%.2f" % (math.log(d1 / d2) / math.log(2)) if d1 * d2 > 0 else "-")
    print("  %s: order observed over three order-2 values, ending at %s: %s"
          % (label, ", ".join(r["name"].split()[-1] for r in rows[3:]), ", ".join(qs)))


print("membrane vs FEniCS (issue 6): load average %s at the start; velum minimum of %d (1 over 2 s), "
      "FEniCS minimum of %d (P1 n >= 128 and P2 n = 32: 1); DR tolerance 3e-5 (plain DR rows) or 1e-6 (the "
      "Richardson rows) up to 8 rings, a decade less per halving" % (loadavg(), REPS, FREPS))
GRIDS = ([2, 8], [4, 16], [8, 32], [16, 64], [32, 128], [64, 256])
# two more families, two and four times the cells around for the same rings: on the inflation the
# error is set by the cells around (docs/membrane.md), so per unknown [n, 8n] and [n, 16n] beat
# [n, 4n] there, and not on Hencky's disk; every family runs on both problems with the same rule
# at every level
GRIDS8 = ([2, 16], [4, 32], [8, 64], [16, 128], [32, 256])
GRIDS16 = ([2, 32], [4, 64], [8, 128], [16, 256], [32, 512])

# --- A: Hencky ---
W0 = REF["A_q1e-04"]["w0"]
svk = {"law": "saint_venant_kirchhoff", "young": 1.0, "poisson": 0.3, "thickness": 1.0, "density": 1.0}
grav = [{"type": "gravity", "value": [0, 0, -1e-4]}]
deflection = lambda x: -x[2]  # noqa: E731
# plain DR on A goes one grid further, to reach 1e-5 ([64,256] has 1.2e-5); the Richardson rows
# stop at [64,256], already below 1e-6
ours_a = family(GRIDS[:5] if QUICK else GRIDS + ([128, 512],), svk, grav, deflection, W0, tol_plain)
ours_a8 = family(GRIDS8[:4] if QUICK else GRIDS8, svk, grav, deflection, W0, tol_plain)
ours_a16 = family(GRIDS16[:4] if QUICK else GRIDS16, svk, grav, deflection, W0, tol_plain)
tight_a = family(GRIDS[:5] if QUICK else GRIDS, svk, grav, deflection, W0, tol)
rich_a = richardson(tight_a, W0)
romb_a = romberg(tight_a, W0)
fen_a = [dict(name="FEniCS P%d n=%d" % (d, row["n"]), dofs=row["dofs"], t=row["t_solve"], err=row["err_exact"])
         for d, small, large in ((1, "4,8,16,32,64", "128,160"), (2, "4,8,16", "32"))
         for row in fenics_rows("hencky_fenics.py", d, small, large)]
print()
table("A. Hencky disk, SVK, q a/(E h) = 1e-4 (error of the centre deflection, exact SVK reference)",
      ours_a + ours_a8 + ours_a16 + rich_a + romb_a + fen_a)
p1a = [r for r in fen_a if "P1" in r["name"]]
p2a = [r for r in fen_a if "P2" in r["name"]]
compare("velum DR", ours_a, p1a)
compare("velum DR [n,8n]", ours_a8, p1a)
compare("velum DR [n,16n]", ours_a16, p1a)
compare("velum DR + Richardson", rich_a, p1a)
compare("velum DR + Richardson", rich_a, p2a, "FEniCS P2")
compare("velum DR + Richardson, 3 grids", romb_a, p1a)
compare("velum DR + Richardson", rich_a, p2a, "FEniCS P2", LEVELS_FINE)
compare("velum DR + Richardson, 3 grids", romb_a, p2a, "FEniCS P2", LEVELS_FINE)
observed_q("A [n,4n]", tight_a)

# --- B: inflation ---
H = REF["B_p1.5"]["H"]
nh = {"law": "neo_hookean", "shear_modulus": 1.0, "thickness": 1.0, "density": 1.0}
press = [{"type": "pressure", "value": 1.5}]
height = lambda x: x[2]  # noqa: E731
# one load step: the inflation path has no limit point below p a/(mu h) = 1.5, and DR starts
# from the flat sheet at full pressure (Newton needs the three steps); plain DR to [64,256]
ours_b = family(GRIDS[:5] if QUICK else GRIDS, nh, press, height, H, tol_plain)
ours_b8 = family(GRIDS8[:4] if QUICK else GRIDS8, nh, press, height, H, tol_plain)
ours_b16 = family(GRIDS16[:4] if QUICK else GRIDS16, nh, press, height, H, tol_plain)
ours_b3 = family(GRIDS[2:4] if QUICK else GRIDS[2:5], nh, press, height, H, tol_plain, 3, "velum 3 steps")
# three load steps on B's best family: [n,4n] stops above 1e-4 (its error is set by the cells
# around), so only [n,16n] covers the levels down to 1e-5 in three steps as well; every load
# point relaxes to the same tolerance (the load-displacement curve's points are results)
ours_b3_16 = family(GRIDS16[:4] if QUICK else GRIDS16, nh, press, height, H, tol_plain, 3, "velum 3 steps")
tight_b = family(GRIDS[:5], nh, press, height, H, tol)
rich_b = richardson(tight_b, H)
romb_b = romberg(tight_b, H)
# [n,16n] is B's best family for plain DR (the error is set by the cells around); its
# extrapolations at the same tol() rule
tight_b16 = family(GRIDS16[:4] if QUICK else GRIDS16, nh, press, height, H, tol, label="[n,16n]")
rich_b16 = richardson(tight_b16, H)
romb_b16 = romberg(tight_b16, H)
fen_b = []
for d, small, large in ((1, "4,8,16,32,64", "128,160"), (2, "4,8,16", "32")):
    for row in fenics_rows("inflation_fenics.py", d, small, large):
        t = row["targets"].get("1.5") or row["targets"].get(1.5)
        if t:
            fen_b.append(dict(name="FEniCS P%d n=%s" % (d, row.get("n", "?")), dofs=row["dofs"], t=t["t_cum"],
                              err=t["err"]))
print()
table("B. inflation of a neo-Hookean disk to p a/(mu h) = 1.5 (error of the centre height); velum one load "
      "step unless named, FEniCS three", ours_b + ours_b8 + ours_b16 + ours_b3 + ours_b3_16 + rich_b + romb_b + rich_b16 + romb_b16 + fen_b)
p1b = [r for r in fen_b if "P1" in r["name"]]
p2b = [r for r in fen_b if "P2" in r["name"]]
compare("velum DR", ours_b, p1b)
compare("velum DR [n,8n]", ours_b8, p1b)
compare("velum DR [n,16n]", ours_b16, p1b)
compare("velum DR, 3 load steps", ours_b3, p1b)
compare("velum DR [n,16n], 3 load steps", ours_b3_16, p1b)
compare("velum DR + Richardson", rich_b, p1b)
compare("velum DR + Richardson", rich_b, p2b, "FEniCS P2")
compare("velum DR + Richardson, 3 grids", romb_b, p1b)
compare("velum DR + Richardson [n,16n]", rich_b16, p1b)
compare("velum DR + Richardson [n,16n], 3 grids", romb_b16, p1b)
for lab, rows in (("velum DR + Richardson", rich_b), ("velum DR + Richardson, 3 grids", romb_b),
                  ("velum DR + Richardson [n,16n]", rich_b16), ("velum DR + Richardson [n,16n], 3 grids", romb_b16)):
    compare(lab, rows, p2b, "FEniCS P2", LEVELS_FINE)
observed_q("B [n,4n]", tight_b)
observed_q("B [n,16n]", tight_b16)
print()
print("load average %s at the end" % loadavg())
