/* SPDX-License-Identifier: MIT */
/* scene/scene.c: job spec -> validated, typed scene (docs/job-spec.md).
 *
 * Order: parse (duplicate keys rejected, size and depth bounded) -> JSON Schema with defaults
 * (jschema.c, the embedded job-spec.schema.json) -> typed extraction -> cross-field checks that
 * a schema cannot state (geometry consistency, conflicting edges, temperature range, reference
 * fit, study variants) -> the model's own checks, which the model registry names (velum/model.h). Every
 * problem is collected; nothing stops at the first. */
#include "velum/common.h"
#include "velum/scene.h"

#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "jschema.h"
#include "velum/jsonread.h"
#include "scene_mesh.h"
#include "scene_region.h"
#include "velum/field_list.h"
#include "velum/mesh_shape.h"
#include "velum/conditions.h"
#include "velum/model.h"

extern const char vl_schema_text_data[];


const char *vl_scene_schema_text(void)
{
    return vl_schema_text_data;
}

/* The parsed schema, built once per process and read-only after that (jansson reads and its
 * atomic reference counts are thread-safe), so the daemon's threads validate concurrently
 * without parsing 60 kB of schema per request. Immutable once set: not mutable global state.
 * Loaded under a mutex rather than pthread_once so that a load that ran out of memory is
 * retried by the next parse instead of failing every later one (tests/unit/test_fault_alloc). */
static pthread_mutex_t schema_mu = PTHREAD_MUTEX_INITIALIZER;
static json_t *schema_doc;
static struct vl_jschema *schema_compiled; /* its keyword table (jschema.h); NULL until built */

/* The schema (borrowed, static), or NULL with *oom set when the load ran out of memory; *tab
 * its compiled form, or NULL when that ran out of memory (validation then reads the document). */
static json_t *schema_get(int *oom, json_error_t *jerr, const struct vl_jschema **tab)
{
    pthread_mutex_lock(&schema_mu);
    if (schema_doc == NULL)
        schema_doc = json_loads(vl_schema_text_data, 0, jerr);
    if (schema_doc != NULL && schema_compiled == NULL)
        schema_compiled = vl_jschema_compile(schema_doc);
    json_t *d = schema_doc;
    *tab = schema_compiled;
    pthread_mutex_unlock(&schema_mu);
    *oom = d == NULL && (json_error_code(jerr) == json_error_out_of_memory || jerr->text[0] == '\0');
    return d;
}

static const char *const edge_names[VL_EDGE_COUNT] = {"left", "right", "bottom", "top",
                                                      "outer", "inner", "all", "corners"};

const char *vl_edge_name(enum vl_edge e)
{
    return (e >= 0 && e < VL_EDGE_COUNT) ? edge_names[e] : "?";
}

static const char *const ref_names[] = {"none", "uniaxial", "equibiaxial", "lame_annulus",
                                        "hencky", "spherical_balloon", "thermal_slack",
                                        "wave_speed", "griffith", "hencky_svk",
                                        "inflated_disk"};

const char *vl_reference_name(enum vl_reference r)
{
    return ((int)r >= 0 && (size_t)r < sizeof ref_names / sizeof ref_names[0]) ? ref_names[r]
                                                                               : "?";
}

static int lookup(const char *s, const char *const *names, int n)
{
    for (int i = 0; i < n; i++) {
        if (s != NULL && strcmp(s, names[i]) == 0)
            return i;
    }
    return -1;
}

/* --- small typed readers over the (already schema-checked) normalized document --- */

/* the model registry's typed readers (velum/model.h), by short names for the many reads here */
static double num(const json_t *o, const char *key, double dflt)
{
    return vl_spec_num(o, key, dflt);
}

/* A JSON number as an integer count, saturated: the extraction runs even on a spec whose
 * structure failed (to list every problem), so a cells or frames value of 1e300 reaches it, and
 * converting an out-of-range double to int is undefined behaviour (found by tests/fuzz). The
 * schema has already reported such a value; the saturated one only has to be harmless. */
static long clamp_count(double v, long lo, long hi)
{
    if (!(v >= (double)lo))
        return lo; /* also NaN */
    if (!(v <= (double)hi))
        return hi;
    return (long)v;
}

static const char *str(const json_t *o, const char *key)
{
    return vl_spec_str(o, key);
}

static void vec(const json_t *o, const char *key, double *out, size_t n)
{
    const json_t *a = json_object_get(o, key);
    for (size_t i = 0; i < n; i++) {
        const json_t *v = json_array_get(a, i);
        if (json_is_number(v))
            out[i] = json_number_value(v);
    }
}

static int json_depth(const json_t *j)
{
    int d = 0;
    if (json_is_object(j)) {
        const char *k;
        const json_t *v;
        json_object_foreach((json_t *)j, k, v) {
            int c = json_depth(v);
            if (c > d)
                d = c;
        }
        return d + 1;
    }
    if (json_is_array(j)) {
        size_t i;
        const json_t *v;
        json_array_foreach(j, i, v) {
            int c = json_depth(v);
            if (c > d)
                d = c;
        }
        return d + 1;
    }
    return 0;
}

/* --- typed extraction --- */

