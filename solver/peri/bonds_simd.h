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
 * block overlaps the one before it): they are computed but nothing of theirs is written. */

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

/* The viscoelastic pattern arrays (struct pattern's hc1, half, wci, wc1, ewci, ewc1) and
 * coefficients as block_force holds them: the history store may alias the pattern and the
 * coefficients, so their fields are read once. */
struct vpat {
    const double *hc1, *half, *wci, *wc1, *ewci, *ewc1;
    double E, G, c_inf, c_1;
};

/* Follower pressure in the bond pass: the lanes' F e1 (a1) and F e2 (a2), sums of pg eta. */
struct pacc {
    v8d s[6]; /* F e1's x, y, z, then F e2's */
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
 * 0). */
ALWAYS_INLINE void ISA(press_store)(const struct blk *b, struct pacc *a)
{
    if (!VPRESS_FUSED)
        ISA(press_loops)(b, a);
    const v8d cx = a->s[1] * a->s[5] - a->s[2] * a->s[4];
    const v8d cy = a->s[2] * a->s[3] - a->s[0] * a->s[5];
    const v8d cz = a->s[0] * a->s[4] - a->s[1] * a->s[3];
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
    for (size_t i = b->i0 + (size_t)b->lane_lo; i < b->i0 + VB; i++)
        vl_peri_pressure_node(b->p, b->st, i, b->st->press_n + 3 * i);
}

/* Adds the bond force g eta (g per lane) to the block's sums. */
ALWAYS_INLINE void ISA(add_force)(v8d g, v8d ex, v8d ey, v8d ez, v8d *fx, v8d *fy, v8d *fz)
{
    *fx = VFMA(g, ex, *fx);
    *fy = VFMA(g, ey, *fy);
    *fz = VFMA(g, ez, *fz);
}

/* Elastic (or pel) bond k without heat: force w c s eta / |eta| = w c (1/|xi| - 1/|eta|) eta,
 * one fused step from 1/|eta|; a breaking bond (|eta|^2/|xi|^2 near (1 + s0)^2 in some lane)
 * sends the block to the node loop, so only the largest ratio is tracked (*smax), and with pel the
 * smallest (*smin). */
ALWAYS_INLINE void ISA(bond_fast)(const struct pattern *fs, size_t k, v8d r2, v8d ex, v8d ey,
                                  v8d ez, const int frac, const int pel, const int en, v8d *fx,
                                  v8d *fy, v8d *fz, v8d *smax, v8d *smin, v8d *ei)
{
    const v8d ir = VRSQRT_INV(r2);
    if (frac || pel)
        *smax = VMAX(*smax, r2 * fs->il2[k]);
    if (pel) {
        const v8d q = r2 * fs->il2[k];
        *smin = vsel(q < *smin, q, *smin);
    }
    if (pel && en) {
        /* block_energy()'s expressions with s_p = 0 (s - 0 is s) */
        const v8d se = VSQRT(r2) * fs->il[k] - 1.0;
        *ei = VFMA(vset1(fs->ewc[k]), se * se, *ei);
    }
    const v8d g = VFNMA(vset1(fs->wc[k]), ir, vset1(fs->wcil[k]));
    ISA(add_force)(g, ex, ey, ez, fx, fy, fz);
}

/* 1 / |eta| (*ir) from r2 = |eta|^2 and the stretch |eta| / |xi| - 1 less the thermal stretch
 * (*tt, with therm: alpha ((theta_i + theta_j) / 2 - theta0), theta_j at tj) to *s. */
