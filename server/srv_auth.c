/* SPDX-License-Identifier: MIT */
/* srv_auth.c: parsing of the tokens file and the role table (see srv_auth.h). */
#include "srv_auth.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "srv_util.h"

#define LINE_MAX_BYTES 2048

const char *srv_role_name(enum srv_role r)
{
    switch (r) {
    case SRV_ROLE_READ:
        return "read";
    case SRV_ROLE_SUBMIT:
        return "submit";
    case SRV_ROLE_ADMIN:
        return "admin";
    }
    return "none";
}

static int role_from(const char *s, enum srv_role *out)
{
    static const enum srv_role all[] = {SRV_ROLE_READ, SRV_ROLE_SUBMIT, SRV_ROLE_ADMIN};
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++) {
        if (strcmp(s, srv_role_name(all[i])) == 0) {
            *out = all[i];
            return 0;
        }
    }
    return -1;
}

static int name_ok(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || n > SRV_TOKEN_NAME_MAX)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char ch = s[i];
        int ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                 (ch >= '0' && ch <= '9') || ch == '-' || ch == '_' || ch == '.';
        if (!ok)
            return 0;
    }
    return 1;
}

/* Parses the words of one line into *t. Returns NULL or what is wrong. */
static const char *parse_line(char *line, struct srv_token *t)
{
    char *save = NULL;
    char *w[5] = {NULL};
    int nw = 0;
    for (char *s = strtok_r(line, " \t", &save); s != NULL; s = strtok_r(NULL, " \t", &save)) {
        if (nw == 5)
            return "expected NAME ROLE SECRET [max_queued=N]";
        w[nw++] = s;
    }
    if (nw < 3 || nw > 4)
        return "expected NAME ROLE SECRET [max_queued=N]";
    memset(t, 0, sizeof *t);
    if (!name_ok(w[0]))
        return "a token name is 1 to 64 letters, digits, '-', '_' or '.'";
    snprintf(t->name, sizeof t->name, "%s", w[0]);
    if (role_from(w[1], &t->role) != 0)
        return "the role must be read, submit or admin";
    size_t sl = strlen(w[2]);
    if (sl < SRV_TOKEN_SECRET_MIN || sl > SRV_TOKEN_SECRET_MAX)
        return "a secret is 16 to 511 characters";
    memcpy(t->secret, w[2], sl + 1);
    if (nw == 4) {
        if (strncmp(w[3], "max_queued=", 11) != 0)
            return "the fourth word must be max_queued=N";
        char *end = NULL;
        errno = 0;
        long v = strtol(w[3] + 11, &end, 10);
        if (errno != 0 || end == w[3] + 11 || *end != '\0' || v < 0 || v > 100000000L)
            return "max_queued must be an integer >= 0 (0 = no cap)";
        t->max_queued = v;
    }
    return NULL;
}

static const char *duplicate(const struct srv_token *t, int n, const struct srv_token *nt)
{
    for (int i = 0; i < n; i++) {
        if (strcmp(t[i].name, nt->name) == 0)
            return "a token of this name is already defined";
        if (strcmp(t[i].secret, nt->secret) == 0)
            return "this secret is already another token's";
    }
    return NULL;
}

int srv_auth_parse(const char *text, const char *name, struct srv_token *t, int *n,
                   struct vl_error *err)
{
    int k = *n, lineno = 0;
    const char *p = text;
    while (*p != '\0') {
        const char *nl = strchr(p, '\n');
        size_t len = nl ? (size_t)(nl - p) : strlen(p);
        char line[LINE_MAX_BYTES];
        lineno++;
        if (len >= sizeof line)
            return VL_FAIL(err, VL_ESPEC, "%s:%d: line too long", name, lineno);
        memcpy(line, p, len);
        line[len] = '\0';
        p += len + (nl ? 1 : 0);
        char *hash = strchr(line, '#');
        if (hash != NULL)
            *hash = '\0';
        char *cr = strchr(line, '\r');
        if (cr != NULL)
            *cr = '\0';
        if (strspn(line, " \t") == strlen(line))
            continue;
        if (k >= SRV_MAX_TOKENS)
            return VL_FAIL(err, VL_ESPEC, "%s:%d: more than %d tokens", name, lineno,
                           SRV_MAX_TOKENS);
        const char *bad = parse_line(line, &t[k]);
        if (bad == NULL)
            bad = duplicate(t, k, &t[k]);
        if (bad != NULL) {
            memset(&t[k], 0, sizeof t[k]);
            return VL_FAIL(err, VL_ESPEC, "%s:%d: %s", name, lineno, bad);
        }
        k++;
    }
    *n = k;
    return VL_OK;
}

int srv_auth_find(const struct srv_token *t, int n, const char *s, size_t len)
{
    int found = -1;
    for (int i = 0; i < n; i++) {
        int eq = srv_ct_equal(s, len, t[i].secret, strlen(t[i].secret));
        /* no early exit: every secret costs the same whether or not one matched */
        if (eq && found < 0)
            found = i;
    }
    return found;
}

int srv_role_allows(enum srv_role role, enum srv_right right)
{
    switch (role) {
    case SRV_ROLE_ADMIN:
        return 1;
    case SRV_ROLE_SUBMIT:
        return right != SRV_RIGHT_ADMIN;
    case SRV_ROLE_READ:
        return right == SRV_RIGHT_READ;
    }
    return 0;
}
