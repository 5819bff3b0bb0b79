/* SPDX-License-Identifier: MIT */
/* material/material.c: laminates of registered membrane laws and the relaxed (tension-field)
 * energy (physics.md 1.3 and 2; docs/materials.md).
 *
 * Each layer's law is an entry of the law registry (velum/law.h, one file per law): it adds h W
 * and its analytic first and second derivatives in principal stretches to an accumulator, with
 * the thermal stretch lt = 1 + alpha (theta - theta0) of its layer (physics.md 1.3). A laminate
 * is the sum over its layers (physics.md 1.3d). vl_mat_eval() turns F into principal stretches,
 * classifies the cell taut / wrinkled / slack (physics.md 2.1, 2.3) and returns the relaxed
 * energy, the Piola resultant and the quantities the solver reports.
 *
 * Nothing here allocates or can fail after vl_mat_plan_init(); every output is finite for every
 * input (non-finite or degenerate F gives a slack cell with zero stress). */

#include "velum/material.h"
#include "velum/law.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* A cell whose lateral stretch is within this relative distance of its natural width is taut:
 * there the taut and wrinkled formulas agree to O(1e-12), and a strip held at exactly its natural
 * width (uniaxial tension) must not be reported wrinkled because of a rounding error in l2. */
#define VL_MAT_WIDTH_RTOL 1e-12

/* Relative gap l1 - l2 below which principal directions are arbitrary (physics.md 2.3 step 1). */
#define VL_MAT_EQUAL_RTOL 1e-10

/* Iteration caps of the bracketed scalar solves (bisection alone needs < 64 halvings from any
 * bracket to machine precision, plus the bracket search). */
#define VL_MAT_MAX_ITER 200

static double clamp_stretch(double l)
{
    return l > VL_MAT_MIN_STRETCH ? l : VL_MAT_MIN_STRETCH;
}

double vl_mat_thermal_stretch(const struct vl_layer *L, double theta)
{
    return 1.0 + L->expansion * (theta - L->reference_temperature);
}

void vl_mat_energy(const struct vl_mat_plan *plan, double l1, double l2, double theta,
                   struct vl_mat_w *out)
{
    memset(out, 0, sizeof *out);
    for (int k = 0; k < plan->m.n_layers; k++) {
        const struct vl_layer *L = &plan->m.layers[k];
        plan->law[k]->energy(L, l1, l2, theta, out);
    }
}

/* The registered law of each layer, its own parameters and the data every layer has. */
static int plan_layer(struct vl_mat_plan *plan, int k, struct vl_error *err)
{
    const struct vl_layer *L = &plan->m.layers[k];
    const struct vl_law_def *law = vl_law_get(L->law);
    if (law == NULL)
        return VL_FAIL(err, VL_EINTERNAL, "material: layer %d has no registered law (%d)", k,
                       (int)L->law);
    if (!law->check(L) || !vl_law_pos(L->thickness) || !isfinite(L->expansion) ||
        !isfinite(L->reference_temperature) || !isfinite(L->density) || L->density < 0.0)
        return VL_FAIL(err, VL_EINTERNAL, "material: layer %d has invalid parameters", k);
    plan->law[k] = law;
    plan->h_total += L->thickness;
    plan->rho_h += L->density * L->thickness;
    plan->modulus_h += law->modulus_h(L);
    return VL_OK;
}

int vl_mat_plan_init(struct vl_mat_plan *plan, const struct vl_mem_material *m,
                     struct vl_error *err)
{
    memset(plan, 0, sizeof *plan);
    if (m->n_layers < 1 || m->n_layers > VL_MAX_LAYERS)
        return VL_FAIL(err, VL_EINTERNAL, "material: %d layers (1..%d allowed)", m->n_layers,
                       VL_MAX_LAYERS);
    if (m->law != VL_LAW_LAMINATE && (m->n_layers != 1 || m->layers[0].law != m->law))
        return VL_FAIL(err, VL_EINTERNAL,
                       "material: single-layer law %d must have exactly one layer of that law",
                       (int)m->law);
    plan->m = *m;
    plan->wrinkling = m->wrinkling ? 1 : 0;
    for (int k = 0; k < m->n_layers; k++) {
        int rc = plan_layer(plan, k, err);
        if (rc != VL_OK)
            return rc;
    }
    if (!vl_law_pos(plan->modulus_h))
        return VL_FAIL(err, VL_EINTERNAL, "material: non-positive small-strain modulus");
    const struct vl_law_def *one = plan->law[0];
    plan->closed_form_width = m->n_layers == 1 && one->width != NULL &&
                              (one->has_width == NULL || one->has_width(&m->layers[0]));
    return VL_OK;
}

