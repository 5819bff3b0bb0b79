/* SPDX-License-Identifier: MIT */
/* test_peri_kernels.c: the fast bond kernels (regular 8-node blocks in vector lanes, rsqrt with
 * refinement, fused multiply-add, fixed-chunk sums) against a straightforward double-precision
 * loop kept here as the reference, and their independence of the thread count.
 *
 * - Energy-conservation case (physics.md P8: a free plate released from an out-of-plane bump,
 *   elastic bonds, 1000 velocity-Verlet steps at half the stable step): the total energy of the
 *   fast run stays within 1e-6 of the reference run's, relative to the initial energy (issue 6's
 *   limit). The two differ only by round-off in each bond force (1/|eta| to about 1e-16 instead
 *   of a correctly rounded division), which the chaotic-free linear-ish dynamics carry at about
 *   that level; 1e-6 leaves room for the growth of round-off over 1000 steps, not for an error.
 * - Threads: the same scene with 1 and 2 threads gives bitwise the same positions, velocities,
 *   energies and bond history (fracture and viscoelastic bonds included): each node's force is
 *   computed by one thread from its own bonds, and every sum over nodes is made per fixed chunk
 *   of VL_PERI_CHUNK nodes and added in chunk order; so are the reaction rows (each held node's
 *   support force, the rate of momentum and the drag) of scenes with held edges and loads.
 * - Stored energy made in the step: vl_peri_step_deferred_energy's value is bitwise the one
 *   vl_peri_strain_energy computes after the step (summed in the force pass for every law, also
 *   where bonds break during it), and its steps are bitwise vl_peri_step_deferred's; the deferred
 *   steps (the pending half kick, its kinetic energy and the drift in one pass) give bitwise
 *   vl_peri_step's positions, velocities and kinetic energies.
 * - Follower pressure made in the bond pass (the elastic kernels' F e1 x F e2 from pattern
 *   coefficients, pressure.h) against the pressure's own one-node-at-a-time least squares,
 *   forced by wrapping the same kernel in another function: see
 *   kernel_pressure_matches_node_sums.
 * - Chunk claims (vl_peri_claim: a thread that finishes its run takes the chunks the others have
 *   not reached): every chunk is taken once, by any team size, and all by thread 0 when thread 1
 *   comes late (claims_take_every_chunk_once).
 * - The fused pass (fused.h: the drift and the kernel in one region, each chunk's kernel waiting
 *   for the drifts of the chunks it reads): bitwise the kernel after a full copy of the
 *   positions, with the structure-of-arrays copy poisoned (NaN) before it, so that a kernel that
 *   read a chunk before its drift gives NaN forces; thread 1's first drift is held back 20 ms,
 *   so that thread 0 reaches the chunks that read it first (fused_pass_waits_for_drifts). */
#include "unit.h"

#ifdef _OPENMP
#include <omp.h>
#endif
#include <stdlib.h>

#include "velum/peri.h"
#include "peri_fixture.h"
#include "../../solver/peri/peri_react.h"
#include "../../solver/peri/fused.h"

#include <math.h>
#include <string.h>

static struct vl_scene *scene_plate(double W, double dx, double m)
{
    struct vl_scene *s = peri_scene_rect(W, W, dx, m);
    s->initial.perturbation = 2e-4;
    s->solver.safety = 0.5;
    return s;
}

/* The reference: elastic bonds, one node at a time, every bond from the CSR arrays, each
 * quantity as physics.md 5.1 writes it (h^2 A_i A_j beta c s eta/|eta|), correctly rounded. */
static double ref_kernel(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                         double *energy)
{
    (void)dt;
    const double hh = p->thickness * p->thickness;
    for (size_t i = 0; i < p->n; i++) {
        double f[3] = {0.0, 0.0, 0.0};
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            size_t j = (size_t)p->nbr[k];
            double e[3];
            for (int c = 0; c < 3; c++)
                e[c] = st->y[3 * j + c] - st->y[3 * i + c];
            double r = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
            double s = r * vl_peri_bond_inv_len(p, k) - 1.0;
            double w = hh * p->area[i] * p->area[j] * vl_peri_bond_beta(p, k);
            for (int c = 0; c < 3; c++)
                f[c] += w * p->c * s * e[c] / r;
        }
        for (int c = 0; c < 3; c++)
            st->f[3 * i + c] = f[c];
    }
    if (energy != NULL)
        *energy = vl_peri_strain_energy(p, st) - st->contact_energy;
    return 0.0;
}

TEST(fast_kernel_matches_reference_loop)
{
    struct vl_scene *s = scene_plate(0.03, 0.0005, 3.015); /* 60 x 60 nodes */
    struct vl_peri_plan *pf = NULL, *pr = NULL;
    struct vl_peri_state *sf = NULL, *sr = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &pf, &err) == VL_OK);
    EXPECT(vl_peri_plan_new(s, 1, &pr, &err) == VL_OK);
    EXPECT(pf->fast != NULL); /* the interior runs in blocks */
    pr->kernel = ref_kernel;
    EXPECT(vl_peri_state_new(pf, s, &sf, &err) == VL_OK);
    EXPECT(vl_peri_state_new(pr, s, &sr, &err) == VL_OK);
    /* forces of the first evaluation: round-off apart */
    double fbig = 0.0, dmax = 0.0;
    for (size_t q = 0; q < 3 * pf->n; q++) {
        fbig = fbig > fabs(sr->f[q]) ? fbig : fabs(sr->f[q]);
        dmax = dmax > fabs(sf->f[q] - sr->f[q]) ? dmax : fabs(sf->f[q] - sr->f[q]);
    }
    EXPECT(dmax <= 1e-9 * fbig); /* cancellation in s = |eta|/|xi| - 1 at s ~ 1e-4 */
    double dt = 0.5 * vl_peri_dt_stable(pf);
    double e0 = vl_peri_kinetic_energy(pr, sr) + vl_peri_strain_energy(pr, sr);
    EXPECT(e0 > 0.0);
    double worst = 0.0, drift = 0.0;
    for (int step = 1; step <= 1000; step++) {
        vl_peri_step(pf, sf, dt);
        vl_peri_step(pr, sr, dt);
        if (step % 100 == 0) {
            double ef = vl_peri_kinetic_energy(pf, sf) + vl_peri_strain_energy(pf, sf);
            double er = vl_peri_kinetic_energy(pr, sr) + vl_peri_strain_energy(pr, sr);
            worst = fmax(worst, fabs(ef - er) / e0);
            drift = fmax(drift, fabs(er - e0) / e0);
        }
    }
    printf("  fast vs reference loop: energy difference %.2e of E0 (reference drift %.2e)\n", worst,
           drift);
    EXPECT(worst <= 1e-6);
    vl_peri_state_free(sf);
    vl_peri_state_free(sr);
    vl_peri_plan_free(pf);
    vl_peri_plan_free(pr);
    free(s);
}

