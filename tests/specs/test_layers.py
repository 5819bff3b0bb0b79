# SPDX-License-Identifier: MIT
"""test_layers.py: dependencies go one way (issue 18). The layers, lowest first:

  core    errors, allocation, problems, clock, files
  spec    parse, read, schema
  laws    mesh (grids, lattices) and laws (materials, exact references)
  models  membrane, peri, thermal, and the run interface a program calls
  output  result files, log, progress, previews
  program velum-solve, velumd

A source file may include headers of its own layer and of lower ones. Each `#include "..."` of
every .c and .h under solver/, server/, include/velum/ and include/velum-internal/ is resolved to
a file (a name under include/ first, as -Iinclude finds it, else beside the including file) and both files are placed in a layer
by LAYERS below, the one table of the map: the longest matching path prefix wins.

Today's upward includes are listed in KNOWN with the reason each one remains; the test fails on an
upward include that is not listed (a new violation) and on a listed one that no longer exists (the
list must stay true: remove the entry with the fix). It also fails when a file of the tree is in no
layer, so a new directory has to be placed."""
import os
import re
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

RANK = {"core": 0, "spec": 1, "laws": 2, "models": 3, "output": 4, "program": 5}
# path prefix -> layer; a header is placed by its own entry, a source by its directory
LAYERS = {
    "include/velum/common.h": "core",
    "include/velum-internal/": "core",
    "include/velum/problems.h": "core",
    "include/velum/fault.h": "core",
    "include/velum/files.h": "core",
    "include/velum/version.h": "core",
    "include/velum/jsonb.h": "core",
    "include/velum/jsonread.h": "core",
    "solver/util/": "core",
    "include/velum/scene.h": "spec",
    "include/velum/scene_limits.h": "spec",
    "include/velum/region.h": "spec",
    "include/velum/conditions.h": "spec",
    "solver/scene/": "spec",
    "include/velum/material.h": "laws",
    "include/velum/law.h": "laws",
    "include/velum/reference.h": "laws",
    "include/velum/peri_refs.h": "laws",
    "solver/material/": "laws",
    "solver/reference/": "laws",
    "include/velum/mesh.h": "laws",
    "include/velum/mesh_msh.h": "laws",
    "include/velum/mesh_gmsh.h": "laws",
    "include/velum/mesh_shape.h": "laws",
    "include/velum/sheet.h": "laws",
    "solver/mesh/": "laws",
    "include/velum/membrane.h": "models",
    "include/velum/peri.h": "models",
    "include/velum/peri_bending.h": "models",
    "include/velum/thermal.h": "models",
    "include/velum/run.h": "models",
    "solver/membrane/": "models",
    "solver/peri/": "models",
    "solver/thermal/": "models",
    "solver/models/": "models",
    "include/velum/model.h": "spec",
    "include/velum/field_list.h": "spec",
    "include/velum/output.h": "output",
    "include/velum/output_extra.h": "output",
    "include/velum/preview.h": "output",
    "include/velum/reactions.h": "output",
    "include/velum/checkpoint.h": "output",
    "include/velum/fields.h": "output",
    "solver/output/": "output",
    "solver/velum-solve.c": "program",
    "solver/api/": "program",
    "include/velum/job.h": "program",
    "include/velum.h": "program",
    "server/": "program",
}

