/* SPDX-License-Identifier: MIT */
/* reference/axisym_refs.c: exact axisymmetric equilibria of a clamped membrane disk under a
 * uniform pressure, by shooting on the finite-strain membrane equations (no small-strain or
 * small-rotation approximation): the references hencky_svk (Saint Venant-Kirchhoff, follower or
 * dead pressure) and inflated_disk (incompressible neo-Hookean or Mooney-Rivlin, follower
 * pressure).
 *
 * Equations (lengths in units of the radius a, tensions in units of G = E h for SVK and mu h for
 * the incompressible laws, q = p a / G). A material circle of reference radius R lies at radius
 * r(R) and height z(R); the meridional stretch is l1 = |(r', z')|, the hoop stretch l2 = r / R,
 * and T1 = dW/dl1, T2 = dW/dl2 are the nominal tensions (per reference length). With the
 * horizontal ring force A = R T1 r' / l1, vertical equilibrium of the cap inside R gives
 * V = R T1 z' / l1 = -q r^2 / 2 (follower: the pressure on the cap projects onto its base of
 * radius r) or -q R^2 / 2 (dead load per reference area). Then R T1(l1, l2) = |(A, V)| fixes l1
 * (Newton: T1 increases with l1 on the taut states met here) and
 *     r' = l1 A / |(A, V)|,  z' = l1 V / |(A, V)|,  A' = T2 + q r z' (follower) or T2 (dead).
 * The solution that is regular at the centre starts from r = l0 R, A = R T1(l0, l0); the centre
 * stretch l0 is found for the clamp r(1) = 1 by bisection to the last bit, after classical RK4 on
 * n steps from R = 1e-6, graded towards the centre (ax_grid). The whole solve is repeated with
 * 2n steps: the reference is the 2n solution, and the largest relative change of the profile
 * (r, deflection, A, centre stretch) between the two is reported as its tolerance (RK4's error
 * falls 16-fold per halving, so the 2n solution is about 15 times closer than that).
 *
 * inflated_disk: for a given pressure the clamp has several solutions where the pressure-stretch
 * curve turns. The reference takes the smallest centre stretch in equilibrium with the pressure:
 * the state reached by raising the pressure monotonically from zero. Below the first pressure
 * maximum that is the first (stable) branch; above it, for a Mooney-Rivlin sheet whose curve
 * rises again, it is the stiffening branch beyond the snap-through; where no equilibrium exists
 * up to a centre stretch of AX_LAM_END (neo-Hookean past its maximum), there is none, which
 * validation reports. The curve q(l0) is found on a scan of l0 with a coarse step count (each
 * point a bisection on q for the clamp) and its first maximum refined by golden section. */
#include "velum/reference.h"

#include "velum/jsonb.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define AX_EPS 1e-6     /* starting radius of the integration (the centre is singular) */
#define AX_STEPS 2000   /* RK4 steps of the coarse solve; the reference uses twice as many */
#define AX_SCAN_STEPS 200
#define AX_LAM_STEP 0.05
#define AX_LAM_END 8.0
#define AX_SCAN_MAX 160
#define AX_W 7 /* doubles per table point: r z A r' z' A' l1 */

/* --- the laws, nondimensional: SVK (E h = 1) k1 = 2 mu + lambda, k2 = lambda; Mooney-Rivlin
 * (mu h = 2 (c1 + c2) h = 1) k1 = c1', k2 = c2' with k1 + k2 = 1/2; neo-Hookean: k2 = 0 --- */

struct ax_prob {
    int svk, follower;
    double k1, k2, q;
};

/* T(l1, l2) = dW/dl1 and its derivative in l1; T2 is T(l2, l1) (the laws are symmetric). */
static double ax_T(const struct ax_prob *P, double l1, double l2, double *dT)
{
    if (P->svk) {
        double s = P->k1 * 0.5 * (l1 * l1 - 1) + P->k2 * 0.5 * (l2 * l2 - 1);
        *dT = s + P->k1 * l1 * l1;
        return l1 * s;
    }
    double g = 1 / (l1 * l1 * l1 * l2 * l2), m = 2 * (P->k1 + P->k2 * l2 * l2);
    *dT = m * (1 + 3 * g / l1);
    return m * (l1 - g);
}

