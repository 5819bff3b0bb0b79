/* SPDX-License-Identifier: MIT */
/* test_srv_auth.c: the tokens file (names, roles, caps, comments; every malformed line
 * refused with its line number; duplicates refused), the look-up of a secret among several,
 * and the role table of docs/service.md. */
#include <string.h>

#include "srv_auth.h"
#include "unit.h"

static struct srv_token toks[SRV_MAX_TOKENS];

TEST(parse_good)
{
    int n = 0;
    struct vl_error err = {0};
    const char *text = "# who may do what\n"
                       "alice  submit  alice-secret-0123456789 max_queued=3\n"
                       "\n"
                       "ops admin ops-secret-0123456789abc   # the operators\r\n"
                       "dash read dash-secret-0123456789\n";
    EXPECT(srv_auth_parse(text, "t", toks, &n, &err) == VL_OK);
    EXPECT(n == 3);
    EXPECT(strcmp(toks[0].name, "alice") == 0 && toks[0].role == SRV_ROLE_SUBMIT);
    EXPECT(toks[0].max_queued == 3);
    EXPECT(strcmp(toks[1].secret, "ops-secret-0123456789abc") == 0);
    EXPECT(toks[1].role == SRV_ROLE_ADMIN && toks[1].max_queued == 0);
    EXPECT(toks[2].role == SRV_ROLE_READ);
    const char *s = "dash-secret-0123456789";
    EXPECT(srv_auth_find(toks, n, s, strlen(s)) == 2);
    EXPECT(srv_auth_find(toks, n, s, strlen(s) - 1) == -1);
    EXPECT(srv_auth_find(toks, n, "dash-secret-012345678X", 22) == -1);
    EXPECT(srv_auth_find(toks, n, "", 0) == -1);
}

TEST(parse_bad)
{
    static const char *bad[][2] = {
        {"alice submit short\n", "16 to 511"},
        {"alice owner alice-secret-0123456789\n", "read, submit or admin"},
        {"alice submit alice-secret-0123456789 max_queued=3 x\n", "expected NAME"},
        {"alice submit alice-secret-0123456789 max_queued=-1\n", "max_queued must"},
        {"alice submit alice-secret-0123456789 cap=3\n", "fourth word"},
        {"al/ice submit alice-secret-0123456789\n", "token name"},
        {"alice submit\n", "expected NAME"},
        {"a read aaaa-secret-0123456789\na admin bbbb-secret-0123456789\n", "already defined"},
        {"a read aaaa-secret-0123456789\nb admin aaaa-secret-0123456789\n", "another token"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        int n = 0;
        struct vl_error err = {0};
        EXPECT(srv_auth_parse(bad[i][0], "tok", toks, &n, &err) == VL_ESPEC);
        EXPECT(strstr(err.msg, bad[i][1]) != NULL);
        EXPECT(strncmp(err.msg, "tok:", 4) == 0);
        if (strstr(err.msg, bad[i][1]) == NULL)
            fprintf(stderr, "case %zu: %s\n", i, err.msg);
    }
    int n = 0;
    struct vl_error err = {0};
    EXPECT(srv_auth_parse("a read aaaa-secret-0123456789\nb nope bbbb-secret-0123456789\n", "f",
                          toks, &n, &err) == VL_ESPEC);
    EXPECT(n == 0 && strstr(err.msg, "f:2:") != NULL); /* line number; nothing kept */
}

TEST(roles)
{
    EXPECT(srv_role_allows(SRV_ROLE_READ, SRV_RIGHT_READ));
    EXPECT(!srv_role_allows(SRV_ROLE_READ, SRV_RIGHT_SUBMIT));
    EXPECT(!srv_role_allows(SRV_ROLE_READ, SRV_RIGHT_CANCEL));
    EXPECT(!srv_role_allows(SRV_ROLE_READ, SRV_RIGHT_ADMIN));
    EXPECT(srv_role_allows(SRV_ROLE_SUBMIT, SRV_RIGHT_READ));
    EXPECT(srv_role_allows(SRV_ROLE_SUBMIT, SRV_RIGHT_SUBMIT));
    EXPECT(srv_role_allows(SRV_ROLE_SUBMIT, SRV_RIGHT_CANCEL));
    EXPECT(!srv_role_allows(SRV_ROLE_SUBMIT, SRV_RIGHT_ADMIN));
    EXPECT(srv_role_allows(SRV_ROLE_ADMIN, SRV_RIGHT_ADMIN));
}

int main(void)
{
    RUN(parse_good);
    RUN(parse_bad);
    RUN(roles);
    UNIT_END();
}
