/* SPDX-License-Identifier: MIT */
/* test_reactions.c: unit tests of the reaction record (velum/reactions.h,
 * solver/output/reactions.c): held nodes grouped by boundary, the force, moment about the
 * current centroid and mean displacement of each, the balance, samples and their thinning,
 * frames that were never set (NaN), the curve preview.svg draws (which boundary, against what),
 * report.reactions and history.csv read back as text. */

#include "velum/output_extra.h"
#include "velum/reactions.h"

#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include "unit.h"

/* A scene with two boundaries (0 fixed on the left, 1 displaced on the right) and one load. */
static void scene2(struct vl_scene *s)
{
    memset(s, 0, sizeof *s);
    s->n_bcs = 2;
    s->bcs[0].type = VL_BC_FIXED;
    s->bcs[0].edge = VL_EDGE_LEFT;
    s->bcs[1].type = VL_BC_DISPLACE;
    s->bcs[1].edge = VL_EDGE_RIGHT;
    s->n_loads = 1;
    s->loads[0].type = VL_LOAD_TRACTION;
}

/* Four nodes: 0 and 2 held by boundary 1 (registered out of order), 1 by boundary 0, 3 free. */
static struct vl_react *make(size_t frames)
{
    struct vl_scene s;
    scene2(&s);
    struct vl_react *r = NULL;
    struct vl_error err = {0};
    EXPECT(vl_react_new(&s, frames, &r, &err) == VL_OK);
    EXPECT(vl_react_hold(r, 1, 2, &err) == VL_OK);
    EXPECT(vl_react_hold(r, 0, 1, &err) == VL_OK);
    EXPECT(vl_react_hold(r, 1, 0, &err) == VL_OK);
    EXPECT(vl_react_hold(r, 2, 3, &err) == VL_EINTERNAL); /* no boundary 2 */
    EXPECT(vl_react_ready(r, &err) == VL_OK);
    return r;
}

static const double X[8] = {1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.5, 0.5};

/* Positions: node 0 at (1.5, 0, 0), node 2 at (1.5, 1, 0) (boundary 1 moved by 0.5 in x). */
static void positions(double x[12], double u)
{
    for (int i = 0; i < 4; i++) {
        x[3 * i] = X[2 * i] + (i == 0 || i == 2 ? u : 0.0);
        x[3 * i + 1] = X[2 * i + 1];
        x[3 * i + 2] = 0.0;
    }
}

/* Support forces: boundary 1 pulls node 0 by (f, 1) and node 2 by (f, -1); boundary 0 holds
 * node 1 with (-2 f, 0). */
static void forces(struct vl_react *r, double f)
{
    const int32_t *nodes;
    double *force;
    const size_t *first;
    size_t n = vl_react_held(r, &nodes, &force, &first);
    EXPECT(n == 3 && first[0] == 0 && first[1] == 1 && first[2] == 3);
    EXPECT(nodes[0] == 1 && nodes[1] == 2 && nodes[2] == 0); /* grouped, node order kept */
    for (size_t k = 0; k < n; k++) {
        double *o = force + 3 * k;
        o[2] = 0.0;
        if (nodes[k] == 1) {
            o[0] = -2.0 * f;
            o[1] = 0.0;
        } else {
            o[0] = f;
            o[1] = nodes[k] == 0 ? 1.0 : -1.0;
        }
    }
}

TEST(sums_moment_balance)
{
    struct vl_react *r = make(3);
    double x[12];
    positions(x, 0.5);
    forces(r, 3.0);
    const double load[3] = {0.5, 0.0, 0.0};
    vl_react_eval(r, 1.0, 10.0, x, X, load, NULL);
    struct vl_error err = {0};
    EXPECT(vl_react_sample(r, &err) == VL_OK);
    /* boundary 1: force (6, 0, 0); centroid (1.5, 0.5): node 0 at (0, -0.5) with (3, 1) and node
     * 2 at (0, 0.5) with (3, -1): moment z = (0*1 - (-0.5)*3) + (0*(-1) - 0.5*3) = 0 */
    EXPECT_NEAR(vl_react_value(r, 0, 1, 0, 0), 6.0, 0.0);
    EXPECT_NEAR(vl_react_value(r, 0, 1, 0, 1), 0.0, 0.0);
    EXPECT_NEAR(vl_react_value(r, 0, 1, 1, 2), 0.0, 1e-15);
    EXPECT_NEAR(vl_react_value(r, 0, 1, 2, 0), 0.5, 1e-15);
    EXPECT_NEAR(vl_react_value(r, 0, 0, 0, 0), -6.0, 0.0);
    EXPECT_NEAR(vl_react_value(r, 0, -1, 0, 0), 0.5, 0.0);
    /* balance |-6 + 6 + 0.5| / 6 */
    json_t *rep = vl_react_report(r);
    EXPECT(rep != NULL);
    EXPECT_NEAR(json_real_value(json_object_get(rep, "balance_error")), 0.5 / 6.0, 1e-15);
    json_t *b1 = json_array_get(json_object_get(rep, "boundaries"), 1);
    EXPECT(strcmp(json_string_value(json_object_get(b1, "type")), "displace") == 0);
    EXPECT(json_integer_value(json_object_get(b1, "nodes")) == 2);
    json_decref(rep);
    /* a torque: both of boundary 1's forces along +y at x offsets 0 would give none; turn them
     * into (0, +1) and (0, -1) at y offsets -0.5 and 0.5 and add an x lever */
    positions(x, 0.5);
    x[0] = 2.0; /* node 0 at (2, 0): centroid (1.75, 0.5); lever (0.25, -0.5) */
    forces(r, 0.0);
    vl_react_eval(r, 2.0, 20.0, x, X, load, NULL);
    /* node 0: (0.25, -0.5) x (0, 1) = 0.25; node 2: (-0.25, 0.5) x (0, -1) = 0.25 */
    EXPECT(vl_react_sample(r, &err) == VL_OK);
    EXPECT_NEAR(vl_react_value(r, 1, 1, 1, 2), 0.5, 1e-15);
    vl_react_free(r);
}

