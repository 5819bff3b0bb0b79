/* SPDX-License-Identifier: MIT */
/* output/fields_h5.c: the result.h5 writers of the output-field registry (velum/fields.h): they
 * create, write and fill the datasets of the fields a run asks for, iterating the table of
 * fields.c in its order. */

#include "velum/common.h"
#include "velum/fields.h"

/* Rows and rank of a field's values for one frame: rows, or rows x components. */
static int field_dims(const struct vl_field_def *f, size_t nodes, size_t cells, size_t dims[2])
{
    dims[0] = f->center == VL_XDMF_CELL ? cells : nodes;
    dims[1] = (size_t)f->components;
    return f->components > 1 ? 2 : 1;
}

static int def_of(unsigned bit, const struct vl_field_def **out, struct vl_error *err)
{
    *out = vl_field_get(bit);
    if (*out == NULL)
        return VL_FAIL(err, VL_EINTERNAL, "output field bit %#x is not in the registry", bit);
    return VL_OK;
}

int vl_fields_frames_create(struct vl_h5 *h, unsigned fields_asked, size_t frames, size_t nodes,
                            size_t cells, struct vl_error *err)
{
    int rc = VL_OK;
    for (size_t i = 0; i < vl_field_count(); i++) {
        const struct vl_field_def *f = vl_field_at(i);
        if (!(fields_asked & vl_field_bit_at(i)) || !f->per_frame)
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
    for (size_t i = 0; i < vl_field_count(); i++) {
        const struct vl_field_def *f = vl_field_at(i);
        if (!(fields_asked & vl_field_bit_at(i)) || !f->per_frame || f->compute == NULL)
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
