/* SPDX-License-Identifier: MIT */
/* test_mem_fast.c: the force loop's fast paths agree with the general evaluation.
 * vl_mat_eval_force (closed forms in C for taut neo-Hookean, entropic and SVK cells) against
 * vl_mat_eval over random deformations in every state and with wrinkling on and off;
 * vl_mem_forces (internal forces and pressure in one pass, stiffness bounds only on request)
 * against vl_mem_internal_forces + vl_mem_pressure_forces, and against itself with and without
 * the bounds; the four-lane cell kernel against the one-at-a-time general path, bit for bit. */
#include <stdlib.h>

#include "unit.h"
#include "velum/membrane.h"

static double rnd(unsigned *s)
{
    *s = *s * 1664525u + 1013904223u;
    return (double)(*s >> 8) / (double)(1u << 24) * 2 - 1;
}

static struct vl_mem_material material(enum vl_law law, int wrinkling)
{
    struct vl_mem_material m;
    memset(&m, 0, sizeof m);
    m.law = law;
    m.wrinkling = wrinkling;
    m.n_layers = 1;
    struct vl_layer *L = &m.layers[0];
    L->law = law;
    L->thickness = 2e-3;
    L->density = 1000;
    L->reference_temperature = 293.15;
    L->expansion = 2e-4;
    L->shear_modulus = 3e5;
    L->young = 4e9;
    L->poisson = 0.3;
    L->c1 = 1e5;
    L->c2 = 2e4;
    return m;
}

/* F = R [l1 cos, ...]: a random in-plane rotation of the reference, principal stretches (a, b)
 * and a random tilt out of the plane */
static void random_F(unsigned *s, double a, double b, double f1[3], double f2[3])
{
    double phi = 3.14159 * rnd(s), tilt = 0.7 * rnd(s), psi = 3.14159 * rnd(s);
    double c = cos(phi), sn = sin(phi);
    /* U = Q diag(a, b) Q^T in the reference plane */
    double U11 = a * c * c + b * sn * sn, U22 = a * sn * sn + b * c * c, U12 = (a - b) * c * sn;
    /* current frame: e1' = (cos psi, sin psi cos tilt, sin psi sin tilt) and e2' orthogonal */
    double e1[3] = {cos(psi), sin(psi) * cos(tilt), sin(psi) * sin(tilt)};
    double e2[3] = {-sin(psi), cos(psi) * cos(tilt), cos(psi) * sin(tilt)};
    for (int d = 0; d < 3; d++) {
        f1[d] = e1[d] * U11 + e2[d] * U12;
        f2[d] = e1[d] * U12 + e2[d] * U22;
    }
}

static double maxabs(const struct vl_mat_eval *e)
{
    double m = 0;
    for (int i = 0; i < 3; i++)
        m = fmax(m, fmax(fabs(e->P1[i]), fabs(e->P2[i])));
    return m;
}

/* Both evaluations are the same law, rearranged (the fast path works in C, the general one in
 * principal stretches): they differ by rounding only, a few ulps of the stress scale k = the
 * small-strain modulus times the stretch^3 sampled; 1e-12 of it leaves four orders of margin. */
TEST(fast_eval_matches_general)
{
    enum vl_law laws[4] = {VL_LAW_NEO_HOOKEAN, VL_LAW_ENTROPIC, VL_LAW_SVK, VL_LAW_MOONEY_RIVLIN};
    unsigned seed = 11;
    long fast_taut = 0;
    for (int li = 0; li < 4; li++) {
        for (int wr = 0; wr < 2; wr++) {
            struct vl_mem_material m = material(laws[li], wr);
            struct vl_mat_plan p;
            EXPECT(vl_mat_plan_init(&p, &m, NULL) == VL_OK);
            long states[3] = {0, 0, 0};
            for (int it = 0; it < 3000; it++) {
                double a = 1.0 + 0.6 * (rnd(&seed) + 1), b = a * (0.3 + 0.35 * (rnd(&seed) + 1));
                if (it % 7 == 0)
                    b = a * (1 - 1e-11 * (rnd(&seed) + 1)); /* equibiaxial to rounding */
                if (it % 11 == 0)
                    a = b = 0.9 + 0.05 * rnd(&seed); /* compressed: slack with wrinkling */
                if (laws[li] == VL_LAW_SVK) {
                    a = 1 + 0.02 * (a - 1); /* SVK: strains of a few percent */
                    b = 1 + 0.02 * (b - 1);
                }
                double th = 293.15 + 40 * rnd(&seed);
                double f1[3], f2[3];
                random_F(&seed, a, b, f1, f2);
                struct vl_mat_eval g, f, fb;
                double wc = -1, wf = -1;
                vl_mat_eval(&p, f1, f2, th, &wc, &g);
                vl_mat_eval_force(&p, f1, f2, th, &wf, 0, &f);
                vl_mat_eval_force(&p, f1, f2, th, &wf, 1, &fb);
                double scale = p.modulus_h * a * a * a;
                EXPECT(f.state == g.state);
                EXPECT(fb.state == g.state);
                states[g.state]++;
                EXPECT_NEAR(f.W, g.W, 1e-12 * scale);
                EXPECT_REL(f.lam[0], g.lam[0], 1e-14);
                EXPECT_REL(f.lam[1], g.lam[1], 1e-12);
                for (int i = 0; i < 3; i++) {
                    EXPECT_NEAR(f.P1[i], g.P1[i], 1e-12 * scale);
                    EXPECT_NEAR(f.P2[i], g.P2[i], 1e-12 * scale);
                    /* the bound changes nothing else, bit for bit */
                    EXPECT(fb.P1[i] == f.P1[i] && fb.P2[i] == f.P2[i]);
                }
                EXPECT(fb.W == f.W);
                /* the bounds, when asked for, are the general path's own */
                EXPECT(fb.stiffness == g.stiffness);
                EXPECT(fb.s_max == g.s_max);
                EXPECT(f.stiffness == p.modulus_h && f.s_max == 0);
                if (g.state == VL_TAUT && maxabs(&g) > 0)
                    fast_taut++;
            }
            /* every state was sampled where wrinkling makes them */
            EXPECT(states[VL_TAUT] > 100);
            if (wr) {
                EXPECT(states[VL_WRINKLED] > 100);
                EXPECT(states[VL_SLACK] > 50);
            }
        }
    }
    EXPECT(fast_taut > 1000);
}

