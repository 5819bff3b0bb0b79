/* SPDX-License-Identifier: MIT */
/* srv_config.c: defaults, config file and flags of velumd (see srv_config.h and
 * config/velumd.conf for the meaning of every key). */
#include "srv_config.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "srv_util.h"

void srv_config_defaults(struct srv_config *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->listen, sizeof c->listen, "%s", SRV_DEFAULT_LISTEN);
    snprintf(c->data_dir, sizeof c->data_dir, "%s", SRV_DEFAULT_DATA);
    c->workers = 0;
    c->executor = SRV_EXEC_LOCAL;
    c->max_queued = SRV_DEFAULT_MAX_QUEUED;
    c->max_body = SRV_DEFAULT_MAX_BODY;
    c->max_mesh = SRV_DEFAULT_MAX_MESH;
    c->http_threads = 0;
    c->conn_limit = SRV_DEFAULT_CONN_LIMIT;
    c->per_ip_limit = SRV_DEFAULT_PER_IP_LIMIT;
    c->conn_timeout = SRV_DEFAULT_CONN_TIMEOUT;
    c->max_attempts = SRV_DEFAULT_MAX_ATTEMPTS;
    c->job_timeout = SRV_DEFAULT_JOB_TIMEOUT;
    c->cancel_grace = SRV_DEFAULT_CANCEL_GRACE;
    c->drain_timeout = SRV_DEFAULT_DRAIN_TIMEOUT;
    c->retry_after = SRV_DEFAULT_RETRY_AFTER;
    c->idem_ttl = SRV_DEFAULT_IDEM_TTL;
    c->progress_interval = SRV_DEFAULT_PROGRESS_INTERVAL;
    c->slurm_max_jobs = SRV_DEFAULT_SLURM_MAX_JOBS;
    c->slurm_poll_interval = SRV_DEFAULT_SLURM_POLL;
    c->slurm_command_timeout = SRV_DEFAULT_SLURM_CMD_TIMEOUT;
    c->slurm_time_margin = SRV_DEFAULT_SLURM_TIME_MARGIN;
    c->max_sweep_jobs = SRV_DEFAULT_MAX_SWEEP_JOBS;
    c->retention_interval = SRV_DEFAULT_RETENTION_INTERVAL;
    snprintf(c->webhook_hosts, sizeof c->webhook_hosts, "%s", SRV_DEFAULT_WEBHOOK_HOSTS);
    c->webhook_retry_base = SRV_DEFAULT_WEBHOOK_RETRY_BASE;
    c->webhook_retry_max = SRV_DEFAULT_WEBHOOK_RETRY_MAX;
    c->webhook_max_attempts = SRV_DEFAULT_WEBHOOK_MAX_ATTEMPTS;
    c->webhook_timeout = SRV_DEFAULT_WEBHOOK_TIMEOUT;
}

/* Integer in [lo, hi]. */
static int parse_long(const char *v, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    long x = strtol(v, &end, 10);
    if (errno != 0 || end == v || *end != '\0' || x < lo || x > hi)
        return -1;
    *out = x;
    return 0;
}

/* Bytes with an optional suffix K, M, G, T (powers of 1024; "KiB" etc. also accepted). */
static int parse_size(const char *v, uint64_t *out)
{
    char *end = NULL;
    errno = 0;
    if (v[0] == '-')
        return -1;
    unsigned long long x = strtoull(v, &end, 10);
    if (errno != 0 || end == v)
        return -1;
    uint64_t mul = 1;
    if (*end != '\0') {
        char u = (char)toupper((unsigned char)*end);
        if (u == 'K')
            mul = 1ull << 10;
        else if (u == 'M')
            mul = 1ull << 20;
        else if (u == 'G')
            mul = 1ull << 30;
        else if (u == 'T')
            mul = 1ull << 40;
        else
            return -1;
        end++;
        if (strcmp(end, "iB") != 0 && strcmp(end, "B") != 0 && *end != '\0')
            return -1;
    }
    if (x > UINT64_MAX / mul)
        return -1;
    *out = (uint64_t)x * mul;
    return 0;
}

