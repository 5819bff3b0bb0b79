# SPDX-License-Identifier: MIT
"""xdmf_pvcheck.py: result.xdmf as ParaView reads it, compared value for value with result.h5.

    xvfb-run -a -s "-screen 0 1280x1024x24 -noreset" pvbatch tests/verification/xdmf_pvcheck.py
        [--png DIR] [--doc docs/results.md]
        [--screenshot FILE --screenshot-case NAME] RESULT_DIR...

(-noreset: test_xdmf_paraview.py, XVFB_ARGS, says why.)

For every RESULT_DIR (a velum-solve output folder) it opens result.xdmf with each of ParaView's
three XDMF readers, Xdmf3ReaderS, Xdmf3ReaderT and XDMFReader (OpenDataFile() and the GUI pick
Xdmf3ReaderS for .xdmf), and checks, for every frame of the reader's time steps:

- the time steps are /time, value for value (the XML writes each time so that it reads back as
  the same double, so equality is exact);
- the number of points is N (/mesh/reference) and of cells M (/mesh/cells; for a peridynamic node
  cloud one vertex cell per node), with the cell type and connectivity of /mesh/cells;
- the points are that frame's /fields/position (or /mesh/reference with z = 0 when no positions
  were written), exactly: readers copy the stored doubles, nothing is computed;
- the point and cell arrays are exactly the /fields datasets, by name (a 2-component field as
  NAME_1, NAME_2), with that frame's values equal to result.h5's (ranges are printed);
- the reader wrote nothing on stdout or stderr while it read (ParaView reports reader errors and
  warnings there, e.g. "Skipping unrecognized array type", "Cannot find DataItem element").

Where no positions were written it also applies Warp By Vector on displacement (what
docs/results.md tells a user to do) and checks that the warped points are reference +
displacement. Then it renders the last frame (Xdmf3ReaderS) and counts the pixels that are not
the background: the render must not be blank (see MIN_COVERAGE). --png keeps those renders;
--screenshot writes the picture of docs/results.md from case NAME; --doc runs the Python example
of docs/results.md ("Opening a result in ParaView") as it stands, by pvbatch in the folder of the
first result with a state field: it must exit 0, print nothing on stderr and save a picture that
is not blank.

result.h5 is read by /usr/bin/python3 with h5py in a child process (this file's --dump mode), not
inside pvbatch: ParaView's VTK links its own HDF5 library (Debian: the MPI build) and a second
HDF5 loaded through h5py into the same process would share its symbol names. Exit 0 when every
check passed, 1 otherwise.
"""
import ctypes
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

READERS = ("Xdmf3ReaderS", "Xdmf3ReaderT", "XDMFReader")
CELL_FIELDS = ("state", "tension", "stretch")  # contract: F x M datasets; the others are nodal
BACKGROUND = (255, 255, 255)
SIZE = (640, 400)
SHOT_SIZE = (800, 450)  # the picture of docs/results.md
SHOT_ZOOM = 1.2
# Not blank: ResetCamera() fits the data's bounding sphere into the view, so a membrane seen
# face-on fills a good part of it, and a node cloud drawn as 3-pixel points covers at least
# 9 pixels per visible node. 1 % of the image (2,560 pixels) is far above what an empty view, a
# single line or a speck leaves, and below any real picture of a whole scene.
MIN_COVERAGE = 0.01

FAILS = []
DOC_RAN = []  # the case the example of docs/results.md ran on (the first with a state field)


PASSED = [0]  # checks passed quietly (the per-frame ones print only when they fail)


def check(cond, what, quiet=False):
    if not cond or not quiet:
        print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        FAILS.append(what)
    else:
        PASSED[0] += quiet
    return cond


# ---- --dump (runs under /usr/bin/python3 with h5py) ------------------------------------------

