/* SPDX-License-Identifier: MIT */
/* peri/peri_run.c: the peridynamic model's run for velum-solve (run.h; its validation is
 * peri_validate.c): plan, velocity-Verlet loop with frames, history and divergence checks, and
 * the result files (result.h5 with only the datasets the scene has, result.xdmf, report keys).
 *
 * Termination: completed (end time reached), diverged (non-finite state or energy growth; the
 * last finite state is what gets written), timeout (solver.timeout), canceled (r->cancel). */

#include "bond_law.h"
#include "griffith.h"
#include "peri_ckpt.h"
#include "peri_react.h"
#include "peri_wave.h"
#include "velum/common.h"
#include "velum/fields.h"
#include "velum/output.h"
#include "velum/output_extra.h"
#include "velum/peri.h"
#include "velum/peri_bending.h"
#include "velum/preview.h"
#include "velum/run.h"
#include "velum/thermal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define HISTORY_SAMPLES_MAX 200  /* history rows per run: steps/10 within [20, 200], so the */
#define HISTORY_SAMPLES_MIN 20   /* energy sums cost at most about a tenth of the bond loop */
#define REPORT_HISTORY_MAX 100   /* rows copied into report.json */
#define ENERGY_GROWTH_LIMIT 100.0 /* kinetic energy above this multiple of the energy put in */
#define GROWTH_CHECK_FROM 10      /* the trapezoidal work lags the kinetic energy by a step */
#define CHECK_WALL_EVERY 16      /* steps between clock reads (timeout, cancel, progress) */

/* ---------------------------------------------------------------- run */

/* dst = src, m doubles, by the plan's threads (the last finite state at every history sample:
 * two copies of 24 bytes per node, which one thread alone makes about as long as a step). */
static void copy_state(double *restrict dst, const double *restrict src, size_t m, int threads)
{
    const size_t blk = 8192;
    const size_t nb = (m + blk - 1) / blk;
#pragma omp parallel for schedule(static) num_threads(threads)
    for (size_t b = 0; b < nb; b++) {
        const size_t lo = b * blk;
        memcpy(dst + lo, src + lo, (m - lo < blk ? m - lo : blk) * sizeof *dst);
    }
}

struct history {
    size_t n, cap;
    struct vl_history_row *rows;
};

static int history_add(struct history *h, const struct vl_history_row *row)
{
    if (h->n == h->cap) {
        size_t cap = h->cap ? 2 * h->cap : 256;
        struct vl_history_row *r = realloc(h->rows, cap * sizeof *r);
        if (r == NULL)
            return VL_ENOMEM;
        h->rows = r;
        h->cap = cap;
    }
    h->rows[h->n++] = *row;
    return VL_OK;
}

/* Divergence seen in the kinetic energy ke at `step` (time t, external work w): non-finite, or
 * grown past ENERGY_GROWTH_LIMIT x the energy put in. Writes the reason to detail. */
static int ke_diverged(double ke, double w, double e0, long step, double t, char *detail,
                       size_t size)
{
    double in = fabs(e0) + fabs(w);
    if (!isfinite(ke) || !isfinite(w)) {
        snprintf(detail, size, "non-finite velocities at step %ld (t = %g s)", step, t);
        return 1;
    }
    if (step >= GROWTH_CHECK_FROM && in > 0.0 && ke > ENERGY_GROWTH_LIMIT * in) {
        snprintf(detail, size, "kinetic energy %.3g J grew past %g x the energy put in (%.3g J) "
                 "at step %ld (t = %g s)", ke, ENERGY_GROWTH_LIMIT, in, step, t);
        return 1;
    }
    return 0;
}

/* What the run writes, and the scratch it writes from. */
struct outputs {
    unsigned fields;   /* fields actually written */
    size_t frames;
    double *times;     /* frames */
    double *buf;       /* n x 3 scratch */
    double *last_y, *last_v; /* the last finite state (for a diverged run): v only where the
                              * velocity is written (NULL otherwise) */
    double last_t;
};

static int all_finite(const double *a, size_t n)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++)
        s += a[i] * 0.0;
    return s == 0.0; /* NaN or inf anywhere makes the sum NaN */
}

static int write_frame(struct vl_h5 *h5, const struct vl_peri_plan *p, struct vl_peri_state *st,
                       struct outputs *o, size_t frame, const double *y, const double *v,
                       struct vl_error *err)
{
    int rc = VL_OK;
    size_t n = p->n;
    const struct vl_field_state fs = {n, y, p->X, v};
    VL_CHECK(vl_fields_frame_write_state(h5, o->fields, frame, &fs, o->buf, err));
    if (o->fields & VL_FIELD_DAMAGE) {
        vl_peri_damage(p, st, o->buf);
        VL_CHECK(vl_field_frame_write(h5, VL_FIELD_DAMAGE, frame, o->buf, err));
    }
    if (o->fields & VL_FIELD_PLASTIC_STRETCH) {
        vl_peri_plastic_field(p, st, o->buf);
        VL_CHECK(vl_field_frame_write(h5, VL_FIELD_PLASTIC_STRETCH, frame, o->buf, err));
    }
cleanup:
    return rc;
}

static int open_result(struct vl_run *r, const struct vl_peri_plan *p, struct outputs *o,
                       struct vl_h5 **out, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_h5 *h5 = NULL;
    char *spec = NULL;
    size_t n = p->n;
    VL_CHECK(vl_h5_open(r->out_dir, &h5, err));
    spec = json_dumps(r->scene->spec, JSON_COMPACT | JSON_SORT_KEYS);
    VL_CHECK(vl_h5_attr_string(h5, "format", "velum-result", err));
    VL_CHECK(vl_h5_attr_int(h5, "format_version", 1, err));
    VL_CHECK(vl_h5_attr_string(h5, "model", "peridynamic", err));
    VL_CHECK(vl_h5_attr_string(h5, "job_id", r->job_id != NULL ? r->job_id : "", err));
    VL_CHECK(vl_h5_attr_string(h5, "spec", spec != NULL ? spec : "{}", err));
    VL_CHECK(vl_h5_attr_string(h5, "velum_version", VL_VERSION, err));
    size_t d2[2] = {n, 2};
    VL_CHECK(vl_h5_write(h5, "/mesh/reference", VL_F64, 2, d2, p->X, err));
    size_t d1[1] = {n};
    VL_CHECK(vl_h5_write(h5, "/mesh/area", VL_F64, 1, d1, p->area, err));
    VL_CHECK(vl_fields_frames_create(h5, o->fields, o->frames, n, 0, err));
    if (o->fields & VL_FIELD_TEMPERATURE)
        VL_CHECK(vl_field_write(h5, VL_FIELD_TEMPERATURE, n, 0, p->theta, err));
    *out = h5;
    h5 = NULL;
cleanup:
    free(spec);
    vl_h5_abort(h5);
    return rc;
}