/* Seconds, with an optional suffix s, m, h, d. */
static int parse_seconds(const char *v, double *out)
{
    char *end = NULL;
    errno = 0;
    double x = strtod(v, &end);
    if (errno != 0 || end == v || !(x >= 0) || x > 1e9)
        return -1;
    if (strcmp(end, "m") == 0)
        x *= 60;
    else if (strcmp(end, "h") == 0)
        x *= 3600;
    else if (strcmp(end, "d") == 0)
        x *= 86400;
    else if (strcmp(end, "s") != 0 && *end != '\0')
        return -1;
    *out = x;
    return 0;
}

static int parse_bool(const char *v, int *out)
{
    if (strcmp(v, "true") == 0 || strcmp(v, "yes") == 0 || strcmp(v, "1") == 0 ||
        strcmp(v, "on") == 0) {
        *out = 1;
        return 0;
    }
    if (strcmp(v, "false") == 0 || strcmp(v, "no") == 0 || strcmp(v, "0") == 0 ||
        strcmp(v, "off") == 0) {
        *out = 0;
        return 0;
    }
    return -1;
}

static int copy_str(char *dst, size_t cap, const char *v)
{
    return srv_fmt(dst, cap, "%s", v);
}

int srv_config_listen_split(const char *listen, char *host, size_t cap, int *port)
{
    const char *colon = strrchr(listen, ':');
    if (colon == NULL || colon == listen)
        return -1;
    size_t hl = (size_t)(colon - listen);
    const char *h = listen;
    if (listen[0] == '[') {
        if (hl < 3 || listen[hl - 1] != ']')
            return -1;
        h = listen + 1;
        hl -= 2;
    }
    if (hl + 1 > cap)
        return -1;
    memcpy(host, h, hl);
    host[hl] = '\0';
    long p;
    if (parse_long(colon + 1, 0, 65535, &p) != 0)
        return -1;
    *port = (int)p;
    return 0;
}

#define SET_NOT_MINE 1

/* The keys of tokens, sweeps, retention and webhooks: VL_OK, VL_ESPEC, or SET_NOT_MINE. */
static int set_extension(struct srv_config *c, const char *key, const char *v,
                         struct vl_error *err)
{
    long l = 0;
#define BAD(what) return VL_FAIL(err, VL_ESPEC, "%s: %s (got \"%s\")", key, what, v)
    if (strcmp(key, "tokens_file") == 0) {
        if (copy_str(c->tokens_file, sizeof c->tokens_file, v) != 0)
            BAD("too long");
    } else if (strcmp(key, "max_sweep_jobs") == 0) {
        if (parse_long(v, 1, 100000, &l) != 0)
            BAD("expected an integer 1..100000");
        c->max_sweep_jobs = l;
    } else if (strcmp(key, "retention_age") == 0) {
        if (parse_seconds(v, &c->retention_age) != 0)
            BAD("expected seconds, e.g. 30d (0 = keep finished jobs)");
    } else if (strcmp(key, "retention_max_bytes") == 0) {
        if (parse_size(v, &c->retention_max_bytes) != 0)
            BAD("expected a size, e.g. 50G (0 = no limit)");
    } else if (strcmp(key, "retention_interval") == 0) {
        if (parse_seconds(v, &c->retention_interval) != 0 || c->retention_interval < 0.1 ||
            c->retention_interval > 86400)
            BAD("expected seconds 0.1..86400");
    } else if (strcmp(key, "webhook_secret_file") == 0) {
        if (copy_str(c->webhook_secret_file, sizeof c->webhook_secret_file, v) != 0)
            BAD("too long");
    } else if (strcmp(key, "webhook_hosts") == 0) {
        if (copy_str(c->webhook_hosts, sizeof c->webhook_hosts, v) != 0)
            BAD("too long");
    } else if (strcmp(key, "webhook_retry_base") == 0) {
        if (parse_seconds(v, &c->webhook_retry_base) != 0 || c->webhook_retry_base < 0.05 ||
            c->webhook_retry_base > 86400)
            BAD("expected seconds 0.05..86400");
    } else if (strcmp(key, "webhook_retry_max") == 0) {
        if (parse_seconds(v, &c->webhook_retry_max) != 0 || c->webhook_retry_max < 0.05 ||
            c->webhook_retry_max > 7 * 86400)
            BAD("expected seconds 0.05..7d");
    } else if (strcmp(key, "webhook_max_attempts") == 0) {
        if (parse_long(v, 1, 1000, &l) != 0)
            BAD("expected an integer 1..1000");
        c->webhook_max_attempts = (int)l;
    } else if (strcmp(key, "webhook_timeout") == 0) {
        if (parse_seconds(v, &c->webhook_timeout) != 0 || c->webhook_timeout < 0.1 ||
            c->webhook_timeout > 600)
            BAD("expected seconds 0.1..600");
    } else {
        return SET_NOT_MINE;
    }
#undef BAD
    return VL_OK;
}

