/* SPDX-License-Identifier: MIT */
/* velum/sheet.h: a geometry's sheet as a set of points in the plane, for the checks and the
 * searches that both models make without building a grid or a lattice: is a point inside the
 * sheet, and how far does a point lie from a box (a sheet's, a cell's). The outline's and the
 * imported mesh's own tests are velum/mesh.h's and velum/mesh_shape.h's; this is the one
 * place that picks between them by shape. All functions borrow their arguments. */
#ifndef VELUM_SHEET_H
#define VELUM_SHEET_H

#include "velum/scene.h"

/* Distance from P to the box lo..hi (0 inside it or on it), m. */
double vl_box_distance(const double lo[2], const double hi[2], const double P[2]);

/* Is (x, y) inside the sheet of g? Built-in shapes strictly inside (a point on the edge is
 * outside); a region inside its outline and outside its holes (vl_outline_inside); an imported
 * mesh inside the union of its cells (vl_mesh_shape_inside). */
int vl_sheet_inside(const struct vl_geometry *g, double x, double y);

#endif
