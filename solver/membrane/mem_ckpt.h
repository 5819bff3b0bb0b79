/* SPDX-License-Identifier: MIT */
/* membrane/mem_ckpt.h: the membrane job's checkpoints (mem_ckpt.c; docs/results.md,
 * "Checkpoints"), internal to solver/membrane/. */
#ifndef VELUM_MEM_CKPT_H
#define VELUM_MEM_CKPT_H

#include <stdint.h>

#include "mem_internal.h"

struct run_state {
    uint64_t k;       /* the load point done (mid: the load point in progress) */
    uint64_t frames;  /* frames written */
    uint64_t journal; /* fsynced length of the frame journal */
    uint64_t mid;     /* 1: written inside load point k's relaxation (mem_ckpt_step) */
};

struct mem_ckpt {
    int on, resumed;
    uint64_t hash;
    double interval, last;
    long written;
    double seconds; /* wall time spent writing them */
    struct run_state at; /* what a resumed run goes on from */
    long step;           /* ... and its step count */
    /* what a checkpoint inside a relaxation needs besides the levels: the result file, the
     * load point in progress, its start and the state at the last converged one (the run's;
     * set before mem_ckpt_start) */
    struct frames *fr;
    size_t k, n_points; /* the load point in progress; the schedule's length */
    double *xprev, *xstart;
    int rc;               /* a failed write inside a relaxation (mem_ckpt_step) ... */
    struct vl_error err;  /* ... and its error */
};

/* Starts a run's checkpoints: resumes when asked and the checkpoint fits (ck->resumed), else
 * (a refused one is logged) starts over on a fresh result file; then the frame journal. */
int mem_ckpt_start(struct mem *M, struct frames *fr, struct mem_ckpt *ck, struct vl_error *err);
/* The fine level's step hook (mem_step_hook; ctx: the struct mem_ckpt): writes a checkpoint
 * inside load point ck->k's relaxation when the interval has passed, and always once a cancel
 * (SIGTERM, SIGINT) arrived, so that a drained run loses no work. */
int mem_ckpt_step(struct mem *M, void *ctx);
/* Writes a checkpoint after load point k when the interval has passed. */
int mem_ckpt_maybe(struct mem *M, struct frames *fr, size_t k, struct mem_ckpt *ck,
                   struct vl_error *err);

#endif
