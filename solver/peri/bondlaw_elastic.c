/* SPDX-License-Identifier: MIT */
/* peri/bondlaw_elastic.c: the elastic (prototype microelastic brittle) bond, physics.md 5.1:
 * f = c s, psi = c s^2 / 2. No coefficient beyond the micromodulus, no history. The default law.
 *
 * One file in three sections (bond_law.h): the registry entry (compiled alone), and the kernel
 * hooks that bonds.c includes (VL_BONDS_SCALAR: its node loop's bond, once) and bonds_simd.h
 * includes once per instruction set (VL_BONDS_LANES: a block's bond VB nodes at a time in the
 * lanes, and a single node's bonds VB at a time). Bonds break only in the node loop
 * (lazy_break): the lanes track the largest stretch and hand a block that may break to it. */

#include "bond_law.h"

#if defined(VL_BONDS_SCALAR)

enum {
    elastic_feature = 0, /* the default law: no feature bit */
    elastic_lazy_break = 1,
    elastic_linear_phase = 0,
    elastic_prev_positions = 0,
    elastic_press = 1 /* its kernels make the follower pressure's F e1 x F e2 too */
};

ALWAYS_INLINE void elastic_coef(const struct vl_peri_plan *p, double dt, struct coef *cf)
{
    (void)p;
    (void)dt;
    (void)cf;
}

ALWAYS_INLINE void elastic_arrays(const struct vl_peri_state *st, double **h0, double **h1,
                                  const double **q)
{
    (void)st;
    *h0 = NULL;
    *h1 = NULL;
    *q = NULL;
}

ALWAYS_INLINE double elastic_node_bond(const struct coef *cf, const struct sbond *b,
                                       double *restrict h0, double *restrict h1,
                                       const double *restrict q, const int frac, const int therm,
                                       const int en, double *di, double *ei, int *broke)
{
    (void)h0;
    (void)h1;
    (void)q;
    (void)therm;
    const double s = b->s;
    if (frac && s > cf->s0) {
        *broke = 1;
        *di += b->half * 0.5 * cf->c * s * s;
        return 0.0;
    }
    if (en) /* node_energy's term */
        *ei += SB_EW(b) * (0.5 * cf->c * s * s);
    return cf->c * s;
}

ALWAYS_INLINE double elastic_psi(const struct coef *cf, const double *h0, size_t h, double s)
{
    (void)h0;
    (void)h;
    return 0.5 * cf->c * s * s;
}

#elif defined(VL_BONDS_LANES)

ALWAYS_INLINE void ISA(elastic_block_begin)(const struct lanes *L, struct lanes_law *ls)
{
    (void)L;
    (void)ls;
}

/* Bond k of a block: without heat bond_fast's fused force from 1/|eta|; heated, force
 * c s w / |eta| with the stretch tracked (a lane over the limit goes to the node loop). */
ALWAYS_INLINE void ISA(elastic_block_bond)(const struct lanes *L, const struct lanes_law *ls,
                                           size_t k, ptrdiff_t d, v8d ex, v8d ey, v8d ez, v8d r2,
                                           v8d ti, v8l newl, const int frac, const int therm,
                                           const int pel, const int en, struct lacc *a)
{
    (void)ls;
    (void)pel;
    (void)newl;
    const struct pattern *fs = L->fs;
    const double il = L->il[k];
    if (en) {
        /* block_energy()'s expressions: |eta| from the force's 1/|eta| (VNORM) */
        v8d se = VNORM(r2) * il - 1.0;
        if (therm)
            se -= L->alpha * (0.5 * (ti + vload(L->theta + L->i0 + d)) - L->theta0);
        a->v[LA_EI] = VFMA(vset1(fs->ewc[k]), se * se, a->v[LA_EI]);
    }
    if (!therm) {
        ISA(bond_fast)(fs, k, r2, ex, ey, ez, frac, 0, en, a);
        return;
    }
    v8d ir, s, tt;
    ISA(bond_stretch)(r2, il, ti, L->theta + L->i0 + d, L->alpha, L->theta0, 0, therm, &ir,
                      &s, &tt);
    if (frac)
        a->v[LA_SMAX] = VMAX(a->v[LA_SMAX], s);
    ISA(add_force)(fs->wc[k] * s * ir, ex, ey, ez, &a->v[LA_FX], &a->v[LA_FY], &a->v[LA_FZ]);
}

/* 2 (the node loop redoes the block) where some new lane's bond may break */
ALWAYS_INLINE int ISA(elastic_block_end)(const struct lanes *L, const struct lacc *a,
                                         const int frac, const int therm, const int pel)
{
    (void)pel;
    if (!frac)
        return 0;
    const double lim = therm ? L->s0 : L->cf->brk2;
    return (VBITS(a->v[LA_SMAX] > lim) & (0xff << L->lane_lo)) ? 2 : 0; /* some new lane's */
}

