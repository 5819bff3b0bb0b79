/* SPDX-License-Identifier: MIT */
/* mesh/sheet.c: a geometry's sheet as a point set (velum/sheet.h). */
#include "velum/sheet.h"

#include "velum/mesh.h"
#include "velum/mesh_shape.h"

#include <math.h>

double vl_box_distance(const double lo[2], const double hi[2], const double P[2])
{
    return hypot(fmax(0.0, fmax(lo[0] - P[0], P[0] - hi[0])),
                 fmax(0.0, fmax(lo[1] - P[1], P[1] - hi[1])));
}

int vl_sheet_inside(const struct vl_geometry *g, double x, double y)
{
    double r2 = x * x + y * y;
    switch (g->shape) {
    case VL_SHAPE_RECTANGLE:
        return x > 0.0 && x < g->width && y > 0.0 && y < g->height;
    case VL_SHAPE_DISK:
        return r2 < g->radius * g->radius;
    case VL_SHAPE_ANNULUS:
        return r2 > g->inner_radius * g->inner_radius && r2 < g->outer_radius * g->outer_radius;
    case VL_SHAPE_REGION:
        return vl_outline_inside(&g->region, x, y);
    case VL_SHAPE_MESH:
        return vl_mesh_shape_inside(g->mesh, x, y);
    }
    return 0;
}
