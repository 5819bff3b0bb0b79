/* SPDX-License-Identifier: MIT */
/* peri/bondlaw_viscoelastic.c: the standard linear solid bond, physics.md 5.3:
 * f = c_inf s + c_1 d with d = s - s_b relaxing with time tau (exact exponential update); the
 * per-bond history d (st->d) and the previous positions (st->y_prev, prev_positions).
 * /material/viscoelastic. Sections as bondlaw_elastic.c: the entry, the node loop's bond
 * (VL_BONDS_SCALAR) and the lanes (VL_BONDS_LANES). */

#include "bond_law.h"

#if defined(VL_BONDS_SCALAR)

#include <math.h>

enum {
    viscoelastic_feature = VL_PERI_VISCO,
    viscoelastic_lazy_break = 0,
    viscoelastic_linear_phase = 0,
    viscoelastic_prev_positions = 1, /* the kernels read st->y_prev and trade it with st->work */
    viscoelastic_press = 0
};

double vl_peri_sls_update(double d, double s_old, double s_new, double dt, double tau)
{
    if (!(dt > 0.0))
        return d + (s_new - s_old);
    double e = exp(-dt / tau);
    return d * e + (tau / dt) * (1.0 - e) * (s_new - s_old);
}

/* SLS step coefficients (physics.md 5.3): d_new = E d + G (s_new - s_old) */
ALWAYS_INLINE void viscoelastic_coef(const struct vl_peri_plan *p, double dt, struct coef *cf)
{
    cf->E = 1.0;
    cf->G = 1.0;
    if (dt > 0.0) {
        cf->E = exp(-dt / p->tau);
        cf->G = (p->tau / dt) * (1.0 - cf->E);
    }
}

ALWAYS_INLINE void viscoelastic_arrays(const struct vl_peri_state *st, double **h0, double **h1,
                                       const double **q)
{
    *h0 = st->d;
    *h1 = NULL;
    *q = st->y_prev; /* x[n], y[n], z[n] of the last step */
}

ALWAYS_INLINE double viscoelastic_node_bond(const struct coef *cf, const struct sbond *b,
                                            double *restrict h0, double *restrict h1,
                                            const double *restrict q, const int frac,
                                            const int therm, const int en, double *di,
                                            double *ei, int *broke)
{
    (void)h1;
    const size_t i = b->i, j = b->j, n = b->p->n;
    const double s = b->s;
    /* the previous stretch, from the last step's positions as that step computed it */
    const double px = q[j] - q[i];
    const double py = q[n + j] - q[n + i];
    const double pz = q[2 * n + j] - q[2 * n + i];
    double s_prev = sqrt(px * px + py * py + pz * pz) * b->il - 1.0;
    if (therm)
        s_prev -= b->tt;
    const double d_old = h0[b->h];
    const double d_new = cf->E * d_old + cf->G * (s - s_prev);
    if (frac && s > cf->s0) {
        *broke = 1;
        *di += b->half * 0.5 * (cf->c_inf * s * s + cf->c_1 * d_new * d_new);
        return 0.0;
    }
    /* viscous dissipation c_1 d ds_b, d at the step midpoint */
    const double dsb = (s - d_new) - (s_prev - d_old);
    *di += b->half * cf->c_1 * 0.5 * (d_old + d_new) * dsb;
    h0[b->h] = d_new;
    if (en) /* node_energy's term */
        *ei += SB_EW(b) * (0.5 * (cf->c_inf * s * s + cf->c_1 * d_new * d_new));
    return cf->c_inf * s + cf->c_1 * d_new;
}

ALWAYS_INLINE double viscoelastic_psi(const struct coef *cf, const double *h0, size_t h,
                                      double s)
{
    return 0.5 * (cf->c_inf * s * s + cf->c_1 * h0[h] * h0[h]);
}

#elif defined(VL_BONDS_LANES)

/* The block's values read once: the history store may alias the pattern and the coefficients.
 * a[]: the pattern's hc1, half, wci, wc1, ewci, ewc1; c[]: E, G, c_inf, c_1; v[]: the lanes'
 * previous positions. */