/* Stress-free (slack) stretch of the laminate. For one layer it is lt. A laminate carries no
 * uniaxial tension exactly where it is stress free (W1 = W2 = 0); by isotropy that state is
 * equibiaxial, so the uniaxial-tension root W1(l1, w(l1)) = 0 is the root of the equibiaxial
 * tension g(l) = W1(l, l), which is increasing (g' = W11 + W12 > 0) and changes sign between the
 * smallest and largest layer lt. Solved by Newton kept inside the bracket (bisection fallback). */
double vl_mat_slack_stretch(const struct vl_mat_plan *plan, double theta)
{
    if (plan->m.n_layers == 1)
        return vl_law_lt(&plan->m.layers[0], theta);
    double lo = INFINITY;
    double hi = 0.0;
    double x = 0.0;
    double qsum = 0.0;
    for (int k = 0; k < plan->m.n_layers; k++) {
        const struct vl_layer *L = &plan->m.layers[k];
        double lt = vl_law_lt(L, theta);
        double q = plan->law[k]->modulus_h(L);
        lo = fmin(lo, lt);
        hi = fmax(hi, lt);
        x += q * lt;
        qsum += q;
    }
    if (!(hi > lo))
        return lo;
    x = qsum > 0.0 ? x / qsum : 0.5 * (lo + hi); /* stiffness-weighted first guess */
    if (!(x > lo && x < hi))
        x = 0.5 * (lo + hi);
    for (int it = 0; it < VL_MAT_MAX_ITER; it++) {
        struct vl_mat_w w;
        vl_mat_energy(plan, x, x, theta, &w);
        double g = w.W1;
        if (g == 0.0)
            return x;
        if (g < 0.0)
            lo = x;
        else
            hi = x;
        double dg = w.W11 + w.W12;
        double xn = x - g / dg;
        if (!(dg > 0.0) || !(xn > lo && xn < hi))
            xn = 0.5 * (lo + hi);
        if (fabs(xn - x) <= 4.0 * DBL_EPSILON * x || hi - lo <= 4.0 * DBL_EPSILON * hi)
            return xn;
        x = xn;
    }
    return x;
}

/* Stiffness-weighted mean thermal stretch of the layers (a first guess only). */
static double mean_lt(const struct vl_mat_plan *plan, double theta)
{
    double x = 0.0;
    double q = 0.0;
    for (int k = 0; k < plan->m.n_layers; k++) {
        const struct vl_layer *L = &plan->m.layers[k];
        double qk = fabs(plan->law[k]->modulus_h(L));
        x += qk * vl_law_lt(L, theta);
        q += qk;
    }
    return q > 0.0 ? x / q : 1.0;
}

/* G(q) = W2(l1, sqrt q) / sqrt q, the lateral second Piola resultant at l2^2 = q, and dG/dq. */
static void lateral_stress(const struct vl_mat_plan *plan, double l1, double q, double theta,
                           struct vl_mat_w *e, double *G, double *dG)
{
    double b = sqrt(q);
    vl_mat_energy(plan, l1, b, theta, e);
    *G = e->W2 / b;
    *dG = (e->W22 * b - e->W2) / (2.0 * q * b);
}

/* Natural width and slack test in one: returns w(l1) and sets *slack when l1 is at or below the
 * slack stretch (then w = 0). w = 0 with *slack == 0 means no positive width exists: the lateral
 * stress is tensile at every l2 in (0, l1], so every l2 > 0 is taut. When ew is not NULL and the
 * width came from the Newton solve, *ew is the energy at (l1, w) and *have_ew is set.
 *
 * Laminates (and Mooney-Rivlin with a negative constant) solve G(q) = 0 for q = l2^2 in
 * (0, l1^2], G = W2(l1, l2)/l2 the lateral second Piola resultant. G increases with q for every
 * law here (SVK: linear in q; neo-Hookean, Mooney-Rivlin: increasing and concave), so the root is
 * unique and G(l1^2) = W1(l1, l1)/l1 > 0 exactly when l1 is above the slack stretch (see
 * vl_mat_slack_stretch). A lower end with G < 0 is found by quartering q from the warm start;
 * Newton steps are kept inside the bracket and replaced by bisection (geometric while the
 * bracket is wide) whenever they leave it or dG/dq <= 0, so the solve converges for any stiffness
 * contrast and stretch and never produces NaN. */
