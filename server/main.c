/* SPDX-License-Identifier: MIT */
/* main.c: velumd, the Velum job service (docs/service.md, docs/api.md, docs/man/velumd.8).
 *
 * Start-up: settings (defaults < config file < flags), the data folder and its lock (one
 * daemon per folder), the database (migrated), recovery of jobs a dead daemon left running
 * (strays killed, jobs requeued or failed `lost`), the supervisor, then HTTP. The main thread
 * then only waits for signals. SIGTERM/SIGINT drain: new submissions get 503, running jobs get
 * drain_timeout seconds, then are stopped and requeued; HTTP stops last. */
#define _GNU_SOURCE /* prctl's subreaper option */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <malloc.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "srv_config.h"
#include "srv_fault.h"
#include "srv_http.h"
#include "srv_log.h"
#include "srv_metrics.h"
#include "srv_queue.h"
#include "srv_retention.h"
#include "srv_supervisor.h"
#include "srv_util.h"
#include "srv_webhook.h"

static int absolutize(char *path, size_t cap)
{
    char buf[PATH_MAX];
    if (realpath(path, buf) == NULL)
        return -1;
    return srv_fmt(path, cap, "%s", buf);
}

/* Settings: defaults < config file < flags. Returns -1 to go on, else the exit status (2 for a
 * bad setting, 0 after --help or --version). */
static int settings(struct srv_config *cfg, int argc, char **argv)
{
    struct vl_error err = {0};
    int help = 0, version = 0;
    srv_config_defaults(cfg);
    if (srv_config_parse_args(cfg, argc, argv, &help, &version, &err) != VL_OK) {
        fprintf(stderr, "velumd: %s\n%s", err.msg, srv_config_usage());
        return 2;
    }
    if (help) {
        fputs(srv_config_usage(), stdout);
        return 0;
    }
    if (version) {
        printf("velumd %s\n", VL_VERSION);
        return 0;
    }
    if (srv_config_finish(cfg, argv[0], &err) != VL_OK) {
        fprintf(stderr, "velumd: %s\n", err.msg);
        return 2;
    }
    return -1;
}

/* SIGPIPE ignored (clients and worker pipes go away); the stop signals are blocked in every
 * thread and taken by sigtimedwait in wait_for_stop. Anything a solver forks is re-parented to
 * us and reaped, not to init. */
static void signals_setup(sigset_t *stops)
{
    signal(SIGPIPE, SIG_IGN);
    sigemptyset(stops);
    sigaddset(stops, SIGTERM);
    sigaddset(stops, SIGINT);
    sigaddset(stops, SIGHUP);
    pthread_sigmask(SIG_BLOCK, stops, NULL);
    prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0);
}

struct data_paths {
    char lock[SRV_PATH_BYTES], db[SRV_PATH_BYTES], addr[SRV_PATH_BYTES];
};

/* The data folder (created, made absolute), the solver's absolute path and the files in the
 * folder. Returns 0, or -1 after logging why not. */
static int data_paths(struct srv_config *cfg, struct data_paths *dp)
{
    struct vl_error e = {0};
    if (srv_mkdirs(cfg->data_dir, &e) != VL_OK) {
        srv_error("startup_failed", "reason=\"%s\"", e.msg);
        return -1;
    }
    if (absolutize(cfg->data_dir, sizeof cfg->data_dir) != 0) {
        srv_error("startup_failed", "reason=\"cannot resolve the data folder %s: %s\"",
                  cfg->data_dir, strerror(errno));
        return -1;
    }
    if (cfg->solver[0] != '/' && absolutize(cfg->solver, sizeof cfg->solver) != 0) {
        srv_error("startup_failed", "reason=\"solver %s not found\"", cfg->solver);
        return -1;
    }
    if (srv_fmt(dp->lock, sizeof dp->lock, "%s/velumd.lock", cfg->data_dir) != 0 ||
        srv_fmt(dp->db, sizeof dp->db, "%s/velum.db", cfg->data_dir) != 0 ||
        srv_fmt(dp->addr, sizeof dp->addr, "%s/velumd.addr", cfg->data_dir) != 0) {
        srv_error("startup_failed", "reason=\"data path too long\"");
        return -1;
    }
    return 0;
}

/* One daemon per data folder: an exclusive lock on velumd.lock, which then holds our pid. *fd
 * is the lock's descriptor (the caller closes it); returns 0, or -1 (logged) when another
 * daemon holds the lock. */
