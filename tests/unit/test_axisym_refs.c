/* SPDX-License-Identifier: MIT */
/* test_axisym_refs.c: unit tests of the exact axisymmetric references (solver/reference/
 * axisym_refs.c): their small-load limit is Foeppl-Hencky's C_w (the separate shooting of
 * membrane_refs.c), the centre tension is the equibiaxial law at the centre stretch, the
 * solve's own tolerance is near machine precision, the neo-Hookean inflation maximum and its
 * 422, and the profile JSON. (The comparison with independent code is
 * tests/verification/test_mem_axisym_refs.py.) */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "unit.h"
#include "velum/reference.h"
#include "velum/scene.h"

/* Parses a clamped disk of radius 0.2 m with the given material and load JSON. */
static struct vl_scene *disk(const char *material, const char *load, const char *ref,
                             size_t *n_problems, char *first_pointer)
{
    char json[1024];
    snprintf(json, sizeof json,
             "{\"model\": \"membrane\", \"geometry\": {\"shape\": \"disk\", \"radius\": 0.2, "
             "\"cells\": [4, 16]}, \"material\": %s, \"loads\": [%s], \"boundary\": "
             "[{\"edge\": \"outer\", \"type\": \"fixed\"}], \"reference\": {\"solution\": \"%s\"}}",
             material, load, ref);
    struct vl_scene *s = NULL;
    struct vl_problems probs;
    struct vl_error err = {0};
    vl_problems_init(&probs);
    vl_scene_parse(json, strlen(json), &s, &probs, &err);
    *n_problems = probs.n;
    if (probs.n > 0 && first_pointer != NULL)
        snprintf(first_pointer, 64, "%s", probs.items[0].pointer);
    vl_problems_free(&probs);
    return s;
}

#define SVK "{\"law\": \"saint_venant_kirchhoff\", \"young\": 3e9, \"poisson\": %g, " \
            "\"thickness\": 5e-5, \"density\": 1000}"
#define NH "{\"law\": \"neo_hookean\", \"shear_modulus\": 4e5, \"thickness\": 1e-3}"

static int build(struct vl_scene *s, struct vl_ref *ref)
{
    struct vl_error err = {0};
    int rc = vl_ref_init(ref, s, &err);
    if (rc != VL_OK)
        fprintf(stderr, "  vl_ref_init: %s\n", err.msg);
    return rc;
}

/* At q = p a/(E h) = 1e-9 the finite-strain SVK disk is Foeppl's: w0/a = C_w q^(1/3) up to
 * O(q^(2/3)) = 1e-6; the Foeppl table's trapezoid deflection adds ~1e-7. Tolerance 1e-5. */
TEST(small_load_limit_is_foeppl)
{
    const double nus[] = {0.0, 0.3, 0.45};
    for (int k = 0; k < 3; k++) {
        char mat[256], load[128];
        snprintf(mat, sizeof mat, SVK, nus[k]);
        double p = 1e-9 * 3e9 * 5e-5 / 0.2;
        snprintf(load, sizeof load, "{\"type\": \"pressure\", \"value\": %.17g}", p);
        size_t np;
        struct vl_scene *s = disk(mat, load, "hencky_svk", &np, NULL);
        EXPECT(s != NULL && np == 0);
        if (s == NULL)
            continue;
        struct vl_ref ref;
        EXPECT(build(s, &ref) == VL_OK);
        double cw = vl_ref_hencky_cw(nus[k], NULL);
        EXPECT_REL(ref.scalar / 0.2 / 1e-3, cw, 1e-5);
        /* at strains of 1e-6 the clamp residual's rounding (~1e-13 after 4000 steps) limits
         * the strain-sized parts of the profile to ~1e-7 relative (measured 4e-9) */
        EXPECT(ref.tolerance < 1e-7);
        vl_ref_free(&ref);
        vl_scene_free(s);
    }
}

/* The centre is equibiaxial: Cauchy tension E h (l0^2 - 1) / (2 (1 - nu)) at the centre
 * stretch, to the interpolation's rounding (1e-12); the tension is positive everywhere. A dead
 * load at q = 1e-3 (g = 1.5e4 m/s^2): the 2000- and 4000-step solves agree to < 1e-10. */
