/* SPDX-License-Identifier: MIT */
/* srv_slurm.c: batch script, Slurm commands and their parsers for the slurm executor (see
 * srv_slurm.h). Commands are fork+execve'd with a fixed argv and the daemon's environment
 * (plus SLURM_CONF when configured), stdin from /dev/null, stdout and stderr captured through
 * pipes up to SRV_SLURM_OUT_MAX / SRV_SLURM_ERR_MAX bytes, and killed after cmd_timeout. */
#define _GNU_SOURCE /* pipe2 */
#include "srv_slurm.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include "srv_log.h"
#include "srv_proc.h"
#include "velum/common.h"

extern char **environ;

#define SCRIPT_MAX 16384
#define ENV_MAX 4096 /* environment entries passed on */
#define CMD_ARGS_MAX (40 + SRV_SLURM_ARGS_MAX)

enum cmd { C_SBATCH, C_SQUEUE, C_SACCT, C_SCONTROL, C_SCANCEL, C_N };
static const char *cmd_names[C_N] = {"sbatch", "squeue", "sacct", "scontrol", "scancel"};

struct srv_slurm {
    char path[C_N][SRV_PATH_BYTES];
    char partition[128], account[128];
    char args_buf[1024];
    char *args[SRV_SLURM_ARGS_MAX];
    int nargs;
    uint64_t mem;
    double cmd_timeout;
    char conf_env[SRV_PATH_BYTES + 16]; /* "SLURM_CONF=..." or "" */
    char uid[32];
};

/* ---- parsers ---- */

int srv_slurm_quote(const char *s, char *out, size_t cap)
{
    size_t n = strlen(out);
    if (n + 1 >= cap)
        return -1;
    out[n++] = '\'';
    for (const char *p = s; *p != '\0'; p++) {
        if (*p == '\n' || *p == '\r')
            return -1;
        if (*p == '\'') {
            if (n + 4 >= cap)
                return -1;
            memcpy(out + n, "'\\''", 4);
            n += 4;
        } else {
            if (n + 1 >= cap)
                return -1;
            out[n++] = *p;
        }
    }
    if (n + 2 > cap)
        return -1;
    out[n++] = '\'';
    out[n] = '\0';
    return 0;
}

/* Copies at most cap-1 bytes of [p, p+len) into out, NUL-terminated. */
static void copy_span(char *out, size_t cap, const char *p, size_t len)
{
    if (len >= cap)
        len = cap - 1;
    memcpy(out, p, len);
    out[len] = '\0';
}

static int valid_jobid(const char *s)
{
    if (s[0] == '\0')
        return 0;
    for (const char *p = s; *p != '\0'; p++) {
        if (!isdigit((unsigned char)*p) && *p != '_')
            return 0;
    }
    return 1;
}

int srv_slurm_parse_parsable(const char *out, char jobid[SRV_SLURM_ID_MAX])
{
    /* "12345\n" or "12345;cluster\n"; sbatch may print warnings before it on stdout? It
     * prints them on stderr; take the last non-empty line to be safe. */
    const char *line = NULL;
    size_t len = 0;
    const char *p = out;
    while (*p != '\0') {
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        if (n > 0) {
            line = p;
            len = n;
        }
        p += n + (nl ? 1 : 0);
    }
    if (line == NULL)
        return -1;
    const char *semi = memchr(line, ';', len);
    if (semi != NULL)
        len = (size_t)(semi - line);
    if (len == 0 || len >= SRV_SLURM_ID_MAX)
        return -1;
    copy_span(jobid, SRV_SLURM_ID_MAX, line, len);
    return valid_jobid(jobid) ? 0 : -1;
}

int srv_slurm_parse_squeue_line(const char *line, struct srv_slurm_active *a)
{
    const char *b1 = strchr(line, '|');
    const char *b2 = b1 ? strchr(b1 + 1, '|') : NULL;
    if (b1 == NULL || b2 == NULL || b1 == line || (size_t)(b1 - line) >= SRV_SLURM_ID_MAX)
        return -1;
    copy_span(a->jobid, sizeof a->jobid, line, (size_t)(b1 - line));
    copy_span(a->state, sizeof a->state, b1 + 1, (size_t)(b2 - b1 - 1));
    size_t rl = strcspn(b2 + 1, "\r\n");
    copy_span(a->reason, sizeof a->reason, b2 + 1, rl);
    if (!valid_jobid(a->jobid) || a->state[0] == '\0')
        return -1;
    return 0;
}