static int take_lock(const struct srv_config *cfg, const char *lock_path, int *fd)
{
    *fd = open(lock_path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (*fd < 0 || flock(*fd, LOCK_EX | LOCK_NB) != 0) {
        srv_error("startup_failed",
                  "reason=\"another velumd uses %s (lock %s)\"", cfg->data_dir, lock_path);
        return -1;
    }
    char pid[32];
    int n = snprintf(pid, sizeof pid, "%d\n", (int)getpid());
    if (ftruncate(*fd, 0) == 0 && write(*fd, pid, (size_t)n) != n)
        srv_warn("lock_file", "msg=\"cannot write the pid\"");
    return 0;
}

/* Opens the database and recovers the jobs a dead daemon left running. Returns 0 or -1 (logged). */
static int queue_open(const struct srv_config *cfg, const char *db_path,
                      struct srv_metrics *metrics, struct srv_queue **q)
{
    struct vl_error err = {0};
    struct srv_queue_opts qo = {db_path, cfg->max_queued, cfg->max_attempts, cfg->idem_ttl};
    if (srv_queue_open(&qo, q, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"database: %s\"", err.msg);
        return -1;
    }
    int requeued = 0, lost = 0, canceled = 0, attached = 0;
    /* With executor slurm, jobs Slurm holds are re-attached by the supervisor, not requeued. */
    if (srv_queue_recover_keep(*q, cfg->executor == SRV_EXEC_SLURM, srv_kill_stray, metrics,
                               &requeued, &lost, &canceled, &attached, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"recovery: %s\"", err.msg);
        return -1;
    }
    if (requeued + lost + canceled + attached > 0)
        srv_warn("recovered", "requeued=%d lost=%d canceled=%d in_slurm=%d", requeued, lost,
                 canceled, attached);
    atomic_fetch_add(&metrics->recovered, (uint_fast64_t)requeued);
    atomic_fetch_add(&metrics->lost, (uint_fast64_t)lost);
    return 0;
}

/* The supervisor's options from the settings (with executor slurm, workers is the Slurm job cap,
 * which service-info and the log then call workers too). */
static void supervisor_opts(struct srv_config *cfg, struct srv_supervisor_opts *so)
{
    memset(so, 0, sizeof *so);
    so->data_dir = cfg->data_dir;
    so->solver = cfg->solver;
    so->workers = cfg->workers;
    so->solver_threads = cfg->solver_threads;
    so->job_timeout = cfg->job_timeout;
    so->cancel_grace = cfg->cancel_grace;
    so->memory_limit = cfg->memory_limit;
    so->file_size_limit = cfg->file_size_limit;
    so->progress_interval = cfg->progress_interval;
    if (cfg->executor != SRV_EXEC_SLURM)
        return;
    so->slurm = 1;
    so->workers = cfg->slurm_max_jobs;
    cfg->workers = cfg->slurm_max_jobs;
    so->slurm_opts.bin_dir = cfg->slurm_bin;
    so->slurm_opts.conf = cfg->slurm_conf;
    so->slurm_opts.partition = cfg->slurm_partition;
    so->slurm_opts.account = cfg->slurm_account;
    so->slurm_opts.sbatch_args = cfg->slurm_sbatch_args;
    so->slurm_opts.mem = cfg->slurm_mem;
    so->slurm_opts.cmd_timeout = cfg->slurm_command_timeout;
    so->slurm_poll_interval = cfg->slurm_poll_interval;
    so->slurm_time_margin = cfg->slurm_time_margin;
}

/* Writes the address HTTP listens on to velumd.addr and logs "listening". */
static void announce(const struct srv_config *cfg, int port, const char *addr_path)
{
    char host[256];
    int p0;
    char line[300];
    srv_config_listen_split(cfg->listen, host, sizeof host, &p0);
    int v6 = strchr(host, ':') != NULL;
    snprintf(line, sizeof line, "%s%s%s:%d\n", v6 ? "[" : "", host, v6 ? "]" : "", port);
    struct vl_error e = {0};
    if (srv_write_file(cfg->data_dir, "velumd.addr", line, strlen(line), 0, &e) != VL_OK)
        srv_warn("addr_file", "msg=\"cannot write %s: %s\"", addr_path, e.msg);
    srv_info("listening", "addr=%s%s%s port=%d data=\"%s\" workers=%d http_threads=%d "
             "auth=%s version=%s pid=%d",
             v6 ? "[" : "", host, v6 ? "]" : "", port, cfg->data_dir, cfg->workers,
             cfg->http_threads, cfg->n_tokens > 0 ? "bearer" : "none", VL_VERSION, (int)getpid());
}

/* The background threads beside HTTP: retention of finished jobs' data and webhook delivery. */
static int start_background(struct srv_config *cfg, struct srv_queue *q,
                            struct srv_metrics *metrics, struct srv_retention **ret,
                            struct srv_webhook **hooks)
{
    struct vl_error err = {0};
    struct srv_retention_opts ro = {cfg->data_dir, cfg->retention_age, cfg->retention_max_bytes,
                                    cfg->retention_interval};
    if (srv_retention_start(&ro, q, metrics, ret, &err) != VL_OK ||
        srv_webhook_start(cfg, q, metrics, hooks, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"%s\"", err.msg);
        return -1;
    }
    return 0;
}

/* Waits for SIGTERM or SIGINT (SIGHUP is logged and ignored). */
static void wait_for_stop(const sigset_t *stops)
{
    for (;;) {
        struct timespec ts = {1, 0};
        int sig = sigtimedwait(stops, NULL, &ts);
        if (sig == SIGHUP) {
            srv_info("sighup", "msg=\"ignored: restart velumd to change its settings\"");
            continue;
        }
        if (sig == SIGTERM || sig == SIGINT)
            return;
    }
}

/* Drain: new submissions get 503, running jobs get drain_timeout seconds, then HTTP's open
 * connections up to 5 s. */
static void drain(const struct srv_config *cfg, struct srv_app *app, struct srv_supervisor *sup,
                  struct srv_http *http)
{
    srv_info("draining", "running=%d drain_timeout=%.1f", srv_supervisor_busy(sup),
             cfg->drain_timeout);
    atomic_store(&app->draining, 1);
    srv_supervisor_drain(sup, cfg->drain_timeout);
    srv_http_quiesce(http);
    for (int i = 0; i < 50 && srv_http_connections(http) > 0; i++)
        usleep(100000);
}

int main(int argc, char **argv)
{
    static struct srv_config cfg;
    static struct srv_metrics metrics;
    static struct srv_app app;
    static struct data_paths dp;
    struct vl_error err = {0};
    struct srv_queue *q = NULL;
    struct srv_supervisor *sup = NULL;
    struct srv_http *http = NULL;
    struct srv_retention *ret = NULL;
    struct srv_webhook *hooks = NULL;
    int lock_fd = -1;
    int status = 1;

    if (srv_fault_from_env() != 0)
        return 2;
    /* Keep freed memory in the arenas: with glibc's default trimming, every request's small
     * allocations re-grew a trimmed thread heap (page faults on each request). */
    mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
    mallopt(M_MMAP_THRESHOLD, 4 * 1024 * 1024);
    int code = settings(&cfg, argc, argv);
    if (code >= 0)
        return code;
    srv_log_setup(cfg.log_json ? SRV_LOG_JSON : SRV_LOG_LOGFMT,
                  cfg.log_debug ? SRV_LOG_DEBUG : SRV_LOG_INFO);
    sigset_t stops;
    signals_setup(&stops);
    if (data_paths(&cfg, &dp) != 0)
        return 1;
    if (take_lock(&cfg, dp.lock, &lock_fd) != 0 || queue_open(&cfg, dp.db, &metrics, &q) != 0)
        goto done;
    struct srv_supervisor_opts so;
    supervisor_opts(&cfg, &so);
    if (srv_supervisor_start(&so, q, &metrics, &sup, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"%s\"", err.msg);
        goto done;
    }
    app.cfg = &cfg;
    app.q = q;
    app.sup = sup;
    app.m = &metrics;
    atomic_store(&app.draining, 0);
    app.started_ms = srv_now_ms();
    int port = 0;
    if (srv_http_start(&app, &http, &port, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"%s\"", err.msg);
        goto done;
    }
    announce(&cfg, port, dp.addr);
    if (start_background(&cfg, q, &metrics, &ret, &hooks) != 0)
        goto done;
    wait_for_stop(&stops);
    drain(&cfg, &app, sup, http);
    status = 0;
done:
    srv_webhook_stop(hooks);
    srv_retention_stop(ret);
    srv_http_stop(http);
    srv_supervisor_free(sup);
    srv_queue_close(q);
    if (dp.addr[0] != '\0' && status == 0)
        unlink(dp.addr);
    if (lock_fd >= 0)
        close(lock_fd);
    srv_info("stopped", "status=%d", status);
    return status;
}