static void read_geometry(const json_t *g, struct vl_geometry *G)
{
    static const char *const shapes[] = {"rectangle", "disk", "annulus", "region", "mesh"};
    G->shape = (enum vl_shape)lookup(str(g, "shape"), shapes, 5);
    G->width = num(g, "width", 0);
    G->height = num(g, "height", 0);
    G->radius = num(g, "radius", 0);
    G->inner_radius = num(g, "inner_radius", 0);
    G->outer_radius = num(g, "outer_radius", 0);
    const json_t *cells = json_object_get(g, "cells");
    for (int i = 0; i < 2; i++)
        G->cells[i] = (int)clamp_count(json_number_value(json_array_get(cells, (size_t)i)), 0, INT_MAX);
    G->spacing = num(g, "spacing", 0);
    G->splits = (int)num(g, "splits", 0);
    const json_t *notches = json_object_get(g, "notches");
    size_t i;
    const json_t *n;
    json_array_foreach(notches, i, n) {
        if (i >= VL_MAX_NOTCHES)
            break;
        vec(n, "from", G->notches[i].from, 2);
        vec(n, "to", G->notches[i].to, 2);
        G->n_notches = (int)i + 1;
    }
    if (G->shape == VL_SHAPE_REGION)
        vl_scene_region_read(g, &G->region);
}

static void read_temperature(const json_t *t, struct vl_temperature *T)
{
    static const char *const types[] = {"uniform", "linear", "radial", "gaussian", "conduction"};
    if (t == NULL) {
        T->type = VL_TEMP_NONE;
        return;
    }
    T->type = (enum vl_temp_type)(lookup(str(t, "type"), types, 5) + 1);
    T->value = num(t, "value", 0);
    vec(t, "gradient", T->gradient, 2);
    T->inner = num(t, "inner", 0);
    T->outer = num(t, "outer", 0);
    T->ambient = num(t, "ambient", 0);
    T->peak = num(t, "peak", 0);
    vec(t, "center", T->center, 2);
    T->width = num(t, "width", 0);
    if (T->type == VL_TEMP_CONDUCTION) {
        T->ambient = num(t, "ambient", 3.0);
        T->source = num(t, "source", 0);
        T->solar_flux = num(t, "solar_flux", 0);
        T->sun_angle = num(t, "sun_angle", 0);
        T->absorptivity = num(t, "absorptivity", 0);
        T->emissivity_front = num(t, "emissivity_front", 0);
        T->emissivity_back = num(t, "emissivity_back", 0);
        T->tolerance = num(t, "tolerance", 1e-10);
        size_t i;
        const json_t *e;
        json_array_foreach(json_object_get(t, "edges"), i, e) {
            if (i >= VL_MAX_TEMP_EDGES)
                break;
            int k = lookup(str(e, "edge"), edge_names, VL_EDGE_COUNT);
            T->edges[i].edge = k < 0 ? VL_EDGE_ALL : (enum vl_edge)k;
            /* a region's or mesh's named segment: resolved by scene_region.c, scene_mesh.c */
            T->edges[i].segment = k == VL_EDGE_ALL ? 0 : -1;
            T->edges[i].is_flux = str(e, "type") != NULL && strcmp(str(e, "type"), "flux") == 0;
            T->edges[i].value = num(e, "value", 0);
            T->n_edges = (int)i + 1;
        }
    }
}

static void read_load(const json_t *l, struct vl_load *L)
{
    static const char *const types[] = {"pressure", "traction", "gravity", "impactor", "point"};
    L->type = (enum vl_load_type)lookup(str(l, "type"), types, 5);
    const json_t *v = json_object_get(l, "value");
    if (json_is_number(v))
        L->value = json_number_value(v);
    else
        vec(l, "value", L->vec, 3);
    L->has_normal = json_object_get(l, "normal") != NULL;
    L->normal = num(l, "normal", 0);
    int e = lookup(str(l, "edge"), edge_names, VL_EDGE_COUNT);
    L->edge = e < 0 ? VL_EDGE_ALL : (enum vl_edge)e;
    L->radius = num(l, "radius", 0);
    L->mass = num(l, "mass", 0);
    vec(l, "position", L->position, 3);
    vec(l, "velocity", L->velocity, 3);
    L->ramp = num(l, "ramp", 0);
    vl_cond_read_load(l, L); /* a point load's point and tolerance */
}

static void read_bc(const json_t *b, struct vl_bc *B)
{
    static const char *const types[] = {"fixed", "displace", "rotate", "stretch", "velocity",
                                        "clamped"};
    int t = lookup(str(b, "type"), types, 6);
    B->clamped = t == 5; /* a clamped edge is held as a fixed one (docs/bending.md) */
    B->type = (enum vl_bc_type)(t == 5 ? VL_BC_FIXED : t);
    int e = lookup(str(b, "edge"), edge_names, VL_EDGE_COUNT);
    B->edge = e < 0 ? VL_EDGE_ALL : (enum vl_edge)e;
    vec(b, "value", B->value, json_array_size(json_object_get(b, "value")) >= 3 ? 3 : 2);
    B->angle = num(b, "angle", 0);
    B->depth = num(b, "depth", 0);
    B->period = num(b, "period", 0);
    vl_cond_read_bc(b, B); /* components, from/to, point (scene_conditions.c) */
}

/* The fields a scene has (the default of output.fields). */
static unsigned scene_fields(const struct vl_scene *s)
{
    unsigned f = vl_fields_default(); /* the output-field registry (velum/field_list.h) */
    if (s->temp.type != VL_TEMP_NONE)
        f |= VL_FIELD_TEMPERATURE;
    const struct vl_model_def *model = vl_model_get(s->model);
    if (model != NULL)
        f |= model->fields(s); /* what the model's run can write (velum/model.h) */
    return f;
}

