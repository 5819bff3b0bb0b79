/* SPDX-License-Identifier: MIT */
/* test_scene.c: unit tests of the scene module (vl_scene_parse and friends) on in-memory specs.
 *
 * Typed extraction (geometry, layers, loads, boundary conditions, temperature, solver, output
 * defaults per model, the peridynamic horizon and critical stretch), the problem list (every
 * problem, sorted, with pointers), study variants, temperature fields against their closed forms,
 * and the parse limits. Everything is freed, so LSan (make check) sees any leak.
 *
 * Tolerances: values copied from the spec are compared exactly (the parser stores the double it
 * read). Derived values (horizon, critical stretch, temperatures) are computed here by the closed
 * form of physics.md / contract 3 in a possibly different operation order, so they agree to a
 * few ulps: relative 1e-14. */

#include "velum/scene.h"

#include <stdlib.h>

#include "unit.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Parses text; returns the scene (NULL when rejected) and leaves the problems in *probs, which
 * the caller frees. */
static struct vl_scene *parse(const char *text, struct vl_problems *probs, int *rc_out)
{
    struct vl_scene *s = NULL;
    struct vl_error err = {0};
    vl_problems_init(probs);
    int rc = vl_scene_parse(text, strlen(text), &s, probs, &err);
    if (rc_out != NULL)
        *rc_out = rc;
    if (rc == VL_OK) {
        EXPECT(s != NULL);
        EXPECT(probs->n == 0);
    } else {
        EXPECT(s == NULL);
    }
    return s;
}

/* Parses a spec that must be valid; prints its problems when it is not. */
static struct vl_scene *parse_ok(const char *text)
{
    struct vl_problems probs;
    int rc;
    struct vl_scene *s = parse(text, &probs, &rc);
    EXPECT(rc == VL_OK);
    for (size_t i = 0; i < probs.n; i++)
        fprintf(stderr, "  unexpected problem %s: %s\n", probs.items[i].pointer,
                probs.items[i].message);
    vl_problems_free(&probs);
    return s;
}

static int has_pointer(const struct vl_problems *p, const char *ptr)
{
    for (size_t i = 0; i < p->n; i++) {
        if (strcmp(p->items[i].pointer, ptr) == 0)
            return 1;
    }
    return 0;
}

#define RECT_GEOM "\"geometry\": {\"shape\": \"rectangle\", \"width\": 1.5, \"height\": 0.5, \"cells\": [12, 4]}"
#define NH_MAT "\"material\": {\"law\": \"neo_hookean\", \"shear_modulus\": 4e5, \"thickness\": 1e-4}"

TEST(rectangle_and_defaults)
{
    struct vl_scene *s = parse_ok("{\"model\": \"membrane\", \"name\": \"strip\", " RECT_GEOM ", " NH_MAT "}");
    if (s == NULL)
        return;
    EXPECT(s->model == VL_MODEL_MEMBRANE);
    EXPECT(strcmp(s->name, "strip") == 0);
    EXPECT(s->geom.shape == VL_SHAPE_RECTANGLE);
    EXPECT(s->geom.width == 1.5);
    EXPECT(s->geom.height == 0.5);
    EXPECT(s->geom.cells[0] == 12 && s->geom.cells[1] == 4);
    EXPECT(s->mat.law == VL_LAW_NEO_HOOKEAN);
    EXPECT(s->mat.n_layers == 1);
    EXPECT(s->mat.wrinkling == 1);
    EXPECT(s->mat.layers[0].shear_modulus == 4e5);
    EXPECT(s->mat.layers[0].thickness == 1e-4);
    EXPECT(s->mat.layers[0].density == 1000);
    EXPECT(s->mat.layers[0].expansion == 0);
    EXPECT(s->mat.layers[0].reference_temperature == 293.15);
    EXPECT(s->temp.type == VL_TEMP_NONE);
    EXPECT(s->n_loads == 0 && s->n_bcs == 0);
    EXPECT(s->initial.stretch[0] == 1 && s->initial.stretch[1] == 1);
    EXPECT(s->initial.perturbation == 0);
    EXPECT(s->solver.damping == VL_DAMP_KINETIC);
    EXPECT(s->solver.tolerance == 1e-8);
    EXPECT(s->solver.max_steps == 200000);
    EXPECT(s->solver.load_steps == 1);
    EXPECT(s->solver.threads == 1);
    EXPECT(s->solver.timeout == 0);
    EXPECT(s->output.frames == 1);
    EXPECT(s->reference == VL_REF_NONE);
    EXPECT(!s->has_study);
    /* the normalized spec carries the defaults */
    const json_t *so = json_object_get(s->spec, "solver");
    EXPECT(json_real_value(json_object_get(so, "tolerance")) == 1e-8);
    EXPECT(strcmp(json_string_value(json_object_get(so, "method")), "dynamic_relaxation") == 0);
    EXPECT(json_is_true(json_object_get(json_object_get(s->spec, "material"), "wrinkling")));
    EXPECT(json_integer_value(json_object_get(s->spec, "version")) == 1);
    vl_scene_free(s);
}

