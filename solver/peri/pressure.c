/* SPDX-License-Identifier: MIT */
/* peri/pressure.c: the follower pressure of a peridynamic sheet (pressure.h).
 *
 * Where the bond kernel makes each node's F e1 x F e2 (the elastic kernels), the pass here only
 * scales it by p A_i and adds it; otherwise it computes F itself as below.
 *
 * The per-node sums are A = sum w eta (x) xi over the node's intact bonds (and with fracture
 * K = sum w xi (x) xi, whose inverse otherwise is the plan's reference one). A run of eight
 * consecutive nodes whose families are node i's shifted (bond k of node i + l joins it to
 * nbr[off[i] + k] + l, with the same length class) sums them in eight lanes: the lanes load the
 * positions and reference coordinates of eight consecutive neighbours, and each lane does the
 * per-node loop's operations on its own node in its order (no fused multiply-adds: ISO C
 * contracts none), so every node gets the same bits either way. */

#include "pressure.h"

#include <stdlib.h>
#include <string.h>

#define LANES 8

typedef double v8d __attribute__((vector_size(LANES * sizeof(double))));
typedef int64_t v8l __attribute__((vector_size(LANES * sizeof(int64_t))));

struct vl_peri_pressure {
    double *xs;     /* 2 n: reference x of every node, then y (lane loads) */
    uint8_t *run;   /* n / LANES: where nodes [LANES g, LANES g + LANES) are one family, 1, or
                       2 when besides every nodal area is one and the run and each of its bonds'
                       eight neighbours lie in one lattice row (their w and reference y
                       difference are the same in every lane) */
    size_t n_run;   /* n / LANES */
    double *cross;  /* 3 n where the bond kernel makes F e1 x F e2 (vl_peri_kernel_pressure):
                     each node's, from its last evaluation; xs and run are then not needed */
    size_t bytes;
};

/* Is node i + l's family node i's shifted by l? */
static int shifted(const struct vl_peri_plan *p, size_t i, size_t l)
{
    const size_t K = p->off[i + 1] - p->off[i];
    if (p->off[i + l + 1] - p->off[i + l] != K)
        return 0;
    for (size_t k = 0; k < K; k++) {
        const size_t a = p->off[i] + k, b = p->off[i + l] + k;
        if ((int64_t)p->nbr[b] - (int64_t)p->nbr[a] != (int64_t)l ||
            vl_peri_bond_class(p, b) != vl_peri_bond_class(p, a))
            return 0;
    }
    return 1;
}

/* Do the nodes [i, i + LANES) lie in one lattice row, and so the eight neighbours of each of
 * node i's bonds (a run: node i + l's are node i's + l)? */
static int in_rows(const struct vl_peri_plan *p, size_t i)
{
    for (size_t l = 1; l < LANES; l++) {
        if (p->X[2 * (i + l) + 1] != p->X[2 * i + 1])
            return 0;
    }
    for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
        const size_t j = (size_t)p->nbr[k];
        for (size_t l = 1; l < LANES; l++) {
            if (p->X[2 * (j + l) + 1] != p->X[2 * j + 1])
                return 0;
        }
    }
    return 1;
}

int vl_peri_pressure_new(const struct vl_peri_plan *p, struct vl_peri_pressure **out)
{
    *out = NULL;
    if (!(p->features & VL_PERI_PRESSURE))
        return VL_OK;
    struct vl_peri_pressure *pr = vl_calloc(1, sizeof *pr);
    if (pr == NULL)
        return VL_ENOMEM;
    if (vl_peri_kernel_pressure(p)) {
        pr->cross = vl_calloc(3 * p->n, sizeof *pr->cross);
        if (pr->cross == NULL) {
            vl_peri_pressure_free(pr);
            return VL_ENOMEM;
        }
        pr->bytes = 3 * p->n * sizeof *pr->cross;
        *out = pr;
        return VL_OK;
    }
    pr->n_run = p->n / LANES;
    pr->xs = vl_malloc_array(2 * p->n, sizeof *pr->xs);
    pr->run = vl_calloc(pr->n_run > 0 ? pr->n_run : 1, 1);
    if (pr->xs == NULL || pr->run == NULL) {
        vl_peri_pressure_free(pr);
        return VL_ENOMEM;
    }
    for (size_t i = 0; i < p->n; i++) {
        pr->xs[i] = p->X[2 * i];
        pr->xs[p->n + i] = p->X[2 * i + 1];
    }
    int one_area = 1;
    for (size_t i = 1; i < p->n && one_area; i++)
        one_area = p->area[i] == p->area[0];
#pragma omp parallel for schedule(static) num_threads(p->threads)
    for (size_t g = 0; g < pr->n_run; g++) {
        int ok = p->off[LANES * g + 1] > p->off[LANES * g];
        for (size_t l = 1; l < LANES && ok; l++)
            ok = shifted(p, LANES * g, l);
        pr->run[g] = (uint8_t)(ok ? 1 + (one_area && in_rows(p, LANES * g)) : 0);
    }
    pr->bytes = 2 * p->n * sizeof *pr->xs + pr->n_run;
    *out = pr;
    return VL_OK;
}

