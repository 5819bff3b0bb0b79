# SPDX-License-Identifier: MIT
"""test_plan_arrays.py: a scene allocates and writes only what its physics needs (issue 5, "Leave
out what a scene does not need"; design.md "Building only what a scene needs").

For each model, an isothermal elastic scene and the same scene with the physics added:
  - report.json `plan.arrays` (name -> bytes, a ledger kept where the arrays are allocated) has
    exactly the expected names: no thermal, history or damage array in the plain scene, and the
    added physics brings exactly its own arrays (so the check cannot pass by listing nothing);
  - `plan.terms` names the force terms used;
  - result.h5 holds exactly the expected set of datasets (none for absent physics);
  - peak memory (ru_maxrss of the solver process, from /usr/bin/time) of a large plain scene stays
    within baseline + FACTOR x plan.bytes, the baseline being the peak of a tiny scene of the same
    model (libraries, HDF5 and jansson). That shows the ledger is the memory: an array allocated
    but not listed, of the size of the bond arrays or of the grid, would break the bound.
    Factors: peridynamic 1.15 (measured 1.03: the ledger covers every array of size N or nb);
    membrane 1.5 (measured 1.3-1.4: the per-frame field buffers and the cell-output scratch,
    about 10 doubles per cell, are output scratch outside the solver's plan)."""
import json, os, subprocess, sys, tempfile

import h5py

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BUILD = os.environ.get("VELUM_BUILD", os.path.join(ROOT, "build"))
SOLVE = os.path.join(BUILD, "bin", "velum-solve")
TIME = "/usr/bin/time"  # Debian package "time"
# AddressSanitizer's redzones and quarantine make peak memory meaningless: under a sanitizer
# build (make check) the two memory checks are not made; everything else is
with open(SOLVE, "rb") as _f:
    SANITIZED = b"__asan_init" in _f.read()
fails = []


def check(what, ok, detail=""):
    print(("ok   " if ok else "FAIL ") + what + ("" if ok else ": " + detail))
    if not ok:
        fails.append(what)


def run(spec, tmp, name):
    """Runs velum-solve; returns report, dataset names and the child's peak RSS in bytes."""
    path = os.path.join(tmp, name + ".json")
    out = os.path.join(tmp, name)
    json.dump(spec, open(path, "w"))
    # /usr/bin/time measures the solver alone: a child forked from this Python process would
    # count Python's own resident pages (h5py, numpy) in its ru_maxrss before exec
    rss_file = out + ".rss"
    subprocess.run([TIME, "-f", "%M", "-o", rss_file, SOLVE, path, "--out", out, "--quiet"])
    rss = int(open(rss_file).read().split()[-1]) * 1024  # kilobytes
    r = json.load(open(os.path.join(out, "report.json")))
    names = set()
    h5p = os.path.join(out, "result.h5")
    if os.path.exists(h5p):
        with h5py.File(h5p, "r") as f:
            f.visititems(lambda n, o: names.add("/" + n) if isinstance(o, h5py.Dataset) else None)
    # /xdmf holds result.xdmf's per-frame views of these datasets (test_xdmf_paraview.py)
    names = {n for n in names if not n.startswith("/xdmf/")}
    return r, names, rss


MEM_BASE = {"position", "velocity", "residual", "mass", "gerschgorin_rows", "boundary_index",
            "stiffness_bound", "history", "grid",  # "history": the residual-sample buffer
            # directional DR masses (solver.masses default "directional"): mechanical, not thermal
            "normal_mass", "node_normal", "geometric_stiffness", "gerschgorin_rows_normal"}
MEM_DATA = {"/mesh/reference", "/mesh/cells", "/time", "/fields/position", "/fields/displacement",
            "/fields/state", "/fields/tension", "/fields/stretch", "/history"}
# bonds: neighbour index and length class per bond, 1/|xi| and beta per class (bond_length_classes);
# no per-bond length or partial area in any scene (bending reads them through the classes too)
PERI_BASE = {"reference", "area", "mass", "bond_offsets", "bond_neighbour", "bond_class",
             "bond_length_classes", "boundary_index", "position", "velocity", "force",
             "external_force_and_step", "output_scratch", "last_finite_state"}
PERI_DATA = {"/mesh/reference", "/mesh/area", "/time", "/fields/position", "/fields/displacement",
             "/fields/velocity", "/history"}
# the reactions a scene's boundaries and loads need (docs/results.md, "Reactions"): per boundary
# its force, moment and mean displacement, per load its total force, and the balance per frame
def reactions(n_bcs, n_loads):
    d = {"/reactions/balance"}
    for b in range(n_bcs):
        d |= {"/reactions/%d/%s" % (b, k) for k in ("force", "moment", "displacement")}
    return d | {"/reactions/loads/%d/force" % l for l in range(n_loads)}