TEST(disk_and_annulus_geometry)
{
    struct vl_scene *s = parse_ok(
        "{\"model\": \"membrane\", \"geometry\": {\"shape\": \"disk\", \"radius\": 0.25, \"cells\": [6, 24]}, " NH_MAT "}");
    if (s != NULL) {
        EXPECT(s->geom.shape == VL_SHAPE_DISK);
        EXPECT(s->geom.radius == 0.25);
        EXPECT(s->geom.cells[0] == 6 && s->geom.cells[1] == 24);
    }
    vl_scene_free(s);
    s = parse_ok("{\"model\": \"membrane\", \"geometry\": {\"shape\": \"annulus\", \"inner_radius\": 0.1, "
                 "\"outer_radius\": 0.4, \"cells\": [5, 40]}, " NH_MAT "}");
    if (s != NULL) {
        EXPECT(s->geom.shape == VL_SHAPE_ANNULUS);
        EXPECT(s->geom.inner_radius == 0.1 && s->geom.outer_radius == 0.4);
        EXPECT(s->geom.cells[0] == 5 && s->geom.cells[1] == 40);
    }
    vl_scene_free(s);
}

TEST(two_layer_laminate)
{
    struct vl_scene *s = parse_ok(
        "{\"model\": \"membrane\", " RECT_GEOM ", \"material\": {\"law\": \"laminate\", \"wrinkling\": false, \"layers\": ["
        "{\"law\": \"saint_venant_kirchhoff\", \"young\": 2.5e9, \"poisson\": 0.34, \"thickness\": 2.5e-5, "
        " \"density\": 1390, \"expansion\": 2e-5, \"reference_temperature\": 290},"
        "{\"law\": \"mooney_rivlin\", \"c1\": 1.5e5, \"c2\": 2e4, \"thickness\": 1e-6}]}}");
    if (s == NULL)
        return;
    EXPECT(s->mat.law == VL_LAW_LAMINATE);
    EXPECT(s->mat.wrinkling == 0);
    EXPECT(s->mat.n_layers == 2);
    const struct vl_layer *a = &s->mat.layers[0], *b = &s->mat.layers[1];
    EXPECT(a->law == VL_LAW_SVK);
    EXPECT(a->young == 2.5e9 && a->poisson == 0.34 && a->thickness == 2.5e-5);
    EXPECT(a->density == 1390 && a->expansion == 2e-5 && a->reference_temperature == 290);
    EXPECT(b->law == VL_LAW_MOONEY_RIVLIN);
    EXPECT(b->c1 == 1.5e5 && b->c2 == 2e4 && b->thickness == 1e-6);
    EXPECT(b->density == 1000 && b->expansion == 0 && b->reference_temperature == 293.15);
    /* defaults filled into each layer of the normalized spec */
    const json_t *l1 = json_array_get(json_object_get(json_object_get(s->spec, "material"), "layers"), 1);
    EXPECT(json_number_value(json_object_get(l1, "density")) == 1000);
    EXPECT(json_number_value(json_object_get(l1, "reference_temperature")) == 293.15);
    /* wrinkling off: no state field by default */
    EXPECT(!(s->output.fields & VL_FIELD_STATE));
    vl_scene_free(s);
}