/* l1 with T(l1, l2) = N by Newton from *l1; -1 where it fails (no taut state). */
static int ax_invert(const struct ax_prob *P, double N, double l2, double *l1)
{
    double x = *l1, dx = 1;
    for (int it = 0; it < 60 && fabs(dx) > 1e-15 * x; it++) {
        double d, T = ax_T(P, x, l2, &d);
        if (!(d > 0))
            return -1;
        dx = (T - N) / d;
        if (x - dx <= 0.5 * x)
            dx = 0.5 * x; /* keep positive: halve the stretch at most */
        x -= dx;
    }
    if (!(fabs(dx) <= 1e-12 * x) || !isfinite(x))
        return -1;
    *l1 = x;
    return 0;
}

/* y = (r, z, A) -> dy; *l1 is the Newton guess in and the meridional stretch out. */
static int ax_rhs(const struct ax_prob *P, double R, const double y[3], double *l1, double dy[3])
{
    double r = y[0], A = y[2], l2 = r / R;
    double V = -0.5 * P->q * (P->follower ? r * r : R * R);
    double H = hypot(A, V);
    if (!(r > 0) || !(H > 0) || ax_invert(P, H / R, l2, l1) != 0)
        return -1;
    double d, T2 = ax_T(P, l2, *l1, &d), s = *l1 / H;
    dy[0] = s * A;
    dy[1] = s * V;
    dy[2] = T2 + (P->follower ? P->q * r * dy[1] : 0);
    return 0;
}

/* The regular start at R = AX_EPS from centre stretch l0 (z(0) = 0). */
static void ax_start(const struct ax_prob *P, double l0, double y[3])
{
    double d, Te = ax_T(P, l0, l0, &d), e = AX_EPS;
    y[0] = l0 * e;
    y[1] = -P->q * (P->follower ? l0 * l0 * l0 : l0) * e * e / (4 * Te);
    y[2] = e * Te;
}

/* RK4 over n steps from the centre stretch l0; y1 gets the state at R = 1. tab (n + 1 points of
 * AX_W doubles), if given, gets the state, its derivative and l1 at each point. -1 where the
 * shot leaves the taut states (the cap folds or closes: l0 too small for the pressure). */
/* The grid: R_i = eps + (1 - eps) (i / n)^2, graded towards the centre. On a uniform grid the
 * first steps' errors, in the mode that is singular at the centre, shift the centre stretch at
 * second order in the step; on this grid the error falls at RK4's fourth order everywhere. */
static double ax_grid(int i, int n)
{
    double s = (double)i / n;
    return AX_EPS + (1 - AX_EPS) * s * s;
}

static int ax_shoot(const struct ax_prob *P, double l0, int n, double y1[3], double *tab)
{
    double y[3], k[4][3], t[3], l1 = l0, R = AX_EPS;
    ax_start(P, l0, y);
    for (int i = 0; i <= n; i++) {
        double lk = l1;
        if (ax_rhs(P, R, y, &lk, k[0]) != 0)
            return -1;
        l1 = lk;
        if (tab != NULL) {
            double *row = tab + (size_t)i * AX_W;
            memcpy(row, y, sizeof y);
            memcpy(row + 3, k[0], sizeof k[0]);
            row[6] = l1;
        }
        if (i == n)
            break;
        static const double c[3] = {0.5, 0.5, 1};
        double h = ax_grid(i + 1, n) - R;
        for (int s = 1; s < 4; s++) {
            for (int d = 0; d < 3; d++)
                t[d] = y[d] + c[s - 1] * h * k[s - 1][d];
            if (ax_rhs(P, R + c[s - 1] * h, t, &lk, k[s]) != 0)
                return -1;
        }
        for (int d = 0; d < 3; d++)
            y[d] += h / 6 * (k[0][d] + 2 * k[1][d] + 2 * k[2][d] + k[3][d]);
        R = ax_grid(i + 1, n);
    }
    memcpy(y1, y, sizeof y);
    return 0;
}