/* Runs `steps` steps with `threads` threads; returns the state (caller frees with the plan). */
static void run_threads(struct vl_scene *s, int threads, int steps, struct vl_peri_plan **pp,
                        struct vl_peri_state **sp, double *energy)
{
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, threads, pp, &err) == VL_OK);
    EXPECT(vl_peri_state_new(*pp, s, sp, &err) == VL_OK);
    double dt = 0.8 * vl_peri_dt_stable(*pp);
    for (int k = 0; k < steps; k++)
        vl_peri_step(*pp, *sp, dt);
    *energy = vl_peri_kinetic_energy(*pp, *sp) + vl_peri_strain_energy(*pp, *sp) +
              (*sp)->dissipated;
}

/* Whether the reaction rows of two runs of s (1 and 2 threads) at their last step are bitwise
 * equal: every held node's support force, the rate of momentum and the drag. */
static int same_reactions(struct vl_scene *s, const struct vl_peri_plan *p1,
                          const struct vl_peri_state *s1, const struct vl_peri_plan *p2,
                          const struct vl_peri_state *s2)
{
    struct vl_peri_react r1, r2;
    struct vl_error err = {0};
    EXPECT(vl_peri_react_init(&r1, s, p1, 0, &err) == VL_OK);
    EXPECT(vl_peri_react_init(&r2, s, p2, 0, &err) == VL_OK);
    EXPECT(r1.r != NULL && r2.r != NULL);
    vl_peri_react_eval(&r1, s, p1, s1, 200);
    vl_peri_react_eval(&r2, s, p2, s2, 200);
    const int32_t *n1, *n2;
    double *f1, *f2;
    const size_t *b1, *b2;
    size_t held = vl_react_held(r1.r, &n1, &f1, &b1);
    int same = held == vl_react_held(r2.r, &n2, &f2, &b2) &&
               memcmp(f1, f2, 3 * held * sizeof *f1) == 0 &&
               memcmp(r1.rate, r2.rate, sizeof r1.rate) == 0 &&
               memcmp(r1.drag, r2.drag, sizeof r1.drag) == 0;
    printf("  reactions: %zu held nodes, rate of momentum (%.6g, %.6g, %.6g) N, 1 and 2 threads "
           "%s\n", held, r1.rate[0], r1.rate[1], r1.rate[2], same ? "bitwise equal" : "DIFFER");
    vl_peri_react_free(&r1);
    vl_peri_react_free(&r2);
    return same;
}

static void check_threads(struct vl_scene *s, const char *what)
{
    struct vl_peri_plan *p1 = NULL, *p2 = NULL;
    struct vl_peri_state *s1 = NULL, *s2 = NULL;
    double e1, e2;
    run_threads(s, 1, 200, &p1, &s1, &e1);
    run_threads(s, 2, 200, &p2, &s2, &e2);
    size_t n = p1->n, nb = p1->nb;
    int same = memcmp(s1->y, s2->y, 3 * n * sizeof(double)) == 0 &&
               memcmp(s1->v, s2->v, 3 * n * sizeof(double)) == 0 && e1 == e2 &&
               s1->dissipated == s2->dissipated;
    if (s1->alive != NULL)
        same &= memcmp(s1->alive, s2->alive, nb) == 0;
    if (s1->d != NULL)
        same &= memcmp(s1->d, s2->d, nb * sizeof(double)) == 0;
    if (s1->s_p != NULL)
        same &= memcmp(s1->s_p, s2->s_p, nb * sizeof(double)) == 0 &&
                memcmp(s1->kappa, s2->kappa, nb * sizeof(double)) == 0;
    /* the impactor: its motion, the force on it and the penalty energy (zero without one) */
    same &= memcmp(s1->imp_x, s2->imp_x, sizeof s1->imp_x) == 0 &&
            memcmp(s1->imp_v, s2->imp_v, sizeof s1->imp_v) == 0 &&
            memcmp(s1->imp_f, s2->imp_f, sizeof s1->imp_f) == 0 &&
            s1->contact_energy == s2->contact_energy;
    if (s->n_bcs > 0 || s->n_loads > 0)
        same &= same_reactions(s, p1, s1, p2, s2);
    printf("  %s: 1 and 2 threads %s (broken fraction %.3f, contact energy %.3g J)\n", what,
           same ? "bitwise equal" : "DIFFER", vl_peri_broken_fraction(p1, s1),
           s1->contact_energy);
    EXPECT(same);
    vl_peri_state_free(s1);
    vl_peri_state_free(s2);
    vl_peri_plan_free(p1);
    vl_peri_plan_free(p2);
}

