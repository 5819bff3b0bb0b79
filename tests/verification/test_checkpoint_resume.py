# SPDX-License-Identifier: MIT
"""test_checkpoint_resume.py: checkpoints and `velum-solve --resume` (docs/results.md,
"Checkpoints").

For each scene (peridynamic plates: elastic with a pulled edge and damping, a notched plate that
tears, viscoelastic bonds with a traction, plastic bonds with a pulled edge (killed while its
bonds yield: the resumed run uses the saved forces, which evaluating them again could not give
bitwise), a free plate under a ramped follower pressure alone and with held edges; membranes: a disk
under pressure in 8 load steps with grid sequencing and directional masses, a twisted annulus
with viscous damping in 6, and two of one load step, which can only resume from inside their
relaxation: a disk under pressure and a twisted annulus that wrinkles, both with grid sequencing,
multigrid corrections and directional masses; 1 and 2 threads, each law at least once with each)
the spec asks for many checkpoints: a peridynamic plate at every chance (solver.checkpoint_interval
1e-6 s: every history sample), a membrane every 0.02 s (inside a relaxation every chance would be
every step), so the run that is killed has many, between and inside load points. The run is started, killed with SIGKILL at a random moment after its first
checkpoint, and resumed with --resume; every dataset of its result.h5 must be bitwise the one of an
uninterrupted run of the same spec (the /history wall_seconds column aside), and so must the
report's numbers that do not depend on the clock (steps, energies, reactions, damage). The log
must say it resumed.

SIGTERM (what a drain sends) at a random moment: the run exits 5 and keeps its checkpoint (a
peridynamic run, and a membrane in its fine grid's relaxation, writes a last one at the step
where it stops); --resume gives the same bitwise result.

Fault injection: a checkpoint cut short (truncated to half), one with a flipped byte and one left
by another spec are each refused with a log line; the run starts over and still gives the
uninterrupted result bitwise. A run that finishes removes its checkpoint and frame journal.

Exit 0 pass, 1 fail, 77 skip."""
import json
import os
import random
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time

try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    print("h5py/numpy not available: %s" % e)
    sys.exit(77)

BUILD = os.environ.get("VELUM_BUILD", "build")
SOLVE = os.path.join(BUILD, "bin", "velum-solve")
fails = []
KILL_WINDOW = 0.4  # seconds after the first checkpoint within which the kill falls
MEM_INTERVAL = 0.02  # a membrane's checkpoint interval (s)


def check(name, ok, detail=""):
    print(("ok   " if ok else "FAIL ") + name + (": " + detail if detail else ""))
    if not ok:
        fails.append(name)


def plate(**mat):
    m = {"law": "bond_based", "young": 1e9, "density": 1000, "thickness": 1e-3}
    m.update(mat)
    return {"model": "peridynamic",
            "geometry": {"shape": "rectangle", "width": 0.04, "height": 0.02, "spacing": 5e-4},
            "material": m,
            "boundary": [{"edge": "left", "type": "fixed", "depth": 1.5e-3},
                         {"edge": "right", "type": "velocity", "value": [0.5, 0, 0],
                          "depth": 1.5e-3}],
            "solver": {"end_time": 2e-4, "damping": 1e4, "checkpoint_interval": 1e-6},
            "output": {"frames": 6}}