/* Clamp residual r(1) - 1, with -1 for a failed shot (l0 too small). */
static double ax_clamp(const struct ax_prob *P, double l0, int n)
{
    double y1[3];
    return ax_shoot(P, l0, n, y1, NULL) == 0 ? y1[0] - 1 : -1;
}

/* Bisection on [lo, hi] (f(lo) < 0 < f(hi)) for the clamp, to adjacent doubles. */
static double ax_bisect(const struct ax_prob *P, double lo, double hi, int n)
{
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (!(mid > lo && mid < hi))
            break;
        if (ax_clamp(P, mid, n) < 0)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* --- the inflated disk's pressure curve --- */

/* q(l0): the follower pressure in equilibrium with centre stretch l0 (bisection on q for the
 * clamp; r(1) - 1 falls with q at fixed l0). */
static double ax_pressure_at(struct ax_prob P, double l0, int n)
{
    double lo = 0, hi = 1;
    P.q = hi;
    while (ax_clamp(&P, l0, n) > 0 && hi < 1e6) {
        lo = hi;
        hi *= 2;
        P.q = hi;
    }
    for (int it = 0; it < 60 && hi - lo > 1e-13 * hi; it++) {
        P.q = 0.5 * (lo + hi);
        if (ax_clamp(&P, l0, n) > 0)
            lo = P.q;
        else
            hi = P.q;
    }
    return 0.5 * (lo + hi);
}

/* Golden-section maximum of q(l0) on [a, b]. */
static double ax_golden(const struct ax_prob *P, double a, double b, double *qmax)
{
    const double g = 0.5 * (sqrt(5.0) - 1);
    double c = b - g * (b - a), d = a + g * (b - a);
    double fc = ax_pressure_at(*P, c, AX_SCAN_STEPS), fd = ax_pressure_at(*P, d, AX_SCAN_STEPS);
    for (int it = 0; it < 60 && b - a > 1e-9; it++) {
        if (fc > fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = ax_pressure_at(*P, c, AX_SCAN_STEPS);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = ax_pressure_at(*P, d, AX_SCAN_STEPS);
        }
    }
    *qmax = fmax(fc, fd);
    return fc > fd ? c : d;
}

/* The bracket [lo, hi] of centre stretch holding the smallest equilibrium of pressure P->q;
 * the first pressure maximum in *qmax, *lmax (NaN where the scan has none). -1 where no
 * equilibrium exists up to AX_LAM_END. */
static int ax_branch(const struct ax_prob *P, double *lo, double *hi, double *qmax, double *lmax)
{
    double lam_prev = 1, q_prev = 0;
    *qmax = *lmax = NAN;
    for (int k = 1; k <= AX_SCAN_MAX && 1 + k * AX_LAM_STEP <= AX_LAM_END + 1e-12; k++) {
        double lam = 1 + k * AX_LAM_STEP, qk = ax_pressure_at(*P, lam, AX_SCAN_STEPS);
        if (isnan(*qmax) && qk < q_prev && k >= 2) {
            double lm = ax_golden(P, lam_prev - AX_LAM_STEP, lam, qmax);
            *lmax = lm;
            if (P->q <= *qmax && q_prev < P->q) {
                /* the peak lies between scan points that are both below the pressure: the
                 * curve rises up to lm, so the one crossing lies left of it */
                *lo = lam_prev - AX_LAM_STEP;
                *hi = lm;
                return 0;
            }
        }
        if (qk >= P->q) {
            *lo = lam_prev;
            *hi = lam;
            return 0;
        }
        lam_prev = lam;
        q_prev = qk;
    }
    return -1;
}

static struct ax_prob incompressible(const struct vl_layer *L, double q)
{
    struct ax_prob P = {0, 1, 0.5, 0, q};
    if (L->law == VL_LAW_MOONEY_RIVLIN) {
        double s = 2 * (L->c1 + L->c2);
        P.k1 = L->c1 / s;
        P.k2 = L->c2 / s;
    }
    return P;
}

double vl_ref_inflated_modulus(const struct vl_layer *L)
{
    double mu = L->law == VL_LAW_MOONEY_RIVLIN ? 2 * (L->c1 + L->c2) : L->shear_modulus;
    return mu * L->thickness;
}

int vl_ref_inflated_reachable(const struct vl_layer *L, double q, double *q_max, double *lam_max)
{
    struct ax_prob P = incompressible(L, fabs(q));
    double lo, hi;
    return ax_branch(&P, &lo, &hi, q_max, lam_max) == 0;
}

/* --- construction --- */

/* The centre stretch for the problem P at n steps: bisection on the given bracket. */
static int ax_solve(const struct ax_prob *P, double lo, double hi, int n, double *l0)
{
    if (!(ax_clamp(P, lo, n) < 0) || !(ax_clamp(P, hi, n) >= 0))
        return -1;
    *l0 = ax_bisect(P, lo, hi, n);
    return 0;
}

/* The SVK bracket: centre strains scale as q^(2/3); widened until the clamp changes sign. */
static int svk_bracket(const struct ax_prob *P, double *lo, double *hi)
{
    double s = cbrt(P->q * P->q);
    *lo = 1 + 1e-4 * s;
    *hi = 1 + 10 * s;
    for (int it = 0; it < 40 && ax_clamp(P, *hi, AX_STEPS) < 0; it++)
        *hi = 1 + 2 * (*hi - 1);
    for (int it = 0; it < 40 && ax_clamp(P, *lo, AX_STEPS) >= 0; it++)
        *lo = 1 + 0.1 * (*lo - 1);
    return 0;
}

/* The largest relative change between the n table (ta) and the 2n table (tb, every other point
 * on the same radii) of r, of the deflection z - z(1) and of A, each relative to its largest
 * value, and of the centre stretch. */
static double ax_change(const double *ta, const double *tb, int n)
{
    const double *ea = ta + (size_t)n * AX_W, *eb = tb + (size_t)2 * n * AX_W;
    double scale[3] = {0, 0, 0}, diff[3] = {0, 0, 0};
    for (int i = 0; i <= n; i++) {
        const double *a = ta + (size_t)i * AX_W, *b = tb + (size_t)2 * i * AX_W;
        double va[3] = {a[0], a[1] - ea[1], a[2]}, vb[3] = {b[0], b[1] - eb[1], b[2]};
        for (int d = 0; d < 3; d++) {
            scale[d] = fmax(scale[d], fabs(vb[d]));
            diff[d] = fmax(diff[d], fabs(va[d] - vb[d]));
        }
    }
    double c = fabs(ta[6] - tb[6]) / tb[6];
    for (int d = 0; d < 3; d++)
        c = fmax(c, scale[d] > 0 ? diff[d] / scale[d] : 0);
    return c;
}

/* Solves at n and 2n steps and keeps the 2n table in ref (p[] holds the problem). */
static int ax_build(struct vl_ref *ref, const struct ax_prob *P, double lo, double hi,
                    struct vl_error *err)
{
    double l0a, l0b, y1[3];
    if (ax_solve(P, lo, hi, AX_STEPS, &l0a) != 0 || ax_solve(P, lo, hi, 2 * AX_STEPS, &l0b) != 0)
        return VL_FAIL(err, VL_ENUMERIC, "%s: the shooting found no clamped equilibrium for q = %g",
                       vl_reference_name(ref->kind), P->q);
    double *ta = malloc(sizeof(double) * AX_W * (AX_STEPS + 1));
    ref->n = 2 * AX_STEPS + 1;
    ref->tab = malloc(sizeof(double) * AX_W * (size_t)ref->n);
    if (ta == NULL || ref->tab == NULL) {
        free(ta);
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    }
    ax_shoot(P, l0a, AX_STEPS, y1, ta);
    ax_shoot(P, l0b, 2 * AX_STEPS, y1, ref->tab);
    ref->tolerance = ax_change(ta, ref->tab, AX_STEPS);
    free(ta);
    ref->p[4] = P->svk;
    ref->p[5] = P->follower;
    ref->p[6] = P->k1;
    ref->p[7] = P->k2;
    ref->p[8] = P->q;
    ref->p[9] = l0b;
    ref->p[10] = y1[1]; /* z(1): the deflection is z(R) - z(1) */
    return VL_OK;
}

static struct ax_prob ref_prob(const struct vl_ref *ref)
{
    struct ax_prob P = {(int)ref->p[4], (int)ref->p[5], ref->p[6], ref->p[7], ref->p[8]};
    return P;
}

/* The scene's pressure (Pa, signed) and whether it follows the sheet. */
static double scene_pressure(const struct vl_scene *s, int *follower)
{
    const struct vl_load *L = &s->loads[0];
    *follower = L->type == VL_LOAD_PRESSURE;
    return *follower ? L->value : s->mat.layers[0].density * s->mat.layers[0].thickness * L->vec[2];
}

int vl_ref_axisym_init(struct vl_ref *ref, const struct vl_scene *s, struct vl_error *err)
{
    const struct vl_layer *L = &s->mat.layers[0];
    int follower;
    double p = scene_pressure(s, &follower), a = s->geom.radius, lo, hi;
    struct ax_prob P;
    double G;
    if (ref->kind == VL_REF_HENCKY_SVK) {
        double nu = L->poisson;
        P = (struct ax_prob){1, follower, 1 / (1 - nu * nu), nu / (1 - nu * nu), 0};
        G = L->young * L->thickness;
        P.q = fabs(p) * a / G;
        svk_bracket(&P, &lo, &hi);
        ref->source = follower ? "finite-strain SVK clamped disk under a follower pressure, RK4 "
                                 "shooting (exact axisymmetric equilibrium)"
                               : "finite-strain SVK clamped disk under a dead load per reference "
                                 "area, RK4 shooting (exact axisymmetric equilibrium)";
        ref->branch = NULL;
    } else {
        G = vl_ref_inflated_modulus(L);
        P = incompressible(L, fabs(p) * a / G);
        double qm, lm;
        if (ax_branch(&P, &lo, &hi, &qm, &lm) != 0)
            return VL_FAIL(err, VL_ENUMERIC, "inflated_disk: no equilibrium for p a/(mu h) = %g "
                                           "(first pressure maximum %g)", P.q, qm);
        ref->p[11] = qm * G / a; /* the first pressure maximum (Pa), NaN where none */
        ref->p[12] = lm;
        ref->branch = isnan(qm) || P.q <= qm ? "first branch (below the pressure maximum)"
                                             : "stiffening branch beyond the snap-through";
        ref->source = L->law == VL_LAW_MOONEY_RIVLIN
                          ? "incompressible Mooney-Rivlin disk inflated by a follower pressure, "
                            "RK4 shooting, smallest centre stretch in equilibrium"
                          : "incompressible neo-Hookean disk inflated by a follower pressure, RK4 "
                            "shooting, smallest centre stretch in equilibrium";
    }
    ref->p[0] = a;
    ref->p[1] = G;
    ref->p[3] = p < 0 ? -1 : 1;
    int rc = ax_build(ref, &P, lo, hi, err);
    if (rc != VL_OK)
        return rc;
    ref->field = VL_REF_FIELD_DISPLACEMENT;
    ref->scalar = ref->p[3] * a * (0 - ref->p[10]); /* centre deflection: z(0) = 0 */
    ref->quantity = "centre_deflection";
    return VL_OK;
}

/* --- evaluation: cubic Hermite interpolation of the 2n table --- */

/* The state (r, z, A) at reference radius rho in [0, 1] (units of a). */
static void ax_state(const struct vl_ref *ref, double rho, double y[3])
{
    int n = ref->n - 1;
    if (rho <= AX_EPS) {
        /* the regular start, scaled down to the centre */
        const double *row = ref->tab;
        double f = rho / AX_EPS;
        y[0] = row[0] * f;
        y[1] = row[1] * f * f;
        y[2] = row[2] * f;
        return;
    }
    int i = (int)(n * sqrt((rho - AX_EPS) / (1 - AX_EPS)));
    if (i >= n)
        i = n - 1;
    while (i > 0 && ax_grid(i, n) > rho)
        i--;
    while (i < n - 1 && ax_grid(i + 1, n) <= rho)
        i++;
    double R0 = ax_grid(i, n), h = ax_grid(i + 1, n) - R0, t = (rho - R0) / h;
    const double *a = ref->tab + (size_t)i * AX_W, *b = a + AX_W;
    double h00 = (1 + 2 * t) * (1 - t) * (1 - t), h10 = t * (1 - t) * (1 - t);
    double h01 = t * t * (3 - 2 * t), h11 = t * t * (t - 1);
    for (int d = 0; d < 3; d++)
        y[d] = h00 * a[d] + h10 * h * a[3 + d] + h01 * b[d] + h11 * h * b[3 + d];
}

void vl_ref_axisym_displacement(const struct vl_ref *ref, const double X[2], double u[3])
{
    double a = ref->p[0], R = hypot(X[0], X[1]), y[3];
    ax_state(ref, R / a, y);
    double ur = a * y[0] - R;
    u[0] = R > 0 ? ur * X[0] / R : 0;
    u[1] = R > 0 ? ur * X[1] / R : 0;
    u[2] = ref->p[3] * a * (y[1] - ref->p[10]);
}

/* Cauchy tensions (N/m): meridional T1 / l2 and hoop T2 / l1 at reference radius R (m). */
static void ax_tension(const struct vl_ref *ref, double R, double *tm, double *th)
{
    struct ax_prob P = ref_prob(ref);
    double rho = R / ref->p[0], y[3], dy[3];
    if (rho < AX_EPS)
        rho = AX_EPS;
    ax_state(ref, rho, y);
    double l1 = ref->p[9], d;
    if (ax_rhs(&P, rho, y, &l1, dy) != 0) {
        *tm = *th = NAN;
        return;
    }
    double l2 = y[0] / rho;
    *tm = ref->p[1] * ax_T(&P, l1, l2, &d) / l2;
    *th = ref->p[1] * ax_T(&P, l2, l1, &d) / l1;
}

void vl_ref_axisym_tension(const struct vl_ref *ref, const double X[2], double t[2])
{
    double tm, th;
    ax_tension(ref, hypot(X[0], X[1]), &tm, &th);
    t[0] = fmax(tm, th);
    t[1] = fmin(tm, th);
}

json_t *vl_ref_profile_json(const struct vl_ref *ref, int n_points)
{
    struct vl_jb jb = {0};
    if (ref->kind != VL_REF_HENCKY_SVK && ref->kind != VL_REF_INFLATED_DISK)
        return NULL;
    json_t *R = json_array(), *ur = json_array(), *w = json_array(), *tm = json_array(),
           *th = json_array();
    double a = ref->p[0];
    for (int k = 0; k < n_points; k++) {
        double X[2] = {a * k / (n_points - 1.0), 0}, u[3], m, h;
        vl_ref_axisym_displacement(ref, X, u);
        ax_tension(ref, X[0], &m, &h);
        vl_jb_append(&jb, R, json_real(X[0]));
        vl_jb_append(&jb, ur, json_real(u[0]));
        vl_jb_append(&jb, w, json_real(u[2]));
        vl_jb_append(&jb, tm, json_real(m));
        vl_jb_append(&jb, th, json_real(h));
    }
    json_t *o = json_pack("{s:o, s:o, s:o, s:o, s:o, s:f, s:f, s:[i, i]}", "radius", R,
                          "radial_displacement", ur, "deflection", w, "tension_meridional", tm,
                          "tension_hoop", th, "centre_stretch", ref->p[9], "tolerance",
                          ref->tolerance, "steps", AX_STEPS, 2 * AX_STEPS);
    if (ref->kind == VL_REF_INFLATED_DISK) {
        vl_jb_set(&jb, o, "branch", json_string(ref->branch));
        vl_jb_set(&jb, o, "pressure_maximum",
                            isnan(ref->p[11]) ? json_null() : json_real(ref->p[11]));
        vl_jb_set(&jb, o, "pressure_maximum_centre_stretch",
                            isnan(ref->p[12]) ? json_null() : json_real(ref->p[12]));
    }
    return vl_jb_take(&jb, o);
}