/* The history laws the kernel tests switch on (SLS: 40% relaxed, 1 us; plastic: yield at 1e-3
 * with 10% hardening), the other one off. */
static void set_viscoelastic(struct vl_scene *s)
{
    s->pmat.has_plastic = 0;
    s->pmat.has_viscoelastic = 1;
    s->pmat.relaxed_fraction = 0.4;
    s->pmat.relaxation_time = 1e-6;
}

static void set_plastic(struct vl_scene *s)
{
    s->pmat.has_viscoelastic = 0;
    s->pmat.has_plastic = 1;
    s->pmat.yield_stretch = 1e-3;
    s->pmat.hardening = 0.1;
}

/* Whether, at some step of `steps` (1 thread), nodes of two chunks touched the impactor at once
 * (the nodes within its radius of its centre, as the force pass saw them: after a step, y and
 * the centre are those of the step's force evaluation); prints the sphere's speed at the end. */
static int contact_spans_chunks(struct vl_scene *s, int steps)
{
    struct vl_peri_plan *p = NULL;
    struct vl_peri_state *st = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    EXPECT(vl_peri_state_new(p, s, &st, &err) == VL_OK);
    const double dt = 0.8 * vl_peri_dt_stable(p), R = p->imp.radius;
    int both = 0;
    size_t most = 0;
    for (int k = 0; k < steps; k++) {
        vl_peri_step(p, st, dt);
        size_t in[2] = {0, 0};
        for (size_t i = 0; i < p->n; i++) {
            double r2 = 0.0;
            for (int c = 0; c < 3; c++)
                r2 += (st->y[3 * i + c] - st->imp_x[c]) * (st->y[3 * i + c] - st->imp_x[c]);
            if (r2 < R * R && i / VL_PERI_CHUNK < 2)
                in[i / VL_PERI_CHUNK]++;
        }
        both |= in[0] > 0 && in[1] > 0;
        most = in[0] + in[1] > most ? in[0] + in[1] : most;
    }
    printf("  impactor: at most %zu nodes in contact, in two chunks at once: %s; sphere's speed "
           "%.2f m/s at the end (50 at the start)\n", most, both ? "yes" : "no",
           -st->imp_v[2]);
    vl_peri_state_free(st);
    vl_peri_plan_free(p);
    return both;
}

TEST(threads_give_the_same_result)
{
    struct vl_scene *s = scene_plate(0.02, 0.0005, 3.015);
    check_threads(s, "elastic");
    /* a bump large enough that bonds break during the run */
    s->initial.perturbation = 1.2e-3;
    s->pmat.has_critical_stretch = 1;
    s->pmat.critical_stretch = 2e-3;
    check_threads(s, "elastic+fracture");
    set_viscoelastic(s);
    check_threads(s, "viscoelastic+fracture");
    set_plastic(s);
    check_threads(s, "plastic+fracture");
    free(s);
    /* an impactor whose contact spans two chunks of nodes (the 41 x 41 lattice's first chunk
     * ends in row 24; the sphere of 4 spacings covers rows 20-29 at x 15-20 mm), each chunk on
     * its own thread, with gravity (which the impactor keeps out of the fused body force) */
    s = scene_plate(0.02, 0.0005, 3.015);
    struct vl_load *imp = &s->loads[s->n_loads++];
    imp->type = VL_LOAD_IMPACTOR;
    imp->radius = 0.002;
    imp->mass = 0.01;
    imp->position[0] = 0.0175;
    imp->position[1] = 0.0122;
    imp->position[2] = 0.002 + 5e-5;
    imp->velocity[2] = -50.0;
    EXPECT(contact_spans_chunks(s, 200));
    check_threads(s, "elastic+impactor");
    struct vl_load *g = &s->loads[s->n_loads++];
    g->type = VL_LOAD_GRAVITY;
    g->vec[2] = -9.81;
    check_threads(s, "elastic+impactor+gravity");
    free(s);
    /* reaction rows, whose free-node sums run on both threads: a fixed left edge under gravity
     * (whole nodes held), then the left edge held in x and y only and the right edge pulled (a
     * prescribed component beside a free one); the edges cross both chunks */
    s = scene_plate(0.02, 0.0005, 3.015);
    s->n_bcs = 1;
    s->bcs[0].edge = VL_EDGE_LEFT;
    s->bcs[0].type = VL_BC_FIXED;
    g = &s->loads[s->n_loads++];
    g->type = VL_LOAD_GRAVITY;
    g->vec[2] = -9.81;
    check_threads(s, "elastic, fixed edge, gravity");
    s->n_loads = 0;
    s->n_bcs = 2;
    s->bcs[0].components = 3u;
    s->bcs[1].edge = VL_EDGE_RIGHT;
    s->bcs[1].type = VL_BC_VELOCITY;
    s->bcs[1].value[0] = 2.0;
    check_threads(s, "elastic, edge held in x and y, pulled edge");
    free(s);
}

/* Block-ordered history (vl_peri_history_map): viscoelastic and plastic bonds run in the
 * regular blocks with their history loaded and stored as vectors. The same scene with the blocks
 * switched off (every node in the CSR node loop, history in CSR order) must give the same motion
 * and, bond by bond through the map, the same history. The two differ by the blocks' round-off
 * (1/|eta| from rsqrt and a third-order step, fused multiply-adds: about 1e-16 relative in |eta|, so
 * about 1e-13 in a stretch of 1e-3), carried over 200 steps; 1e-9 of the largest value leaves
 * room for that growth, while a history entry read from the wrong bond is wrong at order 1. */