def scenes():
    elastic = plate()
    notched = plate(critical_stretch=0.004)
    notched["geometry"]["notches"] = [{"from": [0.02, 0.0], "to": [0.02, 0.006]}]
    visco = plate(viscoelastic={"relaxed_fraction": 0.3, "relaxation_time": 1e-4})
    visco["boundary"] = [{"edge": "left", "type": "fixed", "depth": 1.5e-3}]
    visco["loads"] = [{"type": "traction", "edge": "right", "normal": 2e3, "ramp": 1e-4}]
    plastic = plate(plastic={"yield_stretch": 0.001, "hardening": 0.1})
    # a ramped follower pressure as the only load on a free, undamped plate: the bond kernel
    # puts the pressure force on the nodes and keeps it as the external force (the record)
    pressure = plate()
    pressure["boundary"] = []
    pressure["solver"].pop("damping")
    pressure["initial"] = {"perturbation": 1e-4}
    pressure["loads"] = [{"type": "pressure", "value": 1e3, "ramp": 1e-4}]
    # the same with the plate's held edges: the kernel's pressure force is the external force
    # there too, each held node's entry its reaction (kept in the record as before)
    pheld = json.loads(json.dumps(pressure))
    pheld["boundary"] = plate()["boundary"]
    disk = {"model": "membrane",
            "geometry": {"shape": "disk", "radius": 0.05, "cells": [16, 64]},
            "material": {"law": "neo_hookean", "shear_modulus": 4.0e5, "thickness": 1.0e-4},
            "loads": [{"type": "pressure", "value": 100.0}],
            "boundary": [{"edge": "outer", "type": "fixed"}],
            "initial": {"perturbation": 1e-6},
            "solver": {"tolerance": 1e-10, "load_steps": 8, "checkpoint_interval": MEM_INTERVAL},
            "output": {"frames": 5}}
    annulus = {"model": "membrane",
               "geometry": {"shape": "annulus", "inner_radius": 0.1, "outer_radius": 0.5,
                            "cells": [16, 64]},
               "material": {"law": "neo_hookean", "shear_modulus": 4.0e5, "thickness": 1.0e-4},
               "loads": [{"type": "traction", "edge": "outer", "normal": 25.0}],
               "boundary": [{"edge": "inner", "type": "rotate", "angle": -0.1}],
               "solver": {"tolerance": 1e-9, "load_steps": 6, "damping": "viscous",
                          "checkpoint_interval": MEM_INTERVAL},
               "output": {"frames": 4}}
    # one load step: every checkpoint is inside the relaxation (the disk about 500 fine steps
    # after three coarse levels, the annulus about 330 with 40 % of its area wrinkled)
    disk1 = json.loads(json.dumps(disk))
    disk1["geometry"]["cells"] = [32, 128]
    disk1["solver"]["load_steps"] = 1
    disk1["output"]["frames"] = 2
    wrinkled1 = {"model": "membrane",
                 "geometry": {"shape": "annulus", "inner_radius": 0.1, "outer_radius": 0.5,
                              "cells": [16, 64]},
                 "material": {"law": "neo_hookean", "shear_modulus": 4.0e5,
                              "thickness": 1.0e-4},
                 "boundary": [{"edge": "outer", "type": "fixed"},
                              {"edge": "inner", "type": "rotate", "angle": 0.05}],
                 "solver": {"tolerance": 1e-7, "load_steps": 1,
                            "checkpoint_interval": MEM_INTERVAL},
                 "output": {"frames": 2}}
    # (name, spec, thread counts): both counts where the threads split real work (the bond
    # loops, the membrane's cells), one elsewhere to keep the test short
    return [("elastic", elastic, (1, 2)), ("notched", notched, (1, 2)),
            ("viscoelastic", visco, (1,)), ("plastic", plastic, (1, 2)),
            ("pressure alone", pressure, (1, 2)),
            ("pressure, held edges", pheld, (1, 2)),
            ("membrane disk under pressure", disk, (1, 2)),
            ("membrane annulus twisted, viscous", annulus, (1,)),
            ("membrane disk, one load step", disk1, (1, 2)),
            ("membrane annulus wrinkled, one load step", wrinkled1, (1, 2))]


def run(spec_path, out, threads, *extra):
    return subprocess.run([SOLVE, spec_path, "--out", out, "--quiet", "--threads", str(threads)]
                          + list(extra), capture_output=True, text=True)


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[...]
        f.visititems(visit)
    return out


def same_result(a_dir, b_dir):
    """Names of the datasets that differ (bitwise; NaN equals NaN; wall_seconds aside)."""
    a, b = datasets(os.path.join(a_dir, "result.h5")), datasets(os.path.join(b_dir, "result.h5"))
    bad = sorted(set(a) ^ set(b))
    for k in set(a) & set(b):
        x, y = a[k], b[k]
        if x.dtype.names:
            for m in x.dtype.names:
                if m != "wall_seconds" and x[m].tobytes() != y[m].tobytes():
                    bad.append(k + "." + m)
        elif x.tobytes() != y.tobytes():
            bad.append(k)
    return bad


def report_numbers(d):
    with open(os.path.join(d, "report.json")) as f:
        r = json.load(f)
    keep = {k: r.get(k) for k in ("steps", "energy", "reactions", "damage", "termination",
                                  "residual", "states", "sequencing", "stability")}
    return json.dumps(keep, sort_keys=True)


def report_checkpoint(d):
    with open(os.path.join(d, "report.json")) as f:
        return json.load(f).get("checkpoint", {})


def log_text(d):
    with open(os.path.join(d, "log.txt")) as f:
        return f.read()


def checkpoint_time(path):
    """The time t of a peridynamic checkpoint (the first f64 of its "scalars" section; the file
    layout is the one velum/checkpoint.h describes), or None when there is none yet."""
    try:
        with open(path, "rb") as f:
            b = f.read()
    except OSError:
        return None
    if len(b) < 24 or b[:8] != b"VELUMCK1":
        return None
    (count,) = struct.unpack_from("<Q", b, 16)
    at = 24
    for _ in range(count):
        if at + 48 > len(b):
            return None
        name = b[at:at + 32].rstrip(b"\0")
        (size,) = struct.unpack_from("<Q", b, at + 32)
        if name == b"scalars":
            return struct.unpack_from("<d", b, at + 40)[0]
        at += 40 + size
    return None


