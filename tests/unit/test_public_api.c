/* SPDX-License-Identifier: MIT */
/* test_public_api.c: the public interface, written against velum.h alone (no internal header):
 * parse, validate, estimate, run and read the outcome, as a program that links libvelum.a does.
 *
 * The run is the uniaxial neo-Hookean strip of tests/specs/valid (8 x 4 cells, converges in well
 * under a second) into a fresh temporary folder, whose files are then looked at and removed. */
#define _XOPEN_SOURCE 700
#include <ftw.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "unit.h"
#include "velum.h"

static const char strip[] =
    "{\"model\": \"membrane\", \"name\": \"api strip\","
    " \"geometry\": {\"shape\": \"rectangle\", \"width\": 1.0, \"height\": 0.5, \"cells\": [8, 4]},"
    " \"material\": {\"law\": \"neo_hookean\", \"shear_modulus\": 4e5, \"thickness\": 1e-4},"
    " \"loads\": [{\"type\": \"traction\", \"edge\": \"left\", \"normal\": 40.0},"
    "             {\"type\": \"traction\", \"edge\": \"right\", \"normal\": 40.0}],"
    " \"reference\": {\"solution\": \"uniaxial\"}}";

static int rm_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(path);
}

static int exists(const char *dir, const char *name)
{
    char path[4096];
    struct stat st;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return stat(path, &st) == 0 && st.st_size > 0;
}

TEST(valid_spec)
{
    velum_spec *s = velum_spec_parse(strip, strlen(strip));
    EXPECT(s != NULL);
    EXPECT(velum_spec_code(s) == VELUM_OK);
    EXPECT(velum_spec_problem_count(s) == 0);
    EXPECT(strcmp(velum_spec_error(s), "") == 0);
    EXPECT(strcmp(velum_spec_model(s), "membrane") == 0);
    EXPECT(strcmp(velum_spec_name(s), "api strip") == 0);
    /* defaults are filled in: the wrinkling default and the solver section */
    EXPECT(strstr(velum_spec_normalized(s), "\"wrinkling\": true") != NULL);
    EXPECT(strstr(velum_spec_normalized(s), "\"solver\"") != NULL);
    const char *ptr = NULL;
    double bytes = velum_spec_memory_estimate(s, &ptr);
    EXPECT(bytes > 512.0 * 1024 * 1024); /* the program's base plus the grid's own */
    EXPECT(ptr != NULL && strcmp(ptr, "/geometry/cells") == 0);
    velum_spec_free(s);
    velum_spec_free(NULL);
}

TEST(invalid_spec)
{
    const char *bad = "{\"model\": \"membrane\", \"geometry\": {\"shape\": \"rectangle\","
                      " \"width\": -1, \"height\": 0.5, \"cells\": [8, 4]},"
                      " \"material\": {\"law\": \"no_such_law\", \"thickness\": 1e-4}}";
    velum_spec *s = velum_spec_parse(bad, strlen(bad));
    EXPECT(velum_spec_code(s) == VELUM_ESPEC);
    EXPECT(velum_spec_problem_count(s) >= 2);
    int width = 0, law = 0;
    for (size_t i = 0; i < velum_spec_problem_count(s); i++) {
        const char *p = velum_spec_problem_pointer(s, i);
        EXPECT(velum_spec_problem_message(s, i) != NULL && velum_spec_problem_message(s, i)[0]);
        width += strcmp(p, "/geometry/width") == 0;
        law += strcmp(p, "/material/law") == 0;
    }
    EXPECT(width == 1 && law == 1);
    EXPECT(velum_spec_problem_pointer(s, velum_spec_problem_count(s)) == NULL);
    EXPECT(velum_spec_model(s) == NULL && velum_spec_normalized(s) == NULL);
    EXPECT(velum_spec_memory_estimate(s, NULL) == 0.0);
    /* an invalid spec does not run */
    velum_status *st = velum_run(s, "/nonexistent", NULL);
    EXPECT(velum_status_code(st) == VELUM_ESPEC);
    EXPECT(strlen(velum_status_message(st)) > 0);
    velum_status_free(st);
    velum_spec_free(s);
    s = velum_spec_parse("not json", 8);
    EXPECT(velum_spec_code(s) == VELUM_ESPEC && velum_spec_problem_count(s) >= 1);
    velum_spec_free(s);
}

TEST(run_and_status)
{
    char dir[] = "/tmp/velum-api-XXXXXX";
    EXPECT(mkdtemp(dir) != NULL);
    char out[sizeof dir + 8];
    snprintf(out, sizeof out, "%s/run", dir); /* created by the run */
    velum_spec *s = velum_spec_parse(strip, strlen(strip));
    struct velum_run_options o = {.threads = 1, .quiet = 1, .progress_fd = -1};
    velum_status *st = velum_run(s, out, &o);
    if (velum_status_code(st) != VELUM_OK)
        fprintf(stderr, "run: code %d, %s\n", velum_status_code(st), velum_status_message(st));
    EXPECT(velum_status_code(st) == VELUM_OK);
    EXPECT(strcmp(velum_status_termination(st), "converged") == 0);
    EXPECT(strcmp(velum_status_message(st), "") == 0);
    EXPECT(strstr(velum_status_report(st), "\"model\": \"membrane\"") != NULL);
    EXPECT(exists(out, "result.h5") && exists(out, "report.json") && exists(out, "log.txt"));
    velum_status_free(st);
    velum_status_free(NULL);

    /* a run asked to stop before its first step stops, and still writes its report */
    volatile sig_atomic_t stop = 1;
    o.cancel = &stop;
    snprintf(out, sizeof out, "%s/stop", dir);
    st = velum_run(s, out, &o);
    EXPECT(velum_status_code(st) == VELUM_ECANCELED);
    EXPECT(strcmp(velum_status_termination(st), "canceled") == 0);
    EXPECT(exists(out, "report.json") && !exists(out, "result.h5"));
    velum_status_free(st);
    velum_spec_free(s);
    EXPECT(nftw(dir, rm_one, 8, FTW_DEPTH | FTW_PHYS) == 0);
}

TEST(version)
{
    EXPECT(strlen(velum_version()) >= 5 && strchr(velum_version(), '.') != NULL);
}

int main(void)
{
    RUN(valid_spec);
    RUN(invalid_spec);
    RUN(run_and_status);
    RUN(version);
    UNIT_END();
}
