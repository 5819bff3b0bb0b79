/* SPDX-License-Identifier: MIT */
/* reference/membrane_refs.c: closed-form membrane references (physics.md 6, B1, B2, B7, B9) and
 * the Foeppl-Hencky shooting (B6; notes/membrane-anchors.md 2.2).
 *
 * uniaxial      B1: homogeneous strip under dead tractions N on two opposite edges; the
 *               tension field is N / w(lambda) along the load, 0 across (Treloar).
 * equibiaxial   B2: homogeneous equibiaxial stretch; t = W1 / lambda.
 * thermal_slack B9: clamped SVK film or laminate at equibiaxial prestretch, uniform heating;
 *               t = max(0, sum_k h_k E_k (lambda^2 - lambda_theta,k^2) / (2 (1 - nu_k))).
 * lame_annulus  B7: annulus under radial tractions with tension-field wrinkling (Davidovitch
 *               et al. 2011; formula checked in its limits in membrane-anchors 2.4).
 * hencky        B6: Foeppl-Hencky membrane ODE by RK4 shooting at the scene's nu: the
 *               small-strain, small-rotation series, whose distance from the finite-strain
 *               membrane (about q^(2/3) relative) is a modelling floor under the
 *               discretisation error; hencky_svk and inflated_disk (axisym_refs.c) are the
 *               exact finite-strain equilibria. */
#include "velum/reference.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* --- single-layer uniaxial and equibiaxial laws, written from their closed forms --- */

static double thermal(const struct vl_layer *L, double theta)
{
    return 1 + L->expansion * (theta - L->reference_temperature);
}

static double shear(const struct vl_layer *L, double theta)
{
    double mu = L->shear_modulus;
    if (L->law == VL_LAW_ENTROPIC)
        mu *= theta / L->reference_temperature; /* mu(theta) = mu0 theta / theta0 */
    return mu;
}

/* Nominal uniaxial tension N(lambda) per reference length and the natural width. */
static double uniaxial_N(const struct vl_layer *L, double theta, double lam, double *width)
{
    double lt = thermal(L, theta), le = lam / lt, h = L->thickness;
    switch (L->law) {
    case VL_LAW_SVK: {
        double nu = L->poisson;
        double w2 = lt * lt - nu * (lam * lam - lt * lt);
        *width = w2 > 0 ? sqrt(w2) : 0;
        return lam * h * L->young * (lam * lam - lt * lt) / 2;
    }
    case VL_LAW_MOONEY_RIVLIN:
        *width = pow(lt, 1.5) / sqrt(lam);
        return h * lt * lt * 2 * (le - 1 / (le * le)) * (L->c1 + L->c2 / le);
    default: /* neo-Hookean and entropic */
        *width = pow(lt, 1.5) / sqrt(lam);
        return shear(L, theta) * h * lt * lt * (le - 1 / (le * le));
    }
}

/* Cauchy tension of an equibiaxial stretch lambda (both principal values). */
static double equibiaxial_t(const struct vl_layer *L, double theta, double lam)
{
    double lt = thermal(L, theta), le = lam / lt, h = L->thickness;
    if (lam <= lt)
        return 0; /* slack */
    switch (L->law) {
    case VL_LAW_SVK:
        return h * L->young / (1 - L->poisson) * (lam * lam - lt * lt) / 2;
    case VL_LAW_MOONEY_RIVLIN:
        return h * lt * lt * 2 * (le - pow(le, -5)) * (L->c1 + L->c2 * le * le) / lam;
    default:
        return shear(L, theta) * h * lt * lt * (le - pow(le, -5)) / lam;
    }
}

static double scene_theta(const struct vl_scene *s)
{
    if (s->temp.type == VL_TEMP_UNIFORM)
        return s->temp.value;
    return s->mat.layers[0].reference_temperature;
}

/* --- Foeppl-Hencky shooting --- */

/* y = (F, F'), rho F'' + F' - F/rho = -rho^4 / (8 F^2) */
static void fh_rhs(double rho, const double y[2], double dy[2])
{
    dy[0] = y[1];
    dy[1] = (-pow(rho, 4) / (8 * y[0] * y[0]) - y[1] + y[0] / rho) / rho;
}

#define FH_STEPS 4000
#define FH_RHO0 1e-4

/* Integrates from rho0 with the regular series; fills tab (F, F') at FH_STEPS+1 points if given.
 * Returns F'(1) - nu F(1). */