ALWAYS_INLINE int ISA(elastic_block_linear)(const struct blk *b)
{
    (void)b;
    return 0;
}

/* e_k psi = (e_k c / 2) s^2, |eta| as the force loop makes it (VNORM) */
ALWAYS_INLINE void ISA(elastic_block_psi)(const struct blk *b, size_t k, v8d r2, v8d tt,
                                          const int therm, v8d *ei)
{
    const struct pattern *fs = b->fs;
    v8d s = VNORM(r2) * fs->il[k] - 1.0;
    if (therm)
        s -= tt;
    *ei = VFMA(vset1(fs->ewc[k]), s * s, *ei);
}

/* Elastic forces (no temperature) of node i outside the blocks whose family is pattern fs, with
 * all its bonds intact: its bonds VB at a time in the lanes, the neighbours' positions gathered,
 * the blocks' expressions per bond (w c (1/|xi| - 1/|eta|) eta from 1/|eta|), the lanes summed
 * at the end. Returns 0 without writing the force when some bond may break (|eta|^2/|xi|^2
 * above brk2, as in a block): node_force then decides. The padded bonds past K (zero weights)
 * add zeros. With en, *eout gets the stored energy (also when it returns 0; f NULL: that alone).
 * press: also node i's F e1 x F e2 (the lanes' sums of pg eta) to st->press_n where it returns
 * 1. */
ALWAYS_INLINE int ISA(elastic_vec_lanes)(const struct vl_peri_plan *p,
                                         const struct vl_peri_state *st, const struct coef *cf,
                                         const struct pattern *fs, size_t i, const int frac,
                                         double *f, const int press, const int en, double *eout)
{
    const int forces = f != NULL; /* else the energy alone */
    const size_t n = p->n;
    const double *X = st->work + i;
    const double *Y = st->work + n + i;
    const double *Z = st->work + 2 * n + i;
    const v8d xi = vset1(X[0]);
    const v8d yi = vset1(Y[0]);
    const v8d zi = vset1(Z[0]);
    v8d fx = vzero();
    v8d fy = vzero();
    v8d fz = vzero();
    v8d smax = vzero() - 1.0;
    v8d ei = vzero();
    struct pacc pa = {{vzero(), vzero(), vzero(), vzero(), vzero(), vzero()}};
    for (size_t k = 0; k < fs->K; k += VB) {
        v8d ex, ey, ez;
        ISA(node_lane_eta)(X, Y, Z, fs->delta + k, xi, yi, zi, &ex, &ey, &ez);
        const v8d r2 = VFMA(ez, ez, VFMA(ey, ey, ex * ex));
        if (en) { /* the energy pass's expressions */
            const v8d s = VNORM(r2) * vload(fs->il + k) - 1.0;
            ei = VFMA(vload(fs->ewc + k), s * s, ei);
        }
        if (!forces)
            continue;
        if (press)
            ISA(press_add)(vload(fs->pg1 + k), vload(fs->pg2 + k), ex, ey, ez, &pa);
        const v8d ir = VRSQRT_INV(r2);
        if (frac)
            smax = VMAX(smax, r2 * vload(fs->il2 + k));
        const v8d g = VFNMA(vload(fs->wc + k), ir, vload(fs->wcil + k));
        fx = VFMA(g, ex, fx);
        fy = VFMA(g, ey, fy);
        fz = VFMA(g, ez, fz);
    }
    if (en)
        *eout = node_lane_energy(p, cf, ei, i);
    if (!forces)
        return 0;
    if (frac) {
        int any = 0;
        for (int l = 0; l < VB; l++)
            any |= smax[l] > cf->brk2;
        if (any)
            return 0;
    }
    node_lane_force(f, i, fx, fy, fz);
    if (press)
        ISA(press_lanes_store)(&pa, st->press_n + 3 * i);
    return 1;
}

/* The single-node lanes (bonds_simd.h's range_node): *flag = whether the forces were written
 * (0: a bond may break, the node loop decides); no dissipation. */
ALWAYS_INLINE double ISA(elastic_node_lanes)(const struct vl_peri_plan *p,
                                             struct vl_peri_state *st, const struct coef *cf,
                                             const struct pattern *fs, size_t i, const int frac,
                                             const int forces, const int en, const int press,
                                             double *eout, int *flag)
{
    *flag = ISA(elastic_vec_lanes)(p, st, cf, fs, i, frac, forces ? st->f : NULL, press, en,
                                   eout);
    return 0.0;
}

#else

static int setup(struct vl_peri_plan *p, const struct vl_scene *s, const json_t *member,
                 struct vl_error *err)
{
    (void)p;
    (void)s;
    (void)member;
    (void)err;
    return VL_OK;
}

const struct vl_peri_bond_law vl_peri_bondlaw_elastic = {
    .name = "elastic", .term = "bond_elastic", .member = NULL, .feature = 0, .replayable = 1,
    .setup = setup};

#endif
