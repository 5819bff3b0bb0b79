/* SPDX-License-Identifier: MIT */
/* output/fields.c: the output-field registry (velum/fields.h) and the writers that iterate it.
 *
 * The table is the one place a field of result.h5 is described (docs/results.md "Fields"). Its
 * order is the order datasets are created and frames written, and (per-frame fields first) the
 * order of result.xdmf's attributes. */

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
    /* bit, name, path, type, components, rows, per frame, XDMF, values, scratch per node */
    {VL_FIELD_POSITION, "position", "/fields/position", VL_F64, 3, NODE, 1, GEOM, from_position,
     0},
    {VL_FIELD_DISPLACEMENT, "displacement", "/fields/displacement", VL_F64, 3, NODE, 1, ATTR,
     displacement, 3},
    {VL_FIELD_VELOCITY, "velocity", "/fields/velocity", VL_F64, 3, NODE, 1, ATTR, from_velocity,
     0},
    /* membrane: the relaxed energy's cell state, principal tensions and stretches */
    {VL_FIELD_STATE, "state", "/fields/state", VL_I8, 1, CELL, 1, ATTR, NULL, 0},
    {VL_FIELD_TENSION, "tension", "/fields/tension", VL_F64, 2, CELL, 1, ATTR, NULL, 0},
    {VL_FIELD_STRETCH, "stretch", "/fields/stretch", VL_F64, 2, CELL, 1, ATTR, NULL, 0},
    /* the model's temperature at the end of the run (prescribed or conducted) */
    {VL_FIELD_TEMPERATURE, "temperature", "/fields/temperature", VL_F64, 1, NODE, 0, ATTR, NULL,
     0},
    /* peridynamic: broken-bond fraction and mean plastic stretch per node */
    {VL_FIELD_DAMAGE, "damage", "/fields/damage", VL_F64, 1, NODE, 1, ATTR, NULL, 0},
    {VL_FIELD_PLASTIC_STRETCH, "plastic_stretch", "/fields/plastic_stretch", VL_F64, 1, NODE, 1,
     ATTR, NULL, 0},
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

const struct vl_field_def *vl_field_get(unsigned bit)
{
    for (size_t i = 0; i < N_FIELDS; i++)
        if (fields[i].bit == bit)
            return &fields[i];
    return NULL;
}

const char *vl_field_path(unsigned bit)
{
    const struct vl_field_def *f = vl_field_get(bit);
    return f != NULL ? f->path : "?";
}

/* Rows and rank of a field's values for one frame: rows, or rows x components. */
static int field_dims(const struct vl_field_def *f, size_t nodes, size_t cells, size_t dims[2])
{
    dims[0] = f->center == CELL ? cells : nodes;
    dims[1] = (size_t)f->components;
    return f->components > 1 ? 2 : 1;
}

unsigned vl_fields_computed(void)
{
    unsigned bits = 0;
    for (size_t i = 0; i < N_FIELDS; i++)
        if (fields[i].compute != NULL)
            bits |= fields[i].bit;
    return bits;
}

size_t vl_fields_scratch(unsigned fields_asked, size_t nodes)
{
    size_t most = 0;
    for (size_t i = 0; i < N_FIELDS; i++) {
        const struct vl_field_def *f = &fields[i];
        size_t n = nodes * (size_t)f->scratch;
        if ((fields_asked & f->bit) && f->per_frame && f->compute != NULL && n > most)
            most = n;
    }
    return most;
}

static int def_of(unsigned bit, const struct vl_field_def **out, struct vl_error *err)
{
    *out = vl_field_get(bit);
    if (*out == NULL)
        return VL_FAIL(err, VL_EINTERNAL, "output field bit %#x is not in the registry", bit);
    return VL_OK;
}

/* ---- writers ----------------------------------------------------------------------------- */

int vl_fields_frames_create(struct vl_h5 *h, unsigned fields_asked, size_t frames, size_t nodes,
                            size_t cells, struct vl_error *err)
{
    int rc = VL_OK;
    for (size_t i = 0; i < N_FIELDS; i++) {
        const struct vl_field_def *f = &fields[i];
        if (!(fields_asked & f->bit) || !f->per_frame)
            continue;
        size_t dims[2];
        int rank = field_dims(f, nodes, cells, dims);
        VL_CHECK(vl_h5_frames_create(h, f->path, f->type, frames, rank, dims, err));
    }
cleanup:
    return rc;
}

int vl_fields_frame_write_state(struct vl_h5 *h, unsigned fields_asked, size_t frame,
                                const struct vl_field_state *st, double *scratch,
                                struct vl_error *err)
{
    int rc = VL_OK;
    for (size_t i = 0; i < N_FIELDS; i++) {
        const struct vl_field_def *f = &fields[i];
        if (!(fields_asked & f->bit) || !f->per_frame || f->compute == NULL)
            continue;
        const void *data = f->compute(st, scratch);
        if (data == NULL)
            VL_FAIL_GOTO(err, VL_EINTERNAL, "output field %s: this run has no state to compute it from",
                         f->name);
        VL_CHECK(vl_h5_frame_write(h, f->path, frame, data, err));
    }
cleanup:
    return rc;
}

int vl_field_frame_write(struct vl_h5 *h, unsigned bit, size_t frame, const void *data,
                         struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_field_def *f;
    VL_CHECK(def_of(bit, &f, err));
    VL_CHECK(vl_h5_frame_write(h, f->path, frame, data, err));
cleanup:
    return rc;
}

int vl_field_write(struct vl_h5 *h, unsigned bit, size_t nodes, size_t cells, const void *data,
                   struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_field_def *f;
    VL_CHECK(def_of(bit, &f, err));
    size_t dims[2];
    int rank = field_dims(f, nodes, cells, dims);
    VL_CHECK(vl_h5_write(h, f->path, f->type, rank, dims, data, err));
cleanup:
    return rc;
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
            if (!(fields_asked & f->bit) || f->per_frame == once)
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
