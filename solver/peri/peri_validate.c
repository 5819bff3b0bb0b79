/* SPDX-License-Identifier: MIT */
/* peri/peri_validate.c: the semantic validation of a peridynamic scene (stable step, memory,
 * lattice size, notches, impactor, the references' fit) and its memory estimate. Needs neither
 * HDF5 nor OpenMP: velumd links it (through libvelum-spec.a) to answer 422 before a job runs. */

#include "bond_law.h"
#include "griffith.h"
#include "lattice_region.h"
#include "peri_cond_validate.h"
#include "peri_wave.h"
#include "velum/conditions.h"
#include "velum/mesh.h"
#include "velum/mesh_shape.h"
#include "velum/peri.h"
#include "velum/peri_bending.h"
#include "velum/run.h"
#include "velum/sheet.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846

#define BOND_BYTES_ELASTIC 5.0 /* nbr (4) + length class (1) */
#define VALIDATE_BUILD_MAX_NODES 50000.0 /* validation builds lattices up to this size */

/* ---------------------------------------------------------------- validation */

/* Largest |x|, |y| extent of the sheet about the origin frame (for impactor checks). */
static int over_sheet(const struct vl_geometry *g, double x, double y, double R)
{
    switch (g->shape) {
    case VL_SHAPE_RECTANGLE:
        return x > -R && x < g->width + R && y > -R && y < g->height + R;
    case VL_SHAPE_DISK:
        return sqrt(x * x + y * y) < g->radius + R;
    case VL_SHAPE_ANNULUS:
        return sqrt(x * x + y * y) < g->outer_radius + R;
    case VL_SHAPE_REGION: {
        double lo[2], hi[2];
        vl_outline_bbox(&g->region, lo, hi);
        return x > lo[0] - R && x < hi[0] + R && y > lo[1] - R && y < hi[1] + R;
    }
    case VL_SHAPE_MESH: {
        const double *lo = g->mesh->lo, *hi = g->mesh->hi;
        return x > lo[0] - R && x < hi[0] + R && y > lo[1] - R && y < hi[1] + R;
    }
    }
    return 0;
}

/* Bytes per directed bond of a scene's law (the arrays the plan and state allocate). */
static double bond_bytes(const struct vl_peri_material *m)
{
    double b = BOND_BYTES_ELASTIC;
    if (m->has_critical_stretch || m->has_fracture_energy)
        b += 1.0;
    if (m->has_viscoelastic)
        b += 8.0; /* d (the previous stretch comes from the previous positions, per node) */
    if (m->has_plastic)
        b += 16.0;
    if (m->bending) /* the opposite bond and the end role's bond */
        b += 8.0;
    return b;
}

/* Bytes per node (report.plan.arrays of a plain elastic-brittle plate): X 16, area 8, mass 8,
 * off 8, bc 1, y 48 (the state and the kernels' copy), v 24, f 24, fe + dy 48, output scratch
 * 24 and last finite state 48, plus temperature 8, pressure shape 24, the viscoelastic
 * bonds' previous positions 24 and elastic fracture's block summary 1 when present. */
static double node_bytes(const struct vl_scene *s)
{
    double b = 16 + 8 + 8 + 8 + 1 + 48 + 24 + 24 + 48 + 24 + 48;
    if (s->temp.type != VL_TEMP_NONE)
        b += 8;
    if (s->pmat.has_viscoelastic)
        b += 24; /* the previous step's positions */
    if ((s->pmat.has_critical_stretch || s->pmat.has_fracture_energy) &&
        !s->pmat.has_viscoelastic && !s->pmat.has_plastic)
        b += 1; /* elastic fracture: the blocks' intact summary */
    for (int k = 0; k < s->n_loads; k++) {
        if (s->loads[k].type == VL_LOAD_PRESSURE) {
            b += 24;
            break;
        }
    }
    return b;
}

double vl_peri_bytes_estimate(const struct vl_scene *s)
{
    double dx = s->geom.spacing;
    if (!(dx > 0.0) || !(s->pmat.horizon > 0.0))
        return INFINITY;
    long bonds = 0;
    vl_peri_lattice_sums(s->pmat.horizon / dx, &bonds, NULL, NULL);
    double per_node = node_bytes(s) + (double)bonds * bond_bytes(&s->pmat);
    if (s->pmat.has_plastic)
        per_node += 8.0 * (double)((bonds + 63) / 64); /* the blocks' yield summary */
    return vl_geometry_area(&s->geom) / (dx * dx) * per_node;
}