ALWAYS_INLINE void ISA(viscoelastic_block_begin)(const struct lanes *L, struct lanes_law *ls)
{
    const struct blk *b = L->b;
    const struct pattern *fs = b->fs;
    const struct coef *cf = b->cf;
    const double *Xp = b->st->y_prev;
    ls->h0 = b->st->d;
    ls->q = Xp;
    ls->a[0] = fs->hc1;
    ls->a[1] = fs->half;
    ls->a[2] = fs->wci;
    ls->a[3] = fs->wc1;
    ls->a[4] = fs->ewci;
    ls->a[5] = fs->ewc1;
    ls->c[0] = cf->E;
    ls->c[1] = cf->G;
    ls->c[2] = cf->c_inf;
    ls->c[3] = cf->c_1;
    ls->v[0] = vload(Xp + b->i0);
    ls->v[1] = vload(Xp + L->n + b->i0);
    ls->v[2] = vload(Xp + 2 * L->n + b->i0);
}

/* The stretch of bond k at the last history step (to *sprev), from the positions Xp (st->y_prev,
 * three blocks of n) with this loop's own arithmetic (bitwise the stretch that step computed). */
ALWAYS_INLINE void ISA(visco_prev)(const double *restrict Xp, size_t n, size_t i0, ptrdiff_t d,
                                   v8d xpi, v8d ypi, v8d zpi, double il, v8d *sprev)
{
    const v8d px = vload(Xp + i0 + d) - xpi;
    const v8d py = vload(Xp + n + i0 + d) - ypi;
    const v8d pz = vload(Xp + 2 * n + i0 + d) - zpi;
    const v8d rp = VSQRT(VFMA(pz, pz, VFMA(py, py, px * px)));
    *sprev = VFMS(rp, vset1(il), vset1(1.0));
}

/* Bond k: d_new = E d + G ds from the history hv (stored back where keep); viscous dissipation
 * c_1 d ds_b with d at the step midpoint and ds_b = ds - (d_new - d), a breaking bond's its
 * stored energy (*dis); the force factor w (c_inf s + c_1 d_new) / |eta| (0 where a bond breaks,
 * to *g). The node loop's expressions regrouped (fused, pattern products). */
ALWAYS_INLINE void ISA(visco_update)(const struct lanes_law *ls, size_t k, double *hv, v8d s,
                                     v8d sprev, v8d ir, v8l brk, v8l keep, const int any_brk,
                                     const int en, v8d *ei, v8d *dis, v8d *g)
{
    const double *hc1 = ls->a[0], *half = ls->a[1], *wci = ls->a[2], *wc1 = ls->a[3];
    const double *ewci = ls->a[4], *ewc1 = ls->a[5];
    const double E = ls->c[0], G = ls->c[1], c_inf = ls->c[2], c_1 = ls->c[3];
    const v8d dold = vload(hv);
    const v8d ds = s - sprev;
    const v8d dnew = VFMA(vset1(E), dold, G * ds);
    *dis = hc1[k] * (dold + dnew) * (ds - (dnew - dold));
    if (any_brk)
        *dis = vsel(brk, half[k] * 0.5 * (c_inf * s * s + c_1 * dnew * dnew), *dis);
    vstore(hv, vsel(keep, dnew, dold));
    if (en) {
        /* block_energy()'s expressions, from the new d (a block whose bond breaks here takes
         * node_energy(), as the energy pass then does) */
        *ei = VFMA(vset1(ewci[k]), s * s, VFMA(vset1(ewc1[k]), dnew * dnew, *ei));
    }
    *g = VFMA(vset1(wci[k]), s, wc1[k] * dnew) * ir;
    if (any_brk)
        *g = vsel(brk, vzero(), *g);
}