void vl_peri_pressure_free(struct vl_peri_pressure *pr)
{
    if (pr == NULL)
        return;
    free(pr->xs);
    free(pr->run);
    free(pr->cross);
    free(pr);
}

double *vl_peri_pressure_cross(struct vl_peri_pressure *pr)
{
    return pr != NULL ? pr->cross : NULL;
}

size_t vl_peri_pressure_bytes(const struct vl_peri_pressure *pr)
{
    return pr != NULL ? pr->bytes : 0;
}

/* The node sums: a[c][0..1] (A's rows), k[0..2] = K's xx, xy, yy. */
struct sums {
    double a[3][2];
    double k[3];
};

/* Node i's F e1 x F e2 from its sums (F = A K^-1) to c; 0 when its intact bonds do not span
 * the plane (fracture: K singular), leaving c unset. */
static int node_cross(const struct vl_peri_plan *p, size_t i, const struct sums *s, double c[3])
{
    double ixx, ixy, iyy;
    if (p->features & VL_PERI_FRACTURE) {
        const double kxx = s->k[0], kxy = s->k[1], kyy = s->k[2];
        double det = kxx * kyy - kxy * kxy;
        if (!(det > 1e-12 * kxx * kyy) || !(det > 0.0))
            return 0; /* too few intact bonds for a gradient */
        ixx = kyy / det;
        ixy = -kxy / det;
        iyy = kxx / det;
    } else {
        ixx = p->Kinv[3 * i];
        ixy = p->Kinv[3 * i + 1];
        iyy = p->Kinv[3 * i + 2];
    }
    double f1[3], f2[3];
    for (int q = 0; q < 3; q++) {
        f1[q] = s->a[q][0] * ixx + s->a[q][1] * ixy;
        f2[q] = s->a[q][0] * ixy + s->a[q][1] * iyy;
    }
    c[0] = f1[1] * f2[2] - f1[2] * f2[1];
    c[1] = f1[2] * f2[0] - f1[0] * f2[2];
    c[2] = f1[0] * f2[1] - f1[1] * f2[0];
    return 1;
}

/* Node i's force p A_i c (c = F e1 x F e2) added to f and to fe, or (set) fe = 0 + it: fe as
 * a cleared fe plus it. */
static inline void node_add(const struct vl_peri_plan *p, struct vl_peri_state *st, size_t i,
                            const double c[3], double pressure, double *fe, const int set)
{
    const double sc = pressure * p->area[i];
    const double nx = sc * c[0], ny = sc * c[1], nz = sc * c[2];
    st->f[3 * i] += nx;
    st->f[3 * i + 1] += ny;
    st->f[3 * i + 2] += nz;
    fe[3 * i] = (set ? 0.0 : fe[3 * i]) + nx;
    fe[3 * i + 1] = (set ? 0.0 : fe[3 * i + 1]) + ny;
    fe[3 * i + 2] = (set ? 0.0 : fe[3 * i + 2]) + nz;
}

static void add_node(const struct vl_peri_plan *p, struct vl_peri_state *st, size_t i,
                     const double c[3], double pressure, double *fe)
{
    node_add(p, st, i, c, pressure, fe, 0);
}

int vl_peri_pressure_resultant(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                               double pressure, double out[3])
{
    if (st->press_n == NULL)
        return 0;
    double r0 = 0.0, r1 = 0.0, r2 = 0.0;
    if (st->press_k != 0) { /* press_n: 0 + nx, the same sums as of nx (a sum from +0 is never -0) */
        for (size_t i = 0; i < p->n; i++) {
            r0 += st->press_n[3 * i];
            r1 += st->press_n[3 * i + 1];
            r2 += st->press_n[3 * i + 2];
        }
    }
    for (size_t i = 0; i < p->n && st->press_k == 0; i++) { /* node_add's expressions */
        const double sc = pressure * p->area[i];
        r0 += sc * st->press_n[3 * i];
        r1 += sc * st->press_n[3 * i + 1];
        r2 += sc * st->press_n[3 * i + 2];
    }
    out[0] = r0;
    out[1] = r1;
    out[2] = r2;
    return 1;
}

/* Node i's force from its sums: F = A K^-1, p (F e1 x F e2) A_i to f and fe. */
static void node_force(const struct vl_peri_plan *p, struct vl_peri_state *st, size_t i,
                       const struct sums *s, double pressure, double *fe)
{
    double c[3];
    if (node_cross(p, i, s, c))
        add_node(p, st, i, c, pressure, fe);
}

