/* SPDX-License-Identifier: MIT */
/* membrane/mem_output.c: result.h5 frames, result.xdmf and preview.svg (mem_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/common.h"
#include "velum/fields.h"
#include "velum/output.h"
#include "velum/output_extra.h"
#include "velum/preview.h"
#include "velum/reactions.h"

#include "mem_internal.h"

int mem_write_frame(struct mem *M, struct frames *fr, struct vl_error *err)
{
    int rc = VL_OK;
    size_t f = fr->next++;
    fr->times[f] = M->st.t;
    if (M->rx.react != NULL) {
        mem_react_now(M);
        vl_react_frame(M->rx.react, f);
    }
    const struct vl_field_state fs = {M->N, M->st.x, M->g.X, NULL};
    VL_CHECK(vl_fields_frame_write_state(fr->h5, fr->fields, f, &fs, fr->disp, err));
    if (fr->fields & (VL_FIELD_STATE | VL_FIELD_TENSION | VL_FIELD_STRETCH)) {
        for (size_t c = 0; c < M->g.n_cells; c++) {
            struct vl_mat_eval e;
            mem_cell_eval(M, c, M->st.x, &e);
            fr->state[c] = (int8_t)e.state;
            fr->tension[2 * c] = e.tension[0];
            fr->tension[2 * c + 1] = e.tension[1];
            fr->stretch[2 * c] = e.lam[0];
            fr->stretch[2 * c + 1] = e.lam[1];
        }
        if (fr->fields & VL_FIELD_STATE)
            VL_CHECK(vl_field_frame_write(fr->h5, VL_FIELD_STATE, f, fr->state, err));
        if (fr->fields & VL_FIELD_TENSION)
            VL_CHECK(vl_field_frame_write(fr->h5, VL_FIELD_TENSION, f, fr->tension, err));
        if (fr->fields & VL_FIELD_STRETCH)
            VL_CHECK(vl_field_frame_write(fr->h5, VL_FIELD_STRETCH, f, fr->stretch, err));
    }
cleanup:
    return rc;
}

int mem_open_result(struct mem *M, struct frames *fr, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_scene *s = M->s;
    char *spec = NULL;
    VL_CHECK(vl_h5_open(M->run->out_dir, &fr->h5, err));
    spec = json_dumps(s->spec, JSON_COMPACT | JSON_SORT_KEYS | JSON_REAL_PRECISION(17));
    if (spec == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    VL_CHECK(vl_h5_attr_string(fr->h5, "format", "velum-result", err));
    VL_CHECK(vl_h5_attr_int(fr->h5, "format_version", 1, err));
    VL_CHECK(vl_h5_attr_string(fr->h5, "model", "membrane", err));
    VL_CHECK(vl_h5_attr_string(fr->h5, "job_id", M->run->job_id, err));
    VL_CHECK(vl_h5_attr_string(fr->h5, "spec", spec, err));
    VL_CHECK(vl_h5_attr_string(fr->h5, "velum_version", VL_VERSION, err));
    size_t d2[2] = {M->N, 2}, dc[2] = {M->g.n_cells, 4};
    VL_CHECK(vl_h5_write(fr->h5, "/mesh/reference", VL_F64, 2, d2, M->g.X, err));
    VL_CHECK(vl_h5_write(fr->h5, "/mesh/cells", VL_I32, 2, dc, M->g.cells, err));
    VL_CHECK(vl_fields_frames_create(fr->h5, fr->fields, fr->F, M->N, M->g.n_cells, err));
cleanup:
    free(spec);
    return rc;
}

int mem_finish_result(struct mem *M, struct frames *fr, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_history_row *rows = NULL;
    double *temp = NULL;
    size_t dF[1] = {fr->F};
    VL_CHECK(vl_h5_write(fr->h5, "/time", VL_F64, 1, dF, fr->times, err));
    if (fr->fields & VL_FIELD_TEMPERATURE) {
        temp = vl_malloc_array(M->N, sizeof *temp);
        if (temp == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
        for (size_t i = 0; i < M->N; i++)
            temp[i] = M->ld.theta_node != NULL ? M->ld.theta_node[i]
                                            : vl_scene_temperature_at(M->s, M->g.X + 2 * i, M->ld.theta_start);
        VL_CHECK(vl_field_write(fr->h5, VL_FIELD_TEMPERATURE, M->N, M->g.n_cells, temp, err));
    }
    rows = vl_calloc(M->hi.n_samples, sizeof *rows);
    if (rows == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    for (size_t k = 0; k < M->hi.n_samples; k++) {
        const struct sample *sm = &M->hi.samples[k];
        rows[k] = (struct vl_history_row){sm->step, sm->t, sm->wall, sm->residual, sm->ke,
                                          sm->strain, sm->wext, 1.0};
    }
    if (M->rx.react_oom)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the reaction history");
    if (M->rx.react != NULL) {
        VL_CHECK(vl_react_write_history(M->rx.react, fr->h5, rows, M->hi.n_samples, err));
        VL_CHECK(vl_react_write_frames(M->rx.react, fr->h5, err));
    } else {
        VL_CHECK(vl_h5_history(fr->h5, rows, M->hi.n_samples, err));
    }
    /* result.xdmf: its per-frame views go into result.h5 before publishing */
    struct vl_xdmf_field xf[VL_FIELDS_MAX];
    struct vl_xdmf xd = vl_fields_xdmf(fr->fields, VL_XDMF_QUAD, M->N, M->g.n_cells, fr->F,
                                       fr->times, xf);
    VL_CHECK(vl_xdmf_views(fr->h5, &xd, err));
    struct vl_h5 *h = fr->h5;
    fr->h5 = NULL;
    VL_CHECK(vl_h5_publish(h, err));
    VL_CHECK(vl_history_csv_write(M->run->out_dir, rows, M->hi.n_samples, M->rx.react, err));
    VL_CHECK(vl_xdmf_write(M->run->out_dir, &xd, err));
