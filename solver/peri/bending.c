/* SPDX-License-Identifier: MIT */
/* peri/bending.c: bond-pair bending of the peridynamic sheet (docs/bending.md;
 * include/velum/peri_bending.h for the energy and its calibration).
 *
 * Pairs. On the square lattice the bond opposite to i->j is i->k with X_k = 2 X_i - X_j; a
 * pair exists when both bonds do (edges and notches remove pairs, as they remove bonds). Every
 * bond knows its opposite bond (partner[]), the pair is stored at the first of the two, and
 * every bond n->m also knows the bond m->n of the pair centred at m in which n is an end
 * (far[]). Both arrays are int32 per directed bond (8 bytes per bond); with fracture a pair
 * dies with either of its bonds, both of which partner[] names.
 *
 * Forces. U = k_p |d|^2 / 2 with d = a^ - b^, a = y_j - y_i, b = y_i - y_k, so
 *   dU/da = k_p (d - (d.a^) a^)/|a| = k_p g_a,   dU/db = -k_p (d - (d.b^) b^)/|b| = -k_p g_b
 * (written without the cancellation of 1 - cos psi), and the forces are
 *   F_j = -dU/da = -k_p g_a,   F_k = dU/db = -k_p g_b,   F_i = -(F_j + F_k) = k_p (g_a + g_b).
 * A node gathers the forces of the pairs centred at it and of the pairs it ends, so no two
 * threads write the same node; each pair is evaluated once (bend_range: its forces wait in the
 * thread's force window until the three nodes have gathered them).
 *
 * Energy. U summed over the pairs in chunks of ENERGY_CHUNK nodes (by centre, in node and bond
 * order), the chunk sums added in chunk order: the total does not depend on the thread count.
 * A force pass asked for it (vl_peri_bend_forces_energy: a step before a history sample) sums
 * each pair's U from the d of its forces into the same chunk sums, so the energy costs no
 * second pass over the pairs and has vl_peri_bend_energy's bits. */

#include "velum/common.h"
#include "velum/peri_bending.h"
#include "bending_clamp.h"
#include "bending_pair.h"

#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <stdlib.h>
#include <string.h>

#define NONE_IDX UINT32_MAX
#define ENERGY_CHUNK VL_PERI_CHUNK /* nodes per partial sum of the energy (st->work's sums) */
#define ENERGY_PARTS 256  /* partial sums per parallel sweep */
#define SLOT 6            /* doubles of a bond's slot in the force window */

double vl_peri_bend_modulus(const struct vl_peri_material *m)
{
    if (m->bending_modulus > 0.0)
        return m->bending_modulus;
    double h = m->thickness;
    /* D = E h^3 / (12 (1 - nu^2)) at nu = 1/3 */
    return m->young * h * h * h / (12.0 * (1.0 - 1.0 / 9.0));
}

void vl_peri_bend_lattice_sums(double m, double *m4, double *inv3)
{
    long R = (long)ceil(m + 0.5) + 1;
    double s4 = 0.0;
    double s3 = 0.0;
    for (long j = -R; j <= R; j++) {
        for (long i = -R; i <= R; i++) {
            if (i == 0 && j == 0)
                continue;
            double r = sqrt((double)(i * i + j * j));
            double b = vl_peri_beta(r, m, 1.0);
            if (b <= 0.0)
                continue;
            double x2 = (double)(i * i);
            s4 += b * x2 * x2 / (r * r * r);
            s3 += b / (r * r * r);
        }
    }
    if (m4 != NULL)
        *m4 = s4;
    if (inv3 != NULL)
        *inv3 = s3;
}

/* Pair modulus C = 2 D / (dx^3 M4(m)): an interior node bent to curvature kappa along x holds
 * (C/4) kappa^2 dx^3 M4 = D kappa^2 / 2 per area (docs/bending.md, calibration). */
static double pair_modulus(double D, double spacing, double horizon)
{
    double m4 = 0.0;
    vl_peri_bend_lattice_sums(horizon / spacing, &m4, NULL);
    return 2.0 * D / (spacing * spacing * spacing * m4);
}

