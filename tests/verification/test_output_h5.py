# SPDX-License-Identifier: MIT
"""test_output_h5.py: result.h5 / result.xdmf as outside tools see them (docs/results.md).

The C writer (solver/output) writes two sample results through `test_output --write-sample DIR`
(tests/unit/test_output.c): a membrane (quads, per-frame positions, int8 state, 2-component
tension, constant temperature, history) and a peridynamic node cloud (Polyvertex, reference XY
geometry, damage, velocity, nodal area, empty history). This test then reads them with h5py and
h5dump and checks the layout, and checks result.xdmf with `xmllint --noout` and by resolving every
HDF5 reference it makes: the dataset must exist with exactly the shape, number type and precision
the XDMF claims, every HyperSlab must lie inside its dataset, and each attribute, geometry and
topology must hold as many values as the grid needs.

Values written by the sample are recomputed here with the same IEEE double operations, so they
compare exactly; the one tolerance (position - reference vs displacement) is explained where used.

Run with /usr/bin/python3 (Debian's, with h5py and numpy). Exit 0 pass, 77 skip, 1 fail.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HISTORY = ("step", "time", "wall_seconds", "residual", "kinetic_energy", "strain_energy",
           "external_work", "dt")

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def skip(reason):
    print(reason)
    sys.exit(77)


try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    skip("h5py/numpy not available to %s: %s" % (sys.executable, e))
for tool in ("h5dump", "xmllint"):
    if shutil.which(tool) is None:
        skip("%s not installed (Debian packages hdf5-tools, libxml2-utils)" % tool)


def driver(tmp):
    """The sample writer: the unit-test binary from the build, else compiled here."""
    build = os.environ.get("VELUM_BUILD", "build")
    exe = os.path.join(ROOT, build, "tests", "test_output")
    if os.access(exe, os.X_OK):
        return exe
    exe = os.path.join(tmp, "test_output")
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "hdf5", "jansson"],
                           capture_output=True, text=True, check=True).stdout.split()
    srcs = [os.path.join(ROOT, "tests/unit/test_output.c")]
    for mod in ("output", "util"):
        d = os.path.join(ROOT, "solver", mod)
        srcs += [os.path.join(d, f) for f in sorted(os.listdir(d)) if f.endswith(".c")]
    cmd = ["cc", "-std=c11", "-D_POSIX_C_SOURCE=200809L", "-D_DEFAULT_SOURCE", "-O1",
           "-I" + os.path.join(ROOT, "include"), "-I" + os.path.join(ROOT, "tests/unit"),
           "-o", exe] + srcs + flags + ["-lm"]
    subprocess.run(cmd, check=True)
    return exe


# ---- HDF5 layout --------------------------------------------------------------------------

def check_attrs(f, model):
    a = f.attrs
    check(a.get("format") == "velum-result", "format attribute is the str 'velum-result'")
    fv = a.get("format_version")
    check(isinstance(fv, (int, np.integer)) and int(fv) == 1, "format_version is the integer 1")
    check(a.get("model") == model, "model attribute is %r" % model)


def check_membrane_h5(path):
    N, M, F = 12, 6, 3
    with h5py.File(path, "r") as f:
        check_attrs(f, "membrane")
        spec = json.loads(f.attrs["spec"])
        check(spec == {"name": "sheet \u00e9t\u00e9 \u2713", "model": "membrane"},
              "spec attribute is the JSON text, UTF-8 intact")
        check(f.attrs["job_id"] == "job-0001", "job_id attribute")
        check(isinstance(f.attrs["velum_version"], str), "velum_version is a string")
        shapes = {"/mesh/reference": ((N, 2), "<f8"), "/mesh/cells": ((M, 4), "<i4"),
                  "/time": ((F,), "<f8"), "/fields/position": ((F, N, 3), "<f8"),
                  "/fields/displacement": ((F, N, 3), "<f8"), "/fields/state": ((F, M), "|i1"),
                  "/fields/tension": ((F, M, 2), "<f8"), "/fields/temperature": ((N,), "<f8")}
        for p, (shape, dt) in shapes.items():
            check(p in f, "%s exists" % p)
            if p in f:
                d = f[p]
                check(d.shape == shape, "%s shape %s == %s" % (p, d.shape, shape))
                check(d.dtype.str == dt, "%s dtype %s == %s" % (p, d.dtype.str, dt))
        for p in ("/fields/position", "/fields/state", "/fields/tension"):
            d = f[p]
            check(d.chunks == (1,) + d.shape[1:], "%s chunked one frame per chunk" % p)
            check(d.compression is None, "%s uncompressed" % p)
        check(f["/mesh/reference"].chunks is None, "/mesh/reference contiguous")

        # Values, recomputed with the sample's own formulas (same double operations: exact).
        ref = f["/mesh/reference"][...]
        want = np.array([[0.5 * i, 0.25 * j] for j in range(3) for i in range(4)])
        check(np.array_equal(ref, want), "reference coordinates")
        cells = f["/mesh/cells"][...]
        check(cells[0].tolist() == [0, 1, 5, 4] and cells[5].tolist() == [6, 7, 11, 10],
              "cells are counter-clockwise node indices")
        check(f["/time"][...].tolist() == [0.0, 0.5, 1.0], "frame times")
        state = f["/fields/state"][...]
        check(all(state[k, m] == (k + m) % 3 for k in range(F) for m in range(M)),
              "state frames 0 taut / 1 wrinkled / 2 slack")
        pos = f["/fields/position"][...]  # reading frames: f["/fields/position"][k] is N x 3
        disp = f["/fields/displacement"][...]
        # pos = ref + u was rounded once when written; |values| <= 3, so pos - ref recovers u to
        # within a few ulps of 3 (4 * 2.2e-16 * 3 < 3e-15).
        check(np.max(np.abs(pos[:, :, :2] - ref[None] - disp[:, :, :2])) < 3e-15,
              "position - reference == displacement (xy)")
        check(np.array_equal(pos[:, :, 2], disp[:, :, 2]), "z of position == z displacement")
        check(np.array_equal(pos[1][5], f["/fields/position"][1, 5, :]), "frame hyperslab read")
        ten = f["/fields/tension"][...]
        check(np.all(ten[:, :, 0] >= ten[:, :, 1]), "principal tensions larger first")

        h = f["/history"]
        check(h.dtype.names == HISTORY, "history members %s" % (h.dtype.names,))
        check(all(h.dtype[n].str == "<f8" for n in HISTORY), "history members are float64")
        check(h.shape == (5,), "history has 5 rows")
        check(h["step"].tolist() == [0.0, 100.0, 200.0, 300.0, 400.0], "history step column")
        check(h["residual"].tolist() == [10.0 ** -r for r in range(5)], "history residual")
        check(h[2]["strain_energy"] == 4.0, "history row access")


def check_peri_h5(path):
    N, F = 7, 3
    with h5py.File(path, "r") as f:
        check_attrs(f, "peridynamic")
        check(f["/mesh/reference"].shape == (N, 2), "peri reference N x 2")
        check(f["/mesh/area"].shape == (N,), "peri area N")
        check(f["/fields/damage"].shape == (F, N), "peri damage F x N")
        check(f["/fields/velocity"].shape == (F, N, 3), "peri velocity F x N x 3")
        check("/mesh/cells" not in f, "no cells in a node cloud")
        check("/fields/state" not in f, "no membrane datasets in a peridynamic result")
        h = f["/history"]
        check(h.shape == (0,) and h.dtype.names == HISTORY, "empty history keeps its columns")
        d = f["/fields/damage"][...]
        check(np.all((d >= 0) & (d <= 1)), "damage within [0, 1]")


def check_h5dump(path):
    r = subprocess.run(["h5dump", "-A", path], capture_output=True, text=True)
    check(r.returncode == 0, "h5dump -A exits 0 (%s)" % r.stderr.strip())
    out = r.stdout
    check('ATTRIBUTE "format"' in out and '"velum-result"' in out,
          "h5dump prints the format attribute as text")
    check("H5T_CSET_UTF8" in out, "string attributes are UTF-8")
    i = out.find('ATTRIBUTE "format_version"')
    check(i >= 0 and "H5T_STD_I64LE" in out[i:i + 300] and "(0): 1" in out[i:i + 300],
          "h5dump prints format_version as the integer 1")
    r = subprocess.run(["h5dump", "-H", "-d", "/history", path], capture_output=True, text=True)
    check(r.returncode == 0, "h5dump -H -d /history exits 0")
    for n in HISTORY:
        check('H5T_IEEE_F64LE "%s";' % n in r.stdout, "h5dump shows history member %s" % n)


# ---- XDMF -----------------------------------------------------------------------------------

NUMTYPE = {("f", 8): ("Float", "8"), ("f", 4): ("Float", "4"), ("i", 4): ("Int", "4"),
           ("i", 1): ("Char", "1"), ("i", 8): ("Int", "8"), ("u", 4): ("UInt", "4")}


def dims_of(elem):
    return tuple(int(v) for v in elem.get("Dimensions").split())


def resolve(item, xdir, h5):
    """Checks a DataItem against result.h5; returns the shape of the values it yields."""
    if item.get("ItemType") == "HyperSlab":
        sel, src = list(item)
        src_shape = resolve(src, xdir, h5)
        rank = len(src_shape)
        check(dims_of(sel) == (3, rank), "hyperslab selection is 3 x rank")
        v = [int(x) for x in sel.text.split()]
        start, stride, count = v[:rank], v[rank:2 * rank], v[2 * rank:]
        for i in range(rank):
            last = start[i] + stride[i] * (count[i] - 1)
            check(0 <= start[i] and last < src_shape[i],
                  "hyperslab inside its dataset (dim %d: start %d count %d of %d)"
                  % (i, start[i], count[i], src_shape[i]))
        check(dims_of(item) == tuple(count), "hyperslab Dimensions == its count")
        return tuple(count)
    check(item.get("Format") == "HDF", "data comes from HDF5")
    fname, _, dpath = item.text.strip().partition(":")
    check(fname == "result.h5", "DataItem points at result.h5 (relative)")
    check(os.path.exists(os.path.join(xdir, fname)), "%s exists beside the XDMF" % fname)
    check(dpath in h5, "XDMF references %s, which exists" % dpath)
    if dpath not in h5:
        return dims_of(item)
    d = h5[dpath]
    check(dims_of(item) == d.shape, "%s: XDMF Dimensions %s == shape %s"
          % (dpath, dims_of(item), d.shape))
    want = NUMTYPE.get((d.dtype.kind, d.dtype.itemsize))
    check((item.get("NumberType"), item.get("Precision")) == want,
          "%s: NumberType/Precision %s/%s match dtype %s"
          % (dpath, item.get("NumberType"), item.get("Precision"), d.dtype))
    return d.shape


def count(shape):
    n = 1
    for s in shape:
        n *= s
    return n


def check_xdmf(xdir, nodes, cells, topo):
    x = os.path.join(xdir, "result.xdmf")
    r = subprocess.run(["xmllint", "--noout", x], capture_output=True, text=True)
    check(r.returncode == 0 and r.stderr == "", "xmllint --noout %s: %s" % (x, r.stderr.strip()))
    root = ET.parse(x).getroot()
    check(root.tag == "Xdmf" and root.get("Version") == "3.0", "<Xdmf Version=\"3.0\">")
    with h5py.File(os.path.join(xdir, "result.h5"), "r") as h5:
        times = h5["/time"][...].tolist()
        coll = root.find("Domain/Grid")
        check(coll.get("GridType") == "Collection" and coll.get("CollectionType") == "Temporal",
              "a temporal collection")
        grids = coll.findall("Grid")
        check(len(grids) == len(times), "one grid per frame")
        for k, g in enumerate(grids):
            check(float(g.find("Time").get("Value")) == times[k], "frame %d Time == /time" % k)
            t = g.find("Topology")
            check(t.get("TopologyType") == topo, "topology %s" % topo)
            if topo == "Polyvertex":
                check(int(t.get("NumberOfElements")) == nodes, "one vertex per node")
            else:
                check(int(t.get("NumberOfElements")) == cells, "NumberOfElements == cells")
                shape = resolve(t.find("DataItem"), xdir, h5)
                check(shape == (cells, 4 if topo == "Quadrilateral" else 3), "connectivity")
            geo = g.find("Geometry")
            gshape = resolve(geo.find("DataItem"), xdir, h5)
            per_node = {"XYZ": 3, "XY": 2}[geo.get("GeometryType")]
            check(count(gshape) == nodes * per_node, "geometry has %d x %d values" % (nodes,
                                                                                   per_node))
            for a in g.findall("Attribute"):
                ashape = resolve(a.find("DataItem"), xdir, h5)
                where = nodes if a.get("Center") == "Node" else cells
                comps = {"Scalar": 1, "Vector": 3}[a.get("AttributeType")]
                check(count(ashape) == where * comps, "attribute %s has %d x %d values"
                      % (a.get("Name"), where, comps))
        return [a.get("Name") for a in grids[0].findall("Attribute")]


def main():
    tmp = tempfile.mkdtemp(prefix="velum-output-h5-")
    try:
        exe = driver(tmp)
        r = subprocess.run([exe, "--write-sample", tmp], capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stdout, r.stderr)
        check(r.returncode == 0, "sample writer ran")
        mem, peri = os.path.join(tmp, "membrane"), os.path.join(tmp, "peri")
        for d in (mem, peri):
            check(not [n for n in os.listdir(d) if n.startswith(".")],
                  "no temporaries left in %s" % d)
        check_membrane_h5(os.path.join(mem, "result.h5"))
        check_peri_h5(os.path.join(peri, "result.h5"))
        check_h5dump(os.path.join(mem, "result.h5"))
        names = check_xdmf(mem, 12, 6, "Quadrilateral")
        check(names == ["displacement", "state", "tension_1", "tension_2", "temperature"],
              "membrane attributes: 2-component tension as tension_1, tension_2 (%s)" % names)
        names = check_xdmf(peri, 7, 0, "Polyvertex")
        check(names == ["damage", "velocity", "area"], "peridynamic attributes (%s)" % names)
        with open(os.path.join(mem, "report.json"), encoding="utf-8") as fh:
            rep = json.load(fh)
        check(rep["termination"]["reason"] == "converged", "report.json reads back")
        with open(os.path.join(mem, "log.txt"), encoding="utf-8") as fh:
            lines = fh.read().splitlines()
        check(len(lines) == 1 and lines[0].startswith("[") and lines[0][10:14] == " s] "
              and lines[0].endswith("sample written"), "log.txt line format: %s" % lines)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if failures:
        print("%d checks failed" % len(failures))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