# (including file, included file): why it is still there. Every entry is an upward include today.
KNOWN = {
    ("solver/membrane/mem_output.c", "include/velum/output.h"):
        "the membrane run writes result.h5 itself (output should ask the model for its "
        "fields: issue 18 item 1's field registry)",
    ("solver/membrane/mem_output.c", "include/velum/output_extra.h"):
        "the membrane run writes result.xdmf's per-frame views itself",
    ("solver/membrane/mem_output.c", "include/velum/preview.h"):
        "the membrane run draws its preview itself",
    ("solver/membrane/mem_output.c", "include/velum/reactions.h"):
        "the membrane run writes its reaction frames and history through the output module's "
        "reaction recorder",
    ("solver/membrane/mem_run.c", "include/velum/checkpoint.h"):
        "the membrane run removes its checkpoint when it finished",
    ("solver/membrane/mem_run.c", "include/velum/output_extra.h"):
        "the membrane run removes its frame journal when it finished",
    ("solver/membrane/mem_run.c", "include/velum/reactions.h"):
        "the membrane run hands its held nodes' residuals to the output module's reaction "
        "recorder, which writes /reactions",
    ("solver/membrane/mem_ckpt.c", "include/velum/checkpoint.h"):
        "the membrane run saves and restores its checkpoint through the output module's "
        "checkpoint file (a model-side state registry would invert this)",
    ("solver/membrane/mem_ckpt.c", "include/velum/output_extra.h"):
        "the membrane checkpoint syncs and replays the frame journal",
    ("solver/membrane/mem_ckpt.c", "include/velum/reactions.h"):
        "the membrane checkpoint saves and restores the reaction recorder's rows",
    ("solver/membrane/mem_seq.c", "include/velum/output.h"):
        "the grid sequencing logs its levels through the output module's log",
    ("solver/membrane/mem_ncg.c", "include/velum/output.h"):
        "the nonlinear CG logs each relaxation it hands over to DR through the output module's log",
    ("solver/membrane/mem_history.c", "include/velum/reactions.h"):
        "the membrane run hands its held nodes' residuals to the output module's reaction "
        "recorder, which writes /reactions",
    ("solver/membrane/mem_react.c", "include/velum/reactions.h"):
        "the membrane run hands its held nodes' residuals to the output module's reaction "
        "recorder, which writes /reactions",
    ("solver/membrane/mem_report.c", "include/velum/reactions.h"):
        "the membrane report adds the reaction recorder's summary",
    ("solver/membrane/mem_state.c", "include/velum/reactions.h"):
        "the membrane level frees its reaction recorder",
    ("solver/scene/scene_region.c", "include/velum/mesh.h"):
        "the spec reader checks a region's outline (crossings, holes inside) with the mesh "
        "layer's geometry, as it asks the models for their checks; needs a validation registry",
    ("solver/scene/scene_mesh.c", "include/velum/mesh_shape.h"):
        "the spec reader reads and checks an imported mesh (geometry.mesh) with the mesh layer, "
        "as it checks a region's outline; needs a validation registry",
    ("solver/scene/scene.c", "include/velum/mesh_shape.h"):
        "the area of an imported mesh's sheet (vl_geometry_area) is the mesh layer's sum",
    ("solver/peri/peri_run.c", "include/velum/output.h"):
        "the peridynamic run loop writes result.h5 and result.xdmf itself",
    ("solver/peri/peri_run.c", "include/velum/preview.h"):
        "the peridynamic run loop draws its preview itself",
    ("solver/peri/peri_run.c", "include/velum/output_extra.h"):
        "the peridynamic run loop writes result.xdmf's per-frame views and the frame journal itself",
    ("solver/peri/peri_ckpt.h", "include/velum/checkpoint.h"):
        "the peridynamic state's checkpoint sections go through the output module's file",
    ("solver/peri/peri_ckpt.h", "include/velum/output.h"):
        "the peridynamic checkpoint records the frames already written (struct vl_h5)",
    ("solver/peri/peri_react.h", "include/velum/reactions.h"):
        "the peridynamic reactions feed the output module's reaction recorder",
    ("solver/membrane/mem_run.c", "include/velum/fields.h"):
        "the membrane run sizes its frame scratch with the output-field registry",
    ("solver/membrane/mem_output.c", "include/velum/fields.h"):
        "the membrane run hands its fields to the output-field registry by bit",
    ("solver/peri/peri_run.c", "include/velum/fields.h"):
        "the peridynamic run loop hands its fields to the output-field registry by bit",
}


def layer_of(rel):
    best = None
    for prefix, layer in LAYERS.items():
        if rel == prefix or (prefix.endswith("/") and rel.startswith(prefix)):
            if best is None or len(prefix) > len(best[0]):
                best = (prefix, layer)
    return best[1] if best else None


def sources():
    for top in ("solver", "server", os.path.join("include", "velum"),
                os.path.join("include", "velum-internal")):
        for dirpath, _, files in os.walk(os.path.join(ROOT, top)):
            for f in sorted(files):
                if f.endswith((".c", ".h")):
                    yield os.path.relpath(os.path.join(dirpath, f), ROOT)


INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def resolve(rel, name):
    for cand in (os.path.join("include", name), os.path.normpath(os.path.join(os.path.dirname(rel), name))):
        if os.path.exists(os.path.join(ROOT, cand)):
            return cand
    return None


def main():
    fails, found, edges = [], set(), 0
    files = list(sources())
    for rel in files:
        lay = layer_of(rel)
        if lay is None:
            fails.append("%s is in no layer: add its directory or header to LAYERS" % rel)
            continue
        with open(os.path.join(ROOT, rel), errors="replace") as f:
            text = f.read()
        for name in INCLUDE.findall(text):
            inc = resolve(rel, name)
            if inc is None:
                if not os.path.exists(os.path.join(ROOT, "build", "gen", name)):
                    fails.append('%s includes "%s", which is no file of the tree' % (rel, name))
                continue
            edges += 1
            ilay = layer_of(inc)
            if ilay is None:
                fails.append("%s is in no layer (included by %s)" % (inc, rel))
            elif RANK[ilay] > RANK[lay]:
                found.add((rel, inc))
                if (rel, inc) not in KNOWN:
                    fails.append("%s (%s) includes %s (%s): a lower layer may not include a "
                                 "higher one's header" % (rel, lay, inc, ilay))
    for key in sorted(set(KNOWN) - found):
        fails.append("KNOWN lists %s -> %s, which is no longer an upward include: remove the "
                     "entry" % key)
    print("%d files, %d includes within the tree; %d upward includes, all listed:"
          % (len(files), edges, len(found & set(KNOWN))))
    for a, b in sorted(found & set(KNOWN)):
        print("  %s (%s) -> %s (%s): %s" % (a, layer_of(a), b, layer_of(b), KNOWN[(a, b)]))
    if len(files) < 50 or edges < 100:
        fails.append("only %d files / %d includes seen: the walk is not seeing the tree"
                     % (len(files), edges))
    for f in fails:
        print("FAIL " + f)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