ALWAYS_INLINE void ISA(bond_stretch)(v8d r2, double il, v8d ti, const double *tj, double alpha,
                                     double theta0, const int law, const int therm, v8d *ir,
                                     v8d *s, v8d *tt)
{
    v8d r;
    if (law == LAW_VISCO) {
        /* |eta| correctly rounded: the previous stretch is recomputed the same way with one
         * instruction (1 / |eta| from rsqrt and a third-order step) */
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

/* Viscoelastic bond k: d_new = E d + G ds from the history hv (stored back where keep); viscous
 * dissipation c_1 d ds_b with d at the step midpoint and ds_b = ds - (d_new - d), a breaking bond's
 * its stored energy (*dis); the force factor w (c_inf s + c_1 d_new) / |eta| (0 where a
 * bond breaks, to *g). The node loop's expressions regrouped (fused, pattern products). */
ALWAYS_INLINE void ISA(bond_visco)(const struct vpat *fs, size_t k,
                                   double *hv, v8d s, v8d sprev, v8d ir, v8l brk, v8l keep,
                                   const int any_brk, const int en, v8d *ei, v8d *dis, v8d *g)
{
    const v8d dold = vload(hv);
    const v8d ds = s - sprev;
    const v8d dnew = VFMA(vset1(fs->E), dold, fs->G * ds);
    *dis = fs->hc1[k] * (dold + dnew) * (ds - (dnew - dold));
    if (any_brk)
        *dis = vsel(brk, fs->half[k] * 0.5 * (fs->c_inf * s * s + fs->c_1 * dnew * dnew), *dis);
    vstore(hv, vsel(keep, dnew, dold));
    if (en) {
        /* block_energy()'s expressions, from the new d (a block whose bond breaks here takes
         * node_energy(), as the energy pass then does) */
        *ei = VFMA(vset1(fs->ewci[k]), s * s, VFMA(vset1(fs->ewc1[k]), dnew * dnew, *ei));
    }
    *g = VFMA(vset1(fs->wci[k]), s, fs->wc1[k] * dnew) * ir;
    if (any_brk)
        *g = vsel(brk, vzero(), *g);
}

/* Plastic bond k: the return mapping (physics.md 5.4), plastic_map() lane by lane, on the history
 * s_p at hs, kappa at hk (stored back where keep and some lane yields, with bit k of the yield
 * summary yf); the bond force c (s - s_p) to *fsv_out. Bit k clear: no new lane's bond k has yielded,
 * s_p = kappa = 0, and nothing is loaded. Since H kappa >= 0, no lane yields where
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

/* Plastic bond k past pel: the return mapping, with en the energy terms (block_energy()'s
 * expressions from the new s_p of the new lanes; a block whose bond breaks here takes
 * node_energy()), a breaking bond's stored energy as its dissipation and no force; the force
 * factor w f / |eta| to *g. */
ALWAYS_INLINE void ISA(bond_plastic)(const struct pattern *fs, const struct coef *cf, size_t k,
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

/* pel: whether a new lane's largest or smallest |eta|^2/|xi|^2 leaves (ylo, yhi), where a bond
 * may yield or break. */
ALWAYS_INLINE int ISA(pel_redo)(const struct coef *cf, int lane_lo, v8d smax, v8d smin)
{
    int any = 0;
    for (int l = lane_lo; l < VB; l++)
        any |= smax[l] > cf->yhi || smin[l] < cf->ylo;
    return any;
}

/* The stretch of bond k at the last history step (to *sprev), from the positions Xp (st->y_prev, three
 * blocks of n) with this loop's own arithmetic (bitwise the stretch that step computed). */
ALWAYS_INLINE void ISA(visco_prev)(const double *restrict Xp, size_t n, size_t i0, ptrdiff_t d,
                                   v8d xpi, v8d ypi, v8d zpi, double il, v8d *sprev)
{
    const v8d px = vload(Xp + i0 + d) - xpi;
    const v8d py = vload(Xp + n + i0 + d) - ypi;
    const v8d pz = vload(Xp + 2 * n + i0 + d) - zpi;
    const v8d rp = VSQRT(VFMA(pz, pz, VFMA(py, py, px * px)));
    *sprev = VFMS(rp, vset1(il), vset1(1.0));
}

/* A bond of a new lane of an elastic block may break (smax over its limit): nothing was written,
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
 * pel = 1 (plastic bonds, no heat, a block none of whose new lanes' bonds has yielded: s_p =
 * kappa = 0): the bonds are elastic until one yields or breaks, so the elastic loop runs, and a
 * lane whose |eta|^2/|xi|^2 comes near (1 -+ s_y)^2 or (1 + s0)^2 sets *redo and writes nothing
 * (the caller then runs the plastic loop, which decides).
 * With en it also sets *eout to the new lanes' stored energy after the call, the
 * value the energy pass gives bitwise: block_energy()'s when the block stays intact, else the sum
 * of node_energy() over the new lanes (range(), energy = 1, on a block with broken bonds).
 * press (elastic, no heat): the new lanes' F e1 x F e2 to st->press_n as well. */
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
    const double *restrict theta = p->theta;
    const double alpha = cf->alpha, theta0 = cf->theta0;
    const size_t b0 = p->off[i0]; /* bond k of lane l is b0 + l K + k */
    /* history (vl_peri_history_map): of the m = VB - lane_lo new lanes, block-ordered, bond k of
     * lane l at hq0 + m k + l, so that bond k of every lane is one vector at hq0 + m k (lanes
     * below lane_lo read and write back what is there: entries of this block's bond k-1, or of
     * the block before for k = 0, unchanged) */
    const size_t m = (size_t)(VB - lane_lo);
    const size_t hq0 = p->off[i0 + (size_t)lane_lo] - (size_t)lane_lo;
    double *h1p = law == LAW_VISCO ? st->d : st->s_p;
    const ptrdiff_t *restrict delta = fs->delta;
    const double *restrict pil = fs->il;
    const struct vpat vp = {fs->hc1,  fs->half, fs->wci, fs->wc1, fs->ewci,
                            fs->ewc1, cf->E,    cf->G,   cf->c_inf, cf->c_1};
    const double s0 = cf->s0;
    v8l newl = vzero_l();
    for (int l = lane_lo; l < VB; l++)
        newl[l] = -1;
    const v8d xi = vload(X + i0), yi = vload(Y + i0), zi = vload(Z + i0);
    const v8d ti = therm ? vload(theta + i0) : vzero();
    /* viscoelastic: the positions of the last history step (st->y_prev, the same layout) */
    const double *restrict Xp = st->y_prev;
    const v8d xpi = law == LAW_VISCO ? vload(Xp + i0) : vzero();
    const v8d ypi = law == LAW_VISCO ? vload(Xp + n + i0) : vzero();
    const v8d zpi = law == LAW_VISCO ? vload(Xp + 2 * n + i0) : vzero();
    /* plastic: the block's yield summary, bit k for bond k (vl_peri_yield_words) */
    uint64_t *yf = law == LAW_PLASTIC ? st->yielded + p->fast->kw * (i0 + (size_t)lane_lo) : NULL;
    v8d fx = vzero(), fy = vzero(), fz = vzero();
    v8d di = vzero();
    v8d ei = vzero();           /* en: block_energy()'s sum */
    v8d smax = vzero() - 1.0;   /* elastic: the largest stretch of each lane */
    v8d smin = vzero() + 1e300; /* pel: the smallest */
    int brk_seen = 0;           /* en, history laws: a bond broke in this call */
    struct pacc pa = {{vzero(), vzero(), vzero(), vzero(), vzero(), vzero()}};
    for (size_t k = 0; k < K; k++) {
        const ptrdiff_t d = delta[k];
        const double il = pil[k];
        const v8d ex = vload(X + i0 + d) - xi;
        const v8d ey = vload(Y + i0 + d) - yi;
        const v8d ez = vload(Z + i0 + d) - zi;
        const v8d r2 = VFMA(ez, ez, VFMA(ey, ey, ex * ex));
        if (law == LAW_ELASTIC && en) {
            /* block_energy()'s expressions: |eta| from the force's 1/|eta| (VNORM) */
            v8d se = VNORM(r2) * il - 1.0;
            if (therm)
                se -= alpha * (0.5 * (ti + vload(theta + i0 + d)) - theta0);
            ei = VFMA(vset1(fs->ewc[k]), se * se, ei);
        }
        if ((law == LAW_ELASTIC || pel) && !therm) {
            if (press && VPRESS_FUSED)
                ISA(press_add)(vset1(fs->pg1[k]), vset1(fs->pg2[k]), ex, ey, ez, &pa);
            ISA(bond_fast)(fs, k, r2, ex, ey, ez, frac, pel, en, &fx, &fy, &fz, &smax, &smin,
                           &ei);
            continue;
        }
        v8d ir, s, tt;
        const double *tj = therm ? theta + i0 + d : NULL; /* theta may be NULL without heat */
        ISA(bond_stretch)(r2, il, ti, tj, alpha, theta0, law, therm, &ir, &s, &tt);
        if (law == LAW_ELASTIC) {
            /* thermal: force c s w / r, the stretch tracked as above */
            if (frac)
                smax = VMAX(smax, s);
            ISA(add_force)(fs->wc[k] * s * ir, ex, ey, ez, &fx, &fy, &fz);
            continue;
        }
        v8l brk, keep; /* the new lanes' history is kept, not that of a breaking bond */
        const int any_brk =
            ISA(bond_breaks)(st->alive, b0, K, k, lane_lo, s, s0, newl, frac, &brk, &keep);
        v8d dis = vzero();
        const size_t hq = hq0 + m * k;
        if (en)
            brk_seen |= any_brk;
        if (law == LAW_VISCO) {
            v8d sprev, g;
            ISA(visco_prev)(Xp, n, i0, d, xpi, ypi, zpi, il, &sprev);
            if (therm)
                sprev -= tt;
            ISA(bond_visco)(&vp, k, h1p + hq, s, sprev, ir, brk, keep, any_brk, en, &ei, &dis,
                            &g);
            ISA(add_force)(g, ex, ey, ez, &fx, &fy, &fz);
            di += dis;
            continue;
        }
        v8d g;
        ISA(bond_plastic)(fs, cf, k, h1p + hq, st->kappa + hq, yf, s, tt, r2, ir, brk, keep,
                          any_brk, therm, en, &ei, &dis, &g);
        ISA(add_force)(g, ex, ey, ez, &fx, &fy, &fz);
        di += dis;
    }
    if (pel) {
        if (ISA(pel_redo)(cf, lane_lo, smax, smin)) {
            *redo = 1;
            return 0.0;
        }
    } else if (law == LAW_ELASTIC && frac) {
        const double lim = therm ? cf->s0 : cf->brk2;
        if (VBITS(smax > lim) & (0xff << lane_lo)) /* some new lane's */
            return ISA(block_redo_nodes)(b, frac, law, therm, en, press, ei, eout);
    }
    if (press)
        ISA(press_store)(b, &pa);
    return ISA(block_store)(b, frac, law, therm, en, fx, fy, fz, di, ei, brk_seen, eout);
}

/* A single node's force from the lane sums fx, fy, fz (v8d) of its bonds, added in lane order,
 * stored to f (node_vec_lanes, node_vec_visco, node_vec_plastic). */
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
 * their sum in lane order (node_vec, node_vec_energy). */
#define node_lane_energy(p, cf, ei, i)                                                          \
    __extension__({                                                                             \
        double s_ = 0.0;                                                                        \
        for (int l_ = 0; l_ < VB; l_++)                                                         \
            s_ += (ei)[l_];                                                                     \
        (cf)->hh * (p)->area[i] * s_;                                                           \
    })

/* Elastic forces (no temperature) of node i outside the blocks whose family is pattern fs, with
 * all its bonds intact: its bonds VB at a time in the lanes, the neighbours' positions gathered,
 * the blocks' expressions per bond (w c (1/|xi| - 1/|eta|) eta from 1/|eta|), the lanes summed
 * at the end. Returns 0 without writing the force when some bond may break (|eta|^2/|xi|^2
 * above brk2, as in a block): node_force then decides. The padded bonds past K (zero weights)
 * add zeros. With en, *eout gets node_vec_energy()'s value (also when it returns 0). press:
 * also node i's F e1 x F e2 (the lanes' sums of pg eta) to st->press_n where it returns 1. */
ALWAYS_INLINE int ISA(node_vec_lanes)(const struct vl_peri_plan *p,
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
        v8l d;
        memcpy(&d, fs->delta + k, sizeof d);
        const v8d ex = VGATHER(X, d) - xi;
        const v8d ey = VGATHER(Y, d) - yi;
        const v8d ez = VGATHER(Z, d) - zi;
        const v8d r2 = VFMA(ez, ez, VFMA(ey, ey, ex * ex));
        if (en) { /* node_vec_energy()'s expressions */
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
    if (press) {
        double a[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        for (int l = 0; l < VB; l++) {
            a[0] += pa.s[0][l];
            a[1] += pa.s[1][l];
            a[2] += pa.s[2][l];
            a[3] += pa.s[3][l];
            a[4] += pa.s[4][l];
            a[5] += pa.s[5][l];
        }
        double *pn = st->press_n + 3 * i;
        pn[0] = a[1] * a[5] - a[2] * a[4];
        pn[1] = a[2] * a[3] - a[0] * a[5];
        pn[2] = a[0] * a[4] - a[1] * a[3];
    }
    return 1;
}

ALWAYS_INLINE int ISA(node_vec)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                const struct coef *cf, const struct pattern *fs, size_t i,
                                const int frac, const int press, const int en, double *eout)
{
    return ISA(node_vec_lanes)(p, st, cf, fs, i, frac, st->f, press, en, eout);
}

/* Elastic stored energy (no temperature) of node i outside the blocks whose family is pattern
 * fs, with all its bonds intact: node_vec's lanes without the forces, e_k c s^2 / 2 with the
 * correctly rounded |eta| (the blocks' expressions; padded bonds have zero weight). */
ALWAYS_INLINE double ISA(node_vec_energy)(const struct vl_peri_plan *p,
                                          const struct vl_peri_state *st, const struct coef *cf,
                                          const struct pattern *fs, size_t i)
{
    double e = 0.0;
    ISA(node_vec_lanes)(p, st, cf, fs, i, 0, NULL, 0, 1, &e);
    return e;
}

/* Viscoelastic bonds (no temperature) of node i outside the blocks whose family is pattern fs,
 * with all its bonds intact at the call: its bonds VB at a time in the lanes, as node_vec, with the
 * blocks' viscoelastic expressions (|eta| and the previous |eta| from st->y_prev correctly rounded,
 * the fused SLS update and force, bonds that break in the lanes). Its history is bond-ordered at
 * p->off[i] (vl_peri_history_map, stride 1): bond k's d at st->d[off[i] + k], VB of them one
 * (masked, for the last) vector. The padded bonds past K (zero weights) add zeros and write nothing.
 * forces = 0: the stored energy alone (energy pass), nothing written. With en, *eout gets the
 * stored energy after the call, e_k psi_k summed in the lanes with block_energy()'s expressions
 * (the forces = 0 call's value, bitwise, for the new d). Returns the dissipation; *broke is set
 * when a bond broke. */
ALWAYS_INLINE double ISA(node_vec_visco)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                         const struct coef *cf, const struct pattern *fs,
                                         size_t i, const int frac, const int forces,
                                         const int en, double *eout, int *broke)
{
    const size_t n = p->n;
    const size_t K = fs->K;
    const double *X = st->work + i;
    const double *Y = st->work + n + i;
    const double *Z = st->work + 2 * n + i;
    const double *Xp = st->y_prev + i;
    const double *Yp = st->y_prev + n + i;
    const double *Zp = st->y_prev + 2 * n + i;
    double *dh = st->d + p->off[i];
    uint8_t *al = frac ? st->alive + p->off[i] : NULL;
    const double s0 = cf->s0, c_inf = cf->c_inf, c_1 = cf->c_1, Ev = cf->E, Gv = cf->G;
    const v8d xi = vset1(X[0]);
    const v8d yi = vset1(Y[0]);
    const v8d zi = vset1(Z[0]);
    const v8d xpi = vset1(Xp[0]);
    const v8d ypi = vset1(Yp[0]);
    const v8d zpi = vset1(Zp[0]);
    v8d fx = vzero();
    v8d fy = vzero();
    v8d fz = vzero();
    v8d di = vzero();
    v8d ei = vzero();
    int brk_any = 0;
    for (size_t k = 0; k < K; k += VB) {
        const int nv = K - k < VB ? (int)(K - k) : VB; /* real bonds in these lanes */
        v8l d;
        memcpy(&d, fs->delta + k, sizeof d);
        const v8d ex = VGATHER(X, d) - xi;
        const v8d ey = VGATHER(Y, d) - yi;
        const v8d ez = VGATHER(Z, d) - zi;
        const v8d r = VSQRT(VFMA(ez, ez, VFMA(ey, ey, ex * ex)));
        const v8d il = vload(fs->il + k);
        const v8d dold = nv == VB ? vload(dh + k) : VMLOAD(dh + k, nv);
        const v8d s = VFMS(r, il, vset1(1.0));
        if (!forces) { /* block_energy()'s expressions */
            ei = VFMA(vload(fs->ewci + k), s * s, VFMA(vload(fs->ewc1 + k), dold * dold, ei));
            continue;
        }
        const v8d ir = 1.0 / r;
        const v8d px = VGATHER(Xp, d) - xpi;
        const v8d py = VGATHER(Yp, d) - ypi;
        const v8d pz = VGATHER(Zp, d) - zpi;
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
            brk_any = 1;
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
        fx = VFMA(g, ex, fx);
        fy = VFMA(g, ey, fy);
        fz = VFMA(g, ez, fz);
        di += dis;
        if (en) { /* the energy pass's terms, from the new d (a bond that broke is left out
                     below: the energy then comes from node_energy) */
            ei = VFMA(vload(fs->ewci + k), s * s, VFMA(vload(fs->ewc1 + k), dnew * dnew, ei));
        }
    }
    if (en || !forces)
        *eout = node_lane_energy(p, cf, ei, i);
    *broke = brk_any;
    if (!forces)
        return 0.0;
    node_lane_force(st->f, i, fx, fy, fz);
    double sd = 0.0;
    for (int l = 0; l < VB; l++)
        sd += di[l];
    return sd;
}

/* Plastic bonds (no temperature) of node i outside the blocks whose family is pattern fs, with all
 * its bonds intact at the call: node_vec_visco's lanes with the blocks' return mapping (s_p and
 * kappa bond-ordered at p->off[i]; kappa loaded only where some lane may yield, both stored only
 * where one does). forces = 0: the stored energy alone. With en, *eout gets the stored energy after
 * the call (the forces = 0 call's value, bitwise, for the new s_p). Returns the dissipation; *broke
 * is set when a bond broke. */
ALWAYS_INLINE double ISA(node_vec_plastic)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                           const struct coef *cf, const struct pattern *fs,
                                           size_t i, const int frac, const int forces,
                                           const int en, double *eout, int *broke)
{
    const size_t n = p->n;
    const size_t K = fs->K;
    const double *X = st->work + i;
    const double *Y = st->work + n + i;
    const double *Z = st->work + 2 * n + i;
    double *sph = st->s_p + p->off[i];
    double *kah = st->kappa + p->off[i];
    uint8_t *al = frac ? st->alive + p->off[i] : NULL;
    const double c = cf->c, s0 = cf->s0, f_y0 = cf->f_y0, Hh = cf->H;
    const v8d xi = vset1(X[0]);
    const v8d yi = vset1(Y[0]);
    const v8d zi = vset1(Z[0]);
    v8d fx = vzero();
    v8d fy = vzero();
    v8d fz = vzero();
    v8d di = vzero();
    v8d ei = vzero();
    int brk_any = 0;
    for (size_t k = 0; k < K; k += VB) {
        const int nv = K - k < VB ? (int)(K - k) : VB; /* real bonds in these lanes */
        v8l valid = vzero_l();
        for (int l = 0; l < nv; l++)
            valid[l] = -1;
        v8l d;
        memcpy(&d, fs->delta + k, sizeof d);
        const v8d ex = VGATHER(X, d) - xi;
        const v8d ey = VGATHER(Y, d) - yi;
        const v8d ez = VGATHER(Z, d) - zi;
        const v8d r2 = VFMA(ez, ez, VFMA(ey, ey, ex * ex));
        const v8d sp = nv == VB ? vload(sph + k) : VMLOAD(sph + k, nv);
        if (!forces) { /* block_energy()'s expressions */
            const v8d el = (VSQRT(r2) * vload(fs->il + k) - 1.0) - sp;
            ei = VFMA(vload(fs->ewc + k), el * el, ei);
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
            brk_any = 1;
            for (int l = 0; l < nv; l++) {
                if (brk_bits & (1 << l))
                    al[k + (size_t)l] = 0;
            }
            const v8d e = s - sp;
            dis = vsel(brk, vload(fs->half + k) * 0.5 * c * e * e, dis);
            fsv = vsel(brk, vzero(), fsv);
        }
        const v8d g = vload(fs->w + k) * fsv * ir;
        fx = VFMA(g, ex, fx);
        fy = VFMA(g, ey, fy);
        fz = VFMA(g, ez, fz);
        di += dis;
        if (en) { /* the energy pass's terms (a bond that broke is left out below) */
            const v8d el = (VSQRT(r2) * vload(fs->il + k) - 1.0) - spe;
            ei = VFMA(vload(fs->ewc + k), el * el, ei);
        }
    }
    if (en || !forces)
        *eout = node_lane_energy(p, cf, ei, i);
    *broke = brk_any;
    if (!forces)
        return 0.0;
    node_lane_force(st->f, i, fx, fy, fz);
    double sd = 0.0;
    for (int l = 0; l < VB; l++)
        sd += di[l];
    return sd;
}

/* Stored energy of one block's new lanes: the node loop's sum hh A_i sum_k e_k psi_k (e_k c / 2,
 * e_k c_inf / 2, e_k c_1 / 2 folded into pattern weights and fused multiply-adds, so about an ulp
 * from the node loop's value per bond, not its bits). */
ALWAYS_INLINE double ISA(block_energy)(const struct vl_peri_plan *p,
                                       const struct vl_peri_state *st, const struct coef *cf,
                                       const struct pattern *fs, size_t i0, int lane_lo,
                                       const int law, const int therm)
{
    const size_t K = fs->K;
    const size_t n = p->n;
    const double *X = st->work;
    const double *Y = st->work + n;
    const double *Z = st->work + 2 * n;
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
        /* elastic: the force loop's |eta| (VNORM); viscoelastic: its fused stretch */
        const v8d r = law == LAW_ELASTIC ? VNORM(r2) : VSQRT(r2);
        v8d s = law == LAW_VISCO ? VFMS(r, vset1(fs->il[k]), vset1(1.0)) : r * fs->il[k] - 1.0;
        if (therm)
            s -= cf->alpha * (0.5 * (ti + vload(theta + i0 + d)) - cf->theta0);
        if (law == LAW_ELASTIC) {
            ei = VFMA(vset1(fs->ewc[k]), s * s, ei); /* e_k psi = (e_k c / 2) s^2 */
        } else if (law == LAW_VISCO) {
            /* e_k psi = (e_k c_inf / 2) s^2 + (e_k c_1 / 2) d^2 */
            const v8d dk = vload(st->d + p->off[i0 + (size_t)lane_lo] +
                                 (size_t)(VB - lane_lo) * k - (size_t)lane_lo);
            ei = VFMA(vset1(fs->ewci[k]), s * s, VFMA(vset1(fs->ewc1[k]), dk * dk, ei));
        } else {
            const v8d sp = vload(st->s_p + p->off[i0 + (size_t)lane_lo] +
                                 (size_t)(VB - lane_lo) * k - (size_t)lane_lo);
            const v8d el = s - sp;
            ei = VFMA(vset1(fs->ewc[k]), el * el, ei); /* e_k psi = (e_k c / 2) (s - s_p)^2 */
        }
    }
    return lane_energy_sum(p, cf, ei, i0, lane_lo);
}