TEST(loads_and_boundary)
{
    struct vl_scene *s = parse_ok(
        "{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", "
        "\"loads\": [{\"type\": \"pressure\", \"value\": 12.5, \"ramp\": 0.5},"
        "            {\"type\": \"traction\", \"edge\": \"top\", \"value\": [1, 2, 3]},"
        "            {\"type\": \"traction\", \"edge\": \"right\", \"normal\": 7},"
        "            {\"type\": \"gravity\", \"value\": [0, 0, -9.81]}],"
        "\"boundary\": [{\"edge\": \"left\", \"type\": \"fixed\"},"
        "               {\"edge\": \"bottom\", \"type\": \"displace\", \"value\": [0.1, 0.2, 0.3]},"
        "               {\"edge\": \"corners\", \"type\": \"stretch\", \"value\": [1.1, 1.2]}],"
        "\"initial\": {\"stretch\": [1.01, 1.02], \"perturbation\": 1e-6},"
        "\"solver\": {\"damping\": \"viscous\", \"load_steps\": 4, \"max_steps\": 999, \"threads\": 3, \"timeout\": 60}}");
    if (s == NULL)
        return;
    EXPECT(s->n_loads == 4);
    EXPECT(s->loads[0].type == VL_LOAD_PRESSURE && s->loads[0].value == 12.5 && s->loads[0].ramp == 0.5);
    EXPECT(s->loads[1].type == VL_LOAD_TRACTION && s->loads[1].edge == VL_EDGE_TOP && !s->loads[1].has_normal);
    EXPECT(s->loads[1].vec[0] == 1 && s->loads[1].vec[1] == 2 && s->loads[1].vec[2] == 3);
    EXPECT(s->loads[2].type == VL_LOAD_TRACTION && s->loads[2].edge == VL_EDGE_RIGHT);
    EXPECT(s->loads[2].has_normal && s->loads[2].normal == 7);
    EXPECT(s->loads[3].type == VL_LOAD_GRAVITY && s->loads[3].vec[2] == -9.81);
    EXPECT(s->loads[3].vec[0] == 0 && s->loads[3].ramp == 0);
    EXPECT(s->n_bcs == 3);
    EXPECT(s->bcs[0].edge == VL_EDGE_LEFT && s->bcs[0].type == VL_BC_FIXED);
    EXPECT(s->bcs[1].edge == VL_EDGE_BOTTOM && s->bcs[1].type == VL_BC_DISPLACE);
    EXPECT(s->bcs[1].value[0] == 0.1 && s->bcs[1].value[1] == 0.2 && s->bcs[1].value[2] == 0.3);
    EXPECT(s->bcs[2].edge == VL_EDGE_CORNERS && s->bcs[2].type == VL_BC_STRETCH);
    EXPECT(s->bcs[2].value[0] == 1.1 && s->bcs[2].value[1] == 1.2 && s->bcs[2].value[2] == 0);
    EXPECT(s->initial.stretch[0] == 1.01 && s->initial.stretch[1] == 1.02);
    EXPECT(s->initial.perturbation == 1e-6);
    EXPECT(s->solver.damping == VL_DAMP_VISCOUS && s->solver.load_steps == 4);
    EXPECT(s->solver.max_steps == 999 && s->solver.threads == 3 && s->solver.timeout == 60);
    vl_scene_free(s);

    s = parse_ok("{\"model\": \"membrane\", \"geometry\": {\"shape\": \"annulus\", \"inner_radius\": 0.1, "
                 "\"outer_radius\": 0.5, \"cells\": [4, 16]}, " NH_MAT ", "
                 "\"boundary\": [{\"edge\": \"inner\", \"type\": \"rotate\", \"angle\": -0.25},"
                 "               {\"edge\": \"outer\", \"type\": \"fixed\"}]}");
    if (s != NULL) {
        EXPECT(s->bcs[0].edge == VL_EDGE_INNER && s->bcs[0].type == VL_BC_ROTATE);
        EXPECT(s->bcs[0].angle == -0.25);
        EXPECT(s->bcs[1].edge == VL_EDGE_OUTER);
    }
    vl_scene_free(s);
}

#define PERI_HEAD "{\"model\": \"peridynamic\", \"geometry\": {\"shape\": \"rectangle\", \"width\": 0.02, " \
                  "\"height\": 0.01, \"spacing\": 0.001}, \"solver\": {\"end_time\": 1e-5}, "

