/* SPDX-License-Identifier: MIT */
/* peri/bonds_simd.h: the regular-block bond loops of bonds.c, included by bonds.c once per
 * instruction set (AVX-512, AVX2, the baseline; the last two through bonds_generic.h) with
 * ISA(name), VANY, VBITS, VSQRT, VRSQRT, VRSQRT_INV, VNORM, VFMA, VFMS, VFNMA, VMAX, VGATHER,
 * VMLOAD, VMSTORE, VSTORE_AOS, VNODE and VPRESS_FUSED defined; it undefines them at its end, so the next
 * instantiation defines its own. Not a public header and not compiled alone.
 *
 * A block is VB consecutive regular nodes [i0, i0 + VB): every one has the block's pattern family
 * (bond k joins i and i + delta[k], same reference length and partial-area factor), so the loop
 * runs over the pattern's bonds with the VB nodes in the lanes of a vector (physics.md 5.1-5.4,
 * the same expressions in the same order as the node loop of bonds.c, so a node gets bitwise the
 * same force from either loop). Lanes below lane_lo were done by the block before (a row's last
 * block overlaps the one before it): they are computed but nothing of theirs is written.
 *
 * The loops here name no law: a law's bond in the lanes is its file's VL_BONDS_LANES section
 * (bond_law.h lists the hooks), included below once per instruction set, and called through
 * LAW_CALL / LAW_DO / LAW_PROP (bonds.c) with the constant law of each kernel. */

/* The stored energy of a block's new lanes from their sums ei (v8d) of e_k psi_k, in lane order:
 * block_energy()'s final sum. */
#define lane_energy_sum(p, cf, ei, i0, lane_lo)                                                 \
    __extension__({                                                                             \
        double s_ = 0.0;                                                                        \
        for (int l_ = (lane_lo); l_ < VB; l_++)                                                 \
            s_ += (cf)->hh * (p)->area[(i0) + (size_t)l_] * (ei)[l_];                           \
        s_;                                                                                     \
    })

/* One regular block for block_force(): the plan, state, coefficients and pattern, the first node
 * i0 and the first new lane lane_lo. */
#ifndef VL_PERI_BLK_DEFINED
#define VL_PERI_BLK_DEFINED
struct blk {
    const struct vl_peri_plan *p;
    struct vl_peri_state *st;
    const struct coef *cf;
    const struct pattern *fs;
    size_t i0;
    int lane_lo;
};

/* A block's bond loop as block_force holds it, for the laws' block hooks, every value read once
 * (a store to the alive flags may alias anything): the block and its parts, the alive flags,
 * the pattern's 1 / |xi|, theta (NULL without heat), its first node i0, K bonds, the first new
 * lane, bond k of lane l at b0 + l K + k, the history of the m = VB - lane_lo new lanes
 * (block-ordered, vl_peri_history_map: bond k of lane l at hq0 + m k + l, so that bond k of
 * every lane is one vector at hq0 + m k; lanes below lane_lo read and write back what is there),
 * and the coefficients (the new lanes' mask newl and their temperature ti are the hooks'
 * arguments: GCC 12 fails on a vector member of it in the instruction sets without 512-bit
 * vectors). */
struct lanes {
    const struct blk *b;
    const struct pattern *fs;
    const struct coef *cf;
    struct vl_peri_state *st;
    uint8_t *alive;
    const double *il, *theta;
    size_t i0, K, b0, m, hq0, n;
    int lane_lo;
    double alpha, theta0, s0;
};

/* A law's own values of one block, read once before its bond loop (its block_begin hook; what
 * each holds is the law's): history arrays, per-node data, pattern arrays, vectors,
 * coefficients and per-block flags. */
struct lanes_law {
    double *h0, *h1;
    const double *q;
    const double *a[6];
    v8d v[3];
    double c[4];
    uint64_t *bits;
};

/* The sums of a block's bond loop, v[LA_*]: forces, dissipation, block_energy()'s sum, the
 * largest and smallest stretch (or |eta|^2/|xi|^2) of each lane; and whether a bond broke (en).
 * An array, as struct pacc's: GCC 12 fails on a vector member of a local struct outside it in
 * the instruction sets without 512-bit vectors. */
enum { LA_FX, LA_FY, LA_FZ, LA_DI, LA_EI, LA_SMAX, LA_SMIN, LA_N };
struct lacc {
    v8d v[LA_N];
    int brk_seen;
};

/* Follower pressure in the bond pass: the lanes' F e1 (a1) and F e2 (a2), sums of pg eta. */
struct pacc {
    v8d s[6]; /* F e1's x, y, z, then F e2's */
};

/* A history law's single-node lanes (plastic, viscoelastic): node i's rows x[0..2] of a
 * position array of three blocks of n (st->work, st->y_prev) and its position c[0..2] in every
 * lane (node_rows, node_rows_eta). An array, as struct lacc's (GCC 12). */
struct node_rows {
    const double *x[3];
    v8d c[3];
};
#endif

/* Adds bond k's share g1 eta, g2 eta to the lanes' F e1, F e2. */
ALWAYS_INLINE void ISA(press_add)(v8d g1, v8d g2, v8d ex, v8d ey, v8d ez, struct pacc *a)
{
    a->s[0] = VFMA(g1, ex, a->s[0]);
    a->s[1] = VFMA(g1, ey, a->s[1]);
    a->s[2] = VFMA(g1, ez, a->s[2]);
    a->s[3] = VFMA(g2, ex, a->s[3]);
    a->s[4] = VFMA(g2, ey, a->s[4]);
    a->s[5] = VFMA(g2, ez, a->s[5]);
}