/* preview.svg: the damage map (fracture scenes) or the displacement magnitude, at the last
 * written state. Written after the last frame, so it draws in the run's scratch: the damage or
 * the displacement in the kernels' work array (at least 3 n doubles), nothing allocated at the
 * run's peak. */
static int write_preview(struct vl_run *r, const struct vl_peri_plan *p,
                         struct vl_peri_state *st, struct outputs *o,
                         const struct vl_preview_curve *curve, struct vl_error *err)
{
    double *damage = NULL, *u = NULL;
    const double *y = o->last_y;
    if (p->features & VL_PERI_FRACTURE) {
        damage = st->work;
        vl_peri_damage(p, st, damage);
    } else {
        u = st->work;
        for (size_t i = 0; i < p->n; i++) {
            u[3 * i] = y[3 * i] - p->X[2 * i];
            u[3 * i + 1] = y[3 * i + 1] - p->X[2 * i + 1];
            u[3 * i + 2] = y[3 * i + 2];
        }
    }
    const char *name = r->scene->name[0] ? r->scene->name
                                         : (damage ? "peridynamic damage" : "peridynamic displacement");
    struct vl_preview_damage pv = {.title = name, .n_nodes = p->n, .x = y, .damage = damage,
                                   .u = u, .spacing = p->spacing,
                                   .curve = curve != NULL && curve->n > 0 ? curve : NULL};
    return vl_preview_damage_write(r->out_dir, &pv, err);
}

/* The description of result.xdmf: fl[VL_FIELDS_MAX] holds its fields. */
static struct vl_xdmf xdmf_describe(const struct vl_peri_plan *p, const struct outputs *o,
                                    struct vl_xdmf_field *fl)
{
    return vl_fields_xdmf(o->fields, VL_XDMF_POLYVERTEX, p->n, 0, o->frames, o->times, fl);
}

/* The front tracker of the wave_speed reference: the lattice row nearest the centre line, in x
 * order; at each history sample the front is where that row's x-velocity last crosses half the
 * piston speed (past the dispersive ripples behind the front), and the speed is the
 * least-squares slope of the front position against time while the front is between x_lo and
 * x_hi (formed, and not yet near the far edge). */
struct wave {
    int on;
    size_t n;          /* row nodes */
    size_t *row;       /* owned: node indices sorted by x */
    double v_piston, c_ref, x_lo, x_hi;
    size_t ns, cap;    /* tracked samples */
    double *t, *x;     /* owned */
    double *err;       /* owned: running error per history row (NaN = none yet) */
    size_t n_err, cap_err;
};

static int cmp_x(const void *a, const void *b)
{
    const double *pa = a, *pb = b;
    return (pa[0] > pb[0]) - (pa[0] < pb[0]);
}

