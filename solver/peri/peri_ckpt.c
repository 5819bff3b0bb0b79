/* SPDX-License-Identifier: MIT */
/* peri/peri_ckpt.c: checkpoints of a peridynamic run (peri_ckpt.h).
 *
 * Sections: "loop" (struct vl_peri_loop), "scalars" (time, energy accounts, kinetic energy,
 * impactor), "y", "v", "f", and by law "alive", "d", "y_prev", "work", "s_p", "kappa",
 * "yielded", "law_history"; "record" (the external force record of the last evaluation, which the next step's
 * work integral starts from: peri_record.h), "stored" (the stored energy at the saved state);
 * "history", "times" and the reaction rows.
 *
 * On load two checks: the stored energy at the restored state (a read-only pass over every bond
 * and its history) must be bitwise the saved one; and where the law's force evaluation can be
 * repeated at a state without changing it (elastic, viscoelastic: evaluated with no time
 * advanced, their history stays), the forces are evaluated again and must give the saved forces
 * and record bit for bit. A plastic evaluation cannot be repeated: the return map applied again
 * to a bond that yielded in it moves its plastic stretch by rounding, so the saved forces and
 * record are used as they are. A checkpoint that fails a check is refused. */

#include "peri_ckpt.h"
#include "bond_law.h"
#include "peri_record.h"

#include <stdlib.h>
#include <string.h>

#define N_SCALARS 14
#define MAX_ARRAYS 12 /* y, v, f and the laws' arrays */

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
                      struct arr out[MAX_ARRAYS])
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
    if (st->yielded != NULL)
        out[k++] = (struct arr){"yielded", st->yielded, vl_peri_yield_words(p) * sizeof(uint64_t)};
    if (st->h != NULL)
        out[k++] = (struct arr){"law_history", st->h,
                                nb * (size_t)p->law->history * sizeof *st->h};
    return k;
}

int vl_peri_ckpt_save(const char *dir, uint64_t hash, const struct vl_peri_plan *p,
                      const struct vl_peri_state *st, const struct vl_peri_loop *loop,
                      const struct vl_peri_ckpt_io *io, struct vl_error *err)
{
    int rc = VL_OK;
    double *rec = NULL;
    struct vl_ckpt *c = vl_ckpt_new(hash);
    if (c == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for a checkpoint");
    double sc[N_SCALARS];
    scalars(st, sc);
    VL_CHECK(vl_ckpt_put(c, "loop", loop, sizeof *loop, err));
    VL_CHECK(vl_ckpt_put(c, "scalars", sc, sizeof sc, err));
    struct arr a[MAX_ARRAYS];
    int na = law_arrays(p, st, a);
    for (int k = 0; k < na; k++)
        VL_CHECK(vl_ckpt_put(c, a[k].name, a[k].p, a[k].bytes, err));
    rec = vl_malloc_array(vl_peri_record_len(p, st), sizeof *rec);
    if (rec == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for a checkpoint");
    vl_peri_record_get(p, st, rec);
    VL_CHECK(vl_ckpt_put(c, "record", rec, vl_peri_record_len(p, st) * sizeof *rec, err));
    const double stored = vl_peri_strain_energy(p, st);
    VL_CHECK(vl_ckpt_put(c, "stored", &stored, sizeof stored, err));
    VL_CHECK(vl_ckpt_put(c, "history", *io->rows, *io->n * sizeof **io->rows, err));
    VL_CHECK(vl_ckpt_put(c, "times", io->times, io->frames * sizeof *io->times, err));
    if (io->react->r != NULL)
        VL_CHECK(vl_react_save(io->react->r, c, err));
    VL_CHECK(vl_ckpt_write(c, dir, err));
cleanup:
    free(rec);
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

/* Evaluates the forces again at the restored state st (no time advanced) and compares them, the
 * impactor's force, the contact energy and the external force record with the saved ones. */
static int check_forces(const struct vl_peri_plan *p, struct vl_peri_state *st,
                        const double *rec, size_t nrec, struct vl_error *err)
{
    int rc = VL_OK;
    double *f = vl_malloc_array(3 * p->n, sizeof *f);
    double *r2 = vl_malloc_array(nrec, sizeof *r2);
    if (f == NULL || r2 == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    memcpy(f, st->f, 3 * p->n * sizeof *f);
    const double contact = st->contact_energy;
    double imp_f[3];
    memcpy(imp_f, st->imp_f, sizeof imp_f);
    (void)vl_peri_forces(p, st, 0.0);
    vl_peri_record_get(p, st, r2);
    if (memcmp(f, st->f, 3 * p->n * sizeof *f) != 0 || memcmp(imp_f, st->imp_f, sizeof imp_f) != 0 ||
        contact != st->contact_energy || memcmp(rec, r2, nrec * sizeof *rec) != 0)
        VL_FAIL_GOTO(err, VL_ESPEC, "the forces at the checkpoint's state are not the saved ones");
cleanup:
    free(r2);
    free(f);
    return rc;
}

int vl_peri_ckpt_load(const struct vl_ckpt *c, const struct vl_peri_plan *p,
                      struct vl_peri_state *st, struct vl_peri_loop *loop,
                      const struct vl_peri_ckpt_io *io, struct vl_error *err)
{
    int rc = VL_OK;
    const size_t nrec = vl_peri_record_len(p, st);
    double *rec = vl_malloc_array(nrec, sizeof *rec);
    double sc[N_SCALARS], stored;
    if (rec == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    VL_CHECK(vl_ckpt_get(c, "loop", loop, sizeof *loop, err));
    VL_CHECK(vl_ckpt_get(c, "scalars", sc, sizeof sc, err));
    struct arr a[MAX_ARRAYS];
    int na = law_arrays(p, st, a);
    for (int k = 0; k < na; k++)
        VL_CHECK(vl_ckpt_get(c, a[k].name, a[k].p, a[k].bytes, err));
    VL_CHECK(vl_ckpt_get(c, "record", rec, nrec * sizeof *rec, err));
    VL_CHECK(vl_ckpt_get(c, "stored", &stored, sizeof stored, err));
    VL_CHECK(load_history(c, io, err));
    VL_CHECK(vl_ckpt_get(c, "times", io->times, io->frames * sizeof *io->times, err));
    if (io->react->r != NULL)
        VL_CHECK(vl_react_load(io->react->r, c, err));
    if (loop->next_frame > io->frames || loop->step < 0)
        VL_FAIL_GOTO(err, VL_ESPEC, "the checkpoint's counters do not fit this run");
    set_scalars(st, sc);
    vl_peri_record_set(p, st, rec);
    if (st->intact != NULL)
        vl_peri_alive_changed(p, st);
    if (vl_peri_strain_energy(p, st) != stored)
        VL_FAIL_GOTO(err, VL_ESPEC, "the stored energy at the checkpoint's state is not the saved one");
    if (p->law->replayable) /* bond_law.h */
        VL_CHECK(check_forces(p, st, rec, nrec, err));
cleanup:
    free(rec);
    return rc;
}