def dump(result_dir, out):
    import h5py
    arrays = {}
    meta = {"fields": []}
    with h5py.File(os.path.join(result_dir, "result.h5"), "r") as f:
        meta["model"] = f.attrs["model"] if isinstance(f.attrs["model"], str) \
            else f.attrs["model"].decode()
        arrays["time"] = f["/time"][...]
        arrays["reference"] = f["/mesh/reference"][...]
        if "/mesh/cells" in f:
            arrays["cells"] = f["/mesh/cells"][...]
        frames = arrays["time"].shape[0]
        for name in sorted(f["/fields"].keys()):
            a = f["/fields"][name][...]
            arrays["field_" + name] = a
            per_frame = a.ndim >= 2 and a.shape[0] == frames and name != "temperature"
            meta["fields"].append({"name": name, "per_frame": per_frame})
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(out, **arrays)


# ---- what result.h5 says a frame is -----------------------------------------------------------

class Expected:
    """The frames of one result as the contract says they must appear in ParaView."""

    def __init__(self, result_dir):
        fd, path = tempfile.mkstemp(suffix=".npz")
        os.close(fd)
        try:
            r = subprocess.run(["/usr/bin/python3", os.path.abspath(__file__), "--dump",
                                result_dir, path], capture_output=True, text=True)
            if r.returncode != 0:
                raise RuntimeError("reading %s/result.h5 failed: %s" % (result_dir, r.stderr))
            z = np.load(path)
            self.a = {k: z[k] for k in z.files}
        finally:
            os.unlink(path)
        self.meta = json.loads(str(self.a["meta"]))
        self.times = self.a["time"]
        self.ref = self.a["reference"]
        self.n = self.ref.shape[0]
        self.cells = self.a.get("cells")
        self.m = self.cells.shape[0] if self.cells is not None else self.n
        self.names = [f["name"] for f in self.meta["fields"]]

    def points(self, k):
        if "position" in self.names:
            return self.a["field_position"][k]
        return np.column_stack([self.ref, np.zeros(self.n)])

    def arrays(self, k):
        """{'point': {name: values}, 'cell': {name: values}} of frame k."""
        out = {"point": {}, "cell": {}}
        for f in self.meta["fields"]:
            name = f["name"]
            if name == "position":
                continue
            a = self.a["field_" + name]
            if f["per_frame"]:
                a = a[k]
            where = "cell" if name in CELL_FIELDS else "point"
            if a.ndim == 2 and a.shape[1] == 2:
                for c in range(2):
                    out[where]["%s_%d" % (name, c + 1)] = a[:, c]
            else:
                out[where][name] = a
        return out


# ---- what a reader says (runs under pvbatch) ----------------------------------------------

class Captured:
    """Everything written on fd 1 and 2 (VTK, Xdmf, loguru) while the block runs."""

    def __enter__(self):
        sys.stdout.flush()
        sys.stderr.flush()
        self.tmp = tempfile.TemporaryFile()
        self.saved = (os.dup(1), os.dup(2))
        os.dup2(self.tmp.fileno(), 1)
        os.dup2(self.tmp.fileno(), 2)
        return self

    def __exit__(self, *exc):
        sys.stdout.flush()
        sys.stderr.flush()
        ctypes.CDLL(None).fflush(None)  # C and C++ stdio buffers (std::cout shares stdout's)
        os.dup2(self.saved[0], 1)
        os.dup2(self.saved[1], 2)
        os.close(self.saved[0])
        os.close(self.saved[1])
        self.tmp.seek(0)
        self.text = self.tmp.read().decode("utf-8", "replace").strip()
        self.tmp.close()
        return False


def open_reader(simple, kind, xdmf):
    if kind == "XDMFReader":
        return simple.XDMFReader(FileNames=[xdmf])
    return getattr(simple, kind)(FileName=xdmf)


def vtk_arrays(fielddata):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    out = {}
    for i in range(fielddata.GetNumberOfArrays()):
        arr = fielddata.GetAbstractArray(i)
        out[arr.GetName()] = vtk_to_numpy(arr)
    return out


def describe(values):
    if values.ndim == 2:
        mag = np.linalg.norm(values, axis=1)
        return "|.| %.6g..%.6g" % (mag.min(), mag.max()) if values.size else "empty"
    return "%.6g..%.6g" % (values.min(), values.max()) if values.size else "empty"