static void check_blocks_vs_nodes(struct vl_scene *s, const char *what)
{
    struct vl_peri_plan *pb = NULL, *pn = NULL;
    struct vl_peri_state *sb = NULL, *sn = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &pb, &err) == VL_OK);
    EXPECT(vl_peri_plan_new(s, 1, &pn, &err) == VL_OK);
    EXPECT(pb->fast != NULL);
    vl_peri_fast_free(pn->fast); /* the node loop everywhere */
    pn->fast = NULL;
    EXPECT(vl_peri_state_new(pb, s, &sb, &err) == VL_OK);
    EXPECT(vl_peri_state_new(pn, s, &sn, &err) == VL_OK);
    double dt = 0.8 * vl_peri_dt_stable(pb);
    for (int k = 0; k < 200; k++) {
        vl_peri_step(pb, sb, dt);
        vl_peri_step(pn, sn, dt);
    }
    double ubig = 0.0, dy = 0.0;
    for (size_t q = 0; q < 3 * pb->n; q++) {
        ubig = fmax(ubig, fabs(sn->y[q] - (q % 3 < 2 ? pn->X[2 * (q / 3) + q % 3] : 0.0)));
        dy = fmax(dy, fabs(sb->y[q] - sn->y[q]));
    }
    /* viscoelastic: d (the previous stretch is recomputed from the previous positions, which
     * are positions); plastic: s_p and kappa */
    const double *hb1 = sb->d != NULL ? sb->d : sb->s_p;
    const double *hb2 = sb->d != NULL ? sb->d : sb->kappa;
    const double *hn1 = sn->d != NULL ? sn->d : sn->s_p;
    const double *hn2 = sn->d != NULL ? sn->d : sn->kappa;
    double hbig = 0.0, dh = 0.0;
    size_t yielded = 0;
    for (size_t i = 0; i < pb->n; i++) {
        size_t base, stride, nbase, nstride;
        vl_peri_history_map(pb, i, &base, &stride);
        vl_peri_history_map(pn, i, &nbase, &nstride);
        EXPECT(nbase == pn->off[i] && nstride == 1);
        for (size_t k = 0; k < pb->off[i + 1] - pb->off[i]; k++) {
            size_t a = base + stride * k, b = nbase + k;
            hbig = fmax(hbig, fmax(fabs(hn1[b]), fabs(hn2[b])));
            dh = fmax(dh, fmax(fabs(hb1[a] - hn1[b]), fabs(hb2[a] - hn2[b])));
            yielded += sn->kappa != NULL && sn->kappa[b] > 0.0;
        }
    }
    printf("  %s: blocks vs node loop, positions %.2e of the displacement, history %.2e of its "
           "largest value (%.3g)\n", what, dy / ubig, dh / hbig, hbig);
    EXPECT(ubig > 0.0 && hbig > 0.0);
    if (sn->kappa != NULL) {
        /* the blocks' yield summary is exercised both ways: bonds that yielded and bonds that
         * never did (whose history the blocks neither read nor write) */
        printf("  %s: %.3f of the bonds yielded\n", what, (double)yielded / (double)pn->nb);
        EXPECT(yielded > 0 && yielded < pn->nb);
        EXPECT(sb->yielded != NULL);
    }
    EXPECT(dy <= 1e-9 * ubig);
    EXPECT(dh <= 1e-9 * hbig);
    vl_peri_state_free(sb);
    vl_peri_state_free(sn);
    vl_peri_plan_free(pb);
    vl_peri_plan_free(pn);
}

#define YIELD_PARTLY 8e-3 /* about 40% of the bonds of the block-history plate yield */

TEST(block_history_matches_node_loop)
{
    struct vl_scene *s = scene_plate(0.02, 0.0005, 3.015);
    s->initial.perturbation = 1.2e-3;
    set_viscoelastic(s);
    check_blocks_vs_nodes(s, "viscoelastic");
    set_plastic(s);
    check_blocks_vs_nodes(s, "plastic");
    /* a higher yield stretch: blocks none of whose bonds has yielded run the elastic loop until
     * one comes near the yield stretch, and then the plastic loop */
    s->pmat.yield_stretch = YIELD_PARTLY;
    check_blocks_vs_nodes(s, "plastic, partly elastic");
    free(s);
}

/* Steps `steps` deferred steps with the stored energy from the step (state a) and without (b),
 * and whole steps (c), `threads` threads: the energy must equal vl_peri_strain_energy of a after
 * every step, the two deferred runs must stay bitwise equal, and both bitwise c (the kinetic
 * energy a deferred step reports is c's of the step before). Returns how many bonds broke. */
static size_t last_cut; /* check_step_energy: blocks whose intact summary went to 0 */