/* The lanes' F e1 and F e2 of a block in a loop of its own after its force loop (VPRESS_FUSED
 * 0: with sixteen vector registers the force loop has none left for six more sums), four lanes
 * at a time in vectors of four (the native width there, fourteen registers): eta as the force
 * loop makes it, g eta + a as VFMA does. */
ALWAYS_INLINE void ISA(press_loops)(const struct blk *b, struct pacc *a)
{
    typedef double v4d __attribute__((vector_size(4 * sizeof(double))));
    const size_t n = b->p->n, i0 = b->i0, K = b->fs->K;
    const double *restrict X = b->st->work;
    const double *restrict Y = b->st->work + n;
    const double *restrict Z = b->st->work + 2 * n;
    const ptrdiff_t *restrict delta = b->fs->delta;
    const double *restrict pg1 = b->fs->pg1, *restrict pg2 = b->fs->pg2;
    for (size_t h = 0; h < VB; h += 4) {
        v4d xi, yi, zi;
        memcpy(&xi, X + i0 + h, sizeof xi);
        memcpy(&yi, Y + i0 + h, sizeof yi);
        memcpy(&zi, Z + i0 + h, sizeof zi);
        v4d s1x = {0.0, 0.0, 0.0, 0.0}, s1y = s1x, s1z = s1x, s2x = s1x, s2y = s1x, s2z = s1x;
        for (size_t k = 0; k < K; k++) {
            const size_t j = (size_t)((ptrdiff_t)(i0 + h) + delta[k]);
            const v4d g1 = {pg1[k], pg1[k], pg1[k], pg1[k]};
            const v4d g2 = {pg2[k], pg2[k], pg2[k], pg2[k]};
            v4d ex, ey, ez;
            memcpy(&ex, X + j, sizeof ex);
            memcpy(&ey, Y + j, sizeof ey);
            memcpy(&ez, Z + j, sizeof ez);
            ex -= xi;
            ey -= yi;
            ez -= zi;
            s1x = g1 * ex + s1x;
            s1y = g1 * ey + s1y;
            s1z = g1 * ez + s1z;
            s2x = g2 * ex + s2x;
            s2y = g2 * ey + s2y;
            s2z = g2 * ez + s2z;
        }
        for (int l = 0; l < 4; l++) {
            const size_t q = h + (size_t)l;
            a->s[0][q] = s1x[l];
            a->s[1][q] = s1y[l];
            a->s[2][q] = s1z[l];
            a->s[3][q] = s2x[l];
            a->s[4][q] = s2y[l];
            a->s[5][q] = s2z[l];
        }
    }
}

/* The new lanes' F e1 x F e2 to st->press_n (their sums made here first where VPRESS_FUSED is
 * 0), before the forces fx, fy, fz are stored: with st->press_k vl_peri_pressure_apply's
 * pressure force instead, added into the forces with press_k 2 (its expressions per lane). */
ALWAYS_INLINE void ISA(press_store)(const struct blk *b, struct pacc *a, v8d *fx, v8d *fy,
                                    v8d *fz)
{
    if (!VPRESS_FUSED)
        ISA(press_loops)(b, a);
    v8d cx = a->s[1] * a->s[5] - a->s[2] * a->s[4];
    v8d cy = a->s[2] * a->s[3] - a->s[0] * a->s[5];
    v8d cz = a->s[0] * a->s[4] - a->s[1] * a->s[3];
    const int pk = b->st->press_k;
    if (pk != 0) {
        const v8d sc = vset1(b->st->press_p) * vload(b->p->area + b->i0);
        cx = sc * cx;
        cy = sc * cy;
        cz = sc * cz;
        if (pk == 2) {
            *fx = *fx + cx;
            *fy = *fy + cy;
            *fz = *fz + cz;
        }
        cx = 0.0 + cx;
        cy = 0.0 + cy;
        cz = 0.0 + cz;
    }
    double *pn = b->st->press_n + 3 * b->i0;
    if (b->lane_lo == 0) {
        VSTORE_AOS(pn, cx, cy, cz);
        return;
    }
    for (int l = b->lane_lo; l < VB; l++) {
        pn[3 * l] = cx[l];
        pn[3 * l + 1] = cy[l];
        pn[3 * l + 2] = cz[l];
    }
}

/* The new lanes' F e1 x F e2 one node at a time (a block that the node loop did). */
ALWAYS_INLINE void ISA(press_nodes)(const struct blk *b)
{
    for (size_t i = b->i0 + (size_t)b->lane_lo; i < b->i0 + VB; i++) {
        vl_peri_pressure_node(b->p, b->st, i, b->st->press_n + 3 * i);
        vl_peri_pressure_apply(b->p, b->st, i);
    }
}

/* A single node's F e1 x F e2 to pn from the lanes' sums of its bonds' pg eta (a, summed in lane
 * order). The sums are read as whole vectors first: lane reads of pa itself keep it in memory,
 * and then the bond loop's six sums go through the stack at every bond. */