def frame_check(label, grid, exp, k):
    """Checks one frame's vtkUnstructuredGrid; returns a one-line summary."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    w = "%s frame %d" % (label, k)

    def quiet(cond, what):
        return check(cond, what, quiet=True)

    if not quiet(grid is not None and grid.IsA("vtkUnstructuredGrid"),
                 "%s: one unstructured grid (%s)" % (w, grid.GetClassName() if grid else None)):
        return ""
    npts, ncells = grid.GetNumberOfPoints(), grid.GetNumberOfCells()
    quiet(npts == exp.n and ncells == exp.m, "%s: %d points, %d cells (result.h5: %d, %d)"
          % (w, npts, ncells, exp.n, exp.m))
    if npts == exp.n and npts > 0:
        pts = vtk_to_numpy(grid.GetPoints().GetData())
        quiet(np.array_equal(pts, exp.points(k)), "%s: points are %s of frame %d (%s)"
              % (w, "/fields/position" if "position" in exp.names else "/mesh/reference, z = 0",
                 k, pts.dtype))
    if ncells == exp.m and ncells > 0:
        conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray())
        types = set(vtk_to_numpy(grid.GetCellTypesArray()).tolist())
        want_conn = exp.cells if exp.cells is not None else np.arange(exp.n)
        # VTK_QUAD 9, VTK_TRIANGLE 5; a Polyvertex of one node is a VTK_POLY_VERTEX (2)
        want_type = {4: 9, 3: 5}[exp.cells.shape[1]] if exp.cells is not None else 2
        quiet(types == {want_type} and np.array_equal(conn, want_conn.reshape(-1)),
              "%s: cells of VTK type %s with the connectivity of %s" % (
                  w, sorted(types), "/mesh/cells" if exp.cells is not None else "one vertex each"))
    want = exp.arrays(k)
    have = {"point": vtk_arrays(grid.GetPointData()), "cell": vtk_arrays(grid.GetCellData())}
    parts = []
    for where in ("point", "cell"):
        quiet(sorted(have[where]) == sorted(want[where]), "%s: %s arrays %s (result.h5: %s)"
              % (w, where, sorted(have[where]), sorted(want[where])))
        for name in sorted(set(have[where]) & set(want[where])):
            got, ref = have[where][name], want[where][name]
            quiet(got.shape == ref.shape and np.array_equal(got, ref),
                  "%s: %s array %s equals result.h5 (%s, %s)"
                  % (w, where, name, got.dtype, describe(got)))
            parts.append("%s %s" % (name, describe(got)))
    return "%d points, %d cells; %s" % (npts, ncells, ", ".join(parts))


def reader_check(simple, case, xdmf, exp, kind):
    """Opens xdmf with one reader and checks every time step."""
    label = "%s %s" % (case, kind)
    with Captured() as cap:
        r = open_reader(simple, kind, xdmf)
        r.UpdatePipelineInformation()
        tv = r.TimestepValues  # a float when there is one time step
        steps = [tv] if isinstance(tv, float) else list(tv) if tv is not None else []
    said = [cap.text]
    before = PASSED[0], len(FAILS)
    check(steps == [float(t) for t in exp.times],
          "%s: %d time steps equal /time (%d frames)" % (label, len(steps), len(exp.times)))
    summary = ""
    for k, t in enumerate(steps[:len(exp.times)]):
        with Captured() as cap:
            r.UpdatePipeline(t)
            grid = r.GetClientSideObject().GetOutputDataObject(0)
        said.append(cap.text)
        s = frame_check(label, grid, exp, k)
        if k == len(exp.times) - 1:
            summary = s
    check(len(FAILS) == before[1], "%s: every frame's points, cells and arrays equal result.h5 "
          "(%d checks)" % (label, PASSED[0] - before[0]))
    said = "\n".join(t for t in said if t)
    check(said == "", "%s: the reader wrote nothing while reading%s"
          % (label, "" if not said else ":\n      " + said.replace("\n", "\n      ")))
    print("  %s: %d time steps; last frame: %s" % (label, len(steps), summary), flush=True)
    return r


def warp_check(simple, case, reader, exp):
    """Warp By Vector on displacement gives reference + displacement (no positions written)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    if "position" in exp.names or "displacement" not in exp.names:
        return
    warp = simple.WarpByVector(Input=reader, Vectors=["POINTS", "displacement"], ScaleFactor=1.0)
    k = len(exp.times) - 1
    warp.UpdatePipeline(float(exp.times[k]))
    pts = vtk_to_numpy(warp.GetClientSideObject().GetOutputDataObject(0).GetPoints().GetData())
    want = exp.points(k) + exp.a["field_displacement"][k]
    check(np.array_equal(pts, want), "%s: Warp By Vector (displacement) gives reference + "
          "displacement of the last frame" % case)
    simple.Delete(warp)