static size_t check_step_energy(struct vl_scene *s, int threads, int steps, const char *what)
{
    struct vl_peri_plan *p = NULL;
    struct vl_peri_state *a = NULL, *b = NULL, *c = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, threads, &p, &err) == VL_OK);
    EXPECT(p->fast != NULL);
    EXPECT(vl_peri_state_new(p, s, &a, &err) == VL_OK);
    EXPECT(vl_peri_state_new(p, s, &b, &err) == VL_OK);
    EXPECT(vl_peri_state_new(p, s, &c, &err) == VL_OK);
    const double dt = 0.8 * vl_peri_dt_stable(p);
    size_t blocks0 = 0; /* blocks with every bond intact at the start */
    for (size_t i = 0; a->intact != NULL && i < p->n; i++)
        blocks0 += a->intact[i];
    int equal = 1;
    int same = 1;
    int fresh_all = 1;
    double emax = 0.0;
    for (int k = 0; k < steps; k++) {
        double e = -1.0;
        const double kc_prev = c->kinetic;
        const int fresh = vl_peri_step_deferred_energy(p, a, dt, &e);
        vl_peri_step_deferred(p, b, dt);
        vl_peri_step(p, c, dt);
        const double ref = vl_peri_strain_energy(p, a);
        equal &= e == ref;
        emax = fmax(emax, ref);
        if (k > 0)
            same &= fresh && a->kinetic == kc_prev;
        else
            fresh_all &= !fresh;
    }
    vl_peri_sync(p, a);
    vl_peri_sync(p, b);
    const size_t n = p->n;
    same &= memcmp(a->y, b->y, 3 * n * sizeof(double)) == 0 &&
            memcmp(a->v, b->v, 3 * n * sizeof(double)) == 0 && a->dissipated == b->dissipated &&
            memcmp(a->y, c->y, 3 * n * sizeof(double)) == 0 &&
            memcmp(a->v, c->v, 3 * n * sizeof(double)) == 0 && a->kinetic == c->kinetic &&
            a->dissipated == c->dissipated;
    if (a->alive != NULL)
        same &= memcmp(a->alive, b->alive, p->nb) == 0 && memcmp(a->alive, c->alive, p->nb) == 0;
    const size_t broken = (size_t)(vl_peri_broken_fraction(p, a) * (double)p->nb + 0.5);
    /* the blocks' intact summary, which the elastic kernels test instead of the flags, must be
     * what the flags say after the run (vl_peri_alive_changed recomputes it) */
    size_t cut = 0;
    int summary = 1;
    if (a->intact != NULL) {
        uint8_t *kept = malloc(n);
        EXPECT(kept != NULL);
        memcpy(kept, a->intact, n);
        vl_peri_alive_changed(p, a);
        summary = memcmp(kept, a->intact, n) == 0;
        for (size_t i = 0; i < n; i++)
            cut += a->intact[i];
        cut = blocks0 - cut; /* blocks whose summary went from 1 to 0 */
        free(kept);
    }
    printf("  %s, %d thread(s): step energy %s vl_peri_strain_energy (up to %.3g J), steps %s, "
           "%zu bonds broken, %zu blocks with a broken bond (summary %s)\n", what, threads,
           equal ? "bitwise" : "DIFFERS FROM", emax,
           same ? "bitwise equal (deferred with and without, whole steps)" : "DIFFER", broken, cut,
           a->intact == NULL ? "none: bonds break in the lanes" : summary ? "matches the flags"
                                                                         : "STALE");
    EXPECT(summary);
    last_cut = cut;
    EXPECT(emax > 0.0);
    EXPECT(equal);
    EXPECT(same);
    EXPECT(fresh_all);
    vl_peri_state_free(a);
    vl_peri_state_free(b);
    vl_peri_state_free(c);
    vl_peri_plan_free(p);
    return broken;
}

TEST(step_energy_matches_energy_pass)
{
    struct vl_scene *s = scene_plate(0.02, 0.0005, 3.015);
    check_step_energy(s, 1, 60, "elastic");
    s->initial.perturbation = 1.2e-3;
    s->pmat.has_critical_stretch = 1;
    s->pmat.critical_stretch = 2e-3;
    for (int t = 1; t <= 2; t++)
        EXPECT(check_step_energy(s, t, 120, "elastic+fracture") > 0);
    /* a plate pulled at 2 m/s by its right edge (left edge fixed): the bonds of the nodes of no
     * block (the bands along the left and right edges) break during the run, not at t = 0 */
    struct vl_scene *u = scene_plate(0.02, 0.0005, 3.015);
    u->initial.perturbation = 1e-5;
    u->pmat.has_critical_stretch = 1;
    u->pmat.critical_stretch = 2e-3;
    u->n_bcs = 2;
    u->bcs[0].edge = VL_EDGE_LEFT;
    u->bcs[0].type = VL_BC_FIXED;
    u->bcs[1].edge = VL_EDGE_RIGHT;
    u->bcs[1].type = VL_BC_VELOCITY;
    u->bcs[1].value[0] = 2.0;
    for (int t = 1; t <= 2; t++) {
        EXPECT(check_step_energy(u, t, 200, "elastic+fracture, pulled") > 0);
        EXPECT(last_cut > 0); /* blocks lost bonds during the run: the summary was kept */
    }
    /* viscoelastic bonds (summed in the force pass too): the single nodes' bonds in the lanes
     * break mid-run */
    set_viscoelastic(u);
    for (int t = 1; t <= 2; t++)
        EXPECT(check_step_energy(u, t, 200, "viscoelastic+fracture, pulled") > 0);
    set_plastic(u); /* the blocks none of whose bonds has yielded run the elastic loop */
    u->pmat.yield_stretch = YIELD_PARTLY;
    for (int t = 1; t <= 2; t++)
        EXPECT(check_step_energy(u, t, 200, "plastic+fracture, pulled") > 0);
    free(u);
    /* thermal stretch: a linear temperature field, so that neighbouring lanes differ */
    s->temp.type = VL_TEMP_LINEAR;
    s->temp.value = 300.0;
    s->temp.gradient[0] = 2000.0;
    s->pmat.expansion = 1e-5;
    s->pmat.reference_temperature = 300.0;
    EXPECT(check_step_energy(s, 2, 120, "elastic+fracture+thermal") > 0);
    set_viscoelastic(s);
    EXPECT(check_step_energy(s, 2, 120, "viscoelastic+fracture+thermal") > 0);
    set_plastic(s);
    EXPECT(check_step_energy(s, 2, 120, "plastic+fracture+thermal") > 0);
    set_viscoelastic(s);
    s->temp.type = VL_TEMP_NONE;
    s->pmat.expansion = 0.0;
    for (int t = 1; t <= 2; t++)
        EXPECT(check_step_energy(s, t, 60, "viscoelastic+fracture") > 0);
    s->pmat.has_critical_stretch = 0;
    check_step_energy(s, 1, 60, "viscoelastic");
    s->pmat.has_critical_stretch = 1;
    set_plastic(s);
    for (int t = 1; t <= 2; t++)
        EXPECT(check_step_energy(s, t, 60, "plastic+fracture") > 0);
    s->pmat.yield_stretch = YIELD_PARTLY;
    EXPECT(check_step_energy(s, 2, 60, "plastic+fracture, partly elastic") > 0);
    s->pmat.has_critical_stretch = 0;
    check_step_energy(s, 1, 60, "plastic, partly elastic");
    free(s);
}

