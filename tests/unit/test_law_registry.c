/* SPDX-License-Identifier: MIT */
/* test_law_registry.c: the membrane law registry (velum/law.h) against the job-spec schema, and
 * every registered law against the contract of its entry.
 *
 * The schema's law names (the layer's and the membrane material's "law" enums, "laminate" aside:
 * a composition of layers, not a law) and the registry's must be the same sets, every schema law
 * must have its parameter rules in $defs/law_keys, and ids, names and lookups must round-trip.
 * Each registered law is then checked on one layer that carries every parameter key of the
 * schema's layer (each law reads the ones it needs): its analytic derivatives against central
 * differences, no stress at the thermal stretch, its modulus bound against the small-strain
 * tangent, its closed-form width against dW/dl2 = 0, and its fast path against the general
 * evaluation. A new law file is tested by this file without an edit. */

#include <jansson.h>
#include <math.h>
#include <string.h>

#include "unit.h"
#include "velum/law.h"
#include "velum/material.h"

#define T0 293.15

static json_t *schema(void)
{
    json_error_t e;
    json_t *s = json_loads(vl_scene_schema_text(), 0, &e);
    EXPECT(s != NULL);
    return s;
}

static const json_t *defs(const json_t *s, const char *name)
{
    return json_object_get(json_object_get(s, "$defs"), name);
}

/* every string of the enum, "laminate" aside, names a registered law, and every registered law
 * is in the enum */
static void same_names(const json_t *en, int with_laminate)
{
    EXPECT(json_is_array(en));
    size_t i;
    const json_t *v;
    int n = 0;
    int laminate = 0;
    json_array_foreach(en, i, v) {
        const char *name = json_string_value(v);
        if (name != NULL && strcmp(name, "laminate") == 0) {
            laminate = 1;
            continue;
        }
        n++;
        enum vl_law id = vl_law_lookup(name);
        if (id == VL_LAW_NONE)
            fprintf(stderr, "schema law \"%s\" has no registry entry\n", name);
        EXPECT(id != VL_LAW_NONE);
    }
    EXPECT(laminate == with_laminate);
    for (int k = 0; k < vl_law_count(); k++) {
        int found = 0;
        json_array_foreach(en, i, v) {
            const char *name = json_string_value(v);
            found += name != NULL && strcmp(name, vl_law_at(k)->name) == 0;
        }
        if (found != 1)
            fprintf(stderr, "registered law \"%s\" is %d times in the schema enum\n",
                    vl_law_at(k)->name, found);
        EXPECT(found == 1);
    }
    EXPECT(n == vl_law_count());
}

/* does one of $defs/law_keys' "if" clauses name the law (const or enum)? */
static int has_keys(const json_t *law_keys, const char *name)
{
    size_t i;
    const json_t *clause;
    json_array_foreach(json_object_get(law_keys, "allOf"), i, clause) {
        const json_t *law = json_object_get(
            json_object_get(json_object_get(clause, "if"), "properties"), "law");
        const char *c = json_string_value(json_object_get(law, "const"));
        if (c != NULL && strcmp(c, name) == 0)
            return 1;
        size_t j;
        const json_t *v;
        json_array_foreach(json_object_get(law, "enum"), j, v) {
            if (strcmp(json_string_value(v), name) == 0)
                return 1;
        }
    }
    return 0;
}

TEST(schema_and_registry_agree)
{
    json_t *s = schema();
    same_names(json_object_get(json_object_get(json_object_get(defs(s, "layer"), "properties"),
                                               "law"),
                               "enum"),
               0);
    same_names(json_object_get(json_object_get(json_object_get(defs(s, "membrane_material"),
                                                               "properties"),
                                               "law"),
                               "enum"),
               1);
    for (int k = 0; k < vl_law_count(); k++) {
        if (!has_keys(defs(s, "law_keys"), vl_law_at(k)->name))
            fprintf(stderr, "law \"%s\" has no parameter rule in $defs/law_keys\n",
                    vl_law_at(k)->name);
        EXPECT(has_keys(defs(s, "law_keys"), vl_law_at(k)->name));
    }
    json_decref(s);
}

