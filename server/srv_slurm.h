/* SPDX-License-Identifier: MIT */
/* srv_slurm.h: the Slurm side of the slurm executor: the batch script of a job, the Slurm
 * commands (sbatch --parsable, squeue, sacct, scontrol, scancel) run with a fixed argv (no
 * shell) and a time limit, and the parsers of their output.
 *
 * The supervisor (srv_supervisor.c) owns the job slots and decides job states; this module
 * only talks to Slurm and knows nothing of the database. Everything here runs on the
 * supervisor thread; nothing keeps state between calls except the resolved command paths in
 * struct srv_slurm. */
#ifndef VELUM_SRV_SLURM_H
#define VELUM_SRV_SLURM_H

#include <stddef.h>
#include <stdint.h>

#include "srv_util.h"
#include "velum/common.h"

#define SRV_SLURM_ID_MAX 64      /* a Slurm job id as text ("12345", "12345;cluster") */
#define SRV_SLURM_STATE_MAX 32
#define SRV_SLURM_REASON_MAX 160
#define SRV_SLURM_ARGS_MAX 16    /* extra sbatch arguments from slurm_sbatch_args */
#define SRV_SLURM_OUT_MAX (1u << 20) /* bytes of stdout kept from one command */
#define SRV_SLURM_ERR_MAX 4096   /* bytes of stderr kept from one command */

/* Settings (config keys slurm_*, docs/scaling.md). Strings are borrowed for srv_slurm_new. */
struct srv_slurm_opts {
    const char *bin_dir;     /* folder of sbatch, squeue, ...; "" = search PATH */
    const char *conf;        /* SLURM_CONF for the commands; "" = inherited */
    const char *partition;   /* "" = the cluster's default partition */
    const char *account;     /* "" = the user's default account */
    const char *sbatch_args; /* extra sbatch arguments, split on blanks, no quoting; "" = none */
    uint64_t mem;            /* --mem of every job in bytes; 0 = the partition's default */
    double cmd_timeout;      /* seconds one Slurm command may take */
};

struct srv_slurm;

/* Resolves the commands (they must be executable) and copies the options. *out is the
 * caller's (srv_slurm_free). */
int srv_slurm_new(const struct srv_slurm_opts *o, struct srv_slurm **out, struct vl_error *err);
void srv_slurm_free(struct srv_slurm *s);

/* What one job asks of Slurm. */
struct srv_slurm_job {
    const char *id;          /* our job id (job name velum-<id>) */
    const char *dir;         /* absolute job folder, on storage every node sees */
    const char *solver;      /* absolute path of velum-solve on the nodes */
    int threads;             /* --cpus-per-task and velum-solve --threads (>= 1) */
    double time_limit;       /* seconds; 0 = the partition's limit; rounded up to minutes */
    int attempt;
    int priority;            /* the job's priority: sbatch --nice=SRV_SLURM_NICE_BASE-priority */
};

/* The nice value of a priority-0 job. Slurm lets an unprivileged user set only nice >= 0, so
 * the job's priority p in [-1000, 1000] becomes --nice=1000-p (0..2000): Slurm then ranks
 * the daemon's jobs among themselves as the daemon's own queue does. */
#define SRV_SLURM_NICE_BASE 1000

/* Writes DIR/slurm.sh, the batch script: fixed environment, cd DIR, velum-solve with a fixed
 * argv (every word single-quoted; only paths from the config and our own id appear, never
 * user data), SIGTERM forwarded to the solver, the solver's exit status into DIR/exit_status.
 * Returns 0, or -1 with errno (EINVAL: a path holds a newline or NUL). */
int srv_slurm_write_script(const struct srv_slurm_job *j);

/* sbatch --parsable of DIR/slurm.sh. On success returns 0 with the Slurm job id in jobid. On
 * failure returns -1 with sbatch's message in msg, and *transient = 1 when the controller
 * could not be reached (the job can be submitted again later) rather than refused. */
int srv_slurm_submit(struct srv_slurm *s, const struct srv_slurm_job *j,
                     char jobid[SRV_SLURM_ID_MAX], char *msg, size_t cap, int *transient);

/* One line of squeue: a job still in the queue. */
struct srv_slurm_active {
    char jobid[SRV_SLURM_ID_MAX];
    char state[SRV_SLURM_STATE_MAX];
    char reason[SRV_SLURM_REASON_MAX];
};
/* squeue -h -u UID -o '%i|%T|%r': every job of this user still in the queue. *out is a
 * malloc'd array of *n entries (free()). Returns 0, or -1 (msg) when squeue failed, e.g. the
 * controller is unreachable: the caller then knows nothing new. */
int srv_slurm_squeue(struct srv_slurm *s, struct srv_slurm_active **out, size_t *n, char *msg,
                     size_t cap);

/* The record of a job that left the queue. */
struct srv_slurm_info {
    char state[SRV_SLURM_STATE_MAX]; /* COMPLETED, FAILED, CANCELLED, TIMEOUT, ... */
    char reason[SRV_SLURM_REASON_MAX];
    char nodes[SRV_SLURM_REASON_MAX];
    int has_exit;
    int exit_code, exit_signal;      /* ExitCode=code:signal */
    const char *source;              /* "sacct" or "scontrol" (static) */
};
/* sacct -n -X -P -j ID -o State,ExitCode,NodeList, then scontrol show job -o ID when sacct has
 * nothing (no accounting storage, or not yet written). Returns 0 with info, 1 when neither
 * knows the job (purged, or another cluster), -1 when both commands failed otherwise (msg). */
int srv_slurm_lookup(struct srv_slurm *s, const char *jobid, struct srv_slurm_info *info,
                     char *msg, size_t cap);

/* scancel ID (SIGTERM to the job's processes, SIGKILL after the cluster's KillWait). Returns
 * 0 or -1 (msg). */
int srv_slurm_cancel(struct srv_slurm *s, const char *jobid, char *msg, size_t cap);

/* scancel --name=velum-<id> --user=UID: every job of ours for that id (a job submitted by a
 * daemon that died before it could record the Slurm id). Returns 0 or -1 (msg). */
int srv_slurm_cancel_name(struct srv_slurm *s, const char *id, char *msg, size_t cap);

/* Classes of Slurm job states (squeue %T / sacct State / scontrol JobState). */
enum srv_slurm_class {
    SRV_SLURM_WAITING,  /* PENDING, CONFIGURING, REQUEUED, SUSPENDED, ...: not running now */
    SRV_SLURM_RUNNING,  /* RUNNING, COMPLETING, SIGNALING, STAGE_OUT */
    SRV_SLURM_ENDED,    /* a final state */
    SRV_SLURM_UNKNOWN
};
enum srv_slurm_class srv_slurm_classify(const char *state);

/* Parsers (exposed for the unit tests). Each returns 0 or -1 when the text does not parse. */
int srv_slurm_parse_parsable(const char *out, char jobid[SRV_SLURM_ID_MAX]);
int srv_slurm_parse_squeue_line(const char *line, struct srv_slurm_active *a);
int srv_slurm_parse_sacct(const char *out, struct srv_slurm_info *info);
int srv_slurm_parse_scontrol(const char *out, struct srv_slurm_info *info);
/* Whether an sbatch error means "try again later" (controller down or busy). */
int srv_slurm_transient(const char *msg);
/* Appends s to out as one single-quoted sh word ('\'' for a quote). Returns 0 or -1 when out
 * is too small or s holds a newline. */
int srv_slurm_quote(const char *s, char *out, size_t cap);

#endif
