/* SPDX-License-Identifier: MIT */
/* srv_webhook.c: URL checks, the HTTP client and the delivery thread (see srv_webhook.h). */
#include "srv_webhook.h"

#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <stdarg.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "sha256.h"
#include "srv_log.h"
#include "srv_util.h"

#define DUE_BATCH 32
#define IDLE_POLL_S 0.2    /* how often the thread looks for new deliveries */
#define RESPONSE_MAX 4096  /* bytes of the answer read (the status line is all we need) */
#define REQUEST_HEAD_MAX (SRV_WEBHOOK_URL_MAX + 1024)

/* ---- URLs and the allowlist ---- */

/* Writes a reason into why and returns -1. */
static int bad(char *why, size_t cap, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static int bad(char *why, size_t cap, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, cap, fmt, ap);
    va_end(ap);
    return -1;
}

int srv_url_parse(const char *url, struct srv_url *u, char *why, size_t cap)
{
    memset(u, 0, sizeof *u);
    if (strlen(url) >= SRV_WEBHOOK_URL_MAX)
        return bad(why, cap, "the URL is longer than %d bytes", SRV_WEBHOOK_URL_MAX - 1);
    if (strncasecmp(url, "https://", 8) == 0)
        return snprintf(why, cap, "https is not supported by velumd's webhook client; use "
                        "http:// to a host in webhook_hosts (a local TLS proxy for remote "
                        "receivers)"), -1;
    if (strncasecmp(url, "http://", 7) != 0)
        return bad(why, cap, "a callback URL starts with http://");
    const char *h = url + 7;
    const char *end = h + strcspn(h, "/?#");
    const char *at = memchr(h, '@', (size_t)(end - h));
    if (at != NULL)
        return bad(why, cap, "a callback URL may not carry user information");
    const char *colon = NULL;
    const char *hs = h, *he = end;
    if (*h == '[') {
        const char *rb = memchr(h, ']', (size_t)(end - h));
        if (rb == NULL)
            return bad(why, cap, "unterminated [IPv6] host");
        hs = h + 1;
        he = rb;
        colon = rb + 1 < end && rb[1] == ':' ? rb + 1 : NULL;
        if (rb + 1 < end && colon == NULL)
            return bad(why, cap, "junk after the [IPv6] host");
    } else {
        colon = memchr(h, ':', (size_t)(end - h));
        if (colon != NULL)
            he = colon;
    }
    size_t hl = (size_t)(he - hs);
    if (hl == 0 || hl >= sizeof u->host)
        return bad(why, cap, "the URL has no host, or one too long");
    memcpy(u->host, hs, hl);
    size_t pl = colon ? (size_t)(end - colon - 1) : 0;
    if (colon != NULL && (pl == 0 || pl > 5 || strspn(colon + 1, "0123456789") < pl ||
                          atoi(colon + 1) < 1 || atoi(colon + 1) > 65535))
        return bad(why, cap, "the port must be 1..65535");
    if (colon != NULL)
        memcpy(u->port, colon + 1, pl);
    else
        snprintf(u->port, sizeof u->port, "80");
    if (*end == '#')
        return bad(why, cap, "a callback URL has no #fragment");
    snprintf(u->path, sizeof u->path, "%s%s", *end == '/' ? "" : "/", end);
    for (const char *c = u->path; *c != '\0'; c++) {
        if ((unsigned char)*c <= 0x20 || (unsigned char)*c >= 0x7f)
            return bad(why, cap, "the path has a space or a control character");
    }
    return 0;
}

/* 1 when host is one of the blank- or comma-separated names of list (case-insensitive). */
static int host_listed(const char *list, const char *host)
{
    size_t hl = strlen(host);
    const char *p = list;
    while (*p != '\0') {
        p += strspn(p, " \t,");
        size_t n = strcspn(p, " \t,");
        const char *e = p;
        size_t en = n;
        if (en >= 2 && e[0] == '[' && e[en - 1] == ']') {
            e++;
            en -= 2;
        }
        if (n > 0 && en == hl && strncasecmp(e, host, hl) == 0)
            return 1;
        p += n;
    }
    return 0;
}

int srv_webhook_allowed(const struct srv_config *cfg, const char *url, char *why, size_t cap)
{
    struct srv_url u;
    if (cfg->webhook_secret[0] == '\0') {
        snprintf(why, cap, "webhooks are off on this service (no webhook_secret_file)");
        return 0;
    }
    if (srv_url_parse(url, &u, why, cap) != 0)
        return 0;
    if (!host_listed(cfg->webhook_hosts, u.host)) {
        snprintf(why, cap, "host %.200s is not in webhook_hosts (%.300s)", u.host,
                 cfg->webhook_hosts);
        return 0;
    }
    return 1;
}

/* ---- the HTTP client ---- */