/* Whether the block of node i (first new lane lane_lo, from i0) has all its new lanes' bonds
 * intact. */
ALWAYS_INLINE int ISA(block_intact)(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                                    size_t i, size_t i0, int lane_lo, size_t K, const int frac,
                                    const int law)
{
    if (frac && law == LAW_ELASTIC && st->intact != NULL)
        return st->intact[i]; /* elastic bonds break only in the node loop, which keeps it */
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
    const struct vl_peri_plan *p = b->p;
    const int en = energy == 2;
    if (energy == 1)
        return ISA(block_energy)(p, b->st, b->cf, b->fs, b->i0, b->lane_lo, law, therm);
    int redo = 0;
    if (law == LAW_PLASTIC && !therm) {
        /* no new lane's bond has yielded (the yield summary): the elastic loop */
        const uint64_t *yw = b->st->yielded + p->fast->kw * (b->i0 + (size_t)b->lane_lo);
        uint64_t acc = 0;
        for (size_t q = 0; q < p->fast->kw; q++)
            acc |= yw[q];
        if (acc == 0) {
            double ep = 0.0;
            const double ds = ISA(block_force)(b, frac, law, therm, 1, en, 0, &redo, &ep);
            if (!redo) {
                *esum += ep;
                return ds;
            }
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
            if (press)
                vl_peri_pressure_node(p, st, q, st->press_n + 3 * q);
        }
    }
    if (energy == 1)
        *sum += eb;
    else
        *esum += eb;
}

