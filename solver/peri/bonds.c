/* SPDX-License-Identifier: MIT */
/* peri/bonds.c: the bond laws of the peridynamic membrane and their kernels (physics.md 5.1-5.4).
 *
 * Each directed bond i->j adds  w_ij f(s) (y_j - y_i)/|y_j - y_i|  to node i, with
 * w_ij = h^2 A_i A_j beta_ij and s = |y_j - y_i|/|xi| - 1 the bond stretch (minus the thermal
 * stretch alpha (theta_ij - theta0) when the scene is heated). The force density f(s) is
 *   elastic (PMB, 5.1):       f = c s
 *   viscoelastic (SLS, 5.3):  f = c_inf s + c_1 d,   d = s - s_b, exact exponential update
 *   plastic (5.4):            f = c (s - s_p),       return mapping with linear hardening
 * and fracture (5.2) breaks a bond for good when s > s0.
 *
 * The laws' bond updates live in their files (solver/peri/bondlaw_NAME.c, bond_law.h): a law
 * with kernels of its own has a VL_BONDS_SCALAR section (its bond in the node loop below) and a
 * VL_BONDS_LANES section (its bond in the vector lanes, bonds_simd.h), which this file includes
 * through build/gen/bondlaw_fast_files.h; VL_BOND_LAWS_FAST(X, ...) (build/gen/bondlaw_fast.h)
 * names them, and the loops here and in bonds_simd.h call a law's hooks through it (LAW_CALL,
 * LAW_PROP) without naming any law. One kernel per law and feature set: the loops are always
 * inlined into small functions with constant law and feature arguments, so each compiled loop has
 * no branch on them; the plan picks one function pointer once (vl_peri_kernel_select). Families
 * are directed CSR: a node's force comes from its own bonds only, so the node loop runs in
 * parallel without atomics. */

#include "bond_law.h"
#include "bondlaw_fast.h" /* VL_BOND_LAWS_FAST */
#include "fused.h"
#include "pressure.h"
#include "velum/peri.h"

#include <math.h>
#include <sched.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#define ALWAYS_INLINE static inline __attribute__((always_inline))
#define VB 8 /* nodes per regular block: the lanes of one 512-bit vector of doubles */

/* ---------------------------------------------------------------- the laws' hooks */

/* The laws with kernels, numbered in VL_BOND_LAWS_FAST's order (the tables' law index). */
#define LAW_ID_(nm, u) LAW_##nm,
enum { VL_BOND_LAWS_FAST(LAW_ID_, _) N_LAWS };
#undef LAW_ID_
/* A law constant of the law `law` in scope (its file's enum: feature, lazy_break, ...), which
 * folds to a constant where law is one. */
#define LAW_PROP_(nm, prop) | (law == LAW_##nm ? nm##_##prop : 0)
#define LAW_PROP(prop) (0 VL_BOND_LAWS_FAST(LAW_PROP_, prop))
/* The value of hook NAME_hook(...) of the law in scope (every law defines every hook). */
#define SLAW_CALL_(nm, hook, ...) law == LAW_##nm ? nm##_##hook(__VA_ARGS__) :
#define SLAW_CALL(hook, ...) (VL_BOND_LAWS_FAST(SLAW_CALL_, hook, __VA_ARGS__) 0)
/* The same for the lanes' hooks ISA(NAME_hook) of the instruction set being compiled. */
#define LAW_CALL_(nm, hook, ...) law == LAW_##nm ? ISA(nm##_##hook)(__VA_ARGS__) :
#define LAW_CALL(hook, ...) (VL_BOND_LAWS_FAST(LAW_CALL_, hook, __VA_ARGS__) 0)
#define LAW_DO_(nm, hook, ...) else if (law == LAW_##nm) ISA(nm##_##hook)(__VA_ARGS__);
#define LAW_DO(hook, ...)                                                                       \
    do {                                                                                        \
        if (0) {                                                                                \
        }                                                                                       \
        VL_BOND_LAWS_FAST(LAW_DO_, hook, __VA_ARGS__)                                           \
    } while (0)
#define SLAW_DO_(nm, hook, ...) else if (law == LAW_##nm) nm##_##hook(__VA_ARGS__);
#define SLAW_DO(hook, ...)                                                                      \
    do {                                                                                        \
        if (0) {                                                                                \
        }                                                                                       \
        VL_BOND_LAWS_FAST(SLAW_DO_, hook, __VA_ARGS__)                                          \
    } while (0)

/* Coefficients of one kernel call (fill_coef, then the law's coef hook for its own). */
struct coef {
    double hh, c, s0, c_inf, c_1, f_y0, H, alpha, theta0;
    double E, G; /* SLS step: d_new = E d + G (s_new - s_old) (physics.md 5.3) */
    double brk2; /* elastic blocks: a lane whose |eta|^2 / |xi|^2 exceeds this may break */
    double yhi, ylo; /* plastic blocks run as elastic: a lane whose |eta|^2 / |xi|^2 leaves
                        [ylo, yhi] may yield (or break) */
    double lc[VL_PERI_LAW_COEFS]; /* the plan's law_coef, for a law's own coefficients */
};

/* One bond of node_force's loop, for a law's node_bond hook: the plan, the nodes i -> j, the
 * bond's CSR index k and history index h, A_j, beta and 1 / |xi| (as loaded), its stretch s (the
 * thermal stretch tt already taken off; tt 0 without heat), w = h^2 A_i A_j beta and
 * half = 0.5 w |xi| (the energy share of one directed bond). */
struct sbond {
    const struct vl_peri_plan *p;
    size_t i, j, k, h;
    double aj, beta, il;
    double s, tt, w, half;
};
/* Bond b's energy weight 0.5 A_j beta |xi| in the node loop's order: its energy term is
 * SB_EW(b) psi. */
#define SB_EW(b) (0.5 * (b)->aj * (b)->beta / (b)->il)

/* The laws' node-loop sections (and their constants) */
#define VL_BONDS_SCALAR
#include "bondlaw_fast_files.h"
#undef VL_BONDS_SCALAR

/* ---------------------------------------------------------------- the node loop */

/* Forces and history of node i's bonds (any family); sets f_i and returns its dissipation. The
 * history of its k-th bond (k from 0) is at hb + hs k (vl_peri_history_map). With en it also
 * sets *eout to the stored energy of the bonds left intact after the call (the history updated),
 * node_energy()'s value bitwise (the same expressions in the same order). */