ALWAYS_INLINE void ISA(press_lanes_store)(const struct pacc *pa, double *pn)
{
    const v8d s0 = pa->s[0], s1 = pa->s[1], s2 = pa->s[2];
    const v8d s3 = pa->s[3], s4 = pa->s[4], s5 = pa->s[5];
    double a[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    for (int l = 0; l < VB; l++) {
        a[0] += s0[l];
        a[1] += s1[l];
        a[2] += s2[l];
        a[3] += s3[l];
        a[4] += s4[l];
        a[5] += s5[l];
    }
    pn[0] = a[1] * a[5] - a[2] * a[4];
    pn[1] = a[2] * a[3] - a[0] * a[5];
    pn[2] = a[0] * a[4] - a[1] * a[3];
}

/* Adds the bond force g eta (g per lane) to the block's sums. */
ALWAYS_INLINE void ISA(add_force)(v8d g, v8d ex, v8d ey, v8d ez, v8d *fx, v8d *fy, v8d *fz)
{
    *fx = VFMA(g, ex, *fx);
    *fy = VFMA(g, ey, *fy);
    *fz = VFMA(g, ez, *fz);
}

/* Adds a history law's VB bonds (plastic, viscoelastic: a block's bond k, or a single node's VB
 * bonds): their force factors g along eta (ex, ey, ez) and their dissipation dis to the sums a
 * (a->v[LA_FX .. LA_DI]). */
ALWAYS_INLINE void ISA(lacc_add)(struct lacc *a, v8d g, v8d ex, v8d ey, v8d ez, v8d dis)
{
    ISA(add_force)(g, ex, ey, ez, &a->v[LA_FX], &a->v[LA_FY], &a->v[LA_FZ]);
    a->v[LA_DI] += dis;
}

/* The linear bond f = c s of bond k without heat (the elastic law; the plastic law's linear
 * phase, pel): force w c s eta / |eta| = w c (1/|xi| - 1/|eta|) eta, one fused step from 1/|eta|;
 * a breaking bond (|eta|^2/|xi|^2 near (1 + s0)^2 in some lane) sends the block to the node loop,
 * so only the largest ratio is tracked (LA_SMAX), and with pel the smallest (LA_SMIN) and the
 * energy with the correctly rounded |eta| (the plastic law's block_energy() expressions with
 * s_p = 0). */
ALWAYS_INLINE void ISA(bond_fast)(const struct pattern *fs, size_t k, v8d r2, v8d ex, v8d ey,
                                  v8d ez, const int frac, const int pel, const int en,
                                  struct lacc *a)
{
    const v8d ir = VRSQRT_INV(r2);
    if (frac || pel)
        a->v[LA_SMAX] = VMAX(a->v[LA_SMAX], r2 * fs->il2[k]);
    if (pel) {
        const v8d q = r2 * fs->il2[k];
        a->v[LA_SMIN] = vsel(q < a->v[LA_SMIN], q, a->v[LA_SMIN]);
    }
    if (pel && en) {
        /* block_energy()'s expressions with s_p = 0 (s - 0 is s) */
        const v8d se = VSQRT(r2) * fs->il[k] - 1.0;
        a->v[LA_EI] = VFMA(vset1(fs->ewc[k]), se * se, a->v[LA_EI]);
    }
    const v8d g = VFNMA(vset1(fs->wc[k]), ir, vset1(fs->wcil[k]));
    ISA(add_force)(g, ex, ey, ez, &a->v[LA_FX], &a->v[LA_FY], &a->v[LA_FZ]);
}

/* 1 / |eta| (*ir) from r2 = |eta|^2 and the stretch |eta| / |xi| - 1 less the thermal stretch
 * (*tt, with therm: alpha ((theta_i + theta_j) / 2 - theta0), theta_j at tj) to *s. exact: |eta|
 * correctly rounded and 1 / |eta| by a division (a law that recomputes a previous stretch the
 * same way with one instruction), else both from rsqrt and a third-order step. */
ALWAYS_INLINE void ISA(bond_stretch)(v8d r2, double il, v8d ti, const double *tj, double alpha,
                                     double theta0, const int exact, const int therm, v8d *ir,
                                     v8d *s, v8d *tt)
{
    v8d r;
    if (exact) {
        r = VSQRT(r2);
        *ir = 1.0 / r;
    } else {
        VRSQRT(r2, r, *ir); /* r = |eta|, ir = 1 / |eta| */
    }
    *s = VFMS(r, vset1(il), vset1(1.0));
    *tt = vzero();
    if (therm) {
        *tt = alpha * (0.5 * (ti + vload(tj)) - theta0);
        *s -= *tt;
    }
}

/* Which new lanes' bond k (of K, the block's bonds from b0) breaks (s > s0): their alive flags
 * cleared, *brk set and their history not kept (*keep: the new lanes less those); returns
 * whether any broke. */
ALWAYS_INLINE int ISA(bond_breaks)(uint8_t *alive, size_t b0, size_t K, size_t k, int lane_lo,
                                   v8d s, double s0, v8l newl, const int frac, v8l *brk,
                                   v8l *keep)
{
    *brk = vzero_l();
    int brk_bits = 0; /* lane l breaks: bit l */
    if (frac) {
        *brk = s > s0;
        brk_bits = VBITS(*brk);
    }
    *keep = newl;
    if (brk_bits != 0) {
        *keep &= ~*brk;
        for (int l = lane_lo; l < VB; l++) {
            if (brk_bits & (1 << l))
                alive[b0 + (size_t)l * K + k] = 0;
        }
    }
    return brk_bits != 0;
}

/* The start of a history law's bond k of a block (plastic, viscoelastic): its stretch *s, 1 / |eta|
 * *ir and thermal stretch *tt (bond_stretch, exact as there), the new lanes that break *brk and
 * those whose history is kept *keep (bond_breaks; with en, a->brk_seen when one breaks). Returns
 * whether a lane breaks. */
ALWAYS_INLINE int ISA(hist_bond_begin)(const struct lanes *L, size_t k, ptrdiff_t d, v8d r2,
                                       v8d ti, v8l newl, const int frac, const int therm,
                                       const int exact, const int en, struct lacc *a, v8d *ir,
                                       v8d *s, v8d *tt, v8l *brk, v8l *keep)
{
    const double *tj = therm ? L->theta + L->i0 + d : NULL; /* theta may be NULL without heat */
    ISA(bond_stretch)(r2, L->il[k], ti, tj, L->alpha, L->theta0, exact, therm, ir, s, tt);
    const int any_brk = ISA(bond_breaks)(L->alive, L->b0, L->K, k, L->lane_lo, *s, L->s0, newl,
                                         frac, brk, keep);
    if (en)
        a->brk_seen |= any_brk;
    return any_brk;
}

/* A single node's force from the lane sums fx, fy, fz (v8d) of its bonds, added in lane order,
 * stored to f (the laws' single-node lanes). */
#define node_lane_force(f, i, fx, fy, fz)                                                       \
    do {                                                                                        \
        double s_[3] = {0.0, 0.0, 0.0};                                                         \
        for (int l_ = 0; l_ < VB; l_++) {                                                       \
            s_[0] += (fx)[l_];                                                                  \
            s_[1] += (fy)[l_];                                                                  \
            s_[2] += (fz)[l_];                                                                  \
        }                                                                                       \
        (f)[3 * (i)] = s_[0];                                                                   \
        (f)[3 * (i) + 1] = s_[1];                                                               \
        (f)[3 * (i) + 2] = s_[2];                                                               \
    } while (0)

/* The stored energy of a single node from the lane sums ei of its bonds' e_k psi_k: hh A_i times
 * their sum in lane order (the laws' single-node lanes). */
#define node_lane_energy(p, cf, ei, i)                                                          \
    __extension__({                                                                             \
        double s_ = 0.0;                                                                        \
        for (int l_ = 0; l_ < VB; l_++)                                                         \
            s_ += (ei)[l_];                                                                     \
        (cf)->hh * (p)->area[i] * s_;                                                           \
    })

/* Node i's bond vectors eta in the lanes of its VB bonds at delta (the laws' single-node lanes):
 * the neighbours' positions gathered from X, Y, Z (the rows from node i's) less node i's xi, yi,
 * zi (in every lane). */
ALWAYS_INLINE void ISA(node_lane_eta)(const double *X, const double *Y, const double *Z,
                                      const ptrdiff_t *delta, v8d xi, v8d yi, v8d zi, v8d *ex,
                                      v8d *ey, v8d *ez)
{
    v8l d;
    memcpy(&d, delta, sizeof d);
    *ex = VGATHER(X, d) - xi;
    *ey = VGATHER(Y, d) - yi;
    *ez = VGATHER(Z, d) - zi;
}

/* Node i's rows of the positions P (three blocks of n: st->work, st->y_prev) and its position
 * in every lane, for a history law's single-node lanes. */
ALWAYS_INLINE void ISA(node_rows)(const double *P, size_t n, size_t i, struct node_rows *r)
{
    for (int c = 0; c < 3; c++) {
        r->x[c] = P + (size_t)c * n + i;
        r->c[c] = vset1(r->x[c][0]);
    }
}

/* The bond vectors eta of node_rows r's VB bonds at delta (node_lane_eta). */
ALWAYS_INLINE void ISA(node_rows_eta)(const struct node_rows *r, const ptrdiff_t *delta,
                                      v8d *ex, v8d *ey, v8d *ez)
{
    ISA(node_lane_eta)(r->x[0], r->x[1], r->x[2], delta, r->c[0], r->c[1], r->c[2], ex, ey, ez);
}

/* The end of a history law's single-node lanes (plastic, viscoelastic) from their lane sums a
 * (a->v[LA_FX .. LA_EI], and a->brk_seen: a bond broke): with en, or without forces, the stored
 * energy to *eout; *broke = a->brk_seen; with forces, node i's force to st->f. Returns the
 * dissipation summed in lane order (0 without forces). */
ALWAYS_INLINE double ISA(node_lanes_end)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                         const struct coef *cf, size_t i, const struct lacc *a,
                                         const int forces, const int en, double *eout,
                                         int *broke)
{
    if (en || !forces)
        *eout = node_lane_energy(p, cf, a->v[LA_EI], i);
    *broke = a->brk_seen;
    if (!forces)
        return 0.0;
    node_lane_force(st->f, i, a->v[LA_FX], a->v[LA_FY], a->v[LA_FZ]);
    double sd = 0.0;
    for (int l = 0; l < VB; l++)
        sd += a->v[LA_DI][l];
    return sd;
}

