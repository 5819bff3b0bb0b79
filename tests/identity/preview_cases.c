/* SPDX-License-Identifier: MIT */
/* preview_cases.c DIR: writes preview.svg for fixed synthetic inputs into DIR/CASE/ (one folder
 * per case), for tests/identity/compare_previews.sh, which builds it against two libvelum.a and
 * compares the files byte for byte. The cases reach what the scene corpus does not: merged
 * grids (over PV_MAX_SHAPES cells or nodes), segment blocks (over PV_MAX_SEGMENTS), cells of
 * unknown state, non-finite positions and values, empty inputs, curve panels, escaped and long
 * titles, and studies with skipped rows or axes over many decades. Inputs come from closed
 * formulas, so both builds draw the same numbers. Exit 1 when a writer fails. */

#include "velum/preview.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

static int failures;

static void case_dir(char *out, size_t cap, const char *root, const char *name)
{
    snprintf(out, cap, "%s/%s", root, name);
    mkdir(out, 0755);
}

static void report(const char *name, int rc, const struct vl_error *e)
{
    if (rc != 0) {
        printf("%s: %s\n", name, e->msg);
        failures++;
    }
}

/* An n x n sheet, sheared in x, with states cycling through taut, wrinkled, slack and an
 * unknown one; `bad` puts in a non-finite position, tension and an out-of-range node. */
static void membrane(const char *root, const char *name, int n, int bad, int curve,
                     int no_tension, const char *title)
{
    size_t N = (size_t)(n + 1) * (size_t)(n + 1), M = (size_t)n * (size_t)n;
    double *x = malloc(3 * N * sizeof *x), *dir = malloc(2 * M * sizeof *dir);
    double *t = malloc((M + 1) * sizeof *t);
    int32_t *c = malloc((4 * M + 1) * sizeof *c);
    int8_t *s = malloc(M + 1);
    for (int j = 0; j <= n; j++)
        for (int i = 0; i <= n; i++) {
            size_t k = (size_t)j * (size_t)(n + 1) + (size_t)i;
            x[3 * k] = i / (double)n + 0.05 * sin(j * 0.3);
            x[3 * k + 1] = j / (double)n * 0.7;
            x[3 * k + 2] = 0.0;
        }
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) {
            size_t m = (size_t)j * (size_t)n + (size_t)i;
            c[4 * m] = j * (n + 1) + i;
            c[4 * m + 1] = j * (n + 1) + i + 1;
            c[4 * m + 2] = (j + 1) * (n + 1) + i + 1;
            c[4 * m + 3] = (j + 1) * (n + 1) + i;
            s[m] = (int8_t)((i + 2 * j) % 4 == 3 ? 5 : (i + 2 * j) % 3);
            dir[2 * m] = cos((double)m * 0.1);
            dir[2 * m + 1] = sin((double)m * 0.1);
            t[m] = 1.0 + (double)(m % 17);
        }
    if (bad) {
        x[3 * 5] = NAN;
        t[7] = INFINITY;
        c[4] = 1 << 30;
    }
    double cx[50], cy[50];
    for (int k = 0; k < 50; k++) {
        cx[k] = k * 1e-3;
        cy[k] = k == 20 && bad ? NAN : sqrt(k) * 12.5;
    }
    struct vl_preview_curve cu = {"reaction of boundary 3 (right, displace)", "displacement (m)",
                                  "force (N)", 50, cx, cy};
    struct vl_preview_membrane p = {title, N, M, x, c, s, no_tension ? NULL : dir,
                                    no_tension ? NULL : t, curve ? &cu : NULL};
    char d[512];
    struct vl_error e = {0};
    case_dir(d, sizeof d, root, name);
    report(name, vl_preview_membrane_write(d, &p, &e), &e);
    free(x);
    free(dir);
    free(t);
    free(c);
    free(s);
}