static double fh_shoot(double s0, double nu, double *tab)
{
    double rho = FH_RHO0;
    double y[2] = {s0 * rho - pow(rho, 3) / (64 * s0 * s0), s0 - 3 * rho * rho / (64 * s0 * s0)};
    double h = (1.0 - FH_RHO0) / FH_STEPS;
    if (tab != NULL) {
        tab[0] = y[0];
        tab[1] = y[1];
    }
    for (int i = 0; i < FH_STEPS; i++) {
        double k1[2], k2[2], k3[2], k4[2], t[2];
        fh_rhs(rho, y, k1);
        t[0] = y[0] + 0.5 * h * k1[0];
        t[1] = y[1] + 0.5 * h * k1[1];
        fh_rhs(rho + 0.5 * h, t, k2);
        t[0] = y[0] + 0.5 * h * k2[0];
        t[1] = y[1] + 0.5 * h * k2[1];
        fh_rhs(rho + 0.5 * h, t, k3);
        t[0] = y[0] + h * k3[0];
        t[1] = y[1] + h * k3[1];
        fh_rhs(rho + h, t, k4);
        y[0] += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]);
        y[1] += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]);
        rho += h;
        if (!(y[0] > 0))
            return -1e300; /* the branch collapsed: s0 too small */
        if (tab != NULL) {
            tab[2 * (i + 1)] = y[0];
            tab[2 * (i + 1) + 1] = y[1];
        }
    }
    return y[1] - nu * y[0];
}

/* Solves the shooting for s0 by bisection on a bracket (g is increasing in s0 near the root). */
static double fh_solve(double nu)
{
    double lo = 0.05, hi = 5.0;
    double glo = fh_shoot(lo, nu, NULL);
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        double g = fh_shoot(mid, nu, NULL);
        if ((g > 0) == (glo > 0)) {
            lo = mid;
            glo = g;
        } else {
            hi = mid;
        }
        if (hi - lo < 1e-15 * hi)
            break;
    }
    return 0.5 * (lo + hi);
}

/* w(rho)/(a q^(1/3)) = integral_rho^1 t^2 / (2 F(t)) dt, by the trapezoid rule on the table. */
static void fh_deflection(const double *tab, double *w)
{
    double h = (1.0 - FH_RHO0) / FH_STEPS;
    w[FH_STEPS] = 0;
    for (int i = FH_STEPS - 1; i >= 0; i--) {
        double r0 = FH_RHO0 + i * h, r1 = r0 + h;
        double g0 = r0 * r0 / (2 * tab[2 * i]), g1 = r1 * r1 / (2 * tab[2 * (i + 1)]);
        w[i] = w[i + 1] + 0.5 * h * (g0 + g1);
    }
}

double vl_ref_hencky_cw(double nu, double *c_sigma)
{
    double s0 = fh_solve(nu);
    double *tab = malloc(sizeof(double) * 3 * (FH_STEPS + 1));
    if (tab == NULL)
        return NAN;
    fh_shoot(s0, nu, tab);
    double *w = tab + 2 * (FH_STEPS + 1);
    fh_deflection(tab, w);
    double cw = w[0];
    free(tab);
    if (c_sigma != NULL)
        *c_sigma = s0;
    return cw;
}

/* --- construction: one function per reference --- */

/* B1: invert N(lambda) = t by bisection on (lambda_slack, 100]. */
static void init_uniaxial(struct vl_ref *ref, const struct vl_scene *s)
{
    const struct vl_layer *L0 = &s->mat.layers[0];
    double theta = scene_theta(s), N = s->loads[0].normal, w = 0;
    double lo = thermal(L0, theta), hi = 100;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (uniaxial_N(L0, theta, mid, &w) < N)
            lo = mid;
        else
            hi = mid;
    }
    double lam = 0.5 * (lo + hi);
    uniaxial_N(L0, theta, lam, &w);
    ref->field = VL_REF_FIELD_TENSION;
    ref->p[0] = N / w; /* t1 = P F^T / J = N lambda / (lambda w) */
    ref->p[1] = lam;
    ref->p[2] = w;
    ref->scalar = lam;
    ref->quantity = "stretch";
    ref->source = "Treloar: uniaxial tension of a membrane at its natural width (physics.md B1)";
}