TEST(peridynamic_horizon_and_critical_stretch)
{
    struct vl_scene *s = parse_ok(PERI_HEAD "\"material\": {\"law\": \"bond_based\", \"young\": 3e9, "
                                  "\"density\": 1200, \"thickness\": 1e-4}}");
    if (s != NULL) {
        EXPECT(s->model == VL_MODEL_PERIDYNAMIC);
        EXPECT(s->geom.spacing == 0.001);
        EXPECT(s->pmat.young == 3e9 && s->pmat.density == 1200 && s->pmat.thickness == 1e-4);
        EXPECT(s->pmat.horizon_factor == 3.015);
        EXPECT_REL(s->pmat.horizon, 3.015 * 0.001, 1e-14);
        EXPECT(!s->pmat.has_critical_stretch && !s->pmat.has_fracture_energy);
        EXPECT(!s->pmat.has_viscoelastic && !s->pmat.has_plastic);
        EXPECT(s->solver.end_time == 1e-5 && s->solver.dt_auto && s->solver.safety == 0.8);
        EXPECT(s->output.fields == (VL_FIELD_POSITION | VL_FIELD_DISPLACEMENT | VL_FIELD_VELOCITY));
        EXPECT(strcmp(json_string_value(json_object_get(json_object_get(s->spec, "solver"), "dt")), "auto") == 0);
    }
    vl_scene_free(s);

    /* horizon_factor given; fracture_energy gives s0 = sqrt(4 pi G0 / (9 E delta)) */
    s = parse_ok(PERI_HEAD "\"material\": {\"law\": \"bond_based\", \"young\": 3e9, \"density\": 1200, "
                 "\"thickness\": 1e-4, \"horizon_factor\": 4, \"fracture_energy\": 500}}");
    if (s != NULL) {
        EXPECT_REL(s->pmat.horizon, 0.004, 1e-14);
        EXPECT(s->pmat.has_fracture_energy && !s->pmat.has_critical_stretch);
        EXPECT(s->pmat.fracture_energy == 500);
        EXPECT_REL(s->pmat.critical_stretch, sqrt(4 * M_PI * 500 / (9 * 3e9 * 0.004)), 1e-14);
        EXPECT(s->output.fields & VL_FIELD_DAMAGE);
    }
    vl_scene_free(s);

    /* horizon given in metres: the factor follows from the spacing; critical_stretch as given */
    s = parse_ok(PERI_HEAD "\"material\": {\"law\": \"bond_based\", \"young\": 3e9, \"density\": 1200, "
                 "\"thickness\": 1e-4, \"horizon\": 0.0025, \"critical_stretch\": 0.02, "
                 "\"plastic\": {\"yield_stretch\": 0.01}}}");
    if (s != NULL) {
        EXPECT(s->pmat.horizon == 0.0025);
        EXPECT_REL(s->pmat.horizon_factor, 2.5, 1e-14);
        EXPECT(s->pmat.has_critical_stretch && s->pmat.critical_stretch == 0.02);
        EXPECT(s->pmat.has_plastic && s->pmat.yield_stretch == 0.01 && s->pmat.hardening == 0);
        EXPECT(s->output.fields == (VL_FIELD_POSITION | VL_FIELD_DISPLACEMENT | VL_FIELD_VELOCITY |
                                    VL_FIELD_DAMAGE | VL_FIELD_PLASTIC_STRETCH));
    }
    vl_scene_free(s);

    s = parse_ok(PERI_HEAD "\"material\": {\"law\": \"bond_based\", \"young\": 3e9, \"density\": 1200, "
                 "\"thickness\": 1e-4, \"viscoelastic\": {\"relaxed_fraction\": 0.3, \"relaxation_time\": 1e-4}}, "
                 "\"temperature\": {\"type\": \"uniform\", \"value\": 250}}");
    if (s != NULL) {
        EXPECT(s->pmat.has_viscoelastic);
        EXPECT(s->pmat.relaxed_fraction == 0.3 && s->pmat.relaxation_time == 1e-4);
        EXPECT(s->output.fields == (VL_FIELD_POSITION | VL_FIELD_DISPLACEMENT | VL_FIELD_VELOCITY |
                                    VL_FIELD_TEMPERATURE));
    }
    vl_scene_free(s);
}

