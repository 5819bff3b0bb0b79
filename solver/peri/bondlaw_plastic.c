/* SPDX-License-Identifier: MIT */
/* peri/bondlaw_plastic.c: the rate-independent plastic bond with linear isotropic hardening,
 * physics.md 5.4: f = c (s - s_p), yield at f_y0 + H kappa, return mapping; the per-bond history
 * s_p, kappa (st->s_p, st->kappa) and the blocks' yield summary (st->yielded). A block none of
 * whose bonds has yielded runs as elastic (linear_phase, "pel") until a lane comes near the yield
 * or breaking stretch. /material/plastic. Sections as bondlaw_elastic.c: the entry, the node
 * loop's bond (VL_BONDS_SCALAR) and the lanes (VL_BONDS_LANES). */

#include "bond_law.h"

#if defined(VL_BONDS_SCALAR)

#include <math.h>

enum {
    plastic_feature = VL_PERI_PLASTIC,
    plastic_lazy_break = 0,
    plastic_linear_phase = 1,
    plastic_prev_positions = 0,
    plastic_press = 0
};

/* Return mapping (physics.md 5.4, eta = 0): returns c (s - s_p) after the update. */
ALWAYS_INLINE double plastic_map(double s, double c, double f_y0, double H, double *s_p,
                                 double *kappa)
{
    double ftr = c * (s - *s_p);
    double phi = fabs(ftr) - (f_y0 + H * *kappa);
    if (phi > 0.0) {
        double dk = phi / (c + H);
        *s_p += ftr > 0.0 ? dk : -dk;
        *kappa += dk;
        return c * (s - *s_p);
    }
    return ftr;
}

double vl_peri_plastic_update(double s, double c, double f_y0, double H, double *s_p,
                              double *kappa)
{
    return plastic_map(s, c, f_y0, H, s_p, kappa);
}

/* The linear phase's limits: a lane whose |eta|^2 / |xi|^2 leaves [ylo, yhi] may yield (or
 * break). The same margins as brk2 about the yield stretch s_y = f_y0 / c: |c s| > f_y0 needs
 * s > s_y or s < -s_y (s >= -1: no compressive yield from s_y >= 1). */
ALWAYS_INLINE void plastic_coef(const struct vl_peri_plan *p, double dt, struct coef *cf)
{
    (void)dt;
    cf->yhi = INFINITY;
    cf->ylo = -1.0;
    if (p->c > 0.0) {
        const double sy = p->f_y0 / p->c;
        cf->yhi = (1.0 + sy) * (1.0 + sy) * (1.0 - 1e-14);
        if (sy < 1.0)
            cf->ylo = (1.0 - sy) * (1.0 - sy) * (1.0 + 1e-14);
        if ((p->features & VL_PERI_FRACTURE) && cf->brk2 < cf->yhi)
            cf->yhi = cf->brk2;
    }
}

ALWAYS_INLINE void plastic_arrays(const struct vl_peri_state *st, double **h0, double **h1,
                                  const double **q)
{
    *h0 = st->s_p;
    *h1 = st->kappa;
    *q = NULL;
}

ALWAYS_INLINE double plastic_node_bond(const struct coef *cf, const struct sbond *b,
                                       double *restrict h0, double *restrict h1,
                                       const double *restrict q, const int frac, const int therm,
                                       const int en, double *di, double *ei, int *broke)
{
    (void)q;
    (void)therm;
    const double s = b->s;
    const size_t h = b->h;
    if (frac && s > cf->s0) {
        *broke = 1;
        const double e = s - h0[h];
        *di += b->half * 0.5 * cf->c * e * e;
        return 0.0;
    }
    const double k_old = h1[h];
    const double fs = plastic_map(s, cf->c, cf->f_y0, cf->H, &h0[h], &h1[h]);
    *di += b->half * fabs(fs) * (h1[h] - k_old);
    if (en) { /* node_energy's term */
        const double el = s - h0[h];
        *ei += SB_EW(b) * (0.5 * cf->c * el * el);
    }
    return fs;
}

ALWAYS_INLINE double plastic_psi(const struct coef *cf, const double *h0, size_t h, double s)
{
    double el = s - h0[h];
    return 0.5 * cf->c * el * el;
}

#elif defined(VL_BONDS_LANES)

/* the history arrays and the block's yield summary, bit k for bond k (vl_peri_yield_words) */
ALWAYS_INLINE void ISA(plastic_block_begin)(const struct lanes *L, struct lanes_law *ls)
{
    const struct blk *b = L->b;
    ls->h0 = b->st->s_p;
    ls->h1 = b->st->kappa;
    ls->bits = b->st->yielded + b->p->fast->kw * (b->i0 + (size_t)b->lane_lo);
}