/* B9: the laminate's tension at equal strain in all layers, and its onset temperature. */
static void init_thermal_slack(struct vl_ref *ref, const struct vl_scene *s)
{
    double lam = s->bcs[0].value[0], theta = s->temp.value, t = 0, q = 0, qa = 0;
    for (int k = 0; k < s->mat.n_layers; k++) {
        const struct vl_layer *L = &s->mat.layers[k];
        double lt = thermal(L, theta);
        double Q = L->thickness * L->young / (1 - L->poisson);
        t += Q * (lam * lam - lt * lt) / 2;
        q += Q;
        qa += Q * L->expansion;
    }
    ref->field = VL_REF_FIELD_TENSION;
    ref->p[0] = t > 0 ? t : 0;
    /* onset: sum Q_k (lambda^2 - (1 + alpha_k dT)^2) = 0 for dT, by bisection */
    double lo = 0, hi = 1e5, T0 = s->mat.layers[0].reference_temperature;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi), g = 0;
        for (int k = 0; k < s->mat.n_layers; k++) {
            const struct vl_layer *L = &s->mat.layers[k];
            double lt = 1 + L->expansion * (T0 + mid - L->reference_temperature);
            g += L->thickness * L->young / (1 - L->poisson) * (lam * lam - lt * lt);
        }
        if (g > 0)
            lo = mid;
        else
            hi = mid;
    }
    ref->p[1] = T0 + 0.5 * (lo + hi); /* onset temperature */
    ref->p[2] = q > 0 ? qa / q : 0;   /* effective expansion alpha* */
    ref->scalar = ref->p[0];
    ref->quantity = "tension";
    ref->source = "clamped thermoelastic SVK film / laminate, equal strain in all layers (physics.md B9)";
}

/* B7: taut Lame below the onset ratio, else the tension field out to the wrinkle radius L. */
static void init_lame(struct vl_ref *ref, const struct vl_scene *s)
{
    double a = s->geom.inner_radius, b = s->geom.outer_radius, Ti = 0, To = 0;
    for (int i = 0; i < s->n_loads; i++) {
        if (s->loads[i].edge == VL_EDGE_INNER)
            Ti = s->loads[i].normal;
        else
            To = s->loads[i].normal;
    }
    ref->field = VL_REF_FIELD_TENSION;
    double tau_onset = 2 * b * b / (b * b + a * a);
    ref->p[0] = a;
    ref->p[1] = b;
    ref->p[2] = Ti;
    ref->p[3] = To;
    if (Ti / To <= tau_onset) {
        /* taut Lame: sigma_rr(a) = Ti, sigma_rr(b) = To */
        double B = (Ti - To) / (1 / (a * a) - 1 / (b * b));
        ref->p[4] = a; /* L = a: no wrinkled zone */
        ref->p[5] = To - B / (b * b);
        ref->p[6] = B;
    } else {
        double L = b * b * (To - sqrt(To * To - (Ti * a / b) * (Ti * a / b))) / (Ti * a);
        double A = Ti * a / (2 * L);
        ref->p[4] = L;
        ref->p[5] = A;
        ref->p[6] = A * L * L;
    }
    ref->scalar = ref->p[4];
    ref->quantity = "wrinkle_radius";
    ref->source = "Lame annulus with tension-field wrinkling (physics.md B7; Davidovitch et al. 2011)";
}