/* Index of bond i->q in i's family (sorted by neighbour), or NONE_IDX. */
static uint32_t find_bond(const struct vl_peri_plan *p, size_t i, int32_t q)
{
    size_t lo = p->off[i];
    size_t hi = p->off[i + 1];
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (p->nbr[mid] < q)
            lo = mid + 1;
        else if (p->nbr[mid] > q)
            hi = mid;
        else
            return (uint32_t)mid;
    }
    return NONE_IDX;
}

/* The force window of each thread (bend_sweep): reach, the largest node distance of a bond, and
 * window, the most bonds of 2 reach + 1 consecutive nodes. */
static int make_window(const struct vl_peri_plan *p, struct vl_peri_bend *b)
{
    size_t R = 0;
    for (size_t i = 0; i < p->n; i++) {
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            const size_t j = (size_t)p->nbr[k];
            const size_t d = j > i ? j - i : i - j;
            R = d > R ? d : R;
        }
    }
    size_t W = 1;
    for (size_t i = 0; i < p->n; i++) {
        const size_t lo = i > R ? i - R : 0;
        const size_t hi = p->n - i > R + 1 ? i + R + 1 : p->n;
        W = p->off[hi] - p->off[lo] > W ? p->off[hi] - p->off[lo] : W;
    }
    b->reach = R;
    b->window = W;
    b->win = vl_malloc_array((size_t)p->threads * W, SLOT * sizeof *b->win);
    return b->win == NULL ? -1 : 0;
}