TEST(output_fields_default_per_model)
{
    /* membrane, wrinkling on, with a temperature field */
    struct vl_scene *s = parse_ok("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", "
                                  "\"temperature\": {\"type\": \"uniform\", \"value\": 300}}");
    if (s != NULL) {
        EXPECT(s->output.fields == (VL_FIELD_POSITION | VL_FIELD_DISPLACEMENT | VL_FIELD_STATE |
                                    VL_FIELD_TENSION | VL_FIELD_STRETCH | VL_FIELD_TEMPERATURE));
        /* written into the normalized spec, in bit order */
        const json_t *f = json_object_get(json_object_get(s->spec, "output"), "fields");
        EXPECT(json_array_size(f) == 6);
        EXPECT(strcmp(json_string_value(json_array_get(f, 0)), "position") == 0);
        EXPECT(strcmp(json_string_value(json_array_get(f, 5)), "temperature") == 0);
    }
    vl_scene_free(s);
    /* asked for: exactly those */
    s = parse_ok("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", "
                 "\"output\": {\"fields\": [\"tension\", \"position\"], \"frames\": 7}}");
    if (s != NULL) {
        EXPECT(s->output.fields == (VL_FIELD_TENSION | VL_FIELD_POSITION));
        EXPECT(s->output.frames == 7);
    }
    vl_scene_free(s);
}

static double radial_closed_form(double ti, double to, double a, double b, double r)
{
    return ti + (to - ti) * log(r / a) / log(b / a);
}

TEST(temperature_fields_closed_forms)
{
    const double origin[2] = {0, 0};
    struct vl_scene *s = parse_ok("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT "}");
    if (s != NULL)
        EXPECT(vl_scene_temperature_at(s, origin, 281.5) == 281.5); /* none: the fallback */
    vl_scene_free(s);

    s = parse_ok("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", "
                 "\"temperature\": {\"type\": \"uniform\", \"value\": 333}}");
    if (s != NULL) {
        const double X[2] = {1.2, 0.3};
        EXPECT(s->temp.type == VL_TEMP_UNIFORM);
        EXPECT(vl_scene_temperature_at(s, X, 0) == 333);
    }
    vl_scene_free(s);

    s = parse_ok("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", "
                 "\"temperature\": {\"type\": \"linear\", \"value\": 300, \"gradient\": [20, -40]}}");
    if (s != NULL) {
        EXPECT(s->temp.type == VL_TEMP_LINEAR);
        EXPECT(s->temp.gradient[0] == 20 && s->temp.gradient[1] == -40);
        const double pts[3][2] = {{0, 0}, {1.5, 0}, {0.75, 0.5}};
        for (int i = 0; i < 3; i++)
            EXPECT_REL(vl_scene_temperature_at(s, pts[i], 0), 300 + 20 * pts[i][0] - 40 * pts[i][1], 1e-14);
    }
    vl_scene_free(s);

    s = parse_ok("{\"model\": \"membrane\", \"geometry\": {\"shape\": \"annulus\", \"inner_radius\": 0.1, "
                 "\"outer_radius\": 0.4, \"cells\": [4, 16]}, " NH_MAT ", "
                 "\"temperature\": {\"type\": \"radial\", \"inner\": 360, \"outer\": 300}}");
    if (s != NULL) {
        EXPECT(s->temp.type == VL_TEMP_RADIAL && s->temp.inner == 360 && s->temp.outer == 300);
        const double a[2] = {0.1, 0}, b[2] = {0, -0.4}, g[2] = {0.2 / sqrt(2.0), 0.2 / sqrt(2.0)};
        const double m[2] = {-0.25, 0.1};
        EXPECT_REL(vl_scene_temperature_at(s, a, 0), 360, 1e-14);
        EXPECT_REL(vl_scene_temperature_at(s, b, 0), 300, 1e-14);
        /* at the geometric mean radius sqrt(ab) = 0.2 the log profile is halfway */
        EXPECT_REL(vl_scene_temperature_at(s, g, 0), 330, 1e-14);
        EXPECT_REL(vl_scene_temperature_at(s, m, 0),
                   radial_closed_form(360, 300, 0.1, 0.4, hypot(m[0], m[1])), 1e-14);
    }
    vl_scene_free(s);

    s = parse_ok("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", "
                 "\"temperature\": {\"type\": \"gaussian\", \"ambient\": 290, \"peak\": 400, "
                 "\"center\": [0.5, 0.25], \"width\": 0.1}}");
    if (s != NULL) {
        EXPECT(s->temp.type == VL_TEMP_GAUSSIAN);
        const double c[2] = {0.5, 0.25}, w[2] = {0.5, 0.35}, f[2] = {0.8, 0.45};
        EXPECT_REL(vl_scene_temperature_at(s, c, 0), 400, 1e-14);
        /* at one width from the centre: ambient + (peak - ambient) / e */
        EXPECT_REL(vl_scene_temperature_at(s, w, 0), 290 + 110 * exp(-1.0), 1e-14);
        double r2 = 0.3 * 0.3 + 0.2 * 0.2;
        EXPECT_REL(vl_scene_temperature_at(s, f, 0), 290 + 110 * exp(-r2 / 0.01), 1e-14);
    }
    vl_scene_free(s);
}

