#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""result.xdmf of real solver output opens in ParaView (issue 9).

ParaView's XDMF readers need three things of result.xdmf: an XML document of the XDMF model
(element names, nesting, attribute values), HDF DataItems that name datasets which exist in the
result.h5 next to it with exactly the Dimensions and number type stated, and HyperSlabs that lie
inside those datasets and select what the enclosing item says. A reader given less either
refuses the file or, worse, reads the wrong bytes. This test runs velum-solve on three small
scenes (a heated, inflated membrane with every membrane field; a notched, plastic, heated
peridynamic plate with every peridynamic field; a membrane that writes no positions, so its
geometry is the reference XY) and for each result.xdmf:

- `xmllint --noout` (well-formed) and `xmllint --noout --valid` against Xdmf.dtd (the name the
  file's DOCTYPE gives), a DTD of the XDMF 3
  model written below from the XDMF specification (xdmf.org "XDMF Model and Format": the Xdmf,
  Domain, Grid, Time, Topology, Geometry, Attribute, DataItem, Information elements and the
  enumerations of their attributes). It is the subset Velum uses plus the alternatives the
  specification lists for the same attributes, so a misspelt element or value fails;
- resolves every DataItem: HDF items against result.h5 (file relative to the XDMF, dataset
  present, shape == Dimensions, NumberType/Precision == the HDF5 type), HyperSlab items
  (start/stride/count inside the dataset, count == the item's Dimensions), XML items (as many
  numbers as Dimensions say);
- checks the grids: one Uniform grid per entry of /time inside one Temporal collection, Time
  Value == /time[k] exactly (the writer prints round-trip decimals), each hyperslab selects frame
  k, the topology has NumberOfElements == the cells (or nodes for Polyvertex), the geometry one
  row per node, every attribute one value (Scalar) or three (Vector) per node or cell as its
  Center says, and every dataset under /fields appears in every frame (position as the
  geometry, the others as attributes; 2-component fields as NAME_1 and NAME_2).

Exit 0 pass, 1 fail, 77 skip (velum-solve not built, xmllint or h5py missing).
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("VELUM_BUILD", "build")
SOLVE = os.path.join(ROOT, BUILD, "bin", "velum-solve")
FAILS = []


def skip(reason):
    print(reason)
    sys.exit(77)


try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    skip("h5py/numpy not available: %s" % e)
if not os.access(SOLVE, os.X_OK):
    skip("velum-solve is not built (%s)" % SOLVE)
if shutil.which("xmllint") is None:
    skip("xmllint not installed (Debian package libxml2-utils)")


def check(cond, what):
    if cond:
        print("ok   " + what)
    else:
        print("FAIL " + what)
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

# XDMF NumberType/Precision of each HDF5 dtype kind and size
def xdmf_type(dtype):
    kind = {"f": "Float", "i": "Int", "u": "UInt"}[dtype.kind]
    if dtype.kind == "i" and dtype.itemsize == 1:
        kind = "Char"
    if dtype.kind == "u" and dtype.itemsize == 1:
        kind = "UChar"
    return kind, str(dtype.itemsize)


def dims(item):
    return tuple(int(t) for t in item.get("Dimensions").split())


class Resolved:
    """What a DataItem delivers: its shape, the dataset it reads, the slab it selects."""

    def __init__(self, shape, path=None, start=None, stride=None, count=None):
        self.shape, self.path = shape, path
        self.start, self.stride, self.count = start, stride, count


def resolve(item, xdir, h5, where):
    """Checks one DataItem against result.h5 and returns what it delivers."""
    kind = item.get("ItemType", "Uniform")
    fmt = item.get("Format", "XML")
    if kind == "HyperSlab":
        kids = item.findall("DataItem")
        if not check(len(kids) == 2, "%s: HyperSlab has a selection and a source item" % where):
            return None
        sel = kids[0]
        nums = [int(t) for t in (sel.text or "").split()]
        src = resolve(kids[1], xdir, h5, where + " (slab source)")
        if src is None or src.path is None:
            check(False, "%s: HyperSlab source is an HDF dataset" % where)
            return None
        rank = len(src.shape)
        ok = check(dims(sel) == (3, rank) and len(nums) == 3 * rank,
                   "%s: HyperSlab selection is 3 x rank %d (start, stride, count)" % (where, rank))
        if not ok:
            return None
        start, stride, count = nums[:rank], nums[rank:2 * rank], nums[2 * rank:]
        inside = all(c >= 1 and s >= 1 and 0 <= b and b + (c - 1) * s < n
                     for b, s, c, n in zip(start, stride, count, src.shape))
        check(inside, "%s: HyperSlab start %s stride %s count %s inside %s %s"
              % (where, start, stride, count, src.path, src.shape))
        check(dims(item) == tuple(count),
              "%s: HyperSlab Dimensions %s == its count %s" % (where, dims(item), count))
        return Resolved(tuple(count), src.path, start, stride, count)
    if fmt == "HDF":
        text = (item.text or "").strip()
        fname, _, dpath = text.partition(":")
        fpath = os.path.join(xdir, fname)
        check(not os.path.isabs(fname) and os.path.exists(fpath),
              "%s: HDF file %s is a relative path next to the XDMF" % (where, fname))
        if fname != "result.h5" or dpath not in h5:
            check(False, "%s: dataset %s exists in result.h5" % (where, text))
            return None
        ds = h5[dpath]
        check(ds.shape == dims(item), "%s: %s shape %s == Dimensions %s"
              % (where, dpath, ds.shape, dims(item)))
        nt, prec = xdmf_type(ds.dtype)
        check((item.get("NumberType", "Float"), item.get("Precision", "4")) == (nt, prec),
              "%s: %s is %s%s, XDMF says %s%s" % (where, dpath, nt, prec,
                                                   item.get("NumberType", "Float"),
                                                   item.get("Precision", "4")))
        return Resolved(ds.shape, dpath)
    if fmt == "XML":
        n = len((item.text or "").split())
        want = int(np.prod(dims(item)))
        check(n == want, "%s: XML item holds %d numbers, Dimensions say %d" % (where, n, want))
        return Resolved(dims(item))
    check(False, "%s: DataItem format %s" % (where, fmt))
    return None


def check_result(name, out):
    xpath = os.path.join(out, "result.xdmf")
    if not check(os.path.exists(xpath), "%s: result.xdmf written" % name):
        return
    r = subprocess.run(["xmllint", "--noout", xpath], capture_output=True, text=True)
    check(r.returncode == 0 and r.stderr == "", "%s: xmllint --noout (well-formed) %s"
          % (name, r.stderr.strip()))
    # the document names SYSTEM "Xdmf.dtd" (as XDMF files do): put ours there and validate
    with open(os.path.join(out, "Xdmf.dtd"), "w") as f:
        f.write(XDMF_DTD)
    r = subprocess.run(["xmllint", "--noout", "--valid", xpath], capture_output=True, text=True)
    check(r.returncode == 0 and r.stderr == "", "%s: xmllint --valid against the XDMF 3 DTD %s"
          % (name, r.stderr.strip()[:600]))

    root = ET.parse(xpath).getroot()
    check(root.tag == "Xdmf" and root.get("Version", "").startswith("3"),
          "%s: <Xdmf Version=\"3...\">" % name)
    with h5py.File(os.path.join(out, "result.h5"), "r") as h5:
        times = h5["/time"][...]
        nodes = h5["/mesh/reference"].shape[0]
        cells = h5["/mesh/cells"].shape[0] if "/mesh/cells" in h5 else None
        fields = sorted(h5["/fields"].keys())
        domains = root.findall("Domain")
        coll = domains[0].findall("Grid") if len(domains) == 1 else []
        if not check(len(coll) == 1 and coll[0].get("GridType") == "Collection"
                     and coll[0].get("CollectionType") == "Temporal",
                     "%s: one Domain with one Temporal collection" % name):
            return
        grids = coll[0].findall("Grid")
        check(len(grids) == len(times), "%s: %d frame grids for %d entries of /time"
              % (name, len(grids), len(times)))
        for k, g in enumerate(grids):
            w = "%s frame %d" % (name, k)
            check(g.get("GridType", "Uniform") == "Uniform", w + ": Uniform grid")
            t = g.find("Time")
            check(t is not None and float(t.get("Value")) == float(times[k]),
                  "%s: Time %s == /time[%d] = %r" % (w, t.get("Value") if t is not None else None,
                                                      k, float(times[k])))
            topo = g.find("Topology")
            tt = topo.get("TopologyType")
            if cells is None:
                check(tt == "Polyvertex" and int(topo.get("NumberOfElements")) == nodes
                      and topo.get("NodesPerElement") == "1",
                      "%s: Polyvertex topology of %d nodes" % (w, nodes))
                ncent = {"Node": nodes}
            else:
                per = h5["/mesh/cells"].shape[1]
                check(tt == {4: "Quadrilateral", 3: "Triangle"}[per]
                      and int(topo.get("NumberOfElements")) == cells,
                      "%s: %s topology of %d cells" % (w, tt, cells))
                items = topo.findall("DataItem")
                ok = len(items) == 1
                res = resolve(items[0], out, h5, w + " topology") if ok else None
                check(res is not None and res.path == "/mesh/cells",
                      "%s: topology reads /mesh/cells" % w)
                ncent = {"Node": nodes, "Cell": cells}
            seen = set()

            def slab_frame(res, what):
                """The per-frame shape: a slab of an F x ... dataset drops the frame axis."""
                if res.start is not None:
                    check(res.start[0] == k and res.count[0] == 1,
                          "%s: %s selects frame %d" % (w, what, k))
                    return tuple(res.count[1:])
                return tuple(res.shape)

            geo = g.find("Geometry")
            gres = resolve(geo.find("DataItem"), out, h5, w + " geometry")
            if gres is not None:
                if "position" in fields:
                    check(gres.path == "/fields/position" and geo.get("GeometryType") == "XYZ",
                          "%s: geometry is /fields/position as XYZ" % w)
                    seen.add("position")
                    want = (nodes, 3)
                else:
                    check(gres.path == "/mesh/reference" and geo.get("GeometryType") == "XY",
                          "%s: geometry is /mesh/reference as XY (no positions written)" % w)
                    want = (nodes, 2)
                shape = slab_frame(gres, "geometry")
                check(shape == want, "%s: geometry shape %s == %s" % (w, shape, want))
            for a in g.findall("Attribute"):
                an = a.get("Name")
                res = resolve(a.find("DataItem"), out, h5, "%s attribute %s" % (w, an))
                if res is None:
                    continue
                center = a.get("Center", "Node")
                ncomp = {"Scalar": 1, "Vector": 3}.get(a.get("AttributeType", "Scalar"))
                shape = slab_frame(res, "attribute " + an)
                n = shape[0]
                comps = int(np.prod(shape[1:])) if len(shape) > 1 else 1
                check(center in ncent and n == ncent[center] and comps == ncomp,
                      "%s: attribute %s has %d x %d values at %s (%d %ss, %s)"
                      % (w, an, n, comps, center, ncent.get(center, -1), center.lower(),
                         a.get("AttributeType")))
                base = res.path.rsplit("/", 1)[-1]
                if h5[res.path].ndim == 3 and h5[res.path].shape[2] == 2:
                    c = int(an.rsplit("_", 1)[-1]) - 1
                    check(an == "%s_%d" % (base, c + 1) and res.start[2] == c and res.count[2] == 1,
                          "%s: %s is component %d of %s" % (w, an, c + 1, res.path))
                else:
                    check(an == base, "%s: attribute %s reads %s" % (w, an, res.path))
                seen.add(base)
            check(seen == set(fields), "%s: every /fields dataset is shown (%s; missing %s)"
                  % (w, ", ".join(sorted(seen)), sorted(set(fields) - seen)))


def main():
    tmp = tempfile.mkdtemp(prefix="velum-xdmf-")
    try:
        for name, spec in SCENES.items():
            sp = os.path.join(tmp, name + ".json")
            with open(sp, "w") as f:
                json.dump(spec, f)
            out = os.path.join(tmp, name)
            r = subprocess.run([SOLVE, sp, "--out", out, "--quiet"], capture_output=True,
                               text=True, timeout=300)
            if check(r.returncode == 0, "%s: velum-solve exit 0 (%s)" % (name, r.stderr.strip()[-300:])):
                check_result(name, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if FAILS:
        print("%d check(s) failed" % len(FAILS))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
