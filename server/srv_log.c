/* SPDX-License-Identifier: MIT */
/* srv_log.c: structured log lines on stderr (see srv_log.h). The two settings are written once
 * by main before threads start and only read afterwards. */
#include "srv_log.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "srv_util.h"

static enum srv_log_format log_format = SRV_LOG_LOGFMT;
static enum srv_log_level log_min = SRV_LOG_INFO;

void srv_log_setup(enum srv_log_format fmt, enum srv_log_level min_level)
{
    log_format = fmt;
    log_min = min_level;
}

static const char *level_name(enum srv_log_level l)
{
    switch (l) {
    case SRV_LOG_DEBUG:
        return "debug";
    case SRV_LOG_INFO:
        return "info";
    case SRV_LOG_WARN:
        return "warn";
    default:
        return "error";
    }
}

void srv_log(enum srv_log_level level, const char *event, const char *fmt, ...)
{
    if (level < log_min)
        return;
    char fields[1536];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(fields, sizeof fields, fmt, ap);
    va_end(ap);
    if (n < 0)
        fields[0] = '\0';
    char ts[SRV_RFC3339_LEN];
    srv_rfc3339(srv_now_ms(), ts);
    char line[2048];
    int len;
    if (log_format == SRV_LOG_JSON) {
        char esc[1600];
        size_t o = 0;
        for (size_t i = 0; fields[i] != '\0' && o + 7 < sizeof esc; i++) {
            unsigned char c = (unsigned char)fields[i];
            if (c == '"' || c == '\\') {
                esc[o++] = '\\';
                esc[o++] = (char)c;
            } else if (c < 0x20) {
                o += (size_t)snprintf(esc + o, sizeof esc - o, "\\u%04x", c);
            } else {
                esc[o++] = (char)c;
            }
        }
        esc[o] = '\0';
        len = snprintf(line, sizeof line,
                       "{\"ts\":\"%s\",\"level\":\"%s\",\"event\":\"%s\",\"fields\":\"%s\"}\n", ts,
                       level_name(level), event, esc);
    } else {
        len = snprintf(line, sizeof line, "ts=%s level=%s event=%s%s%s\n", ts, level_name(level),
                       event, fields[0] ? " " : "", fields);
    }
    if (len < 0)
        return;
    if ((size_t)len >= sizeof line) {
        len = (int)sizeof line - 1;
        line[len - 1] = '\n';
    }
    ssize_t w = write(STDERR_FILENO, line, (size_t)len);
    (void)w;
}