TEST(ids_names_round_trip)
{
    EXPECT(vl_law_count() >= 4);
    for (int k = 0; k < vl_law_count(); k++) {
        const struct vl_law_def *law = vl_law_at(k);
        enum vl_law id = vl_law_id_at(k);
        EXPECT(law->name != NULL && law->check != NULL && law->energy != NULL &&
               law->modulus_h != NULL);
        EXPECT(law->has_width == NULL || law->width != NULL);
        EXPECT(id != VL_LAW_NONE && id != VL_LAW_LAMINATE);
        EXPECT(vl_law_get(id) == law);
        EXPECT(vl_law_lookup(law->name) == id);
        EXPECT(strcmp(vl_law_name(id), law->name) == 0);
        for (int j = 0; j < k; j++)
            EXPECT(vl_law_id_at(j) != id && strcmp(vl_law_at(j)->name, law->name) != 0);
    }
    /* the constants of scene.h belong to the laws of those names */
    EXPECT(strcmp(vl_law_name(VL_LAW_NEO_HOOKEAN), "neo_hookean") == 0);
    EXPECT(strcmp(vl_law_name(VL_LAW_MOONEY_RIVLIN), "mooney_rivlin") == 0);
    EXPECT(strcmp(vl_law_name(VL_LAW_SVK), "saint_venant_kirchhoff") == 0);
    EXPECT(strcmp(vl_law_name(VL_LAW_ENTROPIC), "entropic") == 0);
    EXPECT(strcmp(vl_law_name(VL_LAW_LAMINATE), "laminate") == 0);
    EXPECT(vl_law_lookup("laminate") == VL_LAW_NONE);
    EXPECT(vl_law_lookup("no_such_law") == VL_LAW_NONE);
    EXPECT(vl_law_lookup(NULL) == VL_LAW_NONE);
    EXPECT(vl_law_get(VL_LAW_LAMINATE) == NULL);
    EXPECT(strcmp(vl_law_name(VL_LAW_NONE), "?") == 0);
}

/* A layer with every parameter key of the schema's layer, at values each law admits. */
static struct vl_layer any_layer(enum vl_law id)
{
    struct vl_layer L;
    memset(&L, 0, sizeof L);
    L.law = id;
    L.shear_modulus = 4e5;
    L.c1 = 1.5e5;
    L.c2 = 0.5e5;
    L.young = 1.2e6;
    L.poisson = 0.3;
    L.thickness = 1e-3;
    L.density = 1000;
    L.expansion = 2e-4;
    L.reference_temperature = T0;
    return L;
}

/* W1, W2 against central differences of W, and W11, W22, W12 against those of W1, W2. Step
 * h = 1e-5: truncation h^2 W''' / 6 ~ 1e-11 of the values at stretches of order one, rounding
 * eps W / h ~ 1e-11; 1e-6 of the derivative's scale leaves a wide margin for both and still
 * catches any wrong term (an error of one coefficient is of order one). */
static void check_derivatives(const struct vl_law_def *law, const struct vl_layer *L,
                              double l1, double l2, double theta)
{
    const double h = 1e-5;
    struct vl_mat_w w, p1, m1, p2, m2;
    memset(&w, 0, sizeof w);
    memset(&p1, 0, sizeof p1);
    memset(&m1, 0, sizeof m1);
    memset(&p2, 0, sizeof p2);
    memset(&m2, 0, sizeof m2);
    law->energy(L, l1, l2, theta, &w);
    law->energy(L, l1 + h, l2, theta, &p1);
    law->energy(L, l1 - h, l2, theta, &m1);
    law->energy(L, l1, l2 + h, theta, &p2);
    law->energy(L, l1, l2 - h, theta, &m2);
    double scale = fabs(w.W1) + fabs(w.W2) + fabs(w.W11) + fabs(w.W22) + fabs(w.W12);
    EXPECT_NEAR(w.W1, (p1.W - m1.W) / (2 * h), 1e-6 * scale);
    EXPECT_NEAR(w.W2, (p2.W - m2.W) / (2 * h), 1e-6 * scale);
    EXPECT_NEAR(w.W11, (p1.W1 - m1.W1) / (2 * h), 1e-6 * scale);
    EXPECT_NEAR(w.W22, (p2.W2 - m2.W2) / (2 * h), 1e-6 * scale);
    EXPECT_NEAR(w.W12, (p2.W1 - m2.W1) / (2 * h), 1e-6 * scale);
    EXPECT_NEAR(w.W12, (p1.W2 - m1.W2) / (2 * h), 1e-6 * scale);
}

