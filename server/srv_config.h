/* SPDX-License-Identifier: MIT */
/* srv_config.h: the daemon's settings: embedded defaults, then the config file (key = value
 * lines, config/velumd.conf documents every key), then the command-line flags of velumd(8)
 * (docs/man/velumd.8; flags win). Pure parsing: nothing here opens sockets or the database. */
#ifndef VELUM_SRV_CONFIG_H
#define VELUM_SRV_CONFIG_H

#include <stddef.h>
#include <stdint.h>

#include "srv_auth.h"
#include "velum/common.h"

#define SRV_PATH_MAX 1024

/* Named defaults (docs/service.md, docs/api.md). */
#define SRV_DEFAULT_LISTEN "127.0.0.1:8080"
#define SRV_DEFAULT_DATA "./var"
#define SRV_DEFAULT_MAX_QUEUED 10000
#define SRV_DEFAULT_MAX_BODY (1u << 20)
#define SRV_DEFAULT_MAX_MESH (64u << 20) /* an uploaded mesh (PUT /v1/meshes/{sha256}) */
#define SRV_DEFAULT_MAX_ATTEMPTS 3
#define SRV_DEFAULT_CONN_LIMIT 1024
#define SRV_DEFAULT_PER_IP_LIMIT 256
#define SRV_DEFAULT_CONN_TIMEOUT 60
#define SRV_DEFAULT_CANCEL_GRACE 10.0
#define SRV_DEFAULT_DRAIN_TIMEOUT 30.0
#define SRV_DEFAULT_JOB_TIMEOUT 86400.0
#define SRV_DEFAULT_RETRY_AFTER 5
#define SRV_DEFAULT_IDEM_TTL 86400
#define SRV_DEFAULT_PROGRESS_INTERVAL 1.0
#define SRV_DEFAULT_SLURM_MAX_JOBS 1000
#define SRV_DEFAULT_SLURM_POLL 5.0
#define SRV_DEFAULT_SLURM_CMD_TIMEOUT 30.0
#define SRV_DEFAULT_SLURM_TIME_MARGIN 300.0
#define SRV_MAX_SLURM_JOBS 100000
#define SRV_MAX_WORKERS 1024
#define SRV_MAX_HTTP_THREADS 256
#define SRV_MAX_BODY_LIMIT (1ull << 30)
#define SRV_DEFAULT_MAX_SWEEP_JOBS 1000
#define SRV_DEFAULT_RETENTION_INTERVAL 60.0
#define SRV_DEFAULT_WEBHOOK_HOSTS "127.0.0.1 ::1 localhost"
#define SRV_DEFAULT_WEBHOOK_RETRY_BASE 1.0
#define SRV_DEFAULT_WEBHOOK_RETRY_MAX 3600.0
#define SRV_DEFAULT_WEBHOOK_MAX_ATTEMPTS 12
#define SRV_DEFAULT_WEBHOOK_TIMEOUT 10.0

enum srv_executor { SRV_EXEC_LOCAL, SRV_EXEC_SLURM };