/* The laws' lane sections, for this instruction set */
#define VL_BONDS_LANES
#include "bondlaw_fast_files.h"
#undef VL_BONDS_LANES

/* A bond of a new lane of a block of a lazy_break law may break (smax over its limit, the law's
 * block_end): nothing was written,
 * so the node loop redoes the new lanes and does the breaking (rare: once per bond and run);
 * returns their dissipation, the energy to *eout with en (the vectors' ei if no bond broke);
 * press: their F e1 x F e2 too, one node at a time after their bonds. */
ALWAYS_INLINE double ISA(block_redo_nodes)(const struct blk *b, const int frac, const int law,
                                           const int therm, const int en, const int press,
                                           v8d ei, double *eout)
{
    const struct vl_peri_plan *p = b->p;
    struct vl_peri_state *st = b->st;
    const size_t i0 = b->i0, K = b->fs->K;
    const int lane_lo = b->lane_lo;
    const size_t m = (size_t)(VB - lane_lo);
    const size_t b0 = p->off[i0];
    double sum = 0.0;
    double en_nodes = 0.0;
    for (size_t i = i0 + (size_t)lane_lo; i < i0 + VB; i++) {
        double e_i = 0.0;
        sum += node_force(p, st, b->cf, i, p->off[i0 + (size_t)lane_lo] + (i - i0) -
                          (size_t)lane_lo, m, frac, law, therm, en, &e_i);
        en_nodes += e_i;
    }
    if (st->intact != NULL) /* the block's summary: a bond may have broken */
        st->intact[i0 + (size_t)lane_lo] =
            (uint8_t)all_set(st->alive + b0 + (size_t)lane_lo * K, m * K);
    if (en) {
        /* no bond broke after all: the block is still intact, its energy the vectors' */
        if (all_set(st->alive + b0 + (size_t)lane_lo * K, m * K))
            en_nodes = lane_energy_sum(p, b->cf, ei, i0, lane_lo);
        *eout = en_nodes;
    }
    if (press)
        ISA(press_nodes)(b);
    return sum;
}