ALWAYS_INLINE double node_force(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                const struct coef *cf, size_t i, size_t hb, size_t hs,
                                const int frac, const int law, const int therm, const int en,
                                double *eout)
{
    const int32_t *restrict nbr = p->nbr;
    const double *restrict cil = p->class_inv_len;
    const float *restrict cbeta = p->class_beta;
    const double *restrict area = p->area;
    const double *restrict theta = p->theta;
    const double *restrict y = st->y;
    uint8_t *restrict alive = st->alive;
    double *h0_, *h1_; /* the law's history arrays and per-node data */
    const double *q_;
    SLAW_DO(arrays, st, &h0_, &h1_, &q_);
    double *restrict h0 = h0_;
    double *restrict h1 = h1_;
    const double *restrict q = q_;
    const double yx = y[3 * i];
    const double yy = y[3 * i + 1];
    const double yz = y[3 * i + 2];
    const double wi = cf->hh * area[i];
    double fx = 0.0;
    double fy = 0.0;
    double fz = 0.0;
    double di = 0.0;
    double ei = 0.0;
    const size_t k0 = p->off[i];
    for (size_t k = k0; k < p->off[i + 1]; k++) {
        if (frac && !alive[k])
            continue;
        const size_t h = hb + hs * (k - k0); /* history index */
        const size_t j = (size_t)nbr[k];
        const double ex = y[3 * j] - yx;
        const double ey = y[3 * j + 1] - yy;
        const double ez = y[3 * j + 2] - yz;
        const double r = sqrt(ex * ex + ey * ey + ez * ez);
        const size_t cl = vl_peri_bond_class(p, k);
        double s = r * cil[cl] - 1.0;
        double tt = 0.0;
        if (therm) {
            tt = cf->alpha * (0.5 * (theta[i] + theta[j]) - cf->theta0);
            s -= tt;
        }
        const double w = wi * area[j] * (double)cbeta[cl];
        /* half the pair energy belongs to this directed bond: 0.5 w |xi| psi */
        const double half = 0.5 * w / cil[cl];
        const struct sbond b = {p, i, j, k, h, area[j], (double)cbeta[cl], cil[cl], s, tt, w, half};
        int broke = 0;
        const double fs =
            SLAW_CALL(node_bond, cf, &b, h0, h1, q, frac, therm, en, &di, &ei, &broke);
        if (broke) { /* broken for good: the law added its stored energy to di */
            alive[k] = 0;
            continue;
        }
        const double g = w * fs / r;
        fx += g * ex;
        fy += g * ey;
        fz += g * ez;
    }
    st->f[3 * i] = fx;
    st->f[3 * i + 1] = fy;
    st->f[3 * i + 2] = fz;
    if (en)
        *eout = cf->hh * area[i] * ei;
    return di;
}

/* Stored energy of node i's bonds: hh A_i sum_j 0.5 A_j beta |xi| psi. */
ALWAYS_INLINE double node_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                                 const struct coef *cf, size_t i, size_t hb, size_t hs,
                                 const int frac, const int law, const int therm)
{
    const double *yi = &st->y[3 * i];
    double *h0, *h1;
    const double *q;
    SLAW_DO(arrays, st, &h0, &h1, &q);
    (void)h1;
    (void)q;
    double ei = 0.0;
    const size_t k0 = p->off[i];
    for (size_t k = k0; k < p->off[i + 1]; k++) {
        if (frac && !st->alive[k])
            continue;
        const size_t h = hb + hs * (k - k0); /* history index */
        const size_t j = (size_t)p->nbr[k];
        const double ex = st->y[3 * j] - yi[0];
        const double ey = st->y[3 * j + 1] - yi[1];
        const double ez = st->y[3 * j + 2] - yi[2];
        const double il = vl_peri_bond_inv_len(p, k);
        double s = sqrt(ex * ex + ey * ey + ez * ez) * il - 1.0;
        if (therm)
            s -= cf->alpha * (0.5 * (p->theta[i] + p->theta[j]) - cf->theta0);
        const double psi = SLAW_CALL(psi, cf, h0, h, s);
        ei += 0.5 * p->area[j] * vl_peri_bond_beta(p, k) / il * psi;
    }
    return cf->hh * p->area[i] * ei;
}

/* Are all m flags set? (64 flags per vector AND, then 8, then one at a time; a block's
 * 8 x 36 flags are four vectors and four words) */
ALWAYS_INLINE int all_set(const uint8_t *a, size_t m)
{
    typedef uint64_t v8u __attribute__((vector_size(8 * sizeof(uint64_t))));
    const uint64_t ones = 0x0101010101010101u;
    v8u vacc = {ones, ones, ones, ones, ones, ones, ones, ones};
    size_t q = 0;
    for (; q + sizeof vacc <= m; q += sizeof vacc) {
        v8u w;
        memcpy(&w, a + q, sizeof w);
        vacc &= w;
    }
    uint64_t acc = ones;
    for (int l = 0; l < 8; l++)
        acc &= vacc[l];
    for (; q + 8 <= m; q += 8) {
        uint64_t w;
        memcpy(&w, a + q, 8);
        acc &= w;
    }
    uint8_t tail = 1;
    for (; q < m; q++)
        tail &= a[q];
    return acc == ones && tail;
}

/* ---------------------------------------------------------------- regular blocks */

/* One family pattern: bond k of a node i of the pattern joins i and i + delta[k], with the
 * same reference data for every such node. The arrays run to K rounded up to VB, the entries
 * past K with delta[0] and zero weights (a single node's bonds VB at a time, see node_vec). */
struct pattern {
    size_t K;          /* bonds */
    ptrdiff_t *delta;  /* K: j - i */
    double *il;        /* K: 1 / |xi| */
    double *w;         /* K: h^2 A_i A_j beta (the node loop's w) */
    double *wc;        /* K: w c (elastic force c s w / |eta|) */
    double *wcil;      /* K: w c / |xi| (elastic force w c (1/|xi| - 1/|eta|) eta) */
    double *il2;       /* K: 1 / |xi|^2 (fracture test on |eta|^2) */
    double *half;      /* K: 0.5 w |xi| (energy share of one directed bond, force loop) */
    double *ew;        /* K: 0.5 A_j beta |xi| (the node loop's energy weight) */
    double *wci, *wc1; /* K: w c_inf, w c_1 (viscoelastic force w (c_inf s + c_1 d) / |eta|) */
    double *hc1;       /* K: half c_1 0.5 (viscous dissipation c_1 d ds_b of one directed bond) */
    double *ewc;       /* K: 0.5 c ew (elastic and plastic: the energy term ewc s^2) */
    double *ewci, *ewc1; /* K: 0.5 c_inf ew, 0.5 c_1 ew (viscoelastic: ewci s^2 + ewc1 d^2) */
    double *pg1, *pg2; /* K, follower pressure only (else NULL): the family's least-squares F
                          as F e1 = sum pg1 eta, F e2 = sum pg2 eta, pg = beta A_j K^-1 xi
                          (pressure.h; K^-1 of the node it was taken from) */
    size_t rep;        /* the node it was taken from */
};

#define MAX_PATTERNS 64 /* patterns per plan: the interior, and rows cut by an edge */

/* Regular-lattice data of a plan: the family patterns and the block map. */
struct vl_peri_fast {
    int np;
    struct pattern pat[MAX_PATTERNS];
    uint8_t *blk;      /* n: 0, or 1 + lane_lo where a block's new nodes begin (see range) */
    uint8_t *pid;      /* n: where blk is not 0, the block's pattern; at a node of no block, 0
                          or 1 + the pattern of its family (its bonds run VB at a time in the
                          lanes, node_vec; elastic law) */
    size_t kw;         /* words of a block's yield summary: 64 bonds a word (plastic) */
    size_t bytes;
    int isa;           /* 2 AVX-512, 1 AVX2, 0 baseline */
};

typedef double v8d __attribute__((vector_size(8 * sizeof(double))));
typedef int64_t v8l __attribute__((vector_size(8 * sizeof(int64_t))));
/* One chunk [lo, hi): returns its dissipation (force kernels) or stored energy (energy kernels);
 * the force-and-energy kernels also set *e to its stored energy. */
typedef double (*chunk_fn)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                           const struct coef *cf, size_t lo, size_t hi, double *e);

/* Vector helpers as macros (functions taking or returning vectors would change the ABI
 * between instruction sets). */
#define vload(a)                                                                                \
    __extension__({                                                                             \
        v8d v_;                                                                                 \
        memcpy(&v_, (a), sizeof v_);                                                            \
        v_;                                                                                     \
    })
