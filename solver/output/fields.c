/* SPDX-License-Identifier: MIT */
/* output/fields.c: the output-field registry (velum/fields.h, velum/field_list.h) and the
 * result.xdmf description that iterates it; the HDF5 writers are fields_h5.c.
 *
 * The table is the one place a field is described (docs/results.md "Fields"): the spec reader
 * takes output.fields' names from it and the runs their datasets. Its order is the order
 * datasets are created and frames written, output.fields' default listed, and (per-frame fields
 * first) the order of result.xdmf's attributes. This file calls no HDF5, so velumd's library
 * links it for the names. */

#include <string.h>

#include "velum/common.h"
#include "velum/fields.h"
#include "velum/scene.h"

/* ---- computed from the state ------------------------------------------------------------- */

static const void *from_position(const struct vl_field_state *st, double *scratch)
{
    (void)scratch;
    return st->x;
}

static const void *from_velocity(const struct vl_field_state *st, double *scratch)
{
    (void)scratch;
    return st->v;
}

/* u = x - (X, 0): the sheet starts flat in z = 0. */
static const void *displacement(const struct vl_field_state *st, double *u)
{
    if (u == NULL)
        return NULL;
    for (size_t i = 0; i < st->nodes; i++) {
        u[3 * i] = st->x[3 * i] - st->X[2 * i];
        u[3 * i + 1] = st->x[3 * i + 1] - st->X[2 * i + 1];
        u[3 * i + 2] = st->x[3 * i + 2];
    }
    return u;
}

/* ---- the registry ------------------------------------------------------------------------ */

#define NODE VL_XDMF_NODE
#define CELL VL_XDMF_CELL
#define ATTR VL_FIELD_XDMF_ATTRIBUTE
#define GEOM VL_FIELD_XDMF_GEOMETRY

static const struct vl_field_def fields[] = {
    /* bit, name, path, type, components, rows, per frame, XDMF, values, scratch per node,
     * which scenes have it, why a scene lacks it */
    {VL_FIELD_POSITION, "position", "/fields/position", VL_F64, 3, NODE, 1, GEOM, from_position,
     0, VL_FIELD_DEFAULT, NULL},
    {VL_FIELD_DISPLACEMENT, "displacement", "/fields/displacement", VL_F64, 3, NODE, 1, ATTR,
     displacement, 3, VL_FIELD_DEFAULT, NULL},
    {VL_FIELD_VELOCITY, "velocity", "/fields/velocity", VL_F64, 3, NODE, 1, ATTR, from_velocity,
     0, VL_FIELD_BY_MODEL, NULL},
    /* membrane: the relaxed energy's cell state, principal tensions and stretches */
    {VL_FIELD_STATE, "state", "/fields/state", VL_I8, 1, CELL, 1, ATTR, NULL, 0,
     VL_FIELD_BY_MODEL, "wrinkling is off, so every cell is taut"},
    {VL_FIELD_TENSION, "tension", "/fields/tension", VL_F64, 2, CELL, 1, ATTR, NULL, 0,
     VL_FIELD_BY_MODEL, NULL},
    {VL_FIELD_STRETCH, "stretch", "/fields/stretch", VL_F64, 2, CELL, 1, ATTR, NULL, 0,
     VL_FIELD_BY_MODEL, NULL},
    /* the model's temperature at the end of the run (prescribed or conducted) */
    {VL_FIELD_TEMPERATURE, "temperature", "/fields/temperature", VL_F64, 1, NODE, 0, ATTR, NULL,
     0, VL_FIELD_BY_MODEL, "the scene has no temperature field"},
    /* peridynamic: broken-bond fraction and mean plastic stretch per node */
    {VL_FIELD_DAMAGE, "damage", "/fields/damage", VL_F64, 1, NODE, 1, ATTR, NULL, 0,
     VL_FIELD_BY_MODEL, "the material has no fracture (critical_stretch or fracture_energy)"},
    {VL_FIELD_PLASTIC_STRETCH, "plastic_stretch", "/fields/plastic_stretch", VL_F64, 1, NODE, 1,
     ATTR, NULL, 0, VL_FIELD_BY_MODEL, "the material has no plastic bonds"},
};
#define N_FIELDS (sizeof fields / sizeof fields[0])
_Static_assert(N_FIELDS <= VL_FIELDS_MAX, "VL_FIELDS_MAX is below the registry's size");