/* Stores the new lanes' forces and returns their dissipation summed in node order; with en sets
 * *eout to their stored energy (node_energy() one by one where a bond broke, brk_seen). */
ALWAYS_INLINE double ISA(block_store)(const struct blk *b, const int frac, const int law,
                                      const int therm, const int en, v8d fx, v8d fy, v8d fz,
                                      v8d di, v8d ei, int brk_seen, double *eout)
{
    const struct vl_peri_plan *p = b->p;
    struct vl_peri_state *st = b->st;
    const size_t i0 = b->i0;
    const int lane_lo = b->lane_lo;
    double sum = 0.0;
    if (lane_lo == 0) {
        VSTORE_AOS(st->f + 3 * i0, fx, fy, fz); /* the 24 components in three stores */
        for (int l = 0; l < VB; l++)
            sum += di[l];
    } else {
        for (int l = lane_lo; l < VB; l++) {
            const size_t i = i0 + (size_t)l;
            st->f[3 * i] = fx[l];
            st->f[3 * i + 1] = fy[l];
            st->f[3 * i + 2] = fz[l];
            sum += di[l];
        }
    }
    if (en && brk_seen) {
        /* the energy pass sums this block's new nodes one by one (it has broken bonds now) */
        const size_t m = (size_t)(VB - lane_lo);
        double en_nodes = 0.0;
        for (size_t i = i0 + (size_t)lane_lo; i < i0 + VB; i++)
            en_nodes += node_energy(p, st, b->cf, i,
                                    p->off[i0 + (size_t)lane_lo] + (i - i0 - (size_t)lane_lo), m,
                                    frac, law, therm);
        *eout = en_nodes;
    } else if (en) {
        *eout = lane_energy_sum(p, b->cf, ei, i0, lane_lo);
    }
    return sum;
}

/* Forces and bond history of one block; returns the new lanes' dissipation, summed in node order.
 * The law's block_bond hook does bond k (its update, history, breaking, the force and energy
 * sums) from the pattern's eta and |eta|^2; its block_end then says whether the block stands
 * (0), writes nothing (1: *redo, the caller runs the block again without pel) or goes to the
 * node loop (2, a lazy_break law's bond may break).
 * pel = 1 (a linear_phase law, no heat, a block none of whose new lanes' bonds has left it: for
 * plastic bonds s_p = kappa = 0): the bonds are elastic until one yields or breaks, so the law
 * runs bond_fast, and a lane whose |eta|^2/|xi|^2 comes near the limits sets *redo.
 * With en it also sets *eout to the new lanes' stored energy after the call, the
 * value the energy pass gives bitwise: block_energy()'s when the block stays intact, else the sum
 * of node_energy() over the new lanes (range(), energy = 1, on a block with broken bonds).
 * press (a press law, no heat): the new lanes' F e1 x F e2 to st->press_n as well. */