#define vstore(a, v)                                                                            \
    do {                                                                                        \
        const v8d vs_ = (v);                                                                    \
        memcpy((a), &vs_, sizeof vs_);                                                          \
    } while (0)
#define vzero() ((v8d){0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0})
#define vzero_l() ((v8l){0, 0, 0, 0, 0, 0, 0, 0})
#define vset1(x)                                                                                \
    __extension__({                                                                             \
        const double s1_ = (x);                                                                 \
        (v8d){s1_, s1_, s1_, s1_, s1_, s1_, s1_, s1_};                                          \
    })
#define vsel(m, a, b) ((v8d)((((v8l)(a)) & (m)) | (((v8l)(b)) & ~(m))))
#define vabs(x) ((v8d)(((v8l)(x)) & (vzero_l() + INT64_MAX)))
#define vany_generic(m)                                                                         \
    __extension__({                                                                             \
        const v8l m_ = (m);                                                                     \
        int a_ = 0;                                                                             \
        for (int l_ = 0; l_ < VB; l_++)                                                         \
            a_ |= m_[l_] != 0;                                                                  \
        a_;                                                                                     \
    })

#define vbits_generic(m)                                                                        \
    __extension__({                                                                             \
        const v8l m_ = (m);                                                                     \
        int b_ = 0;                                                                             \
        for (int l_ = 0; l_ < VB; l_++)                                                         \
            b_ |= (m_[l_] != 0) << l_;                                                          \
        b_;                                                                                     \
    })

#define vmload_generic(a, nv)                                                                   \
    __extension__({                                                                             \
        v8d m_ = vzero();                                                                       \
        for (int l_ = 0; l_ < (nv); l_++)                                                       \
            m_[l_] = (a)[l_];                                                                   \
        m_;                                                                                     \
    })
#define vmstore_generic(a, nv, v)                                                               \
    do {                                                                                        \
        const v8d ms_ = (v);                                                                    \
        for (int l_ = 0; l_ < (nv); l_++)                                                       \
            (a)[l_] = ms_[l_];                                                                  \
    } while (0)

#define vstore_aos_generic(f, x, y, z)                                                          \
    do {                                                                                        \
        for (int l_ = 0; l_ < VB; l_++) {                                                       \
            (f)[3 * l_] = (x)[l_];                                                              \
            (f)[3 * l_ + 1] = (y)[l_];                                                          \
            (f)[3 * l_ + 2] = (z)[l_];                                                          \
        }                                                                                       \
    } while (0)

#define vgather_generic(x, idx)                                                                 \
    __extension__({                                                                             \
        const v8l i_ = (idx);                                                                   \
        v8d g_;                                                                                 \
        for (int l_ = 0; l_ < VB; l_++)                                                         \
            g_[l_] = (x)[i_[l_]];                                                               \
        g_;                                                                                     \
    })

#if defined(__x86_64__) && defined(__GNUC__)
#define VL_PERI_X86 1
#include <immintrin.h>

#pragma GCC push_options
#pragma GCC target("avx512f")
#define ISA(name) name##_avx512
/* lanes x[i + idx[l]] (one vgatherqpd); VNODE: single nodes run their bonds in the lanes */
#define VGATHER(x, idx) ((v8d)_mm512_i64gather_pd((__m512i)(idx), (x), 8))
#define VNODE 1
/* the pressure's six sums in the force loop (32 vector registers hold them) */
#define VPRESS_FUSED 1
/* f[0..24) = x0 y0 z0 x1 y1 z1 ... x7 y7 z7 from the lanes of x, y, z: two two-source permutes
 * per store (the same values as 24 scalar stores) */
#define VSTORE_AOS(f, x, y, z)                                                                  \
    do {                                                                                        \
        const __m512d x_ = (__m512d)(x), y_ = (__m512d)(y), z_ = (__m512d)(z);                 \
        /* each store: x and y in place first (index 8 + l: y's lane l), then z into the gaps */ \
        const __m512d a_ =                                                                      \
            _mm512_permutex2var_pd(x_, _mm512_set_epi64(10, 2, 0, 9, 1, 0, 8, 0), y_);          \
        const __m512d b_ =                                                                      \
            _mm512_permutex2var_pd(x_, _mm512_set_epi64(5, 0, 12, 4, 0, 11, 3, 0), y_);         \
        const __m512d c_ =                                                                      \
            _mm512_permutex2var_pd(x_, _mm512_set_epi64(0, 15, 7, 0, 14, 6, 0, 13), y_);        \
        _mm512_storeu_pd((f),                                                                   \
            _mm512_permutex2var_pd(a_, _mm512_set_epi64(7, 6, 9, 4, 3, 8, 1, 0), z_));          \
        _mm512_storeu_pd((f) + 8,                                                               \
            _mm512_permutex2var_pd(b_, _mm512_set_epi64(7, 12, 5, 4, 11, 2, 1, 10), z_));       \
        _mm512_storeu_pd((f) + 16,                                                              \
            _mm512_permutex2var_pd(c_, _mm512_set_epi64(15, 6, 5, 14, 3, 2, 13, 0), z_));       \
    } while (0)
/* the first nv lanes of a[0..VB) loaded (the rest 0), stored (the rest of a untouched) */
#define VMLOAD(a, nv) ((v8d)_mm512_maskz_loadu_pd((__mmask8)((1u << (nv)) - 1u), (a)))
#define VMSTORE(a, nv, v)                                                                       \
    _mm512_mask_storeu_pd((a), (__mmask8)((1u << (nv)) - 1u), (__m512d)(v))
/* is any lane of a mask set? (one vptestmq) */
#define VANY(m) (_mm512_test_epi64_mask((__m512i)(m), (__m512i)(m)) != 0)
/* the lanes of a mask as the bits of an int (lane l: bit l) */
#define VBITS(m) ((int)_mm512_test_epi64_mask((__m512i)(m), (__m512i)(m)))
#define VSQRT(x) ((v8d)_mm512_sqrt_pd((__m512d)(x)))
#define VFMA(a, b, c) ((v8d)_mm512_fmadd_pd((__m512d)(a), (__m512d)(b), (__m512d)(c)))
#define VFMS(a, b, c) ((v8d)_mm512_fmsub_pd((__m512d)(a), (__m512d)(b), (__m512d)(c)))
#define VFNMA(a, b, c) ((v8d)_mm512_fnmadd_pd((__m512d)(a), (__m512d)(b), (__m512d)(c)))
#define VMAX(a, b) ((v8d)_mm512_max_pd((__m512d)(a), (__m512d)(b)))
/* 1/sqrt without a division: the 14-bit estimate y0 (relative error e0 <= 2^-14) and one
 * third-order step y0 (1 + e/2 + 3e^2/8 + 5e^3/16), e = 1 - x y0^2 (the series of (1 - e)^(-1/2)
 * cut after e^3: relative error 35/128 e^4 <= 6e-17 with |e| <= 1.3e-4, so about an ulp from
 * rounding alone), six operations where two Newton steps take seven */
#define VRSQRT_INV(x)                                                                           \
    __extension__({                                                                             \
        const v8d x_ = (x);                                                                     \
        const v8d y_ = (v8d)_mm512_rsqrt14_pd((__m512d)x_);                                     \
        const v8d e_ = VFNMA(x_ * y_, y_, vset1(1.0));                                          \
        const v8d p_ = VFMA(VFMA(e_, vset1(0.3125), vset1(0.375)), e_, vset1(0.5));             \
        VFMA(y_, p_ * e_, y_);                                                                  \
    })