static double natural_width_ex(const struct vl_mat_plan *plan, double l1, double theta,
                               double *guess, int *slack, struct vl_mat_w *ew, int *have_ew)
{
    *slack = 0;
    if (have_ew != NULL)
        *have_ew = 0;
    if (!(l1 > 0.0) || !isfinite(l1)) {
        *slack = 1;
        return 0.0;
    }
    if (plan->closed_form_width) {
        const struct vl_layer *L = &plan->m.layers[0];
        double lt = vl_law_lt(L, theta);
        if (l1 <= lt) {
            *slack = 1;
            return 0.0;
        }
        double w = plan->law[0]->width(L, l1, lt);
        if (guess != NULL && w > 0.0)
            *guess = w;
        return w;
    }
    struct vl_mat_w e;
    vl_mat_energy(plan, l1, l1, theta, &e);
    if (!(e.W2 > 0.0)) {
        *slack = 1;
        return 0.0;
    }
    double qhi = l1 * l1;
    double qlo = 0.0;
    double b0 = (guess != NULL && *guess > 0.0 && *guess < l1) ? *guess : 0.0;
    if (b0 == 0.0) {
        /* first guess: the incompressible width lt^3/2 l1^-1/2 at the stiffness-weighted lt */
        double lt = mean_lt(plan, theta);
        b0 = lt * sqrt(lt / l1);
        if (!(b0 > 0.0 && b0 < l1))
            b0 = 0.5 * l1;
    }
    double x = b0 * b0; /* current iterate; ex, G, dG are the values there */
    double G;
    double dG;
    struct vl_mat_w ex;
    lateral_stress(plan, l1, x, theta, &ex, &G, &dG);
    if (G > 0.0 || !isfinite(G)) {
        /* warm start above the root: quarter q until G <= 0, keep the smallest positive point
         * (nearest the root) as the Newton start */
        qhi = x;
        double qmin = 1e-24 * l1 * l1; /* l2 = 1e-12 l1 */
        double q = x;
        for (;;) {
            q *= 0.25;
            if (q < qmin)
                return 0.0; /* tensile down to l2 -> 0: no positive width */
            double Gq;
            double dGq;
            lateral_stress(plan, l1, q, theta, &e, &Gq, &dGq);
            if (Gq <= 0.0) {
                qlo = q;
                if (Gq == 0.0 || !isfinite(G)) {
                    x = q;
                    ex = e;
                    G = Gq;
                    dG = dGq;
                }
                break;
            }
            qhi = q;
            x = q;
            ex = e;
            G = Gq;
            dG = dGq;
        }
    } else {
        qlo = x;
    }
    for (int it = 0; it < VL_MAT_MAX_ITER && G != 0.0; it++) {
        double xn = 0.0;
        int newton = dG > 0.0 && isfinite(G);
        if (newton) {
            double step = G / dG;
            if (fabs(step) <= 4.0 * DBL_EPSILON * x)
                break; /* converged: x is the root to rounding */
            xn = x - step;
            newton = xn > qlo && xn < qhi;
        }
        if (!newton)
            xn = qhi > 4.0 * qlo ? sqrt(qlo * qhi) : 0.5 * (qlo + qhi);
        lateral_stress(plan, l1, xn, theta, &ex, &G, &dG);
        x = xn;
        if (G < 0.0)
            qlo = xn;
        else if (G > 0.0 || !isfinite(G))
            qhi = xn;
        if (qhi - qlo <= 4.0 * DBL_EPSILON * qhi)
            break;
    }
    if (!isfinite(G) || !(x > 0.0 && x <= l1 * l1)) {
        x = 0.5 * (qlo + qhi);
        lateral_stress(plan, l1, x, theta, &ex, &G, &dG);
    }
    e = ex;
    double w = sqrt(x);
    if (guess != NULL)
        *guess = w;
    if (ew != NULL) {
        *ew = e;
        *have_ew = 1;
    }
    return w;
}

static double natural_width(const struct vl_mat_plan *plan, double l1, double theta,
                            double *guess, int *slack)
{
    return natural_width_ex(plan, l1, theta, guess, slack, NULL, NULL);
}