/* Plastic bond k: the return mapping (physics.md 5.4), plastic_map() lane by lane, on the history
 * s_p at hs, kappa at hk (stored back where keep and some lane yields, with bit k of the yield
 * summary yf); the bond force c (s - s_p) to *fsv_out. Bit k clear: no new lane's bond k has
 * yielded, s_p = kappa = 0, and nothing is loaded. Since H kappa >= 0, no lane yields where
 * |c (s - s_p)| <= f_y0: kappa is loaded only where one may, the history stored only where one
 * does. *sp: s_p before, *spe: after, *dis: the plastic dissipation. */
ALWAYS_INLINE void ISA(plastic_return)(const struct coef *cf, size_t k, double half, double *hs,
                                       double *hk, uint64_t *yf, v8d s, v8l keep, v8d *sp_out,
                                       v8d *spe_out, v8d *dis, v8d *fsv_out)
{
    const double c = cf->c, f_y0 = cf->f_y0, Hh = cf->H;
    const uint64_t bit = (uint64_t)1 << (k & 63);
    const int had = (yf[k >> 6] & bit) != 0;
    v8d sp = vzero();
    if (had)
        sp = vload(hs);
    v8d ftr = c * (s - sp);
    v8d fsv = ftr;
    v8d spe = sp;
    if (VANY(vabs(ftr) > f_y0)) {
        if (!had) {
            /* the lanes below lane_lo are other bonds' entries: load them to write them back */
            sp = vload(hs);
            ftr = c * (s - sp);
            fsv = ftr;
            spe = sp;
        }
        const v8d ka = vload(hk);
        const v8d phi = vabs(ftr) - (f_y0 + Hh * ka);
        const v8l yield = phi > 0.0;
        if (VANY(yield)) { /* the division only where some lane yields */
            const v8d dk = vsel(yield, phi / (c + Hh), vzero());
            const v8d spn = vsel(yield, sp + vsel(ftr > 0.0, dk, -dk), sp);
            const v8d kan = vsel(yield, ka + dk, ka);
            fsv = vsel(yield, c * (s - spn), ftr);
            *dis = vsel(yield, half * vabs(fsv) * (kan - ka), vzero());
            if (VANY(yield & keep)) {
                vstore(hs, vsel(keep, spn, sp));
                vstore(hk, vsel(keep, kan, ka));
                yf[k >> 6] |= bit;
            }
            spe = spn;
        }
    }
    *sp_out = sp;
    *spe_out = spe;
    *fsv_out = fsv;
}

/* Plastic bond k past the linear phase (pel): the return mapping, with en the energy terms
 * (block_energy()'s
 * expressions from the new s_p of the new lanes; a block whose bond breaks here takes
 * node_energy()), a breaking bond's stored energy as its dissipation and no force; the force
 * factor w f / |eta| to *g. */
ALWAYS_INLINE void ISA(plastic_update)(const struct pattern *fs, const struct coef *cf, size_t k,
                                     double *hs, double *hk, uint64_t *yf, v8d s, v8d tt, v8d r2,
                                     v8d ir, v8l brk, v8l keep, const int any_brk,
                                     const int therm, const int en, v8d *ei, v8d *dis, v8d *g)
{
    v8d sp, spe, fsv;
    ISA(plastic_return)(cf, k, fs->half[k], hs, hk, yf, s, keep, &sp, &spe, dis, &fsv);
    if (en) {
        v8d se = VSQRT(r2) * fs->il[k] - 1.0;
        if (therm)
            se -= tt;
        const v8d el = se - spe;
        *ei = VFMA(vset1(fs->ewc[k]), el * el, *ei);
    }
    if (any_brk) {
        const v8d e = s - sp;
        *dis = vsel(brk, fs->half[k] * 0.5 * cf->c * e * e, *dis);
        fsv = vsel(brk, vzero(), fsv);
    }
    *g = fs->w[k] * fsv * ir;
}

/* pel: whether a new lane's largest or smallest |eta|^2/|xi|^2 leaves (ylo, yhi), where a bond
 * may yield or break. */
ALWAYS_INLINE int ISA(plastic_pel_redo)(const struct coef *cf, int lane_lo, v8d smax, v8d smin)
{
    int any = 0;
    for (int l = lane_lo; l < VB; l++)
        any |= smax[l] > cf->yhi || smin[l] < cf->ylo;
    return any;
}