#define VRSQRT(x, r_, ir_)                                                                      \
    do {                                                                                        \
        (ir_) = VRSQRT_INV(x);                                                                  \
        (r_) = (x) * (ir_);                                                                     \
    } while (0)
/* |eta| for the elastic stored energy: |eta|^2 times the force's 1/|eta| (the same instructions
 * on the same |eta|^2, so the compiler shares them with the force; about an ulp from the
 * correctly rounded root, whose vsqrtpd made a sample step 30% dearer than a plain one) */
#define VNORM(x) ((x) * VRSQRT_INV(x))
#include "bonds_simd.h" /* undefines the parameters above */
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx2")
#define ISA(name) name##_avx2
#define VSQRT(x)                                                                                \
    __extension__({                                                                             \
        v8d x_ = (x);                                                                           \
        __m256d h_[2];                                                                          \
        memcpy(h_, &x_, sizeof x_);                                                             \
        h_[0] = _mm256_sqrt_pd(h_[0]);                                                          \
        h_[1] = _mm256_sqrt_pd(h_[1]);                                                          \
        memcpy(&x_, h_, sizeof x_);                                                             \
        x_;                                                                                     \
    })
#include "bonds_generic.h" /* the rest of the parameters, then bonds_simd.h */
#pragma GCC pop_options

#define VSQRT(x)                                                                                \
    __extension__({                                                                             \
        v8d x_ = (x);                                                                           \
        __m128d h_[4];                                                                          \
        memcpy(h_, &x_, sizeof x_);                                                             \
        for (int q_ = 0; q_ < 4; q_++)                                                          \
            h_[q_] = _mm_sqrt_pd(h_[q_]);                                                       \
        memcpy(&x_, h_, sizeof x_);                                                             \
        x_;                                                                                     \
    })
#else
#define VSQRT(x)                                                                                \
    __extension__({                                                                             \
        v8d x_ = (x);                                                                           \
        for (int q_ = 0; q_ < VB; q_++)                                                         \
            x_[q_] = sqrt(x_[q_]);                                                              \
        x_;                                                                                     \
    })
#endif
#define ISA(name) name##_base
#include "bonds_generic.h" /* the rest of the parameters, then bonds_simd.h */

/* The instruction set this machine runs. AVX2 and the baseline do the same arithmetic (no fused
 * multiply-add, correctly rounded sqrt and division), so they give bitwise the same result;
 * AVX-512 fuses multiply-adds and refines vrsqrt14pd, about an ulp from them per bond. */
static int isa_level(void)
{
#ifdef VL_PERI_X86
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f"))
        return 2;
    if (__builtin_cpu_supports("avx2"))
        return 1;
#endif
    return 0;
}

static void pattern_free(struct pattern *pt)
{
    free(pt->delta);
    free(pt->il);
    free(pt->w);
    free(pt->wc);
    free(pt->wcil);
    free(pt->il2);
    free(pt->half);
    free(pt->ew);
    free(pt->wci);
    free(pt->wc1);
    free(pt->hc1);
    free(pt->ewc);
    free(pt->ewci);
    free(pt->ewc1);
    free(pt->pg1);
    free(pt->pg2);
}

void vl_peri_fast_free(struct vl_peri_fast *fs)
{
    if (fs == NULL)
        return;
    for (int q = 0; q < fs->np; q++)
        pattern_free(&fs->pat[q]);
    free(fs->blk);
    free(fs->pid);
    free(fs);
}

size_t vl_peri_fast_bytes(const struct vl_peri_fast *fs)
{
    return fs != NULL ? fs->bytes : 0;
}

/* Does node i have exactly the family of node r shifted by i - r? */
static int same_family(const struct vl_peri_plan *p, size_t r, size_t i)
{
    size_t K = p->off[r + 1] - p->off[r];
    if (p->off[i + 1] - p->off[i] != K)
        return 0;
    const size_t a = p->off[r];
    const size_t b = p->off[i];
    for (size_t k = 0; k < K; k++) {
        if ((int64_t)p->nbr[b + k] - (int64_t)i != (int64_t)p->nbr[a + k] - (int64_t)r ||
            vl_peri_bond_class(p, b + k) != vl_peri_bond_class(p, a + k))
            return 0;
    }
    return 1;
}

/* The pressure coefficients of node r's pattern: F = A K^-1 with A = sum w eta (x) xi is
 * F e1 = sum w (K^-1 xi)_x eta, F e2 = sum w (K^-1 xi)_y eta (w = beta A_j). */
static int pattern_pressure(const struct vl_peri_plan *p, size_t r, struct pattern *pt)
{
    const size_t Kp = (pt->K + VB - 1) / VB * VB;
    pt->pg1 = vl_calloc(Kp, sizeof *pt->pg1);
    pt->pg2 = vl_calloc(Kp, sizeof *pt->pg2);
    if (pt->pg1 == NULL || pt->pg2 == NULL)
        return VL_ENOMEM;
    const double *ki = p->Kinv + 3 * r;
    for (size_t k = 0; k < pt->K; k++) {
        const size_t q = p->off[r] + k;
        const size_t j = (size_t)p->nbr[q];
        const double w = vl_peri_bond_beta(p, q) * p->area[j];
        const double xx = p->X[2 * j] - p->X[2 * r];
        const double xy = p->X[2 * j + 1] - p->X[2 * r + 1];
        pt->pg1[k] = w * (ki[0] * xx + ki[1] * xy);
        pt->pg2[k] = w * (ki[1] * xx + ki[2] * xy);
    }
    return VL_OK;
}

/* The pattern of node r's family. */
static int pattern_new(const struct vl_peri_plan *p, size_t r, struct pattern *pt)
{
    const size_t K = p->off[r + 1] - p->off[r];
    const size_t Kp = (K + VB - 1) / VB * VB; /* padded (see struct pattern) */
    memset(pt, 0, sizeof *pt);
    pt->K = K;
    pt->rep = r;
    pt->delta = vl_calloc(Kp, sizeof *pt->delta);
    pt->il = vl_calloc(Kp, sizeof *pt->il);
    pt->w = vl_calloc(Kp, sizeof *pt->w);
    pt->wc = vl_calloc(Kp, sizeof *pt->wc);
    pt->wcil = vl_calloc(Kp, sizeof *pt->wcil);
    pt->il2 = vl_calloc(Kp, sizeof *pt->il2);
    pt->half = vl_calloc(Kp, sizeof *pt->half);
    pt->ew = vl_calloc(Kp, sizeof *pt->ew);
    pt->wci = vl_calloc(Kp, sizeof *pt->wci);
    pt->wc1 = vl_calloc(Kp, sizeof *pt->wc1);
    pt->hc1 = vl_calloc(Kp, sizeof *pt->hc1);
    pt->ewc = vl_calloc(Kp, sizeof *pt->ewc);
    pt->ewci = vl_calloc(Kp, sizeof *pt->ewci);
    pt->ewc1 = vl_calloc(Kp, sizeof *pt->ewc1);
    if (pt->delta == NULL || pt->il == NULL || pt->w == NULL || pt->wc == NULL ||
        pt->wcil == NULL || pt->il2 == NULL || pt->half == NULL || pt->ew == NULL ||
        pt->wci == NULL || pt->wc1 == NULL || pt->hc1 == NULL || pt->ewc == NULL ||
        pt->ewci == NULL || pt->ewc1 == NULL)
        return VL_ENOMEM;
    const double hh = p->thickness * p->thickness;
    for (size_t k = 0; k < K; k++) {
        const size_t q = p->off[r] + k;
        const size_t j = (size_t)p->nbr[q];
        pt->delta[k] = (ptrdiff_t)j - (ptrdiff_t)r;
        const double il = vl_peri_bond_inv_len(p, q);
        const double be = vl_peri_bond_beta(p, q);
        pt->il[k] = il;
        /* the node loop's expressions, in its order (bitwise the same weights) */
        pt->w[k] = hh * p->area[r] * p->area[j] * be;
        pt->wc[k] = pt->w[k] * p->c;
        pt->wcil[k] = pt->wc[k] * pt->il[k];
        pt->il2[k] = pt->il[k] * pt->il[k];
        pt->half[k] = 0.5 * pt->w[k] / il;
        pt->ew[k] = 0.5 * p->area[j] * be / il;
        pt->wci[k] = pt->w[k] * p->c_inf;
        pt->wc1[k] = pt->w[k] * p->c_1;
        pt->hc1[k] = pt->half[k] * p->c_1 * 0.5;
        pt->ewc[k] = 0.5 * p->c * pt->ew[k];
        pt->ewci[k] = 0.5 * p->c_inf * pt->ew[k];
        pt->ewc1[k] = 0.5 * p->c_1 * pt->ew[k];
    }
    for (size_t k = K; k < Kp; k++)
        pt->delta[k] = pt->delta[0]; /* a real neighbour: finite 1/|eta|, zero weight */
    return (p->features & VL_PERI_PRESSURE) ? pattern_pressure(p, r, pt) : VL_OK;
}