/* The elastic kernel behind a function pointer the pressure does not know: the pressure then
 * takes its own pass (the least-squares sums of pressure.c, one node or one run of eight lanes
 * at a time), on the same bond forces bitwise. */
static vl_peri_kernel elastic_kernel;
static double unfused_kernel(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt,
                             double *energy)
{
    return elastic_kernel(p, st, dt, energy);
}

static void break_line(const struct vl_peri_plan *p, struct vl_peri_state *st)
{
    for (size_t i = 0; i < p->n; i++) {
        for (size_t k = p->off[i]; k < p->off[i + 1]; k++) {
            const size_t j = (size_t)p->nbr[k];
            const double yi = p->X[2 * i + 1] - 0.02, yj = p->X[2 * j + 1] - 0.02;
            const double xm = 0.5 * (p->X[2 * i] + p->X[2 * j]);
            if (yi * yj < 0.0 && xm > 0.012 && xm < 0.02)
                st->alive[k] = 0;
        }
    }
    vl_peri_alive_changed(p, st);
}

/* A pressurised plate (1 kPa, a bump and a shear so that the normals vary node to node; with
 * fracture, a notch of broken bonds) run both ways. The two compute F = A K^-1 with the same
 * bonds in another order: F e1 = sum (beta A_j (K^-1 xi)_x) eta against (sum beta A_j eta xi^T)
 * K^-1. Per node that is ~28 rounded terms whose magnitudes sum to a few times |F e1| ~ 1, so
 * the normals differ by ~28 x 4 x 2^-53 ~ 1e-14 relative; 1e-11 of p A_i on the first force
 * leaves a margin for it, while a wrong or missing coefficient (one bond of 28) is off by
 * ~1e-2 of p A_i. Over 300 steps the motions then agree to round-off grown by the dynamics:
 * 1e-8 of the largest displacement. */
static void check_pressure(struct vl_scene *s, const char *what)
{
    struct vl_peri_plan *pf = NULL, *pu = NULL;
    struct vl_peri_state *sf = NULL, *su = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &pf, &err) == VL_OK);
    EXPECT(vl_peri_plan_new(s, 1, &pu, &err) == VL_OK);
    elastic_kernel = pu->kernel;
    pu->kernel = unfused_kernel;
    EXPECT(vl_peri_state_new(pf, s, &sf, &err) == VL_OK);
    EXPECT(vl_peri_state_new(pu, s, &su, &err) == VL_OK);
    EXPECT(sf->press_n != NULL && su->press_n == NULL);
    if (sf->alive != NULL) {
        /* a crack of broken bonds inside blocks: bonds across y = 0.02 m for x in (0.012,
         * 0.02) m, then the forces again */
        break_line(pf, sf);
        break_line(pu, su);
        vl_peri_forces(pf, sf, 0.0);
        vl_peri_forces(pu, su, 0.0);
    }
    const double pa = s->loads[0].value * pf->area[0];
    double worst = 0.0;
    for (size_t q = 0; q < 3 * pf->n; q++)
        worst = fmax(worst, fabs(sf->f[q] - su->f[q]) / pa);
    const double dt = 0.5 * vl_peri_dt_stable(pf);
    for (int step = 0; step < 300; step++) {
        vl_peri_step(pf, sf, dt);
        vl_peri_step(pu, su, dt);
    }
    double umax = 0.0, dmax = 0.0;
    for (size_t i = 0; i < pf->n; i++) {
        for (int c = 0; c < 3; c++) {
            const double X = c < 2 ? pf->X[2 * i + c] : 0.0;
            umax = fmax(umax, fabs(su->y[3 * i + c] - X));
            dmax = fmax(dmax, fabs(sf->y[3 * i + c] - su->y[3 * i + c]));
        }
    }
    printf("  pressure %s: first force %.2e of p A, after 300 steps %.2e of the largest "
           "displacement %.3e m\n", what, worst, dmax / umax, umax);
    EXPECT(worst <= 1e-11);
    EXPECT(umax > 0.0 && dmax <= 1e-8 * umax);
    vl_peri_state_free(sf);
    vl_peri_state_free(su);
    vl_peri_plan_free(pf);
    vl_peri_plan_free(pu);
}

TEST(kernel_pressure_matches_node_sums)
{
    struct vl_scene *s = scene_plate(0.03, 0.0005, 3.015); /* 60 x 60 nodes */
    s->n_loads = 1;
    s->loads[0].type = VL_LOAD_PRESSURE;
    s->loads[0].value = 1000.0;
    s->initial.stretch[0] = 1.002;
    s->initial.stretch[1] = 0.999;
    check_pressure(s, "elastic");
    s->pmat.has_critical_stretch = 1;
    s->pmat.critical_stretch = 3e-3;
    s->geom.n_notches = 1;
    s->geom.notches[0].from[0] = 0.0;
    s->geom.notches[0].from[1] = 0.015;
    s->geom.notches[0].to[0] = 0.01;
    s->geom.notches[0].to[1] = 0.015;
    check_pressure(s, "elastic+fracture, notched");
    free(s);
}

/* The same plate's run with the pressure as its only load (the kernel puts p A_i (F e1 x F e2)
 * into f and keeps it as the external force: dynamics.c kfe) and with a second pressure of 0
 * Pa after it (which changes no force: the pressure pass adds the first and sets fe, as without
 * the shortcut). The shortcut computes the same products and sums in the same order, so the
 * two runs agree bitwise: positions, velocities, forces, kinetic energy, external work,
 * dissipation, after every deferred step and every sync; through the ramp (the first steps see
 * a pressure of 0, then a rising one) and with 1 and 2 threads. */