/* Does the scene fit the wave_speed reference? A piston (velocity [v, 0, 0], v != 0, on the left
 * edge, the only condition) drives a step wave into an elastic rectangle at rest with nothing
 * else acting; the front must have room to form (WAVE_FORM horizons) and to be tracked. */
static void check_wave_speed(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_peri_material *m = &s->pmat;
    const double *v = s->n_bcs > 0 ? s->bcs[0].value : NULL;
    int ok = s->geom.shape == VL_SHAPE_RECTANGLE && s->n_bcs == 1 &&
             s->bcs[0].type == VL_BC_VELOCITY && s->bcs[0].edge == VL_EDGE_LEFT && v[0] != 0.0 &&
             v[1] == 0.0 && v[2] == 0.0 && s->n_loads == 0 && s->geom.n_notches == 0 &&
             s->temp.type == VL_TEMP_NONE && !m->has_viscoelastic && !m->has_plastic &&
             !m->has_critical_stretch && !m->has_fracture_energy &&
             s->initial.stretch[0] == 1.0 && s->initial.stretch[1] == 1.0 &&
             s->initial.perturbation == 0.0 && s->initial.velocity[0] == 0.0 &&
             s->initial.velocity[1] == 0.0 && s->initial.velocity[2] == 0.0 &&
             s->solver.damping_rate == 0.0;
    if (!ok) {
        vl_problems_add(probs, "/reference/solution",
                        "wave_speed needs a peridynamic rectangle of elastic bonds (no fracture, "
                        "notches, loads, temperature, damping or initial state) driven only by a "
                        "velocity [v, 0, 0] on its left edge (a piston)");
        return;
    }
    double x_lo = piston_depth(s) + WAVE_FORM * m->horizon;
    double x_hi = s->geom.width - WAVE_FORM * m->horizon;
    double reach = wave_speed_reference(m) * s->solver.end_time;
    if (!(x_hi > x_lo + 4.0 * s->geom.spacing))
        vl_problems_add(probs, "/geometry/width",
                        "wave_speed needs a rectangle wider than %g m (the piston, and %g horizons "
                        "at each end where the front is not tracked)", x_lo + WAVE_FORM *
                        m->horizon + 4.0 * s->geom.spacing, WAVE_FORM);
    else if (!(reach > x_lo + 4.0 * s->geom.spacing))
        vl_problems_add(probs, "/solver/end_time",
                        "end_time %g s lets the front (c_p = %g m/s) travel %g m: it must pass "
                        "%g m to be tracked", s->solver.end_time, wave_speed_reference(m), reach,
                        x_lo + 4.0 * s->geom.spacing);
}

/* The lattice the spacing and horizon make: not larger than the sheet, not too many nodes or
 * bonds per node, not more memory than the limit. */
static void check_lattice(const struct vl_scene *s, double nodes, struct vl_problems *probs)
{
    const struct vl_geometry *g = &s->geom;
    const struct vl_peri_material *m = &s->pmat;
    double dx = g->spacing;
    if (g->shape == VL_SHAPE_RECTANGLE && (g->width < dx || g->height < dx))
        vl_problems_add(probs, "/geometry/spacing",
                        "spacing %g m is larger than the rectangle (%g x %g m): no lattice", dx,
                        g->width, g->height);
    if (g->shape == VL_SHAPE_DISK && g->radius <= dx)
        vl_problems_add(probs, "/geometry/spacing",
                        "spacing %g m is not smaller than the radius %g m", dx, g->radius);
    if (g->shape == VL_SHAPE_ANNULUS && g->outer_radius - g->inner_radius < dx)
        vl_problems_add(probs, "/geometry/spacing",
                        "spacing %g m is larger than the annulus width %g m", dx,
                        g->outer_radius - g->inner_radius);
    if (nodes > (double)VL_MAX_NODES)
        vl_problems_add(probs, "/geometry/spacing",
                        "spacing %g m gives about %.3g lattice nodes (at most %ld)", dx, nodes,
                        (long)VL_MAX_NODES);
    double hf = m->horizon / dx;
    const char *hptr = json_object_get(json_object_get(s->spec, "material"), "horizon") != NULL
                           ? "/material/horizon"
                           : "/material/horizon_factor";
    long bonds = 0;
    if (hf < 1.0) {
        vl_problems_add(probs, hptr,
                        "horizon %g m is below the spacing %g m: nodes would have no bonds",
                        m->horizon, dx);
    } else if (hf * hf * PI > (double)VL_PERI_MAX_BONDS_PER_NODE) {
        vl_problems_add(probs, hptr, "horizon / spacing = %g gives about %.3g bonds per node "
                        "(at most %ld)", hf, hf * hf * PI, (long)VL_PERI_MAX_BONDS_PER_NODE);
    } else {
        vl_peri_lattice_sums(hf, &bonds, NULL, NULL); /* for the message */
        double bytes = vl_peri_bytes_estimate(s);
        if (bytes > VL_PERI_MAX_BYTES)
            vl_problems_add(probs, "/geometry/spacing",
                            "the lattice needs about %.3g GiB (%.3g nodes, %ld bonds each); "
                            "the limit is %.3g GiB", bytes / 1073741824.0, nodes, bonds,
                            VL_PERI_MAX_BYTES / 1073741824.0);
    }
}