static void extract(struct vl_scene *s)
{
    const json_t *d = s->spec;
    const struct vl_model_def *model = vl_model_lookup(str(d, "model"));
    s->model = vl_model_id(str(d, "model")); /* VL_MODEL_NONE: the schema reported it */
    snprintf(s->name, sizeof s->name, "%s", str(d, "name") ? str(d, "name") : "");
    read_geometry(json_object_get(d, "geometry"), &s->geom);
    if (model != NULL && model->read_material != NULL) /* the model reads its own material */
        model->read_material(s, json_object_get(d, "material"));
    read_temperature(json_object_get(d, "temperature"), &s->temp);
    size_t i;
    const json_t *v;
    json_array_foreach(json_object_get(d, "loads"), i, v) {
        if (i >= VL_MAX_LOADS)
            break;
        read_load(v, &s->loads[i]);
        s->n_loads = (int)i + 1;
    }
    json_array_foreach(json_object_get(d, "boundary"), i, v) {
        if (i >= VL_MAX_BCS)
            break;
        read_bc(v, &s->bcs[i]);
        s->n_bcs = (int)i + 1;
        /* a clamped edge without depth: the default (the first node row at least horizon +
         * 1.21 spacing inside the edge), written into the normalized spec */
        struct vl_bc *B = &s->bcs[i];
        if (B->clamped && json_object_get(v, "depth") == NULL && s->geom.spacing > 0 &&
            s->pmat.horizon > 0 && model != NULL && model->clamp_default_depth != NULL) {
            B->depth = model->clamp_default_depth(s, B);
            json_object_set_new((json_t *)v, "depth", json_real(B->depth)); /* checked: parse_doc */
        }
    }
    const json_t *ini = json_object_get(d, "initial");
    s->initial.stretch[0] = s->initial.stretch[1] = 1.0;
    vec(ini, "stretch", s->initial.stretch, 2);
    s->initial.perturbation = num(ini, "perturbation", 0);
    vec(ini, "velocity", s->initial.velocity, 3);
    s->initial.curvature = num(ini, "curvature", 0);

    const json_t *so = json_object_get(d, "solver");
    s->solver.damping = (str(so, "damping") && strcmp(str(so, "damping"), "viscous") == 0)
                            ? VL_DAMP_VISCOUS
                            : VL_DAMP_KINETIC;
    s->solver.tolerance = num(so, "tolerance", 1e-8);
    s->solver.max_steps = clamp_count(num(so, "max_steps", 200000), 0, LONG_MAX / 2);
    s->solver.load_steps = (int)clamp_count(num(so, "load_steps", 1), 0, INT_MAX);
    s->solver.end_time = num(so, "end_time", 0);
    const json_t *dt = json_object_get(so, "dt");
    s->solver.dt_auto = !json_is_number(dt);
    s->solver.dt = json_is_number(dt) ? json_number_value(dt) : 0;
    s->solver.safety = num(so, "safety", 0.8);
    s->solver.threads = (int)clamp_count(num(so, "threads", 1), 0, INT_MAX);
    s->solver.timeout = num(so, "timeout", 0);
    s->solver.checkpoint_interval = num(so, "checkpoint_interval", 120);
    s->solver.sequencing = !json_is_false(json_object_get(so, "sequencing"));
    s->solver.nonlinear_cg = str(so, "method") && strcmp(str(so, "method"), "nonlinear_cg") == 0;
    s->solver.directional_masses = !(str(so, "masses") && strcmp(str(so, "masses"), "isotropic") == 0);
    s->solver.damping_rate = json_is_number(json_object_get(so, "damping")) ? num(so, "damping", 0) : 0;

    const json_t *out = json_object_get(d, "output");
    s->output.frames = (int)clamp_count(num(out, "frames", 1), 0, INT_MAX);
    const json_t *fields = json_object_get(out, "fields");
    if (fields != NULL) {
        json_array_foreach(fields, i, v)
            s->output.fields |= vl_field_lookup(json_string_value(v));
    } else {
        s->output.fields = scene_fields(s);
    }
    const json_t *ref = json_object_get(d, "reference");
    int r = lookup(str(ref, "solution"), ref_names, (int)(sizeof ref_names / sizeof ref_names[0]));
    s->reference = r < 0 ? VL_REF_NONE : (enum vl_reference)r;
    const json_t *st = json_object_get(d, "study");
    if (st != NULL) {
        s->has_study = 1;
        snprintf(s->study_parameter, sizeof s->study_parameter, "%s", str(st, "parameter"));
        s->study_values = json_object_get(st, "values");
    }
}

/* Writes output.fields into the normalized spec when it was left to the default. */
static int normalize_fields(struct vl_scene *s)
{
    json_t *out = json_object_get(s->spec, "output");
    if (!json_is_object(out) || json_object_get(out, "fields") != NULL)
        return 0;
    json_t *arr = json_array();
    if (arr == NULL)
        return -1;
    unsigned b;
    for (size_t i = 0; (b = vl_field_bit_at(i)) != 0; i++) {
        if ((s->output.fields & b) && json_array_append_new(arr, json_string(vl_field_name(b))) != 0) {
            json_decref(arr);
            return -1;
        }
    }
    return json_object_set_new(out, "fields", arr);
}

/* 1 when every clamped edge has its depth in the normalized spec: given, or the default extract
 * writes there (a valid scene's clamped edges all have one; a failed write would lose it). */
static int clamp_depths_written(const struct vl_scene *s)
{
    size_t i;
    const json_t *v;
    json_array_foreach(json_object_get(s->spec, "boundary"), i, v) {
        if (i < (size_t)s->n_bcs && s->bcs[i].clamped && json_object_get(v, "depth") == NULL)
            return 0;
    }
    return 1;
}