double vl_mat_natural_width(const struct vl_mat_plan *plan, double l1, double theta,
                            double *guess)
{
    int slack;
    return natural_width(plan, l1, theta, guess, &slack);
}

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void zero_eval(struct vl_mat_eval *out)
{
    memset(out, 0, sizeof *out);
    out->state = VL_SLACK;
}

/* Spectral bound of the tangent of an isotropic membrane energy at (l1, l2) from its principal
 * derivatives: the normal block [[W11, W12], [W12, W22]], the in-plane shear pair
 * (W1 - W2)/(l1 - l2) and (W1 + W2)/(l1 + l2) (limit W11 - W12 as l1 -> l2) and the out-of-plane
 * (geometric) pair W1/l1, W2/l2. */
static double tangent_bound(const struct vl_mat_w *w, double l1, double l2)
{
    double tr = 0.5 * (w->W11 + w->W22);
    double df = 0.5 * (w->W11 - w->W22);
    double k = fabs(tr) + sqrt(df * df + w->W12 * w->W12);
    double shear;
    if (l1 - l2 > 1e-6 * l1)
        shear = fabs(w->W1 - w->W2) / (l1 - l2);
    else
        shear = fmax(fabs(w->W11 - w->W12), fabs(w->W22 - w->W12));
    k = fmax(k, shear);
    k = fmax(k, fabs(w->W1 + w->W2) / (l1 + l2));
    k = fmax(k, fabs(w->W1) / l1);
    k = fmax(k, fabs(w->W2) / l2);
    return k;
}

/* The right Cauchy-Green tensor C = F^T F of one cell and its principal decomposition. */
struct principal {
    double C11, C22, C12;
    double d, disc; /* C11 - C22 and L1 - L2 (L = l^2) */
    double l1, l2;  /* principal stretches, l1 >= l2 */
    double v1[2];   /* reference direction of l1 */
};

/* physics.md 2.3 step 1: C, the principal stretches (l2 from J = |f1 x f2| to keep it accurate)
 * and the direction v1 (largest-component formula, no cancellation). Returns 0 when l1 or J is
 * not finite. */
static int principal_of(const double f1[3], const double f2[3], struct principal *pr)
{
    pr->C11 = dot3(f1, f1);
    pr->C22 = dot3(f2, f2);
    pr->C12 = dot3(f1, f2);
    double n[3] = {f1[1] * f2[2] - f1[2] * f2[1], f1[2] * f2[0] - f1[0] * f2[2],
                   f1[0] * f2[1] - f1[1] * f2[0]};
    double J = sqrt(dot3(n, n));
    double d = pr->C11 - pr->C22;
    double disc = sqrt(d * d + 4.0 * pr->C12 * pr->C12);
    double L1 = 0.5 * (pr->C11 + pr->C22 + disc);
    double l1 = sqrt(L1);
    double l2 = l1 > 0.0 ? J / l1 : 0.0;
    if (l2 > l1)
        l2 = l1;
    pr->d = d;
    pr->disc = disc;
    pr->l1 = l1;
    pr->l2 = l2;
    pr->v1[0] = 1.0;
    pr->v1[1] = 0.0;
    if (!isfinite(l1) || !isfinite(J))
        return 0;
    if (l1 - l2 > VL_MAT_EQUAL_RTOL * l1) {
        double a;
        double b;
        if (d >= 0.0) {
            a = d + disc;
            b = 2.0 * pr->C12;
        } else {
            a = 2.0 * pr->C12;
            b = -d + disc;
        }
        double nv = hypot(a, b);
        if (nv > 0.0) {
            pr->v1[0] = a / nv;
            pr->v1[1] = b / nv;
        }
    }
    return 1;
}

/* The relaxed state of a cell that carries stress: the second Piola resultant S, the principal
 * tensions t1 >= t2 of the relaxed surface, the tangent bound K and the energy W. */
struct relaxed {
    double S11, S22, S12;
    double t1, t2;
    double K, W;
};

/* Wrinkled: W_r = W(l1, w), P = W1(l1, w) u1 (x) v1 = F S with S = (W1/l1) v1 v1. e is the
 * energy at (l1, w). */
