# SPDX-License-Identifier: MIT
"""test_mem_ncg_handover.py: a relaxation that solver.method "nonlinear_cg" (solver/membrane/
mem_ncg.c) leaves to dynamic relaxation says so in the job log, with the grid, how far it came
and why: one line "nonlinear CG: NA x NB grid handed over to dynamic relaxation after N
iterations at relative residual R (REASON)" per relaxation handed over.

Two ways to force a hand-over on the wrinkled Lame annulus (bench/specs/lame_annulus.json):
  - a stall: the tolerance 1e-14 (the lowest the spec accepts) on the [8, 32] grid is below the
    round-off floor of the residual there (both solvers stall near 1e-11: DR ends at 1.2e-11
    after 3000 steps). Each switch from DR to the CG (docs/membrane.md: DR until the state
    counts settle) then ends in a round that does not gain a decade in 10 iterations (or a
    stall), goes back to DR, and after the last of at most 4 switches DR runs to the step limit
    (exit 3, termination not_converged). The fine grid must log one line per switch, each with
    a known reason and a residual above the tolerance, whose iterations add up to
    report.nonlinear_cg's, and the report must count every round as handed over, none finished;
  - an allocation failure (VELUM_FAULT=alloc:K, docs/dev/house.md) on the [8, 32] grid, for
    every K of the run's allocations: the run fails with exit 4 (later allocations fail too),
    and where K hits one of the method's own allocations its set-up fails, which the log must
    say ("set-up failed: out of memory ..."), before the run fails elsewhere. The walk must
    meet both of its allocation sites (its arrays, the multigrid hierarchy), and no hand-over
    line may lack a reason.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_mem_common import Checks, solver_path, variant  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LINE = re.compile(r"nonlinear CG: (\d+) x (\d+) grid handed over to dynamic relaxation after (\d+) "
                  r"iterations at relative residual (\S+) \((.+)\)$")
KNOWN = ("a stall", "slow progress", "set-up failed", "no direction of positive curvature", "a residual not finite",
         "the iteration limit", "cancelled")


def annulus(cells, **changes):
    with open(os.path.join(ROOT, "bench", "specs", "lame_annulus.json")) as f:
        spec = json.load(f)
    spec = variant(spec, **{"geometry.cells": cells, "solver.method": "nonlinear_cg",
                            "output.frames": 1})
    return variant(spec, **changes)


def run(spec, tmp, env=None):
    """velum-solve on spec in tmp: (exit status, the hand-over lines as tuples, report or None)."""
    path = os.path.join(tmp, "spec.json")
    out = os.path.join(tmp, "out")
    shutil.rmtree(out, ignore_errors=True)  # a run that fails early must not show the last one's log
    with open(path, "w") as f:
        json.dump(spec, f)
    e = dict(os.environ)
    e.update(env or {})
    p = subprocess.run([solver_path(), path, "--out", out, "--quiet", "--threads", "1"],
                       capture_output=True, text=True, env=e, timeout=300)
    lines = []
    try:
        with open(os.path.join(out, "log.txt")) as f:
            for ln in f:
                if "nonlinear CG:" in ln:
                    m = LINE.search(ln.rstrip("\n"))
                    lines.append(m.groups() if m else ("unparsed", ln))
    except OSError:
        pass
    report = None
    if os.path.exists(os.path.join(out, "report.json")):
        with open(os.path.join(out, "report.json")) as f:
            report = json.load(f)
    return p.returncode, lines, report


def check_stall(c, tmp):
    tol = 1e-14
    rc, lines, report = run(annulus([8, 32], **{"solver.tolerance": tol, "solver.max_steps": 3000}), tmp)
    c.check(rc == 3, "stall: exit %d, expected 3 (not converged at the step limit)" % rc)
    c.check(all(ln[0] != "unparsed" for ln in lines), "stall: a hand-over line out of format: %s" % lines)
    fine = [ln for ln in lines if ln[0] == "8" and ln[1] == "32"]
    nc = (report or {}).get("nonlinear_cg", {})
    c.check(1 <= len(fine) <= 4 and len(fine) == nc.get("switches"),
            "stall: %d hand-over lines of the 8 x 32 grid, %s switches (1 to 4, one line each): %s"
            % (len(fine), nc.get("switches"), lines))
    if report is None or not fine:
        return
    c.check(nc.get("handed_over") == len(fine) and nc.get("finished") == 0,
            "stall: report.nonlinear_cg does not count the hand-overs: %s" % nc)
    its = sum(int(ln[2]) for ln in fine)
    c.check(its == nc.get("iterations"), "stall: the lines' %d iterations, the report's %s" % (its, nc.get("iterations")))
    for _, _, it, res, why in fine:
        c.check(float(res) >= tol, "stall: a line's residual %s is below the tolerance" % res)
        c.check(why.startswith(KNOWN), "stall: the reason %r is not a known one" % why)
    print("stall: %s" % "; ".join(" ".join(ln) for ln in fine))


def check_alloc(c, tmp):
    spec = annulus([8, 32])
    counts = os.path.join(tmp, "counts")
    rc, lines, _ = run(spec, tmp, {"VELUM_FAULT_COUNTS": counts})
    c.check(rc == 0, "alloc: the unarmed run exited %d" % rc)
    with open(counts) as f:
        n = dict(ln.split() for ln in f)["alloc"]
    seen = set()
    for k in range(1, int(n) + 1):
        rc, lines, _ = run(spec, tmp, {"VELUM_FAULT": "alloc:%d" % k})
        c.check(rc == 4, "alloc:%d: exit %d, expected 4" % (k, rc))
        for ln in lines:
            if ln[0] == "unparsed" or not ln[4].startswith(KNOWN):
                c.check(False, "alloc:%d: a hand-over line without a known reason: %s" % (k, ln))
            elif "out of memory" in ln[4]:
                seen.add(ln[4])
    c.check(any("its arrays" in w for w in seen), "alloc: no run failed the method's arrays (%s)" % seen)
    c.check(any("multigrid" in w for w in seen), "alloc: no run failed the multigrid hierarchy (%s)" % seen)
    print("alloc: %s allocations walked; reasons logged: %s" % (n, "; ".join(sorted(seen))))


def main():
    c = Checks("test_mem_ncg_handover")
    with tempfile.TemporaryDirectory(prefix="velum-ncg-") as tmp:
        check_stall(c, tmp)
        check_alloc(c, tmp)
    c.done()


if __name__ == "__main__":
    main()
