# SPDX-License-Identifier: MIT
"""test_fault_sites.py: velum-solve under a failure at every fault-injection site (issue 18,
velum/fault.h; SQLite's sqlite3FaultSim is the model).

For a membrane scene and a peridynamic scene, a normal run first counts the calls at each site
(VELUM_FAULT_COUNTS) and leaves the reference outputs. Then, for each site and each k from 1 to
its count N, velum-solve runs with VELUM_FAULT=SITE:K (the k-th call and every later one at that
site fail, as a full disk or exhausted memory stays so) and the test checks:
  - a clean error: exit status 4 (I/O or memory), no crash or signal, and a message on stderr
    that names what failed with its trace ("velum-solve: ... (at f:12 <- g:40 ...)");
  - no half-written file: no temporary (.NAME.tmp) is left in the output folder, and each file
    that is there is whole: result.h5 holds exactly the datasets of the normal run, bit for bit
    (tests/identity/compare_results.py), result.xdmf and preview.svg are byte-identical to the
    normal run's, report.json parses and has a termination reason (which is "error" for a
    failure during the run, and the solver's own reason, such as "converged", when only the
    writing of result.h5 or report.json failed after it: exit 4 says the result is missing);
  - no leak: valgrind memcheck (definite and indirect leaks, invalid accesses) on the first and
    the last k of every site of the membrane scene, and on every k with VELUM_FAULT_VALGRIND=all
    (valgrind costs about 2 s of CPU a run; the full walk under it takes several minutes); with
    VELUM_BUILD=build-san (`make check`'s ASan build) every faulty run is under LeakSanitizer
    instead, where a leak makes the exit status 23, not 4.
The peridynamic scene's allocation site is walked at every 7th k (115 calls; the pattern of its
allocations is the same plan arrays in order, and the first and the last k are always included).
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from faultwalk import ROOT, VALGRIND_ALL, VG, build_dir, finish, read_counts, walk  # noqa: E402

BUILD = build_dir()
SOLVE = os.path.join(BUILD, "bin", "velum-solve")
sys.path.insert(0, os.path.join(ROOT, "tests", "identity"))
import compare_results  # noqa: E402

SCENES = [("membrane", os.path.join(ROOT, "tests", "stability", "specs", "scene_coarse_rect.json"), {}),
          ("peridynamic", os.path.join(ROOT, "tests", "stability", "specs",
                                       "scene_peri_one_percent_bonds.json"), {"alloc": 7})]
SITES = ["alloc", "h5_create", "h5_write", "h5_close", "file_write", "file_fsync", "file_rename"]


def run(spec, out, env_extra, valgrind=False):
    env = dict(os.environ, **env_extra)
    cmd = [SOLVE, spec, "--out", out, "--quiet", "--threads", "1"]
    if valgrind:
        cmd = VG + cmd
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)


def whole_files(out, ref, fails, tag):
    """The checks on what a failed run left in out (ref: the normal run's folder)."""
    for name in sorted(os.listdir(out)):
        path = os.path.join(out, name)
        if name.startswith(".") or name.endswith(".tmp"):
            fails.append("%s: temporary %s left behind" % (tag, name))
        elif name == "result.h5":
            diffs = []
            try:
                compare_results.compare_h5(os.path.join(ref, name), path, diffs)
            except OSError as e:
                diffs.append("cannot read: %s" % e)
            if diffs:
                fails.append("%s: result.h5 is not the whole result: %s" % (tag, diffs[0]))
        elif name in ("result.xdmf", "preview.svg"):
            if open(path, "rb").read() != open(os.path.join(ref, name), "rb").read():
                fails.append("%s: %s differs from the normal run's (half-written?)" % (tag, name))
        elif name == "report.json":
            try:
                rep = json.load(open(path))
                if not isinstance(rep["termination"]["reason"], str):
                    fails.append("%s: report.json has no termination reason" % tag)
            except (ValueError, KeyError, TypeError) as e:
                fails.append("%s: report.json unreadable: %s" % (tag, e))


def main():
    if not os.access(SOLVE, os.X_OK):
        print("FAIL %s not built" % SOLVE)
        return 1
    have_vg = shutil.which("valgrind") is not None and "build-san" not in BUILD
    fails, runs, vg_runs = [], 0, 0
    tmp = tempfile.mkdtemp(prefix="velum-fault-")
    try:
        for model, spec, strides in SCENES:
            ref = os.path.join(tmp, model + "-ref")
            counts_path = os.path.join(tmp, model + "-counts")
            p = run(spec, ref, {"VELUM_FAULT_COUNTS": counts_path})
            if p.returncode != 0:
                fails.append("%s: the normal run exits %d: %s" % (model, p.returncode, p.stderr[-300:]))
                continue
            counts = read_counts(counts_path)
            print("%s: calls per site %s" % (model, " ".join("%s=%d" % (s, counts[s]) for s in SITES)))
            for site, n, ks in walk(SITES, counts, fails, strides, model + ": "):
                for k in ks:
                    tag = "%s %s:%d" % (model, site, k)
                    out = os.path.join(tmp, "%s-%s-%d" % (model, site, k))
                    vg = have_vg and model == "membrane" and (VALGRIND_ALL or k in (1, n))
                    p = run(spec, out, {"VELUM_FAULT": "%s:%d" % (site, k)}, valgrind=vg)
                    runs += 1
                    vg_runs += vg
                    if p.returncode == 99:
                        fails.append("%s: valgrind: %s" % (tag, p.stderr.strip()[-600:]))
                    elif p.returncode != 4:
                        fails.append("%s: exit %d (expected 4): %s" % (tag, p.returncode, p.stderr.strip()[-300:]))
                    msg = [l for l in p.stderr.splitlines() if l.startswith("velum-solve: ")]
                    if not msg or " (at " not in msg[-1]:
                        fails.append("%s: no error message with its trace on stderr: %r"
                                     % (tag, p.stderr.strip()[-300:]))
                    if os.path.isdir(out):
                        whole_files(out, ref, fails, tag)
                    shutil.rmtree(out, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return finish(fails, runs, "%d faulty runs (%d under valgrind): exit 4 with a traced message, "
                  "no temporary, no partial file, no leak" % (runs, vg_runs))


if __name__ == "__main__":
    sys.exit(main())