TEST(problems_all_at_once_and_sorted)
{
    struct vl_problems probs;
    int rc;
    /* three schema mistakes, written out of pointer order */
    struct vl_scene *s = parse("{\"model\": \"membrane\", \"zeta\": 1, "
                               "\"geometry\": {\"shape\": \"rectangle\", \"width\": -1, \"height\": 0.5, \"cells\": [12, 4]}, "
                               "\"material\": {\"law\": \"neo_hookean\", \"shear_modulus\": 4e5, \"thickness\": \"thin\"}}",
                               &probs, &rc);
    EXPECT(rc == VL_ESPEC && s == NULL);
    EXPECT(probs.n == 3);
    if (probs.n == 3) {
        EXPECT(strcmp(probs.items[0].pointer, "/geometry/width") == 0);
        EXPECT(strcmp(probs.items[1].pointer, "/material/thickness") == 0);
        EXPECT(strcmp(probs.items[2].pointer, "/zeta") == 0);
        EXPECT(strcmp(probs.items[2].message, "unknown key") == 0);
    }
    EXPECT(!probs.syntax);
    vl_problems_free(&probs);

    /* cross-field problems together: radii order, a conflicting edge, a traction on a
     * prescribed edge */
    s = parse("{\"model\": \"membrane\", \"geometry\": {\"shape\": \"annulus\", \"inner_radius\": 0.5, "
              "\"outer_radius\": 0.4, \"cells\": [4, 16]}, " NH_MAT ", "
              "\"loads\": [{\"type\": \"traction\", \"edge\": \"outer\", \"normal\": 1}],"
              "\"boundary\": [{\"edge\": \"outer\", \"type\": \"fixed\"}, {\"edge\": \"outer\", \"type\": \"fixed\"}]}",
              &probs, &rc);
    EXPECT(rc == VL_ESPEC && s == NULL);
    EXPECT(probs.n == 3);
    EXPECT(has_pointer(&probs, "/boundary/1/edge"));
    EXPECT(has_pointer(&probs, "/geometry/inner_radius"));
    EXPECT(has_pointer(&probs, "/loads/0/edge"));
    for (size_t i = 1; i < probs.n; i++)
        EXPECT(strcmp(probs.items[i - 1].pointer, probs.items[i].pointer) <= 0);
    vl_problems_free(&probs);

    /* temperature below 0 K somewhere on the sheet (linear field, rectangle corner) */
    s = parse("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", "
              "\"temperature\": {\"type\": \"linear\", \"value\": 100, \"gradient\": [-100, 0]}}",
              &probs, &rc);
    EXPECT(rc == VL_ESPEC && probs.n == 1 && has_pointer(&probs, "/temperature"));
    vl_problems_free(&probs);
}