/* A node outside the blocks: with a pattern and all bonds intact its bonds in the lanes, else
 * the node loop. Returns what range() adds to its sum; with energy = 2 the energy to *esum. */
ALWAYS_INLINE double ISA(range_node)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                     const struct coef *cf, size_t i, const int energy,
                                     const int frac, const int law, const int therm,
                                     const int press, double *esum)
{
    const uint8_t *blk = p->fast != NULL ? p->fast->blk : NULL;
    const int en = energy == 2;
    const int vec = VNODE && law == LAW_ELASTIC && !therm && blk != NULL &&
                    p->fast->pid[i] != 0 &&
                    (!frac || all_set(st->alive + p->off[i], p->off[i + 1] - p->off[i]));
    const int vvec = VNODE && law != LAW_ELASTIC && !therm && blk != NULL &&
                     p->fast->pid[i] != 0 &&
                     (!frac || all_set(st->alive + p->off[i], p->off[i + 1] - p->off[i]));
    const struct pattern *spat = vec || vvec ? &p->fast->pat[p->fast->pid[i] - 1] : NULL;
    if (vvec) {
        double ev = 0.0;
        int broke = 0;
        const double dv =
            law == LAW_VISCO
                ? ISA(node_vec_visco)(p, st, cf, spat, i, frac, energy != 1, energy != 0, &ev,
                                      &broke)
                : ISA(node_vec_plastic)(p, st, cf, spat, i, frac, energy != 1, energy != 0, &ev,
                                        &broke);
        if (energy == 1)
            return ev;
        if (en && broke) /* the energy pass takes this node's node loop */
            ev = node_energy(p, st, cf, i, p->off[i], 1, frac, law, therm);
        *esum += ev;
        return dv;
    }
    if (energy == 1 && vec)
        return ISA(node_vec_energy)(p, st, cf, spat, i);
    if (energy == 1)
        return node_energy(p, st, cf, i, p->off[i], 1, frac, law, therm);
    double sum = 0.0;
    int pdone = 0; /* press: the lanes made its F e1 x F e2 */
    if (vec) {
        double ev = 0.0;
        if (ISA(node_vec)(p, st, cf, spat, i, frac, press, en, &ev)) {
            pdone = 1;
        } else {
            /* a bond may break: node_force decides; if none did, the energy pass still takes
             * this node's lanes */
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

#define ISA_KERNEL_P(name, energy, frac, law, therm, press)                                      \
    static double ISA(name)(const struct vl_peri_plan *p, struct vl_peri_state *st,             \
                            const struct coef *cf, size_t lo, size_t hi, double *e)              \
    {                                                                                            \
        return ISA(range)(p, st, cf, lo, hi, energy, frac, law, therm, press, e);                \
    }
#define ISA_KERNEL(name, energy, frac, law, therm) ISA_KERNEL_P(name, energy, frac, law, therm, 0)
ISA_KERNEL(f_e, 0, 0, LAW_ELASTIC, 0)
ISA_KERNEL(f_ef, 0, 1, LAW_ELASTIC, 0)
ISA_KERNEL(f_v, 0, 0, LAW_VISCO, 0)
ISA_KERNEL(f_vf, 0, 1, LAW_VISCO, 0)
ISA_KERNEL(f_p, 0, 0, LAW_PLASTIC, 0)
ISA_KERNEL(f_pf, 0, 1, LAW_PLASTIC, 0)
ISA_KERNEL(f_et, 0, 0, LAW_ELASTIC, 1)
ISA_KERNEL(f_eft, 0, 1, LAW_ELASTIC, 1)
ISA_KERNEL(f_vt, 0, 0, LAW_VISCO, 1)
ISA_KERNEL(f_vft, 0, 1, LAW_VISCO, 1)
ISA_KERNEL(f_pt, 0, 0, LAW_PLASTIC, 1)
ISA_KERNEL(f_pft, 0, 1, LAW_PLASTIC, 1)
ISA_KERNEL(e_e, 1, 0, LAW_ELASTIC, 0)
ISA_KERNEL(e_ef, 1, 1, LAW_ELASTIC, 0)
ISA_KERNEL(e_v, 1, 0, LAW_VISCO, 0)
ISA_KERNEL(e_vf, 1, 1, LAW_VISCO, 0)
ISA_KERNEL(e_p, 1, 0, LAW_PLASTIC, 0)
ISA_KERNEL(e_pf, 1, 1, LAW_PLASTIC, 0)
ISA_KERNEL(e_et, 1, 0, LAW_ELASTIC, 1)
ISA_KERNEL(e_eft, 1, 1, LAW_ELASTIC, 1)
ISA_KERNEL(e_vt, 1, 0, LAW_VISCO, 1)
ISA_KERNEL(e_vft, 1, 1, LAW_VISCO, 1)
ISA_KERNEL(e_pt, 1, 0, LAW_PLASTIC, 1)
ISA_KERNEL(e_pft, 1, 1, LAW_PLASTIC, 1)
ISA_KERNEL(fe_e, 2, 0, LAW_ELASTIC, 0)
ISA_KERNEL(fe_ef, 2, 1, LAW_ELASTIC, 0)
ISA_KERNEL(fe_et, 2, 0, LAW_ELASTIC, 1)
ISA_KERNEL(fe_eft, 2, 1, LAW_ELASTIC, 1)
ISA_KERNEL(fe_v, 2, 0, LAW_VISCO, 0)
ISA_KERNEL(fe_vf, 2, 1, LAW_VISCO, 0)
ISA_KERNEL(fe_vt, 2, 0, LAW_VISCO, 1)
ISA_KERNEL(fe_vft, 2, 1, LAW_VISCO, 1)
ISA_KERNEL(fe_p, 2, 0, LAW_PLASTIC, 0)
ISA_KERNEL(fe_pf, 2, 1, LAW_PLASTIC, 0)
ISA_KERNEL(fe_pt, 2, 0, LAW_PLASTIC, 1)
ISA_KERNEL(fe_pft, 2, 1, LAW_PLASTIC, 1)
/* the elastic kernels that make the follower pressure's F e1 x F e2 too */
ISA_KERNEL_P(f_e_pr, 0, 0, LAW_ELASTIC, 0, 1)
ISA_KERNEL_P(f_ef_pr, 0, 1, LAW_ELASTIC, 0, 1)
ISA_KERNEL_P(fe_e_pr, 2, 0, LAW_ELASTIC, 0, 1)
ISA_KERNEL_P(fe_ef_pr, 2, 1, LAW_ELASTIC, 0, 1)
#undef ISA_KERNEL
#undef ISA_KERNEL_P

/* [energy][thermal][law][fracture]; energy 2: the forces and the stored energy in one pass */
static const chunk_fn ISA(table)[3][2][3][2] = {
    {{{ISA(f_e), ISA(f_ef)}, {ISA(f_v), ISA(f_vf)}, {ISA(f_p), ISA(f_pf)}},
     {{ISA(f_et), ISA(f_eft)}, {ISA(f_vt), ISA(f_vft)}, {ISA(f_pt), ISA(f_pft)}}},
    {{{ISA(e_e), ISA(e_ef)}, {ISA(e_v), ISA(e_vf)}, {ISA(e_p), ISA(e_pf)}},
     {{ISA(e_et), ISA(e_eft)}, {ISA(e_vt), ISA(e_vft)}, {ISA(e_pt), ISA(e_pft)}}},
    {{{ISA(fe_e), ISA(fe_ef)}, {ISA(fe_v), ISA(fe_vf)}, {ISA(fe_p), ISA(fe_pf)}},
     {{ISA(fe_et), ISA(fe_eft)}, {ISA(fe_vt), ISA(fe_vft)}, {ISA(fe_pt), ISA(fe_pft)}}},
};
/* [energy 2][fracture]: the elastic kernels with the pressure's cross product */
static const chunk_fn ISA(ptable)[2][2] = {{ISA(f_e_pr), ISA(f_ef_pr)},
                                          {ISA(fe_e_pr), ISA(fe_ef_pr)}};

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
