/* SPDX-License-Identifier: MIT */
/* main.c: velumd, the Velum job service (contract.md sections 1 and 2; docs/service.md).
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

int main(int argc, char **argv)
{
    static struct srv_config cfg;
    static struct srv_metrics metrics;
    struct vl_error err = {0};
    struct srv_queue *q = NULL;
    struct srv_supervisor *sup = NULL;
    struct srv_http *http = NULL;
    struct srv_retention *ret = NULL;
    struct srv_webhook *hooks = NULL;
    int lock_fd = -1;
    int status = 1;
    char addr_path[SRV_PATH_BYTES] = "";
    int help = 0, version = 0;

    /* Keep freed memory in the arenas: with glibc's default trimming, every request's small
     * allocations re-grew a trimmed thread heap (page faults on each request). */
    mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
    mallopt(M_MMAP_THRESHOLD, 4 * 1024 * 1024);
    srv_config_defaults(&cfg);
    if (srv_config_parse_args(&cfg, argc, argv, &help, &version, &err) != VL_OK) {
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
    if (srv_config_finish(&cfg, argv[0], &err) != VL_OK) {
        fprintf(stderr, "velumd: %s\n", err.msg);
        return 2;
    }
    srv_log_setup(cfg.log_json ? SRV_LOG_JSON : SRV_LOG_LOGFMT,
                  cfg.log_debug ? SRV_LOG_DEBUG : SRV_LOG_INFO);

    /* Signals: SIGPIPE ignored (clients and worker pipes go away); the stop signals are
     * blocked in every thread and taken by sigtimedwait below. */
    signal(SIGPIPE, SIG_IGN);
    sigset_t stops;
    sigemptyset(&stops);
    sigaddset(&stops, SIGTERM);
    sigaddset(&stops, SIGINT);
    sigaddset(&stops, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &stops, NULL);
    /* Anything a solver forks is re-parented to us and reaped, not to init. */
    prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0);

    if (srv_mkdirs(cfg.data_dir) != 0 ||
        absolutize(cfg.data_dir, sizeof cfg.data_dir) != 0) {
        srv_error("startup_failed", "reason=\"cannot create data folder %s: %s\"", cfg.data_dir,
                  strerror(errno));
        return 1;
    }
    if (cfg.solver[0] != '/' && absolutize(cfg.solver, sizeof cfg.solver) != 0) {
        srv_error("startup_failed", "reason=\"solver %s not found\"", cfg.solver);
        return 1;
    }
    char lock_path[SRV_PATH_BYTES], db_path[SRV_PATH_BYTES];
    if (srv_fmt(lock_path, sizeof lock_path, "%s/velumd.lock", cfg.data_dir) != 0 ||
        srv_fmt(db_path, sizeof db_path, "%s/velum.db", cfg.data_dir) != 0 ||
        srv_fmt(addr_path, sizeof addr_path, "%s/velumd.addr", cfg.data_dir) != 0) {
        srv_error("startup_failed", "reason=\"data path too long\"");
        return 1;
    }
    lock_fd = open(lock_path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_fd < 0 || flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
        srv_error("startup_failed",
                  "reason=\"another velumd uses %s (lock %s)\"", cfg.data_dir, lock_path);
        goto done;
    }
    {
        char pid[32];
        int n = snprintf(pid, sizeof pid, "%d\n", (int)getpid());
        if (ftruncate(lock_fd, 0) == 0 && write(lock_fd, pid, (size_t)n) != n)
            srv_warn("lock_file", "msg=\"cannot write the pid\"");
    }

    struct srv_queue_opts qo = {db_path, cfg.max_queued, cfg.max_attempts, cfg.idem_ttl};
    if (srv_queue_open(&qo, &q, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"database: %s\"", err.msg);
        goto done;
    }
    int requeued = 0, lost = 0, canceled = 0, attached = 0;
    /* With executor slurm, jobs Slurm holds are re-attached by the supervisor, not requeued. */
    if (srv_queue_recover_keep(q, cfg.executor == SRV_EXEC_SLURM, srv_kill_stray, &metrics,
                               &requeued, &lost, &canceled, &attached, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"recovery: %s\"", err.msg);
        goto done;
    }
    if (requeued + lost + canceled + attached > 0)
        srv_warn("recovered", "requeued=%d lost=%d canceled=%d in_slurm=%d", requeued, lost,
                 canceled, attached);
    atomic_fetch_add(&metrics.recovered, (uint_fast64_t)requeued);
    atomic_fetch_add(&metrics.lost, (uint_fast64_t)lost);

    struct srv_supervisor_opts so;
    memset(&so, 0, sizeof so);
    so.data_dir = cfg.data_dir;
    so.solver = cfg.solver;
    so.workers = cfg.workers;
    so.solver_threads = cfg.solver_threads;
    so.job_timeout = cfg.job_timeout;
    so.cancel_grace = cfg.cancel_grace;
    so.memory_limit = cfg.memory_limit;
    so.file_size_limit = cfg.file_size_limit;
    so.progress_interval = cfg.progress_interval;
    if (cfg.executor == SRV_EXEC_SLURM) {
        so.slurm = 1;
        so.workers = cfg.slurm_max_jobs;
        cfg.workers = cfg.slurm_max_jobs; /* what service-info and the log call workers */
        so.slurm_opts.bin_dir = cfg.slurm_bin;
        so.slurm_opts.conf = cfg.slurm_conf;
        so.slurm_opts.partition = cfg.slurm_partition;
        so.slurm_opts.account = cfg.slurm_account;
        so.slurm_opts.sbatch_args = cfg.slurm_sbatch_args;
        so.slurm_opts.mem = cfg.slurm_mem;
        so.slurm_opts.cmd_timeout = cfg.slurm_command_timeout;
        so.slurm_poll_interval = cfg.slurm_poll_interval;
        so.slurm_time_margin = cfg.slurm_time_margin;
    }
    if (srv_supervisor_start(&so, q, &metrics, &sup, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"%s\"", err.msg);
        goto done;
    }
    static struct srv_app app;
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
    {
        char host[256];
        int p0;
        char line[300];
        srv_config_listen_split(cfg.listen, host, sizeof host, &p0);
        int v6 = strchr(host, ':') != NULL;
        snprintf(line, sizeof line, "%s%s%s:%d\n", v6 ? "[" : "", host, v6 ? "]" : "", port);
        if (srv_write_file(cfg.data_dir, "velumd.addr", line, strlen(line), 0) != 0)
            srv_warn("addr_file", "msg=\"cannot write %s\"", addr_path);
        srv_info("listening", "addr=%s%s%s port=%d data=\"%s\" workers=%d http_threads=%d "
                 "auth=%s version=%s pid=%d",
                 v6 ? "[" : "", host, v6 ? "]" : "", port, cfg.data_dir, cfg.workers,
                 cfg.http_threads, cfg.n_tokens > 0 ? "bearer" : "none", VL_VERSION, (int)getpid());
    }

    struct srv_retention_opts ro = {cfg.data_dir, cfg.retention_age, cfg.retention_max_bytes,
                                    cfg.retention_interval};
    if (srv_retention_start(&ro, q, &metrics, &ret, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"%s\"", err.msg);
        goto done;
    }
    if (srv_webhook_start(&cfg, q, &metrics, &hooks, &err) != VL_OK) {
        srv_error("startup_failed", "reason=\"%s\"", err.msg);
        goto done;
    }
    for (;;) {
        struct timespec ts = {1, 0};
        int sig = sigtimedwait(&stops, NULL, &ts);
        if (sig == SIGHUP) {
            srv_info("sighup", "msg=\"ignored: restart velumd to change its settings\"");
            continue;
        }
        if (sig == SIGTERM || sig == SIGINT)
            break;
    }
    srv_info("draining", "running=%d drain_timeout=%.1f", srv_supervisor_busy(sup),
             cfg.drain_timeout);
    atomic_store(&app.draining, 1);
    srv_supervisor_drain(sup, cfg.drain_timeout);
    srv_http_quiesce(http);
    for (int i = 0; i < 50 && srv_http_connections(http) > 0; i++)
        usleep(100000);
    status = 0;
done:
    srv_webhook_stop(hooks);
    srv_retention_stop(ret);
    srv_http_stop(http);
    srv_supervisor_free(sup);
    srv_queue_close(q);
    if (addr_path[0] != '\0' && status == 0)
        unlink(addr_path);
    if (lock_fd >= 0)
        close(lock_fd);
    srv_info("stopped", "status=%d", status);
    return status;
}