def colour_of(exp):
    """What the picture is coloured by: state for a membrane, damage or speed otherwise."""
    for where, name in (("CELLS", "state"), ("POINTS", "damage"), ("POINTS", "velocity"),
                        ("POINTS", "displacement")):
        if name in exp.names:
            return where, name
    return None


def colour(simple, view, disp, exp):
    """Colours by colour_of(exp); the membrane state as its three named categories."""
    c = colour_of(exp)
    if c is None:
        return
    simple.ColorBy(disp, c)
    lut = simple.GetColorTransferFunction(c[1])
    if c[1] == "state":
        lut.InterpretValuesAsCategories = 1
        lut.Annotations = ["0", "taut", "1", "wrinkled", "2", "slack"]
        lut.IndexedColors = [0.23, 0.30, 0.75, 0.95, 0.60, 0.10, 0.70, 0.02, 0.15]
    else:
        disp.RescaleTransferFunctionToDataRange(True, False)
    disp.SetScalarBarVisibility(view, True)
    bar = simple.GetScalarBar(lut, view)
    bar.TitleColor = bar.LabelColor = [0.0, 0.0, 0.0]


def render(simple, case, reader, exp, png, size=SIZE, zoom=1.0):
    """Renders the last frame into png; returns the fraction of non-background pixels."""
    view = simple.CreateView("RenderView")
    view.ViewSize = list(size)
    view.OrientationAxesVisibility = 0
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    view.Background = [c / 255.0 for c in BACKGROUND]
    view.ViewTime = float(exp.times[-1])
    disp = simple.Show(reader, view)
    if exp.cells is None:
        disp.SetRepresentationType("Points")
        disp.PointSize = 3
    disp.Ambient, disp.Diffuse = 1.0, 0.0  # the colours as the map gives them, unshaded
    colour(simple, view, disp, exp)
    view.ResetCamera()
    view.GetActiveCamera().Zoom(zoom)
    simple.Render(view)
    simple.SaveScreenshot(png, view, ImageResolution=list(size), TransparentBackground=0)
    simple.Delete(view)
    not_blank(case + ": render of the last frame", png)


def not_blank(what, png, background=BACKGROUND):
    """Checks that png exists and at least MIN_COVERAGE of it is not the background (None: the
    colour of its corner pixel, which ResetCamera() leaves outside the data)."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    if not check(os.path.isfile(png), "%s: %s written" % (what, png)):
        return
    img = vtkPNGReader()
    img.SetFileName(png)
    img.Update()
    w, h, _ = img.GetOutput().GetDimensions()
    px = vtk_to_numpy(img.GetOutput().GetPointData().GetScalars())[:, :3]
    bg = px[0] if background is None else np.array(background)
    covered = np.any(px != bg, axis=1).mean()
    check(covered >= MIN_COVERAGE, "%s is not blank (%.1f %% of %dx%d pixels are not background, "
          ">= %.0f %%)" % (what, 100 * covered, w, h, 100 * MIN_COVERAGE))


def doc_check(case, result_dir, doc):
    """Runs the Python block of docs/results.md's "Opening a result in ParaView" as a user does:
    saved as a script in the result's folder and run there by pvbatch of its own."""
    with open(doc, encoding="utf-8") as f:
        text = f.read()
    sec = text[text.index("### Opening a result in ParaView"):]
    start = sec.index("```python\n") + len("```python\n")
    result_dir = os.path.abspath(result_dir)
    script = os.path.join(result_dir, "docs_example.py")
    with open(script, "w", encoding="utf-8") as f:
        f.write(sec[start:sec.index("```", start)])
    r = subprocess.run(["pvbatch", script], cwd=result_dir, capture_output=True, text=True,
                       timeout=120)
    out = (r.stdout + r.stderr).strip()[-800:].replace("\n", "\n      ")
    check(r.returncode == 0 and r.stderr.strip() == "", "%s: the example of %s runs, nothing on "
          "stderr (exit %d)%s" % (case, os.path.basename(doc), r.returncode,
                                  "" if not out else ":\n      " + out))
    not_blank("%s: the example's state.png" % case, os.path.join(result_dir, "state.png"), None)