struct srv_config {
    char listen[256];          /* ADDR:PORT, [v6]:PORT; port 0 = any free port */
    char data_dir[SRV_PATH_MAX];
    int workers;               /* 0 = one per online core (resolved by srv_config_finish) */
    enum srv_executor executor;
    long max_queued;
    uint64_t max_body;         /* bytes */
    uint64_t max_mesh;         /* bytes of an uploaded mesh (max_mesh_bytes) */
    int http_threads;          /* 0 = auto */
    int conn_limit, per_ip_limit, conn_timeout;
    char token_file[SRV_PATH_MAX]; /* "" = no authentication */
    char token[512];           /* read from token_file by srv_config_finish */
    char tokens_file[SRV_PATH_MAX]; /* "" = none; named tokens with roles (srv_auth.h) */
    struct srv_token tokens[SRV_MAX_TOKENS]; /* token_file's as `default`, then tokens_file's */
    int n_tokens;              /* 0 = no authentication */
    int log_json;              /* 0 logfmt, 1 json */
    int log_debug;
    int max_attempts;
    double job_timeout;        /* wall seconds per job; 0 = none */
    double cancel_grace;       /* SIGTERM -> SIGKILL */
    double drain_timeout;      /* on SIGTERM: wait this long for running jobs */
    uint64_t memory_limit;     /* RLIMIT_AS of a worker; 0 = none */
    uint64_t file_size_limit;  /* RLIMIT_FSIZE of a worker; 0 = none */
    char solver[SRV_PATH_MAX]; /* velum-solve; "" = next to the velumd binary */
    int solver_threads;        /* --threads passed to velum-solve; 0 = the spec's own */
    int retry_after;           /* seconds, on 503 */
    int idem_ttl;              /* seconds an Idempotency-Key is remembered */
    double progress_interval;  /* min seconds between two progress writes of one job */
    /* executor = slurm (docs/scaling.md) */
    char slurm_partition[128]; /* "" = the cluster's default partition */
    char slurm_account[128];   /* "" = the user's default account */
    char slurm_bin[SRV_PATH_MAX];  /* folder of sbatch, squeue, ...; "" = PATH */
    char slurm_conf[SRV_PATH_MAX]; /* SLURM_CONF for the commands; "" = inherited */
    char slurm_sbatch_args[1024];  /* extra sbatch options, blank-separated */
    uint64_t slurm_mem;        /* --mem per job; 0 = the partition's default */
    int slurm_max_jobs;        /* jobs handed to Slurm at once */
    double slurm_poll_interval;   /* seconds between two squeue calls */
    double slurm_command_timeout; /* seconds one Slurm command may take */
    double slurm_time_margin;  /* added to a spec's solver.timeout for --time */
    long max_sweep_jobs;       /* most jobs one sweep may generate */
    double retention_age;      /* seconds after which finished jobs are removed; 0 = never */
    uint64_t retention_max_bytes; /* job folders' size above which the oldest go; 0 = none */
    double retention_interval; /* seconds between two retention passes */
    /* webhooks (srv_webhook.h) */
    char webhook_secret_file[SRV_PATH_MAX]; /* "" = webhooks off */
    char webhook_secret[512];  /* read from webhook_secret_file by srv_config_finish */
    char webhook_hosts[1024];  /* hosts callbacks may name, blank- or comma-separated */
    double webhook_retry_base; /* seconds before the first retry; doubles each time */
    double webhook_retry_max;  /* the longest wait between two attempts */
    int webhook_max_attempts;  /* then the delivery is failed */
    double webhook_timeout;    /* seconds one attempt may take */
};

/* Fills c with the embedded defaults. */
void srv_config_defaults(struct srv_config *c);
/* Applies one key = value setting; returns VL_OK or VL_ESPEC with a message in err. */
int srv_config_set(struct srv_config *c, const char *key, const char *value, struct vl_error *err);
/* Applies a config file's text (name is for messages). Unknown keys and bad values fail with
 * "name:line: ..." in err. */
int srv_config_parse_text(struct srv_config *c, const char *text, const char *name,
                          struct vl_error *err);
/* Parses argv: --config FILE is applied first, then the other flags in order. Sets *help or
 * *version when asked. */
int srv_config_parse_args(struct srv_config *c, int argc, char **argv, int *help, int *version,
                          struct vl_error *err);
/* Resolves what depends on the machine: workers = cores, http threads, the solver path next
 * to argv0, and reads the token file. */
int srv_config_finish(struct srv_config *c, const char *argv0, struct vl_error *err);
/* Splits c->listen into host and port. */
int srv_config_listen_split(const char *listen, char *host, size_t cap, int *port);
/* The --help text. */
const char *srv_config_usage(void);

#endif