static void relax_wrinkled(const struct principal *pr, double w, const struct vl_mat_w *e,
                           struct relaxed *r, double *s_max)
{
    double l1 = pr->l1;
    double s = e->W1 / l1;
    *s_max = fabs(s);
    r->W = e->W;
    r->S11 = s * pr->v1[0] * pr->v1[0];
    r->S22 = s * pr->v1[1] * pr->v1[1];
    r->S12 = s * pr->v1[0] * pr->v1[1];
    r->t1 = e->W1 / w; /* Cauchy tension of the relaxed surface: J = l1 w (contract 4) */
    r->t2 = 0.0;
    /* relaxed tangent: W_r'' = W11 - W12^2/W22 (w' = -W12/W22), shear N/(l1 - l2), geometric
     * N/l1 */
    double wrr = e->W22 > 0.0 ? e->W11 - e->W12 * e->W12 / e->W22 : e->W11;
    r->K = fmax(fabs(wrr), fabs(e->W1) / l1);
    if (l1 - pr->l2 > 0.0)
        r->K = fmax(r->K, fabs(e->W1) / (l1 - pr->l2));
}

/* Taut: S = (W1/l1) v1 v1 + (W2/l2) v2 v2 in the invariant form
 * S = (s1 + s2)/2 I + (s1 - s2)/(2 disc) (2 C - tr C I), continuous at l1 == l2. */
static void relax_taut(const struct vl_mat_plan *plan, const struct principal *pr, double theta,
                       struct relaxed *r, double *s_max)
{
    double l1 = pr->l1;
    double l2 = pr->l2;
    double l2g = l2 > VL_MAT_MIN_STRETCH * l1 ? l2 : VL_MAT_MIN_STRETCH * l1; /* guard J -> 0 */
    double a1 = clamp_stretch(l1);
    double a2 = clamp_stretch(l2);
    struct vl_mat_w e;
    vl_mat_energy(plan, a1, a2, theta, &e);
    double s1 = e.W1 / a1;
    double s2 = e.W2 / a2;
    *s_max = fmax(fabs(s1), fabs(s2));
    double m = 0.5 * (s1 + s2);
    r->S11 = m;
    r->S22 = m;
    r->S12 = 0.0;
    if (pr->disc > 0.0) {
        double c = 0.5 * (s1 - s2) / pr->disc;
        r->S11 += c * pr->d;
        r->S22 -= c * pr->d;
        r->S12 = c * 2.0 * pr->C12;
    }
    r->W = e.W;
    r->t1 = e.W1 / fmax(a2, l2g);
    r->t2 = e.W2 / a1;
    if (r->t2 > r->t1) {
        double tmp = r->t1;
        r->t1 = r->t2;
        r->t2 = tmp;
    }
    r->K = tangent_bound(&e, a1, a2);
}

/* P = F S, the outputs, and the finiteness guard: an overflow of an incompressible law at a
 * collapsed cell is reported as slack with zero stress. */
static void finish_eval(const struct vl_mat_plan *plan, const double f1[3], const double f2[3],
                        const struct relaxed *r, struct vl_mat_eval *out)
{
    for (int i = 0; i < 3; i++) {
        out->P1[i] = f1[i] * r->S11 + f2[i] * r->S12;
        out->P2[i] = f1[i] * r->S12 + f2[i] * r->S22;
    }
    out->W = r->W;
    out->tension[0] = r->t1;
    out->tension[1] = r->t2;
    out->stiffness = fmax(r->K, plan->modulus_h);
    int ok = isfinite(r->W) && isfinite(r->t1) && isfinite(r->t2) && isfinite(out->stiffness) &&
             isfinite(out->width);
    for (int i = 0; i < 3; i++)
        ok = ok && isfinite(out->P1[i]) && isfinite(out->P2[i]);
    if (!ok) {
        double lam0 = out->lam[0];
        double lam1 = out->lam[1];
        zero_eval(out);
        out->lam[0] = lam0;
        out->lam[1] = lam1;
        out->stiffness = plan->modulus_h;
    }
    if (!isfinite(out->s_max))
        out->s_max = out->stiffness;
}