int vl_peri_bend_new(struct vl_peri_plan *p, const struct vl_peri_material *m,
                     struct vl_error *err)
{
    int rc = VL_OK;
    int32_t *grid = NULL;
    int64_t *cell = NULL;
    struct vl_peri_bend *b = vl_calloc(1, sizeof *b);
    if (b == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    if (p->nb > (size_t)INT32_MAX)
        VL_FAIL_GOTO(err, VL_ESPEC, "%zu directed bonds: bending needs at most %ld", p->nb,
                     (long)INT32_MAX);
    b->D = vl_peri_bend_modulus(m);
    b->C = pair_modulus(b->D, p->spacing, p->horizon);
    b->partner = vl_malloc_array(p->nb, sizeof *b->partner);
    b->far = vl_malloc_array(p->nb, sizeof *b->far);
    if (b->partner == NULL || b->far == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu bending bonds", p->nb);

    /* integer lattice coordinates and a dense map from them to node indices */
    const double dx = p->spacing;
    double lo[2], hi[2];
    vl_peri_plan_bbox(p, lo, hi);
    const double xmin = lo[0], ymin = lo[1], xmax = hi[0], ymax = hi[1];
    const long gx = lround((xmax - xmin) / dx) + 1;
    const long gy = lround((ymax - ymin) / dx) + 1;
    if (gx <= 0 || gy <= 0 || (double)gx * (double)gy > 8.0 * (double)p->n + 1e6)
        VL_FAIL_GOTO(err, VL_ESPEC, "lattice of %ld x %ld cells is too sparse for bending pairs", gx, gy);
    grid = vl_malloc_array((size_t)(gx * gy), sizeof *grid);
    cell = vl_malloc_array(p->n, sizeof *cell);
    if (grid == NULL || cell == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the bending lattice map");
    for (long c = 0; c < gx * gy; c++)
        grid[c] = -1;
    for (size_t i = 0; i < p->n; i++) {
        long ci = lround((p->X[2 * i] - xmin) / dx);
        long cj = lround((p->X[2 * i + 1] - ymin) / dx);
        cell[i] = cj * gx + ci;
        grid[cell[i]] = (int32_t)i;
    }

    size_t pairs = 0;
    for (size_t i = 0; i < p->n; i++) {
        const long ci = (long)(cell[i] % gx);
        const long cj = (long)(cell[i] / gx);
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            const size_t j = (size_t)p->nbr[k];
            const long dj_x = (long)(cell[j] % gx) - ci;
            const long dj_y = (long)(cell[j] / gx) - cj;
            /* centre role: the opposite bond i -> (i - xi) */
            long ox = ci - dj_x;
            long oy = cj - dj_y;
            uint32_t ko = NONE_IDX;
            if (ox >= 0 && ox < gx && oy >= 0 && oy < gy && grid[oy * gx + ox] >= 0)
                ko = find_bond(p, i, grid[oy * gx + ox]);
            b->partner[k] = ko != NONE_IDX ? (int32_t)ko : -1;
            pairs += ko != NONE_IDX && (size_t)ko > k;
            /* end role: the pair centred at j whose other end is j + xi */
            long fx = 2 * (ci + dj_x) - ci;
            long fy = 2 * (cj + dj_y) - cj;
            uint32_t kr = find_bond(p, j, (int32_t)i);
            uint32_t kf = NONE_IDX;
            if (fx >= 0 && fx < gx && fy >= 0 && fy < gy && grid[fy * gx + fx] >= 0)
                kf = find_bond(p, j, grid[fy * gx + fx]);
            b->far[k] = (kr != NONE_IDX && kf != NONE_IDX) ? (int32_t)kr : -1;
        }
    }
    b->pairs = pairs;
    if (make_window(p, b) != 0)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the bending force window");
    p->bend = b;
    p->features |= VL_PERI_BENDING;
    b = NULL;
cleanup:
    free(cell);
    free(grid);
    vl_peri_bend_free(b);
    return rc;
}

void vl_peri_bend_free(struct vl_peri_bend *b)
{
    if (b == NULL)
        return;
    vl_peri_bend_clamp_free(b->clamp);
    void *const arrays[] = {b->partner, b->far, b->win};
    bend_block_free(b, arrays, sizeof arrays / sizeof *arrays);
}

/* The pair's geometry: unit vectors and reciprocal lengths of a and b, d = a^ - b^. */
struct pair_geo {
    double au[3], bu[3], d[3], ia, ib;
};

static inline void pair_geometry(const double *yj, const double *yi, const double *yk,
                                 struct pair_geo *g)
{
    double a[3], bv[3];
    for (int c = 0; c < 3; c++) {
        a[c] = yj[c] - yi[c];
        bv[c] = yi[c] - yk[c];
    }
    g->ia = 1.0 / sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    g->ib = 1.0 / sqrt(bv[0] * bv[0] + bv[1] * bv[1] + bv[2] * bv[2]);
    for (int c = 0; c < 3; c++) {
        g->au[c] = a[c] * g->ia;
        g->bu[c] = bv[c] * g->ib;
        g->d[c] = g->au[c] - g->bu[c];
    }
}

/* g_a = (d - (d.a^) a^)/|a| and g_b = (d - (d.b^) b^)/|b|; dU/da = k g_a, dU/db = -k g_b. */
static inline void grad_a(const struct pair_geo *g, double out[3])
{
    double da = g->d[0] * g->au[0] + g->d[1] * g->au[1] + g->d[2] * g->au[2];
    for (int c = 0; c < 3; c++)
        out[c] = (g->d[c] - da * g->au[c]) * g->ia;
}

static inline void grad_b(const struct pair_geo *g, double out[3])
{
    double db = g->d[0] * g->bu[0] + g->d[1] * g->bu[1] + g->d[2] * g->bu[2];
    for (int c = 0; c < 3; c++)
        out[c] = (g->d[c] - db * g->bu[c]) * g->ib;
}

/* Four pairs at once (bending_pair4.h), in the widest instruction set this machine runs that
 * keeps the scalar arithmetic: AVX2 or the baseline (SSE2, the compiler's lowering of v4d). */
typedef double v4d __attribute__((vector_size(32)));
typedef void (*pair4_fn)(const double *const pj[4], const double *yi, const double *const pk[4],
                         const double kp[4], const double kq[4], double *const s1[4],
                         double *const s2[4]);

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
/* the function attribute, not #pragma GCC target: clang (the fuzz build) honours only this */
#define PAIR4_ATTR __attribute__((target("avx2")))
#define PAIR4 pair4_avx2
#define VSQRT4(x)                                                                               \
    __extension__({                                                                             \
        v4d x_ = (x);                                                                           \
        __m256d h_;                                                                             \
        memcpy(&h_, &x_, sizeof x_);                                                            \
        h_ = _mm256_sqrt_pd(h_);                                                                \
        memcpy(&x_, &h_, sizeof x_);                                                            \
        x_;                                                                                     \
    })
#include "bending_pair4.h"
#undef PAIR4
#define PAIR4 pair4_avx2_d2
#define PAIR4_D2
#include "bending_pair4.h"
#undef PAIR4_D2
#undef PAIR4
#undef PAIR4_ATTR
#undef VSQRT4
#endif

#define PAIR4_ATTR
#define PAIR4 pair4_base
#define VSQRT4(x)                                                                               \
    __extension__({                                                                             \
        v4d x_ = (x);                                                                           \
        for (int q_ = 0; q_ < 4; q_++)                                                          \
            x_[q_] = sqrt(x_[q_]);                                                              \
        x_;                                                                                     \
    })
#include "bending_pair4.h"
#undef PAIR4
#define PAIR4 pair4_base_d2
#define PAIR4_D2
#include "bending_pair4.h"
#undef PAIR4_D2
#undef PAIR4
#undef PAIR4_ATTR
#undef VSQRT4

/* d2: the variant that also writes each pair's |d|^2 (the energy's sweep). */
static pair4_fn pair4_select(int d2)
{
#if defined(__x86_64__) && defined(__GNUC__)
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx2"))
        return d2 ? pair4_avx2_d2 : pair4_avx2;
#endif
    return d2 ? pair4_base_d2 : pair4_base;
}

/* One pair alone: the scalar twin of a pair4 lane (d2: of a PAIR4_D2 one). */
static inline void pair1(const double *yj, const double *yi, const double *yk, double kp,
                         double kq, double *s1, double *s2, const int d2)
{
    struct pair_geo g;
    double ga[3], gb[3];
    pair_geometry(yj, yi, yk, &g);
    grad_a(&g, ga);
    grad_b(&g, gb);
    for (int d = 0; d < 3; d++) {
        s1[d] = kp * (ga[d] + gb[d]); /* F_i = k (g_a + g_b) */
        s1[3 + d] = kp * ga[d];       /* F_j = -k g_a */
        s2[3 + d] = kq * gb[d];       /* F_k = -k g_b */
    }
    if (d2)
        s2[0] = g.d[0] * g.d[0] + g.d[1] * g.d[1] + g.d[2] * g.d[2];
}

/* The ghosts' positions in the pairs: held in plane, w the image of the plate. */
static void clamp_ghosts(const struct vl_peri_bend_clamp *c, const double *y)
{
    for (size_t g = 0; g < c->ng; g++) {
        const size_t n = (size_t)c->node[g];
        double w = 0.0;
        for (size_t e = c->moff[g]; e < c->moff[g + 1]; e++)
            w += c->mc[e] * y[3 * (size_t)c->msrc[e] + 2];
        c->gy[3 * g] = y[3 * n];
        c->gy[3 * g + 1] = y[3 * n + 1];
        c->gy[3 * g + 2] = w;
    }
}

/* Position of node i in the pairs: its own, or its ghost's (clamped edges, c not NULL). */
static inline const double *clamp_pos(const struct vl_peri_bend_clamp *c, const double *y,
                                      size_t i)
{
    if (c == NULL)
        return &y[3 * i];
    const int32_t g = c->ghost_of[i];
    return g >= 0 ? &c->gy[3 * (size_t)g] : &y[3 * i];
}

/* The pairs centred at nodes lo .. hi - 1 added to the running energy sum e, in node and bond
 * order: the sum of a chunk (vl_peri_bend_energy) or of a chunk's first nodes (bend_range). */
static double nodes_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                           size_t lo, size_t hi, double e)
{
    const struct vl_peri_bend *b = p->bend;
    const int frac = (p->features & VL_PERI_FRACTURE) != 0;
    const struct vl_peri_bend_clamp *cl = b->clamp;
    for (size_t n = lo; n < hi; n++) {
        for (size_t k = p->off[n]; k < p->off[n + 1]; k++) {
            const int32_t ko = b->partner[k];
            if (ko <= (int32_t)k || (frac && !(st->alive[k] && st->alive[ko])))
                continue;
            const size_t m = (size_t)p->nbr[k];
            const int32_t q = p->nbr[ko];
            struct pair_geo g;
            if (cl == NULL) {
                pair_geometry(&st->y[3 * m], &st->y[3 * n], &st->y[3 * (size_t)q], &g);
            } else {
                if (!(cl->weight[n] > 0.0))
                    continue;
                pair_geometry(clamp_pos(cl, st->y, m), clamp_pos(cl, st->y, n),
                              clamp_pos(cl, st->y, (size_t)q), &g);
            }
            const double d2 = g.d[0] * g.d[0] + g.d[1] * g.d[1] + g.d[2] * g.d[2];
            const double wc = cl == NULL ? 1.0 : cl->weight[n];
            e += 0.5 * wc * pair_k(p, n, m, (size_t)q, k) * d2;
        }
    }
    return e;
}

/* A thread's force window: the slots of bonds base .. base + 2 size - 1, slot of bond b at
 * (b - base) mod size. The bonds in use at any time span at most size (vl_peri_bend.window). */
struct window {
    double *s;
    size_t size, base;
};

static inline double *win_slot(const struct window *w, size_t b)
{
    size_t i = b - w->base;
    if (i >= w->size)
        i -= w->size;
    return &w->s[SLOT * i];
}

/* The pairs centred at node i, each evaluated once: for a pair stored at bond b1 = i->j with
 * opposite b2 = i->k, slot b1 gets F_i (c) and -F_j (e), slot b2 gets -F_k (e). The end k's own
 * geometry would be the mirror of this one, whose g_a is g_b bit for bit (every difference and
 * product only changes sign), and its k_p is the pair's k_p of bond b2's class. A pair that is
 * off (broken bond, centre of weight 0) gets zero forces. e not NULL (pair4 a PAIR4_D2 variant):
 * each pair's energy is also added to *e, in bond order, as nodes_energy adds it from the |d|^2
 * that pair4 or pair1 leave in slot b2's unused first double. */
static inline __attribute__((always_inline)) void centre_pairs(
    const struct vl_peri_plan *p, const struct vl_peri_state *st, const int frac,
    const struct vl_peri_bend_clamp *c, size_t i, const struct window *w, pair4_fn pair4,
    double *e)
{
    const struct vl_peri_bend *b = p->bend;
    const double *y = st->y;
    const double *yi = clamp_pos(c, y, i);
    const double wi = c != NULL ? c->weight[i] : 1.0;
    const double *pj[4], *pk[4];
    double kp[4], kq[4], k0[4], *s1[4], *s2[4];
    int nq = 0;
    for (size_t b1 = p->off[i]; b1 < p->off[i + 1]; b1++) {
        if (b->partner[b1] <= (int32_t)b1)
            continue; /* no pair, or stored at its other bond */
        const size_t b2 = (size_t)b->partner[b1];
        s1[nq] = win_slot(w, b1);
        s2[nq] = win_slot(w, b2);
        if ((c != NULL && !(wi > 0.0)) || (frac && !(st->alive[b1] && st->alive[b2]))) {
            memset(s1[nq], 0, SLOT * sizeof *s1[nq]);
            memset(s2[nq] + 3, 0, 3 * sizeof *s2[nq]);
            continue;
        }
        const size_t j = (size_t)p->nbr[b1], k = (size_t)p->nbr[b2];
        pj[nq] = clamp_pos(c, y, j);
        pk[nq] = clamp_pos(c, y, k);
        kp[nq] = pair_k(p, i, j, k, b1);
        kq[nq] = pair_k(p, i, k, j, b2);
        k0[nq] = kp[nq]; /* the energy's k_p, before the weight */
        if (c != NULL) {
            kp[nq] = wi * kp[nq];
            kq[nq] = wi * kq[nq];
        }
        if (++nq == 4) {
            pair4(pj, yi, pk, kp, kq, s1, s2);
            for (int q = 0; e != NULL && q < 4; q++)
                *e += 0.5 * wi * k0[q] * s2[q][0];
            nq = 0;
        }
    }
    for (int q = 0; q < nq; q++) {
        pair1(pj[q], yi, pk[q], kp[q], kq[q], s1[q], s2[q], e != NULL);
        if (e != NULL)
            *e += 0.5 * wi * k0[q] * s2[q][0];
    }
}

/* Node n's force, gathered in its bond order: the pair centred at n stored at the bond, then
 * the pair centred at the bond's other end m that n ends (at m's bond m->n). */
static inline void gather(const struct vl_peri_plan *p, size_t n, const struct window *w,
                          double out[3])
{
    const struct vl_peri_bend *b = p->bend;
    double fx = 0.0, fy = 0.0, fz = 0.0;
    for (size_t k = p->off[n]; k < p->off[n + 1]; k++) {
        if (b->partner[k] > (int32_t)k) {
            const double *s = win_slot(w, k);
            fx += s[0];
            fy += s[1];
            fz += s[2];
        }
        if (b->far[k] >= 0) {
            const double *s = win_slot(w, (size_t)b->far[k]) + 3;
            fx -= s[0];
            fy -= s[1];
            fz -= s[2];
        }
    }
    out[0] = fx;
    out[1] = fy;
    out[2] = fz;
}

/* The energy's chunks of a thread with nodes n0 .. n1 - 1 (bend_range): the chunks whose last
 * node is one of them, so that every chunk has one thread; their centres are [*lo, *hi). */
static void energy_chunks(size_t n, size_t n0, size_t n1, size_t *lo, size_t *hi)
{
    *lo = n0 / ENERGY_CHUNK * ENERGY_CHUNK;
    *hi = n0 >= n1 ? *lo : n1 >= n ? n : n1 / ENERGY_CHUNK * ENERGY_CHUNK;
}

/* Nodes n0 .. n1 - 1 in one window: node n gathers once the pairs centred within reach of it are
 * in (those up to n + reach), so each pair is evaluated once per window (twice when two
 * threads' nodes gather it) and a node's sum keeps its order. With clamped edges a ghost's z
 * force goes to gf (passed on to the plate afterwards), a pair counts with its centre's weight,
 * and ghosts sit at their image positions. energy (pair4 then a PAIR4_D2 variant): the sums of
 * the thread's energy chunks (energy_chunks) to part[], from the pairs the window evaluates and,
 * for a chunk's nodes before the window's first centre, from nodes_energy. */
static inline __attribute__((always_inline)) void bend_range(
    const struct vl_peri_plan *p, struct vl_peri_state *st, const int frac,
    const struct vl_peri_bend_clamp *c, size_t n0, size_t n1, double *slots, pair4_fn pair4,
    const int energy, double *part)
{
    const struct vl_peri_bend *b = p->bend;
    const size_t R = b->reach;
    size_t next = n0 > R ? n0 - R : 0; /* the next centre to evaluate */
    struct window w = {slots, b->window, p->off[next]};
    size_t e_lo = 0, e_hi = 0;
    double e = 0.0; /* the running sum of the chunk of centre `next` */
    if (energy) {
        energy_chunks(p->n, n0, n1, &e_lo, &e_hi);
        if (e_lo < next && e_lo < e_hi)
            e = nodes_energy(p, st, e_lo, next, 0.0);
    }
    for (size_t n = n0; n < n1; n++) {
        const size_t lo = n > R ? n - R : 0;
        const size_t hi = p->n - n > R + 1 ? n + R + 1 : p->n;
        while (p->off[lo] >= w.base + w.size)
            w.base += w.size;
        for (; next < hi; next++) {
            if (!energy || next < e_lo || next >= e_hi) {
                centre_pairs(p, st, frac, c, next, &w, pair4, NULL);
                continue;
            }
            centre_pairs(p, st, frac, c, next, &w, pair4, &e);
            if ((next + 1) % ENERGY_CHUNK == 0 || next + 1 == p->n) {
                part[next / ENERGY_CHUNK] = e;
                e = 0.0;
            }
        }
        double fn[3];
        gather(p, n, &w, fn);
        const int32_t gn = c != NULL ? c->ghost_of[n] : -1;
        if (gn >= 0) {
            c->gf[gn] = fn[2]; /* held in plane: only w is a degree of freedom (of the plate) */
        } else {
            st->f[3 * n] += fn[0];
            st->f[3 * n + 1] += fn[1];
            st->f[3 * n + 2] += fn[2];
        }
    }
}

/* bend_range with fracture, clamps and energy as constants, so that each case compiles to its
 * own loop. The choice is made here, inside the parallel region: the compiler outlines the
 * region's body before it inlines anything, so constants passed to the function around the
 * region would reach the body only as run-time values. */
static inline __attribute__((always_inline)) void bend_range_kind(
    const struct vl_peri_plan *p, struct vl_peri_state *st, const int frac,
    const struct vl_peri_bend_clamp *c, size_t n0, size_t n1, double *slots, pair4_fn pair4,
    const int energy, double *part)
{
    if (c == NULL && !energy) {
        if (frac)
            bend_range(p, st, 1, NULL, n0, n1, slots, pair4, 0, part);
        else
            bend_range(p, st, 0, NULL, n0, n1, slots, pair4, 0, part);
    } else if (c == NULL) {
        if (frac)
            bend_range(p, st, 1, NULL, n0, n1, slots, pair4, 1, part);
        else
            bend_range(p, st, 0, NULL, n0, n1, slots, pair4, 1, part);
    } else if (!energy) {
        if (frac)
            bend_range(p, st, 1, c, n0, n1, slots, pair4, 0, part);
        else
            bend_range(p, st, 0, c, n0, n1, slots, pair4, 0, part);
    } else {
        if (frac)
            bend_range(p, st, 1, c, n0, n1, slots, pair4, 1, part);
        else
            bend_range(p, st, 0, c, n0, n1, slots, pair4, 1, part);
    }
}

/* The bending forces: one node range and window per thread. e_out not NULL: the energy to
 * *e_out, its chunk sums in st->work's first chunk sums (free once the bond kernel has summed
 * its own), added in chunk order. */
static void bend_sweep(const struct vl_peri_plan *p, struct vl_peri_state *st, double *e_out)
{
    const struct vl_peri_bend *b = p->bend;
    const struct vl_peri_bend_clamp *c = b->clamp;
    const int frac = (p->features & VL_PERI_FRACTURE) != 0;
    const int energy = e_out != NULL;
    if (c != NULL)
        clamp_ghosts(c, st->y);
    double *part = st->work + 3 * p->n;
    const pair4_fn pair4 = pair4_select(energy);
    /* each thread the nodes of its chunks (vl_peri_thread_chunks), as the bond kernel before */
#pragma omp parallel num_threads(p->threads)
    {
        size_t t = 0, n1, n0 = vl_peri_thread_nodes(p, &n1);
#ifdef _OPENMP
        t = (size_t)omp_get_thread_num();
#endif
        bend_range_kind(p, st, frac, c, n0, n1, &b->win[SLOT * b->window * t], pair4, energy, part);
    }
    if (c != NULL) {
        for (size_t g = 0; g < c->ng; g++) {
            for (size_t e = c->moff[g]; e < c->moff[g + 1]; e++)
                st->f[3 * (size_t)c->msrc[e] + 2] += c->mc[e] * c->gf[g];
        }
    }
    if (energy) {
        const size_t nc = (p->n + ENERGY_CHUNK - 1) / ENERGY_CHUNK;
        double e = 0.0;
        for (size_t ch = 0; ch < nc; ch++)
            e += part[ch];
        *e_out = e;
    }
}

void vl_peri_bend_forces_energy(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                double *energy)
{
    if (p->bend != NULL)
        bend_sweep(p, st, energy);
}

void vl_peri_bend_forces(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    vl_peri_bend_forces_energy(p, st, NULL);
}

double vl_peri_bend_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    const struct vl_peri_bend *b = p->bend;
    if (b == NULL)
        return 0.0;
    if (b->clamp != NULL)
        clamp_ghosts(b->clamp, st->y);
    /* fixed chunks summed in order: the total does not depend on the thread count */
    const size_t nc = (p->n + ENERGY_CHUNK - 1) / ENERGY_CHUNK;
    double part[ENERGY_PARTS];
    double e = 0.0;
    for (size_t c0 = 0; c0 < nc; c0 += ENERGY_PARTS) {
        const size_t c1 = c0 + ENERGY_PARTS < nc ? c0 + ENERGY_PARTS : nc;
#pragma omp parallel for schedule(static) num_threads(p->threads)
        for (size_t c = c0; c < c1; c++) {
            const size_t hi = (c + 1) * ENERGY_CHUNK < p->n ? (c + 1) * ENERGY_CHUNK : p->n;
            part[c - c0] = nodes_energy(p, st, c * ENERGY_CHUNK, hi, 0.0);
        }
        for (size_t c = c0; c < c1; c++)
            e += part[c - c0];
    }
    return e;
}