/* "3:0" -> code 3, signal 0. */
static int parse_exit(const char *s, size_t len, struct srv_slurm_info *info)
{
    char buf[32];
    if (len == 0 || len >= sizeof buf)
        return -1;
    copy_span(buf, sizeof buf, s, len);
    char *colon = strchr(buf, ':');
    if (colon == NULL)
        return -1;
    *colon = '\0';
    char *e1 = NULL, *e2 = NULL;
    long c = strtol(buf, &e1, 10);
    long g = strtol(colon + 1, &e2, 10);
    if (e1 == buf || *e1 != '\0' || e2 == colon + 1 || *e2 != '\0' || c < 0 || c > 255 ||
        g < 0 || g > 255)
        return -1;
    info->has_exit = 1;
    info->exit_code = (int)c;
    info->exit_signal = (int)g;
    return 0;
}

static void info_clear(struct srv_slurm_info *info)
{
    memset(info, 0, sizeof *info);
}

int srv_slurm_parse_sacct(const char *out, struct srv_slurm_info *info)
{
    /* First line: State|ExitCode|NodeList, e.g. "CANCELLED by 0|0:15|node1". */
    info_clear(info);
    size_t ll = strcspn(out, "\n");
    char line[512];
    if (ll == 0 || ll >= sizeof line)
        return -1;
    copy_span(line, sizeof line, out, ll);
    char *b1 = strchr(line, '|');
    char *b2 = b1 ? strchr(b1 + 1, '|') : NULL;
    if (b1 == NULL || b2 == NULL)
        return -1;
    *b1 = '\0';
    *b2 = '\0';
    size_t sl = strcspn(line, " ");
    if (sl == 0)
        return -1;
    copy_span(info->state, sizeof info->state, line, sl);
    if (line[sl] == ' ')
        snprintf(info->reason, sizeof info->reason, "%s", line + sl + 1);
    if (parse_exit(b1 + 1, strlen(b1 + 1), info) != 0)
        return -1;
    snprintf(info->nodes, sizeof info->nodes, "%s", b2 + 1);
    info->source = "sacct";
    return 0;
}

/* The value of " KEY=" in scontrol's one-line output (up to the next blank). */
static int kv(const char *out, const char *key, const char **v, size_t *len)
{
    size_t kl = strlen(key);
    for (const char *p = out; (p = strstr(p, key)) != NULL; p += kl) {
        if (p != out && p[-1] != ' ' && p[-1] != '\n')
            continue;
        if (p[kl] != '=')
            continue;
        *v = p + kl + 1;
        *len = strcspn(*v, " \n");
        return 0;
    }
    return -1;
}

int srv_slurm_parse_scontrol(const char *out, struct srv_slurm_info *info)
{
    info_clear(info);
    const char *v = NULL;
    size_t len = 0;
    if (kv(out, "JobState", &v, &len) != 0 || len == 0)
        return -1;
    copy_span(info->state, sizeof info->state, v, len);
    if (kv(out, "Reason", &v, &len) == 0)
        copy_span(info->reason, sizeof info->reason, v, len);
    if (kv(out, "NodeList", &v, &len) == 0)
        copy_span(info->nodes, sizeof info->nodes, v, len);
    if (kv(out, "ExitCode", &v, &len) == 0)
        parse_exit(v, len, info);
    info->source = "scontrol";
    return 0;
}