/* --- cross-field checks --- */

double vl_scene_temperature_at(const struct vl_scene *s, const double X[2], double fallback)
{
    const struct vl_temperature *T = &s->temp;
    switch (T->type) {
    case VL_TEMP_NONE:
        return fallback;
    case VL_TEMP_UNIFORM:
        return T->value;
    case VL_TEMP_LINEAR:
        return T->value + T->gradient[0] * X[0] + T->gradient[1] * X[1];
    case VL_TEMP_RADIAL: {
        /* steady conduction in an annulus: T(r) = Ti + (To - Ti) ln(r/a)/ln(b/a) */
        double a = s->geom.inner_radius, b = s->geom.outer_radius;
        double r = hypot(X[0], X[1]);
        if (r < a)
            r = a;
        return T->inner + (T->outer - T->inner) * log(r / a) / log(b / a);
    }
    case VL_TEMP_GAUSSIAN: {
        double dx = X[0] - T->center[0], dy = X[1] - T->center[1];
        return T->ambient + (T->peak - T->ambient) * exp(-(dx * dx + dy * dy) / (T->width * T->width));
    }
    case VL_TEMP_CONDUCTION:
        return fallback; /* a solved field: velum/thermal.h */
    }
    return fallback;
}

/* The extreme temperatures over the sheet (exact for these fields: linear is extreme at the
 * domain's extreme points, radial and gaussian between their two parameters). */
static void temperature_range(const struct vl_scene *s, double *lo, double *hi)
{
    const struct vl_temperature *T = &s->temp;
    *lo = *hi = T->value;
    if (T->type == VL_TEMP_RADIAL) {
        *lo = fmin(T->inner, T->outer);
        *hi = fmax(T->inner, T->outer);
    } else if (T->type == VL_TEMP_GAUSSIAN) {
        *lo = fmin(T->ambient, T->peak);
        *hi = fmax(T->ambient, T->peak);
    } else if (T->type == VL_TEMP_LINEAR) {
        double pts[8][2];
        int n = 0;
        const struct vl_geometry *G = &s->geom;
        if (G->shape == VL_SHAPE_RECTANGLE) {
            double c[4][2] = {{0, 0}, {G->width, 0}, {0, G->height}, {G->width, G->height}};
            memcpy(pts, c, sizeof c);
            n = 4;
        } else {
            double R = G->shape == VL_SHAPE_DISK ? G->radius : G->outer_radius;
            double g = hypot(T->gradient[0], T->gradient[1]);
            double ux = g > 0 ? T->gradient[0] / g : 1, uy = g > 0 ? T->gradient[1] / g : 0;
            pts[0][0] = R * ux;
            pts[0][1] = R * uy;
            pts[1][0] = -R * ux;
            pts[1][1] = -R * uy;
            n = 2;
        }
        for (int i = 0; i < n; i++) {
            double t = vl_scene_temperature_at(s, pts[i], 0);
            *lo = fmin(*lo, t);
            *hi = fmax(*hi, t);
        }
    }
}

static void check_geometry(const struct vl_scene *s, struct vl_problems *p)
{
    const struct vl_geometry *G = &s->geom;
    if (G->shape == VL_SHAPE_ANNULUS && !(G->inner_radius < G->outer_radius))
        vl_problems_add(p, "/geometry/inner_radius", "must be < outer_radius (%g)",
                        G->outer_radius);
    const struct vl_model_def *model = vl_model_get(s->model);
    if (model != NULL && model->check_geometry != NULL)
        model->check_geometry(s, p); /* the model's own grid limits (velum/model.h) */
}

static void check_edges(const struct vl_scene *s, struct vl_problems *p)
{
    int owner[VL_EDGE_COUNT];
    for (int e = 0; e < VL_EDGE_COUNT; e++)
        owner[e] = -1;
    for (int i = 0; i < s->n_bcs; i++) {
        enum vl_edge e = s->bcs[i].edge;
        if (vl_cond_partial(&s->bcs[i]))
            continue; /* checked node by node where the grid is built (velum/conditions.h) */
        char ptr[64];
        snprintf(ptr, sizeof ptr, "/boundary/%d/edge", i);
        if (owner[e] >= 0) {
            vl_problems_add(p, ptr, "edge %s already has a condition (/boundary/%d)",
                            vl_edge_name(e), owner[e]);
        } else if (e != VL_EDGE_ALL && owner[VL_EDGE_ALL] >= 0) {
            vl_problems_add(p, ptr, "edge all already has a condition (/boundary/%d)",
                            owner[VL_EDGE_ALL]);
        } else if (e == VL_EDGE_ALL) {
            for (int k = 0; k < VL_EDGE_COUNT; k++) {
                if (owner[k] >= 0) {
                    vl_problems_add(p, ptr, "conflicts with the condition on edge %s (/boundary/%d)",
                                    vl_edge_name((enum vl_edge)k), owner[k]);
                    break;
                }
            }
        }
        if (owner[e] < 0)
            owner[e] = i;
    }
    const struct vl_model_def *model = vl_model_get(s->model);
    if (model != NULL && model->check_loads != NULL)
        model->check_loads(s, p); /* what the model's loads may be (velum/model.h) */
    for (int i = 0; i < s->n_loads; i++) {
        const struct vl_load *L = &s->loads[i];
        if (L->type != VL_LOAD_TRACTION)
            continue;
        int o = owner[L->edge] >= 0 ? owner[L->edge] : owner[VL_EDGE_ALL];
        if (o >= 0) {
            char ptr[64];
            snprintf(ptr, sizeof ptr, "/loads/%d/edge", i);
            vl_problems_add(p, ptr, "edge %s is prescribed by /boundary/%d; a traction there does nothing",
                            vl_edge_name(L->edge), o);
        }
    }
}