/* Bytes of a pattern's arrays. */
static size_t pattern_bytes(const struct pattern *pt)
{
    const size_t nd = 13 + (pt->pg1 != NULL ? 2 : 0);
    return (pt->K + VB - 1) / VB * VB * (sizeof(ptrdiff_t) + nd * sizeof(double));
}

/* The pattern of node r's family in *q: an existing one, else (add) a new one while there is
 * room, else -1. VL_ENOMEM when the new pattern's arrays cannot be had (it is counted in np,
 * so vl_peri_fast_free frees what it got). */
static int pattern_of(const struct vl_peri_plan *p, struct vl_peri_fast *fs, size_t r, int add,
                      size_t *bytes, int *q)
{
    *q = -1;
    for (int t = 0; t < fs->np; t++) {
        if (same_family(p, fs->pat[t].rep, r)) {
            *q = t;
            return VL_OK;
        }
    }
    if (!add || fs->np >= MAX_PATTERNS)
        return VL_OK;
    const int t = fs->np++;
    if (pattern_new(p, r, &fs->pat[t]) != VL_OK)
        return VL_ENOMEM;
    *bytes += pattern_bytes(&fs->pat[t]);
    *q = t;
    return VL_OK;
}

int vl_peri_fast_new(const struct vl_peri_plan *p, struct vl_peri_fast **out)
{
    *out = NULL;
    if (p->n < VB)
        return VL_OK;
    for (size_t i = 1; i < p->n; i++) {
        if (p->area[i] != p->area[0])
            return VL_OK; /* the block weights assume one nodal area */
    }
    struct vl_peri_fast *fs = vl_calloc(1, sizeof *fs);
    uint8_t *reg = vl_calloc(p->n, 1);
    if (fs == NULL || reg == NULL)
        goto nomem;
    fs->blk = vl_calloc(p->n, 1);
    fs->pid = vl_calloc(p->n, 1);
    if (fs->blk == NULL || fs->pid == NULL)
        goto nomem;
    /* patterns: one per lattice row, taken from the row's middle node (the interior family in
     * the interior rows, the cut family of the rows within a horizon of an edge), the same
     * pattern shared by rows with the same family; reg[i] = 1 + the pattern of node i, or 0 */
    size_t bytes = 2 * p->n;
    for (size_t r0 = 0; r0 < p->n;) {
        size_t r1 = r0 + 1;
        while (r1 < p->n && p->X[2 * r1 + 1] == p->X[2 * r0 + 1])
            r1++;
        const size_t rep = r0 + (r1 - r0) / 2;
        int q = -1;
        if (pattern_of(p, fs, rep, p->off[rep + 1] > p->off[rep] && r1 - r0 >= VB, &bytes, &q) !=
            VL_OK)
            goto nomem;
        if (q >= 0) {
            const size_t rp = fs->pat[q].rep;
#pragma omp parallel for schedule(static) num_threads(p->threads)
            for (size_t i = r0; i < r1; i++)
                reg[i] = (uint8_t)(same_family(p, rp, i) ? q + 1 : 0);
        }
        r0 = r1;
    }
    /* blocks: runs of nodes of one pattern inside one chunk, VB at a time; a run's remainder is
     * a block ending at the run's end whose first lanes belong to the block before */
    for (size_t c0 = 0; c0 < p->n; c0 += VL_PERI_CHUNK) {
        size_t c1 = c0 + VL_PERI_CHUNK < p->n ? c0 + VL_PERI_CHUNK : p->n;
        size_t i = c0;
        while (i < c1) {
            if (!reg[i]) {
                i++;
                continue;
            }
            size_t e = i;
            while (e < c1 && reg[e] == reg[i])
                e++;
            size_t a = i;
            while (a + VB <= e) {
                fs->blk[a] = 1;
                fs->pid[a] = (uint8_t)(reg[i] - 1);
                a += VB;
            }
            if (a < e && e - i >= VB) {
                fs->blk[a] = (uint8_t)(1 + VB - (e - a));
                fs->pid[a] = (uint8_t)(reg[i] - 1);
            }
            i = e;
        }
    }
    /* single nodes: a node of no block takes the pattern of its family (a new one while there
     * is room: the bands within a horizon of the left and right edges, whose columns share one
     * family each), so that its bonds run VB at a time (node_vec) */
    memset(reg, 0, p->n);
    for (size_t a = 0; a < p->n; a++) {
        if (fs->blk[a] == 0)
            continue;
        const size_t i0 = a - (size_t)(fs->blk[a] - 1);
        for (size_t q = a; q < i0 + VB; q++)
            reg[q] = 1; /* in a block */
    }
    for (size_t i = 0; i < p->n; i++) {
        if (reg[i] || p->off[i + 1] == p->off[i])
            continue;
        int q = -1;
        if (pattern_of(p, fs, i, 1, &bytes, &q) != VL_OK)
            goto nomem;
        if (q >= 0)
            fs->pid[i] = (uint8_t)(q + 1);
    }
    size_t kmax = 0;
    for (int q = 0; q < fs->np; q++)
        kmax = fs->pat[q].K > kmax ? fs->pat[q].K : kmax;
    fs->kw = (kmax + 63) / 64;
    fs->bytes = bytes;
    fs->isa = isa_level();
    free(reg);
    if (fs->np == 0) {
        vl_peri_fast_free(fs);
        return VL_OK;
    }
    *out = fs;
    return VL_OK;
nomem:
    free(reg);
    vl_peri_fast_free(fs);
    return VL_ENOMEM;
}

void vl_peri_alive_changed(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    if (st->intact == NULL || p->fast == NULL)
        return;
    const uint8_t *blk = p->fast->blk;
#pragma omp parallel for schedule(static) num_threads(p->threads)
    for (size_t a = 0; a < p->n; a++) {
        st->intact[a] = 0;
        if (blk[a] != 0) {
            const size_t K = p->fast->pat[p->fast->pid[a]].K;
            const size_t i0 = a - (size_t)(blk[a] - 1);
            st->intact[a] = (uint8_t)all_set(st->alive + p->off[a], (i0 + VB - a) * K);
        }
    }
}