ALWAYS_INLINE double ISA(block_force)(const struct blk *b, const int frac, const int law,
                                      const int therm, const int pel, const int en,
                                      const int press, int *redo, double *eout)
{
    const struct vl_peri_plan *p = b->p;
    struct vl_peri_state *st = b->st;
    const struct coef *cf = b->cf;
    const struct pattern *fs = b->fs;
    const size_t i0 = b->i0, K = fs->K, n = p->n;
    const int lane_lo = b->lane_lo;
    /* the positions through local names (restrict: the loop stores only to the history, alive
     * flags and yield summary, alias none of it) */
    const double *restrict X = st->work;
    const double *restrict Y = st->work + n;
    const double *restrict Z = st->work + 2 * n;
    const ptrdiff_t *restrict delta = fs->delta;
    struct lanes L;
    L.b = b;
    L.fs = fs;
    L.cf = cf;
    L.st = st;
    L.alive = st->alive;
    L.il = fs->il;
    L.i0 = i0;
    L.K = K;
    L.lane_lo = lane_lo;
    L.theta = therm ? p->theta : NULL;
    L.b0 = p->off[i0];
    L.m = (size_t)(VB - lane_lo);
    L.hq0 = p->off[i0 + (size_t)lane_lo] - (size_t)lane_lo;
    L.n = n;
    v8l newl = vzero_l();
    for (int l = lane_lo; l < VB; l++)
        newl[l] = -1;
    L.alpha = cf->alpha;
    L.theta0 = cf->theta0;
    L.s0 = cf->s0;
    struct lanes_law ls;
    LAW_DO(block_begin, &L, &ls);
    const v8d xi = vload(X + i0), yi = vload(Y + i0), zi = vload(Z + i0);
    const v8d ti = therm ? vload(p->theta + i0) : vzero();
    struct lacc a = {{vzero(), vzero(), vzero(), vzero(), vzero(), vzero() - 1.0 /* smax */,
                      vzero() + 1e300 /* smin */},
                     0};
    struct pacc pa = {{vzero(), vzero(), vzero(), vzero(), vzero(), vzero()}};
    for (size_t k = 0; k < K; k++) {
        const ptrdiff_t d = delta[k];
        const v8d ex = vload(X + i0 + d) - xi;
        const v8d ey = vload(Y + i0 + d) - yi;
        const v8d ez = vload(Z + i0 + d) - zi;
        const v8d r2 = VFMA(ez, ez, VFMA(ey, ey, ex * ex));
        if (press && VPRESS_FUSED)
            ISA(press_add)(vset1(fs->pg1[k]), vset1(fs->pg2[k]), ex, ey, ez, &pa);
        LAW_DO(block_bond, &L, &ls, k, d, ex, ey, ez, r2, ti, newl, frac, therm, pel, en, &a);
    }
    const int end = LAW_CALL(block_end, &L, &a, frac, therm, pel);
    if (end == 1) {
        *redo = 1;
        return 0.0;
    }
    if (end == 2)
        return ISA(block_redo_nodes)(b, frac, law, therm, en, press, a.v[LA_EI], eout);
    if (press)
        ISA(press_store)(b, &pa, &a.v[LA_FX], &a.v[LA_FY], &a.v[LA_FZ]);
    return ISA(block_store)(b, frac, law, therm, en, a.v[LA_FX], a.v[LA_FY], a.v[LA_FZ],
                            a.v[LA_DI], a.v[LA_EI], a.brk_seen, eout);
}

/* Stored energy of one block's new lanes: the node loop's sum hh A_i sum_k e_k psi_k (e_k c / 2
 * and the like folded into pattern weights and fused multiply-adds by the law's block_psi, so
 * about an ulp from the node loop's value per bond, not its bits). */
ALWAYS_INLINE double ISA(block_energy)(const struct blk *b, const int law, const int therm)
{
    const struct vl_peri_plan *p = b->p;
    const struct coef *cf = b->cf;
    const struct pattern *fs = b->fs;
    const size_t i0 = b->i0, K = fs->K, n = p->n;
    const double *X = b->st->work;
    const double *Y = b->st->work + n;
    const double *Z = b->st->work + 2 * n;
    const double *theta = p->theta;
    const v8d xi = vload(X + i0);
    const v8d yi = vload(Y + i0);
    const v8d zi = vload(Z + i0);
    v8d ti = vzero();
    if (therm)
        ti = vload(theta + i0);
    v8d ei = vzero();
    for (size_t k = 0; k < K; k++) {
        const ptrdiff_t d = fs->delta[k];
        const v8d ex = vload(X + i0 + d) - xi;
        const v8d ey = vload(Y + i0 + d) - yi;
        const v8d ez = vload(Z + i0 + d) - zi;
        const v8d r2 = VFMA(ez, ez, VFMA(ey, ey, ex * ex));
        v8d tt = vzero();
        if (therm)
            tt = cf->alpha * (0.5 * (ti + vload(theta + i0 + d)) - cf->theta0);
        LAW_DO(block_psi, b, k, r2, tt, therm, &ei);
    }
    return lane_energy_sum(p, cf, ei, i0, b->lane_lo);
}

/* Whether the block of node i (first new lane lane_lo, from i0) has all its new lanes' bonds
 * intact. */
ALWAYS_INLINE int ISA(block_intact)(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                                    size_t i, size_t i0, int lane_lo, size_t K, const int frac,
                                    const int law)
{
    if (frac && LAW_PROP(lazy_break) && st->intact != NULL)
        return st->intact[i]; /* such bonds break only in the node loop, which keeps it */
    if (!frac)
        return 1;
    /* the flags of the block two ahead (VB K bytes, 2 VB K on): in L1 by the time its test runs */
    const size_t ahead = p->off[i0] + 2 * VB * K;
    for (size_t q = 0; q < VB * K && ahead + q < p->nb; q += 64)
        __builtin_prefetch(st->alive + ahead + q);
    return all_set(st->alive + p->off[i0] + (size_t)lane_lo * K, (size_t)(VB - lane_lo) * K);
}