def case_check(simple, result_dir, png_dir, shot, doc):
    case = os.path.basename(os.path.normpath(result_dir))
    xdmf = os.path.join(os.path.abspath(result_dir), "result.xdmf")
    exp = Expected(result_dir)
    print("%s: %s, %d nodes, %d cells, %d frames, fields %s" % (
        case, exp.meta["model"], exp.n, exp.m if exp.cells is not None else 0, len(exp.times),
        ", ".join(exp.names)), flush=True)
    picked = simple.OpenDataFile(xdmf)
    check(picked.GetXMLName() == READERS[0], "%s: OpenDataFile picks %s (%s)"
          % (case, READERS[0], picked.GetXMLName()))
    simple.Delete(picked)
    first = None
    for kind in READERS:
        r = reader_check(simple, case, xdmf, exp, kind)
        if first is None:
            first = r
        else:
            simple.Delete(r)
    warp_check(simple, case, first, exp)
    png = os.path.join(png_dir, case + ".png")
    render(simple, case, first, exp, png)
    if shot is not None and shot[1] == case:
        render(simple, case, first, exp, shot[0], SHOT_SIZE, SHOT_ZOOM)
        print("  screenshot written to %s" % shot[0])
    simple.Delete(first)
    if doc is not None and "state" in exp.names and not DOC_RAN:
        DOC_RAN.append(case)
        doc_check(case, result_dir, doc)


def main(argv):
    if len(argv) == 3 and argv[0] == "--dump":
        dump(argv[1], argv[2])
        return 0
    png_dir, shot, doc, dirs = None, None, None, []
    i = 0
    while i < len(argv):
        if argv[i] == "--png":
            png_dir, i = argv[i + 1], i + 2
        elif argv[i] == "--doc":
            doc, i = argv[i + 1], i + 2
        elif argv[i] == "--screenshot":
            shot, i = [argv[i + 1], None], i + 2
        elif argv[i] == "--screenshot-case" and shot is not None:
            shot[1], i = argv[i + 1], i + 2
        else:
            dirs.append(argv[i])
            i += 1
    if not dirs:
        print(__doc__)
        return 2
    from paraview import simple
    from paraview import servermanager as sm
    print("ParaView %d.%d.%d, readers %s" % (sm.vtkSMProxyManager.GetVersionMajor(),
                                           sm.vtkSMProxyManager.GetVersionMinor(),
                                           sm.vtkSMProxyManager.GetVersionPatch(),
                                           ", ".join(READERS)), flush=True)
    tmp = None
    if png_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="velum-pv-")
        png_dir = tmp.name
    os.makedirs(png_dir, exist_ok=True)
    for d in dirs:
        try:
            case_check(simple, d, png_dir, shot, doc)
        except Exception as e:  # a crash in one case is that case's failure; go on
            check(False, "%s: %s: %s" % (d, type(e).__name__, e))
    if tmp is not None:
        tmp.cleanup()
    print("%d check(s) failed" % len(FAILS) if FAILS else "all checks passed", flush=True)
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