/* Node i's sums, one bond at a time. */
static void node_sums(const struct vl_peri_plan *p, const struct vl_peri_state *st, size_t i,
                      struct sums *s)
{
    const int frac = (p->features & VL_PERI_FRACTURE) != 0;
    const double *yi = &st->y[3 * i];
    memset(s, 0, sizeof *s);
    for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
        if (frac && !st->alive[k])
            continue;
        size_t j = (size_t)p->nbr[k];
        double w = vl_peri_bond_beta(p, k) * p->area[j];
        double xx = p->X[2 * j] - p->X[2 * i];
        double xy = p->X[2 * j + 1] - p->X[2 * i + 1];
        for (int c = 0; c < 3; c++) {
            double e = st->y[3 * j + c] - yi[c];
            s->a[c][0] += w * e * xx;
            s->a[c][1] += w * e * xy;
        }
        if (frac) {
            s->k[0] += w * xx * xx;
            s->k[1] += w * xx * xy;
            s->k[2] += w * xy * xy;
        }
    }
}

void vl_peri_pressure_node(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                           size_t i, double c[3])
{
    struct sums s;
    node_sums(p, st, i, &s);
    if (!node_cross(p, i, &s, c)) {
        c[0] = 0.0;
        c[1] = 0.0;
        c[2] = 0.0;
    }
}

#define VLOAD(a)                                                                                \
    __extension__({                                                                             \
        v8d v_;                                                                                 \
        memcpy(&v_, (a), sizeof v_);                                                            \
        v_;                                                                                     \
    })
#define VSET1(x)                                                                                \
    __extension__({                                                                             \
        const double s1_ = (x);                                                                 \
        (v8d){s1_, s1_, s1_, s1_, s1_, s1_, s1_, s1_};                                          \
    })
/* a + t in the lanes of m, a elsewhere (a skipped bond leaves the sum as it is) */
#define VADD_IF(m, a, t) ((v8d)((((v8l)((a) + (t))) & (m)) | (((v8l)(a)) & ~(m))))

/* One lane sum: acc + t, or (masked) acc + t where the bond is alive and acc elsewhere. */
#define ACC(masked, m, acc, t) ((acc) = (masked) ? VADD_IF(m, acc, t) : (acc) + (t))

/* run_sums' bond loop; `masked`: lanes whose bond is broken skip it. The sums are named
 * variables (not arrays) so that they stay in registers. */
static inline __attribute__((always_inline)) void
run_loop(const struct vl_peri_plan *p, const struct vl_peri_state *st, const double *xs,
         const double *soa, size_t i, const int frac, const int masked, const int flat,
         v8d out[9])
{
    const size_t n = p->n;
    const size_t k0 = p->off[i];
    const size_t K = p->off[i + 1] - k0;
    const int32_t *restrict nbr = p->nbr + k0;
    const uint8_t *restrict cls = p->bond_class != NULL ? p->bond_class + k0 : NULL;
    const v8d xi = VLOAD(xs + i), yi = VLOAD(xs + n + i);
    const v8d px = VLOAD(soa + i), py = VLOAD(soa + n + i), pz = VLOAD(soa + 2 * n + i);
    v8d a0x = {0}, a0y = {0}, a1x = {0}, a1y = {0}, a2x = {0}, a2y = {0};
    v8d kxx = {0}, kxy = {0}, kyy = {0};
    for (size_t k = 0; k < K; k++) {
        const size_t j = (size_t)nbr[k];
        const double beta = cls != NULL ? (double)p->class_beta[cls[k]]
                                        : vl_peri_bond_beta(p, k0 + k);
        /* flat: one area and one row, so beta A_j and y_j - y_i are the same in every lane */
        const v8d w = flat ? VSET1(beta * p->area[j]) : beta * VLOAD(p->area + j);
        const v8d xx = VLOAD(xs + j) - xi;
        const v8d xy = flat ? VSET1(xs[n + j] - xs[n + i]) : VLOAD(xs + n + j) - yi;
        v8l m = {-1, -1, -1, -1, -1, -1, -1, -1};
        if (masked) {
            for (int l = 0; l < LANES; l++)
                m[l] = st->alive[k0 + (size_t)l * K + k] ? -1 : 0;
        }
        const v8d ex = VLOAD(soa + j) - px;
        const v8d ey = VLOAD(soa + n + j) - py;
        const v8d ez = VLOAD(soa + 2 * n + j) - pz;
        ACC(masked, m, a0x, w * ex * xx);
        ACC(masked, m, a0y, w * ex * xy);
        ACC(masked, m, a1x, w * ey * xx);
        ACC(masked, m, a1y, w * ey * xy);
        ACC(masked, m, a2x, w * ez * xx);
        ACC(masked, m, a2y, w * ez * xy);
        if (frac) {
            ACC(masked, m, kxx, w * xx * xx);
            ACC(masked, m, kxy, w * xx * xy);
            ACC(masked, m, kyy, w * xy * xy);
        }
    }
    out[0] = a0x;
    out[1] = a0y;
    out[2] = a1x;
    out[3] = a1y;
    out[4] = a2x;
    out[5] = a2y;
    out[6] = kxx;
    out[7] = kxy;
    out[8] = kyy;
}