enum srv_slurm_class srv_slurm_classify(const char *state)
{
    static const char *waiting[] = {"PENDING",     "CONFIGURING",  "REQUEUED",  "REQUEUE_HOLD",
                                    "REQUEUE_FED", "RESV_DEL_HOLD", "SUSPENDED", "STOPPED",
                                    "RESIZING"};
    static const char *running[] = {"RUNNING", "COMPLETING", "SIGNALING", "STAGE_OUT"};
    static const char *ended[] = {"COMPLETED", "FAILED",    "CANCELLED", "TIMEOUT",
                                  "OUT_OF_MEMORY", "NODE_FAIL", "BOOT_FAIL", "DEADLINE",
                                  "PREEMPTED", "REVOKED",   "SPECIAL_EXIT"};
    for (size_t i = 0; i < sizeof waiting / sizeof waiting[0]; i++) {
        if (strcmp(state, waiting[i]) == 0)
            return SRV_SLURM_WAITING;
    }
    for (size_t i = 0; i < sizeof running / sizeof running[0]; i++) {
        if (strcmp(state, running[i]) == 0)
            return SRV_SLURM_RUNNING;
    }
    for (size_t i = 0; i < sizeof ended / sizeof ended[0]; i++) {
        if (strcmp(state, ended[i]) == 0)
            return SRV_SLURM_ENDED;
    }
    return SRV_SLURM_UNKNOWN;
}

int srv_slurm_transient(const char *msg)
{
    static const char *pats[] = {"Unable to contact slurm controller",
                                 "Socket timed out",
                                 "Zero Bytes were transmitted",
                                 "Connection refused",
                                 "Resource temporarily unavailable",
                                 "try again",
                                 "Slurm temporarily unable",
                                 "Communication connection failure",
                                 "timed out after"};
    for (size_t i = 0; i < sizeof pats / sizeof pats[0]; i++) {
        if (strstr(msg, pats[i]) != NULL)
            return 1;
    }
    return 0;
}

/* ---- commands ---- */

struct cmd_out {
    char *out;
    size_t olen;
    char err[SRV_SLURM_ERR_MAX];
    size_t elen;
    int status; /* wait status; -1 when it could not run */
    int timed_out;
};

/* The environment of a command: the daemon's, with SLURM_CONF replaced when configured.
 * Returns a malloc'd array of borrowed strings. */
static char **cmd_env(const struct srv_slurm *s)
{
    size_t n = 0;
    while (environ != NULL && environ[n] != NULL && n < ENV_MAX)
        n++;
    char **env = calloc(n + 2, sizeof *env);
    if (env == NULL)
        return NULL;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (s->conf_env[0] != '\0' && strncmp(environ[i], "SLURM_CONF=", 11) == 0)
            continue;
        env[k++] = environ[i];
    }
    if (s->conf_env[0] != '\0')
        env[k++] = (char *)s->conf_env;
    env[k] = NULL;
    return env;
}

/* Appends got bytes of the command's stdout (to o->out, up to SRV_SLURM_OUT_MAX; *ocap its
 * capacity) or stderr (to o->err, truncated). */
static void keep_output(struct cmd_out *o, int is_out, size_t *ocap, const char *buf,
                        size_t got)
{
    size_t keep = got;
    if (!is_out) {
        if (o->elen + keep >= sizeof o->err)
            keep = sizeof o->err - 1 - o->elen;
        memcpy(o->err + o->elen, buf, keep);
        o->elen += keep;
        o->err[o->elen] = '\0';
        return;
    }
    if (o->olen + keep > SRV_SLURM_OUT_MAX)
        keep = SRV_SLURM_OUT_MAX - o->olen;
    if (o->olen + keep + 1 > *ocap) {
        size_t nc = *ocap;
        while (nc < o->olen + keep + 1)
            nc *= 2;
        char *t = realloc(o->out, nc);
        if (t == NULL)
            keep = 0;
        else {
            o->out = t;
            *ocap = nc;
        }
    }
    memcpy(o->out + o->olen, buf, keep);
    o->olen += keep;
    o->out[o->olen] = '\0';
}

/* Runs argv (argv[0] an absolute path) and captures its output. Returns 0 when it ran (see
 * o->status), -1 when it could not be started. o->out is malloc'd (NUL-terminated). */
