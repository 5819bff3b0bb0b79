/* SPDX-License-Identifier: MIT */
/* srv_auth.h: named bearer tokens and their roles (docs/service.md, "Tokens and roles").
 *
 * A tokens file has one token a line: `NAME ROLE SECRET [max_queued=N]`, `#` comments and
 * blank lines ignored. ROLE is `read` (GET and HEAD only), `submit` (also submit jobs and
 * sweeps, validate, and cancel its own jobs and sweeps) or `admin` (everything). max_queued
 * caps the jobs this token may have queued at once (0 = only the service's own limit). The
 * single-token mode (token_file) is one token named `default` with role admin. Secrets are
 * compared in constant time, and every configured secret is compared on each request so the
 * time does not say which one matched. Pure functions; nothing here allocates. */
#ifndef VELUM_SRV_AUTH_H
#define VELUM_SRV_AUTH_H

#include <stddef.h>

#include "velum/common.h"

#define SRV_MAX_TOKENS 256
#define SRV_TOKEN_NAME_MAX 64
#define SRV_TOKEN_SECRET_MIN 16
#define SRV_TOKEN_SECRET_MAX 511

enum srv_role { SRV_ROLE_READ, SRV_ROLE_SUBMIT, SRV_ROLE_ADMIN };

struct srv_token {
    char name[SRV_TOKEN_NAME_MAX + 1];
    enum srv_role role;
    long max_queued; /* 0 = no cap of its own */
    char secret[SRV_TOKEN_SECRET_MAX + 1];
};

/* What a request may do, by method and the route's kind. */
enum srv_right {
    SRV_RIGHT_READ,   /* GET, HEAD */
    SRV_RIGHT_SUBMIT, /* POST /v1/jobs, /v1/sweeps, /v1/validate */
    SRV_RIGHT_CANCEL, /* POST .../cancel: a submit token only on what it submitted */
    SRV_RIGHT_ADMIN   /* DELETE and anything else */
};

const char *srv_role_name(enum srv_role r);
/* Appends the tokens of a tokens file's text (name is for messages) to t[*n], at most
 * SRV_MAX_TOKENS in all. A bad line, a duplicate name or secret, or a secret shorter than
 * SRV_TOKEN_SECRET_MIN fails with "name:line: ..." in err and leaves *n as it was. */
int srv_auth_parse(const char *text, const char *name, struct srv_token *t, int *n,
                   struct vl_error *err);
/* The index of the token whose secret is (s, len), or -1. Compares with every token. */
int srv_auth_find(const struct srv_token *t, int n, const char *s, size_t len);
/* 1 when role may use right at all (SRV_RIGHT_CANCEL for submit still needs ownership). */
int srv_role_allows(enum srv_role role, enum srv_right right);

#endif