/* Each notch cuts the sheet and has a length. */
static void check_notches(const struct vl_geometry *g, struct vl_problems *probs)
{
    for (int k = 0; k < g->n_notches; k++) {
        const struct vl_notch *n = &g->notches[k];
        int in = 0;
        for (int q = 0; q <= 64 && !in; q++) {
            double t = q / 64.0;
            in = vl_sheet_inside(g, n->from[0] + t * (n->to[0] - n->from[0]),
                              n->from[1] + t * (n->to[1] - n->from[1]));
        }
        char ptr[64];
        snprintf(ptr, sizeof ptr, "/geometry/notches/%d", k);
        if (!in)
            vl_problems_add(probs, ptr, "the notch does not cut the sheet (it lies outside it)");
        double len = hypot(n->to[0] - n->from[0], n->to[1] - n->from[1]);
        if (!(len > 0.0))
            vl_problems_add(probs, ptr, "the notch has zero length");
    }
}

/* At most one impactor, not smaller than the spacing, starting outside the sheet. */
static void check_impactors(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_geometry *g = &s->geom;
    double dx = g->spacing;
    int n_imp = 0;
    for (int k = 0; k < s->n_loads; k++) {
        const struct vl_load *ld = &s->loads[k];
        if (ld->type != VL_LOAD_IMPACTOR)
            continue;
        char ptr[64];
        snprintf(ptr, sizeof ptr, "/loads/%d", k);
        if (++n_imp > 1)
            vl_problems_add(probs, ptr, "at most one impactor per scene");
        if (ld->radius < dx) {
            char rp[80];
            snprintf(rp, sizeof rp, "%s/radius", ptr);
            vl_problems_add(probs, rp,
                            "impactor radius %g m is below the lattice spacing %g m: it would "
                            "pass between the nodes", ld->radius, dx);
        }
        if (fabs(ld->position[2]) < ld->radius &&
            over_sheet(g, ld->position[0], ld->position[1], 0.0)) {
            char pp[80];
            snprintf(pp, sizeof pp, "%s/position", ptr);
            vl_problems_add(probs, pp, "the impactor starts inside the sheet (|z| = %g m < "
                            "radius %g m)", fabs(ld->position[2]), ld->radius);
        }
    }
}