def kill_after_checkpoint(spec_path, out, threads, window, min_t=None):
    """Starts a run and SIGKILLs it `window` seconds after its first checkpoint appears (with
    min_t: after the first one at a time t >= min_t). True when the kill interrupted it with a
    checkpoint left to resume from (the exit status says it was killed: a run that ended on its
    own between the poll and the signal exits 0; and a run killed after it finished its work has
    already removed its checkpoint)."""
    shutil.rmtree(out, ignore_errors=True)
    p = subprocess.Popen([SOLVE, spec_path, "--out", out, "--quiet", "--threads", str(threads)],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ck = os.path.join(out, "checkpoint.bin")
    while p.poll() is None:
        if min_t is None and os.path.exists(ck):
            break
        if min_t is not None and (checkpoint_time(ck) or -1.0) >= min_t:
            break
        time.sleep(0.005)
    time.sleep(window)
    if p.poll() is None:
        p.send_signal(signal.SIGKILL)
    p.wait()
    return p.returncode == -signal.SIGKILL and os.path.exists(ck)


def yield_onset(ref):
    """The time of the first frame of the uninterrupted run at which bonds have yielded (the
    plate is pulled at a constant velocity: from then on bonds yield in every step)."""
    with h5py.File(os.path.join(ref, "result.h5"), "r") as f:
        sp = np.abs(f["fields/plastic_stretch"][...]).max(axis=1)
        t = f["time"][...]
    return float(t[np.argmax(sp > 0)]) if (sp > 0).any() else None


def resumed_time(d):
    with open(os.path.join(d, "report.json")) as f:
        return json.load(f).get("checkpoint", {}).get("resumed_from", {}).get("time")


def killed_and_resumed(name, spec_path, ref, tmp, threads):
    out = os.path.join(tmp, "%s-kill-%d" % (name, threads))
    ck = os.path.join(out, "checkpoint.bin")
    # a random moment first; a run that ends before it is started again and killed sooner, so
    # that every scene is really interrupted (a resume that never happens would pass vacuously)
    # the plastic plate: after its bonds have begun to yield, so that the checkpoint it resumes
    # from is one written in a step in which bonds yielded (the plate is pulled at a constant
    # velocity: from the onset on, bonds yield in every step)
    min_t = yield_onset(ref) if name == "plastic" else None
    for window in (random.uniform(0.0, KILL_WINDOW), random.uniform(0.0, KILL_WINDOW / 8), 0.0):
        killed = kill_after_checkpoint(spec_path, out, threads, window, min_t)
        if killed:
            break
    check("%s, %d thread(s): the run was killed after a checkpoint" % (name, threads), killed)
    r = run(spec_path, out, threads, "--resume")
    check("%s, %d thread(s): resumed run exits 0" % (name, threads), r.returncode == 0, r.stderr)
    log = log_text(out)
    if killed:
        check("%s, %d thread(s): the log says it resumed" % (name, threads),
              "resumed from the checkpoint at step" in log)
        if "one load step" in name:
            check("%s, %d thread(s): resumed inside the relaxation" % (name, threads),
                  "inside its relaxation" in log and
                  report_checkpoint(out).get("resumed_from", {}).get("within_load_step") is True)
    if killed and name == "plastic":
        # the case a re-evaluation of the forces could not restore (the return map applied
        # again moves a yielded bond's plastic stretch by rounding): the checkpoint's saved
        # forces are used, and the result below must still be bitwise the uninterrupted one
        onset, t = yield_onset(ref), resumed_time(out)
        check("plastic, %d thread(s): resumed from a step in which bonds yield" % threads,
              onset is not None and t is not None and t >= onset,
              "resumed at t = %s s, bonds yield from t = %s s" % (t, onset))
    bad = same_result(ref, out)
    check("%s, %d thread(s): result.h5 bitwise the uninterrupted run's%s" %
          (name, threads, "" if killed else " (finished before the kill)"), not bad,
          "differ: %s" % bad)
    check("%s, %d thread(s): report numbers equal" % (name, threads),
          report_numbers(ref) == report_numbers(out))
    check("%s, %d thread(s): checkpoint and journal removed at the end" % (name, threads),
          not os.path.exists(ck) and not os.path.exists(os.path.join(out, ".frames.journal")))


def term_after_checkpoint(spec_path, out, window):
    """Starts a run and SIGTERMs it `window` seconds after its first checkpoint appears. Returns
    the exit status, or None when the run ended before the signal could be sent. A run that
    gets the signal after its last step finishes its work and exits 0, as it should."""
    shutil.rmtree(out, ignore_errors=True)
    p = subprocess.Popen([SOLVE, spec_path, "--out", out, "--quiet"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ck = os.path.join(out, "checkpoint.bin")
    while not os.path.exists(ck) and p.poll() is None:
        time.sleep(0.005)
    time.sleep(window)
    if p.poll() is not None:
        return None
    p.send_signal(signal.SIGTERM)
    p.wait()
    return p.returncode


def terminated_and_resumed(name, spec_path, ref, tmp):
    """SIGTERM (a drain): the run stops with exit 5 and keeps a checkpoint (a peridynamic run
    writes one where it stops); --resume gives the uninterrupted result. As with the kill, a run
    that ends before the signal stops it is started again and signalled sooner."""
    out = os.path.join(tmp, "%s-term" % name)
    ck = os.path.join(out, "checkpoint.bin")
    status = None
    for window in (random.uniform(0.0, KILL_WINDOW), random.uniform(0.0, KILL_WINDOW / 8), 0.0):
        status = term_after_checkpoint(spec_path, out, window)
        if status not in (None, 0):
            break
    check("%s, SIGTERM: exit 5 with a checkpoint kept" % name,
          status == 5 and os.path.exists(ck), "exit %s" % status)
    r = run(spec_path, out, 1, "--resume")
    check("%s, SIGTERM: resumed run exits 0" % name, r.returncode == 0, r.stderr)
    check("%s, SIGTERM: result bitwise the uninterrupted run's" % name,
          not same_result(ref, out), "differ: %s" % same_result(ref, out))


def refused(name, spec_path, ref, tmp, damage):
    """A checkpoint spoiled by damage(path) is refused and the run starts over."""
    out = os.path.join(tmp, "spoil-" + name)
    p = subprocess.Popen([SOLVE, spec_path, "--out", out, "--quiet"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ck = os.path.join(out, "checkpoint.bin")
    while not os.path.exists(ck) and p.poll() is None:
        time.sleep(0.005)
    p.send_signal(signal.SIGKILL)
    p.wait()
    damage(ck)
    r = run(spec_path, out, 1, "--resume")
    log = log_text(out)
    check("spoiled checkpoint (%s): refused with a log line" % name,
          "checkpoint not used" in log and "resumed from" not in log, log[-400:])
    check("spoiled checkpoint (%s): the run starts over and exits 0" % name, r.returncode == 0,
          r.stderr)
    check("spoiled checkpoint (%s): result bitwise the uninterrupted run's" % name,
          not same_result(ref, out))


def truncate(path):
    size = os.path.getsize(path)
    with open(path, "r+b") as f:
        f.truncate(size // 2)


def flip(path):
    size = os.path.getsize(path)
    with open(path, "r+b") as f:
        f.seek(size // 3)
        b = f.read(1)
        f.seek(size // 3)
        f.write(bytes([b[0] ^ 0x40]))


def main():
    if not os.access(SOLVE, os.X_OK):
        print("%s is not built" % SOLVE)
        sys.exit(77)
    random.seed(os.environ.get("VELUM_TEST_SEED", str(time.time())))
    with tempfile.TemporaryDirectory(prefix="velum-ckpt-") as tmp:
        for name, spec, thread_counts in scenes():
            path = os.path.join(tmp, name + ".json")
            with open(path, "w") as f:
                json.dump(spec, f)
            ref = os.path.join(tmp, name + "-ref")
            r = run(path, ref, 1)
            check("%s: uninterrupted run exits 0" % name, r.returncode == 0, r.stderr)
            for threads in thread_counts:
                killed_and_resumed(name, path, ref, tmp, threads)
            if name in ("elastic", "notched", "plastic", "membrane disk under pressure",
                        "membrane disk, one load step"):
                terminated_and_resumed(name, path, ref, tmp)
            if name == "elastic":
                refused("truncated", path, ref, tmp, truncate)
                refused("flipped byte", path, ref, tmp, flip)
                other = dict(spec, solver=dict(spec["solver"], end_time=1.5e-4))
                opath = os.path.join(tmp, "other.json")
                with open(opath, "w") as f:
                    json.dump(other, f)
                oout = os.path.join(tmp, "spoil-other spec")
                p = subprocess.Popen([SOLVE, opath, "--out", oout, "--quiet"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                while not os.path.exists(os.path.join(oout, "checkpoint.bin")) and p.poll() is None:
                    time.sleep(0.005)
                p.send_signal(signal.SIGKILL)
                p.wait()
                r = run(path, oout, 1, "--resume")
                log = log_text(oout)
                check("another spec's checkpoint: refused", "made from another spec" in log,
                      log[-300:])
                check("another spec's checkpoint: result bitwise the uninterrupted run's",
                      r.returncode == 0 and not same_result(ref, oout))
    if fails:
        print("%d check(s) failed" % len(fails))
        sys.exit(1)
    print("test_checkpoint_resume: all checks passed")


if __name__ == "__main__":
    main()