size_t vl_field_count(void)
{
    return N_FIELDS;
}

const struct vl_field_def *vl_field_at(size_t i)
{
    return i < N_FIELDS ? &fields[i] : NULL;
}

unsigned vl_field_bit_at(size_t i)
{
    if (i >= N_FIELDS)
        return 0;
    if (fields[i].bit != 0)
        return fields[i].bit;
    unsigned named = 0;
    size_t rank = 0; /* entries without a constant before i */
    for (size_t k = 0; k < N_FIELDS; k++) {
        named |= fields[k].bit;
        rank += k < i && fields[k].bit == 0;
    }
    for (unsigned b = 1; b != 0; b <<= 1) {
        if (!(named & b) && rank-- == 0)
            return b;
    }
    return 0;
}

const struct vl_field_def *vl_field_get(unsigned bit)
{
    for (size_t i = 0; bit != 0 && i < N_FIELDS; i++)
        if (vl_field_bit_at(i) == bit)
            return &fields[i];
    return NULL;
}

unsigned vl_field_lookup(const char *name)
{
    for (size_t i = 0; name != NULL && i < N_FIELDS; i++)
        if (strcmp(fields[i].name, name) == 0)
            return vl_field_bit_at(i);
    return 0;
}

const char *vl_field_name(unsigned bit)
{
    const struct vl_field_def *f = vl_field_get(bit);
    return f != NULL ? f->name : "?";
}

/* The bits of the entries whose scenes are at least `least`. */
static unsigned bits_with(enum vl_field_scenes least)
{
    unsigned bits = 0;
    for (size_t i = 0; i < N_FIELDS; i++)
        if (fields[i].scenes >= least)
            bits |= vl_field_bit_at(i);
    return bits;
}

unsigned vl_fields_every(void)
{
    return bits_with(VL_FIELD_EVERY);
}

unsigned vl_fields_default(void)
{
    return bits_with(VL_FIELD_DEFAULT);
}

const char *vl_field_missing(unsigned bit)
{
    const struct vl_field_def *f = vl_field_get(bit);
    return f != NULL && f->missing != NULL ? f->missing : "the scene does not have this physics";
}

const char *vl_field_path(unsigned bit)
{
    const struct vl_field_def *f = vl_field_get(bit);
    return f != NULL ? f->path : "?";
}

unsigned vl_fields_computed(void)
{
    unsigned bits = 0;
    for (size_t i = 0; i < N_FIELDS; i++)
        if (fields[i].compute != NULL)
            bits |= vl_field_bit_at(i);
    return bits;
}

size_t vl_fields_scratch(unsigned fields_asked, size_t nodes)
{
    size_t most = 0;
    for (size_t i = 0; i < N_FIELDS; i++) {
        const struct vl_field_def *f = &fields[i];
        size_t n = nodes * (size_t)f->scratch;
        if ((fields_asked & vl_field_bit_at(i)) && f->per_frame && f->compute != NULL && n > most)
            most = n;
    }
    return most;
}

/* ---- result.xdmf ------------------------------------------------------------------------- */

struct vl_xdmf vl_fields_xdmf(unsigned fields_asked, enum vl_xdmf_topology topology, size_t nodes,
                              size_t cells, size_t frames, const double *times,
                              struct vl_xdmf_field *fl)
{
    struct vl_xdmf x = {.nodes = nodes, .cells = cells, .frames = frames, .topology = topology,
                        .times = times, .n_fields = 0, .fields = fl, .geometry_path = NULL};
    for (int once = 0; once <= 1; once++) {
        for (size_t i = 0; i < N_FIELDS; i++) {
            const struct vl_field_def *f = &fields[i];
            if (!(fields_asked & vl_field_bit_at(i)) || f->per_frame == once)
                continue;
            if (f->xdmf == GEOM) {
                x.geometry_path = f->path;
                continue;
            }
            fl[x.n_fields++] = (struct vl_xdmf_field){f->name, f->path, f->center, f->components,
                                                      f->type, f->per_frame};
        }
    }
    return x;
}