TEST(every_law_meets_its_contract)
{
    for (int k = 0; k < vl_law_count(); k++) {
        const struct vl_law_def *law = vl_law_at(k);
        struct vl_layer L = any_layer(vl_law_id_at(k));
        EXPECT(law->check(&L));
        const double thetas[] = {T0, T0 + 40.0};
        for (int t = 0; t < 2; t++) {
            double lt = vl_law_lt(&L, thetas[t]);
            check_derivatives(law, &L, 1.3 * lt, 0.9 * lt, thetas[t]);
            check_derivatives(law, &L, 1.1 * lt, 1.05 * lt, thetas[t]);
            /* stress free at the thermal stretch: W1 = W2 = 0 to rounding of the terms */
            struct vl_mat_w w0;
            memset(&w0, 0, sizeof w0);
            law->energy(&L, lt, lt, thetas[t], &w0);
            double m = law->modulus_h(&L);
            EXPECT_NEAR(w0.W1, 0.0, 1e-12 * m);
            EXPECT_NEAR(w0.W2, 0.0, 1e-12 * m);
            /* closed-form width: the lateral stress W2 vanishes there (to the rounding of its
             * terms, each of order modulus_h) */
            if (law->width != NULL && (law->has_width == NULL || law->has_width(&L))) {
                double wd = law->width(&L, 1.25 * lt, lt);
                struct vl_mat_w ew;
                memset(&ew, 0, sizeof ew);
                law->energy(&L, 1.25 * lt, wd, thetas[t], &ew);
                EXPECT(wd > 0.0 && wd < 1.25 * lt);
                EXPECT_NEAR(ew.W2, 0.0, 1e-12 * m);
            }
        }
        /* the modulus bound is the small-strain plane-stress tangent W11 at the reference */
        struct vl_mat_w w1;
        memset(&w1, 0, sizeof w1);
        law->energy(&L, 1.0, 1.0, T0, &w1);
        EXPECT_REL(law->modulus_h(&L), w1.W11, 1e-12);
    }
}

/* The fast path gives the general evaluation's relaxed energy and Piola resultant (equal to
 * rounding: the closed forms and the principal-stretch route differ in operation order only,
 * so 1e-10 of the stress scale bounds the difference at these moderate stretches). */
TEST(every_fast_path_matches_the_general_evaluation)
{
    for (int k = 0; k < vl_law_count(); k++) {
        const struct vl_law_def *law = vl_law_at(k);
        if (law->taut == NULL)
            continue;
        struct vl_mem_material m;
        memset(&m, 0, sizeof m);
        m.law = vl_law_id_at(k);
        m.wrinkling = 1;
        m.n_layers = 1;
        m.layers[0] = any_layer(m.law);
        struct vl_mat_plan plan;
        struct vl_error err;
        memset(&err, 0, sizeof err);
        EXPECT(vl_mat_plan_init(&plan, &m, &err) == VL_OK);
        const double f1[3] = {1.12, 0.03, 0.01};
        const double f2[3] = {-0.02, 1.10, 0.02};
        struct vl_mat_taut t;
        EXPECT(vl_mat_taut_init(&plan, T0, &t) == 1);
        double P1[3] = {0}, P2[3] = {0}, W = NAN, L1 = 0, J2 = 0;
        EXPECT(vl_mat_taut_eval(&t, f1, f2, P1, P2, &W, &L1, &J2) == 1);
        struct vl_mat_eval e;
        vl_mat_eval(&plan, f1, f2, T0, NULL, &e);
        EXPECT(e.state == VL_TAUT);
        double sc = plan.modulus_h;
        EXPECT_NEAR(W, e.W, 1e-10 * sc);
        for (int i = 0; i < 3; i++) {
            EXPECT_NEAR(P1[i], e.P1[i], 1e-10 * sc);
            EXPECT_NEAR(P2[i], e.P2[i], 1e-10 * sc);
        }
    }
}

int main(void)
{
    RUN(schema_and_registry_agree);
    RUN(ids_names_round_trip);
    RUN(every_law_meets_its_contract);
    RUN(every_fast_path_matches_the_general_evaluation);
    UNIT_END();
}