cleanup:
    free(rows);
    free(temp);
    return rc;
}

/* --- preview --- */

/* preview.svg: the state map on the deformed sheet with the major tension direction per cell. */
int mem_write_preview(const struct mem *M, struct vl_error *err)
{
    int rc = VL_OK;
    size_t nc = M->g.n_cells;
    struct vl_preview_curve curve;
    double *cbuf = NULL;
    char text[3][VL_REACT_TEXT];
    memset(&curve, 0, sizeof curve);
    int8_t *state = vl_malloc_array(nc, sizeof *state);
    double *dir = vl_malloc_array(2 * nc, sizeof *dir), *ten = vl_malloc_array(nc, sizeof *ten);
    if (M->rx.react != NULL)
        VL_CHECK(vl_react_curve(M->rx.react, 0, &curve, &cbuf, text, err));
    if (state == NULL || dir == NULL || ten == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    for (size_t c = 0; c < nc; c++) {
        struct vl_mat_eval e;
        double f1[3], f2[3];
        mem_cell_eval(M, c, M->st.x, &e);
        vl_mem_cell_F(&M->g, c, M->st.x, f1, f2);
        /* major principal direction v1 of C = F^T F, then u1 = F v1 (tangent to the sheet) */
        double c11 = f1[0] * f1[0] + f1[1] * f1[1] + f1[2] * f1[2];
        double c22 = f2[0] * f2[0] + f2[1] * f2[1] + f2[2] * f2[2];
        double c12 = f1[0] * f2[0] + f1[1] * f2[1] + f1[2] * f2[2];
        double th = 0.5 * atan2(2 * c12, c11 - c22);
        double v1 = cos(th), v2 = sin(th);
        double ux = f1[0] * v1 + f2[0] * v2, uy = f1[1] * v1 + f2[1] * v2;
        double n = hypot(ux, uy);
        state[c] = (int8_t)e.state;
        dir[2 * c] = n > 0 ? ux / n : 1;
        dir[2 * c + 1] = n > 0 ? uy / n : 0;
        ten[c] = e.tension[0];
    }
    struct vl_preview_membrane p = {
        .title = M->s->name[0] ? M->s->name : "membrane state: taut, wrinkled, slack",
        .n_nodes = M->N, .n_cells = nc, .x = M->st.x, .cells = M->g.cells, .state = state,
        .dir = dir, .tension = ten, .curve = curve.n > 0 ? &curve : NULL,
    };
    VL_CHECK(vl_preview_membrane_write(M->run->out_dir, &p, err));
cleanup:
    free(cbuf);
    free(state);
    free(dir);
    free(ten);
    return rc;
}