TEST(parse_limits)
{
    struct vl_problems probs;
    int rc;
    struct vl_scene *s = parse("{\"model\": ", &probs, &rc);
    EXPECT(rc == VL_ESPEC && probs.syntax && probs.n == 1 && has_pointer(&probs, ""));
    vl_problems_free(&probs);

    s = parse("{\"model\": \"membrane\", \"model\": \"membrane\", " RECT_GEOM ", " NH_MAT "}", &probs, &rc);
    EXPECT(rc == VL_ESPEC && !probs.syntax && probs.n == 1);
    EXPECT(probs.n == 1 && strstr(probs.items[0].message, "duplicate") != NULL);
    vl_problems_free(&probs);

    s = parse("[1, 2]", &probs, &rc);
    EXPECT(rc == VL_ESPEC && probs.n == 1 && !probs.syntax);
    vl_problems_free(&probs);

    s = parse("{\"model\": \"membrane\", \"geometry\": {\"shape\": \"rectangle\", \"width\": NaN, "
              "\"height\": 0.5, \"cells\": [12, 4]}, " NH_MAT "}", &probs, &rc);
    EXPECT(rc == VL_ESPEC && probs.syntax);
    vl_problems_free(&probs);

    /* one byte over the size limit, whatever it holds */
    size_t n = VL_SPEC_MAX_BYTES + 1;
    char *big = malloc(n);
    EXPECT(big != NULL);
    if (big != NULL) {
        memset(big, ' ', n);
        big[0] = '{';
        big[n - 1] = '}';
        struct vl_error err = {0};
        vl_problems_init(&probs);
        s = NULL;
        rc = vl_scene_parse(big, n, &s, &probs, &err);
        EXPECT(rc == VL_ESPEC && s == NULL && probs.n == 1);
        vl_problems_free(&probs);
        free(big);
    }

    /* depth: the spec object plus 32 nested arrays is 33 levels */
    char deep[512];
    int off = snprintf(deep, sizeof deep, "{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", \"name\": ");
    for (int i = 0; i < 32; i++)
        deep[off++] = '[';
    for (int i = 0; i < 32; i++)
        deep[off++] = ']';
    deep[off++] = '}';
    deep[off] = '\0';
    s = parse(deep, &probs, &rc);
    EXPECT(rc == VL_ESPEC && probs.n == 1 && has_pointer(&probs, ""));
    EXPECT(probs.n == 1 && strstr(probs.items[0].message, "nested") != NULL);
    vl_problems_free(&probs);
}

TEST(study_variant)
{
    struct vl_scene *s = parse_ok("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", "
                                  "\"loads\": [{\"type\": \"pressure\", \"value\": 5}],"
                                  "\"boundary\": [{\"edge\": \"all\", \"type\": \"fixed\"}],"
                                  "\"study\": {\"parameter\": \"geometry.cells\", \"values\": [[4, 2], [8, 4]]}}");
    if (s == NULL)
        return;
    EXPECT(s->has_study);
    EXPECT(strcmp(s->study_parameter, "geometry.cells") == 0);
    EXPECT(json_array_size(s->study_values) == 2);
    /* the values are borrowed from the normalized spec */
    EXPECT(s->study_values == json_object_get(json_object_get(s->spec, "study"), "values"));

    json_t *v = json_pack("[ii]", 16, 8);
    json_t *var = vl_scene_study_variant(s->spec, "geometry.cells", v);
    EXPECT(var != NULL);
    if (var != NULL) {
        EXPECT(json_object_get(var, "study") == NULL);
        EXPECT(json_equal(json_object_get(json_object_get(var, "geometry"), "cells"), v));
        /* a deep copy: the scene's spec is untouched */
        const json_t *cells = json_object_get(json_object_get(s->spec, "geometry"), "cells");
        EXPECT(json_integer_value(json_array_get(cells, 0)) == 12);
        EXPECT(json_object_get(s->spec, "study") != NULL);
        /* the variant is itself a valid spec */
        struct vl_scene *t = NULL;
        struct vl_problems probs;
        struct vl_error err = {0};
        vl_problems_init(&probs);
        EXPECT(vl_scene_from_json(var, &t, &probs, &err) == VL_OK);
        if (t != NULL)
            EXPECT(t->geom.cells[0] == 16 && t->geom.cells[1] == 8 && !t->has_study);
        vl_scene_free(t);
        vl_problems_free(&probs);
        /* vl_scene_from_json borrows: our reference is the only one */
        EXPECT(var->refcount == 1);
        json_decref(var);
    }
    json_decref(v);

    /* an array index in the path, and a missing object created on the way */
    v = json_real(7.5);
    var = vl_scene_study_variant(s->spec, "loads.0.value", v);
    EXPECT(var != NULL);
    if (var != NULL)
        EXPECT(json_real_value(json_object_get(json_array_get(json_object_get(var, "loads"), 0), "value")) == 7.5);
    json_decref(var);
    var = vl_scene_study_variant(s->spec, "reference.solution", v);
    EXPECT(var != NULL);
    if (var != NULL)
        EXPECT(json_equal(json_object_get(json_object_get(var, "reference"), "solution"), v));
    json_decref(var);
    /* bad paths */
    EXPECT(vl_scene_study_variant(s->spec, "name.x", v) == NULL);      /* through a string */
    EXPECT(vl_scene_study_variant(s->spec, "loads.3.value", v) == NULL); /* index out of range */
    EXPECT(vl_scene_study_variant(s->spec, "loads.first", v) == NULL);   /* not an index */
    json_decref(v);
    vl_scene_free(s);

    /* a study value that makes the spec invalid is reported under /study/values/i */
    struct vl_problems probs;
    int rc;
    s = parse("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", "
              "\"study\": {\"parameter\": \"geometry.cells\", \"values\": [[4, 2], [0, 4], [8, 4]]}}",
              &probs, &rc);
    EXPECT(rc == VL_ESPEC && probs.n == 1 && has_pointer(&probs, "/study/values/1"));
    vl_problems_free(&probs);
}