/* Plastic bonds (no temperature) of node i outside the blocks whose family is pattern fs, with all
 * its bonds intact at the call: the viscoelastic law's single-node lanes with the blocks' return
 * mapping (s_p and kappa bond-ordered at p->off[i]; kappa loaded only where some lane may yield,
 * both stored only where one does). forces = 0: the stored energy alone. With en, *eout gets the
 * stored energy after the call (the forces = 0 call's value, bitwise, for the new s_p). Returns the dissipation; *broke
 * is set when a bond broke. */
ALWAYS_INLINE double ISA(plastic_node_lanes)(const struct vl_peri_plan *p,
                                             struct vl_peri_state *st, const struct coef *cf,
                                             const struct pattern *fs, size_t i, const int frac,
                                             const int forces, const int en, const int press,
                                             double *eout, int *broke)
{
    (void)press;
    const size_t K = fs->K;
    struct node_rows at;
    ISA(node_rows)(st->work, p->n, i, &at);
    double *sph = st->s_p + p->off[i];
    double *kah = st->kappa + p->off[i];
    uint8_t *al = frac ? st->alive + p->off[i] : NULL;
    const double c = cf->c, s0 = cf->s0, f_y0 = cf->f_y0, Hh = cf->H;
    struct lacc a = {{vzero(), vzero(), vzero(), vzero(), vzero()}, 0}; /* LA_FX .. LA_EI */
    for (size_t k = 0; k < K; k += VB) {
        const int nv = K - k < VB ? (int)(K - k) : VB; /* real bonds in these lanes */
        v8l valid = vzero_l();
        for (int l = 0; l < nv; l++)
            valid[l] = -1;
        v8d ex, ey, ez;
        ISA(node_rows_eta)(&at, fs->delta + k, &ex, &ey, &ez);
        const v8d r2 = VFMA(ez, ez, VFMA(ey, ey, ex * ex));
        const v8d sp = nv == VB ? vload(sph + k) : VMLOAD(sph + k, nv);
        if (!forces) { /* block_energy()'s expressions */
            const v8d el = (VSQRT(r2) * vload(fs->il + k) - 1.0) - sp;
            a.v[LA_EI] = VFMA(vload(fs->ewc + k), el * el, a.v[LA_EI]);
            continue;
        }
        v8d r, ir;
        VRSQRT(r2, r, ir); /* r = |eta|, ir = 1 / |eta| */
        const v8d s = VFMS(r, vload(fs->il + k), vset1(1.0));
        const v8d ftr = c * (s - sp);
        v8d fsv = ftr;
        v8d dis = vzero();
        v8d spe = sp; /* s_p after the call */
        v8l brk = vzero_l();
        int brk_bits = 0; /* lane l breaks: bit l */
        if (frac) {
            brk = (s > s0) & valid;
            brk_bits = VBITS(brk);
        }
        const v8l keep = valid & ~brk;
        if (VANY((vabs(ftr) > f_y0) & valid)) {
            const v8d ka = nv == VB ? vload(kah + k) : VMLOAD(kah + k, nv);
            const v8d phi = vabs(ftr) - (f_y0 + Hh * ka);
            const v8l yield = (phi > 0.0) & valid;
            if (VANY(yield)) {
                const v8d dk = vsel(yield, phi / (c + Hh), vzero());
                const v8d spn = vsel(yield, sp + vsel(ftr > 0.0, dk, -dk), sp);
                const v8d kan = vsel(yield, ka + dk, ka);
                fsv = vsel(yield, c * (s - spn), ftr);
                dis = vsel(yield, vload(fs->half + k) * vabs(fsv) * (kan - ka), vzero());
                spe = spn;
                if (VANY(yield & keep)) {
                    VMSTORE(sph + k, nv, vsel(keep, spn, sp));
                    VMSTORE(kah + k, nv, vsel(keep, kan, ka));
                }
            }
        }
        if (brk_bits) {
            a.brk_seen = 1;
            for (int l = 0; l < nv; l++) {
                if (brk_bits & (1 << l))
                    al[k + (size_t)l] = 0;
            }
            const v8d e = s - sp;
            dis = vsel(brk, vload(fs->half + k) * 0.5 * c * e * e, dis);
            fsv = vsel(brk, vzero(), fsv);
        }
        const v8d g = vload(fs->w + k) * fsv * ir;
        ISA(lacc_add)(&a, g, ex, ey, ez, dis);
        if (en) { /* the energy pass's terms (a bond that broke is left out below) */
            const v8d el = (VSQRT(r2) * vload(fs->il + k) - 1.0) - spe;
            a.v[LA_EI] = VFMA(vload(fs->ewc + k), el * el, a.v[LA_EI]);
        }
    }
    return ISA(node_lanes_end)(p, st, cf, i, &a, forces, en, eout, broke);
}


