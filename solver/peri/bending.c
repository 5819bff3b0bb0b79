/* SPDX-License-Identifier: MIT */
/* peri/bending.c: bond-pair bending of the peridynamic sheet (docs/bending.md;
 * include/velum/peri_bending.h for the energy and its calibration).
 *
 * Pairs. On the square lattice the bond opposite to i->j is i->k with X_k = 2 X_i - X_j; a
 * pair exists when both bonds do (edges and notches remove pairs, as they remove bonds). Each
 * pair is stored once, at its first bond (partner[]), and every bond n->m also knows the node
 * q = 2 X_m - X_n of the pair centred at m in which n is an end (far[]). Both arrays are
 * int32 per directed bond (8 bytes per bond); fracture adds three bond indices (12 bytes) so
 * that a pair dies with either of its bonds.
 *
 * Forces. U = k_p |d|^2 / 2 with d = a^ - b^, a = y_j - y_i, b = y_i - y_k, so
 *   dU/da = k_p (d - (d.a^) a^)/|a| = k_p g_a,   dU/db = -k_p (d - (d.b^) b^)/|b| = -k_p g_b
 * (written without the cancellation of 1 - cos psi), and the forces are
 *   F_j = -dU/da = -k_p g_a,   F_k = dU/db = -k_p g_b,   F_i = -(F_j + F_k) = k_p (g_a + g_b).
 * A node gathers the forces of the pairs centred at it and of the pairs it ends, so each pair
 * is evaluated three times but no two threads write the same node. */

#include "velum/common.h"
#include "velum/peri_bending.h"
#include "bending_clamp.h"
#include "bending_pair.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NONE_IDX UINT32_MAX
#define ENERGY_CHUNK 1024 /* nodes per partial sum of the energy */
#define ENERGY_PARTS 256  /* partial sums per parallel sweep */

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