/* The time step: dt within the stable bound, end_time within the step limit, damping stable. */
static void check_step(const struct vl_scene *s, double nodes, struct vl_problems *probs)
{
    /* the exact bound of the lattice when it is small enough to build here, else the interior
     * estimate (an interior node is the stiffest, so the estimate never exceeds the bound) */
    double dt_stable = vl_peri_dt_stable_estimate(s);
    if (nodes <= VALIDATE_BUILD_MAX_NODES && probs->n == 0) {
        struct vl_peri_plan *p = NULL;
        struct vl_error e = {0};
        const int rc = vl_peri_plan_new(s, 1, &p, &e);
        if (rc == VL_OK)
            dt_stable = vl_peri_dt_stable(p);
        else if (rc == VL_ESPEC) /* a condition's resolution on the lattice (velum/conditions.h) */
            vl_cond_problem(&e, probs);
        vl_peri_plan_free(p);
    }
    if (!s->solver.dt_auto && s->solver.dt > dt_stable)
        vl_problems_add(probs, "/solver/dt",
                        "dt = %g s is above the stable step bound %g s of this lattice "
                        "(use \"auto\" or at most %g s)", s->solver.dt, dt_stable, dt_stable);
    double dt = s->solver.dt_auto ? dt_stable * s->solver.safety : s->solver.dt;
    if (dt > 0.0 && s->solver.end_time / dt > (double)VL_PERI_MAX_STEPS)
        vl_problems_add(probs, "/solver/end_time",
                        "end_time %g s needs %.3g steps of %g s (at most %ld)", s->solver.end_time,
                        s->solver.end_time / dt, dt, (long)VL_PERI_MAX_STEPS);
    const json_t *dz = json_object_get(json_object_get(s->spec, "solver"), "damping");
    if (json_is_number(dz) && dt > 0.0 && json_number_value(dz) * dt >= 1.0)
        vl_problems_add(probs, "/solver/damping",
                        "damping %g 1/s times the step %g s is not below 1 (unstable damping)",
                        json_number_value(dz), dt);
}

/* Output fields the scene can have. */
static void check_fields(const struct vl_scene *s, struct vl_problems *probs)
{
    const struct vl_peri_material *m = &s->pmat;
    int has_frac = m->has_critical_stretch || m->has_fracture_energy;
    if ((s->output.fields & VL_FIELD_PLASTIC_STRETCH) && !m->has_plastic)
        vl_problems_add(probs, "/output/fields", "plastic_stretch needs a plastic material");
    if ((s->output.fields & VL_FIELD_DAMAGE) && !has_frac)
        vl_problems_add(probs, "/output/fields",
                        "damage needs fracture (critical_stretch or fracture_energy)");
    if ((s->output.fields & VL_FIELD_TEMPERATURE) && s->temp.type == VL_TEMP_NONE)
        vl_problems_add(probs, "/output/fields", "temperature needs a temperature field");
    if (s->output.fields & (VL_FIELD_STATE | VL_FIELD_TENSION | VL_FIELD_STRETCH))
        vl_problems_add(probs, "/output/fields",
                        "state, tension and stretch are membrane fields");
}

/* One bond law per material (bond_law.h: the members that ask for one). */
static void check_law(const struct vl_scene *s, struct vl_problems *probs)
{
    if (s->pmat.has_viscoelastic && s->pmat.has_plastic) {
        vl_problems_add(probs, "/material/plastic",
                        "viscoelastic and plastic bonds cannot be combined in one material");
        return;
    }
    const struct vl_peri_bond_law *law = NULL;
    struct vl_error e;
    memset(&e, 0, sizeof e);
    if (vl_peri_bond_law_select(s, &law, &e) != VL_OK)
        vl_problems_add(probs, "/material", "%s", e.msg);
}

void vl_peri_validate(const struct vl_scene *s, struct vl_problems *probs)
{
    if (s->model != VL_MODEL_PERIDYNAMIC)
        return;
    const struct vl_geometry *g = &s->geom;
    const struct vl_peri_material *m = &s->pmat;
    double dx = g->spacing;
    if (!(dx > 0.0) || !(m->horizon > 0.0))
        return; /* the schema reported it */
    double nodes = vl_geometry_area(g) / (dx * dx);
    check_lattice(s, nodes, probs);
    check_law(s, probs);
    check_notches(g, probs);
    check_impactors(s, probs);
    vl_peri_bend_clamp_check(s, probs); /* clamps on regions and meshes (bending.c) */
    check_step(s, nodes, probs); /* after the others: it builds the lattice only when they pass */
    /* a lattice too large to build here: its points' nearest nodes without it */
    if (nodes > VALIDATE_BUILD_MAX_NODES && probs->n == 0)
        vl_cond_check_points(s, vl_peri_lattice_nearest, (void *)g, probs);
    /* and what its conditions fight over, on the nodes of their bands (peri_cond_validate.c) */
    if (nodes > VALIDATE_BUILD_MAX_NODES && probs->n == 0 && vl_cond_scene_partial(s))
        vl_peri_validate_large_conditions(s, probs);
    check_fields(s, probs);
    if (s->reference == VL_REF_WAVE_SPEED)
        check_wave_speed(s, probs);
    if (s->reference == VL_REF_GRIFFITH)
        vl_peri_griffith_validate(s, probs);
}