/* Bond k of a block: in the linear phase (pel) bond_fast's elastic bond, else the return map. */
ALWAYS_INLINE void ISA(plastic_block_bond)(const struct lanes *L, const struct lanes_law *ls,
                                           size_t k, ptrdiff_t d, v8d ex, v8d ey, v8d ez, v8d r2,
                                           v8d ti, v8l newl, const int frac, const int therm,
                                           const int pel, const int en, struct lacc *a)
{
    const struct pattern *fs = L->fs;
    if (pel && !therm) {
        ISA(bond_fast)(fs, k, r2, ex, ey, ez, frac, 1, en, a);
        return;
    }
    v8d ir, s, tt;
    v8l brk, keep; /* the new lanes' history is kept, not that of a breaking bond */
    const int any_brk = ISA(hist_bond_begin)(L, k, d, r2, ti, newl, frac, therm, 0, en, a, &ir,
                                             &s, &tt, &brk, &keep);
    v8d dis = vzero();
    const size_t hq = L->hq0 + L->m * k;
    v8d g;
    ISA(plastic_update)(fs, L->cf, k, ls->h0 + hq, ls->h1 + hq, ls->bits, s, tt, r2, ir, brk,
                        keep, any_brk, therm, en, &a->v[LA_EI], &dis, &g);
    ISA(lacc_add)(a, g, ex, ey, ez, dis);
}

/* 1 (nothing written: the caller runs the return map) where the linear phase's block comes near
 * the yield or breaking stretch */
ALWAYS_INLINE int ISA(plastic_block_end)(const struct lanes *L, const struct lacc *a,
                                         const int frac, const int therm, const int pel)
{
    (void)frac;
    (void)therm;
    return pel && ISA(plastic_pel_redo)(L->cf, L->lane_lo, a->v[LA_SMAX], a->v[LA_SMIN]) ? 1 : 0;
}

/* Whether no new lane's bond of the block has yielded (the yield summary): its linear phase */
ALWAYS_INLINE int ISA(plastic_block_linear)(const struct blk *b)
{
    const uint64_t *yw = b->st->yielded + b->p->fast->kw * (b->i0 + (size_t)b->lane_lo);
    uint64_t acc = 0;
    for (size_t q = 0; q < b->p->fast->kw; q++)
        acc |= yw[q];
    return acc == 0;
}

/* e_k psi = (e_k c / 2) (s - s_p)^2 */
ALWAYS_INLINE void ISA(plastic_block_psi)(const struct blk *b, size_t k, v8d r2, v8d tt,
                                          const int therm, v8d *ei)
{
    const struct pattern *fs = b->fs;
    const struct vl_peri_plan *p = b->p;
    const int lane_lo = b->lane_lo;
    const v8d r = VSQRT(r2);
    v8d s = r * fs->il[k] - 1.0;
    if (therm)
        s -= tt;
    const v8d sp = vload(b->st->s_p + p->off[b->i0 + (size_t)lane_lo] +
                         (size_t)(VB - lane_lo) * k - (size_t)lane_lo);
    const v8d el = s - sp;
    *ei = VFMA(vset1(fs->ewc[k]), el * el, *ei);
}

#else

static int setup(struct vl_peri_plan *p, const struct vl_scene *s, const json_t *member,
                 struct vl_error *err)
{
    (void)member;
    (void)err;
    const struct vl_peri_material *m = &s->pmat;
    p->f_y0 = p->c * m->yield_stretch;
    /* hardening is the tangent ratio h_t = E_t/E: post-yield slope c H/(c+H) = c h_t */
    p->H = p->c * m->hardening / (1.0 - m->hardening);
    return VL_OK;
}

static int asked(const struct vl_scene *s)
{
    return s->pmat.has_plastic;
}

/* not replayable: the return map applied again to a bond that just yielded moves its s_p by
 * rounding (a checkpoint resumes from the saved forces) */
const struct vl_peri_bond_law vl_peri_bondlaw_plastic = {
    .name = "plastic", .term = "bond_plastic", .member = "plastic", .feature = VL_PERI_PLASTIC,
    .replayable = 0, .setup = setup, .asked = asked};

#endif
