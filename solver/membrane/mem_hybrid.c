/* SPDX-License-Identifier: MIT */
/* membrane/mem_hybrid.c: dynamic relaxation until the taut/wrinkled/slack partition settles,
 * then the nonlinear CG (mem_hybrid.h).
 *
 * The nonlinear CG (mem_ncg.c) models the residual by the tangent at its start. Where the
 * sub-triangles' states still change after that (a corner-loaded sheet whose edge wrinkles form
 * as it relaxes: the sequenced start differs from the answer in 5% of its sub-triangles at 128²
 * cells), the model is wrong by the stiffness of every sub-triangle that changed, and the
 * iteration crawls; dynamic relaxation crosses those changes at no extra cost per step. So each
 * relaxation runs DR until the state counts (the force pass's taut, wrinkled and slack tallies,
 * free at every step) have moved by at most HY_SETTLE sqrt(sub-triangles) in each of HY_QUIET
 * windows of HY_WINDOW steps in a row (the sub-triangles that still switch lie along the
 * boundaries of the wrinkled zones, whose length in cells grows like the square root of their
 * number), and then the nonlinear CG from that state (its tangent's difference step small
 * enough that few sub-triangles switch state inside it, mem_ncg.c). A CG round that stops
 * gaining (the residual not down by HY_SLOW_GAIN over HY_SLOW iterations) goes back to DR, which
 * switches again when the counts have settled anew, by half as much (HY_ROUNDS switches at most,
 * then DR alone). The measurements behind every constant: docs/dev/membrane-history.md,
 * "Wrinkled sheets, the corner square (seventh round)".
 *
 * Where the partition is still moving at the first comparison of the counts (they moved by more
 * than HY_MOVING times the settle threshold), DR would take hundreds of steps to settle it (the
 * marginal sub-triangles' states follow the solution down to a residual of about 1e-6 on the
 * corner-loaded square), while the CG's cell-by-cell tangent updates follow a moving partition:
 * such a relaxation switches there, and a CG round that stops gaining takes a new tangent where
 * it stands instead of going back to DR (HY_ROUNDS tangents at most; then back to DR until the
 * counts settle, as after any slow round: DR alone from there crawled).
 * docs/dev/membrane-history.md, "The corner square (ninth round, branch h-wrinkle11, ...)". */
#include "mem_hybrid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mem_ncg.h"

#define HY_WINDOW 10     /* DR steps between two looks at the state counts */
#define HY_QUIET 2       /* looks in a row that must find the counts settled */
#define HY_SETTLE 0.25   /* settled: the counts moved by at most this times the square root of
                            the number of sub-triangles (halved after every round that did not
                            converge) */
#define HY_SLOW 10       /* CG iterations over which ... */
#define HY_SLOW_GAIN 0.1 /* ... the residual must fall by this factor, or DR takes over again */
#define HY_ROUNDS 4      /* switches to the CG at most per relaxation */
#define HY_MOVING 2.0    /* moving: the counts' first comparison moved by more than this times the
                            settle threshold (the corner square 5-28 times, the Lame annulus 0) */

struct hybrid {
    long counts[3]; /* the state counts at the last look */
    long last;      /* the relaxation's step (struct dr_loop local) at the last look */
    int have;       /* counts hold a look */
    int quiet;      /* looks in a row that found them settled */
    int fired;      /* the settle test ended DR */
    int moving;     /* the partition moved at the first comparison: the CG follows it */
    int first;      /* the relaxation's first DR phase (the only one that tests moving) */
    int tangents;   /* CG rounds of a moving relaxation so far */
    double settle;  /* the counts' largest move that counts as settled */
    long it;        /* CG iterations of this round */
    double hist[HY_SLOW]; /* their residuals, cyclic */
};

/* The settle test after a DR step (struct mem's settle hook): 1 to switch to the CG. */
static int settled(struct mem *M, void *ctx)
{
    struct hybrid *H = ctx;
    if (M->dr.local - H->last < HY_WINDOW)
        return 0;
    H->last = M->dr.local;
    const long *n = M->st.stats.states;
    long moved = labs(n[0] - H->counts[0]) + labs(n[1] - H->counts[1]) + labs(n[2] - H->counts[2]);
    H->quiet = H->have && (double)moved <= H->settle ? H->quiet + 1 : 0;
    H->moving = H->first && H->have == 1 && (double)moved > HY_MOVING * H->settle;
    memcpy(H->counts, n, sizeof H->counts);
    H->have++;
    H->fired = H->moving || H->quiet >= HY_QUIET;
    return H->fired;
}

/* The progress test after a CG iteration (mem_ncg_opts.after): 1 to go back to DR; on a moving
 * relaxation MEM_NCG_RETANGENT (a new tangent where it stands, the test's window restarted) while
 * it has had fewer than HY_ROUNDS tangents. */
static int slow(struct mem *M, void *ctx)
{
    struct hybrid *H = ctx;
    double *h = &H->hist[H->it % HY_SLOW];
    int stop = H->it >= HY_SLOW && !(M->st.residual < HY_SLOW_GAIN * *h);
    *h = M->st.residual;
    H->it++;
    if (stop && H->moving && ++H->tangents < HY_ROUNDS) {
        H->it = 0;
        return MEM_NCG_RETANGENT;
    }
    return stop;
}

enum dr_status mem_hybrid_solve(struct mem *M)
{
    struct hybrid H;
    const struct mem_ncg_opts o = {slow, &H,
                                   "slow progress: back to dynamic relaxation until the states settle"};
    enum dr_status st;
    for (int round = 0;; round++) {
        memset(&H, 0, sizeof H);
        H.last = M->dr.local;
        H.first = round == 0;
        H.settle = ldexp(HY_SETTLE * sqrt((double)M->Q), -round);
        M->settle = round < HY_ROUNDS ? settled : NULL;
        M->settle_ctx = &H;
        st = mem_dr_loop(M);
        M->settle = NULL;
        if (!H.fired)
            return st; /* DR converged, or stopped for its own reasons */
        M->nc.switches++;
        if (mem_ncg_run(M, &o) == DR_CONVERGED)
            return DR_CONVERGED;
        mem_dr_begin(M); /* at rest from the CG's last iterate */
    }
}