/* Room for the mirror image of a clamped edge of a built-in shape: the plate inside the clamp
 * line, across it (a region's or mesh's plate is checked where its lattice is built). */
static double clamp_room(const struct vl_scene *s, const struct vl_bc *B)
{
    const enum vl_edge e = B->edge;
    double room = 0.0;
    if (s->geom.shape == VL_SHAPE_RECTANGLE) {
        const int across = e == VL_EDGE_LEFT || e == VL_EDGE_RIGHT;
        const enum vl_edge opp = e == VL_EDGE_LEFT     ? VL_EDGE_RIGHT
                                 : e == VL_EDGE_RIGHT  ? VL_EDGE_LEFT
                                 : e == VL_EDGE_BOTTOM ? VL_EDGE_TOP
                                                       : VL_EDGE_BOTTOM;
        room = (across ? s->geom.width : s->geom.height) - B->depth;
        for (int k = 0; k < s->n_bcs; k++) {
            if (s->bcs[k].edge == opp && s->bcs[k].clamped)
                room -= s->bcs[k].depth;
        }
    } else if (s->geom.shape == VL_SHAPE_DISK) {
        room = s->geom.radius - B->depth;
    } else {
        room = s->geom.outer_radius - s->geom.inner_radius;
        for (int k = 0; k < s->n_bcs; k++) {
            if (s->bcs[k].clamped)
                room -= s->bcs[k].depth;
        }
    }
    return room;
}

/* Is the edge of a clamped condition one straight or circular edge? Region and mesh: one named
 * segment or group (not all; a name the shape lacks was reported where names resolve). Adds
 * the problem; returns 0 when there is one. */
static int clamp_edge_ok(const struct vl_scene *s, int i, struct vl_problems *p)
{
    const struct vl_bc *B = &s->bcs[i];
    const enum vl_shape sh = s->geom.shape;
    char ptr[64];
    snprintf(ptr, sizeof ptr, "/boundary/%d/edge", i);
    if (sh == VL_SHAPE_REGION || sh == VL_SHAPE_MESH) {
        if (B->at_point)
            return 0; /* a point, not a segment: vl_cond_check reported it */
        if (B->segment == 0)
            vl_problems_add(p, ptr, "a clamped edge is one %s (a straight line or a circular arc), "
                                    "not all", sh == VL_SHAPE_REGION ? "segment" : "group");
        return B->segment > 0;
    }
    const enum vl_edge e = B->edge;
    const int ok = sh == VL_SHAPE_RECTANGLE
                       ? (e == VL_EDGE_LEFT || e == VL_EDGE_RIGHT || e == VL_EDGE_BOTTOM ||
                          e == VL_EDGE_TOP)
                       : sh == VL_SHAPE_DISK ? e == VL_EDGE_OUTER
                                             : (e == VL_EDGE_OUTER || e == VL_EDGE_INNER);
    if (!ok)
        vl_problems_add(p, ptr, "a clamped edge is one straight or circular edge (rectangle: "
                                "left, right, bottom, top; disk: outer; annulus: inner, "
                                "outer), not %s",
                        vl_edge_name(e));
    return ok;
}

/* Clamped edges (docs/bending.md, "Boundaries"): peridynamic sheets with bending, one straight
 * or circular edge (a region's segment, a mesh's group), a layer deeper than a horizon. What
 * needs the geometry of a segment or group (a group that is one line or arc, the corners, the
 * mirror images in the plate) is the peridynamic validation's (vl_peri_bend_clamp_check). */
static void check_clamped(const struct vl_scene *s, struct vl_problems *p)
{
    const struct vl_model_def *model = vl_model_get(s->model);
    for (int i = 0; i < s->n_bcs; i++) {
        const struct vl_bc *B = &s->bcs[i];
        if (!B->clamped)
            continue;
        char ptr[64];
        snprintf(ptr, sizeof ptr, "/boundary/%d/type", i);
        if (model == NULL || model->clamp_min_depth == NULL) {
            vl_problems_add(p, ptr, "clamped edges are for peridynamic sheets with "
                                    "material.bending; a membrane has no bending stiffness");
            continue;
        }
        if (!s->pmat.bending) {
            vl_problems_add(p, ptr, "a clamped edge needs material.bending: true (without "
                                    "bending a clamp is a fixed edge)");
            continue;
        }
        if (!clamp_edge_ok(s, i, p))
            continue;
        const double dmin = model->clamp_min_depth(s);
        if (s->geom.spacing > 0 && B->depth < dmin * (1.0 - 1e-9)) {
            snprintf(ptr, sizeof ptr, "/boundary/%d/depth", i);
            vl_problems_add(p, ptr, "a clamped edge needs depth >= horizon + 1.21 spacing = %g m, "
                                    "room for the mirror image of the plate (default %g m)",
                            dmin, model->clamp_default_depth(s, B));
            continue;
        }
        if (s->geom.shape == VL_SHAPE_REGION || s->geom.shape == VL_SHAPE_MESH)
            continue;
        /* the plate inside the line must hold the mirror image of the layer */
        const double room = clamp_room(s, B);
        if (room < B->depth) {
            snprintf(ptr, sizeof ptr, "/boundary/%d/depth", i);
            vl_problems_add(p, ptr, "the plate inside the clamp line is %g m across, less than the "
                                    "clamp's depth %g m: no room for its mirror image",
                            room, B->depth);
        }
    }
}