def membrane(tmp):
    # isothermal SVK annulus under dead tractions, kinetic damping (closed-form width)
    plain = json.load(open(os.path.join(ROOT, "tests", "verification", "specs", "mem_lame.json")))
    plain["output"] = {"frames": 1}
    plain["geometry"]["cells"] = [16, 64]
    r, data, _ = run(plain, tmp, "mem_plain")
    arrays = set(r["plan"]["arrays"])
    check("membrane isothermal: plan arrays exactly the mechanical set (+ dead loads)",
          arrays == MEM_BASE | {"dead_loads"}, "got %s" % sorted(arrays))
    check("membrane isothermal: plan terms", r["plan"]["terms"] == ["internal_relaxed", "traction"],
          str(r["plan"]["terms"]))
    # two tractions, no held edge: their totals and the balance, no support forces
    mem_data = MEM_DATA | reactions(0, 2)
    check("membrane isothermal: datasets exactly the mechanical set", data == mem_data,
          "extra %s, missing %s" % (sorted(data - mem_data), sorted(mem_data - data)))
    check("membrane plan.bytes is the sum of its arrays",
          r["plan"]["bytes"] == sum(r["plan"]["arrays"].values()))
    # the same with heat and viscous damping: exactly their arrays and the temperature dataset
    hot = json.loads(json.dumps(plain))
    hot["material"]["expansion"] = 1e-4
    hot["temperature"] = {"type": "uniform", "value": 300.0}
    hot["solver"]["damping"] = "viscous"
    r, data, _ = run(hot, tmp, "mem_hot")
    added = set(r["plan"]["arrays"]) - arrays
    want = {"temperature", "temperature_target", "previous_residual", "load_step_start"}
    check("membrane heated, viscous: exactly the thermal and viscous arrays added", added == want,
          "added %s" % sorted(added))
    check("membrane heated: /fields/temperature written",
          data == mem_data | {"/fields/temperature"}, str(sorted(data ^ mem_data)))
    # peak memory against the plan
    tiny = json.loads(json.dumps(plain))
    tiny["geometry"]["cells"] = [1, 4]
    tiny["solver"]["max_steps"] = 20
    _, _, base = run(tiny, tmp, "mem_tiny")
    big = json.loads(json.dumps(plain))
    big["geometry"]["cells"] = [128, 512]
    big["solver"]["max_steps"] = 20
    r, _, rss = run(big, tmp, "mem_big")
    b = r["plan"]["bytes"]
    print("     membrane 128x512: plan %.1f MB, peak %.1f MB, baseline %.1f MB, (peak-base)/plan %.2f"
          % (b / 1e6, rss / 1e6, base / 1e6, (rss - base) / b))
    if SANITIZED:
        print("     (sanitizer build: the memory bound is not checked)")
    else:
        check("membrane peak memory within baseline + 1.5 x plan.bytes", rss <= base + 1.5 * b)


def peridynamic(tmp):
    plain = {"model": "peridynamic",
             "geometry": {"shape": "rectangle", "width": 0.05, "height": 0.05, "spacing": 0.001},
             "material": {"law": "bond_based", "young": 1e9, "density": 1000, "thickness": 1e-3},
             "boundary": [{"edge": "left", "type": "velocity", "value": [0.1, 0, 0]}],
             "solver": {"end_time": 2e-6}, "output": {"frames": 2}}
    r, data, _ = run(plain, tmp, "peri_plain")
    arrays = set(r["plan"]["arrays"])
    check("peridynamic elastic: plan arrays exactly the lattice, bonds and state", arrays == PERI_BASE,
          "extra %s, missing %s" % (sorted(arrays - PERI_BASE), sorted(PERI_BASE - arrays)))
    check("peridynamic elastic: plan terms and kernel",
          r["plan"]["terms"] == ["bond_elastic"] and r["plan"]["kernel"] == "elastic",
          "%s %s" % (r["plan"]["terms"], r["plan"]["kernel"]))
    peri_data = PERI_DATA | reactions(1, 0)  # the velocity edge's reaction
    check("peridynamic elastic: datasets exactly the mechanical set", data == peri_data,
          "extra %s, missing %s" % (sorted(data - peri_data), sorted(peri_data - data)))
    check("peridynamic plan.bytes is the sum of its arrays",
          r["plan"]["bytes"] == sum(r["plan"]["arrays"].values()))
    # fracture + viscoelastic + heat: exactly their arrays, damage and temperature datasets
    full = json.loads(json.dumps(plain))
    full["material"].update({"critical_stretch": 0.01, "expansion": 1e-5,
                             "viscoelastic": {"relaxed_fraction": 0.5, "relaxation_time": 1e-5}})
    full["temperature"] = {"type": "uniform", "value": 320.0}
    r, data, _ = run(full, tmp, "peri_full")
    added = set(r["plan"]["arrays"]) - arrays
    want = {"bond_alive", "viscous_history", "previous_position", "temperature"}
    check("peridynamic fracture+visco+heat: exactly their arrays added", added == want,
          "added %s" % sorted(added))
    want_d = peri_data | {"/fields/damage", "/fields/temperature"}
    check("peridynamic fracture+heat: damage and temperature written", data == want_d,
          str(sorted(data ^ want_d)))
    check("peridynamic fracture+visco+heat: plan terms",
          r["plan"]["terms"] == ["bond_viscoelastic", "fracture", "thermal_stretch"],
          str(r["plan"]["terms"]))
    tiny = json.loads(json.dumps(plain))
    tiny["geometry"]["spacing"] = 0.005
    _, _, base = run(tiny, tmp, "peri_tiny")
    big = json.loads(json.dumps(plain))
    big["geometry"].update({"width": 0.2, "height": 0.2, "spacing": 0.0005})
    big["output"] = {"frames": 1}
    r, _, rss = run(big, tmp, "peri_big")
    b = r["plan"]["bytes"]
    print("     peridynamic 160k nodes: plan %.1f MB, peak %.1f MB, baseline %.1f MB, "
          "(peak-base)/plan %.2f" % (b / 1e6, rss / 1e6, base / 1e6, (rss - base) / b))
    if SANITIZED:
        print("     (sanitizer build: the memory bound is not checked)")
    else:
        check("peridynamic peak memory within baseline + 1.15 x plan.bytes", rss <= base + 1.15 * b)


if not os.access(SOLVE, os.X_OK):
    print("velum-solve not built (%s)" % SOLVE)
    sys.exit(77)
if not os.access(TIME, os.X_OK):
    print("/usr/bin/time missing (Debian package time)")
    sys.exit(77)
with tempfile.TemporaryDirectory() as tmp:
    membrane(tmp)
    peridynamic(tmp)
sys.exit(1 if fails else 0)
