/* SPDX-License-Identifier: MIT */
/* output/log.c: the job log DIR/log.txt, read by the daemon while the job runs (GET .../log).
 *
 * Each record is one line "[   12.345 s] message\n" (seconds since vl_log_open) written with one
 * write(2) on an O_APPEND descriptor, so a reader tailing the file sees whole lines. A record is
 * always one line: control characters in the message (embedded newlines included) become
 * spaces, trailing newlines are dropped, and a message longer than LOG_MSG_MAX is cut at a UTF-8
 * character boundary and ends in "...".
 *
 * A log must never stop a run: write failures are counted (vl_log_failures), the first one is
 * reported once on stderr, and SIGPIPE/SIGXFSZ raised by a log write (a closed echo pipe, a
 * file-size limit) are held off and discarded instead of killing the process. */

#include "velum/common.h"
#include "velum/output.h"
#include "velum/output_extra.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define LOG_MSG_MAX 4096            /* bytes of one message (before the prefix) */
#define LOG_LINE_MAX (LOG_MSG_MAX + 32)
#define LOG_NAME "log.txt"

struct vl_log {
    int fd;
    FILE *echo;
    double t0;
    unsigned long failures;
    char path[VL_OUT_PATH_MAX];
};

int vl_log_open(const char *dir, FILE *echo, struct vl_log **out, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_log *log = NULL;

    if (out == NULL || dir == NULL || dir[0] == '\0')
        VL_FAIL_GOTO(err, VL_EINTERNAL, "vl_log_open: no directory");
    *out = NULL;
    log = calloc(1, sizeof *log);
    if (log == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "vl_log_open: out of memory");
    log->fd = -1;
    int n = snprintf(log->path, sizeof log->path, "%s/%s", dir, LOG_NAME);
    if (n < 0 || (size_t)n >= sizeof log->path)
        VL_FAIL_GOTO(err, VL_EIO, "log path too long: %.200s/%s", dir, LOG_NAME);
    log->fd = open(log->path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log->fd < 0)
        VL_FAIL_GOTO(err, VL_EIO, "cannot open %s: %s", log->path, strerror(errno));
    log->echo = echo;
    log->t0 = vl_wall_seconds();
    *out = log;
    log = NULL;
cleanup:
    free(log);
    return rc;
}

unsigned long vl_log_failures(const struct vl_log *log)
{
    return log != NULL ? log->failures : 0;
}

/* Holds SIGPIPE and SIGXFSZ off this thread while a log write runs, and afterwards discards the
 * ones that write raised (a signal already pending before is left for its owner). */
struct sig_guard {
    sigset_t set, old;
    int pipe_was_pending, xfsz_was_pending;
};

static void guard_begin(struct sig_guard *g)
{
    sigset_t pending;
    sigemptyset(&g->set);
    sigaddset(&g->set, SIGPIPE);
    sigaddset(&g->set, SIGXFSZ);
    sigemptyset(&pending);
    sigpending(&pending);
    g->pipe_was_pending = sigismember(&pending, SIGPIPE) == 1;
    g->xfsz_was_pending = sigismember(&pending, SIGXFSZ) == 1;
    pthread_sigmask(SIG_BLOCK, &g->set, &g->old);
}

static void guard_end(struct sig_guard *g)
{
    sigset_t pending, drop;
    sigemptyset(&pending);
    sigemptyset(&drop);
    sigpending(&pending);
    if (!g->pipe_was_pending && sigismember(&pending, SIGPIPE) == 1)
        sigaddset(&drop, SIGPIPE);
    if (!g->xfsz_was_pending && sigismember(&pending, SIGXFSZ) == 1)
        sigaddset(&drop, SIGXFSZ);
    const struct timespec zero = {0, 0};
    while (sigismember(&drop, SIGPIPE) == 1 || sigismember(&drop, SIGXFSZ) == 1) {
        int s = sigtimedwait(&drop, NULL, &zero);
        if (s < 0)
            break;
        sigdelset(&drop, s);
    }
    pthread_sigmask(SIG_SETMASK, &g->old, NULL);
}

/* Writes all of buf to fd; returns 0 or -1 with errno. */
static int write_all(int fd, const char *buf, size_t len)
{
    while (len > 0) {
        ssize_t w = write(fd, buf, len);
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0)
            return -1;
        if (w == 0) {
            errno = EIO;
            return -1;
        }
        buf += w;
        len -= (size_t)w;
    }
    return 0;
}

/* Makes msg one line: control characters become spaces, trailing blanks from newlines go. */
static size_t one_line(char *msg, size_t len)
{
    for (size_t i = 0; i < len; i++) {
        unsigned char c = (unsigned char)msg[i];
        if ((c < 0x20 && c != '\t') || c == 0x7f)
            msg[i] = ' ';
    }
    while (len > 0 && msg[len - 1] == ' ')
        len--;
    return len;
}

void vl_log_printf(struct vl_log *log, const char *fmt, ...)
{
    char msg[LOG_MSG_MAX];
    char line[LOG_LINE_MAX];

    if (log == NULL || fmt == NULL)
        return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (n < 0) {
        n = snprintf(msg, sizeof msg, "(unprintable log message)");
    }
    size_t len = (size_t)n;
    if (len >= sizeof msg) {
        /* Truncated: cut at a character boundary and mark it. */
        len = sizeof msg - 4;
        while (len > 0 && ((unsigned char)msg[len] & 0xC0) == 0x80)
            len--;
        memcpy(msg + len, "...", 3);
        len += 3;
    }
    len = one_line(msg, len);
    double t = vl_wall_seconds() - log->t0;
    int p = snprintf(line, sizeof line, "[%9.3f s] %.*s\n", t, (int)len, msg);
    if (p < 0)
        return;
    size_t plen = (size_t)p < sizeof line ? (size_t)p : sizeof line - 1;

    struct sig_guard g;
    guard_begin(&g);
    if (log->fd >= 0 && write_all(log->fd, line, plen) != 0) {
        int e = errno;
        log->failures++;
        if (log->failures == 1) {
            /* stderr is unbuffered: one report, whatever happens to it. */
            fprintf(stderr, "velum: cannot write %s: %s (further log failures are not reported)\n",
                    log->path, strerror(e));
        }
    }
    if (log->echo != NULL) {
        fwrite(line, 1, plen, log->echo);
        fflush(log->echo);
        clearerr(log->echo);
    }
    guard_end(&g);
}

void vl_log_close(struct vl_log *log)
{
    if (log == NULL)
        return;
    if (log->fd >= 0)
        close(log->fd);
    free(log);
}