ALWAYS_INLINE void ISA(viscoelastic_block_bond)(const struct lanes *L, const struct lanes_law *ls,
                                                size_t k, ptrdiff_t d, v8d ex, v8d ey, v8d ez,
                                                v8d r2, v8d ti, v8l newl, const int frac,
                                                const int therm, const int pel, const int en,
                                                struct lacc *a)
{
    (void)pel;
    /* |eta| correctly rounded (exact): the previous stretch is recomputed the same way */
    v8d ir, s, tt;
    v8l brk, keep; /* the new lanes' history is kept, not that of a breaking bond */
    const int any_brk = ISA(hist_bond_begin)(L, k, d, r2, ti, newl, frac, therm, 1, en, a, &ir,
                                             &s, &tt, &brk, &keep);
    v8d dis = vzero();
    const size_t hq = L->hq0 + L->m * k;
    v8d sprev, g;
    ISA(visco_prev)(ls->q, L->n, L->i0, d, ls->v[0], ls->v[1], ls->v[2], L->il[k], &sprev);
    if (therm)
        sprev -= tt;
    ISA(visco_update)(ls, k, ls->h0 + hq, s, sprev, ir, brk, keep, any_brk, en, &a->v[LA_EI],
                      &dis, &g);
    ISA(lacc_add)(a, g, ex, ey, ez, dis);
}

ALWAYS_INLINE int ISA(viscoelastic_block_end)(const struct lanes *L, const struct lacc *a,
                                              const int frac, const int therm, const int pel)
{
    (void)L;
    (void)a;
    (void)frac;
    (void)therm;
    (void)pel;
    return 0;
}

ALWAYS_INLINE int ISA(viscoelastic_block_linear)(const struct blk *b)
{
    (void)b;
    return 0;
}

/* e_k psi = (e_k c_inf / 2) s^2 + (e_k c_1 / 2) d^2, the force loop's fused stretch */
ALWAYS_INLINE void ISA(viscoelastic_block_psi)(const struct blk *b, size_t k, v8d r2, v8d tt,
                                               const int therm, v8d *ei)
{
    const struct pattern *fs = b->fs;
    const struct vl_peri_plan *p = b->p;
    const int lane_lo = b->lane_lo;
    const v8d r = VSQRT(r2);
    v8d s = VFMS(r, vset1(fs->il[k]), vset1(1.0));
    if (therm)
        s -= tt;
    const v8d dk = vload(b->st->d + p->off[b->i0 + (size_t)lane_lo] +
                         (size_t)(VB - lane_lo) * k - (size_t)lane_lo);
    *ei = VFMA(vset1(fs->ewci[k]), s * s, VFMA(vset1(fs->ewc1[k]), dk * dk, *ei));
}

/* Viscoelastic bonds (no temperature) of node i outside the blocks whose family is pattern fs,
 * with all its bonds intact at the call: its bonds VB at a time in the lanes, with the blocks'
 * expressions (|eta| and the previous |eta| from st->y_prev correctly rounded, the fused SLS
 * update and force, bonds that break in the lanes). Its history is bond-ordered at p->off[i]
 * (vl_peri_history_map, stride 1): bond k's d at st->d[off[i] + k], VB of them one (masked, for
 * the last) vector. The padded bonds past K (zero weights) add zeros and write nothing.
 * forces = 0: the stored energy alone (energy pass), nothing written. With en, *eout gets the
 * stored energy after the call, e_k psi_k summed in the lanes with block_energy()'s expressions
 * (the forces = 0 call's value, bitwise, for the new d). Returns the dissipation; *broke is set
 * when a bond broke. */
