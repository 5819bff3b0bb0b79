/* SPDX-License-Identifier: MIT */
/* output/progress.c: progress lines and termination records shared by both solvers (run.h). */
#include "velum/output.h"
#include "velum/run.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <stdlib.h>
#include <unistd.h>

#define PROGRESS_MIN_INTERVAL 0.25 /* seconds between progress lines */
#define PROGRESS_PLAIN_PERIOD 3.0  /* seconds between plain progress lines in the log */

static void write_all(int fd, const char *buf, size_t len)
{
    while (len > 0) {
        ssize_t n = write(fd, buf, len);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            return; /* a closed progress pipe must not stop the run */
        buf += n;
        len -= (size_t)n;
    }
}

/* Whether a plain progress line is due: one per PROGRESS_PLAIN_PERIOD window of wall time since
 * the start of the program, the first call (last_progress still 0) included. Needs no state
 * beyond the time of the previous progress call. */
static int plain_line_due(const struct vl_run *r, double now)
{
    double prev = r->last_progress > 0 ? r->last_progress - r->t_start : -1.0;
    return floor((now - r->t_start) / PROGRESS_PLAIN_PERIOD) > floor(prev / PROGRESS_PLAIN_PERIOD);
}

/* Without a terminal the bar becomes a log line "progress 42% step 1200: message" at most once
 * every PROGRESS_PLAIN_PERIOD seconds: it goes to log.txt, and to stderr unless velum-solve runs
 * --quiet (the log's echo), so a redirected or piped stderr gets whole lines, no carriage
 * returns. The final line (force with fraction 1) is left to the log's own termination line. */
void vl_run_progress(struct vl_run *r, double fraction, long step, const char *message, int force)
{
    double now = vl_wall_seconds();
    if (!force && now - r->last_progress < PROGRESS_MIN_INTERVAL)
        return;
    int plain = !r->progress_tty && !(force && fraction >= 1) && plain_line_due(r, now);
    r->last_progress = now;
    if (fraction < 0)
        fraction = 0;
    if (fraction > 1)
        fraction = 1;
    /* a residual that rises for a while must not make the job look as if it went backwards */
    if (fraction < r->fraction_max)
        fraction = r->fraction_max;
    r->fraction_max = fraction;
    if (r->progress_fd >= 0) {
        json_t *j = json_pack("{s:f, s:I, s:s}", "fraction", fraction, "step", (json_int_t)step,
                              "message", message ? message : "");
        char *s = j ? json_dumps(j, JSON_COMPACT | JSON_REAL_PRECISION(6)) : NULL;
        if (s != NULL) {
            char line[1024];
            int n = snprintf(line, sizeof line, "%s\n", s);
            if (n > 0 && (size_t)n < sizeof line)
                write_all(r->progress_fd, line, (size_t)n);
        }
        free(s);
        json_decref(j);
    }
    if (r->progress_tty) {
        char bar[41];
        int filled = (int)(fraction * 40 + 0.5);
        for (int i = 0; i < 40; i++)
            bar[i] = i < filled ? '#' : '.';
        bar[40] = '\0';
        fprintf(stderr, "\r[%s] %5.1f%%  step %ld  %-40.40s", bar, 100 * fraction, step,
                message ? message : "");
        if (force && fraction >= 1)
            fputc('\n', stderr);
        fflush(stderr);
    } else if (plain) {
        vl_log_printf(r->log, "progress %.0f%% step %ld: %s", floor(100 * fraction), step,
                      message ? message : "");
    }
}

void vl_run_terminate(struct vl_run *r, const char *reason, const char *fmt, ...)
{
    char detail[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    vl_jb_set(&r->jb, r->report, "termination",
                        json_pack("{s:s, s:s}", "reason", reason, "detail", detail));
    vl_log_printf(r->log, "termination: %s: %s", reason, detail);
}
