/* SPDX-License-Identifier: MIT */
/* srv_log.h: the daemon's structured log: one line per event on stderr.
 *
 * Format "logfmt" (default): ts=2026-01-02T03:04:05.678Z level=info event=job_started id=... pid=...
 * Format "json": {"ts":"...","level":"info","event":"job_started","fields":"id=... pid=..."}.
 * The caller passes the fields as a printf format of key=value pairs; values that may hold
 * spaces are quoted by the caller with %s inside "...". Thread-safe (one write(2) per line). */
#ifndef VELUM_SRV_LOG_H
#define VELUM_SRV_LOG_H

enum srv_log_level { SRV_LOG_DEBUG, SRV_LOG_INFO, SRV_LOG_WARN, SRV_LOG_ERROR };
enum srv_log_format { SRV_LOG_LOGFMT, SRV_LOG_JSON };

/* Process-wide settings, set once by main before any thread starts. */
void srv_log_setup(enum srv_log_format fmt, enum srv_log_level min_level);
void srv_log(enum srv_log_level level, const char *event, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#define srv_info(ev, ...) srv_log(SRV_LOG_INFO, (ev), __VA_ARGS__)
#define srv_warn(ev, ...) srv_log(SRV_LOG_WARN, (ev), __VA_ARGS__)
#define srv_error(ev, ...) srv_log(SRV_LOG_ERROR, (ev), __VA_ARGS__)
#define srv_debug(ev, ...) srv_log(SRV_LOG_DEBUG, (ev), __VA_ARGS__)

#endif