/* The keys of the Slurm executor: VL_OK, VL_ESPEC, or SET_NOT_MINE. */
static int set_slurm(struct srv_config *c, const char *key, const char *v, struct vl_error *err)
{
    long l = 0;
#define BAD(what) return VL_FAIL(err, VL_ESPEC, "%s: %s (got \"%s\")", key, what, v)
    if (strcmp(key, "slurm_partition") == 0) {
        if (copy_str(c->slurm_partition, sizeof c->slurm_partition, v) != 0 ||
            strpbrk(v, " \t,") != NULL)
            BAD("expected one partition name");
    } else if (strcmp(key, "slurm_account") == 0) {
        if (copy_str(c->slurm_account, sizeof c->slurm_account, v) != 0 ||
            strpbrk(v, " \t,") != NULL)
            BAD("expected one account name");
    } else if (strcmp(key, "slurm_bin") == 0) {
        if (copy_str(c->slurm_bin, sizeof c->slurm_bin, v) != 0)
            BAD("too long");
    } else if (strcmp(key, "slurm_conf") == 0) {
        if (copy_str(c->slurm_conf, sizeof c->slurm_conf, v) != 0)
            BAD("too long");
    } else if (strcmp(key, "slurm_sbatch_args") == 0) {
        if (copy_str(c->slurm_sbatch_args, sizeof c->slurm_sbatch_args, v) != 0)
            BAD("too long");
    } else if (strcmp(key, "slurm_mem") == 0) {
        if (parse_size(v, &c->slurm_mem) != 0)
            BAD("expected a size (0 = the partition's default)");
    } else if (strcmp(key, "slurm_max_jobs") == 0) {
        if (parse_long(v, 1, SRV_MAX_SLURM_JOBS, &l) != 0)
            BAD("expected an integer 1..100000");
        c->slurm_max_jobs = (int)l;
    } else if (strcmp(key, "slurm_poll_interval") == 0) {
        if (parse_seconds(v, &c->slurm_poll_interval) != 0 || c->slurm_poll_interval < 0.2 ||
            c->slurm_poll_interval > 600)
            BAD("expected seconds 0.2..600");
    } else if (strcmp(key, "slurm_command_timeout") == 0) {
        if (parse_seconds(v, &c->slurm_command_timeout) != 0 ||
            c->slurm_command_timeout < 1 || c->slurm_command_timeout > 600)
            BAD("expected seconds 1..600");
    } else if (strcmp(key, "slurm_time_margin") == 0) {
        if (parse_seconds(v, &c->slurm_time_margin) != 0 || c->slurm_time_margin > 86400)
            BAD("expected seconds 0..86400");
    } else {
        return SET_NOT_MINE;
    }
#undef BAD
    return VL_OK;
}

