/* SPDX-License-Identifier: MIT */
/* peri/peri_ckpt.c: checkpoints of a peridynamic run (peri_ckpt.h).
 *
 * Sections: "loop" (struct vl_peri_loop), "scalars" (time, energy accounts, kinetic energy,
 * impactor), "y", "v", "f", and by law "alive", "d", "y_prev", "work", "s_p", "kappa",
 * "yielded"; "history", "times" and the reaction rows. On load the external force record of
 * the last evaluation (which the next step's work integral starts from) is rebuilt by one force
 * evaluation at the restored state with no time advanced; that evaluation must give the saved
 * forces bit for bit, or the checkpoint is refused. */

#include "peri_ckpt.h"

#include <stdlib.h>
#include <string.h>

#define N_SCALARS 14

static size_t work_len(const struct vl_peri_plan *p)
{
    return 3 * p->n + 2 * ((p->n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK);
}

static void scalars(const struct vl_peri_state *st, double out[N_SCALARS])
{
    const double v[N_SCALARS] = {st->t,        st->external_work, st->dissipated,
                                 st->contact_energy, st->kinetic,  st->imp_x[0],
                                 st->imp_x[1], st->imp_x[2],       st->imp_v[0],
                                 st->imp_v[1], st->imp_v[2],       st->imp_f[0],
                                 st->imp_f[1], st->imp_f[2]};
    memcpy(out, v, sizeof v);
}

static void set_scalars(struct vl_peri_state *st, const double in[N_SCALARS])
{
    st->t = in[0];
    st->external_work = in[1];
    st->dissipated = in[2];
    st->contact_energy = in[3];
    st->kinetic = in[4];
    for (int c = 0; c < 3; c++) {
        st->imp_x[c] = in[5 + c];
        st->imp_v[c] = in[8 + c];
        st->imp_f[c] = in[11 + c];
    }
}

/* The law's arrays: name, pointer, bytes (absent ones have a NULL pointer). */
struct arr {
    const char *name;
    void *p;
    size_t bytes;
};

static int law_arrays(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                      struct arr out[8])
{
    const size_t n3 = 3 * p->n * sizeof(double), nb = p->nb;
    int k = 0;
    out[k++] = (struct arr){"y", st->y, n3};
    out[k++] = (struct arr){"v", st->v, n3};
    out[k++] = (struct arr){"f", st->f, n3};
    if (st->alive != NULL)
        out[k++] = (struct arr){"alive", st->alive, nb};
    if (st->d != NULL) {
        out[k++] = (struct arr){"d", st->d, nb * sizeof *st->d};
        out[k++] = (struct arr){"y_prev", st->y_prev, work_len(p) * sizeof(double)};
    }
    if (st->s_p != NULL) {
        out[k++] = (struct arr){"s_p", st->s_p, nb * sizeof *st->s_p};
        out[k++] = (struct arr){"kappa", st->kappa, nb * sizeof *st->kappa};
    }
    if (st->yielded != NULL && k < 8)
        out[k++] = (struct arr){"yielded", st->yielded, vl_peri_yield_words(p) * sizeof(uint64_t)};
    return k;
}

int vl_peri_ckpt_save(const char *dir, uint64_t hash, const struct vl_peri_plan *p,
                      const struct vl_peri_state *st, const struct vl_peri_loop *loop,
                      const struct vl_peri_ckpt_io *io, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_ckpt *c = vl_ckpt_new(hash);
    if (c == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for a checkpoint");
    double sc[N_SCALARS];
    scalars(st, sc);
    VL_CHECK(vl_ckpt_put(c, "loop", loop, sizeof *loop, err));
    VL_CHECK(vl_ckpt_put(c, "scalars", sc, sizeof sc, err));
    struct arr a[8];
    int na = law_arrays(p, st, a);
    for (int k = 0; k < na; k++)
        VL_CHECK(vl_ckpt_put(c, a[k].name, a[k].p, a[k].bytes, err));
    VL_CHECK(vl_ckpt_put(c, "history", *io->rows, *io->n * sizeof **io->rows, err));
    VL_CHECK(vl_ckpt_put(c, "times", io->times, io->frames * sizeof *io->times, err));
    if (io->react->r != NULL)
        VL_CHECK(vl_react_save(io->react->r, c, err));
    VL_CHECK(vl_ckpt_write(c, dir, err));
cleanup:
    vl_ckpt_free(c);
    return rc;
}

/* The history rows of c into io (grown as needed). */
static int load_history(const struct vl_ckpt *c, const struct vl_peri_ckpt_io *io,
                        struct vl_error *err)
{
    const size_t size = vl_ckpt_size(c, "history"), w = sizeof **io->rows;
    if (size % w != 0)
        return VL_FAIL(err, VL_ESPEC, "the checkpoint's history is not whole rows");
    const size_t k = size / w;
    if (k > *io->cap) {
        struct vl_history_row *r = realloc(*io->rows, k * w);
        if (r == NULL)
            return VL_FAIL(err, VL_ENOMEM, "out of memory for the history");
        *io->rows = r;
        *io->cap = k;
    }
    *io->n = k;
    return k > 0 ? vl_ckpt_get(c, "history", *io->rows, size, err) : VL_OK;
}

int vl_peri_ckpt_load(const struct vl_ckpt *c, const struct vl_peri_plan *p,
                      struct vl_peri_state *st, struct vl_peri_loop *loop,
                      const struct vl_peri_ckpt_io *io, struct vl_error *err)
{
    int rc = VL_OK;
    double *f = NULL;
    double sc[N_SCALARS];
    VL_CHECK(vl_ckpt_get(c, "loop", loop, sizeof *loop, err));
    VL_CHECK(vl_ckpt_get(c, "scalars", sc, sizeof sc, err));
    struct arr a[8];
    int na = law_arrays(p, st, a);
    for (int k = 0; k < na; k++)
        VL_CHECK(vl_ckpt_get(c, a[k].name, a[k].p, a[k].bytes, err));
    VL_CHECK(load_history(c, io, err));
    VL_CHECK(vl_ckpt_get(c, "times", io->times, io->frames * sizeof *io->times, err));
    if (io->react->r != NULL)
        VL_CHECK(vl_react_load(io->react->r, c, err));
    if (loop->next_frame > io->frames || loop->step < 0)
        VL_FAIL_GOTO(err, VL_ESPEC, "the checkpoint's counters do not fit this run");
    set_scalars(st, sc);
    if (st->intact != NULL)
        vl_peri_alive_changed(p, st);
    /* the external force record of the last evaluation, and the check of the forces */
    f = vl_malloc_array(3 * p->n, sizeof *f);
    if (f == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    memcpy(f, st->f, 3 * p->n * sizeof *f);
    const double contact = st->contact_energy;
    double imp_f[3];
    memcpy(imp_f, st->imp_f, sizeof imp_f);
    (void)vl_peri_forces(p, st, 0.0);
    if (memcmp(f, st->f, 3 * p->n * sizeof *f) != 0 || memcmp(imp_f, st->imp_f, sizeof imp_f) != 0 ||
        contact != st->contact_energy)
        VL_FAIL_GOTO(err, VL_ESPEC, "the forces at the checkpoint's state are not the saved ones");
cleanup:
    free(f);
    return rc;
}