/* Waits until fd is ready for events or the deadline (monotonic seconds) passed. */
static int wait_fd(int fd, short events, double deadline)
{
    for (;;) {
        double left = deadline - srv_mono();
        if (left <= 0)
            return -1;
        struct pollfd p = {fd, events, 0};
        int r = poll(&p, 1, (int)(left * 1000) + 1);
        if (r > 0)
            return 0;
        if (r < 0 && errno != EINTR)
            return -1;
    }
}

/* A connected non-blocking socket to u, or -1 with why. */
static int connect_to(const struct srv_url *u, double deadline, char *why, size_t cap)
{
    struct addrinfo hints, *res = NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    int g = getaddrinfo(u->host, u->port, &hints, &res);
    if (g != 0) {
        snprintf(why, cap, "cannot resolve %s: %s", u->host, gai_strerror(g));
        return -1;
    }
    int fd = -1;
    snprintf(why, cap, "no address of %s", u->host);
    for (struct addrinfo *a = res; a != NULL && fd < 0; a = a->ai_next) {
        fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, a->ai_protocol);
        if (fd < 0)
            continue;
        int r = connect(fd, a->ai_addr, a->ai_addrlen);
        int e = r == 0 ? 0 : errno;
        if (e == EINPROGRESS) {
            socklen_t sl = sizeof e;
            if (wait_fd(fd, POLLOUT, deadline) != 0)
                e = ETIMEDOUT;
            else if (getsockopt(fd, SOL_SOCKET, SO_ERROR, &e, &sl) != 0)
                e = errno;
        }
        if (e != 0) {
            snprintf(why, cap, "connect to %s port %s: %s", u->host, u->port, strerror(e));
            close(fd);
            fd = -1;
        }
    }
    freeaddrinfo(res);
    return fd;
}

static int send_all(int fd, const char *p, size_t n, double deadline)
{
    while (n > 0) {
        ssize_t k = send(fd, p, n, MSG_NOSIGNAL);
        if (k < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
            if (wait_fd(fd, POLLOUT, deadline) != 0)
                return -1;
            continue;
        }
        if (k <= 0)
            return -1;
        p += k;
        n -= (size_t)k;
    }
    return 0;
}

/* Reads the status line's code. Returns it, or -1 with why. */
static int read_status(int fd, double deadline, char *why, size_t cap)
{
    char buf[RESPONSE_MAX + 1];
    size_t n = 0;
    while (n < RESPONSE_MAX && memchr(buf, '\n', n) == NULL) {
        if (wait_fd(fd, POLLIN, deadline) != 0)
            return bad(why, cap, "no answer within webhook_timeout");
        ssize_t k = recv(fd, buf + n, RESPONSE_MAX - n, 0);
        if (k < 0 && (errno == EAGAIN || errno == EINTR))
            continue;
        if (k <= 0)
            break;
        n += (size_t)k;
    }
    buf[n] = '\0';
    int code = 0;
    if (sscanf(buf, "HTTP/1.%*1d %3d", &code) != 1 || code < 100 || code > 599)
        return bad(why, cap, "the answer is not HTTP");
    return code;
}

/* POSTs one delivery. Returns the HTTP status, or -1 with why. */
static int post(const struct srv_config *cfg, const struct srv_delivery *d, char *why,
                size_t cap)
{
    struct srv_url u;
    if (srv_url_parse(d->url, &u, why, cap) != 0)
        return -1;
    if (!host_listed(cfg->webhook_hosts, u.host))
        return bad(why, cap, "host %s is no longer in webhook_hosts", u.host);
    unsigned char mac[SRV_SHA256_LEN];
    char hex[SRV_SHA256_HEX_LEN + 1];
    size_t blen = strlen(d->body);
    srv_hmac_sha256(cfg->webhook_secret, strlen(cfg->webhook_secret), d->body, blen, mac);
    srv_sha256_hex(mac, hex);
    char head[REQUEST_HEAD_MAX];
    int hn = snprintf(head, sizeof head,
                      "POST %s HTTP/1.1\r\nHost: %s%s%s:%s\r\nUser-Agent: velumd/%s\r\n"
                      "Content-Type: application/json\r\nContent-Length: %zu\r\n"
                      "Velum-Event: %s\r\nVelum-Delivery: %lld\r\n"
                      "Velum-Signature: sha256=%s\r\nConnection: close\r\n\r\n",
                      u.path, strchr(u.host, ':') ? "[" : "", u.host,
                      strchr(u.host, ':') ? "]" : "", u.port, VL_VERSION, blen, d->event,
                      (long long)d->seq, hex);
    if (hn < 0 || (size_t)hn >= sizeof head)
        return bad(why, cap, "request head too long");
    double deadline = srv_mono() + cfg->webhook_timeout;
    int fd = connect_to(&u, deadline, why, cap);
    if (fd < 0)
        return -1;
    int code = -1;
    if (send_all(fd, head, (size_t)hn, deadline) != 0 || send_all(fd, d->body, blen, deadline) != 0)
        snprintf(why, cap, "the receiver closed the connection while we sent");
    else
        code = read_status(fd, deadline, why, cap);
    close(fd);
    return code;
}