/* The keys of a job's limits and its solver: VL_OK, VL_ESPEC, or SET_NOT_MINE. */
static int set_jobs(struct srv_config *c, const char *key, const char *v, struct vl_error *err)
{
    long l = 0;
#define BAD(what) return VL_FAIL(err, VL_ESPEC, "%s: %s (got \"%s\")", key, what, v)
    if (strcmp(key, "max_attempts") == 0) {
        if (parse_long(v, 1, 100, &l) != 0)
            BAD("expected an integer 1..100");
        c->max_attempts = (int)l;
    } else if (strcmp(key, "job_timeout") == 0) {
        if (parse_seconds(v, &c->job_timeout) != 0)
            BAD("expected seconds (0 = no limit)");
    } else if (strcmp(key, "cancel_grace") == 0) {
        if (parse_seconds(v, &c->cancel_grace) != 0 || c->cancel_grace > 3600)
            BAD("expected seconds 0..3600");
    } else if (strcmp(key, "drain_timeout") == 0) {
        if (parse_seconds(v, &c->drain_timeout) != 0 || c->drain_timeout > 86400)
            BAD("expected seconds 0..86400");
    } else if (strcmp(key, "memory_limit") == 0) {
        if (parse_size(v, &c->memory_limit) != 0)
            BAD("expected a size (0 = no limit)");
    } else if (strcmp(key, "file_size_limit") == 0) {
        if (parse_size(v, &c->file_size_limit) != 0)
            BAD("expected a size (0 = no limit)");
    } else if (strcmp(key, "solver") == 0) {
        if (copy_str(c->solver, sizeof c->solver, v) != 0)
            BAD("too long");
    } else if (strcmp(key, "solver_threads") == 0) {
        if (parse_long(v, 0, 1024, &l) != 0)
            BAD("expected an integer 0..1024 (0 = what the spec says)");
        c->solver_threads = (int)l;
    } else {
        return SET_NOT_MINE;
    }
#undef BAD
    return VL_OK;
}