/* Relaxed energy per physics.md 2.3. */
void vl_mat_eval(const struct vl_mat_plan *plan, const double f1[3], const double f2[3],
                 double theta, double *wcache, struct vl_mat_eval *out)
{
    zero_eval(out);
    out->stiffness = plan->modulus_h;
    for (int i = 0; i < 3; i++) {
        if (!isfinite(f1[i]) || !isfinite(f2[i]))
            return;
    }
    if (!isfinite(theta))
        return;
    struct principal pr;
    if (!principal_of(f1, f2, &pr))
        return;
    out->lam[0] = pr.l1;
    out->lam[1] = pr.l2;

    /* 2-3. state: slack, wrinkled, taut */
    int slack = 0;
    int have_ew = 0;
    struct vl_mat_w ew;
    double w = natural_width_ex(plan, pr.l1, theta, wcache, &slack, &ew, &have_ew);
    out->width = slack ? 0.0 : w;
    int state = VL_TAUT;
    if (plan->wrinkling) {
        if (slack)
            state = VL_SLACK;
        else if (pr.l2 < w * (1.0 - VL_MAT_WIDTH_RTOL))
            state = VL_WRINKLED;
    }
    out->state = state;
    if (state == VL_SLACK) {
        /* P = 0; W_r = min W = W(ls, ls), the stress-free state. That is 0 for one layer; a
         * laminate with mismatched thermal stretches stores residual energy there, and using it
         * keeps W_r continuous across the wrinkled/slack boundary. */
        if (plan->m.n_layers > 1) {
            double ls = vl_mat_slack_stretch(plan, theta);
            struct vl_mat_w e;
            vl_mat_energy(plan, ls, ls, theta, &e);
            out->W = isfinite(e.W) ? e.W : 0.0;
        }
        return;
    }
    struct relaxed r;
    if (state == VL_WRINKLED) {
        if (!have_ew)
            vl_mat_energy(plan, pr.l1, w, theta, &ew);
        relax_wrinkled(&pr, w, &ew, &r, &out->s_max);
    } else {
        relax_taut(plan, &pr, theta, &r, &out->s_max);
    }
    finish_eval(plan, f1, f2, &r, out);
}

int vl_mat_taut_init(const struct vl_mat_plan *plan, double theta, struct vl_mat_taut *t)
{
    if (plan->m.n_layers != 1 || plan->law[0]->taut == NULL)
        return 0;
    if (!isfinite(theta))
        return 0;
    const struct vl_layer *L = &plan->m.layers[0];
    double lt = vl_law_lt(L, theta);
    double lt2 = lt * lt;
    t->wrinkling = plan->wrinkling;
    t->lt2 = lt2;
    t->lo2 = 2.0 * lt2 * (1.0 + VL_MAT_FAST_BAND);
    return plan->law[0]->taut(L, theta, t);
}

/* The taut stretches from L1 = l1^2 and J2 = (l1 l2)^2, as vl_mat_eval_force reports them. */
static void taut_stretches(double L1, double J2, double lam[2])
{
    double l1 = sqrt(L1);
    lam[0] = l1;
    lam[1] = sqrt(J2) / l1;
    if (lam[1] > l1)
        lam[1] = l1;
}

void vl_mat_taut_bounds(const struct vl_mat_plan *plan, double L1, double J2, double theta,
                        double *stiffness, double *s_max)
{
    double lam[2];
    taut_stretches(L1, J2, lam);
    double a1 = clamp_stretch(lam[0]);
    double a2 = clamp_stretch(lam[1]);
    struct vl_mat_w e;
    vl_mat_energy(plan, a1, a2, theta, &e);
    *s_max = fmax(fabs(e.W1 / a1), fabs(e.W2 / a2));
    *stiffness = fmax(tangent_bound(&e, a1, a2), plan->modulus_h);
}

void vl_mat_eval_force(const struct vl_mat_plan *plan, const double f1[3], const double f2[3],
                       double theta, double *wcache, int bound, struct vl_mat_eval *out)
{
    struct vl_mat_taut t;
    double L1, J2;
    if (!vl_mat_taut_init(plan, theta, &t) ||
        !vl_mat_taut_eval(&t, f1, f2, out->P1, out->P2, &out->W, &L1, &J2))
        goto general;
    out->state = VL_TAUT;
    taut_stretches(L1, J2, out->lam);
    out->tension[0] = out->tension[1] = 0.0;
    out->width = 0.0;
    out->stiffness = plan->modulus_h;
    out->s_max = 0.0;
    if (bound)
        vl_mat_taut_bounds(plan, L1, J2, theta, &out->stiffness, &out->s_max);
    if (isfinite(out->stiffness) && isfinite(out->s_max))
        return; /* (the closed-form width needs no warm start: wcache is untouched) */
general:
    vl_mat_eval(plan, f1, f2, theta, wcache, out);
    if (!bound) {
        out->stiffness = plan->modulus_h;
        out->s_max = 0.0;
    }
}