double vl_peri_bend_node_stiffness(const struct vl_peri_plan *p, size_t i)
{
    const struct vl_peri_bend *b = p->bend;
    if (b == NULL)
        return 0.0;
    if (b->clamp != NULL)
        return b->clamp->kstab[i];
    double K = 0.0;
    for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
        const size_t m = (size_t)p->nbr[k];
        const double il = vl_peri_bond_inv_len(p, k);
        const double il2 = il * il;
        if (b->partner[k] > (int32_t)k)
            K += 4.0 * pair_k(p, i, m, (size_t)p->nbr[b->partner[k]], k) * il2;
        if (b->far[k] >= 0)
            K += 2.0 * pair_k(p, m, i, pair_far_node(p, k), k) * il2;
    }
    return K;
}

double vl_peri_bend_stiffness_estimate(const struct vl_scene *s)
{
    const struct vl_peri_material *m = &s->pmat;
    const double dx = s->geom.spacing;
    if (!m->bending || !(dx > 0.0) || !(m->horizon > 0.0))
        return 0.0;
    double inv3 = 0.0;
    vl_peri_bend_lattice_sums(m->horizon / dx, NULL, &inv3);
    const double C = pair_modulus(vl_peri_bend_modulus(m), dx, m->horizon);
    const double A = dx * dx;
    /* every bond is an end role once (2 k/|xi|^2) and half a centre pair (4/2 k/|xi|^2) */
    return 4.0 * C * A * A * inv3 / (dx * dx * dx);
}

void vl_peri_bend_roll(const struct vl_peri_plan *p, double kappa, double *y)
{
    if (kappa == 0.0)
        return;
    const double xc = p->shape == VL_SHAPE_RECTANGLE ? 0.5 * p->size[0] : 0.0;
    for (size_t i = 0; i < p->n; i++) {
        if (p->n_bcs > 0 && p->bc_of[i] >= 0)
            continue;
        double *yi = &y[3 * i];
        const double th = kappa * (yi[0] - xc);
        const double st = sin(th);
        const double ct = cos(th);
        const double z = yi[2];
        /* the point on the rolled mid-surface, plus its old z along the rolled normal
         * (-sin th, 0, cos th) */
        yi[0] = xc + st / kappa - z * st;
        yi[2] = (1.0 - ct) / kappa + z * ct;
    }
}