/* ---- the delivery thread ---- */

struct srv_webhook {
    const struct srv_config *cfg;
    struct srv_queue *q;
    struct srv_metrics *m;
    pthread_t thread;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int stop;
};

/* Seconds before attempt k + 1 after k failed attempts: base * 2^(k-1), at most max. */
static double backoff(const struct srv_config *cfg, int failed)
{
    double d = cfg->webhook_retry_base;
    for (int i = 1; i < failed && d < cfg->webhook_retry_max; i++)
        d *= 2;
    return d < cfg->webhook_retry_max ? d : cfg->webhook_retry_max;
}

static void attempt(struct srv_webhook *w, const struct srv_delivery *d)
{
    char why[512] = "";
    int code = post(w->cfg, d, why, sizeof why);
    int ok = code >= 200 && code < 300;
    int failed = d->attempts + 1;
    const char *state = ok ? "delivered" : failed >= w->cfg->webhook_max_attempts ? "failed"
                                                                                 : "pending";
    char err[600];
    if (!ok && code > 0)
        snprintf(err, sizeof err, "the receiver answered %d", code);
    else
        snprintf(err, sizeof err, "%s", why);
    int64_t next = srv_now_ms() + (int64_t)(backoff(w->cfg, failed) * 1000.0);
    struct vl_error e = {0};
    if (srv_queue_delivery_result(w->q, d, state, code > 0 ? code : 0, ok ? NULL : err, next,
                                  &e) != VL_OK)
        srv_warn("webhook_record_failed", "delivery=%lld msg=\"%s\"", (long long)d->seq, e.msg);
    int k = ok ? SRV_WEBHOOK_DELIVERED : state[0] == 'f' ? SRV_WEBHOOK_FAILED : SRV_WEBHOOK_RETRY;
    atomic_fetch_add(&w->m->webhooks[k], 1);
    if (ok)
        srv_info("webhook_delivered", "delivery=%lld job=%s event=%s attempts=%d status=%d",
                 (long long)d->seq, d->job_id, d->event, failed, code);
    else
        srv_warn("webhook_attempt_failed", "delivery=%lld job=%s event=%s attempts=%d state=%s "
                 "reason=\"%s\"", (long long)d->seq, d->job_id, d->event, failed, state, err);
}

/* Sends what is due now; returns the number of deliveries tried. */
static int round_once(struct srv_webhook *w)
{
    struct srv_delivery *d = NULL;
    int n = 0;
    struct vl_error e = {0};
    if (srv_queue_deliveries_due(w->q, srv_now_ms(), DUE_BATCH, &d, &n, &e) != VL_OK) {
        srv_warn("webhook_scan_failed", "msg=\"%s\"", e.msg);
        return 0;
    }
    for (int i = 0; i < n; i++) {
        pthread_mutex_lock(&w->mu);
        int stop = w->stop;
        pthread_mutex_unlock(&w->mu);
        if (stop)
            break;
        attempt(w, &d[i]);
    }
    srv_deliveries_free(d, n);
    return n;
}

static void *wh_main(void *arg)
{
    struct srv_webhook *w = arg;
    pthread_mutex_lock(&w->mu);
    while (!w->stop) {
        pthread_mutex_unlock(&w->mu);
        int n = round_once(w);
        pthread_mutex_lock(&w->mu);
        if (n == DUE_BATCH)
            continue; /* more may be due */
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        long ns = ts.tv_nsec + (long)(IDLE_POLL_S * 1e9);
        ts.tv_sec += ns / 1000000000L;
        ts.tv_nsec = ns % 1000000000L;
        while (!w->stop && pthread_cond_timedwait(&w->cv, &w->mu, &ts) != ETIMEDOUT)
            ;
    }
    pthread_mutex_unlock(&w->mu);
    return NULL;
}

int srv_webhook_start(const struct srv_config *cfg, struct srv_queue *q, struct srv_metrics *m,
                      struct srv_webhook **out, struct vl_error *err)
{
    *out = NULL;
    struct srv_webhook *w = calloc(1, sizeof *w);
    if (w == NULL)
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    w->cfg = cfg;
    w->q = q;
    w->m = m;
    pthread_mutex_init(&w->mu, NULL);
    pthread_cond_init(&w->cv, NULL);
    if (pthread_create(&w->thread, NULL, wh_main, w) != 0) {
        pthread_cond_destroy(&w->cv);
        pthread_mutex_destroy(&w->mu);
        free(w);
        return VL_FAIL(err, VL_EIO, "cannot start the webhook thread");
    }
    *out = w;
    return VL_OK;
}

void srv_webhook_stop(struct srv_webhook *w)
{
    if (w == NULL)
        return;
    pthread_mutex_lock(&w->mu);
    w->stop = 1;
    pthread_cond_broadcast(&w->cv);
    pthread_mutex_unlock(&w->mu);
    pthread_join(w->thread, NULL);
    pthread_cond_destroy(&w->cv);
    pthread_mutex_destroy(&w->mu);
    free(w);
}
