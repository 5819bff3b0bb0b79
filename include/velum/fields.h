/* SPDX-License-Identifier: MIT */
/* velum/fields.h: the output-field registry. One entry per field of output.fields
 * (docs/results.md "Fields"): its name, its result.h5 dataset (path, type, components, rows per
 * node or per cell), its result.xdmf attribute and where its values come from. The runs create,
 * write and describe their fields through these functions, never by path.
 *
 * A field is either computed here from the state every run has (positions, reference,
 * velocities: a `compute` function), or handed over by the model that has it (the membrane's
 * cell evaluation, the peridynamic bond damage, the temperature written once). Adding a field:
 * docs/dev/changes.md "Add an output field". */
#ifndef VELUM_FIELDS_H
#define VELUM_FIELDS_H

#include <stddef.h>

#include "velum/common.h"
#include "velum/field_list.h"
#include "velum/output.h"

#define VL_FIELDS_MAX 16 /* entries of the registry (a run's result.xdmf attributes fit) */
#define VL_FIELD_SCRATCH_MAX 3 /* doubles per node of a run's frame scratch */

/* The state a frame's computed fields come from. */
struct vl_field_state {
    size_t nodes;
    const double *x; /* deformed positions, 3 per node */
    const double *X; /* reference positions, 2 per node (z = 0) */
    const double *v; /* velocities, 3 per node; NULL where the model has none (membrane) */
};

/* Values of a computed field for one frame: either a pointer into the state (written as it is)
 * or `scratch` filled (vl_fields_scratch doubles). NULL: the state lacks what it needs. */
typedef const void *(*vl_field_compute)(const struct vl_field_state *st, double *scratch);

enum vl_field_xdmf {
    VL_FIELD_XDMF_ATTRIBUTE, /* an Attribute of every time step's grid */
    VL_FIELD_XDMF_GEOMETRY   /* the grids' Geometry (position), not an attribute */
};

/* Which scenes have a field. */
enum vl_field_scenes {
    VL_FIELD_BY_MODEL, /* the model says (its fields()), or, for temperature, the scene's field */
    VL_FIELD_EVERY,    /* every scene can write it, when asked for */
    VL_FIELD_DEFAULT   /* every scene writes it unless output.fields says otherwise */
};

struct vl_field_def {
    unsigned bit;               /* its enum vl_field constant (velum/scene.h), or 0 when no other
                                   module names it: then vl_field_bit_at gives it one */
    const char *name;           /* in output.fields, and the XDMF attribute's name */
    const char *path;           /* dataset in result.h5 */
    enum vl_dtype type;
    int components;             /* 1: rows; 2 or 3: rows x components */
    enum vl_xdmf_center center; /* rows: one per node (NODE) or per cell (CELL) */
    int per_frame;              /* 1: F x rows [x components]; 0: written once (vl_field_write) */
    enum vl_field_xdmf xdmf;
    vl_field_compute compute;   /* NULL: the model hands the values over */
    int scratch;                /* doubles per node that compute fills (0: it points into st);
                                   at most VL_FIELD_SCRATCH_MAX */
    enum vl_field_scenes scenes;
    const char *missing;        /* why a scene lacks it (NULL: "the scene does not have this
                                   physics") */
};

/* The registry in the order fields are created, written and listed: entry i for i < count. */
size_t vl_field_count(void);
const struct vl_field_def *vl_field_at(size_t i);
/* The entry of one field bit (vl_field_bit_at), or NULL. */
const struct vl_field_def *vl_field_get(unsigned bit);
/* Its result.h5 path ("?" for an unknown bit). */
const char *vl_field_path(unsigned bit);

/* The fields computed from the state (those with a compute function): what any run with
 * positions and velocities can write without computing anything itself. */
unsigned vl_fields_computed(void);

/* Doubles of scratch that vl_fields_frame_write_state needs for `fields` (0: none). */
size_t vl_fields_scratch(unsigned fields, size_t nodes);

/* Creates the frame dataset (frames x rows [x components]) of every per-frame field in
 * `fields`, in registry order. */
int vl_fields_frames_create(struct vl_h5 *h, unsigned fields, size_t frames, size_t nodes,
                            size_t cells, struct vl_error *err);
/* Writes frame `frame` of every per-frame field in `fields` that has a compute function, in
 * registry order; scratch holds vl_fields_scratch(fields, st->nodes) doubles. */
int vl_fields_frame_write_state(struct vl_h5 *h, unsigned fields, size_t frame,
                                const struct vl_field_state *st, double *scratch,
                                struct vl_error *err);
/* Frame `frame` of one field whose values the model computes. */
int vl_field_frame_write(struct vl_h5 *h, unsigned bit, size_t frame, const void *data,
                         struct vl_error *err);
/* A field written once (per_frame 0): rows x components from data. */
int vl_field_write(struct vl_h5 *h, unsigned bit, size_t nodes, size_t cells, const void *data,
                   struct vl_error *err);

/* The description of result.xdmf for `fields`: every attribute field in registry order, the
 * per-frame ones first and then those written once; the geometry from the position field when
 * asked for, else the reference coordinates. fl holds VL_FIELDS_MAX entries. */
struct vl_xdmf vl_fields_xdmf(unsigned fields, enum vl_xdmf_topology topology, size_t nodes,
                              size_t cells, size_t frames, const double *times,
                              struct vl_xdmf_field *fl);

#endif