int srv_config_set(struct srv_config *c, const char *key, const char *value, struct vl_error *err)
{
    long l = 0;
    int b = 0;
    const char *v = value;
    int ext = set_extension(c, key, value, err);
    if (ext == SET_NOT_MINE)
        ext = set_slurm(c, key, value, err);
    if (ext == SET_NOT_MINE)
        ext = set_jobs(c, key, value, err);
    if (ext != SET_NOT_MINE)
        return ext;
#define BAD(what) return VL_FAIL(err, VL_ESPEC, "%s: %s (got \"%s\")", key, what, v)
    if (strcmp(key, "listen") == 0) {
        char host[256];
        int port;
        if (srv_config_listen_split(v, host, sizeof host, &port) != 0)
            BAD("expected ADDR:PORT, e.g. 127.0.0.1:8080 or [::1]:8080");
        if (copy_str(c->listen, sizeof c->listen, v) != 0)
            BAD("too long");
    } else if (strcmp(key, "data") == 0 || strcmp(key, "data_dir") == 0) {
        if (v[0] == '\0' || copy_str(c->data_dir, sizeof c->data_dir, v) != 0)
            BAD("expected a folder path");
    } else if (strcmp(key, "workers") == 0) {
        if (parse_long(v, 0, SRV_MAX_WORKERS, &l) != 0)
            BAD("expected an integer 0..1024 (0 = one per core)");
        c->workers = (int)l;
    } else if (strcmp(key, "executor") == 0) {
        if (strcmp(v, "local") == 0)
            c->executor = SRV_EXEC_LOCAL;
        else if (strcmp(v, "slurm") == 0)
            c->executor = SRV_EXEC_SLURM;
        else
            BAD("expected local or slurm");
    } else if (strcmp(key, "max_queued") == 0) {
        if (parse_long(v, 1, 100000000L, &l) != 0)
            BAD("expected an integer >= 1");
        c->max_queued = l;
    } else if (strcmp(key, "max_body") == 0) {
        uint64_t s;
        if (parse_size(v, &s) != 0 || s < 1024 || s > SRV_MAX_BODY_LIMIT)
            BAD("expected a size from 1K to 1G");
        c->max_body = s;
    } else if (strcmp(key, "max_mesh_bytes") == 0) {
        uint64_t s;
        if (parse_size(v, &s) != 0 || s < 1024 || s > SRV_MAX_BODY_LIMIT)
            BAD("expected a size from 1K to 1G");
        c->max_mesh = s;
    } else if (strcmp(key, "http_threads") == 0) {
        if (parse_long(v, 0, SRV_MAX_HTTP_THREADS, &l) != 0)
            BAD("expected an integer 0..256 (0 = auto)");
        c->http_threads = (int)l;
    } else if (strcmp(key, "connection_limit") == 0) {
        if (parse_long(v, 1, 1000000, &l) != 0)
            BAD("expected an integer >= 1");
        c->conn_limit = (int)l;
    } else if (strcmp(key, "per_ip_connection_limit") == 0) {
        if (parse_long(v, 0, 1000000, &l) != 0)
            BAD("expected an integer >= 0 (0 = no limit)");
        c->per_ip_limit = (int)l;
    } else if (strcmp(key, "connection_timeout") == 0) {
        double s;
        if (parse_seconds(v, &s) != 0 || s < 1 || s > 86400)
            BAD("expected seconds from 1 to 86400");
        c->conn_timeout = (int)s;
    } else if (strcmp(key, "token_file") == 0) {
        if (copy_str(c->token_file, sizeof c->token_file, v) != 0)
            BAD("too long");
    } else if (strcmp(key, "log_format") == 0) {
        if (strcmp(v, "logfmt") == 0)
            c->log_json = 0;
        else if (strcmp(v, "json") == 0)
            c->log_json = 1;
        else
            BAD("expected logfmt or json");
    } else if (strcmp(key, "log_level") == 0) {
        if (strcmp(v, "debug") == 0)
            c->log_debug = 1;
        else if (strcmp(v, "info") == 0)
            c->log_debug = 0;
        else
            BAD("expected info or debug");
    } else if (strcmp(key, "retry_after") == 0) {
        if (parse_long(v, 1, 3600, &l) != 0)
            BAD("expected seconds 1..3600");
        c->retry_after = (int)l;
    } else if (strcmp(key, "idempotency_ttl") == 0) {
        double s;
        if (parse_seconds(v, &s) != 0 || s < 1)
            BAD("expected seconds >= 1");
        c->idem_ttl = (int)s;
    } else if (strcmp(key, "progress_interval") == 0) {
        if (parse_seconds(v, &c->progress_interval) != 0 || c->progress_interval > 60)
            BAD("expected seconds 0..60");
    } else if (strcmp(key, "auth") == 0) {
        /* "auth = none" is accepted for clarity; a token file turns bearer auth on. */
        if (parse_bool(v, &b) != 0 && strcmp(v, "none") != 0)
            BAD("expected none");
    } else {
        return VL_FAIL(err, VL_ESPEC, "unknown setting \"%s\"", key);
    }
#undef BAD
    return VL_OK;
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r'))
        s[--n] = '\0';
    return s;
}

int srv_config_parse_text(struct srv_config *c, const char *text, const char *name,
                          struct vl_error *err)
{
    int lineno = 0;
    const char *p = text;
    while (*p != '\0') {
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        char line[2048];
        lineno++;
        if (n >= sizeof line)
            return VL_FAIL(err, VL_ESPEC, "%s:%d: line too long", name, lineno);
        memcpy(line, p, n);
        line[n] = '\0';
        p += n + (nl ? 1 : 0);
        char *hash = strchr(line, '#');
        if (hash != NULL)
            *hash = '\0';
        char *s = trim(line);
        if (*s == '\0')
            continue;
        char *eq = strchr(s, '=');
        if (eq == NULL)
            return VL_FAIL(err, VL_ESPEC, "%s:%d: expected key = value", name, lineno);
        *eq = '\0';
        char *key = trim(s);
        char *val = trim(eq + 1);
        size_t vl = strlen(val);
        if (vl >= 2 && val[0] == '"' && val[vl - 1] == '"') {
            val[vl - 1] = '\0';
            val++;
        }
        struct vl_error e = {0};
        if (srv_config_set(c, key, val, &e) != VL_OK)
            return VL_FAIL(err, VL_ESPEC, "%s:%d: %s", name, lineno, e.msg);
    }
    return VL_OK;
}