static struct vl_geometry disk(int n1, int n2)
{
    struct vl_geometry g;
    memset(&g, 0, sizeof g);
    g.shape = VL_SHAPE_DISK;
    g.radius = 0.5;
    g.cells[0] = n1;
    g.cells[1] = n2;
    return g;
}

/* One pass with the pressure equals the two passes to rounding (the corner forces are summed in
 * another order: 1e-13 of the largest nodal force); the stiffness bounds change no force bit. */
TEST(fused_forces_match)
{
    struct vl_geometry geo = disk(4, 16);
    struct vl_mem_grid g;
    EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
    struct vl_mem_material m = material(VL_LAW_NEO_HOOKEAN, 1);
    struct vl_mat_plan p;
    EXPECT(vl_mat_plan_init(&p, &m, NULL) == VL_OK);
    size_t n3 = 3 * g.n_nodes, Q = g.n_cells * VL_MEM_QP;
    double *x = calloc(n3, sizeof *x), *fa = calloc(n3, sizeof *fa), *fb = calloc(n3, sizeof *fb),
           *fc = calloc(n3, sizeof *fc), *kq = calloc(Q, sizeof *kq), *kg = calloc(Q, sizeof *kg),
           *kq2 = calloc(Q, sizeof *kq2), *kg2 = calloc(Q, sizeof *kg2);
    unsigned seed = 5;
    /* an inflated cap with some cells compressed (wrinkled, slack) near the edge */
    for (size_t i = 0; i < g.n_nodes; i++) {
        double X = g.X[2 * i], Y = g.X[2 * i + 1], r2 = (X * X + Y * Y) / 0.25;
        double s = r2 > 0.8 ? 0.97 : 1.15;
        x[3 * i] = s * X + 0.005 * rnd(&seed);
        x[3 * i + 1] = s * Y + 0.005 * rnd(&seed);
        x[3 * i + 2] = 0.2 * (1 - r2) + 0.002 * rnd(&seed);
    }
    const double pr = 2e3;
    struct vl_mem_stats sa, sb, sc;
    double ea = vl_mem_internal_forces(&g, &p, NULL, x, fa, NULL, kq, kg, &sa);
    vl_mem_pressure_forces(&g, pr, x, fa);
    double eb = vl_mem_forces(&g, &p, NULL, x, pr, fb, NULL, kq2, kg2, &sb);
    double ec = vl_mem_forces(&g, &p, NULL, x, pr, fc, NULL, NULL, NULL, &sc);
    double fmaxv = 0;
    for (size_t k = 0; k < n3; k++)
        fmaxv = fmax(fmaxv, fabs(fa[k]));
    EXPECT(fmaxv > 0);
    for (size_t k = 0; k < n3; k++) {
        EXPECT_NEAR(fb[k], fa[k], 1e-13 * fmaxv);
        EXPECT(fc[k] == fb[k]);
    }
    EXPECT(ea == eb && eb == ec);
    for (size_t q = 0; q < Q; q++)
        EXPECT(kq[q] == kq2[q] && kg[q] == kg2[q]);
    for (int s = 0; s < 3; s++)
        EXPECT(sa.states[s] == sb.states[s] && sb.states[s] == sc.states[s]);
    EXPECT(sa.states[0] > 0 && sa.states[1] + sa.states[2] > 0);
    EXPECT(sa.max_stretch == sb.max_stretch && sa.min_taut_j == sc.min_taut_j);
    free(x);
    free(fa);
    free(fb);
    free(fc);
    free(kq);
    free(kg);
    free(kq2);
    free(kg2);
    vl_mem_grid_free(&g);
}