static void check_pressure_shortcut(struct vl_scene *s, int threads, const char *what)
{
    struct vl_peri_plan *pa = NULL, *pb = NULL;
    struct vl_peri_state *sa = NULL, *sb = NULL;
    struct vl_error err = {0};
    struct vl_scene *s2 = malloc(sizeof *s2);
    EXPECT(s2 != NULL);
    *s2 = *s;
    s2->n_loads = 2;
    s2->loads[1] = s->loads[0];
    s2->loads[1].value = 0.0;
    EXPECT(vl_peri_plan_new(s, threads, &pa, &err) == VL_OK);
    EXPECT(vl_peri_plan_new(s2, threads, &pb, &err) == VL_OK);
    EXPECT(vl_peri_state_new(pa, s, &sa, &err) == VL_OK);
    EXPECT(vl_peri_state_new(pb, s2, &sb, &err) == VL_OK);
    EXPECT(sa->press_k != 0 && sb->press_k == 0); /* the shortcut on one side only */
    const double dt = 0.5 * vl_peri_dt_stable(pa);
    const size_t n3 = 3 * pa->n * sizeof(double);
    int same = 1;
    for (int step = 1; step <= 200; step++) {
        /* deferred steps (the kernel's external work is completed in the next drift), synced
         * every tenth (then by the sync) */
        vl_peri_step_deferred(pa, sa, dt);
        vl_peri_step_deferred(pb, sb, dt);
        if (step % 10 == 0) {
            vl_peri_sync(pa, sa);
            vl_peri_sync(pb, sb);
        }
        same &= memcmp(sa->y, sb->y, n3) == 0 && memcmp(sa->v, sb->v, n3) == 0 &&
                memcmp(sa->f, sb->f, n3) == 0 && sa->kinetic == sb->kinetic &&
                sa->external_work == sb->external_work && sa->dissipated == sb->dissipated;
    }
    printf("  pressure in the kernel, %s, %d thread(s): external work %.6e J, %s\n", what,
           threads, sa->external_work, same ? "bitwise the pressure pass's" : "DIFFERENT");
    EXPECT(same);
    EXPECT(sa->external_work > 0.0); /* the pressure did work */
    vl_peri_state_free(sa);
    vl_peri_state_free(sb);
    vl_peri_plan_free(pa);
    vl_peri_plan_free(pb);
    free(s2);
}

TEST(kernel_pressure_force_matches_pressure_pass)
{
    struct vl_scene *s = scene_plate(0.03, 0.0005, 3.015); /* 60 x 60 nodes */
    s->n_loads = 1;
    s->loads[0].type = VL_LOAD_PRESSURE;
    s->loads[0].value = 1000.0;
    s->initial.stretch[0] = 1.002;
    s->initial.stretch[1] = 0.999;
    struct vl_peri_plan *p = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 1, &p, &err) == VL_OK);
    s->loads[0].ramp = 50.0 * 0.5 * vl_peri_dt_stable(p); /* reached after 50 of 200 steps */
    vl_peri_plan_free(p);
    check_pressure_shortcut(s, 1, "elastic, ramped");
    check_pressure_shortcut(s, 2, "elastic, ramped");
    s->pmat.has_critical_stretch = 1;
    s->pmat.critical_stretch = 3e-3;
    s->geom.n_notches = 1;
    s->geom.notches[0].from[0] = 0.0;
    s->geom.notches[0].from[1] = 0.015;
    s->geom.notches[0].to[0] = 0.01;
    s->geom.notches[0].to[1] = 0.015;
    check_pressure_shortcut(s, 1, "elastic+fracture, notched");
    free(s);
}

/* Each chunk of a claims loop is taken exactly once: by 2 threads as they come, by a team of 1
 * (every run), and by thread 0 alone, from its vl_peri_thread_chunks run's first, when thread 1
 * starts only after thread 0 has found no chunk left (which chunks each thread takes otherwise
 * depends on timing). */
#define EXPECT_SAY(cond, ...)                                                                   \
    do {                                                                                        \
        if (!(cond))                                                                            \
            fprintf(stderr, __VA_ARGS__);                                                       \
        EXPECT(cond);                                                                           \
    } while (0)

static void claims_case(const struct vl_peri_plan *p, int team, int late, const char *what)
{
    const size_t nch = (p->n + VL_PERI_CHUNK - 1) / VL_PERI_CHUNK;
    int *by = calloc(nch, sizeof *by); /* claims per chunk, tagged 1 + thread */
    size_t taken[2] = {0, 0}, first[2] = {VL_PERI_NO_CHUNK, VL_PERI_NO_CHUNK}, own[2] = {0, 0};
    int done = 0, bad = 0;
    struct vl_peri_claims cl;
    vl_peri_claims_init(p, &cl);
#pragma omp parallel num_threads(team) reduction(+ : bad)
    {
        int t = 0;
#ifdef _OPENMP
        t = omp_get_thread_num();
#endif
        size_t e;
        own[t] = vl_peri_thread_chunks(p, &e);
        if (late && t == 1) {
            for (int d = 0; !d;) {
#pragma omp atomic read
                d = done;
            }
        }
        for (size_t k = 0, c; (c = vl_peri_claim(&cl, &k)) != VL_PERI_NO_CHUNK;) {
            bad += c >= nch || by[c] != 0;
            if (c < nch)
                by[c] = 1 + t;
            if (first[t] == VL_PERI_NO_CHUNK)
                first[t] = c;
            taken[t]++;
        }
        if (t == 0) {
#pragma omp atomic write
            done = 1;
        }
    }
    size_t missing = 0;
    for (size_t c = 0; c < nch; c++)
        missing += by[c] == 0;
    EXPECT_SAY(bad == 0 && missing == 0, "%s: %d chunks taken twice or out of range, %zu never\n",
               what, bad, missing);
    EXPECT_SAY(taken[0] + taken[1] == nch, "%s: %zu + %zu chunks taken of %zu\n", what, taken[0],
               taken[1], nch);
    if (late) /* thread 0 alone: its own run first, then run 1's */
        EXPECT_SAY(taken[0] == nch && taken[1] == 0 && first[0] == own[0],
                   "%s: thread 0 took %zu of %zu, from %zu (its run from %zu)\n", what, taken[0],
                   nch, first[0], own[0]);
    free(by);
}