/* B6: the Foeppl-Hencky table at the scene's nu, scaled by q = p a/(E h). */
static int init_hencky(struct vl_ref *ref, const struct vl_scene *s, struct vl_error *err)
{
    const struct vl_layer *L = &s->mat.layers[0];
    double E = L->young, nu = L->poisson, h = L->thickness, a = s->geom.radius, p;
    double sign = 1;
    if (s->loads[0].type == VL_LOAD_PRESSURE)
        p = s->loads[0].value;
    else
        p = L->density * h * s->loads[0].vec[2];
    if (p < 0) {
        sign = -1;
        p = -p;
    }
    double s0 = fh_solve(nu);
    ref->n = FH_STEPS + 1;
    ref->tab = malloc(sizeof(double) * 3 * (size_t)ref->n);
    if (ref->tab == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    fh_shoot(s0, nu, ref->tab);
    fh_deflection(ref->tab, ref->tab + 2 * ref->n);
    double q = p * a / (E * h);
    ref->field = VL_REF_FIELD_DISPLACEMENT;
    ref->p[0] = a;
    ref->p[1] = q;
    ref->p[2] = nu;
    ref->p[3] = sign;
    ref->scalar = sign * ref->tab[2 * ref->n] * a * cbrt(q); /* centre deflection */
    ref->quantity = "centre_deflection";
    ref->source = "Foeppl-Hencky small-strain series of the clamped membrane, RK4 shooting at "
                  "the scene's nu (physics.md B6); its distance from the finite-strain "
                  "membrane is a modelling floor (hencky_svk is exact)";
    return VL_OK;
}

int vl_ref_init(struct vl_ref *ref, const struct vl_scene *s, struct vl_error *err)
{
    memset(ref, 0, sizeof *ref);
    ref->kind = s->reference;
    switch (s->reference) {
    case VL_REF_UNIAXIAL:
        init_uniaxial(ref, s);
        return VL_OK;
    case VL_REF_EQUIBIAXIAL: {
        double lam = s->bcs[0].value[0];
        ref->field = VL_REF_FIELD_TENSION;
        ref->p[0] = equibiaxial_t(&s->mat.layers[0], scene_theta(s), lam);
        ref->scalar = ref->p[0];
        ref->quantity = "tension";
        ref->source = "equibiaxial stretch of an incompressible or SVK membrane (physics.md B2)";
        return VL_OK;
    }
    case VL_REF_THERMAL_SLACK:
        init_thermal_slack(ref, s);
        return VL_OK;
    case VL_REF_LAME_ANNULUS:
        init_lame(ref, s);
        return VL_OK;
    case VL_REF_HENCKY:
        return init_hencky(ref, s, err);
    case VL_REF_HENCKY_SVK:
    case VL_REF_INFLATED_DISK:
        return vl_ref_axisym_init(ref, s, err);
    default:
        return VL_FAIL(err, VL_EINTERNAL, "reference %s is not a membrane reference",
                       vl_reference_name(s->reference));
    }
}

void vl_ref_free(struct vl_ref *ref)
{
    if (ref == NULL)
        return;
    free(ref->tab);
    ref->tab = NULL;
}

void vl_ref_tension(const struct vl_ref *ref, const double X[2], double t[2])
{
    t[0] = t[1] = 0;
    switch (ref->kind) {
    case VL_REF_UNIAXIAL:
        t[0] = ref->p[0];
        break;
    case VL_REF_EQUIBIAXIAL:
    case VL_REF_THERMAL_SLACK:
        t[0] = t[1] = ref->p[0];
        break;
    case VL_REF_LAME_ANNULUS: {
        double r = hypot(X[0], X[1]), a = ref->p[0], Ti = ref->p[2], L = ref->p[4];
        if (r < L) {
            t[0] = Ti * a / r; /* wrinkled: sigma_rr = Ti a / r, sigma_tt = 0 */
        } else {
            double A = ref->p[5], B = ref->p[6];
            double srr = A + B / (r * r), stt = A - B / (r * r);
            t[0] = fmax(srr, stt);
            t[1] = fmin(srr, stt);
        }
        break;
    }
    case VL_REF_HENCKY_SVK:
    case VL_REF_INFLATED_DISK:
        vl_ref_axisym_tension(ref, X, t);
        break;
    default:
        break;
    }
}

void vl_ref_displacement(const struct vl_ref *ref, const double X[2], double u[3])
{
    u[0] = u[1] = u[2] = 0;
    if (ref->kind == VL_REF_HENCKY_SVK || ref->kind == VL_REF_INFLATED_DISK) {
        vl_ref_axisym_displacement(ref, X, u);
        return;
    }
    if (ref->kind != VL_REF_HENCKY)
        return;
    double a = ref->p[0], q = ref->p[1], nu = ref->p[2], sign = ref->p[3];
    double r = hypot(X[0], X[1]), rho = r / a;
    int n = ref->n;
    double h = (1.0 - FH_RHO0) / (n - 1);
    double pos = (rho - FH_RHO0) / h;
    if (pos < 0)
        pos = 0;
    if (pos > n - 1)
        pos = n - 1;
    int i = (int)pos;
    if (i >= n - 1)
        i = n - 2;
    double f = pos - i;
    const double *tab = ref->tab, *w = ref->tab + 2 * n;
    double F = (1 - f) * tab[2 * i] + f * tab[2 * (i + 1)];
    double dF = (1 - f) * tab[2 * i + 1] + f * tab[2 * (i + 1) + 1];
    double wv = (1 - f) * w[i] + f * w[i + 1];
    /* u_r = a rho q^(2/3) (F' - nu F / rho); w = a q^(1/3) W(rho) */
    double ur = rho > FH_RHO0 ? a * rho * cbrt(q * q) * (dF - nu * F / rho) : 0;
    u[0] = r > 0 ? ur * X[0] / r : 0;
    u[1] = r > 0 ? ur * X[1] / r : 0;
    u[2] = sign * a * cbrt(q) * wv;
}
