/* SPDX-License-Identifier: MIT */
/* test_srv_config.c: defaults of docs/service.md and velumd(8), the config file syntax, flags over the
 * file, and rejection of unknown keys and bad values with the file name and line. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "srv_config.h"
#include "srv_util.h"
#include "unit.h"

TEST(defaults)
{
    struct srv_config c;
    srv_config_defaults(&c);
    EXPECT(strcmp(c.listen, "127.0.0.1:8080") == 0);
    EXPECT(strcmp(c.data_dir, "./var") == 0);
    EXPECT(c.max_queued == 10000);
    EXPECT(c.max_body == 1048576);
    EXPECT(c.max_attempts == 3);
    EXPECT(c.executor == SRV_EXEC_LOCAL);
    struct vl_error err = {0};
    EXPECT(srv_config_finish(&c, "velumd", &err) == VL_OK);
    EXPECT(c.workers == (int)sysconf(_SC_NPROCESSORS_ONLN));
    EXPECT(strstr(c.solver, "/velum-solve") != NULL);
}

TEST(file_and_flags)
{
    struct srv_config c;
    srv_config_defaults(&c);
    struct vl_error err = {0};
    const char *text = "# comment\n"
                       "listen = 0.0.0.0:9000   # trailing comment\n"
                       "data = \"/tmp/velum data\"\n"
                       "workers = 3\n"
                       "max_body = 2M\n"
                       "job_timeout = 2h\n"
                       "cancel_grace = 1.5\n"
                       "\n"
                       "log_format = json\n";
    EXPECT(srv_config_parse_text(&c, text, "t.conf", &err) == VL_OK);
    EXPECT(strcmp(c.listen, "0.0.0.0:9000") == 0);
    EXPECT(strcmp(c.data_dir, "/tmp/velum data") == 0);
    EXPECT(c.workers == 3);
    EXPECT(c.max_body == 2u << 20);
    EXPECT_NEAR(c.job_timeout, 7200, 0);
    EXPECT_NEAR(c.cancel_grace, 1.5, 0);
    EXPECT(c.log_json == 1);

    char path[] = "/tmp/velum-conf-XXXXXX";
    int fd = mkstemp(path);
    EXPECT(fd >= 0);
    EXPECT(write(fd, "workers = 5\nmax_queued = 7\n", 27) == 27);
    close(fd);
    srv_config_defaults(&c);
    char *argv[] = {"velumd", "--workers", "2", "--config", path, "--listen=[::1]:0",
                    "--max-queued", "9", NULL};
    int help = 0, version = 0;
    EXPECT(srv_config_parse_args(&c, 8, argv, &help, &version, &err) == VL_OK);
    EXPECT(c.workers == 2);  /* the flag wins over the file, wherever --config is */
    EXPECT(c.max_queued == 9);
    EXPECT(strcmp(c.listen, "[::1]:0") == 0);
    unlink(path);
    char host[64];
    int port = -1;
    EXPECT(srv_config_listen_split("[::1]:0", host, sizeof host, &port) == 0);
    EXPECT(strcmp(host, "::1") == 0 && port == 0);
    EXPECT(srv_config_listen_split("127.0.0.1:8080", host, sizeof host, &port) == 0);
    EXPECT(strcmp(host, "127.0.0.1") == 0 && port == 8080);
}

TEST(errors)
{
    struct srv_config c;
    srv_config_defaults(&c);
    struct vl_error err = {0};
    EXPECT(srv_config_parse_text(&c, "workers = 2\nbogus = 1\n", "x.conf", &err) == VL_ESPEC);
    EXPECT(strstr(err.msg, "x.conf:2") != NULL && strstr(err.msg, "bogus") != NULL);
    struct vl_error e2 = {0};
    EXPECT(srv_config_parse_text(&c, "workers = -1\n", "x.conf", &e2) == VL_ESPEC);
    struct vl_error e3 = {0};
    EXPECT(srv_config_parse_text(&c, "listen = nonsense\n", "x.conf", &e3) == VL_ESPEC);
    struct vl_error e4 = {0};
    EXPECT(srv_config_parse_text(&c, "max_body = 12Q\n", "x.conf", &e4) == VL_ESPEC);
    struct vl_error e5 = {0};
    EXPECT(srv_config_parse_text(&c, "just a line\n", "x.conf", &e5) == VL_ESPEC);
    struct vl_error e6 = {0};
    char *argv[] = {"velumd", "--frobnicate", NULL};
    int help, version;
    EXPECT(srv_config_parse_args(&c, 2, argv, &help, &version, &e6) == VL_ESPEC);
    struct vl_error e7 = {0};
    char *argv2[] = {"velumd", "--workers", NULL};
    EXPECT(srv_config_parse_args(&c, 2, argv2, &help, &version, &e7) == VL_ESPEC);
    struct vl_error e8 = {0};
    srv_config_defaults(&c);
    snprintf(c.token_file, sizeof c.token_file, "/nonexistent/token");
    EXPECT(srv_config_finish(&c, "velumd", &e8) == VL_ESPEC);
}

TEST(shipped_file)
{
    /* config/velumd.conf must parse and equal the embedded defaults it documents. */
    struct srv_config c, d;
    srv_config_defaults(&c);
    srv_config_defaults(&d);
    char *argv[] = {"velumd", "--config", "config/velumd.conf", NULL};
    int help, version;
    struct vl_error err = {0};
    int rc = srv_config_parse_args(&c, 3, argv, &help, &version, &err);
    if (rc != VL_OK)
        fprintf(stderr, "%s\n", err.msg);
    EXPECT(rc == VL_OK);
    EXPECT(memcmp(&c, &d, sizeof c) == 0);
}

TEST(shipped_defaults)
{
    /* Every `# key = value` line of config/velumd.conf, uncommented, gives the embedded
     * default it claims to show. */
    char *text = NULL;
    size_t len = 0;
    EXPECT(srv_read_file("config/velumd.conf", 1u << 20, &text, &len, NULL) == VL_OK);
    if (text == NULL)
        return;
    char *out = calloc(len + 1, 1);
    size_t o = 0;
    for (char *line = text; line != NULL && *line != '\0';) {
        char *nl = strchr(line, '\n');
        size_t n = nl ? (size_t)(nl - line) + 1 : strlen(line);
        size_t k = 0;
        if (n > 2 && line[0] == '#' && line[1] == ' ' && line[2] >= 'a' && line[2] <= 'z') {
            k = 2;
            while (k < n && ((line[k] >= 'a' && line[k] <= 'z') || line[k] == '_'))
                k++;
            k = (k + 2 < n && line[k] == ' ' && line[k + 1] == '=') ? 2 : 0;
        }
        memcpy(out + o, line + k, n - k);
        o += n - k;
        line = nl ? nl + 1 : NULL;
    }
    struct srv_config c, d;
    srv_config_defaults(&c);
    srv_config_defaults(&d);
    struct vl_error err = {0};
    int rc = srv_config_parse_text(&c, out, "velumd.conf (uncommented)", &err);
    if (rc != VL_OK)
        fprintf(stderr, "%s\n", err.msg);
    EXPECT(rc == VL_OK);
    EXPECT(memcmp(&c, &d, sizeof c) == 0);
    free(out);
    free(text);
}

int main(void)
{
    RUN(defaults);
    RUN(file_and_flags);
    RUN(errors);
    RUN(shipped_file);
    RUN(shipped_defaults);
    UNIT_END();
}