TEST(claims_take_every_chunk_once)
{
    struct vl_scene *s = scene_plate(0.02, 2e-4, 3.015); /* 101 x 101 nodes, 10 chunks */
    struct vl_peri_plan *p = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, 2, &p, &err) == VL_OK);
    if (p != NULL) {
        claims_case(p, 2, 0, "2 threads");
        claims_case(p, 1, 0, "a team of 1");
        claims_case(p, 2, 1, "thread 1 late");
    }
    vl_peri_plan_free(p);
    free(s);
}

/* The fused pass's pre: chunk c's positions into the copy the kernel reads (the drift's last
 * act), thread 1's first chunk 20 ms late. */
struct copy_ctx {
    const struct vl_peri_plan *p;
    struct vl_peri_state *st;
    int late, held; /* held: the late chunk was reached */
    int started;    /* thread 1 has taken a chunk: thread 0 ends its own run's drifts after */
};

static void copy_chunk(void *ctx, size_t c)
{
    struct copy_ctx *x = ctx;
    const size_t n = x->p->n, lo = c * VL_PERI_CHUNK;
    const size_t hi = lo + VL_PERI_CHUNK < n ? lo + VL_PERI_CHUNK : n;
    size_t end, first = vl_peri_thread_chunks(x->p, &end);
#ifdef _OPENMP
    if (x->late && omp_get_thread_num() == 1) {
        __atomic_store_n(&x->started, 1, __ATOMIC_RELEASE);
        if (c == first) {
            x->held = 1;
            for (double t0 = omp_get_wtime(); omp_get_wtime() - t0 < 0.02;)
                ;
        }
    }
    if (x->late && omp_get_thread_num() == 0 && c + 1 == end) /* before it could steal */
        while (!__atomic_load_n(&x->started, __ATOMIC_ACQUIRE))
            ;
#else
    (void)first;
    (void)end;
#endif
    for (size_t i = lo; i < hi; i++)
        for (int q = 0; q < 3; q++)
            x->st->work[q * n + i] = x->st->y[3 * i + q];
}

static void fused_case(struct vl_scene *s, int threads, int late, const char *what)
{
    struct vl_peri_plan *p = NULL;
    struct vl_peri_state *sa = NULL, *sb = NULL;
    struct vl_peri_fused *fz = NULL;
    struct vl_error err = {0};
    EXPECT(vl_peri_plan_new(s, threads, &p, &err) == VL_OK);
    EXPECT(p != NULL && vl_peri_state_new(p, s, &sa, &err) == VL_OK);
    EXPECT(p != NULL && vl_peri_state_new(p, s, &sb, &err) == VL_OK);
    EXPECT(p != NULL && vl_peri_fused_new(p, &fz) == VL_OK && fz != NULL);
    if (sa == NULL || sb == NULL || fz == NULL)
        goto done;
    const double dt = 0.8 * vl_peri_dt_stable(p);
    double ea = 0.0, eb = 0.0;
    sa->work_current = 0; /* the kernel copies every position first */
    const double da = p->kernel(p, sa, dt, &ea);
    for (size_t i = 0; i < 3 * p->n; i++)
        sb->work[i] = NAN;
    struct copy_ctx cx = {p, sb, late, 0, 0};
    const double db = vl_peri_fused_pass(p, sb, dt, &eb, copy_chunk, &cx, fz);
    int finite = 1;
    for (size_t i = 0; i < 3 * p->n; i++)
        finite &= isfinite(sb->f[i]);
    EXPECT_SAY(finite && memcmp(sa->f, sb->f, 3 * p->n * sizeof *sa->f) == 0,
               "%s: forces differ (all finite: %d)\n", what, finite);
    EXPECT_SAY(memcmp(&da, &db, sizeof da) == 0 && memcmp(&ea, &eb, sizeof ea) == 0,
               "%s: dissipation %.17g / %.17g, energy %.17g / %.17g\n", what, da, db, ea, eb);
    if (late && threads > 1)
        EXPECT_SAY(cx.held, "%s: thread 1 never drifted its first chunk\n", what);
done:
    vl_peri_fused_free(fz);
    vl_peri_state_free(sa);
    vl_peri_state_free(sb);
    vl_peri_plan_free(p);
}

TEST(fused_pass_waits_for_drifts)
{
    struct vl_scene *s = scene_plate(0.02, 2e-4, 3.015); /* 101 x 101 nodes, 10 chunks */
    fused_case(s, 1, 0, "1 thread");
    fused_case(s, 2, 0, "2 threads");
    fused_case(s, 2, 1, "2 threads, thread 1's first drift late");
    free(s);
}

int main(void)
{
    RUN(fast_kernel_matches_reference_loop);
    RUN(block_history_matches_node_loop);
    RUN(threads_give_the_same_result);
    RUN(step_energy_matches_energy_pass);
    RUN(kernel_pressure_matches_node_sums);
    RUN(kernel_pressure_force_matches_pressure_pass);
    RUN(claims_take_every_chunk_once);
    RUN(fused_pass_waits_for_drifts);
    UNIT_END();
}