static int run_cmd(const struct srv_slurm *s, char *const argv[], struct cmd_out *o)
{
    memset(o, 0, sizeof *o);
    o->status = -1;
    int po[2] = {-1, -1}, pe[2] = {-1, -1};
    int nullfd = -1;
    char **env = cmd_env(s);
    size_t ocap = 4096;
    o->out = malloc(ocap);
    if (env == NULL || o->out == NULL)
        goto fail;
    o->out[0] = '\0';
    nullfd = open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (nullfd < 0 || pipe2(po, O_CLOEXEC) != 0 || pipe2(pe, O_CLOEXEC) != 0)
        goto fail;
    pid_t pid = fork();
    if (pid < 0)
        goto fail;
    if (pid == 0) {
        srv_child_reset();
        int fds[3] = {nullfd, po[1], pe[1]};
        srv_child_exec(fds, 3, NULL, argv, env, "a Slurm command");
    }
    setpgid(pid, pid);
    close(po[1]);
    close(pe[1]);
    po[1] = pe[1] = -1;
    double deadline = srv_mono() + s->cmd_timeout;
    int open_o = 1, open_e = 1;
    while (open_o || open_e) {
        struct pollfd pf[2];
        int n = 0;
        if (open_o) {
            pf[n].fd = po[0];
            pf[n].events = POLLIN;
            n++;
        }
        if (open_e) {
            pf[n].fd = pe[0];
            pf[n].events = POLLIN;
            n++;
        }
        double left = deadline - srv_mono();
        if (left <= 0) {
            o->timed_out = 1;
            kill(-pid, SIGKILL);
            kill(pid, SIGKILL);
            break;
        }
        int r = poll(pf, (nfds_t)n, (int)(left * 1000) + 1);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            kill(-pid, SIGKILL); /* cannot watch it: do not wait on it forever */
            kill(pid, SIGKILL);
            break;
        }
        for (int i = 0; i < n; i++) {
            if (pf[i].revents == 0)
                continue;
            char buf[4096];
            ssize_t got = read(pf[i].fd, buf, sizeof buf);
            if (got < 0 && errno == EINTR)
                continue;
            if (got <= 0) {
                if (pf[i].fd == po[0])
                    open_o = 0;
                else
                    open_e = 0;
                continue;
            }
            keep_output(o, pf[i].fd == po[0], &ocap, buf, (size_t)got);
        }
    }
    int st = 0;
    while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
    }
    o->status = st;
    close(po[0]);
    close(pe[0]);
    close(nullfd);
    free(env);
    return 0;
fail:
    srv_error("slurm_command_failed", "cmd=%s reason=\"%s\"", argv[0], strerror(errno));
    for (int i = 0; i < 2; i++) {
        if (po[i] >= 0)
            close(po[i]);
        if (pe[i] >= 0)
            close(pe[i]);
    }
    if (nullfd >= 0)
        close(nullfd);
    free(env);
    free(o->out);
    o->out = NULL;
    return -1;
}

static int cmd_ok(const struct cmd_out *o)
{
    return o->status >= 0 && !o->timed_out && WIFEXITED(o->status) &&
           WEXITSTATUS(o->status) == 0;
}

/* The command's first stderr line (or a description of how it ended) into msg. */
static void cmd_msg(const char *name, const struct cmd_out *o, char *msg, size_t cap)
{
    if (o->timed_out) {
        snprintf(msg, cap, "%s timed out after the configured slurm_command_timeout", name);
        return;
    }
    size_t l = strcspn(o->err, "\n");
    size_t nl = strlen(name);
    if (l > nl && strncmp(o->err, name, nl) == 0 && o->err[nl] == ':') {
        snprintf(msg, cap, "%.*s", (int)l, o->err); /* "sbatch: error: ..." as it is */
        return;
    }
    if (l > 0) {
        snprintf(msg, cap, "%s: %.*s", name, (int)l, o->err);
        return;
    }
    if (o->status >= 0 && WIFEXITED(o->status))
        snprintf(msg, cap, "%s exited with status %d", name, WEXITSTATUS(o->status));
    else if (o->status >= 0 && WIFSIGNALED(o->status))
        snprintf(msg, cap, "%s was killed by signal %d", name, WTERMSIG(o->status));
    else
        snprintf(msg, cap, "%s could not be started", name);
}

