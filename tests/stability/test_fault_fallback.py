# SPDX-License-Identifier: MIT
"""test_fault_fallback.py: the frames' H5Dwrite path of result.h5 (solver/output/h5.c,
vl_h5_frame_write) and its failures.

A frame goes to the file as its chunk's raw bytes (H5Dwrite_chunk) when the dataset has one chunk
per frame, no filter and memory's byte layout, which is how velum-solve creates every frame
dataset; any other dataset takes H5Dwrite through the chunk cache. No scene reaches that path on
its own, so the fault site h5_direct (velum/fault.h) turns the direct write off: with
VELUM_FAULT=h5_direct:1 every frame goes through H5Dwrite. For a membrane and a peridynamic scene
(the scenes of test_fault_sites.py) the test checks:
  - the normal run asks for the direct write once per frame (h5_direct's count is the number of
    frames written, above 0), so the site is where the path is chosen;
  - through H5Dwrite the run exits 0 with every output bitwise the normal run's
    (tests/identity/compare_results.py: every result.h5 dataset and attribute, report.json but
    for wall times, result.xdmf, preview.svg): both paths write the same bytes;
  - every k of the h5_write site on that path (VELUM_FAULT=h5_direct:1,h5_write:K): exit 4 with
    the failure and its trace on stderr, "cannot write frame F of /fields/..." for as many k as
    there are frames (each frame is one call of the site), no temporary left and every file left
    whole (test_fault_sites.py's checks: result.h5, when there, bit for bit the normal run's);
    valgrind memcheck on the first and the last k of each scene (no leak on the failure path);
  - a list naming a site that does not exist arms nothing: exit 2, the variable named, no output.
"""
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from faultwalk import VG, finish, read_counts  # noqa: E402
from test_fault_sites import SCENES, SOLVE, compare_results, run, whole_files  # noqa: E402


def fallback_scene(model, spec, tmp, have_vg, fails):
    """The checks of one scene (module docstring); returns the runs made and those under
    valgrind."""
    ref = os.path.join(tmp, model + "-ref")
    counts = os.path.join(tmp, model + "-counts")
    p = run(spec, ref, {"VELUM_FAULT_COUNTS": counts})
    if p.returncode != 0:
        fails.append("%s: the normal run exits %d: %s" % (model, p.returncode, p.stderr[-300:]))
        return 1, 0
    c = read_counts(counts)
    frames, writes = c.get("h5_direct", 0), c.get("h5_write", 0)
    print("%s: %d frames, %d h5_write calls" % (model, frames, writes))
    if frames == 0:
        fails.append("%s: no frame asks for the direct write (h5_direct never reached)" % model)
    out = os.path.join(tmp, model + "-h5dwrite")
    p = run(spec, out, {"VELUM_FAULT": "h5_direct:1", "VELUM_FAULT_COUNTS": counts})
    diffs = compare_results.compare_dirs(ref, out) if p.returncode == 0 else []
    if p.returncode != 0 or diffs:
        fails.append("%s through H5Dwrite: exit %d, %s" % (model, p.returncode,
                                                           diffs[:3] or p.stderr[-300:]))
    elif read_counts(counts).get("h5_direct") != frames:
        fails.append("%s through H5Dwrite: %s frames, the normal run %d"
                     % (model, read_counts(counts).get("h5_direct"), frames))
    else:
        print("ok   %s: %d frames through H5Dwrite, every output bitwise the direct path's"
              % (model, frames))
    runs, vg_runs, frame_msgs = 2, 0, 0
    for k in range(1, writes + 1):
        tag = "%s h5_direct:1,h5_write:%d" % (model, k)
        out = os.path.join(tmp, "%s-w%d" % (model, k))
        vg = have_vg and k in (1, writes)
        p = run(spec, out, {"VELUM_FAULT": "h5_direct:1,h5_write:%d" % k}, valgrind=vg)
        runs += 1
        vg_runs += vg
        msg = [l for l in p.stderr.splitlines() if l.startswith("velum-solve: ")]
        if p.returncode == 99:
            fails.append("%s: valgrind: %s" % (tag, p.stderr.strip()[-600:]))
        elif p.returncode != 4:
            fails.append("%s: exit %d (expected 4): %s" % (tag, p.returncode, p.stderr[-300:]))
        if not msg or " (at " not in msg[-1]:
            fails.append("%s: no error message with its trace: %r" % (tag, p.stderr[-300:]))
        elif "cannot write frame " in msg[-1] and " of /fields/" in msg[-1]:
            frame_msgs += 1
        if os.path.isdir(out):
            whole_files(out, ref, fails, tag)
        shutil.rmtree(out, ignore_errors=True)
    if frame_msgs != frames:
        fails.append("%s: %d failed writes name a frame, the run writes %d frames"
                     % (model, frame_msgs, frames))
    else:
        print("ok   %s: %d failed writes through H5Dwrite, %d of them frames: exit 4, traced, "
              "no partial file" % (model, writes, frame_msgs))
    return runs, vg_runs


def main():
    if not os.access(SOLVE, os.X_OK):
        print("FAIL %s not built" % SOLVE)
        return 1
    have_vg = shutil.which("valgrind") is not None and "build-san" not in SOLVE
    fails, runs, vg_runs = [], 0, 0
    tmp = tempfile.mkdtemp(prefix="velum-fallback-")
    try:
        for model, spec, _ in SCENES:
            r, v = fallback_scene(model, spec, tmp, have_vg, fails)
            runs, vg_runs = runs + r, vg_runs + v
        out = os.path.join(tmp, "badlist")
        p = subprocess.run([SOLVE, SCENES[0][1], "--out", out, "--quiet"],
                           env=dict(os.environ, VELUM_FAULT="h5_direct:1,nosuch:2"),
                           capture_output=True, text=True, timeout=60)
        runs += 1
        if p.returncode != 2 or "VELUM_FAULT=h5_direct:1,nosuch:2" not in p.stderr or \
                os.path.exists(out):
            fails.append("a list with an unknown site: exit %d, %r" % (p.returncode, p.stderr))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return finish(fails, runs, "%d runs (%d under valgrind): H5Dwrite writes what the direct path "
                  "writes; its failures exit 4, traced, with no partial file" % (runs, vg_runs))


if __name__ == "__main__":
    sys.exit(main())