static void check_temperature(const struct vl_scene *s, struct vl_problems *p)
{
    if (s->temp.type == VL_TEMP_NONE || s->temp.type == VL_TEMP_CONDUCTION)
        return; /* a conduction field is checked once solved (vl_thermal_validate) */
    double lo, hi;
    temperature_range(s, &lo, &hi);
    if (!(lo > 0))
        vl_problems_add(p, "/temperature", "the field falls to %g K on the sheet; it must stay above 0 K", lo);
    const struct vl_model_def *model = vl_model_get(s->model);
    if (model != NULL && model->check_temperature != NULL)
        model->check_temperature(s, lo, hi, "", p); /* the model's material in that range */
}

static void check_output(const struct vl_scene *s, struct vl_problems *p)
{
    /* the fields every scene has, and those the model or the temperature field gives; the
     * registry says why a scene lacks any other */
    unsigned has = scene_fields(s) | vl_fields_every();
    unsigned extra = s->output.fields & ~has;
    unsigned b;
    for (size_t i = 0; (b = vl_field_bit_at(i)) != 0; i++) {
        if (extra & b)
            vl_problems_add(p, "/output/fields", "%s: %s", vl_field_name(b), vl_field_missing(b));
    }
}

/* Does the reference problem match the scene? (contract 3: 422 where it does not) Each reference
 * belongs to a model, whose check says so also on another model's scene (velum/model.h). */
static void check_reference(const struct vl_scene *s, struct vl_problems *p)
{
    if (s->reference == VL_REF_NONE)
        return;
    for (int k = 0; k < vl_model_count(); k++) {
        const struct vl_model_def *m = vl_model_at(k);
        if (m->check_reference != NULL)
            m->check_reference(s, p);
    }
}

enum vl_shape vl_scene_axisym_shape(const struct vl_scene *s)
{
    return s->geom.shape == VL_SHAPE_REGION ? vl_scene_region_axisym(s) : s->geom.shape;
}

static int parse_doc(json_t *doc, const struct vl_mesh_source *src, struct vl_scene **out,
                     struct vl_problems *probs, struct vl_error *err, int depth, int take);

/* 1 when none of the first n problems lies in one of the top-level sections keys (NULL-ended);
 * a problem at the root ("") taints everything. */
static int sections_clean(const struct vl_problems *p, size_t n, const char *const *keys)
{
    for (size_t i = 0; i < n; i++) {
        const char *ptr = p->items[i].pointer;
        if (ptr[0] == '\0')
            return 0;
        for (const char *const *k = keys; *k != NULL; k++) {
            size_t len = strlen(*k);
            if (ptr[0] == '/' && strncmp(ptr + 1, *k, len) == 0 &&
                (ptr[1 + len] == '\0' || ptr[1 + len] == '/'))
                return 0;
        }
    }
    return 1;
}

/* Each study value must give a valid spec; its problems are reported under /study/values/i. */
static void check_study(const struct vl_scene *s, const struct vl_mesh_source *src,
                        struct vl_problems *p, int depth)
{
    if (!s->has_study)
        return;
    const char *path = s->study_parameter;
    if (strncmp(path, "study", 5) == 0 || strncmp(path, "model", 5) == 0) {
        vl_problems_add(p, "/study/parameter", "cannot sweep %s", path);
        return;
    }
    size_t i;
    const json_t *v;
    json_array_foreach(s->study_values, i, v) {
        json_t *variant = vl_scene_study_variant(s->spec, path, v);
        char ptr[64];
        snprintf(ptr, sizeof ptr, "/study/values/%zu", i);
        if (variant == NULL) {
            /* NULL is also what a failed copy gives: tell the two apart with one more copy */
            json_t *probe = json_deep_copy(s->spec);
            if (probe == NULL)
                p->oom = 1;
            else
                vl_problems_add(p, "/study/parameter", "%s is not a path of objects in the spec",
                                path);
            json_decref(probe);
            return;
        }
        struct vl_problems inner;
        vl_problems_init(&inner);
        struct vl_scene *sub = NULL;
        struct vl_error e = {0};
        int rc = parse_doc(variant, src, &sub, &inner, &e, depth + 1, 0);
        if (rc == VL_ESPEC) {
            for (size_t k = 0; k < inner.n; k++)
                vl_problems_add(p, ptr, "with %s = this value: %s: %s", path,
                                inner.items[k].pointer, inner.items[k].message);
        } else if (rc == VL_ENOMEM) {
            p->oom = 1;
        } else if (rc != VL_OK) {
            vl_problems_add(p, ptr, "%s", e.msg);
        }
        vl_scene_free(sub);
        vl_problems_free(&inner);
        json_decref(variant);
    }
}