size_t vl_peri_yield_words(const struct vl_peri_plan *p)
{
    return p->fast != NULL ? p->fast->kw * p->n : 0;
}

void vl_peri_history_map(const struct vl_peri_plan *p, size_t i, size_t *base, size_t *stride)
{
    *base = p->off[i];
    *stride = 1;
    if (p->fast == NULL)
        return;
    const uint8_t *blk = p->fast->blk;
    /* the nearest block start at or before i: i is one of its new nodes, or of no block's */
    for (size_t a = i + 1; a-- > 0 && a + VB > i;) {
        if (blk[a] == 0)
            continue;
        const size_t i0 = a - (size_t)(blk[a] - 1);
        if (i < i0 + VB) {
            *base = p->off[a] + (i - a);
            *stride = i0 + VB - a;
        }
        return;
    }
}

/* ---------------------------------------------------------------- kernels */

static void fill_coef(const struct vl_peri_plan *p, double dt, int law, struct coef *cf)
{
    memset(cf, 0, sizeof *cf);
    cf->hh = p->thickness * p->thickness;
    cf->c = p->c;
    cf->s0 = p->s0;
    cf->c_inf = p->c_inf;
    cf->c_1 = p->c_1;
    cf->f_y0 = p->f_y0;
    cf->H = p->H;
    cf->alpha = p->alpha;
    cf->theta0 = p->theta0;
    /* (1 + s0)^2 less 1e-14 relative: the block test on |eta|^2 / |xi|^2 (rounded twice, and
     * |eta|^2 with fused multiply-adds) then never misses a bond that the node loop's s > s0
     * breaks; the lanes it flags go to the node loop, which decides */
    cf->brk2 = (1.0 + p->s0) * (1.0 + p->s0) * (1.0 - 1e-14);
    for (int q = 0; q < VL_PERI_LAW_COEFS; q++)
        cf->lc[q] = p->law_coef[q];
    SLAW_DO(coef, p, dt, cf); /* the law's own (the SLS step, the plastic limits) */
}

/* The chunk function of a law's kernel for the plan's instruction set (energy as run_chunks). */
static chunk_fn chunk_select(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                             int energy, int frac, int law, int therm)
{
    const int isa = p->fast != NULL ? p->fast->isa : 0;
    /* a law's kernels with press make the follower pressure's F e1 x F e2 where the state asks */
    const int press = st->press_n != NULL && LAW_PROP(press) && !therm && energy != 1;
    const int pe = energy == 2;
#ifdef VL_PERI_X86
    if (isa == 2)
        return press ? ptable_avx512[law][pe][frac] : table_avx512[energy][therm][law][frac];
    if (isa == 1)
        return press ? ptable_avx2[law][pe][frac] : table_avx2[energy][therm][law][frac];
#else
    (void)isa;
#endif
    return press ? ptable_base[law][pe][frac] : table_base[energy][therm][law][frac];
}

/* The chunk results part[0 .. nch) summed in chunk order (returned) and, e not NULL, the
 * chunks' energies part[nch .. 2 nch) to *e: the same sums for any number of threads. */
static double chunk_totals(const double *part, size_t nch, double *e)
{
    double sum = 0.0;
    for (size_t c = 0; c < nch; c++)
        sum += part[c];
    if (e != NULL) {
        double es = 0.0;
        for (size_t c = 0; c < nch; c++)
            es += part[nch + c];
        *e = es;
    }
    return sum;
}

/* Runs one chunk function over every chunk of VL_PERI_CHUNK nodes (threads take whole chunks)
 * and sums the chunk results in chunk order: the same sum for any number of threads. The
 * structure-of-arrays copy of the positions that the blocks read is made first. energy: 0 the
 * forces (returns the dissipation), 1 the stored energy (returns it), 2 the forces and, to *e,
 * the stored energy after them (the value energy = 1 then returns, bitwise), in the same pass. */