/* The sums of nodes [i, i + LANES) of one run: lane l is node i + l. `soa`: the positions as
 * x[n], y[n], z[n]; `intact`: every bond of the run is alive (or no fracture). Out: the sums
 * of each lane, s[l]. */
__attribute__((target_clones("avx512f", "avx2", "default"))) static void
run_sums(const struct vl_peri_plan *p, const struct vl_peri_state *st, const double *xs,
         const double *soa, size_t i, int intact, int flat, struct sums *s)
{
    v8d o[9];
    if (!(p->features & VL_PERI_FRACTURE) && flat)
        run_loop(p, st, xs, soa, i, 0, 0, 1, o);
    else if (!(p->features & VL_PERI_FRACTURE))
        run_loop(p, st, xs, soa, i, 0, 0, 0, o);
    else if (intact && flat)
        run_loop(p, st, xs, soa, i, 1, 0, 1, o);
    else if (intact)
        run_loop(p, st, xs, soa, i, 1, 0, 0, o);
    else
        run_loop(p, st, xs, soa, i, 1, 1, 0, o);
    for (int l = 0; l < LANES; l++) {
        for (int c = 0; c < 3; c++) {
            s[l].a[c][0] = o[2 * c][l];
            s[l].a[c][1] = o[2 * c + 1][l];
            s[l].k[c] = o[6 + c][l];
        }
    }
}

void vl_peri_pressure_set(const struct vl_peri_plan *p, const struct vl_peri_pressure *pr,
                          struct vl_peri_state *st, double pressure, double *fe)
{
    const double *c = pr->cross;
#pragma omp parallel num_threads(p->threads) /* each thread its chunks' nodes */
    for (size_t e, i = vl_peri_thread_nodes(p, &e); i < e; i++)
        node_add(p, st, i, c + 3 * i, pressure, fe, 1);
}

/* Are all m flags set? */
static int all_alive(const uint8_t *a, size_t m)
{
    uint8_t acc = 1;
    for (size_t q = 0; q < m; q++)
        acc &= a[q];
    return acc;
}

void vl_peri_pressure_add(const struct vl_peri_plan *p, const struct vl_peri_pressure *pr,
                          struct vl_peri_state *st, double pressure, double *fe)
{
    if (pr != NULL && pr->cross != NULL) { /* the kernel made F e1 x F e2 */
#pragma omp parallel num_threads(p->threads) /* each thread its chunks' nodes */
        for (size_t e, i = vl_peri_thread_nodes(p, &e); i < e; i++)
            add_node(p, st, i, pr->cross + 3 * i, pressure, fe);
        return;
    }
    const int frac = (p->features & VL_PERI_FRACTURE) != 0;
    /* the kernels' copy of the positions (bonds.c): the viscoelastic ones leave it in y_prev */
    const double *soa = (p->features & VL_PERI_VISCO) ? st->y_prev
                        : p->fast != NULL             ? st->work
                                                      : NULL;
    const size_t n_run = pr != NULL && soa != NULL ? pr->n_run : 0;
    /* each thread the nodes of its chunks (the runs of LANES nodes never cross a chunk's end) */
#pragma omp parallel num_threads(p->threads)
    {
        size_t n1, n0 = vl_peri_thread_nodes(p, &n1);
        const size_t g1 = n1 / LANES < n_run ? n1 / LANES : n_run;
        for (size_t g = n0 / LANES; g < g1; g++) {
            const size_t i = LANES * g;
            struct sums s[LANES];
            if (pr->run[g]) {
                const size_t K = p->off[i + 1] - p->off[i];
                const int intact = !frac || all_alive(st->alive + p->off[i], LANES * K);
                run_sums(p, st, pr->xs, soa, i, intact, pr->run[g] == 2, s);
            } else {
                for (size_t l = 0; l < LANES; l++)
                    node_sums(p, st, i + l, &s[l]);
            }
            for (size_t l = 0; l < LANES; l++)
                node_force(p, st, i + l, &s[l], pressure, fe);
        }
        for (size_t i = LANES * n_run > n0 ? LANES * n_run : n0; i < n1; i++) {
            struct sums s;
            node_sums(p, st, i, &s);
            node_force(p, st, i, &s, pressure, fe);
        }
    }
}