json_t *vl_scene_study_variant(const json_t *spec, const char *dotted, const json_t *value)
{
    json_t *copy = json_deep_copy(spec);
    if (copy == NULL)
        return NULL;
    json_object_del(copy, "study");
    char buf[256];
    snprintf(buf, sizeof buf, "%s", dotted);
    json_t *node = copy;
    char *save = NULL;
    char *tok = strtok_r(buf, ".", &save);
    while (tok != NULL) {
        char *next = strtok_r(NULL, ".", &save);
        if (json_is_array(node)) {
            char *end;
            unsigned long idx = strtoul(tok, &end, 10);
            if (*end != '\0' || idx >= json_array_size(node))
                goto bad;
            if (next == NULL) {
                if (json_array_set_new(node, idx, json_deep_copy(value)) != 0)
                    goto bad; /* out of memory: a variant without its value is no variant */
                return copy;
            }
            node = json_array_get(node, idx);
        } else if (json_is_object(node)) {
            if (next == NULL) {
                if (json_object_set_new(node, tok, json_deep_copy(value)) != 0)
                    goto bad;
                return copy;
            }
            json_t *child = json_object_get(node, tok);
            if (child == NULL) {
                child = json_object();
                if (json_object_set_new(node, tok, child) != 0)
                    goto bad;
            }
            node = child;
        } else {
            goto bad;
        }
        tok = next;
    }
bad:
    json_decref(copy);
    return NULL;
}

/* Remembers where the scene's mesh references are read (a path that does not fit is kept
 * empty: the reference is then refused as without a source). */
static void keep_source(struct vl_scene *s, const struct vl_mesh_source *src)
{
    if (src == NULL)
        return;
    s->mesh_has_source = 1;
    s->mesh_max_bytes = src->max_bytes;
    if (src->dir != NULL && strlen(src->dir) < sizeof s->mesh_dir)
        snprintf(s->mesh_dir, sizeof s->mesh_dir, "%s", src->dir);
    if (src->store != NULL && strlen(src->store) < sizeof s->mesh_store)
        snprintf(s->mesh_store, sizeof s->mesh_store, "%s", src->store);
}

/* The scene of doc, which is copied (defaults are filled into the scene's own document); with
 * take, doc is the caller's own, read by no one else, and becomes the scene's without a copy.
 * src: where mesh references are read (NULL: none). */
/* A new scene, zeroed except its region's segment array (40 KiB of its 61): that array is
 * read only for a region shape, whose reader (vl_scene_region_read) zeroes the whole region
 * before it fills it, and only up to n_segments. Zeroing all of it was a third of the memset
 * of every submission, on a spec with a region or not. */
static struct vl_scene *scene_new(void)
{
    struct vl_scene *s = malloc(sizeof *s);
    if (s == NULL)
        return NULL;
    size_t a = offsetof(struct vl_scene, geom.region.seg);
    size_t b = a + sizeof s->geom.region.seg;
    memset(s, 0, a);
    memset((char *)s + b, 0, sizeof *s - b);
    return s;
}

static int parse_doc(json_t *doc, const struct vl_mesh_source *src, struct vl_scene **out,
                     struct vl_problems *probs, struct vl_error *err, int depth, int take)
{
    int rc = VL_OK;
    struct vl_scene *s = NULL;
    json_t *schema = NULL;
    *out = NULL;