static double run_chunks(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                         int energy, int frac, int law, int therm, double *e)
{
    struct coef cf;
    fill_coef(p, dt, law, &cf);
    const size_t n = p->n;
    const size_t nch = (n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK;
    const chunk_fn fn = chunk_select(p, st, energy, frac, law, therm);
    double *part = st->work + 3 * n; /* chunk results, then (energy 2) the chunks' energies */
    /* the copy: unless vl_peri_step's drift has just written it (force kernels only); a law
     * with prev_positions reads it in the node loop too (it becomes the previous positions) */
    const int prev = LAW_PROP(prev_positions);
    const int copy = (p->fast != NULL || (prev && energy != 1)) &&
                     !(energy != 1 && st->work_current);
    double *restrict X = st->work;
    double *restrict Y = st->work + n;
    double *restrict Z = st->work + 2 * n;
    const double *restrict y = st->y;
    struct vl_peri_claims cl; /* the same chunks as the drift's first, then the others' left */
    vl_peri_claims_init(p, &cl);
#pragma omp parallel num_threads(p->threads)
    {
        size_t c1, c0 = vl_peri_thread_chunks(p, &c1);
        if (copy) {
            const size_t i1 = c1 * VL_PERI_CHUNK < n ? c1 * VL_PERI_CHUNK : n;
            for (size_t i = c0 * VL_PERI_CHUNK; i < i1; i++) {
                X[i] = y[3 * i];
                Y[i] = y[3 * i + 1];
                Z[i] = y[3 * i + 2];
            }
#pragma omp barrier /* the chunks read their neighbours' positions */
        }
        for (size_t k = 0, c; (c = vl_peri_claim(&cl, &k)) != VL_PERI_NO_CHUNK;) {
            size_t lo = c * VL_PERI_CHUNK;
            size_t hi = lo + VL_PERI_CHUNK < n ? lo + VL_PERI_CHUNK : n;
            part[c] = fn(p, st, &cf, lo, hi, &part[nch + c]);
        }
    }
    const double sum = chunk_totals(part, nch, energy == 2 ? e : NULL);
    if (prev && energy != 1) {
        /* these positions are the next history step's previous ones: the two buffers trade
         * places, and the next drift (or copy) writes the current positions into the other */
        double *t = st->work;
        st->work = st->y_prev;
        st->y_prev = t;
        st->work_current = 0;
    }
    return sum;
}

static int law_id(const struct vl_peri_bond_law *l);

/* The law of a plan's feature bits: the one whose bit is set, else the registry's default. */
static int law_of(unsigned features)
{
    int law = -1;
#define LAW_OF_(nm, u)                                                                          \
    if (nm##_feature != 0 && (features & (unsigned)nm##_feature))                               \
        law = LAW_##nm;
    VL_BOND_LAWS_FAST(LAW_OF_, _)
#undef LAW_OF_
    if (law >= 0)
        return law;
    size_t n = 0;
    const struct vl_peri_bond_law *const *laws = vl_peri_bond_laws(&n);
    for (size_t k = 0; k < n; k++) {
        if (laws[k]->member == NULL && law_id(laws[k]) >= 0)
            return law_id(laws[k]);
    }
    return 0;
}

/* A law's four kernels, [fracture][thermal] (nm_ft), and their row of the kernel table, named
 * "NAME", "NAME+fracture", "NAME+thermal", "NAME+fracture+thermal". */
#define KERNEL(nm, frac, therm)                                                                 \
    static double k_##nm##_##frac##therm(const struct vl_peri_plan *p, struct vl_peri_state *st, \
                                         double dt, double *energy)                             \
    {                                                                                           \
        return run_chunks(p, st, dt, energy != NULL ? 2 : 0, frac, LAW_##nm, therm, energy);    \
    }
#define KERNELS_(nm, u) KERNEL(nm, 0, 0) KERNEL(nm, 1, 0) KERNEL(nm, 0, 1) KERNEL(nm, 1, 1)
VL_BOND_LAWS_FAST(KERNELS_, _)
#undef KERNELS_
#undef KERNEL

/* The kernel table, indexed by [thermal][law][fracture]. */
#define KROW0_(nm, u) {{k_##nm##_00, #nm}, {k_##nm##_10, #nm "+fracture"}},
#define KROW1_(nm, u) {{k_##nm##_01, #nm "+thermal"}, {k_##nm##_11, #nm "+fracture+thermal"}},
static const struct {
    vl_peri_kernel fn;
    const char *name;
} kernels[2][N_LAWS][2] = {
    {VL_BOND_LAWS_FAST(KROW0_, _)},
    {VL_BOND_LAWS_FAST(KROW1_, _)},
};
#undef KROW0_
#undef KROW1_

int vl_peri_kernel_pressure(const struct vl_peri_plan *p)
{
    if (!(p->features & VL_PERI_PRESSURE))
        return 0;
    for (int law = 0; law < N_LAWS; law++) {
        if (LAW_PROP(press) && (p->kernel == kernels[0][law][0].fn ||
                                p->kernel == kernels[0][law][1].fn))
            return 1;
    }
    return 0;
}

/* ---------------------------------------------------------------- the fused pass (fused.h) */

struct vl_peri_fused {
    vl_peri_kernel kernel; /* the plan's kernel it was made for */
    int law, frac, therm;
    size_t nch;
    size_t *dep;      /* 2 x nch: the first and last chunk whose positions chunk c's kernel reads */
    unsigned *ready;  /* nch: the pass (epoch) whose drift of the chunk is done */
    unsigned epoch;
};

int vl_peri_fused_new(const struct vl_peri_plan *p, struct vl_peri_fused **out)
{
    *out = NULL;
    int law = -1, frac = 0, therm = 0;
    for (int t = 0; t < 2; t++)
        for (int l = 0; l < N_LAWS; l++)
            for (int f = 0; f < 2; f++)
                if (p->kernel == kernels[t][l][f].fn) {
                    law = l;
                    frac = f;
                    therm = t;
                }
    if (law < 0 || p->fast == NULL || LAW_PROP(prev_positions))
        return VL_OK;
    struct vl_peri_fused *fz = calloc(1, sizeof *fz);
    const size_t n = p->n, nch = (n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK;
    if (fz == NULL)
        return VL_ENOMEM;
    fz->dep = malloc(2 * nch * sizeof *fz->dep);
    fz->ready = calloc(nch, sizeof *fz->ready);
    if (fz->dep == NULL || fz->ready == NULL) {
        vl_peri_fused_free(fz);
        return VL_ENOMEM;
    }
    fz->kernel = p->kernel;
    fz->law = law;
    fz->frac = frac;
    fz->therm = therm;
    fz->nch = nch;
    /* the bonds' reach in node numbers, and a block's worth more (a block's lanes may reach the
     * neighbours of its nodes past the chunk's end) */
    size_t reach = 0;
    for (size_t i = 0; i < n; i++) {
        int32_t lo = (int32_t)i, hi = (int32_t)i; /* a min / max loop the compiler vectorizes */
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            lo = p->nbr[k] < lo ? p->nbr[k] : lo;
            hi = p->nbr[k] > hi ? p->nbr[k] : hi;
        }
        const size_t d = (size_t)hi - i > i - (size_t)lo ? (size_t)hi - i : i - (size_t)lo;
        reach = d > reach ? d : reach;
    }
    reach += 2 * VB;
    for (size_t c = 0; c < nch; c++) {
        const size_t lo = c * VL_PERI_CHUNK;
        const size_t hi = lo + VL_PERI_CHUNK < n ? lo + VL_PERI_CHUNK : n;
        fz->dep[2 * c] = (lo > reach ? lo - reach : 0) / VL_PERI_CHUNK;
        fz->dep[2 * c + 1] = (hi - 1 + reach < n ? hi - 1 + reach : n - 1) / VL_PERI_CHUNK;
    }
    *out = fz;
    return VL_OK;
}

int vl_peri_fused_fits(const struct vl_peri_plan *p, const struct vl_peri_fused *fz)
{
    return fz != NULL && p->kernel == fz->kernel && p->fast != NULL;
}

void vl_peri_fused_free(struct vl_peri_fused *fz)
{
    if (fz == NULL)
        return;
    free(fz->dep);
    free(fz->ready);
    free(fz);
}

/* The kernel's order within run [b, e): the chunks whose reach is inside the run first, those
 * that read the previous run's last drifts (done last by its thread) at the end. */
static size_t run_rotation(const struct vl_peri_fused *fz, size_t b, size_t e)
{
    size_t r = 0;
    while (b + r < e && fz->dep[2 * (b + r)] < b)
        r++;
    return r < e - b ? r : 0;
}

/* Until the drift of a chunk in pass ep is done: its thread is drifting it (a claimed drift
 * never waits). A spin, then, where that thread shares this one's core (a loaded machine, a
 * velumd worker), a yield to it. */
static void ready_wait(const unsigned *flag, unsigned ep)
{
    for (unsigned spins = 0; __atomic_load_n(flag, __ATOMIC_ACQUIRE) != ep;) {
        if (++spins >= 4096) {
            sched_yield();
            spins = 0;
        }
    }
}

double vl_peri_fused_pass(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                          double *energy, vl_peri_chunk_pre pre, void *ctx,
                          struct vl_peri_fused *fz)
{
    const int law = fz->law;
    struct coef cf;
    fill_coef(p, dt, law, &cf);
    const size_t n = p->n, nch = fz->nch;
    const chunk_fn fn = chunk_select(p, st, energy != NULL ? 2 : 0, fz->frac, law, fz->therm);
    double *part = st->work + 3 * n;
    const unsigned ep = ++fz->epoch;
    struct vl_peri_claims cd, ck; /* the drifts', then the kernels' (the same runs) */
    vl_peri_claims_init(p, &cd);
    vl_peri_claims_init(p, &ck);
    size_t beg[VL_PERI_CLAIM_RUNS], rot[VL_PERI_CLAIM_RUNS];
    for (size_t r = 0; r < ck.nr; r++) {
        beg[r] = ck.run[r].next;
        rot[r] = run_rotation(fz, beg[r], ck.run[r].end);
    }
#pragma omp parallel num_threads(p->threads)
    {
        for (size_t k = 0, c; (c = vl_peri_claim(&cd, &k)) != VL_PERI_NO_CHUNK;) {
            pre(ctx, c);
            __atomic_store_n(&fz->ready[c], ep, __ATOMIC_RELEASE);
        }
        for (size_t k = 0, q; (q = vl_peri_claim(&ck, &k)) != VL_PERI_NO_CHUNK;) {
            size_t r = ck.nr - 1;
            while (r > 0 && beg[r] > q)
                r--;
            const size_t len = ck.run[r].end - beg[r];
            const size_t c = beg[r] + (q - beg[r] + rot[r]) % len;
            for (size_t d = fz->dep[2 * c]; d <= fz->dep[2 * c + 1]; d++)
                ready_wait(&fz->ready[d], ep);
            const size_t lo = c * VL_PERI_CHUNK;
            const size_t hi = lo + VL_PERI_CHUNK < n ? lo + VL_PERI_CHUNK : n;
            part[c] = fn(p, st, &cf, lo, hi, &part[nch + c]);
        }
    }
    return chunk_totals(part, nch, energy);
}

/* The law with kernels of its own that registry entry l is (its name is its file's), or -1. */
static int law_id(const struct vl_peri_bond_law *l)
{
#define LAW_NAME_(nm, u)                                                                        \
    if (strcmp(l->name, #nm) == 0)                                                              \
        return LAW_##nm;
    VL_BOND_LAWS_FAST(LAW_NAME_, _)
#undef LAW_NAME_
    return -1;
}

vl_peri_kernel vl_peri_law_kernel(const struct vl_peri_bond_law *l, unsigned features,
                                  const char **name)
{
    const int law = law_id(l);
    if (law < 0)
        return NULL;
    const int t = (features & VL_PERI_THERMAL) ? 1 : 0;
    const int f = (features & VL_PERI_FRACTURE) ? 1 : 0;
    if (name != NULL)
        *name = kernels[t][law][f].name;
    return kernels[t][law][f].fn;
}

vl_peri_kernel vl_peri_kernel_select(unsigned features, const char **name)
{
    int t = (features & VL_PERI_THERMAL) ? 1 : 0;
    int f = (features & VL_PERI_FRACTURE) ? 1 : 0;
    int l = law_of(features);
    if (name != NULL)
        *name = kernels[t][l][f].name;
    return kernels[t][l][f].fn;
}

/* ---------------------------------------------------------------- the generic kernel */

/* Node i's bonds under a law that gives its force and energy (bond_law.h), the node loop of
 * node_force with the law's functions: mode 0 the forces (returns the dissipation), 1 the stored
 * energy alone (returns it; nothing written), 2 the forces and, to *eout, the stored energy
 * after them. */
static double generic_node(const struct vl_peri_plan *p, struct vl_peri_state *st, size_t i,
                           double dt, int mode, double *eout)
{
    const struct vl_peri_bond_law *law = p->law;
    const size_t nh = (size_t)law->history;
    const double hh = p->thickness * p->thickness;
    const double *y = st->y;
    const int frac = st->alive != NULL;
    const int therm = (p->features & VL_PERI_THERMAL) != 0;
    double fx = 0.0, fy = 0.0, fz = 0.0, di = 0.0, ei = 0.0;
    for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
        if (frac && !st->alive[k])
            continue;
        const size_t j = (size_t)p->nbr[k];
        const double ex = y[3 * j] - y[3 * i];
        const double ey = y[3 * j + 1] - y[3 * i + 1];
        const double ez = y[3 * j + 2] - y[3 * i + 2];
        const double r = sqrt(ex * ex + ey * ey + ez * ez);
        const double il = vl_peri_bond_inv_len(p, k);
        double s = r * il - 1.0;
        if (therm)
            s -= p->alpha * (0.5 * (p->theta[i] + p->theta[j]) - p->theta0);
        const double ew = 0.5 * p->area[j] * vl_peri_bond_beta(p, k) / il; /* energy weight */
        double *h = nh > 0 ? &st->h[k * nh] : NULL;
        if (mode == 1) {
            ei += ew * law->energy(p, s, h);
            continue;
        }
        if (frac && s > p->s0) { /* broken for good: its stored energy is dissipated */
            st->alive[k] = 0;
            di += hh * p->area[i] * ew * law->energy(p, s, h);
            continue;
        }
        double dd = 0.0;
        const double fs = law->force(p, s, dt, h, &dd);
        di += hh * p->area[i] * ew * dd;
        if (mode == 2)
            ei += ew * law->energy(p, s, h);
        const double g = hh * p->area[i] * p->area[j] * vl_peri_bond_beta(p, k) * fs / r;
        fx += g * ex;
        fy += g * ey;
        fz += g * ez;
    }
    if (mode != 1) {
        st->f[3 * i] = fx;
        st->f[3 * i + 1] = fy;
        st->f[3 * i + 2] = fz;
    }
    *eout = hh * p->area[i] * ei;
    return mode == 1 ? *eout : di;
}

/* Every node in chunks of VL_PERI_CHUNK (threads take whole chunks, the chunk sums added in
 * order: the same result for any number of threads); mode as generic_node. */
static double generic_chunks(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                             int mode, double *e)
{
    const size_t n = p->n;
    const size_t nch = (n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK;
    double *part = st->work + 3 * n;
#pragma omp parallel num_threads(p->threads) /* each thread its chunks */
    for (size_t ce, c = vl_peri_thread_chunks(p, &ce); c < ce; c++) {
        const size_t hi = (c + 1) * VL_PERI_CHUNK < n ? (c + 1) * VL_PERI_CHUNK : n;
        double sum = 0.0, es = 0.0;
        for (size_t i = c * VL_PERI_CHUNK; i < hi; i++) {
            double ei = 0.0;
            sum += generic_node(p, st, i, dt, mode, &ei);
            es += ei;
        }
        part[c] = sum;
        part[nch + c] = es;
    }
    double sum = 0.0, es = 0.0;
    for (size_t c = 0; c < nch; c++) {
        sum += part[c];
        es += part[nch + c];
    }
    if (e != NULL)
        *e = es;
    return sum;
}

double vl_peri_generic_kernel(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                              double *energy)
{
    return generic_chunks(p, st, dt, energy != NULL ? 2 : 0, energy);
}

/* Stored bond energy (history samples): the energy chunk function of the plan's law. It writes
 * only the state's scratch (the position copy and the chunk sums), never the state itself. */
static double bond_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    int law = p->law != NULL ? law_id(p->law) : -1;
    if (law < 0 && p->law != NULL && p->law->force != NULL)
        return generic_chunks(p, (struct vl_peri_state *)st, 0.0, 1, NULL);
    if (law < 0)
        law = law_of(p->features); /* a plan made without the registry (unit tests) */
    int t = (p->features & VL_PERI_THERMAL) ? 1 : 0;
    int f = (p->features & VL_PERI_FRACTURE) ? 1 : 0;
    return run_chunks(p, (struct vl_peri_state *)st, 0.0, 1, f, law, t, NULL);
}

double vl_peri_strain_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    return bond_energy(p, st) + st->contact_energy;
}

void vl_peri_damage(const struct vl_peri_plan *p, const struct vl_peri_state *st, double *out)
{
    for (size_t i = 0; i < p->n; i++) {
        double all = 0.0;
        double intact = 0.0;
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            double w = p->area[p->nbr[k]] * vl_peri_bond_beta(p, k);
            all += w;
            if (st->alive == NULL || st->alive[k])
                intact += w;
        }
        out[i] = all > 0.0 ? 1.0 - intact / all : 0.0;
    }
}

void vl_peri_plastic_field(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                           double *out)
{
    for (size_t i = 0; i < p->n; i++) {
        double all = 0.0;
        double sum = 0.0;
        size_t hb, hs;
        vl_peri_history_map(p, i, &hb, &hs);
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            double w = vl_peri_bond_beta(p, k);
            all += w;
            if (st->s_p != NULL)
                sum += w * st->s_p[hb + hs * (k - p->off[i])];
        }
        out[i] = all > 0.0 ? sum / all : 0.0;
    }
}

double vl_peri_broken_fraction(const struct vl_peri_plan *p, const struct vl_peri_state *st)
{
    if (st->alive == NULL || p->nb == 0)
        return 0.0;
    size_t broken = 0;
    for (size_t k = 0; k < p->nb; k++)
        broken += st->alive[k] ? 0 : 1;
    return (double)broken / (double)p->nb;
}