/* An intact block's forces (energy = 0, 2; its stored energy to *esum with 2) or stored energy
 * (energy = 1); returns its dissipation or energy. */
ALWAYS_INLINE double ISA(range_intact)(const struct blk *b, const int energy, const int frac,
                                       const int law, const int therm, const int press,
                                       double *esum)
{
    const int en = energy == 2;
    if (energy == 1)
        return ISA(block_energy)(b, law, therm);
    int redo = 0;
    if (LAW_PROP(linear_phase) && !therm && LAW_CALL(block_linear, b)) {
        /* the law's linear phase (plastic: no new lane's bond has yielded): the elastic loop */
        double ep = 0.0;
        const double ds = ISA(block_force)(b, frac, law, therm, 1, en, 0, &redo, &ep);
        if (!redo) {
            *esum += ep;
            return ds;
        }
    }
    double eb = 0.0;
    const double ds = ISA(block_force)(b, frac, law, therm, 0, en, press, &redo, &eb);
    *esum += eb;
    return ds;
}

/* A block with broken bonds: its new nodes [i, i0 + VB) one by one (block-ordered history,
 * vl_peri_history_map), each node's dissipation added to *sum; their energy is summed over the
 * block first, as an intact block's is, and added to *sum (energy = 1) or *esum (energy = 2). */
ALWAYS_INLINE void ISA(range_broken)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                     const struct coef *cf, size_t i, size_t i0, const int energy,
                                     const int frac, const int law, const int therm,
                                     const int press, double *sum, double *esum)
{
    const int en = energy == 2;
    const size_t m = (size_t)(VB - (int)(i - i0));
    double eb = 0.0;
    for (size_t q = i; q < i0 + VB; q++) {
        const size_t hb = p->off[i] + (q - i);
        if (energy == 1) {
            eb += node_energy(p, st, cf, q, hb, m, frac, law, therm);
        } else {
            double e_q = 0.0;
            *sum += node_force(p, st, cf, q, hb, m, frac, law, therm, en, &e_q);
            eb += e_q;
            if (press) {
                vl_peri_pressure_node(p, st, q, st->press_n + 3 * q);
                vl_peri_pressure_apply(p, st, q);
            }
        }
    }
    if (energy == 1)
        *sum += eb;
    else
        *esum += eb;
}

/* A node outside the blocks: with a pattern and all bonds intact its bonds in the lanes (the
 * law's node_lanes), else the node loop. Returns what range() adds to its sum; with energy = 2
 * the energy to *esum. */
ALWAYS_INLINE double ISA(range_node)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                     const struct coef *cf, size_t i, const int energy,
                                     const int frac, const int law, const int therm,
                                     const int press, double *esum)
{
    const uint8_t *blk = p->fast != NULL ? p->fast->blk : NULL;
    const int en = energy == 2;
    const int vec = VNODE && !therm && blk != NULL && p->fast->pid[i] != 0 &&
                    (!frac || all_set(st->alive + p->off[i], p->off[i + 1] - p->off[i]));
    const struct pattern *spat = vec ? &p->fast->pat[p->fast->pid[i] - 1] : NULL;
    int flag = 0;
    if (vec && !LAW_PROP(lazy_break)) {
        /* the lanes break bonds themselves (flag: one broke) */
        double ev = 0.0;
        const double dv = LAW_CALL(node_lanes, p, st, cf, spat, i, frac, energy != 1,
                                   energy != 0, 0, &ev, &flag);
        if (energy == 1)
            return ev;
        if (en && flag) /* the energy pass takes this node's node loop */
            ev = node_energy(p, st, cf, i, p->off[i], 1, frac, law, therm);
        *esum += ev;
        return dv;
    }
    if (energy == 1 && vec) {
        double e = 0.0;
        (void)LAW_CALL(node_lanes, p, st, cf, spat, i, 0, 0, 1, 0, &e, &flag);
        return e;
    }
    if (energy == 1)
        return node_energy(p, st, cf, i, p->off[i], 1, frac, law, therm);
    double sum = 0.0;
    int pdone = 0; /* press: the lanes made its F e1 x F e2 */
    if (vec) {
        /* lazy_break: flag, the forces were written; else a bond may break, node_force decides */
        double ev = 0.0;
        (void)LAW_CALL(node_lanes, p, st, cf, spat, i, frac, 1, en, press, &ev, &flag);
        if (flag) {
            pdone = 1;
        } else {
            /* if no bond broke, the energy pass still takes this node's lanes */
            double e_i = 0.0;
            sum += node_force(p, st, cf, i, p->off[i], 1, frac, law, therm, en, &e_i);
            if (en && !all_set(st->alive + p->off[i], p->off[i + 1] - p->off[i]))
                ev = e_i;
        }
        *esum += ev;
    } else {
        double e_i = 0.0;
        sum += node_force(p, st, cf, i, p->off[i], 1, frac, law, therm, en, &e_i);
        *esum += e_i;
    }
    if (press && !pdone)
        vl_peri_pressure_node(p, st, i, st->press_n + 3 * i);
    if (press)
        vl_peri_pressure_apply(p, st, i);
    return sum;
}