int vl_peri_bend_new(struct vl_peri_plan *p, const struct vl_peri_material *m,
                     struct vl_error *err)
{
    int rc = VL_OK;
    int32_t *grid = NULL;
    int64_t *cell = NULL;
    const int frac = (p->features & VL_PERI_FRACTURE) != 0;
    struct vl_peri_bend *b = vl_calloc(1, sizeof *b);
    if (b == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    if (p->nb >= (size_t)NONE_IDX)
        VL_FAIL_GOTO(err, VL_ESPEC, "%zu directed bonds: bending needs fewer than %u", p->nb,
                     (unsigned)NONE_IDX);
    b->D = vl_peri_bend_modulus(m);
    b->C = pair_modulus(b->D, p->spacing, p->horizon);
    b->partner = vl_malloc_array(p->nb, sizeof *b->partner);
    b->far = vl_malloc_array(p->nb, sizeof *b->far);
    if (b->partner == NULL || b->far == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu bending bonds", p->nb);
    if (frac) {
        b->opp = vl_malloc_array(p->nb, sizeof *b->opp);
        b->rev = vl_malloc_array(p->nb, sizeof *b->rev);
        b->farb = vl_malloc_array(p->nb, sizeof *b->farb);
        if (b->opp == NULL || b->rev == NULL || b->farb == NULL)
            VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for %zu bending bonds", p->nb);
    }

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
            b->partner[k] = -1;
            if (ko != NONE_IDX && (size_t)ko > k) {
                b->partner[k] = p->nbr[ko];
                pairs++;
            }
            if (frac)
                b->opp[k] = ko;
            /* end role: the pair centred at j whose other end is j + xi */
            long fx = 2 * (ci + dj_x) - ci;
            long fy = 2 * (cj + dj_y) - cj;
            uint32_t kr = find_bond(p, j, (int32_t)i);
            uint32_t kf = NONE_IDX;
            if (fx >= 0 && fx < gx && fy >= 0 && fy < gy && grid[fy * gx + fx] >= 0)
                kf = find_bond(p, j, grid[fy * gx + fx]);
            b->far[k] = (kr != NONE_IDX && kf != NONE_IDX) ? p->nbr[kf] : -1;
            if (frac) {
                b->rev[k] = kr;
                b->farb[k] = kf;
            }
        }
    }
    b->pairs = pairs;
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
    free(b->farb);
    free(b->rev);
    free(b->opp);
    free(b->far);
    free(b->partner);
    free(b);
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

/* The gather loop, specialised on fracture (constant argument). */
static inline __attribute__((always_inline)) void bend_loop(const struct vl_peri_plan *p,
                                                            struct vl_peri_state *st,
                                                            const int frac)
{
    const struct vl_peri_bend *b = p->bend;
    const double *y = st->y;
    double *f = st->f;
    const uint8_t *alive = st->alive;
#pragma omp parallel for schedule(static) num_threads(p->threads)
    for (size_t n = 0; n < p->n; n++) {
        double fx = 0.0, fy = 0.0, fz = 0.0;
        for (size_t k = p->off[n]; k < p->off[n + 1]; k++) {
            const size_t m = (size_t)p->nbr[k];
            /* n as the centre of the pair (m, n, q) */
            const int32_t q = b->partner[k];
            if (q >= 0 && (!frac || (alive[k] && alive[b->opp[k]]))) {
                struct pair_geo g;
                double ga[3], gb[3];
                pair_geometry(&y[3 * m], &y[3 * n], &y[3 * (size_t)q], &g);
                grad_a(&g, ga);
                grad_b(&g, gb);
                const double kp = pair_k(p, n, m, (size_t)q, k);
                /* F_i = k (g_a + g_b) */
                fx += kp * (ga[0] + gb[0]);
                fy += kp * (ga[1] + gb[1]);
                fz += kp * (ga[2] + gb[2]);
            }
            /* n as the end j of the pair (n, m, r) centred at m */
            const int32_t r = b->far[k];
            if (r >= 0 && (!frac || (alive[b->rev[k]] && alive[b->farb[k]]))) {
                struct pair_geo g;
                double ga[3];
                pair_geometry(&y[3 * n], &y[3 * m], &y[3 * (size_t)r], &g);
                grad_a(&g, ga);
                const double kp = pair_k(p, m, n, (size_t)r, k);
                /* F_j = -dU/da = -k g_a */
                fx -= kp * ga[0];
                fy -= kp * ga[1];
                fz -= kp * ga[2];
            }
        }
        f[3 * n] += fx;
        f[3 * n + 1] += fy;
        f[3 * n + 2] += fz;
    }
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

/* Position of node i in the pairs: its own, or its ghost's. */
static inline const double *clamp_pos(const struct vl_peri_bend_clamp *c, const double *y,
                                      size_t i)
{
    const int32_t g = c->ghost_of[i];
    return g >= 0 ? &c->gy[3 * (size_t)g] : &y[3 * i];
}

/* The gather loop with clamped edges: every pair weighted by its centre's weight, ghosts at
 * their image positions; a ghost's z force is kept in gf and passed to the plate nodes by the
 * transpose of the map afterwards (serially, in ghost order: no thread dependence). */
static inline __attribute__((always_inline)) void bend_loop_clamp(const struct vl_peri_plan *p,
                                                                  struct vl_peri_state *st,
                                                                  const int frac)
{
    const struct vl_peri_bend *b = p->bend;
    const struct vl_peri_bend_clamp *c = b->clamp;
    const double *y = st->y;
    double *f = st->f;
    const uint8_t *alive = st->alive;
    const double *wt = c->weight;
    clamp_ghosts(c, y);
#pragma omp parallel for schedule(static) num_threads(p->threads)
    for (size_t n = 0; n < p->n; n++) {
        double fx = 0.0, fy = 0.0, fz = 0.0;
        const double *yn = clamp_pos(c, y, n);
        for (size_t k = p->off[n]; k < p->off[n + 1]; k++) {
            const size_t m = (size_t)p->nbr[k];
            const double *ym = clamp_pos(c, y, m);
            const int32_t q = b->partner[k];
            if (q >= 0 && wt[n] > 0.0 && (!frac || (alive[k] && alive[b->opp[k]]))) {
                struct pair_geo g;
                double ga[3], gb[3];
                pair_geometry(ym, yn, clamp_pos(c, y, (size_t)q), &g);
                grad_a(&g, ga);
                grad_b(&g, gb);
                const double kp = wt[n] * pair_k(p, n, m, (size_t)q, k);
                fx += kp * (ga[0] + gb[0]);
                fy += kp * (ga[1] + gb[1]);
                fz += kp * (ga[2] + gb[2]);
            }
            const int32_t r = b->far[k];
            if (r >= 0 && wt[m] > 0.0 && (!frac || (alive[b->rev[k]] && alive[b->farb[k]]))) {
                struct pair_geo g;
                double ga[3];
                pair_geometry(yn, ym, clamp_pos(c, y, (size_t)r), &g);
                grad_a(&g, ga);
                const double kp = wt[m] * pair_k(p, m, n, (size_t)r, k);
                fx -= kp * ga[0];
                fy -= kp * ga[1];
                fz -= kp * ga[2];
            }
        }
        const int32_t gn = c->ghost_of[n];
        if (gn >= 0) {
            c->gf[gn] = fz; /* held in plane: only w is a degree of freedom (of the plate) */
        } else {
            f[3 * n] += fx;
            f[3 * n + 1] += fy;
            f[3 * n + 2] += fz;
        }
    }
    for (size_t g = 0; g < c->ng; g++) {
        for (size_t e = c->moff[g]; e < c->moff[g + 1]; e++)
            f[3 * (size_t)c->msrc[e] + 2] += c->mc[e] * c->gf[g];
    }
}

static void bend_clamp_plain(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    bend_loop_clamp(p, st, 0);
}

static void bend_clamp_fracture(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    bend_loop_clamp(p, st, 1);
}

static void bend_plain(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    bend_loop(p, st, 0);
}

static void bend_fracture(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    bend_loop(p, st, 1);
}

void vl_peri_bend_forces(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    if (p->bend == NULL)
        return;
    if (p->bend->clamp != NULL) {
        if (p->features & VL_PERI_FRACTURE)
            bend_clamp_fracture(p, st);
        else
            bend_clamp_plain(p, st);
    } else if (p->features & VL_PERI_FRACTURE) {
        bend_fracture(p, st);
    } else {
        bend_plain(p, st);
    }
}

double vl_peri_bend_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    const struct vl_peri_bend *b = p->bend;
    if (b == NULL)
        return 0.0;
    const int frac = (p->features & VL_PERI_FRACTURE) != 0;
    const struct vl_peri_bend_clamp *cl = b->clamp;
    if (cl != NULL)
        clamp_ghosts(cl, st->y);
    /* fixed chunks summed in order: the total does not depend on the thread count */
    const size_t nc = (p->n + ENERGY_CHUNK - 1) / ENERGY_CHUNK;
    double part[ENERGY_PARTS];
    double e = 0.0;
    for (size_t c0 = 0; c0 < nc; c0 += ENERGY_PARTS) {
        const size_t c1 = c0 + ENERGY_PARTS < nc ? c0 + ENERGY_PARTS : nc;
#pragma omp parallel for schedule(static) num_threads(p->threads)
        for (size_t c = c0; c < c1; c++) {
            const size_t hi = (c + 1) * ENERGY_CHUNK < p->n ? (c + 1) * ENERGY_CHUNK : p->n;
            double ec = 0.0;
            for (size_t n = c * ENERGY_CHUNK; n < hi; n++) {
                for (size_t k = p->off[n]; k < p->off[n + 1]; k++) {
                    const int32_t q = b->partner[k];
                    if (q < 0 || (frac && !(st->alive[k] && st->alive[b->opp[k]])))
                        continue;
                    const size_t m = (size_t)p->nbr[k];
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
                    ec += 0.5 * wc * pair_k(p, n, m, (size_t)q, k) * d2;
                }
            }
            part[c - c0] = ec;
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
        if (b->partner[k] >= 0)
            K += 4.0 * pair_k(p, i, m, (size_t)b->partner[k], k) * il2;
        if (b->far[k] >= 0)
            K += 2.0 * pair_k(p, m, i, (size_t)b->far[k], k) * il2;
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
