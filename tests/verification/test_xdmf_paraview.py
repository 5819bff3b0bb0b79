#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""result.xdmf of every example opens in ParaView with each of its XDMF readers (issue 23).

For every spec in config/examples, and three scenes of its own that write every field (a heated,
inflated membrane annulus; a notched, plastic, heated peridynamic plate; a membrane that writes no
positions, so its geometry is the reference XY), this test runs velum-solve and then:

- here (h5py): `xmllint --noout --valid` against Xdmf.dtd, a DTD of the XDMF 3 model written
  below from the XDMF specification (the name the file's DOCTYPE gives); every per-frame item of
  result.xdmf names a view /xdmf/frame_K/NAME that is an HDF5 virtual dataset mapped onto frame K
  (and for NAME_1/NAME_2 the component) of the contract's F x ... dataset in the same file, and
  that dataset is still there with its contract shape;
- in ParaView: `xvfb-run -a -s "... -noreset" pvbatch tests/verification/xdmf_pvcheck.py` (see
  XVFB_ARGS) opens each result.xdmf
  with Xdmf3ReaderS, Xdmf3ReaderT and XDMFReader and compares every time step with result.h5
  (time values, points, cells, every array by name and value), checks that no reader printed an
  error or warning, applies Warp By Vector where no positions were written, renders the last
  frame, which must not be blank, and runs the Python example of docs/results.md. Its output
  (what each reader read) is printed here.

Big examples are run smaller, from a modified copy of the spec in a temporary folder (what the
XDMF must describe does not depend on the size): membrane grids are halved along their longer
side down to at most MEM_CELLS_MAX cells, peridynamic spacings doubled until the plate has at
most PERI_NODES_MAX nodes; everything else (frames, fields, end time) is the example's own.

    /usr/bin/python3 tests/verification/test_xdmf_paraview.py [--screenshot FILE]

--screenshot FILE also writes the picture of docs/results.md (SCREENSHOT_CASE at its full size,
coloured by state): `--screenshot docs/img/paraview_state.png` regenerates it.

Exit 0 pass, 1 fail, 77 skip (a tool missing; under CI=true a missing tool is a failure).
pvbatch that does not start, crashes or prints anything unexpected is a failure.
"""
import concurrent.futures
import glob
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("VELUM_BUILD", "build")
SOLVE = os.path.join(ROOT, BUILD, "bin", "velum-solve")
PVCHECK = os.path.join(ROOT, "tests", "verification", "xdmf_pvcheck.py")
MEM_CELLS_MAX = 256
PERI_NODES_MAX = 3000
SCREENSHOT_CASE = "twisted_annulus"
PV_TIMEOUT = 300  # seconds for all cases in one pvbatch (about 30 s on 2 cores)
FAILS = []


def skip(reason):
    """A missing tool: a skip, except under CI=true where nothing may skip."""
    print(reason)
    sys.exit(1 if os.environ.get("CI") == "true" else 77)


try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    skip("h5py/numpy not available: %s" % e)
if not os.access(SOLVE, os.X_OK):
    skip("velum-solve is not built (%s)" % SOLVE)
for tool, pkg in (("xmllint", "libxml2-utils"), ("pvbatch", "paraview, python3-paraview"),
                  ("xvfb-run", "xvfb")):
    if shutil.which(tool) is None:
        skip("%s not installed (Debian packages: %s; config/packages/test.txt)" % (tool, pkg))


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        FAILS.append(what)
    return cond


# The XDMF 3 model as a DTD: elements and attribute enumerations of the specification.
XDMF_DTD = """<!-- XDMF 3 (xdmf.org, XDMF Model and Format), the heavy-data-in-HDF5 subset -->
<!ELEMENT Xdmf (Information*, Domain+)>
<!ATTLIST Xdmf Version CDATA #REQUIRED
               xmlns:xi CDATA #IMPLIED>
<!ELEMENT Information (#PCDATA | Information)*>
<!ATTLIST Information Name CDATA #IMPLIED Value CDATA #IMPLIED>
<!ELEMENT Domain (Information | DataItem | Grid)*>
<!ATTLIST Domain Name CDATA #IMPLIED>
<!ELEMENT Grid (Information | Time | Grid | Topology | Geometry | Attribute | DataItem)*>
<!ATTLIST Grid Name CDATA #IMPLIED
               GridType (Uniform | Collection | Tree | Subset) "Uniform"
               CollectionType (Spatial | Temporal) "Spatial"
               Section (DataItem | All) "All">
<!ELEMENT Time (DataItem*)>
<!ATTLIST Time TimeType (Single | HyperSlab | List | Range) "Single"
               Value CDATA #IMPLIED>
<!ELEMENT Topology (DataItem*)>
<!ATTLIST Topology Name CDATA #IMPLIED
               TopologyType (Polyvertex | Polyline | Polygon | Triangle | Quadrilateral |
                             Tetrahedron | Pyramid | Wedge | Hexahedron | Edge_3 | Triangle_6 |
                             Quadrilateral_8 | Tetrahedron_10 | Pyramid_13 | Wedge_15 |
                             Hexahedron_20 | Mixed | 2DSMesh | 2DRectMesh | 2DCoRectMesh |
                             3DSMesh | 3DRectMesh | 3DCoRectMesh) #REQUIRED
               NumberOfElements CDATA #IMPLIED
               NodesPerElement CDATA #IMPLIED
               Dimensions CDATA #IMPLIED
               Order CDATA #IMPLIED
               BaseOffset CDATA "0">
<!ELEMENT Geometry (DataItem+)>
<!ATTLIST Geometry Name CDATA #IMPLIED
               GeometryType (XYZ | XY | X_Y_Z | VxVyVz | Origin_DxDyDz | Origin_DxDy) "XYZ">
<!ELEMENT Attribute (Information | DataItem)*>
<!ATTLIST Attribute Name CDATA #REQUIRED
               AttributeType (Scalar | Vector | Tensor | Tensor6 | Matrix | GlobalID) "Scalar"
               Center (Node | Cell | Grid | Face | Edge) "Node">
<!ELEMENT DataItem (#PCDATA | DataItem)*>
<!ATTLIST DataItem Name CDATA #IMPLIED
               ItemType (Uniform | Collection | Tree | HyperSlab | Coordinates | Function) "Uniform"
               Type (Uniform | Collection | Tree | HyperSlab | Coordinates | Function) #IMPLIED
               Dimensions CDATA #REQUIRED
               NumberType (Float | Int | UInt | Char | UChar) "Float"
               Precision (1 | 2 | 4 | 8) "4"
               Format (XML | HDF | Binary) "XML"
               Endian (Native | Big | Little) "Native"
               Function CDATA #IMPLIED
               Reference CDATA #IMPLIED>
"""

# Three scenes: every membrane field (temperature too), every peridynamic field (notch,
# fracture, plasticity, temperature), and a membrane without positions (reference XY geometry).
SCENES = {
    "membrane": {
        "name": "xdmf check: heated inflated annulus", "model": "membrane",
        "geometry": {"shape": "annulus", "inner_radius": 0.1, "outer_radius": 0.3,
                     "cells": [4, 24]},
        "material": {"law": "neo_hookean", "shear_modulus": 1e5, "thickness": 1e-3,
                     "expansion": 1e-4},
        "temperature": {"type": "radial", "inner": 330, "outer": 300},
        "loads": [{"type": "pressure", "value": 500}],
        "boundary": [{"edge": "outer", "type": "fixed"}, {"edge": "inner", "type": "fixed"}],
        "solver": {"tolerance": 1e-7, "load_steps": 2},
        "output": {"fields": ["position", "displacement", "state", "tension", "stretch",
                              "temperature"], "frames": 3}},
    "peridynamic": {
        "name": "xdmf check: notched plastic plate", "model": "peridynamic",
        "geometry": {"shape": "rectangle", "width": 0.02, "height": 0.02, "spacing": 0.0005,
                     "notches": [{"from": [0.0, 0.01], "to": [0.005, 0.01]}]},
        "material": {"law": "bond_based", "young": 2e9, "density": 1200, "thickness": 1e-4,
                     "critical_stretch": 0.02, "expansion": 1e-5,
                     "plastic": {"yield_stretch": 0.005, "hardening": 0.1}},
        "temperature": {"type": "uniform", "value": 310},
        "boundary": [{"edge": "bottom", "type": "velocity", "value": [0, -2.0, 0], "depth": 0.001},
                     {"edge": "top", "type": "velocity", "value": [0, 2.0, 0], "depth": 0.001}],
        "solver": {"method": "velocity_verlet", "end_time": 4e-5},
        "output": {"fields": ["position", "displacement", "velocity", "damage", "temperature",
                              "plastic_stretch"], "frames": 3}},
    "membrane-reference-geometry": {
        "name": "xdmf check: disk without positions", "model": "membrane",
        "geometry": {"shape": "disk", "radius": 0.05, "cells": [4, 16]},
        "material": {"law": "neo_hookean", "shear_modulus": 1e5, "thickness": 1e-3},
        "loads": [{"type": "pressure", "value": 200}],
        "boundary": [{"edge": "outer", "type": "fixed"}],
        "solver": {"tolerance": 1e-7},
        "output": {"fields": ["displacement", "state"], "frames": 2}},
}



# ---- the cases ------------------------------------------------------------------------------

def shrink(spec):
    """A copy of spec small enough for this test (see the module text); None if it already is."""
    s = json.loads(json.dumps(spec))
    g = s["geometry"]
    changed = False
    if s["model"] == "membrane" and g["shape"] == "region":
        # a region's mesh: cells of about size^2 over the sheet, coarsened by doubling the size
        area = sheet_area_bound(g)
        while area / g["size"] ** 2 > MEM_CELLS_MAX:
            g["size"] *= 2
            for f in g.get("refine", []):
                f["size"] *= 2
            changed = True
    elif s["model"] == "membrane":
        cells = g["cells"]
        while cells[0] * cells[1] > MEM_CELLS_MAX and max(cells) >= 8:
            i = 0 if cells[0] >= cells[1] else 1
            cells[i] //= 2
            changed = True
    else:
        area = sheet_area_bound(g)
        while area / g["spacing"] ** 2 > PERI_NODES_MAX:
            g["spacing"] *= 2
            changed = True
    return s if changed else None


def sheet_area_bound(g):
    """An upper bound of the sheet's area (m^2): the rectangle, the disk, or a region's outline's
    bounding box widened by its arcs' radii (enough to size the lattice below)."""
    if g["shape"] == "rectangle":
        return g["width"] * g["height"]
    if g["shape"] != "region":
        return math.pi * g["radius"] ** 2
    xs, ys = [], []
    for seg in g["outline"]:
        r = 0.0
        if seg.get("type") == "arc":
            r = math.dist(seg["center"], seg["to"])
        xs += [seg["to"][0] - r, seg["to"][0] + r]
        ys += [seg["to"][1] - r, seg["to"][1] + r]
    return (max(xs) - min(xs)) * (max(ys) - min(ys))


def cases(tmp, screenshot):
    """(name, spec path) of every example (shrunk where big) and of the test's own scenes."""
    out = []
    for path in sorted(glob.glob(os.path.join(ROOT, "config", "examples", "*.json"))):
        name = os.path.splitext(os.path.basename(path))[0]
        with open(path) as f:
            small = shrink(json.load(f))
        if small is not None and not (screenshot and name == SCREENSHOT_CASE):
            path = os.path.join(tmp, name + ".json")
            with open(path, "w") as f:
                json.dump(small, f)
        out.append((name, path))
    for name, spec in SCENES.items():
        path = os.path.join(tmp, name + ".json")
        with open(path, "w") as f:
            json.dump(spec, f)
        out.append((name, path))
    return out


def solve(tmp, name, path):
    out = os.path.join(tmp, name)
    t0 = time.time()
    r = subprocess.run([SOLVE, path, "--out", out, "--quiet", "--threads", "1"],
                       capture_output=True, text=True, timeout=600)
    return name, out, r, time.time() - t0


# ---- result.xdmf and its views, without ParaView ----------------------------------------------

def views_check(name, out):
    """xmllint against the DTD; every HDF item a contract dataset or a view of one frame of one."""
    xpath = os.path.join(out, "result.xdmf")
    with open(os.path.join(out, "Xdmf.dtd"), "w") as f:
        f.write(XDMF_DTD)
    r = subprocess.run(["xmllint", "--noout", "--valid", xpath], capture_output=True, text=True)
    check(r.returncode == 0 and r.stderr == "", "%s: xmllint --valid against the XDMF 3 DTD %s"
          % (name, r.stderr.strip()[:600]))
    import xml.etree.ElementTree as ET
    grids = ET.parse(xpath).getroot().findall("Domain/Grid/Grid")
    bad, views = [], 0
    with h5py.File(os.path.join(out, "result.h5"), "r") as h5:
        frames = h5["/time"].shape[0]
        for k, g in enumerate(grids):
            for item in g.iter("DataItem"):
                fname, _, path = item.text.strip().partition(":")
                ds = h5.get(path) if fname == "result.h5" else None
                dims = tuple(int(v) for v in item.get("Dimensions").split())
                if ds is None or ds.shape != dims:
                    bad.append("%s (%s)" % (item.text.strip(),
                                            "missing" if ds is None else ds.shape))
                    continue
                if not path.startswith("/xdmf/frame_"):
                    continue
                views += 1
                why = view_problem(h5, ds, path, k, frames)
                if why:
                    bad.append("%s: %s" % (path, why))
    check(len(grids) == frames and not bad, "%s: %d grids for %d frames; every item names a "
          "dataset of its Dimensions, every one of the %d per-frame items a view of its frame%s"
          % (name, len(grids), frames, views, "" if not bad else ": " + "; ".join(bad[:5])))


def view_problem(h5, ds, path, k, frames):
    """Why the view at path is not frame k (component c for NAME_c) of /fields/NAME, or ''."""
    if not path.startswith("/xdmf/frame_%d/" % k):
        return "named in frame %d's grid" % k
    if not ds.is_virtual or len(ds.virtual_sources()) != 1:
        return "not a virtual dataset with one source"
    vs = ds.virtual_sources()[0]
    leaf = path.rsplit("/", 1)[1]
    base, comp = leaf, None
    if vs.dset_name != "/fields/" + leaf and leaf[-2:] in ("_1", "_2"):
        base, comp = leaf[:-2], int(leaf[-1]) - 1
    src = h5.get("/fields/" + base)
    if vs.file_name != "." or vs.dset_name != "/fields/" + base or src is None:
        return "source %s in %s" % (vs.dset_name, vs.file_name)
    lo, hi = vs.src_space.get_select_bounds()
    want_lo = (k,) + (0,) * (src.ndim - 1)
    want_hi = (k,) + tuple(n - 1 for n in src.shape[1:])
    if comp is not None:
        want_lo, want_hi = want_lo[:-1] + (comp,), want_hi[:-1] + (comp,)
    if src.shape[0] != frames or (lo, hi) != (want_lo, want_hi):
        return "selects %s..%s of %s %s" % (lo, hi, src.name, src.shape)
    if not np.array_equal(ds[...], src[k] if comp is None else src[k][..., comp]):
        return "reads other values than its frame"
    return ""


# ---- ParaView ---------------------------------------------------------------------------------

# what xdmf_pvcheck.py prints: its checks, the reader lines, a header per case, its summary
EXPECTED = re.compile(r"(ok   |FAIL |  |ParaView |all checks passed$|\d+ check\(s\) failed$)")


# -noreset: an X server resets when its last client disconnects and drops the connections that
# arrive meanwhile; pvbatch opens and closes displays as it goes, and without it about one
# XOpenDisplay in 20 failed here ("bad X server connection", pvbatch aborts). -n: -a takes the
# first free display from that number on, and two xvfb-run -a started at the same moment from the
# default :99 can take the same one, so each run starts from its own.
XVFB_ARGS = "-screen 0 1280x1024x24 -noreset"


def paraview(dirs, tmp, screenshot):
    cmd = ["xvfb-run", "-a", "-n", str(100 + os.getpid() % 5000), "-s", XVFB_ARGS, "-e",
           os.path.join(tmp, "xvfb.log"), "pvbatch", PVCHECK, "--png", os.path.join(tmp, "png"),
           "--doc", os.path.join(ROOT, "docs", "results.md")]
    if screenshot:
        cmd += ["--screenshot", os.path.abspath(screenshot), "--screenshot-case", SCREENSHOT_CASE]
    t0 = time.time()
    try:
        # unbuffered Python in pvbatch: xdmf_pvcheck.py moves fd 1 and 2 around each reader to
        # catch what it says, and its own lines must be out before (a clean environment, as on a
        # fresh machine, would leave them buffered into the next capture)
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        r = subprocess.run(cmd + dirs, capture_output=True, text=True, timeout=PV_TIMEOUT,
                           env=env)
    except subprocess.TimeoutExpired:
        check(False, "pvbatch finished within %d s" % PV_TIMEOUT)
        return
    text = r.stdout + r.stderr
    print(text, end="")
    if r.returncode != 0 and os.path.exists(os.path.join(tmp, "xvfb.log")):
        with open(os.path.join(tmp, "xvfb.log"), errors="replace") as f:
            print("Xvfb said:", f.read()[-2000:])
    names = {os.path.basename(d) for d in dirs}
    stray = [ln for ln in text.splitlines()
             if ln and not EXPECTED.match(ln) and ln.split(":", 1)[0] not in names]
    check(r.returncode == 0 and "all checks passed" in r.stdout,
          "xvfb-run -a pvbatch xdmf_pvcheck.py: exit %d in %.1f s"
          % (r.returncode, time.time() - t0))
    check(not stray, "pvbatch printed nothing but its checks%s"
          % ("" if not stray else ": " + " | ".join(stray[:10])))


def main():
    screenshot = None
    if len(sys.argv) == 3 and sys.argv[1] == "--screenshot":
        screenshot = sys.argv[2]
    elif len(sys.argv) != 1:
        print(__doc__)
        return 2
    tmp = tempfile.mkdtemp(prefix="velum-xdmf-")
    try:
        t0 = time.time()
        todo = cases(tmp, screenshot)
        dirs = []
        with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
            for name, out, r, dt in pool.map(lambda c: solve(tmp, *c), todo):
                if check(r.returncode == 0, "%s: velum-solve exit 0 in %.1f s %s"
                         % (name, dt, r.stderr.strip()[-300:])):
                    views_check(name, out)
                    dirs.append(out)
        print("solved %d cases in %.1f s" % (len(todo), time.time() - t0))
        if dirs:
            paraview(dirs, tmp, screenshot)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