/* Flag -> config key. */
static const char *flag_key(const char *flag)
{
    static const char *map[][2] = {
        {"--listen", "listen"},         {"--data", "data"},
        {"--workers", "workers"},       {"--executor", "executor"},
        {"--max-queued", "max_queued"}, {"--max-body", "max_body"},
        {"--max-mesh-bytes", "max_mesh_bytes"},
        {"--token-file", "token_file"}, {"--log-format", "log_format"},
        {"--tokens-file", "tokens_file"},
        {"--log-level", "log_level"},   {"--solver", "solver"},
        {"--http-threads", "http_threads"}, {"--job-timeout", "job_timeout"},
        {"--cancel-grace", "cancel_grace"}, {"--drain-timeout", "drain_timeout"},
        {"--max-attempts", "max_attempts"}, {"--memory-limit", "memory_limit"},
    };
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++) {
        if (strcmp(flag, map[i][0]) == 0)
            return map[i][1];
    }
    return NULL;
}

int srv_config_parse_args(struct srv_config *c, int argc, char **argv, int *help, int *version,
                          struct vl_error *err)
{
    *help = 0;
    *version = 0;
    /* The config file first, wherever --config appears, so that flags override it. */
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--config") != 0)
            continue;
        if (i + 1 >= argc)
            return VL_FAIL(err, VL_ESPEC, "--config needs a file");
        char *text = NULL;
        size_t len = 0;
        struct vl_error e = {0};
        if (srv_read_file(argv[i + 1], 1u << 20, &text, &len, &e) != VL_OK)
            return VL_FAIL(err, VL_ESPEC, "--config: %s", e.msg);
        int rc = srv_config_parse_text(c, text, argv[i + 1], err);
        free(text);
        if (rc != VL_OK)
            return rc;
    }
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            *help = 1;
            continue;
        }
        if (strcmp(a, "--version") == 0) {
            *version = 1;
            continue;
        }
        if (strcmp(a, "--config") == 0) {
            i++;
            continue;
        }
        char flag[64];
        const char *val = NULL;
        const char *eq = strchr(a, '=');
        if (eq != NULL && (size_t)(eq - a) < sizeof flag) {
            memcpy(flag, a, (size_t)(eq - a));
            flag[eq - a] = '\0';
            val = eq + 1;
        } else {
            if (srv_fmt(flag, sizeof flag, "%s", a) != 0)
                return VL_FAIL(err, VL_ESPEC, "unknown option %.60s", a);
        }
        const char *key = flag_key(flag);
        if (key == NULL)
            return VL_FAIL(err, VL_ESPEC, "unknown option %s (see --help)", flag);
        if (val == NULL) {
            if (i + 1 >= argc)
                return VL_FAIL(err, VL_ESPEC, "%s needs a value", flag);
            val = argv[++i];
        }
        int rc = srv_config_set(c, key, val, err);
        if (rc != VL_OK)
            return rc;
    }
    return VL_OK;
}

/* Appends the named tokens of tokens_file (when set) to c->tokens. */
static int read_tokens_file(struct srv_config *c, struct vl_error *err)
{
    if (c->tokens_file[0] == '\0')
        return VL_OK;
    char *text = NULL;
    size_t len = 0;
    struct vl_error e = {0};
    if (srv_read_file(c->tokens_file, 1u << 20, &text, &len, &e) != VL_OK)
        return VL_FAIL(err, VL_ESPEC, "tokens file: %s", e.msg);
    int rc = srv_auth_parse(text, c->tokens_file, c->tokens, &c->n_tokens, err);
    free(text);
    if (rc == VL_OK && c->n_tokens == 0)
        rc = VL_FAIL(err, VL_ESPEC, "tokens file %s defines no token", c->tokens_file);
    return rc;
}