/* An n x n lattice with damage over [0, 1.1) (clipped to 1) or a displacement field. */
static void damage(const char *root, const char *name, int n, int by_u, int bad, int curve)
{
    size_t N = (size_t)n * (size_t)n;
    double *x = malloc((3 * N + 30) * sizeof *x), *dm = malloc((N + 4) * sizeof *dm);
    double *u = malloc((3 * N + 1) * sizeof *u);
    for (size_t k = 0; k < N; k++) {
        x[3 * k] = (double)(k % (size_t)n) * 0.01;
        x[3 * k + 1] = (double)(k / (size_t)n) * 0.01;
        x[3 * k + 2] = 0.0;
        dm[k] = fmod((double)k * 0.013, 1.1);
        u[3 * k] = 1e-4 * (double)(k % 7);
        u[3 * k + 1] = 2e-5 * (double)(k % 3);
        u[3 * k + 2] = 0.0;
    }
    if (bad) {
        dm[3] = NAN;
        x[3 * 9 + 1] = INFINITY;
    }
    double cx[30], cy[30];
    for (int k = 0; k < 30; k++) {
        cx[k] = k;
        cy[k] = -k * k * 0.5;
    }
    struct vl_preview_curve cu = {"a curve", "time (s)", "force (N)", 30, cx, cy};
    struct vl_preview_damage p = {"damage & <test> \"quoted\" title that is long enough to need "
                                  "a smaller font size in the title band, surely",
                                  N, x, by_u ? NULL : dm, u, 0.01, curve ? &cu : NULL};
    char d[512];
    struct vl_error e = {0};
    case_dir(d, sizeof d, root, name);
    report(name, vl_preview_damage_write(d, &p, &e), &e);
    free(x);
    free(dm);
    free(u);
}

/* kind 0: a convergent study; 1: with rows of no error, negative time, NaN; 2: 10 decades. */
static void study(const char *root, const char *name, size_t n, int kind)
{
    double w[8] = {0.1, 0.35, 1.2, 4.4, 15, 60, 200, 900};
    double er[8] = {0.1, 0.03, 0.011, 0.003, 9e-4, 2.4e-4, 7e-5, 2e-5};
    const char *lab[8] = {"8", "16", "32", "0.0007071100000000005", "label<&>", "128", "256",
                          "512"};
    if (kind == 1) {
        er[2] = 0;
        w[4] = -1;
        er[5] = NAN;
    }
    if (kind == 2) {
        for (int k = 0; k < 8; k++) {
            w[k] = pow(10, -3 + 1.3 * k);
            er[k] = pow(10, -1.5 * k);
        }
        lab[0] = NULL;
    }
    struct vl_preview_study p = {"study: error against run time", "geometry.cells", n, w, er,
                                 lab};
    char d[512];
    struct vl_error e = {0};
    case_dir(d, sizeof d, root, name);
    report(name, vl_preview_study_write(d, &p, &e), &e);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: preview_cases DIR\n");
        return 2;
    }
    const char *r = argv[1];
    membrane(r, "m_small", 6, 0, 0, 0, "membrane");
    membrane(r, "m_bad_curve", 12, 1, 1, 0, "");
    membrane(r, "m_no_tension", 10, 0, 0, 1, NULL);
    membrane(r, "m_segment_blocks", 120, 0, 1, 0, "segment blocks");
    membrane(r, "m_merged", 460, 1, 0, 0, "merged");
    membrane(r, "m_empty", 0, 0, 0, 0, "empty");
    damage(r, "d_small", 20, 0, 1, 1);
    damage(r, "d_displacement", 30, 1, 0, 0);
    damage(r, "d_merged", 500, 0, 0, 1);
    damage(r, "d_empty", 0, 0, 0, 0);
    study(r, "s_full", 8, 0);
    study(r, "s_skipped", 8, 1);
    study(r, "s_one", 1, 0);
    study(r, "s_none", 0, 0);
    study(r, "s_wide", 8, 2);
    return failures > 0;
}