/* Nodes [lo, hi) of one chunk, block by block where the block map has one, node by node
 * elsewhere; returns the chunk's dissipation (energy = 0, 2) or stored energy (energy = 1).
 * energy = 2: the forces, and the stored energy after them to *e, made in
 * the same order as energy = 1 makes it (a block's new lanes summed first, then added). */
ALWAYS_INLINE double ISA(range)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                const struct coef *cf, size_t lo, size_t hi, const int energy,
                                const int frac, const int law, const int therm, const int press,
                                double *e)
{
    const uint8_t *blk = p->fast != NULL ? p->fast->blk : NULL;
    double sum = 0.0;
    double esum = 0.0; /* energy = 2 */
    size_t i = lo;
    while (i < hi) {
        if (blk != NULL && blk[i] != 0) {
            const struct pattern *pt = &p->fast->pat[p->fast->pid[i]];
            const int lane_lo = blk[i] - 1;
            const size_t i0 = i - (size_t)lane_lo;
            if (ISA(block_intact)(p, st, i, i0, lane_lo, pt->K, frac, law)) {
                const struct blk b = {p, st, cf, pt, i0, lane_lo};
                sum += ISA(range_intact)(&b, energy, frac, law, therm, press, &esum);
            } else {
                ISA(range_broken)(p, st, cf, i, i0, energy, frac, law, therm, press, &sum,
                                  &esum);
            }
            i = i0 + VB;
            continue;
        }
        sum += ISA(range_node)(p, st, cf, i, energy, frac, law, therm, press, &esum);
        i++;
    }
    if (energy == 2)
        *e = esum;
    return sum;
}

/* A law's kernels ISA(NAME_kEFTP): energy E (0 forces, 1 stored energy, 2 both), fracture F,
 * thermal T, P the follower pressure's F e1 x F e2 (only a press law's: else the same kernel). */
#define ISA_KERNEL(nm, energy, frac, therm, press)                                              \
    static double ISA(nm##_k##energy##frac##therm##press)(const struct vl_peri_plan *p,          \
                                                          struct vl_peri_state *st,              \
                                                          const struct coef *cf, size_t lo,      \
                                                          size_t hi, double *e)                  \
    {                                                                                            \
        return ISA(range)(p, st, cf, lo, hi, energy, frac, LAW_##nm, therm,                      \
                          press && nm##_press, e);                                               \
    }
#define ISA_KERNELS_(nm, u)                                                                      \
    ISA_KERNEL(nm, 0, 0, 0, 0) ISA_KERNEL(nm, 0, 1, 0, 0) ISA_KERNEL(nm, 0, 0, 1, 0)             \
    ISA_KERNEL(nm, 0, 1, 1, 0) ISA_KERNEL(nm, 1, 0, 0, 0) ISA_KERNEL(nm, 1, 1, 0, 0)             \
    ISA_KERNEL(nm, 1, 0, 1, 0) ISA_KERNEL(nm, 1, 1, 1, 0) ISA_KERNEL(nm, 2, 0, 0, 0)             \
    ISA_KERNEL(nm, 2, 1, 0, 0) ISA_KERNEL(nm, 2, 0, 1, 0) ISA_KERNEL(nm, 2, 1, 1, 0)             \
    ISA_KERNEL(nm, 0, 0, 0, 1) ISA_KERNEL(nm, 0, 1, 0, 1) ISA_KERNEL(nm, 2, 0, 0, 1)             \
    ISA_KERNEL(nm, 2, 1, 0, 1)
VL_BOND_LAWS_FAST(ISA_KERNELS_, _)
#undef ISA_KERNELS_
#undef ISA_KERNEL

/* [energy][thermal][law][fracture]; energy 2: the forces and the stored energy in one pass */
#define ISA_ROW_(nm, energy, therm)                                                              \
    {ISA(nm##_k##energy##0##therm##0), ISA(nm##_k##energy##1##therm##0)},
static const chunk_fn ISA(table)[3][2][N_LAWS][2] = {
    {{VL_BOND_LAWS_FAST(ISA_ROW_, 0, 0)}, {VL_BOND_LAWS_FAST(ISA_ROW_, 0, 1)}},
    {{VL_BOND_LAWS_FAST(ISA_ROW_, 1, 0)}, {VL_BOND_LAWS_FAST(ISA_ROW_, 1, 1)}},
    {{VL_BOND_LAWS_FAST(ISA_ROW_, 2, 0)}, {VL_BOND_LAWS_FAST(ISA_ROW_, 2, 1)}},
};
#undef ISA_ROW_
/* [law][energy 2][fracture]: the kernels with the pressure's cross product */
#define ISA_PROW_(nm, u) {{ISA(nm##_k0001), ISA(nm##_k0101)}, {ISA(nm##_k2001), ISA(nm##_k2101)}},
static const chunk_fn ISA(ptable)[N_LAWS][2][2] = {VL_BOND_LAWS_FAST(ISA_PROW_, _)};
#undef ISA_PROW_

#undef lane_energy_sum
#undef node_lane_energy
#undef node_lane_force
#undef VFMA
#undef VFMS
#undef VFNMA
#undef VMAX
#undef VRSQRT
#undef VRSQRT_INV
#undef VNORM
#undef VANY
#undef VBITS
#undef VSQRT
#undef VGATHER
#undef VMLOAD
#undef VMSTORE
#undef VSTORE_AOS
#undef VNODE
#undef VPRESS_FUSED
#undef ISA