TEST(centre_tension_is_equibiaxial)
{
    char mat[256];
    snprintf(mat, sizeof mat, SVK, 0.3);
    size_t np;
    struct vl_scene *s = disk(mat, "{\"type\": \"gravity\", \"value\": [0, 0, -1.5e4]}",
                              "hencky_svk", &np, NULL);
    EXPECT(s != NULL && np == 0);
    if (s == NULL)
        return;
    struct vl_ref ref;
    EXPECT(build(s, &ref) == VL_OK);
    EXPECT(ref.tolerance < 1e-10);
    json_t *prof = vl_ref_profile_json(&ref, 21);
    EXPECT(prof != NULL);
    double l0 = json_real_value(json_object_get(prof, "centre_stretch"));
    double t0 = 3e9 * 5e-5 * (l0 * l0 - 1) / (2 * (1 - 0.3));
    const double X0[2] = {0, 0};
    double t[2], u[3];
    vl_ref_tension(&ref, X0, t);
    EXPECT_REL(t[0], t0, 1e-12);
    EXPECT_REL(t[1], t0, 1e-12);
    json_t *tm = json_object_get(prof, "tension_hoop");
    for (size_t i = 0; i < json_array_size(tm); i++)
        EXPECT(json_real_value(json_array_get(tm, i)) > 0);
    /* a dead load downwards deflects the centre downwards; the clamp does not move */
    vl_ref_displacement(&ref, X0, u);
    EXPECT(u[2] < 0 && u[2] == ref.scalar);
    const double Xa[2] = {0, 0.2};
    vl_ref_displacement(&ref, Xa, u);
    EXPECT(fabs(u[2]) < 1e-15 && fabs(u[1]) < 1e-15);
    json_decref(prof);
    vl_ref_free(&ref);
    vl_scene_free(s);
}

/* At small strain the incompressible disk is Foeppl's at nu = 1/2, E = 3 mu: w0/a =
 * C_w(0.5) (q/3)^(1/3), q = p a/(mu h) = 1e-6, up to O((q/3)^(2/3)) ~ 5e-5 (tolerance 5e-4). */
TEST(inflated_small_load_is_foeppl)
{
    double q = 1e-6, p = q * 4e5 * 1e-3 / 0.2;
    char load[128];
    snprintf(load, sizeof load, "{\"type\": \"pressure\", \"value\": %.17g}", p);
    size_t np;
    struct vl_scene *s = disk(NH, load, "inflated_disk", &np, NULL);
    EXPECT(s != NULL && np == 0);
    if (s == NULL)
        return;
    struct vl_ref ref;
    EXPECT(build(s, &ref) == VL_OK);
    EXPECT_REL(ref.scalar / 0.2, vl_ref_hencky_cw(0.5, NULL) * cbrt(q / 3), 5e-4);
    EXPECT(strncmp(ref.branch, "first branch", 12) == 0);
    vl_ref_free(&ref);
    vl_scene_free(s);
}

/* The neo-Hookean inflation has one pressure maximum, p a/(mu h) = 1.8791735 at centre stretch
 * 2.196 (the test suite's own shooting gives 1.87917347); 1.87 is reachable, 1.89 is a 422 at
 * /loads/0/value. */
TEST(inflation_limit_point)
{
    struct vl_layer L = {0};
    L.law = VL_LAW_NEO_HOOKEAN;
    L.shear_modulus = 4e5;
    L.thickness = 1e-3;
    double qm = 0, lm = 0;
    EXPECT(vl_ref_inflated_reachable(&L, 1.87, &qm, &lm) == 1);
    EXPECT(vl_ref_inflated_reachable(&L, 1.89, &qm, &lm) == 0);
    EXPECT_NEAR(qm, 1.8791735, 1e-6);
    EXPECT_NEAR(lm, 2.196, 2e-3);
    char load[128], ptr[64] = "";
    snprintf(load, sizeof load, "{\"type\": \"pressure\", \"value\": %.17g}", 1.89 * 4e5 * 1e-3 / 0.2);
    size_t np;
    struct vl_scene *s = disk(NH, load, "inflated_disk", &np, ptr);
    EXPECT(s == NULL && np == 1 && strcmp(ptr, "/loads/0/value") == 0);
    vl_scene_free(s);
}

int main(void)
{
    RUN(small_load_limit_is_foeppl);
    RUN(centre_tension_is_equibiaxial);
    RUN(inflated_small_load_is_foeppl);
    RUN(inflation_limit_point);
    UNIT_END();
}
