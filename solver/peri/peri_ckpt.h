/* SPDX-License-Identifier: MIT */
/* peri/peri_ckpt.h (private to solver/peri): checkpoints of a peridynamic run (velum/checkpoint.h;
 * docs/results.md, "Checkpoints"). A checkpoint is taken at a history sample, where the state is
 * synchronised (no half kick pending), and holds what the loop needs to go on: positions,
 * velocities, forces, the bond flags and history arrays the law has, the time and energy
 * accounts, the impactor, the loop's counters, the history rows, the frame times, the reaction
 * rows and the length of the frame journal (the frames themselves are in the journal). */
#ifndef VELUM_PERI_CKPT_H
#define VELUM_PERI_CKPT_H

#include <stdint.h>

#include "peri_react.h"
#include "velum/checkpoint.h"
#include "velum/output.h"
#include "velum/peri.h"

/* The loop's own state at a checkpoint. */
struct vl_peri_loop {
    long step;          /* the sample's step (done: the run goes on with its step) */
    uint64_t next_frame;
    double ke, se, bal; /* the sample's energies and balance */
    double last_t;      /* time of the last finite state (= the sample's) */
    uint64_t journal;   /* fsynced length of the frame journal */
};

/* What a checkpoint saves besides the plan's state. */
struct vl_peri_ckpt_io {
    struct vl_history_row **rows; /* the history rows (*n of them; *cap allocated) */
    size_t *n, *cap;
    double *times;                /* frames */
    size_t frames;
    struct vl_peri_react *react;  /* may hold no record */
};

/* Writes DIR/checkpoint.bin for the state st and the loop's state. */
int vl_peri_ckpt_save(const char *dir, uint64_t hash, const struct vl_peri_plan *p,
                      const struct vl_peri_state *st, const struct vl_peri_loop *loop,
                      const struct vl_peri_ckpt_io *io, struct vl_error *err);

/* Restores st, the loop's state and io from the checkpoint c, then evaluates the forces again
 * (no time advanced) and checks that they are bitwise the saved ones: VL_ESPEC when anything
 * does not fit (st is then unusable: the caller builds a fresh state and starts over). */
int vl_peri_ckpt_load(const struct vl_ckpt *c, const struct vl_peri_plan *p,
                      struct vl_peri_state *st, struct vl_peri_loop *loop,
                      const struct vl_peri_ckpt_io *io, struct vl_error *err);

#endif