TEST(frames_thinning)
{
    struct vl_react *r = make(3);
    double x[12];
    positions(x, 0.0);
    const double load[3] = {0.0, 0.0, 0.0};
    struct vl_error err = {0};
    for (int k = 0; k < 5; k++) {
        forces(r, (double)k);
        vl_react_eval(r, (double)k, (double)k, x, X, load, NULL);
        EXPECT(vl_react_sample(r, &err) == VL_OK);
    }
    vl_react_frame(r, 0);
    vl_react_thin(r); /* keeps samples 0, 2, 4 */
    EXPECT(vl_react_samples(r) == 3);
    EXPECT_NEAR(vl_react_time(r, 1), 2.0, 0.0);
    EXPECT_NEAR(vl_react_value(r, 2, 1, 0, 0), 8.0, 0.0);
    EXPECT(isnan(vl_react_value(r, 3, 1, 0, 0)));
    EXPECT(isnan(vl_react_value(r, 0, 2, 0, 0))); /* no boundary 2 */
    vl_react_fill_frames(r, 1);
    vl_react_free(r);
}

TEST(curve)
{
    struct vl_react *r = make(1);
    double x[12];
    const double load[3] = {0.0, 0.0, 0.0};
    struct vl_error err = {0};
    struct vl_preview_curve c;
    double *buf = NULL;
    char text[3][VL_REACT_TEXT];
    EXPECT(vl_react_curve(r, 0, &c, &buf, text, &err) == VL_OK && c.n == 0 && buf == NULL);
    for (int k = 0; k < 3; k++) {
        positions(x, 0.25 * k);
        forces(r, (double)k);
        vl_react_eval(r, 0.5 * k, (double)k, x, X, load, NULL);
        EXPECT(vl_react_point(r, &err) == VL_OK);
    }
    /* boundaries 0 and 1 carry 2k in x; only boundary 1 moves: its curve against its x
     * displacement */
    EXPECT(vl_react_curve(r, 0, &c, &buf, text, &err) == VL_OK);
    EXPECT(c.n == 3 && buf != NULL);
    EXPECT(strstr(c.title, "boundary 1 (right, displace)") != NULL);
    EXPECT(strstr(c.xlabel, "displacement x") != NULL);
    EXPECT(strcmp(c.ylabel, "force x (N)") == 0);
    EXPECT_NEAR(c.x[2], 0.5, 0.0);
    EXPECT_NEAR(c.y[2], 4.0, 0.0);
    free(buf);
    /* dynamics: against time */
    EXPECT(vl_react_curve(r, 1, &c, &buf, text, &err) == VL_OK);
    EXPECT(strcmp(c.xlabel, "time (s)") == 0 && c.x[2] == 1.0);
    free(buf);
    vl_react_free(r);
}

TEST(history_csv)
{
    char dir[] = "/tmp/velum-test-reactions-XXXXXX";
    EXPECT(mkdtemp(dir) != NULL);
    struct vl_react *r = make(1);
    double x[12];
    positions(x, 0.0);
    const double load[3] = {1.0, 2.0, 3.0};
    struct vl_error err = {0};
    struct vl_history_row rows[2] = {{0, 0, 0.1, 1.0, 0, 0, 0, 1}, {5, 1, 0.2, NAN, 0, 0, 0, 1}};
    for (int k = 0; k < 2; k++) {
        forces(r, 1.5);
        vl_react_eval(r, (double)k, 5.0 * k, x, X, load, NULL);
        EXPECT(vl_react_sample(r, &err) == VL_OK);
    }
    EXPECT(vl_history_csv_write(dir, rows, 2, r, &err) == VL_OK);
    char path[128];
    snprintf(path, sizeof path, "%s/history.csv", dir);
    FILE *f = fopen(path, "r");
    char line[4096];
    EXPECT(f != NULL && fgets(line, sizeof line, f) != NULL);
    EXPECT(strncmp(line, "step,time,wall_seconds,residual,kinetic_energy,strain_energy,"
                         "external_work,dt,boundary_0_force_x,", 97) == 0);
    EXPECT(strstr(line, ",load_0_force_z,balance\n") != NULL);
    EXPECT(f != NULL && fgets(line, sizeof line, f) != NULL);
    EXPECT(strncmp(line, "0,0,0.10000000000000001,1,0,0,0,1,-3,", 37) == 0);
    EXPECT(f != NULL && fgets(line, sizeof line, f) != NULL);
    EXPECT(strncmp(line, "5,1,0.20000000000000001,,0,", 27) == 0); /* NaN: an empty field */
    if (f != NULL)
        fclose(f);
    /* without reactions: the /history members only */
    EXPECT(vl_history_csv_write(dir, rows, 2, NULL, &err) == VL_OK);
    f = fopen(path, "r");
    EXPECT(f != NULL && fgets(line, sizeof line, f) != NULL);
    EXPECT(strcmp(line, "step,time,wall_seconds,residual,kinetic_energy,strain_energy,"
                        "external_work,dt\n") == 0);
    if (f != NULL)
        fclose(f);
    unlink(path);
    rmdir(dir);
    vl_react_free(r);
}

int main(void)
{
    RUN(sums_moment_balance);
    RUN(frames_thinning);
    RUN(curve);
    RUN(history_csv);
    UNIT_END();
}