TEST(names_and_schema_text)
{
    EXPECT(strcmp(vl_edge_name(VL_EDGE_LEFT), "left") == 0);
    EXPECT(strcmp(vl_edge_name(VL_EDGE_INNER), "inner") == 0);
    EXPECT(strcmp(vl_edge_name(VL_EDGE_ALL), "all") == 0);
    EXPECT(strcmp(vl_edge_name(VL_EDGE_COUNT), "?") == 0);
    EXPECT(strcmp(vl_law_name(VL_LAW_SVK), "saint_venant_kirchhoff") == 0);
    EXPECT(strcmp(vl_law_name(VL_LAW_LAMINATE), "laminate") == 0);
    EXPECT(strcmp(vl_reference_name(VL_REF_LAME_ANNULUS), "lame_annulus") == 0);
    EXPECT(strcmp(vl_reference_name(VL_REF_GRIFFITH), "griffith") == 0);
    json_error_t e;
    json_t *schema = json_loads(vl_scene_schema_text(), 0, &e);
    EXPECT(schema != NULL);
    EXPECT(strcmp(json_string_value(json_object_get(schema, "$schema")),
                  "https://json-schema.org/draft/2020-12/schema") == 0);
    json_decref(schema);
    vl_scene_free(NULL); /* free accepts NULL */
}

TEST(reference_fit)
{
    struct vl_scene *s = parse_ok(
        "{\"model\": \"membrane\", \"geometry\": {\"shape\": \"disk\", \"radius\": 0.2, \"cells\": [4, 16]}, "
        "\"material\": {\"law\": \"saint_venant_kirchhoff\", \"young\": 2e9, \"poisson\": 0.3, \"thickness\": 1e-4}, "
        "\"loads\": [{\"type\": \"pressure\", \"value\": 10}], \"boundary\": [{\"edge\": \"outer\", \"type\": \"fixed\"}], "
        "\"reference\": {\"solution\": \"hencky\"}}");
    if (s != NULL)
        EXPECT(s->reference == VL_REF_HENCKY);
    vl_scene_free(s);
    struct vl_problems probs;
    int rc;
    s = parse("{\"model\": \"membrane\", " RECT_GEOM ", " NH_MAT ", \"reference\": {\"solution\": \"hencky\"}}",
              &probs, &rc);
    EXPECT(rc == VL_ESPEC && probs.n == 1 && has_pointer(&probs, "/reference/solution"));
    vl_problems_free(&probs);
}

int main(void)
{
    RUN(rectangle_and_defaults);
    RUN(disk_and_annulus_geometry);
    RUN(two_layer_laminate);
    RUN(loads_and_boundary);
    RUN(peridynamic_horizon_and_critical_stretch);
    RUN(output_fields_default_per_model);
    RUN(temperature_fields_closed_forms);
    RUN(problems_all_at_once_and_sorted);
    RUN(parse_limits);
    RUN(study_variant);
    RUN(names_and_schema_text);
    RUN(reference_fit);
    UNIT_END();
}