/* The isothermal pass of a neo-Hookean or SVK sheet takes the closed forms four sub-triangles
 * at a time (AVX2 lanes where the machine has them, else one at a time); a pass with a
 * temperature per sub-triangle (all at the reference) evaluates each one through
 * vl_mat_eval_force. Both are the same operations in the same order: the same bits in every
 * force, the energy, both stiffness bounds and the state counts, taut and wrinkled cells alike. */
static void vector_cells_case(int arcs);

TEST(vector_cells_match_general)
{
    for (int arcs = 0; arcs < 2; arcs++)
        vector_cells_case(arcs);
}

/* One case of vector_cells_match_general; arcs: the outer edge prescribed, so the rim cells'
 * quadrature points carry the curved edge's constant part F0 (vl_mem_grid_arcs; a stretch M = 1.02 I
 * of the edge, so F0 is not the reference's) in both passes. */
static void vector_cells_case(int arcs)
{
    struct vl_geometry geo = disk(4, 16);
    struct vl_mem_grid g;
    EXPECT(vl_mem_grid_build(&geo, &g, NULL) == VL_OK);
    if (arcs) {
        uint8_t *held = calloc(g.n_segs, 1);
        for (size_t k = 0; k < g.n_segs; k++)
            held[k] = 1;
        EXPECT(vl_mem_grid_arcs(&geo, held, &g, NULL) == VL_OK);
        EXPECT(g.n_arcs == g.n_segs);
        const double M[6] = {1.02, 0, 0, 0, 1.02, 0};
        for (size_t j = 0; j < g.n_arcs; j++)
            vl_mem_grid_arc_motion(&g, j, M);
        free(held);
    }
    size_t n3 = 3 * g.n_nodes, Q = g.n_cells * VL_MEM_QP;
    double *x = calloc(n3, sizeof *x), *fa = calloc(n3, sizeof *fa), *fb = calloc(n3, sizeof *fb),
           *kq = calloc(Q, sizeof *kq), *kg = calloc(Q, sizeof *kg), *kq2 = calloc(Q, sizeof *kq2),
           *kg2 = calloc(Q, sizeof *kg2), *th = calloc(Q, sizeof *th);
    enum vl_law laws[2] = {VL_LAW_NEO_HOOKEAN, VL_LAW_SVK};
    for (int li = 0; li < 2; li++) {
        struct vl_mem_material m = material(laws[li], 1);
        struct vl_mat_plan p;
        EXPECT(vl_mat_plan_init(&p, &m, NULL) == VL_OK);
        unsigned seed = 9;
        double amp = laws[li] == VL_LAW_SVK ? 0.01 : 0.15; /* SVK: strains of a percent */
        for (size_t i = 0; i < g.n_nodes; i++) {
            double X = g.X[2 * i], Y = g.X[2 * i + 1], r2 = (X * X + Y * Y) / 0.25;
            double s = r2 > 0.8 ? 0.97 : 1 + amp; /* compressed (wrinkled, slack) near the edge */
            x[3 * i] = s * X + 0.05 * amp * rnd(&seed);
            x[3 * i + 1] = s * Y + 0.05 * amp * rnd(&seed);
            x[3 * i + 2] = amp * (1 - r2) + 0.01 * amp * rnd(&seed);
        }
        for (size_t q = 0; q < Q; q++)
            th[q] = m.layers[0].reference_temperature;
        for (size_t k = 0; k < n3; k++)
            fa[k] = fb[k] = 0;
        struct vl_mem_stats sa, sb;
        double ea = vl_mem_forces(&g, &p, NULL, x, 0.0, fa, NULL, kq, kg, &sa);
        double eb = vl_mem_forces(&g, &p, th, x, 0.0, fb, NULL, kq2, kg2, &sb);
        long same = 0;
        for (size_t k = 0; k < n3; k++)
            same += fa[k] == fb[k];
        EXPECT(same == (long)n3);
        EXPECT(ea == eb);
        same = 0;
        for (size_t q = 0; q < Q; q++)
            same += kq[q] == kq2[q] && kg[q] == kg2[q];
        EXPECT(same == (long)Q);
        for (int s = 0; s < 3; s++)
            EXPECT(sa.states[s] == sb.states[s]);
        EXPECT(sa.states[0] > 100 && sa.states[1] + sa.states[2] > 0);
        EXPECT(sa.max_stretch == sb.max_stretch);
        EXPECT_REL(sa.min_taut_j, sb.min_taut_j, 1e-14); /* sqrt(J^2) against l1 l2 */
    }
    free(x);
    free(fa);
    free(fb);
    free(kq);
    free(kg);
    free(kq2);
    free(kg2);
    free(th);
    vl_mem_grid_free(&g);
}

int main(void)
{
    RUN(fast_eval_matches_general);
    RUN(fused_forces_match);
    RUN(vector_cells_match_general);
    UNIT_END();
}