/* Reads the webhook signing secret (when webhook_secret_file is set). */
static int read_webhook_secret(struct srv_config *c, struct vl_error *err)
{
    if (c->webhook_secret_file[0] == '\0')
        return VL_OK;
    char *text = NULL;
    size_t len = 0;
    struct vl_error e = {0};
    if (srv_read_file(c->webhook_secret_file, sizeof c->webhook_secret - 1, &text, &len, &e) !=
        VL_OK)
        return VL_FAIL(err, VL_ESPEC, "webhook secret file: %s", e.msg);
    while (len > 0 && (text[len - 1] == '\n' || text[len - 1] == '\r' || text[len - 1] == ' ' ||
                       text[len - 1] == '\t'))
        text[--len] = '\0';
    int rc = VL_OK;
    if (len < 16)
        rc = VL_FAIL(err, VL_ESPEC, "webhook secret in %s is shorter than 16 characters",
                     c->webhook_secret_file);
    else
        memcpy(c->webhook_secret, text, len + 1);
    free(text);
    return rc;
}

int srv_config_finish(struct srv_config *c, const char *argv0, struct vl_error *err)
{
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    if (cores < 1)
        cores = 1;
    if (c->workers == 0)
        c->workers = (int)(cores > SRV_MAX_WORKERS ? SRV_MAX_WORKERS : cores);
    if (c->http_threads == 0)
        c->http_threads = (int)(cores * 2 < 4 ? 4 : (cores * 2 > 32 ? 32 : cores * 2));
    if (c->solver[0] == '\0') {
        char self[SRV_PATH_MAX];
        ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
        if (n <= 0) {
            if (argv0 == NULL || srv_fmt(self, sizeof self, "%s", argv0) != 0)
                return VL_FAIL(err, VL_ESPEC, "cannot locate velum-solve; set solver =");
        } else {
            self[n] = '\0';
        }
        char *slash = strrchr(self, '/');
        if (slash == NULL)
            return VL_FAIL(err, VL_ESPEC, "cannot locate velum-solve; set solver =");
        *slash = '\0';
        if (srv_fmt(c->solver, sizeof c->solver, "%s/velum-solve", self) != 0)
            return VL_FAIL(err, VL_ESPEC, "solver path too long");
    }
    if (c->token_file[0] != '\0') {
        char *text = NULL;
        size_t len = 0;
        struct vl_error e = {0};
        if (srv_read_file(c->token_file, sizeof c->token - 1, &text, &len, &e) != VL_OK)
            return VL_FAIL(err, VL_ESPEC, "token file: %s", e.msg);
        while (len > 0 && (text[len - 1] == '\n' || text[len - 1] == '\r' ||
                           text[len - 1] == ' ' || text[len - 1] == '\t'))
            text[--len] = '\0';
        if (len < 16) {
            free(text);
            return VL_FAIL(err, VL_ESPEC, "token in %s is shorter than 16 characters",
                           c->token_file);
        }
        memcpy(c->token, text, len + 1);
        free(text);
        struct srv_token *t = &c->tokens[c->n_tokens++];
        memset(t, 0, sizeof *t);
        snprintf(t->name, sizeof t->name, "default");
        t->role = SRV_ROLE_ADMIN;
        memcpy(t->secret, c->token, len + 1);
    }
    int rc = read_tokens_file(c, err);
    if (rc == VL_OK)
        rc = read_webhook_secret(c, err);
    return rc;
}

const char *srv_config_usage(void)
{
    return "usage: velumd [--config FILE] [--listen ADDR:PORT] [--data DIR] [--workers N]\n"
           "              [--executor local|slurm] [--max-queued N] [--max-body SIZE]\n"
           "              [--max-mesh-bytes SIZE]\n"
           "              [--token-file FILE] [--tokens-file FILE]\n"
           "              [--log-format logfmt|json] [--log-level info|debug]\n"
           "              [--solver PATH] [--http-threads N] [--job-timeout SECONDS]\n"
           "              [--cancel-grace SECONDS] [--drain-timeout SECONDS]\n"
           "              [--max-attempts N] [--memory-limit SIZE] [--version]\n"
           "Defaults: 127.0.0.1:8080, data dir ./var, one worker per core, local executor,\n"
           "at most 10000 jobs queued. Flags override the config file (see config/velumd.conf).\n";
}