static int wave_init(struct wave *w, const struct vl_scene *s, const struct vl_peri_plan *p,
                     struct vl_error *err)
{
    int rc = VL_OK;
    double *key = NULL;
    memset(w, 0, sizeof *w);
    if (s->reference != VL_REF_WAVE_SPEED)
        return VL_OK;
    w->on = 1;
    w->v_piston = s->bcs[0].value[0];
    w->c_ref = wave_speed_reference(&s->pmat);
    w->x_lo = piston_depth(s) + WAVE_FORM * p->horizon;
    w->x_hi = s->geom.width - WAVE_FORM * p->horizon;
    double yc = 0.5 * s->geom.height, best = HUGE_VAL;
    for (size_t i = 0; i < p->n; i++)
        best = fmin(best, fabs(p->X[2 * i + 1] - yc));
    double y_row = HUGE_VAL;
    for (size_t i = 0; i < p->n; i++) {
        if (fabs(p->X[2 * i + 1] - yc) <= best + 1e-9 * p->spacing)
            y_row = fmin(y_row, p->X[2 * i + 1]); /* of two rows equally near, the lower */
    }
    for (size_t i = 0; i < p->n; i++)
        w->n += fabs(p->X[2 * i + 1] - y_row) <= 1e-9 * p->spacing;
    key = vl_malloc_array(2 * w->n, sizeof *key);
    w->row = vl_malloc_array(w->n, sizeof *w->row);
    if (key == NULL || w->row == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the wave front row");
    size_t k = 0;
    for (size_t i = 0; i < p->n; i++) {
        if (fabs(p->X[2 * i + 1] - y_row) <= 1e-9 * p->spacing) {
            key[2 * k] = p->X[2 * i];
            key[2 * k + 1] = (double)i;
            k++;
        }
    }
    qsort(key, w->n, 2 * sizeof *key, cmp_x);
    for (k = 0; k < w->n; k++)
        w->row[k] = (size_t)key[2 * k + 1];
cleanup:
    free(key);
    return rc;
}

static void wave_free(struct wave *w)
{
    free(w->row);
    free(w->t);
    free(w->x);
    free(w->err);
}

/* Least-squares slope of the tracked front, or NaN with fewer than WAVE_SAMPLES samples. */
static double wave_speed_measured(const struct wave *w)
{
    if (w->ns < WAVE_SAMPLES)
        return NAN;
    double mt = 0.0, mx = 0.0;
    for (size_t k = 0; k < w->ns; k++) {
        mt += w->t[k];
        mx += w->x[k];
    }
    mt /= (double)w->ns;
    mx /= (double)w->ns;
    double stt = 0.0, stx = 0.0;
    for (size_t k = 0; k < w->ns; k++) {
        stt += (w->t[k] - mt) * (w->t[k] - mt);
        stx += (w->t[k] - mt) * (w->x[k] - mx);
    }
    return stt > 0.0 ? stx / stt : NAN;
}

/* Tracks the front at a history sample and records the running error (NaN when none yet). */
static int wave_sample(struct wave *w, const struct vl_peri_plan *p,
                       const struct vl_peri_state *st)
{
    if (!w->on)
        return VL_OK;
    double half = 0.5;
    size_t last = w->n;
    for (size_t k = 0; k < w->n; k++) {
        if (st->v[3 * w->row[k]] / w->v_piston >= half)
            last = k;
    }
    if (last + 1 < w->n) {
        size_t i = w->row[last], j = w->row[last + 1];
        double ui = st->v[3 * i] / w->v_piston, uj = st->v[3 * j] / w->v_piston;
        double xf = p->X[2 * i] + (p->X[2 * j] - p->X[2 * i]) * (ui - half) / (ui - uj);
        if (xf > w->x_lo && xf < w->x_hi) {
            if (w->ns == w->cap) {
                size_t cap = w->cap ? 2 * w->cap : 64;
                double *t = realloc(w->t, cap * sizeof *t);
                if (t == NULL)
                    return VL_ENOMEM;
                w->t = t;
                double *x = realloc(w->x, cap * sizeof *x);
                if (x == NULL)
                    return VL_ENOMEM;
                w->x = x;
                w->cap = cap;
            }
            w->t[w->ns] = st->t;
            w->x[w->ns] = xf;
            w->ns++;
        }
    }
    if (w->n_err == w->cap_err) {
        size_t cap = w->cap_err ? 2 * w->cap_err : 256;
        double *e = realloc(w->err, cap * sizeof *e);
        if (e == NULL)
            return VL_ENOMEM;
        w->err = e;
        w->cap_err = cap;
    }
    w->err[w->n_err++] = fabs(wave_speed_measured(w) / w->c_ref - 1.0);
    return VL_OK;
}

/* report.error of the wave_speed reference (contract 4: l2 and linf are the relative error of
 * the single number). Returns NULL when the front could not be tracked. */
static json_t *wave_error_json(const struct wave *w)
{
    double c = wave_speed_measured(w);
    if (!isfinite(c))
        return NULL;
    double e = fabs(c / w->c_ref - 1.0);
    return json_pack("{s:s, s:f, s:f, s:{s:f, s:f, s:f, s:I}, s:s}", "reference", "wave_speed",
                     "l2", e, "linf", e, "quantities", "wave_speed", e, "wave_speed_value", c,
                     "wave_speed_reference", w->c_ref, "front_samples", (json_int_t)w->ns,
                     "source", "plate P-wave speed sqrt(9E/(8 rho)) at nu = 1/3 (physics.md P3; "
                     "Graff 1975): least-squares speed of the half-piston-speed front on the "
                     "centre row");
}

/* One report.history row; with a reference, the running error of that sample ("error"). */
static json_t *history_json(const struct vl_history_row *w, const struct wave *wv,
                            const struct vl_peri_griffith *gr, size_t k)
{
    struct vl_jb jb = {0};
    json_t *row = json_pack("{s:f, s:I, s:f, s:f, s:f}", "wall_seconds", w->wall_seconds, "step",
                            (json_int_t)w->step, "time", w->time, "residual", w->residual,
                            "balance_error", w->residual);
    if (wv->on && k < wv->n_err && isfinite(wv->err[k]))
        vl_jb_set(&jb, row, "error", json_real(wv->err[k]));
    if (gr->on && k < gr->n_err && isfinite(gr->err[k]))
        vl_jb_set(&jb, row, "error", json_real(gr->err[k]));
    return vl_jb_take(&jb, row);
}

/* report.plan: the force terms this scene used and every array the run allocated (name ->
 * bytes), mirroring the membrane's plan. Arrays are listed from the plan and state pointers, so
 * an array that was not allocated cannot appear. */
static json_t *plan_json(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                         const struct outputs *o, const struct wave *w,
                         const struct vl_peri_griffith *gr)
{
    struct vl_jb jb = {0};
    json_t *terms = json_array();
    vl_jb_append(&jb, terms, json_string(p->law->term));
    if (p->features & VL_PERI_FRACTURE)
        vl_jb_append(&jb, terms, json_string("fracture"));
    if (p->features & VL_PERI_THERMAL)
        vl_jb_append(&jb, terms, json_string("thermal_stretch"));
    static const char *const load_name[] = {"pressure", "traction", "gravity", "impactor"};
    for (int l = 0; l < p->n_loads; l++) {
        int dup = 0;
        for (int k = 0; k < l; k++)
            dup |= p->loads[k].type == p->loads[l].type;
        if (!dup)
            vl_jb_append(&jb, terms, json_string(load_name[p->loads[l].type]));
    }
    if (p->features & VL_PERI_IMPACTOR)
        vl_jb_append(&jb, terms, json_string("contact"));
    if (p->damping > 0.0)
        vl_jb_append(&jb, terms, json_string("damping"));
    if (p->bend != NULL)
        vl_jb_append(&jb, terms, json_string("bending"));

    json_t *a = json_object();
    size_t n = p->n, nb = p->nb;
#define ARR(name, ptr, count, size)                                                              \
    do {                                                                                        \
        if ((ptr) != NULL)                                                                      \
            vl_jb_set(&jb, a, name, json_integer((json_int_t)((count) * (size))));         \
    } while (0)
    ARR("reference", p->X, 2 * n, sizeof *p->X);
    ARR("area", p->area, n, sizeof *p->area);
    ARR("mass", p->mass, n, sizeof *p->mass);
    /* bond_offsets: the CSR offsets and the kernels' block map and pattern family (p->fast) */
    ARR("bond_offsets", p->off, 1, (n + 1) * sizeof *p->off + vl_peri_fast_bytes(p->fast));
    ARR("bond_neighbour", p->nbr, nb, sizeof *p->nbr);
    ARR("bond_class", p->bond_class, nb, sizeof *p->bond_class);
    ARR("bond_class", p->bond_class16, nb, sizeof *p->bond_class16);
    ARR("bond_length_classes", p->class_inv_len, p->n_class,
        sizeof *p->class_inv_len + sizeof *p->class_beta);
    ARR("boundary_index", p->bc_of, n, sizeof *p->bc_of);
    ARR("boundary_components", p->bc_c, 3 * n, sizeof *p->bc_c);
    ARR("temperature", p->theta, n, sizeof *p->theta);
    ARR("pressure_shape", p->Kinv, 3 * n, sizeof *p->Kinv);
    size_t tn = 0;
    for (int l = 0; l < p->n_loads; l++)
        tn += p->loads[l].nodes != NULL ? p->loads[l].n_nodes : 0;
    if (tn > 0)
        vl_jb_set(&jb, a, "traction_nodes",
                            json_integer((json_int_t)(tn * (sizeof(int32_t) + 3 * sizeof(double)))));
    /* position: y and the bond kernels' scratch (its structure-of-arrays copy, chunk sums) */
    ARR("position", st->y, 1,
        (3 * n + (st->work != NULL ? 3 * n + 2 * ((n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK) : 0)) *
            sizeof *st->y);
    ARR("velocity", st->v, 3 * n, sizeof *st->v);
    ARR("force", st->f, 3 * n, sizeof *st->f);
    /* dynamics.c keeps the external force and the step's displacement (6 n doubles) with it */
    if (vl_peri_state_scratch_bytes(p, st) > 0)
        vl_jb_set(&jb, a, "external_force_and_step",
                            json_integer((json_int_t)vl_peri_state_scratch_bytes(p, st)));
    ARR("bond_alive", st->alive, nb, sizeof *st->alive);
    ARR("block_intact", st->intact, n, sizeof *st->intact);
    ARR("viscous_history", st->d, nb, sizeof *st->d);
    /* the previous step's positions (and chunk sums), the size of the kernels' scratch */
    ARR("previous_position", st->y_prev, 1,
        (3 * n + 2 * ((n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK)) * sizeof *st->y_prev);
    ARR("plastic_stretch", st->s_p, nb, sizeof *st->s_p);
    ARR("hardening", st->kappa, nb, sizeof *st->kappa);
    ARR("yield_summary", st->yielded, vl_peri_yield_words(p), sizeof *st->yielded);
    ARR("law_history", st->h, nb * (size_t)p->law->history, sizeof *st->h);
    if (p->bend != NULL) {
        ARR("bending_partner", p->bend->partner, nb, sizeof *p->bend->partner);
        ARR("bending_far", p->bend->far, nb, sizeof *p->bend->far);
        /* each thread's force window: 6 doubles for each of the bonds within reach of a node */
        ARR("bending_window", p->bend->win, (size_t)p->threads * p->bend->window,
            6 * sizeof *p->bend->win);
        const struct vl_peri_bend_clamp *c = p->bend->clamp;
        if (c != NULL) {
            /* per node: ghost index, pair weight, stable-step stiffness; per ghost: its node,
             * map offset, position and force scratch; per map entry: source node, coefficient */
            size_t cb = n * (sizeof *c->ghost_of + sizeof *c->weight + sizeof *c->kstab) +
                        c->ng * (sizeof *c->node + 4 * sizeof *c->gy) +
                        (c->ng + 1) * sizeof *c->moff +
                        c->moff[c->ng] * (sizeof *c->msrc + sizeof *c->mc);
            ARR("bending_clamp", c->ghost_of, 1, cb);
        }
    }
    ARR("output_scratch", o->buf, 3 * n, sizeof *o->buf);
    ARR("last_finite_state", o->last_y, (o->last_v != NULL ? 6 : 3) * n, sizeof *o->last_y);
    ARR("wave_front_row", w->row, w->n, sizeof *w->row);
    ARR("griffith_watched_bonds", gr->watch, gr->n_watch, sizeof *gr->watch + sizeof *gr->ext);
#undef ARR
    json_int_t bytes = 0;
    const char *key;
    json_t *v;
    json_object_foreach(a, key, v)
        bytes += json_integer_value(v);
    return vl_jb_take(&jb, json_pack("{s:o, s:s, s:o, s:I}", "terms", terms, "kernel",
                                     p->kernel_name, "arrays", a, "bytes", bytes));
}

/* ---------------------------------------------------------------- checkpoints */

/* Checkpoints of this run (peri_ckpt.h): on when solver.checkpoint_interval > 0 and the run has
 * no wave_speed or griffith reference (their trackers keep state that is not checkpointed). */
struct ckpt {
    int on, resumed;
    uint64_t hash;
    double interval, last; /* seconds between checkpoints; wall time of the last one */
    long written;
    double seconds; /* wall time spent writing them */
    struct vl_peri_loop loop; /* what the resumed run goes on from */
};

/* Tries the checkpoint in the output folder; VL_ESPEC (with the reason) when it is refused. */
static int try_resume(struct vl_run *r, const struct vl_peri_plan *p, struct vl_peri_state *st,
                      struct vl_h5 *h5, struct ckpt *ck, const struct vl_peri_ckpt_io *io,
                      struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_ckpt *c = NULL;
    VL_CHECK(vl_ckpt_read(r->out_dir, ck->hash, &c, err));
    VL_CHECK(vl_peri_ckpt_load(c, p, st, &ck->loop, io, err));
    VL_CHECK(vl_h5_journal_open(h5, ck->loop.journal, err));
cleanup:
    vl_ckpt_free(c);
    return rc;
}

/* Starts the checkpoints of a run: resumes from the folder's checkpoint when asked and it fits
 * (ck->resumed), else starts over from a fresh state, result file and record (a refused
 * checkpoint is logged); then opens the frame journal. */
static int ckpt_start(struct vl_run *r, const struct vl_peri_plan *p, struct vl_peri_state **st,
                      struct vl_h5 **h5, struct outputs *o, struct vl_peri_react *pr,
                      const struct vl_peri_ckpt_io *io, struct ckpt *ck, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_scene *s = r->scene;
    ck->hash = vl_ckpt_spec_hash(s);
    ck->interval = s->solver.checkpoint_interval;
    ck->last = vl_wall_seconds();
    if (r->resume) {
        struct vl_error why = {0};
        int tr = try_resume(r, p, *st, *h5, ck, io, &why);
        if (tr == VL_OK) {
            ck->resumed = 1;
            vl_log_printf(r->log, "resumed from the checkpoint at step %ld (t = %.6g s)",
                          ck->loop.step, (*st)->t);
            return VL_OK;
        }
        if (tr == VL_ENOMEM)
            VL_FAIL_GOTO(err, VL_ENOMEM, "%s", why.msg);
        vl_log_printf(r->log, "checkpoint not used (%s): starting over", why.msg);
        /* whatever the attempt restored is discarded */
        vl_peri_state_free(*st);
        *st = NULL;
        VL_CHECK(vl_peri_state_new(p, s, st, err));
        vl_h5_abort(*h5);
        *h5 = NULL;
        VL_CHECK(open_result(r, p, o, h5, err));
        vl_peri_react_free(pr);
        VL_CHECK(vl_peri_react_init(pr, s, p, o->frames, err));
        *io->n = 0;
        memset(o->times, 0, o->frames * sizeof *o->times);
    }
    VL_CHECK(vl_h5_journal_open(*h5, 0, err));
cleanup:
    return rc;
}

/* Writes a checkpoint at this (synchronised) sample when the interval has passed. */
static int ckpt_maybe(struct vl_run *r, const struct vl_peri_plan *p,
                      const struct vl_peri_state *st, struct vl_h5 *h5, struct ckpt *ck,
                      const struct vl_peri_loop *loop, const struct vl_peri_ckpt_io *io,
                      struct vl_error *err)
{
    int rc = VL_OK;
    const double t0 = vl_wall_seconds();
    if (t0 - ck->last < ck->interval)
        return VL_OK;
    struct vl_peri_loop lp = *loop;
    VL_CHECK(vl_h5_journal_sync(h5, &lp.journal, err));
    VL_CHECK(vl_peri_ckpt_save(r->out_dir, ck->hash, p, st, &lp, io, err));
    ck->written++;
    ck->seconds += vl_wall_seconds() - t0;
    ck->last = vl_wall_seconds();
cleanup:
    return rc;
}

/* ---------------------------------------------------------------- the run */

enum term { T_COMPLETED, T_DIVERGED, T_TIMEOUT, T_CANCELED };

/* One run: what the setup made, the loop's counters and accounts, and how it ended. */
struct prun {
    struct vl_run *r;
    const struct vl_scene *s;
    struct vl_peri_plan *p;
    struct vl_peri_state *st;
    struct vl_h5 *h5;
    struct history hist;
    struct outputs o;
    struct wave wv;
    struct vl_peri_griffith gr;
    struct vl_peri_react pr;
    struct ckpt ck;
    struct vl_thermal_info thermal;
    enum term term;
    int stop; /* the loop ends (term says why) */
    char detail[256];
    double t0, t_setup, t_solve, t_out; /* wall clock at the start and after each phase */
    double T, dt, dt_stable;
    long steps, step, sample_every, frame_step0;
    size_t next_frame;
    double e0, se0, ke, se, bal; /* initial energy; the last sample's energies and balance */
    double se_step; /* the stored energy the last step's force pass summed, when have_se */
    int have_se;
};

/* The plan, the conduction field, the state, the references' trackers, the step and steps. */
static int run_plan(struct prun *R, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_scene *s = R->s;
    VL_CHECK(vl_peri_plan_new(s, R->r->threads > 0 ? R->r->threads : 1, &R->p, err));
    struct vl_peri_plan *p = R->p;
    if (s->temp.type == VL_TEMP_CONDUCTION) {
        /* the steady conduction field at the nodes, before the first force evaluation */
        struct vl_thermal_info *th = &R->thermal;
        rc = vl_thermal_solve_sheet(s, p->X, p->n, p->theta, th, err);
        if (rc == VL_ENUMERIC)
            vl_run_terminate(R->r, "not_converged", "%s", err->msg);
        VL_CHECK(rc);
        vl_log_printf(R->r->log, "thermal: conduction field %.6g .. %.6g K on a %d x %d grid, %d Newton "
                      "iterations, relative residual %.3e", th->t_min, th->t_max,
                      th->grid_cells[0], th->grid_cells[1], th->newton_iterations,
                      th->residual);
    }
    VL_CHECK(vl_peri_state_new(p, s, &R->st, err));
    VL_CHECK(wave_init(&R->wv, s, p, err));
    VL_CHECK(vl_peri_griffith_init(&R->gr, s, p, err));
    R->dt_stable = vl_peri_dt_stable(p);
    double dt_req = s->solver.dt_auto ? s->solver.safety * R->dt_stable : s->solver.dt;
    if (!(dt_req > 0.0) || !isfinite(dt_req))
        VL_FAIL_GOTO(err, VL_ESPEC, "no usable time step (stable bound %g s)", R->dt_stable);
    if (!s->solver.dt_auto && dt_req > R->dt_stable)
        VL_FAIL_GOTO(err, VL_ESPEC, "dt = %g s is above the stable step bound %g s", dt_req, R->dt_stable);
    R->T = s->solver.end_time;
    R->steps = (long)ceil(R->T / dt_req - 1e-9);
    if (R->steps < 1)
        R->steps = 1;
    R->dt = R->T / (double)R->steps;
cleanup:
    return rc;
}

/* The fields and frames the run writes, their buffers, the result file and the reactions. */
static int run_outputs(struct prun *R, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_scene *s = R->s;
    const struct vl_peri_plan *p = R->p;
    struct outputs *o = &R->o;
    unsigned have = vl_fields_computed(); /* position, displacement, velocity */
    if (p->features & VL_PERI_FRACTURE)
        have |= VL_FIELD_DAMAGE;
    if (p->features & VL_PERI_PLASTIC)
        have |= VL_FIELD_PLASTIC_STRETCH;
    if (p->theta != NULL)
        have |= VL_FIELD_TEMPERATURE;
    o->fields = s->output.fields & have;
    o->frames = s->output.frames > 0 ? (size_t)s->output.frames : 1;
    /* more frames than states (steps + 1, the initial one included): one frame per step, never
     * a frame without a state of its own */
    if (o->frames > (size_t)R->steps + 1) {
        o->frames = (size_t)R->steps + 1;
        vl_log_printf(R->r->log, "output.frames %d exceeds the %ld steps: writing one frame per step "
                      "(%zu frames)", s->output.frames, R->steps, o->frames);
    }
    o->times = vl_calloc(o->frames, sizeof *o->times);
    /* the frame scratch: only for fields computed from the state (position and velocity are
     * written straight from it) */
    const int scratch = vl_fields_scratch(o->fields, p->n) > 0 ||
                        (o->fields & (VL_FIELD_DAMAGE | VL_FIELD_PLASTIC_STRETCH)) != 0;
    if (scratch)
        o->buf = vl_malloc_array(3 * p->n, sizeof *o->buf);
    /* the last finite state: what the frames of a diverged run are written from */
    const int keep_v = (o->fields & VL_FIELD_VELOCITY) != 0;
    o->last_y = vl_malloc_array(3 * p->n, sizeof *o->last_y);
    if (keep_v)
        o->last_v = vl_malloc_array(3 * p->n, sizeof *o->last_v);
    if (o->times == NULL || (scratch && o->buf == NULL) || o->last_y == NULL ||
        (keep_v && o->last_v == NULL))
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for output buffers");
    VL_CHECK(open_result(R->r, p, o, &R->h5, err));
    VL_CHECK(vl_peri_react_init(&R->pr, s, p, o->frames, err));
    vl_log_printf(R->r->log, "peridynamic: %zu nodes, %zu directed bonds (%zu removed by notches), "
                  "kernel %s, dt %.6g s (stable %.6g s), %ld steps", p->n, p->nb,
                  p->removed_by_notches, p->kernel_name, R->dt, R->dt_stable, R->steps);
cleanup:
    return rc;
}

/* The loop's start: the history sampling, the initial energies, and the checkpoint it resumes
 * from when there is one. */
static int run_start(struct prun *R, const struct vl_peri_ckpt_io *io, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_scene *s = R->s;
    /* frame k is written at step frame_step(k) */
    R->frame_step0 = R->o.frames >= 2 ? 0 : R->steps;
    long n_samples = R->steps / 10;
    if (n_samples > HISTORY_SAMPLES_MAX)
        n_samples = HISTORY_SAMPLES_MAX;
    if (n_samples < HISTORY_SAMPLES_MIN)
        n_samples = HISTORY_SAMPLES_MIN;
    R->sample_every = R->steps / n_samples > 0 ? R->steps / n_samples : 1;
    const double ke0 = vl_peri_kinetic_energy(R->p, R->st);
    R->se0 = vl_peri_strain_energy(R->p, R->st) + vl_peri_bend_energy(R->p, R->st);
    R->e0 = ke0 + R->se0;
    R->t_setup = vl_wall_seconds();
    R->ke = ke0;
    R->se = R->se0;
    R->ck.on = s->solver.checkpoint_interval > 0.0 && !R->wv.on && !R->gr.on;
    if (R->ck.on)
        VL_CHECK(ckpt_start(R->r, R->p, &R->st, &R->h5, &R->o, &R->pr, io, &R->ck, err));
    if (R->ck.resumed) { /* the loop goes on after the checkpoint's sample */
        R->step = R->ck.loop.step;
        R->next_frame = (size_t)R->ck.loop.next_frame;
        R->ke = R->ck.loop.ke;
        R->se = R->ck.loop.se;
        R->bal = R->ck.loop.bal;
    }
    memcpy(R->o.last_y, R->st->y, 3 * R->p->n * sizeof *R->st->y);
    if (R->o.last_v != NULL)
        memcpy(R->o.last_v, R->st->v, 3 * R->p->n * sizeof *R->st->v);
    R->o.last_t = R->ck.resumed ? R->ck.loop.last_t : 0.0;
cleanup:
    return rc;
}

/* The history sample (and the frame's copy of the state) at this step: energies, balance,
 * divergence, reactions. Sets R->stop when the run diverged. */
static int run_sample(struct prun *R, struct vl_error *err)
{
    int rc = VL_OK;
    const struct vl_peri_plan *p = R->p;
    struct vl_peri_state *st = R->st;
    const long step = R->step;
    vl_peri_sync(p, st); /* the pending half kick: v at st->t */
    R->ke = st->kinetic;
    if (step > 0 && ke_diverged(R->ke, st->external_work, R->e0, step, st->t, R->detail,
                                sizeof R->detail)) {
        R->term = T_DIVERGED;
        R->stop = 1;
        return VL_OK;
    }
    /* the step's force pass summed both (bitwise vl_peri_strain_energy's and
     * vl_peri_bend_energy's values) */
    if (step == 0)
        R->se = R->se0; /* the state the setup summed it for */
    else if (R->have_se)
        R->se = R->se_step + st->bend_energy;
    else
        R->se = vl_peri_strain_energy(p, st) + vl_peri_bend_energy(p, st);
    double in = R->e0 + st->external_work;
    double tot = R->ke + R->se + st->dissipated;
    double scale = fmax(fmax(fabs(in), R->ke + R->se), fabs(R->e0) + fabs(st->external_work));
    R->bal = scale > 0.0 ? fabs(tot - in) / scale : 0.0;
    if (!isfinite(R->se) || !isfinite(R->bal)) {
        R->term = T_DIVERGED;
        R->stop = 1;
        snprintf(R->detail, sizeof R->detail, "non-finite strain energy at step %ld (t = %g s)",
                 step, st->t);
        return VL_OK;
    }
    struct vl_history_row row = {(double)step, st->t, vl_wall_seconds() - R->t0, R->bal, R->ke,
                                 R->se, st->external_work, R->dt};
    if (history_add(&R->hist, &row) != VL_OK || wave_sample(&R->wv, p, st) != VL_OK ||
        vl_peri_griffith_sample(&R->gr) != VL_OK)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the history");
    if (R->pr.r != NULL) {
        vl_peri_react_eval(&R->pr, R->s, p, st, step);
        VL_CHECK(vl_react_sample(R->pr.r, err));
    }
    if (step > 0) { /* at step 0 the copies before the loop have this state */
        copy_state(R->o.last_y, st->y, 3 * p->n, p->threads);
        if (R->o.last_v != NULL)
            copy_state(R->o.last_v, st->v, 3 * p->n, p->threads);
    }
    R->o.last_t = st->t;
cleanup:
    return rc;
}

/* Every CHECK_WALL_EVERY steps: a cancel (with a last checkpoint where this step has none,
 * `sampled` saying whether it has), the timeout, the progress line. */
static int run_control(struct prun *R, int sampled, const struct vl_peri_ckpt_io *io,
                       struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_peri_state *st = R->st;
    const long step = R->step;
    if (R->r->cancel != NULL && *R->r->cancel) {
        R->term = T_CANCELED;
        R->stop = 1;
        snprintf(R->detail, sizeof R->detail, "stopped by a signal at step %ld (t = %g s)", step,
                 st->t);
        if (R->ck.on && step > 0 && !sampled) {
            /* a last checkpoint here, so that a resumed run (a drain) loses nothing: the
             * pending half kick applied now gives the bits the next step's fused kick would
             * (vl_peri_step_deferred), and this step's sample, if any, is done */
            vl_peri_sync(R->p, st);
            const struct vl_peri_loop lp = {step, R->next_frame, R->ke, R->se, R->bal,
                                            R->o.last_t, 0};
            R->ck.last = -INFINITY;
            VL_CHECK(ckpt_maybe(R->r, R->p, st, R->h5, &R->ck, &lp, io, err));
        }
        return VL_OK;
    }
    double now = vl_wall_seconds();
    if (R->s->solver.timeout > 0.0 && now - R->r->t_start > R->s->solver.timeout) {
        R->term = T_TIMEOUT;
        R->stop = 1;
        snprintf(R->detail, sizeof R->detail, "solver.timeout %g s reached at step %ld of %ld "
                 "(t = %g s)", R->s->solver.timeout, step, R->steps, st->t);
        return VL_OK;
    }
    char msg[96];
    snprintf(msg, sizeof msg, "t = %.4g s, energy balance %.2e", st->t, R->bal);
    vl_run_progress(R->r, (double)step / (double)R->steps, step, msg, 0);
cleanup:
    return rc;
}

/* One step. Its second half kick waits for the next step's first pass (or a sample's sync),
 * which also sums the kinetic energy at this state: checked then. A step that ends at a sample
 * or a frame (frame_next) also sums the stored energy there. */
static void run_step(struct prun *R, int frame_next)
{
    struct vl_peri_state *st = R->st;
    const double t_now = st->t;
    const long nxt = R->step + 1;
    R->have_se = (nxt % R->sample_every == 0) || nxt == R->steps || frame_next;
    const int fresh = R->have_se ? vl_peri_step_deferred_energy(R->p, st, R->dt, &R->se_step)
                                 : vl_peri_step_deferred(R->p, st, R->dt);
    const double w_now = st->external_work; /* at t_now, as st->kinetic (peri.h) */
    R->step++;
    vl_peri_griffith_step(&R->gr, st, R->step);
    if (fresh) {
        R->ke = st->kinetic; /* at step - 1 */
        if (R->step - 1 > 0 &&
            ke_diverged(R->ke, w_now, R->e0, R->step - 1, t_now, R->detail, sizeof R->detail)) {
            R->term = T_DIVERGED;
            R->stop = 1;
        }
    }
}

/* The step at which frame k is written. */
static long frame_step(const struct prun *R, size_t k)
{
    return R->o.frames >= 2
               ? (long)llround((double)k * (double)R->steps / (double)(R->o.frames - 1))
               : R->frame_step0;
}

/* The time loop: samples, frames, checkpoints, control, steps. */
static int run_solve(struct prun *R, const struct vl_peri_ckpt_io *io, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_peri_state *st = R->st;
    int skip_sample = R->ck.resumed;
    for (;;) {
        int sample = (R->step % R->sample_every == 0) || R->step == R->steps;
        long want = frame_step(R, R->next_frame);
        int frame_now = R->next_frame < R->o.frames && R->step == want;
        if (skip_sample) { /* a resumed run: this step's sample and frame are in the checkpoint */
            sample = 0;
            frame_now = 0;
            skip_sample = 0;
        }
        /* after this iteration's frame (if any), the frame the next step may reach */
        long want_next = want;
        if (frame_now && R->next_frame + 1 < R->o.frames)
            want_next = frame_step(R, R->next_frame + 1);
        if (sample || frame_now) {
            VL_CHECK(run_sample(R, err));
            if (R->stop)
                break;
        }
        if (frame_now) {
            VL_CHECK(write_frame(R->h5, R->p, st, &R->o, R->next_frame, st->y, st->v, err));
            R->o.times[R->next_frame] = st->t;
            if (R->pr.r != NULL)
                vl_react_frame(R->pr.r, R->next_frame);
            R->next_frame++;
        }
        if (R->ck.on && (sample || frame_now) && R->step < R->steps) {
            const struct vl_peri_loop lp = {R->step, R->next_frame, R->ke, R->se, R->bal,
                                            R->o.last_t, 0};
            VL_CHECK(ckpt_maybe(R->r, R->p, st, R->h5, &R->ck, &lp, io, err));
        }
        if (R->step >= R->steps)
            break;
        if (R->step % CHECK_WALL_EVERY == 0) {
            VL_CHECK(run_control(R, sample || frame_now, io, err));
            if (R->stop)
                break;
        }
        const long nxt = R->step + 1;
        const int frame_next =
            (R->next_frame + (frame_now ? 1 : 0)) < R->o.frames && nxt == want_next;
        run_step(R, frame_next);
        if (R->stop)
            break;
    }
    vl_peri_sync(R->p, st);
    R->t_solve = vl_wall_seconds();
cleanup:
    return rc;
}

/* The result files: the remaining frames (with the last finite state when the run stopped
 * early), time, history and reactions, the XDMF views, then result.h5 published, history.csv,
 * result.xdmf and preview.svg. */
static int run_write(struct prun *R, struct vl_error *err)
{
    int rc = VL_OK;
    struct outputs *o = &R->o;
    const struct vl_peri_plan *p = R->p;
    if (R->term != T_COMPLETED) {
        if (!all_finite(o->last_y, 3 * p->n) ||
            (o->last_v != NULL && !all_finite(o->last_v, 3 * p->n)))
            VL_FAIL_GOTO(err, VL_EINTERNAL, "no finite state to write");
        if (R->pr.r != NULL)
            vl_react_fill_frames(R->pr.r, R->next_frame);
        while (R->next_frame < o->frames) {
            VL_CHECK(write_frame(R->h5, p, R->st, o, R->next_frame, o->last_y, o->last_v, err));
            o->times[R->next_frame] = o->last_t;
            R->next_frame++;
        }
    }
    size_t df[1] = {o->frames};
    VL_CHECK(vl_h5_write(R->h5, "/time", VL_F64, 1, df, o->times, err));
    if (R->pr.r != NULL) {
        VL_CHECK(vl_react_write_history(R->pr.r, R->h5, R->hist.rows, R->hist.n, err));
        VL_CHECK(vl_react_write_frames(R->pr.r, R->h5, err));
    } else {
        VL_CHECK(vl_h5_history(R->h5, R->hist.rows, R->hist.n, err));
    }
    /* result.xdmf: its per-frame views go into result.h5 before publishing */
    struct vl_xdmf_field xfl[VL_FIELDS_MAX];
    struct vl_xdmf xd = xdmf_describe(p, o, xfl);
    VL_CHECK(vl_xdmf_views(R->h5, &xd, err));
    {
        struct vl_h5 *h = R->h5;
        R->h5 = NULL;
        VL_CHECK(vl_h5_publish(h, err));
    }
    VL_CHECK(vl_history_csv_write(R->r->out_dir, R->hist.rows, R->hist.n, R->pr.r, err));
    VL_CHECK(vl_xdmf_write(R->r->out_dir, &xd, err));
    {
        /* the reaction curve against time below the map (velum/reactions.h) */
        struct vl_preview_curve curve;
        double *cbuf = NULL;
        char text[3][VL_REACT_TEXT];
        memset(&curve, 0, sizeof curve);
        rc = R->pr.r != NULL ? vl_react_curve(R->pr.r, 1, &curve, &cbuf, text, err) : VL_OK;
        if (rc == VL_OK)
            rc = write_preview(R->r, p, R->st, o, &curve, err);
        free(cbuf);
        VL_CHECK(rc);
    }
    R->t_out = vl_wall_seconds();
cleanup:
    return rc;
}

/* report.json: steps, frames, sizes, energies, stability, damage, bonds. */
static void report_main(struct prun *R, json_t *rep)
{
    const struct vl_scene *s = R->s;
    const struct vl_peri_plan *p = R->p;
    const struct vl_peri_state *st = R->st;
    const struct history *hist = &R->hist;
    vl_jb_set(&R->r->jb, rep, "steps", json_integer(R->step));
    vl_jb_set(&R->r->jb, rep, "frames", json_pack("{s:I, s:I}", "requested",
                                                 (json_int_t)(s->output.frames > 0 ? s->output.frames : 1),
                                                 "written", (json_int_t)R->o.frames));
    if (R->o.frames < (size_t)(s->output.frames > 0 ? s->output.frames : 1))
        vl_jb_set(&R->r->jb, json_object_get(rep, "frames"), "note",
                            json_string("output.frames exceeds the steps: one frame per step"));
    vl_jb_set(&R->r->jb, rep, "nodes", json_integer((json_int_t)p->n));
    vl_jb_set(&R->r->jb, rep, "dof", json_integer((json_int_t)(3 * p->n)));
    if (s->temp.type == VL_TEMP_CONDUCTION)
        vl_jb_set(&R->r->jb, rep, "thermal", vl_thermal_report(&R->thermal));
    double last_se = hist->n > 0 ? hist->rows[hist->n - 1].strain_energy : R->se;
    double last_ke = hist->n > 0 ? hist->rows[hist->n - 1].kinetic_energy : R->ke;
    double last_w = hist->n > 0 ? hist->rows[hist->n - 1].external_work : st->external_work;
    double last_bal = hist->n > 0 ? hist->rows[hist->n - 1].residual : R->bal;
    vl_jb_set(&R->r->jb, rep, "energy",
                        json_pack("{s:f, s:f, s:f, s:f, s:f, s:f}", "kinetic", last_ke, "strain",
                                  last_se, "external_work", last_w, "dissipated", st->dissipated,
                                  "initial", R->e0, "balance_error", last_bal));
    if (p->bend != NULL) /* the part of "strain" held by the bending pairs, final state (the
                          * last step's sum when it made one: no step came after it) */
        vl_jb_set(&R->r->jb, json_object_get(rep, "energy"), "bending",
                            json_real(R->have_se ? st->bend_energy : vl_peri_bend_energy(p, st)));
    vl_jb_set(&R->r->jb, rep, "stability",
                        json_pack("{s:f, s:f, s:i, s:f}", "dt", R->dt, "dt_stable", R->dt_stable,
                                  "retries", 0, "safety", R->dt / R->dt_stable));
    vl_jb_set(&R->r->jb, rep, "damage",
                        json_pack("{s:f, s:I}", "broken_fraction",
                                  vl_peri_broken_fraction(p, st), "bonds_removed_by_notches",
                                  (json_int_t)p->removed_by_notches));
    double solve_s = R->t_solve - R->t_setup;
    vl_jb_set(&R->r->jb, rep, "bonds",
                        json_pack("{s:I, s:s, s:f}", "directed", (json_int_t)p->nb, "kernel",
                                  p->kernel_name, "evaluations_per_second",
                                  solve_s > 0.0 ? (double)p->nb * (double)R->step / solve_s : 0.0));
    if (p->bend != NULL)
        vl_jb_set(&R->r->jb, json_object_get(rep, "bonds"), "bending_pairs",
                            json_integer((json_int_t)p->bend->pairs));
    json_t *h = json_array();
    size_t stride = hist->n > REPORT_HISTORY_MAX ? (hist->n + REPORT_HISTORY_MAX - 1) / REPORT_HISTORY_MAX
                                                 : 1;
    for (size_t k = 0; k < hist->n; k += stride)
        vl_jb_append(&R->r->jb, h, history_json(&hist->rows[k], &R->wv, &R->gr, k));
    if (hist->n > 0 && (hist->n - 1) % stride != 0)
        vl_jb_append(&R->r->jb, h, history_json(&hist->rows[hist->n - 1], &R->wv, &R->gr, hist->n - 1));
    vl_jb_set(&R->r->jb, rep, "history", h);
}

/* report.json: reactions, plan, the references' errors, checkpoints, phases (a finished run's
 * checkpoint and journal are removed). */
static int report_rest(struct prun *R, json_t *rep, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_peri_react *pr = &R->pr;
    if (pr->r != NULL && vl_react_samples(pr->r) > 0) {
        json_t *rj = vl_react_report(pr->r);
        vl_jb_set(&R->r->jb, rj, "momentum_rate", json_pack("[f, f, f]", pr->rate[0], pr->rate[1],
                                                           pr->rate[2]));
        vl_jb_set(&R->r->jb, rj, "damping_force", json_pack("[f, f, f]", pr->drag[0], pr->drag[1],
                                                           pr->drag[2]));
        vl_jb_set(&R->r->jb, rep, "reactions", rj);
    }
    vl_jb_set(&R->r->jb, rep, "plan", plan_json(R->p, R->st, &R->o, &R->wv, &R->gr));
    if (R->wv.on) {
        json_t *e = wave_error_json(&R->wv);
        if (e != NULL)
            vl_jb_set(&R->r->jb, rep, "error", e);
        else
            vl_log_printf(R->r->log, "wave_speed: the front was tracked at %zu samples (at least %d "
                          "needed): no error reported", R->wv.ns, WAVE_SAMPLES);
    }
    if (R->gr.on) {
        json_t *e = vl_peri_griffith_error_json(&R->gr, R->o.last_t);
        if (e == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the griffith error");
        vl_jb_set(&R->r->jb, rep, "error", e);
        vl_log_printf(R->r->log, "griffith: %s", json_string_value(json_object_get(e, "detail")));
    }
    const struct ckpt *ck = &R->ck;
    if (ck->on) {
        json_t *cj = json_pack("{s:f, s:I, s:f}", "interval", ck->interval, "written",
                               (json_int_t)ck->written, "seconds", ck->seconds);
        if (ck->resumed)
            vl_jb_set(&R->r->jb, cj, "resumed_from", json_pack("{s:I, s:f}", "step",
                                                              (json_int_t)ck->loop.step, "time",
                                                              ck->loop.last_t));
        vl_jb_set(&R->r->jb, rep, "checkpoint", cj);
        if (R->term != T_CANCELED && R->term != T_TIMEOUT) { /* finished: nothing to go on from */
            vl_ckpt_remove(R->r->out_dir);
            vl_h5_journal_remove(R->r->out_dir);
        }
    }
    vl_jb_set(&R->r->jb, rep, "phases", json_pack("{s:f, s:f, s:f}", "setup", R->t_setup - R->t0,
                                                 "solve", R->t_solve - R->t_setup, "output",
                                                 R->t_out - R->t_solve));
cleanup:
    return rc;
}

int vl_peri_run(struct vl_run *r, struct vl_error *err)
{
    static const char *const term_name[] = {"completed", "diverged", "timeout", "canceled"};
    int rc = VL_OK;
    struct prun *R = vl_calloc(1, sizeof *R);
    if (R == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    R->r = r;
    R->s = r->scene;
    R->t0 = vl_wall_seconds();
    VL_CHECK(run_plan(R, err));
    VL_CHECK(run_outputs(R, err));
    const struct vl_peri_ckpt_io io = {&R->hist.rows, &R->hist.n, &R->hist.cap, R->o.times,
                                       R->o.frames, &R->pr};
    VL_CHECK(run_start(R, &io, err));
    VL_CHECK(run_solve(R, &io, err));
    VL_CHECK(run_write(R, err));
    if (R->term == T_COMPLETED)
        snprintf(R->detail, sizeof R->detail, "end time %g s reached after %ld steps", R->T,
                 R->steps);
    vl_run_terminate(r, term_name[R->term], "%s", R->detail);
    report_main(R, r->report);
    VL_CHECK(report_rest(R, r->report, err));
    if (R->term == T_CANCELED)
        rc = VL_ECANCELED;
    else if (R->term != T_COMPLETED)
        rc = VL_ENUMERIC;
cleanup:
    vl_h5_abort(R->h5);
    wave_free(&R->wv);
    vl_peri_griffith_free(&R->gr);
    vl_peri_react_free(&R->pr);
    free(R->hist.rows);
    free(R->o.times);
    free(R->o.buf);
    free(R->o.last_y);
    free(R->o.last_v);
    vl_peri_state_free(R->st);
    vl_peri_plan_free(R->p);
    free(R);
    return rc;
}
