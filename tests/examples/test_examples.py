# SPDX-License-Identifier: MIT
"""Runs every example in config/examples/ through velum-solve and checks what a user gets:
exit 0, a converged/completed termination, result.h5 that h5dump and h5py read, finite values
in every float dataset and every float column of /history, /time strictly increasing, an XDMF that xmllint accepts, and report.json with a residual history.
Each example must finish in under a minute (the issue's promise) of CPU time: the machine that
runs the tests may be shared, so the child's CPU seconds (user + system, all threads) are what
is held to 60 s; wall time is printed."""
import json, os, resource, subprocess, sys, tempfile, glob, time
import h5py, numpy as np

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
build = os.environ.get("VELUM_BUILD", "build")
solve = os.path.join(root, build, "bin", "velum-solve")
failures = []
for spec in sorted(glob.glob(os.path.join(root, "config", "examples", "*.json"))):
    name = os.path.basename(spec)
    with tempfile.TemporaryDirectory() as out:
        t0 = time.time()
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        p = subprocess.run([solve, spec, "--out", out, "--quiet"], capture_output=True, text=True, timeout=600)
        dt = time.time() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
        if p.returncode != 0:
            failures.append(f"{name}: exit {p.returncode}: {p.stderr.strip()[-300:]}")
            continue
        if cpu > 60:
            failures.append(f"{name}: took {cpu:.1f} s of CPU (> 60 s)")
        rep = json.load(open(os.path.join(out, "report.json")))
        reason = rep["termination"]["reason"]
        if reason not in ("converged", "completed"):
            failures.append(f"{name}: termination {reason}")
        if len(rep.get("history", [])) < 20:
            failures.append(f"{name}: history has {len(rep.get('history', []))} samples (< 20)")
        h5 = os.path.join(out, "result.h5")
        if subprocess.run(["h5dump", "-H", h5], capture_output=True).returncode != 0:
            failures.append(f"{name}: h5dump cannot read result.h5")
        with h5py.File(h5, "r") as f:
            if f.attrs["format"] not in (b"velum-result", "velum-result"):
                failures.append(f"{name}: format attribute {f.attrs['format']!r}")
            checked = []
            def visit(path, obj):
                # every float dataset, and every float column of a table (/history)
                if not isinstance(obj, h5py.Dataset):
                    return
                a = obj[()]
                for col, c in ([(n, a[n]) for n in a.dtype.names] if a.dtype.names else [("", a)]):
                    if np.asarray(c).dtype.kind == "f":
                        checked.append(path)
                        if not np.all(np.isfinite(c)):
                            failures.append(f"{name}: non-finite values in {path}{'.' + col if col else ''}")
            f.visititems(visit)
            for need in ("time", "mesh/reference", "history"):
                if need not in checked:
                    failures.append(f"{name}: {need} missing from result.h5 or not checked")
            t = f["time"][()]
            if len(t) > 1 and not np.all(np.diff(t) > 0):
                failures.append(f"{name}: /time not strictly increasing: {t}")
        if rep.get("model") == "membrane":
            svg = os.path.join(out, "preview.svg")
            if not os.path.exists(svg):
                failures.append(f"{name}: no preview.svg")
            else:
                pv = subprocess.run(["xmllint", "--noout", svg], capture_output=True, text=True)
                if pv.returncode != 0 or "<polygon" not in open(svg).read():
                    failures.append(f"{name}: preview.svg is not a drawn SVG: {pv.stderr.strip()}")
        xm = subprocess.run(["xmllint", "--noout", os.path.join(out, "result.xdmf")], capture_output=True, text=True)
        if xm.returncode != 0:
            failures.append(f"{name}: xmllint: {xm.stderr.strip()}")
        print(f"{name}: {reason}, {rep.get('steps')} steps, {dt:.2f} s wall, {cpu:.2f} s CPU, states {rep.get('states')}")
if failures:
    print("\n".join(failures))
    sys.exit(1)