ALWAYS_INLINE double ISA(viscoelastic_node_lanes)(const struct vl_peri_plan *p,
                                                  struct vl_peri_state *st, const struct coef *cf,
                                                  const struct pattern *fs, size_t i,
                                                  const int frac, const int forces, const int en,
                                                  const int press, double *eout, int *broke)
{
    (void)press;
    const size_t K = fs->K;
    struct node_rows at, prev; /* the positions now and at the last step */
    ISA(node_rows)(st->work, p->n, i, &at);
    ISA(node_rows)(st->y_prev, p->n, i, &prev);
    double *dh = st->d + p->off[i];
    uint8_t *al = frac ? st->alive + p->off[i] : NULL;
    const double s0 = cf->s0, c_inf = cf->c_inf, c_1 = cf->c_1, Ev = cf->E, Gv = cf->G;
    struct lacc a = {{vzero(), vzero(), vzero(), vzero(), vzero()}, 0}; /* LA_FX .. LA_EI */
    for (size_t k = 0; k < K; k += VB) {
        const int nv = K - k < VB ? (int)(K - k) : VB; /* real bonds in these lanes */
        v8d ex, ey, ez;
        ISA(node_rows_eta)(&at, fs->delta + k, &ex, &ey, &ez);
        const v8d r = VSQRT(VFMA(ez, ez, VFMA(ey, ey, ex * ex)));
        const v8d il = vload(fs->il + k);
        const v8d dold = nv == VB ? vload(dh + k) : VMLOAD(dh + k, nv);
        const v8d s = VFMS(r, il, vset1(1.0));
        if (!forces) { /* block_energy()'s expressions */
            a.v[LA_EI] = VFMA(vload(fs->ewci + k), s * s,
                              VFMA(vload(fs->ewc1 + k), dold * dold, a.v[LA_EI]));
            continue;
        }
        const v8d ir = 1.0 / r;
        v8d px, py, pz;
        ISA(node_rows_eta)(&prev, fs->delta + k, &px, &py, &pz);
        const v8d sprev = VFMS(VSQRT(VFMA(pz, pz, VFMA(py, py, px * px))), il, vset1(1.0));
        const v8d ds = s - sprev;
        const v8d dnew = VFMA(vset1(Ev), dold, Gv * ds);
        v8d dis = vload(fs->hc1 + k) * (dold + dnew) * (ds - (dnew - dold));
        v8d g = VFMA(vload(fs->wci + k), s, vload(fs->wc1 + k) * dnew) * ir;
        int brk_bits = 0; /* lane l breaks: bit l */
        v8l brk = vzero_l();
        if (frac) {
            brk = s > s0;
            brk_bits = VBITS(brk) & ((1 << nv) - 1);
        }
        if (brk_bits) {
            a.brk_seen = 1;
            for (int l = 0; l < nv; l++) {
                if (brk_bits & (1 << l))
                    al[k + (size_t)l] = 0;
                else
                    brk[l] = 0; /* a padded lane does not break */
            }
            for (int l = nv; l < VB; l++)
                brk[l] = 0;
            dis = vsel(brk, vload(fs->half + k) * 0.5 * (c_inf * s * s + c_1 * dnew * dnew), dis);
            g = vsel(brk, vzero(), g);
            VMSTORE(dh + k, nv, vsel(brk, dold, dnew));
        } else if (nv == VB) {
            vstore(dh + k, dnew);
        } else {
            VMSTORE(dh + k, nv, dnew);
        }
        ISA(lacc_add)(&a, g, ex, ey, ez, dis);
        if (en) { /* the energy pass's terms, from the new d (a bond that broke is left out
                     below: the energy then comes from node_energy) */
            a.v[LA_EI] = VFMA(vload(fs->ewci + k), s * s,
                              VFMA(vload(fs->ewc1 + k), dnew * dnew, a.v[LA_EI]));
        }
    }
    return ISA(node_lanes_end)(p, st, cf, i, &a, forces, en, eout, broke);
}

#else

/* f = c_inf s + c_1 d: the relaxed fraction of c for ever, the rest relaxing with tau */
static int setup(struct vl_peri_plan *p, const struct vl_scene *s, const json_t *member,
                 struct vl_error *err)
{
    (void)member;
    (void)err;
    const struct vl_peri_material *m = &s->pmat;
    p->c_inf = m->relaxed_fraction * p->c;
    p->c_1 = (1.0 - m->relaxed_fraction) * p->c;
    p->tau = m->relaxation_time;
    return VL_OK;
}

static int asked(const struct vl_scene *s)
{
    return s->pmat.has_viscoelastic;
}

const struct vl_peri_bond_law vl_peri_bondlaw_viscoelastic = {
    .name = "viscoelastic", .term = "bond_viscoelastic", .member = "viscoelastic",
    .feature = VL_PERI_VISCO, .replayable = 1, .setup = setup, .asked = asked};

#endif