    if (json_depth(doc) > VL_SPEC_MAX_DEPTH) {
        vl_problems_add(probs, "", "nested more than %d levels deep", VL_SPEC_MAX_DEPTH);
        VL_FAIL_GOTO(err, VL_ESPEC, "spec too deep");
    }
    json_error_t schema_error;
    int schema_oom = 0;
    const struct vl_jschema *schema_tab = NULL;
    schema = schema_get(&schema_oom, &schema_error, &schema_tab);
    if (schema == NULL && schema_oom)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory while loading the schema");
    if (schema == NULL)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "embedded schema does not parse: %s (line %d)", schema_error.text,
                     schema_error.line);
    s = scene_new();
    if (s == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    s->spec = take ? json_incref(doc) : json_deep_copy(doc);
    if (s->spec == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    keep_source(s, src);
    if (schema_tab != NULL)
        vl_jschema_check(schema_tab, s->spec, probs, 1);
    else
        vl_jschema_validate(schema, schema, s->spec, probs, 1);
    /* Cross-field checks run even when the structure has problems, each one only when every
     * section it reads is structurally sound, so one answer lists every problem it can. The
     * extraction tolerates missing keys (it reads zeros and NULL names). */
    size_t n_struct = probs->n;
    static const char *const k_geometry[] = {"geometry", "model", NULL};
    static const char *const k_edges[] = {"boundary", "loads", "geometry", "model", NULL};
    static const char *const k_clamp[] = {"boundary", "material", "geometry", "model", NULL};
    static const char *const k_temp[] = {"temperature", "material", "geometry", "model", NULL};
    static const char *const k_output[] = {"output", "material", "temperature", "model", NULL};
    static const char *const k_ref[] = {"reference", "material", "geometry", "loads", "boundary",
                                        "temperature", "model", NULL};
    extract(s);
    if (sections_clean(probs, n_struct, k_geometry))
        check_geometry(s, probs);
    if (sections_clean(probs, n_struct, k_geometry) && s->geom.shape == VL_SHAPE_MESH)
        VL_CHECK(vl_scene_mesh_load(s, src, probs, err)); /* the imported mesh (scene_mesh.c) */
    if (sections_clean(probs, n_struct, k_edges) && s->geom.shape == VL_SHAPE_REGION)
        vl_scene_region_check(s, probs); /* segments, their names, the outline (scene_region.c) */
    else if (s->geom.shape == VL_SHAPE_MESH && sections_clean(probs, n_struct, k_edges))
        vl_scene_mesh_check(s, probs); /* groups named by conditions and loads */
    else if (sections_clean(probs, n_struct, k_edges))
        check_edges(s, probs);
    if (sections_clean(probs, n_struct, k_edges))
        vl_cond_check(s, probs); /* components, from/to, points (scene_conditions.c) */
    if (sections_clean(probs, n_struct, k_clamp))
        check_clamped(s, probs);
    if (sections_clean(probs, n_struct, k_temp))
        check_temperature(s, probs);
    if (sections_clean(probs, n_struct, k_output))
        check_output(s, probs);
    if (sections_clean(probs, n_struct, k_ref))
        check_reference(s, probs);
    if (probs->n == 0) {
        const struct vl_model_def *model = vl_model_get(s->model);
        if (model != NULL)
            model->validate(s, probs); /* the model's own checks (velum/model.h) */
    }
    if (depth == 0 && probs->n == 0)
        check_study(s, src, probs, depth);
    if (probs->oom)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory while validating the spec");
    if (probs->n > 0)
        VL_FAIL_GOTO(err, VL_ESPEC, "the spec has %zu problem(s)", probs->n);
    if (normalize_fields(s) != 0 || !clamp_depths_written(s))
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    if (s->has_study)
        s->study_values = json_object_get(json_object_get(s->spec, "study"), "values");
    *out = s;
    s = NULL;
cleanup:
    if (probs->oom && rc == VL_ESPEC)
        rc = VL_FAIL(err, VL_ENOMEM, "out of memory while listing problems");
    vl_problems_sort(probs);
    vl_scene_free(s);
    return rc;
}

int vl_scene_variant_parse(const struct vl_scene *parent, const json_t *variant,
                           struct vl_scene **out, struct vl_problems *probs,
                           struct vl_error *err)
{
    struct vl_mesh_source src = {parent->mesh_dir[0] ? parent->mesh_dir : NULL,
                                 parent->mesh_store[0] ? parent->mesh_store : NULL,
                                 parent->mesh_max_bytes};
    return parse_doc((json_t *)variant, parent->mesh_has_source ? &src : NULL, out, probs, err,
                     0, 0);
}

int vl_scene_from_json(const json_t *doc, struct vl_scene **out, struct vl_problems *probs,
                       struct vl_error *err)
{
    return parse_doc((json_t *)doc, NULL, out, probs, err, 0, 0);
}

int vl_scene_parse(const char *text, size_t len, struct vl_scene **out,
                   struct vl_problems *probs, struct vl_error *err)
{
    return vl_scene_parse_source(text, len, NULL, out, probs, err);
}

int vl_scene_parse_source(const char *text, size_t len, const struct vl_mesh_source *src,
                          struct vl_scene **out, struct vl_problems *probs,
                          struct vl_error *err)
{
    *out = NULL;
    if (len > VL_SPEC_MAX_BYTES) {
        vl_problems_add(probs, "", "the spec is %zu bytes; the limit is %u", len, VL_SPEC_MAX_BYTES);
        return VL_FAIL(err, VL_ESPEC, "spec too large");
    }
    json_error_t jerr;
    json_t *doc = vl_json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr); /* jsonread.h */
    if (doc != NULL || json_error_code(&jerr) == json_error_out_of_memory || jerr.text[0] == '\0') {
        /* parsed, or an allocation failed and jansson said so (or left the text empty) */
    } else {
        /* jansson's lexer reports a failed allocation as a syntax error ("string or '}'
         * expected"). A real syntax error is deterministic: parse once more and believe it only
         * when it comes back the same (tests/unit/test_fault_alloc). */
        json_error_t again;
        doc = vl_json_loadb(text, len, JSON_REJECT_DUPLICATES, &again);
        if (doc == NULL && (again.position != jerr.position || strcmp(again.text, jerr.text) != 0))
            jerr.text[0] = '\0';
    }
    if (doc == NULL) {
        /* an allocation failed: the service's problem (500), not the client's JSON (400) */
        if (json_error_code(&jerr) == json_error_out_of_memory || jerr.text[0] == '\0')
            return VL_FAIL(err, VL_ENOMEM, "out of memory while reading the spec");
        if (json_error_code(&jerr) == json_error_duplicate_key) {
            vl_problems_add(probs, "", "%s (line %d, column %d)", jerr.text, jerr.line, jerr.column);
        } else {
            probs->syntax = 1;
            vl_problems_add(probs, "", "not valid JSON: %s (line %d, column %d)", jerr.text,
                            jerr.line, jerr.column);
        }
        return VL_FAIL(err, VL_ESPEC, "%s", jerr.text);
    }
    if (!json_is_object(doc)) {
        vl_problems_add(probs, "", "must be an object");
        json_decref(doc);
        return VL_FAIL(err, VL_ESPEC, "spec is not an object");
    }
    int rc = parse_doc(doc, src, out, probs, err, 0, 1);
    json_decref(doc);
    return rc;
}

void vl_scene_free(struct vl_scene *s)
{
    if (s == NULL)
        return;
    json_decref(s->spec);
    vl_scene_mesh_free(s);
    free(s);
}

double vl_geometry_area(const struct vl_geometry *g)
{
    const double pi = 3.14159265358979323846;
    switch (g->shape) {
    case VL_SHAPE_RECTANGLE:
        return g->width * g->height;
    case VL_SHAPE_DISK:
        return pi * g->radius * g->radius;
    case VL_SHAPE_ANNULUS:
        return pi * (g->outer_radius * g->outer_radius - g->inner_radius * g->inner_radius);
    case VL_SHAPE_REGION:
        return vl_region_area(&g->region);
    case VL_SHAPE_MESH:
        return g->mesh != NULL ? g->mesh->area : 0.0;
    }
    return 0.0;
}