static void cmd_free(struct cmd_out *o)
{
    free(o->out);
    o->out = NULL;
}

/* ---- life cycle ---- */

static int find_cmd(const char *bin_dir, const char *name, char *out, size_t cap)
{
    if (bin_dir != NULL && bin_dir[0] != '\0') {
        if (srv_fmt(out, cap, "%s/%s", bin_dir, name) != 0)
            return -1;
        return access(out, X_OK) == 0 ? 0 : -1;
    }
    const char *path = getenv("PATH");
    if (path == NULL || path[0] == '\0')
        path = "/usr/local/bin:/usr/bin:/bin";
    const char *p = path;
    while (*p != '\0') {
        size_t n = strcspn(p, ":");
        if (n > 0 && srv_fmt(out, cap, "%.*s/%s", (int)n, p, name) == 0 && out[0] == '/' &&
            access(out, X_OK) == 0)
            return 0;
        p += n + (p[n] == ':' ? 1 : 0);
    }
    return -1;
}

int srv_slurm_new(const struct srv_slurm_opts *o, struct srv_slurm **out, struct vl_error *err)
{
    int rc = VL_OK;
    *out = NULL;
    struct srv_slurm *s = calloc(1, sizeof *s);
    if (s == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    for (int i = 0; i < C_N; i++) {
        if (find_cmd(o->bin_dir, cmd_names[i], s->path[i], sizeof s->path[i]) != 0)
            VL_FAIL_GOTO(err, VL_EIO, "executor slurm: %s not found %s%s (install slurm-client or set "
                         "slurm_bin)", cmd_names[i], o->bin_dir && o->bin_dir[0] ? "in " : "in PATH",
                         o->bin_dir && o->bin_dir[0] ? o->bin_dir : "");
    }
    if (srv_fmt(s->partition, sizeof s->partition, "%s", o->partition ? o->partition : "") ||
        srv_fmt(s->account, sizeof s->account, "%s", o->account ? o->account : "") ||
        srv_fmt(s->args_buf, sizeof s->args_buf, "%s", o->sbatch_args ? o->sbatch_args : ""))
        VL_FAIL_GOTO(err, VL_ESPEC, "executor slurm: partition, account or sbatch arguments too long");
    if (o->conf != NULL && o->conf[0] != '\0' &&
        srv_fmt(s->conf_env, sizeof s->conf_env, "SLURM_CONF=%s", o->conf) != 0)
        VL_FAIL_GOTO(err, VL_ESPEC, "executor slurm: slurm_conf too long");
    char *save = NULL;
    for (char *t = strtok_r(s->args_buf, " \t", &save); t != NULL;
         t = strtok_r(NULL, " \t", &save)) {
        if (s->nargs == SRV_SLURM_ARGS_MAX)
            VL_FAIL_GOTO(err, VL_ESPEC, "executor slurm: more than %d slurm_sbatch_args",
                         SRV_SLURM_ARGS_MAX);
        if (t[0] != '-')
            VL_FAIL_GOTO(err, VL_ESPEC, "executor slurm: slurm_sbatch_args must be options (got %s)",
                         t);
        s->args[s->nargs++] = t;
    }
    s->mem = o->mem;
    s->cmd_timeout = o->cmd_timeout > 0 ? o->cmd_timeout : 30;
    snprintf(s->uid, sizeof s->uid, "%u", (unsigned)geteuid());
    *out = s;
    return VL_OK;
cleanup:
    free(s);
    return rc;
}

void srv_slurm_free(struct srv_slurm *s)
{
    free(s);
}

/* ---- the batch script ---- */

static int add(char *buf, size_t cap, const char *text)
{
    size_t n = strlen(buf);
    size_t t = strlen(text);
    if (n + t + 1 > cap)
        return -1;
    memcpy(buf + n, text, t + 1);
    return 0;
}

static int addq(char *buf, size_t cap, const char *word)
{
    return srv_slurm_quote(word, buf, cap);
}

int srv_slurm_write_script(const struct srv_slurm_job *j)
{
    char *b = calloc(1, SCRIPT_MAX);
    char spec[SRV_PATH_BYTES + 32], prog[SRV_PATH_BYTES + 32], st[SRV_PATH_BYTES + 32],
        tmp[SRV_PATH_BYTES + 32], threads[16], head[256];
    int rc = -1;
    if (b == NULL)
        return -1;
    if (srv_fmt(spec, sizeof spec, "%s/spec.json", j->dir) != 0 ||
        srv_fmt(prog, sizeof prog, "%s/progress.jsonl", j->dir) != 0 ||
        srv_fmt(st, sizeof st, "%s/exit_status", j->dir) != 0 ||
        srv_fmt(tmp, sizeof tmp, "%s/.exit_status.tmp", j->dir) != 0) {
        errno = ENAMETOOLONG;
        goto done;
    }
    snprintf(threads, sizeof threads, "%d", j->threads > 0 ? j->threads : 1);
    snprintf(head, sizeof head,
             "#!/bin/sh\n"
             "# Generated by velumd for job %s, attempt %d. Submitted with sbatch --parsable;\n"
             "# every word below is fixed by the daemon's config (no user data).\n",
             j->id, j->attempt);
    int bad = add(b, SCRIPT_MAX, head) ||
              add(b, SCRIPT_MAX,
                  "PATH=/usr/local/bin:/usr/bin:/bin\n"
                  "LC_ALL=C.UTF-8\n"
                  "HOME=/nonexistent\n"
                  "OMP_WAIT_POLICY=PASSIVE\n"
                  "export PATH LC_ALL HOME OMP_WAIT_POLICY\n"
                  "umask 022\n"
                  "cd ") ||
              addq(b, SCRIPT_MAX, j->dir) || add(b, SCRIPT_MAX, " || exit 4\n") ||
              add(b, SCRIPT_MAX,
                  "# The solver runs in the background so that this shell lives until it has\n"
                  "# written report.json: SIGTERM (scancel, time limit) is passed on to it.\n"
                  "child=\n"
                  "trap 'test -n \"$child\" && kill -TERM \"$child\" 2>/dev/null' TERM INT\n") ||
              addq(b, SCRIPT_MAX, j->solver) || add(b, SCRIPT_MAX, " ") ||
              addq(b, SCRIPT_MAX, spec) || add(b, SCRIPT_MAX, " --out ") ||
              addq(b, SCRIPT_MAX, j->dir) || add(b, SCRIPT_MAX, " --progress-file ") ||
              addq(b, SCRIPT_MAX, prog) || add(b, SCRIPT_MAX, " --job-id ") ||
              addq(b, SCRIPT_MAX, j->id) || add(b, SCRIPT_MAX, " --threads ") ||
              add(b, SCRIPT_MAX, threads) ||
              add(b, SCRIPT_MAX,
                  " --quiet --resume </dev/null &\n"
                  "child=$!\n"
                  "while :; do\n"
                  "    wait \"$child\"\n"
                  "    rc=$?\n"
                  "    kill -0 \"$child\" 2>/dev/null || break\n"
                  "done\n"
                  "printf '%s\\n' \"$rc\" >") ||
              addq(b, SCRIPT_MAX, tmp) || add(b, SCRIPT_MAX, " && mv -f ") ||
              addq(b, SCRIPT_MAX, tmp) || add(b, SCRIPT_MAX, " ") || addq(b, SCRIPT_MAX, st) ||
              add(b, SCRIPT_MAX, "\nexit \"$rc\"\n");
    if (bad) {
        errno = EINVAL;
        goto done;
    }
    rc = srv_write_file(j->dir, "slurm.sh", b, strlen(b), 1, NULL) == VL_OK ? 0 : -1;
done:
    free(b);
    return rc;
}

/* ---- sbatch, squeue, sacct, scontrol, scancel ---- */

int srv_slurm_submit(struct srv_slurm *s, const struct srv_slurm_job *j,
                     char jobid[SRV_SLURM_ID_MAX], char *msg, size_t cap, int *transient)
{
    char name[SRV_ID_LEN + 64], out[SRV_PATH_BYTES + 32], chdir_[SRV_PATH_BYTES + 32],
        script[SRV_PATH_BYTES + 32], cpus[32], tlim[32], mem[48], part[160], acct[160], nice[32];
    char *argv[CMD_ARGS_MAX];
    int a = 0;
    *transient = 0;
    msg[0] = '\0';
    if (srv_fmt(name, sizeof name, "--job-name=velum-%s", j->id) != 0 ||
        srv_fmt(out, sizeof out, "--output=%s/stderr.txt", j->dir) != 0 ||
        srv_fmt(chdir_, sizeof chdir_, "--chdir=%s", j->dir) != 0 ||
        srv_fmt(script, sizeof script, "%s/slurm.sh", j->dir) != 0) {
        snprintf(msg, cap, "job folder path too long for sbatch");
        return -1;
    }
    snprintf(cpus, sizeof cpus, "--cpus-per-task=%d", j->threads > 0 ? j->threads : 1);
    argv[a++] = s->path[C_SBATCH];
    argv[a++] = "--parsable";
    argv[a++] = name;
    argv[a++] = out;
    argv[a++] = "--open-mode=append";
    argv[a++] = chdir_;
    argv[a++] = "--nodes=1";
    argv[a++] = "--ntasks=1";
    argv[a++] = cpus;
    argv[a++] = "--export=NONE";
    snprintf(nice, sizeof nice, "--nice=%d", SRV_SLURM_NICE_BASE - j->priority);
    argv[a++] = nice;
    if (j->time_limit > 0) {
        long minutes = (long)((j->time_limit + 59.999) / 60.0);
        if (minutes < 1)
            minutes = 1;
        snprintf(tlim, sizeof tlim, "--time=%ld", minutes);
        argv[a++] = tlim;
    }
    if (s->mem > 0) {
        /* --mem takes megabytes without a suffix; round up. */
        unsigned long long mb = (unsigned long long)((s->mem + (1u << 20) - 1) >> 20);
        snprintf(mem, sizeof mem, "--mem=%lluM", mb);
        argv[a++] = mem;
    }
    if (s->partition[0] != '\0') {
        snprintf(part, sizeof part, "--partition=%s", s->partition);
        argv[a++] = part;
    }
    if (s->account[0] != '\0') {
        snprintf(acct, sizeof acct, "--account=%s", s->account);
        argv[a++] = acct;
    }
    for (int i = 0; i < s->nargs; i++)
        argv[a++] = s->args[i];
    argv[a++] = script;
    argv[a] = NULL;

    struct cmd_out o;
    if (run_cmd(s, argv, &o) != 0) {
        snprintf(msg, cap, "sbatch could not be started");
        *transient = 1;
        return -1;
    }
    int rc = -1;
    if (cmd_ok(&o) && srv_slurm_parse_parsable(o.out, jobid) == 0) {
        rc = 0;
    } else {
        cmd_msg("sbatch", &o, msg, cap);
        if (cmd_ok(&o))
            snprintf(msg, cap, "sbatch printed no job id: %.200s", o.out);
        *transient = o.timed_out || srv_slurm_transient(o.err);
    }
    cmd_free(&o);
    return rc;
}

int srv_slurm_squeue(struct srv_slurm *s, struct srv_slurm_active **out, size_t *n, char *msg,
                     size_t cap)
{
    char *argv[] = {s->path[C_SQUEUE], "--noheader", "--user", s->uid, "--format=%i|%T|%r",
                    NULL};
    struct cmd_out o;
    *out = NULL;
    *n = 0;
    msg[0] = '\0';
    if (run_cmd(s, argv, &o) != 0) {
        snprintf(msg, cap, "squeue could not be started");
        return -1;
    }
    if (!cmd_ok(&o)) {
        cmd_msg("squeue", &o, msg, cap);
        cmd_free(&o);
        return -1;
    }
    size_t lines = 0;
    for (size_t i = 0; i < o.olen; i++)
        lines += o.out[i] == '\n';
    struct srv_slurm_active *arr = calloc(lines + 1, sizeof *arr);
    if (arr == NULL) {
        snprintf(msg, cap, "out of memory");
        cmd_free(&o);
        return -1;
    }
    size_t k = 0;
    const char *p = o.out;
    while (*p != '\0' && k <= lines) {
        size_t l = strcspn(p, "\n");
        char line[512];
        if (l > 0 && l < sizeof line) {
            copy_span(line, sizeof line, p, l);
            if (srv_slurm_parse_squeue_line(line, &arr[k]) == 0)
                k++;
        }
        p += l + (p[l] == '\n' ? 1 : 0);
    }
    cmd_free(&o);
    *out = arr;
    *n = k;
    return 0;
}

int srv_slurm_lookup(struct srv_slurm *s, const char *jobid, struct srv_slurm_info *info,
                     char *msg, size_t cap)
{
    char idarg[SRV_SLURM_ID_MAX + 8];
    snprintf(idarg, sizeof idarg, "%s", jobid);
    char *sa[] = {s->path[C_SACCT], "--noheader", "--allocations", "--parsable2", "--jobs",
                  idarg, "--format=State,ExitCode,NodeList", NULL};
    char *sc[] = {s->path[C_SCONTROL], "--oneliner", "show", "job", idarg, NULL};
    struct cmd_out o;
    int sacct_failed = 1;
    msg[0] = '\0';
    info_clear(info);
    if (run_cmd(s, sa, &o) == 0) {
        if (cmd_ok(&o)) {
            sacct_failed = 0;
            if (srv_slurm_parse_sacct(o.out, info) == 0) {
                cmd_free(&o);
                return 0;
            }
        } else {
            cmd_msg("sacct", &o, msg, cap);
        }
        cmd_free(&o);
    }
    if (run_cmd(s, sc, &o) != 0)
        return -1;
    int rc = -1;
    if (cmd_ok(&o) && srv_slurm_parse_scontrol(o.out, info) == 0) {
        rc = 0;
    } else if (strstr(o.err, "Invalid job id") != NULL) {
        rc = 1; /* scontrol no longer knows it, and sacct (if it works) does not either */
    } else {
        char m2[256];
        cmd_msg("scontrol", &o, m2, sizeof m2);
        if (sacct_failed && msg[0] != '\0')
            snprintf(msg + strlen(msg), cap - strlen(msg), "; %s", m2);
        else
            snprintf(msg, cap, "%s", m2);
    }
    cmd_free(&o);
    return rc;
}

/* Runs scancel with argv: 0 on success, else -1 with its reason in msg. */
static int scancel(struct srv_slurm *s, char **argv, char *msg, size_t cap)
{
    struct cmd_out o;
    msg[0] = '\0';
    if (run_cmd(s, argv, &o) != 0) {
        snprintf(msg, cap, "scancel could not be started");
        return -1;
    }
    int rc = cmd_ok(&o) ? 0 : -1;
    if (rc != 0)
        cmd_msg("scancel", &o, msg, cap);
    cmd_free(&o);
    return rc;
}

int srv_slurm_cancel(struct srv_slurm *s, const char *jobid, char *msg, size_t cap)
{
    char idarg[SRV_SLURM_ID_MAX + 8];
    snprintf(idarg, sizeof idarg, "%s", jobid);
    char *argv[] = {s->path[C_SCANCEL], idarg, NULL};
    return scancel(s, argv, msg, cap);
}

int srv_slurm_cancel_name(struct srv_slurm *s, const char *id, char *msg, size_t cap)
{
    char name[SRV_ID_LEN + 32], user[64];
    if (srv_fmt(name, sizeof name, "--name=velum-%s", id) != 0) {
        snprintf(msg, cap, "job id too long");
        return -1;
    }
    snprintf(user, sizeof user, "--user=%s", s->uid);
    char *argv[] = {s->path[C_SCANCEL], name, user, NULL};
    return scancel(s, argv, msg, cap);
}
