/* SPDX-License-Identifier: MIT */
/* velum/job.h: one job run as a program drives it (velum-solve, the public API of velum.h).
 *
 * vl_job_run runs a validated scene into an existing or creatable output folder: the model's run
 * (through the model registry) with its log, or, for a spec with a study, every variant into
 * study/NN/ (the last into the folder itself) with the work-precision table and the study
 * preview. It fills report; the caller writes report.json (whatever the outcome). Return codes
 * are those of velum/run.h. */
#ifndef VELUM_JOB_H
#define VELUM_JOB_H

#include <jansson.h>
#include <signal.h>

#include "velum/common.h"
#include "velum/scene.h"

struct vl_job_opts {
    const char *out_dir;            /* created if missing */
    const char *job_id;             /* "" when run by hand */
    int progress_fd;                /* -1: none */
    int threads;                    /* >= 1 */
    int quiet;                      /* 1: no log on stderr, no progress bar */
    int resume;                     /* 1: go on from out_dir's checkpoint when it fits */
    double t0;                      /* vl_wall_seconds() at program start */
    volatile sig_atomic_t *cancel;  /* nonzero stops the run (VL_ECANCELED); never NULL */
};

/* Runs sc (borrowed) as o says and adds the run's keys to report (borrowed). */
int vl_job_run(const struct vl_scene *sc, const struct vl_job_opts *o, json_t *report,
               struct vl_error *err);

#endif
