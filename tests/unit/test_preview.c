/* SPDX-License-Identifier: MIT */
/* test_preview.c: unit tests of preview.svg (velum/preview.h, solver/output/preview.c).
 *
 * Each kind of preview is written for real into a fresh folder under /tmp and read back as text.
 * The checks: the file is well-formed XML (a tag-balance parser here, and `xmllint --noout` when
 * it is installed), it has one polygon per drawable cell / one circle per drawable node / study
 * row, the numbers it prints (area fractions, segment lengths, slope-guide slopes) are the ones
 * the input implies, degenerate input (nothing to draw, zero tension, all slack, NaN values, bad
 * indices, every node at one point) gives a valid picture with no "nan" or "inf" in it, the same
 * input gives the same bytes, big inputs are merged to a bounded size, and an unwritable folder
 * is VL_EIO with a message.
 *
 * `test_preview --write-sample DIR` writes realistic samples into DIR/membrane, DIR/damage,
 * DIR/displacement and DIR/study (each a preview.svg) for tests/verification/
 * test_preview_render.py, which renders them in headless Chromium. */

#include "velum/output_extra.h"
#include "velum/preview.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include "unit.h"

/* ---- folders and files ----------------------------------------------------------------------- */

static void rm_tree(const char *path)
{
    DIR *d = opendir(path);
    if (d != NULL) {
        struct dirent *e;
        while ((e = readdir(d)) != NULL) {
            if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
                continue;
            char sub[VL_OUT_PATH_MAX];
            snprintf(sub, sizeof sub, "%s/%s", path, e->d_name);
            rm_tree(sub);
        }
        closedir(d);
        rmdir(path);
    } else {
        unlink(path);
    }
}

static void make_dir(char *out, size_t cap)
{
    snprintf(out, cap, "/tmp/velum-test-preview-XXXXXX");
    if (mkdtemp(out) == NULL) {
        perror("mkdtemp");
        exit(2);
    }
}

/* DIR/preview.svg as a NUL-terminated string (caller frees), or NULL. */
static char *read_svg(const char *dir, size_t *len_out)
{
    char path[VL_OUT_PATH_MAX];
    snprintf(path, sizeof path, "%s/preview.svg", dir);
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (s == NULL || fread(s, 1, (size_t)n, f) != (size_t)n) {
        free(s);
        fclose(f);
        return NULL;
    }
    s[n] = '\0';
    fclose(f);
    if (len_out != NULL)
        *len_out = (size_t)n;
    return s;
}

static size_t count_of(const char *s, const char *needle)
{
    size_t n = 0, k = strlen(needle);
    const char *p = s;
    while ((p = strstr(p, needle)) != NULL) {
        n++;
        p += k;
    }
    return n;
}

/* Occurrences of needle between the first "<g id=\"ID\"" and the next "</g>". */
static size_t count_in_group(const char *s, const char *id, const char *needle)
{
    char key[64];
    snprintf(key, sizeof key, "<g id=\"%s\"", id);
    const char *a = strstr(s, key);
    if (a == NULL)
        return 0;
    const char *b = strstr(a, "</g>");
    size_t n = 0, k = strlen(needle);
    for (const char *p = strstr(a, needle); p != NULL && p < b; p = strstr(p + k, needle))
        n++;
    return n;
}

static int contains_ci(const char *s, const char *needle)
{
    size_t k = strlen(needle);
    for (const char *p = s; *p != '\0'; p++) {
        size_t i = 0;
        while (i < k && p[i] != '\0' && tolower((unsigned char)p[i]) == needle[i])
            i++;
        if (i == k)
            return 1;
    }
    return 0;
}

/* ---- well-formedness --------------------------------------------------------------------------
 * A small XML checker: one prolog, comments, start/end/empty tags balanced with matching names,
 * quoted attribute values without '<' and with only the five named or numeric entities, text
 * with no stray '<' or '&', exactly one root element. Returns 1 if the document passes. */

static int entity_ok(const char *p, size_t *len)
{
    static const char *const NAMED[] = {"&amp;", "&lt;", "&gt;", "&quot;", "&apos;"};
    for (int i = 0; i < 5; i++) {
        size_t k = strlen(NAMED[i]);
        if (strncmp(p, NAMED[i], k) == 0) {
            *len = k;
            return 1;
        }
    }
    if (p[1] == '#') {
        size_t i = 2;
        while (isdigit((unsigned char)p[i]))
            i++;
        if (i > 2 && p[i] == ';') {
            *len = i + 1;
            return 1;
        }
    }
    return 0;
}

static int xml_well_formed(const char *s)
{
    char stack[64][32];
    int depth = 0, roots = 0;
    const char *p = s;
    if (strncmp(p, "<?xml ", 6) == 0) {
        p = strstr(p, "?>");
        if (p == NULL)
            return 0;
        p += 2;
    }
    while (*p != '\0') {
        if (*p == '&') {
            size_t k;
            if (!entity_ok(p, &k))
                return 0;
            p += k;
            continue;
        }
        if (*p != '<') {
            if (depth == 0 && !isspace((unsigned char)*p))
                return 0;
            p++;
            continue;
        }
        if (strncmp(p, "<!--", 4) == 0) {
            p = strstr(p + 4, "-->");
            if (p == NULL)
                return 0;
            p += 3;
            continue;
        }
        int closing = p[1] == '/';
        const char *q = p + 1 + closing;
        size_t nl = 0;
        while (isalnum((unsigned char)q[nl]) || q[nl] == '-' || q[nl] == ':' || q[nl] == '_')
            nl++;
        if (nl == 0 || nl >= sizeof stack[0])
            return 0;
        char name[32];
        memcpy(name, q, nl);
        name[nl] = '\0';
        q += nl;
        /* attributes: name="value" ... */
        int empty = 0;
        for (;;) {
            while (isspace((unsigned char)*q))
                q++;
            if (*q == '>') {
                q++;
                break;
            }
            if (q[0] == '/' && q[1] == '>' && !closing) {
                empty = 1;
                q += 2;
                break;
            }
            if (closing)
                return 0;
            size_t an = 0;
            while (isalnum((unsigned char)q[an]) || q[an] == '-' || q[an] == ':' ||
                   q[an] == '_')
                an++;
            if (an == 0 || q[an] != '=' || (q[an + 1] != '"' && q[an + 1] != '\''))
                return 0;
            char quote = q[an + 1];
            q += an + 2;
            while (*q != quote) {
                if (*q == '\0' || *q == '<')
                    return 0;
                if (*q == '&') {
                    size_t k;
                    if (!entity_ok(q, &k))
                        return 0;
                    q += k;
                    continue;
                }
                q++;
            }
            q++;
            if (!isspace((unsigned char)*q) && *q != '>' && *q != '/')
                return 0;
        }
        if (closing) {
            if (depth == 0 || strcmp(stack[depth - 1], name) != 0)
                return 0;
            depth--;
        } else if (!empty) {
            if (depth == 0)
                roots++;
            if (depth >= 64)
                return 0;
            memcpy(stack[depth++], name, nl + 1);
        } else if (depth == 0) {
            roots++;
        }
        p = q;
    }
    return depth == 0 && roots == 1;
}

static int have_xmllint(void)
{
    static int known = -1;
    if (known < 0)
        known = system("command -v xmllint >/dev/null 2>&1") == 0;
    return known;
}

/* Reads DIR/preview.svg and checks it is well-formed (and xmllint agrees); returns the text. */
static char *check_svg(const char *dir, size_t *len)
{
    char *s = read_svg(dir, len);
    EXPECT(s != NULL);
    if (s == NULL)
        return NULL;
    EXPECT(xml_well_formed(s));
    EXPECT(strncmp(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg ", 44) == 0);
    EXPECT(strstr(s, "version=\"1.1\"") != NULL);
    EXPECT(strstr(s, "viewBox=\"0 0 ") != NULL);
    EXPECT(strstr(s, "<title>") != NULL);
    /* self-contained: no external reference of any kind */
    EXPECT(strstr(s, "href") == NULL);
    EXPECT(strstr(s, "url(") == NULL);
    EXPECT(!contains_ci(s, "nan"));
    EXPECT(!contains_ci(s, "inf"));
    if (have_xmllint()) {
        char cmd[VL_OUT_PATH_MAX + 64];
        snprintf(cmd, sizeof cmd, "xmllint --noout '%s/preview.svg'", dir);
        EXPECT(system(cmd) == 0);
    }
    return s;
}

/* The numbers of the first path with id="ID": its d="M x y L x y ..." values, at most cap. */
static size_t path_numbers(const char *s, const char *id, double *out, size_t cap)
{
    char key[64];
    snprintf(key, sizeof key, "id=\"%s\"", id);
    const char *p = strstr(s, key);
    if (p == NULL)
        return 0;
    p = strstr(p, " d=\"");
    if (p == NULL)
        return 0;
    p += 4;
    size_t n = 0;
    while (*p != '"' && *p != '\0' && n < cap) {
        if (*p == 'M' || *p == 'L' || *p == ' ') {
            p++;
            continue;
        }
        char *end;
        out[n++] = strtod(p, &end);
        if (end == p)
            return 0;
        p = end;
    }
    return n;
}

/* ---- a small membrane ------------------------------------------------------------------------ */

/* 3 x 3 nodes at x = 0, 1, 3 and y = 0, 1, 2: cells of areas 1, 2 (bottom), 1, 2 (top). */
static double small_x[27];
static const int32_t small_cells[16] = {0, 1, 4, 3, 1, 2, 5, 4, 3, 4, 7, 6, 4, 5, 8, 7};

static void small_membrane(struct vl_preview_membrane *p, int8_t *state, double *dir,
                           double *tension)
{
    static const double X[3] = {0.0, 1.0, 3.0};
    for (int j = 0; j < 3; j++) {
        for (int i = 0; i < 3; i++) {
            small_x[3 * (3 * j + i)] = X[i];
            small_x[3 * (3 * j + i) + 1] = (double)j;
            small_x[3 * (3 * j + i) + 2] = 0.0;
        }
    }
    /* taut, wrinkled (bottom); slack, taut (top) */
    static const int8_t S[4] = {0, 1, 2, 0};
    static const double D[8] = {0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0}; /* not normalised */
    static const double T[4] = {200.0, 50.0, 0.0, 100.0};
    memcpy(state, S, sizeof S);
    memcpy(dir, D, sizeof D);
    memcpy(tension, T, sizeof T);
    *p = (struct vl_preview_membrane){.title = "small sheet", .n_nodes = 9, .n_cells = 4,
                                      .x = small_x, .cells = small_cells, .state = state,
                                      .dir = dir, .tension = tension};
}

/* A curve panel below the map: one path through its finite points, the axis ends' numbers, its
 * labels, and a taller picture; a NaN point is skipped, never printed. */
TEST(membrane_curve)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_preview_membrane p;
    int8_t state[4];
    double d[8], t[4];
    small_membrane(&p, state, d, t);
    struct vl_error err = {0};
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    char *plain = check_svg(dir, NULL);
    const double cx[4] = {0.0, 0.1, NAN, 0.3}, cy[4] = {0.0, 2.0, 5.0, 4.5};
    struct vl_preview_curve c = {.title = "reaction of boundary 1 (right, displace)",
                                 .xlabel = "mean displacement x of boundary 1 (m)",
                                 .ylabel = "force x (N)", .n = 4, .x = cx, .y = cy};
    p.curve = &c;
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    char *s = check_svg(dir, NULL);
    if (s != NULL && plain != NULL) {
        EXPECT(count_of(s, "<path class=\"curve\" d=\"M") == 1);
        EXPECT(count_of(s, " L") >= 2); /* three finite points: M and two L */
        EXPECT(strstr(s, ">reaction of boundary 1 (right, displace)<") != NULL);
        EXPECT(strstr(s, ">force x (N)<") != NULL);
        EXPECT(strstr(s, ">4.5<") != NULL && strstr(s, ">0.3<") != NULL);
        EXPECT(strlen(s) > strlen(plain));
        EXPECT(strstr(plain, "class=\"curve\"") == NULL);
    }
    free(s);
    free(plain);
    rm_tree(dir);
}

TEST(membrane_small)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_preview_membrane p;
    int8_t state[4];
    double d[8], t[4];
    small_membrane(&p, state, d, t);
    struct vl_error err = {0};
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    char *s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 4);
        EXPECT(count_of(s, "<g id=\"cells-taut\"") == 1);
        EXPECT(count_of(s, "<g id=\"cells-wrinkled\"") == 1);
        EXPECT(count_of(s, "<g id=\"cells-slack\"") == 1);
        /* area fractions of the deformed polygons: taut 1 + 2, wrinkled 2, slack 1 of 6 */
        EXPECT(strstr(s, ">taut 50.0 %<") != NULL);
        EXPECT(strstr(s, ">wrinkled 33.3 %<") != NULL);
        EXPECT(strstr(s, ">slack 16.7 %<") != NULL);
        EXPECT(strstr(s, "T_max = 200 N/m") != NULL);
        EXPECT(strstr(s, "<title>small sheet</title>") != NULL);
        /* segments: two taut cells, one wrinkled cell, none in the slack cell */
        double a[16], w[16];
        size_t na = path_numbers(s, "tension-taut", a, 16);
        size_t nw = path_numbers(s, "tension-wrinkled", w, 16);
        EXPECT(na == 8);
        EXPECT(nw == 4);
        if (na == 8 && nw == 4) {
            /* Lengths in pixels: 0.9 h s T/Tmax, h = sqrt(6/4) the typical cell size and
             * s = min(560 / (3 + h), 400 / (2 + h)) pixels per unit (the drawing is at most
             * 560 x 400 px; the spans are 3 x 2 plus a margin of half a cell each side). Each
             * end is rounded to 0.1 px: tolerance 0.15 px. */
            double h = sqrt(1.5), sc = fmin(560.0 / (3.0 + h), 400.0 / (2.0 + h));
            double l0 = hypot(a[2] - a[0], a[3] - a[1]);
            double l1 = hypot(a[6] - a[4], a[7] - a[5]);
            double lw = hypot(w[2] - w[0], w[3] - w[1]);
            EXPECT_NEAR(l0, 0.9 * h * sc, 0.15);
            EXPECT_NEAR(l1, 0.9 * h * sc * 0.5, 0.15);
            EXPECT_NEAR(lw, 0.9 * h * sc * 0.25, 0.15);
            /* cell 0's direction is +y: its second end is higher up, i.e. a smaller pixel y
             * (the y axis is flipped), at the same pixel x */
            EXPECT(a[3] < a[1]);
            EXPECT_NEAR(a[2], a[0], 0.1);
            /* the wrinkled cell's direction is (1, 1)/sqrt 2: up and to the right */
            EXPECT(w[2] > w[0] && w[3] < w[1]);
            EXPECT_NEAR(w[2] - w[0], w[1] - w[3], 0.15);
            /* centred at the centroids: the wrinkled cell's, (2, 0.5), is 1.5 units right of
             * cell 0's, (0.5, 0.5), at the same height */
            EXPECT_NEAR(0.5 * (w[0] + w[2]) - 0.5 * (a[0] + a[2]), 1.5 * sc, 0.15);
            EXPECT_NEAR(0.5 * (w[1] + w[3]), 0.5 * (a[1] + a[3]), 0.15);
        }
        free(s);
    }
    rm_tree(dir);
}

TEST(membrane_deterministic)
{
    char d1[64], d2[64];
    make_dir(d1, sizeof d1);
    make_dir(d2, sizeof d2);
    struct vl_preview_membrane p;
    int8_t state[4];
    double d[8], t[4];
    small_membrane(&p, state, d, t);
    struct vl_error err = {0};
    EXPECT(vl_preview_membrane_write(d1, &p, &err) == VL_OK);
    EXPECT(vl_preview_membrane_write(d2, &p, &err) == VL_OK);
    EXPECT(vl_preview_membrane_write(d2, &p, &err) == VL_OK); /* overwrite: same bytes */
    size_t n1 = 0, n2 = 0;
    char *a = read_svg(d1, &n1), *b = read_svg(d2, &n2);
    EXPECT(a != NULL && b != NULL && n1 == n2 && n1 > 0);
    if (a != NULL && b != NULL && n1 == n2)
        EXPECT(memcmp(a, b, n1) == 0);
    free(a);
    free(b);
    /* no temporary left behind */
    char tmp[VL_OUT_PATH_MAX];
    snprintf(tmp, sizeof tmp, "%s/.preview.svg.tmp", d2);
    EXPECT(access(tmp, F_OK) != 0);
    rm_tree(d1);
    rm_tree(d2);
}

TEST(membrane_degenerate)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_error err = {0};
    struct vl_preview_membrane p;
    int8_t state[4];
    double d[8], t[4];

    /* nothing at all */
    struct vl_preview_membrane none = {0};
    EXPECT(vl_preview_membrane_write(dir, &none, &err) == VL_OK);
    char *s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 0);
        EXPECT(strstr(s, "no cells to draw") != NULL);
        EXPECT(strstr(s, "<title>Velum membrane state</title>") != NULL);
        free(s);
    }

    /* zero tension everywhere: cells drawn, no segments, said so */
    small_membrane(&p, state, d, t);
    memset(t, 0, sizeof t);
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 4);
        EXPECT(strstr(s, "tension-taut") == NULL);
        EXPECT(strstr(s, "no tension: no segments drawn") != NULL);
        free(s);
    }

    /* all slack */
    small_membrane(&p, state, d, t);
    memset(state, 2, sizeof state);
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 4);
        EXPECT(strstr(s, ">slack 100.0 %<") != NULL);
        EXPECT(strstr(s, ">taut 0.0 %<") != NULL);
        EXPECT(strstr(s, "cells-taut") == NULL);
        EXPECT(strstr(s, "tension-") == NULL);
        free(s);
    }

    /* NaN: a node position (its 2 cells skipped: node 2 is in cell 1 only; use node 4, in all
     * four... no: node 8 is in cell 3 only), a tension, a direction; a bad index; an unknown
     * state; no tension array at all */
    small_membrane(&p, state, d, t);
    small_x[3 * 8] = NAN;
    t[0] = NAN;
    d[2] = INFINITY;
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 3);
        EXPECT(strstr(s, "1 cells skipped") != NULL);
        EXPECT(strstr(s, "2 cells without a segment") != NULL);
        EXPECT(strstr(s, "tension-") == NULL); /* cell 3 is gone, 0 and 1 have no segment */
        free(s);
    }
    small_membrane(&p, state, d, t);
    int32_t bad[16];
    memcpy(bad, small_cells, sizeof bad);
    bad[5] = 9;  /* out of range */
    bad[8] = -1; /* negative */
    p.cells = bad;
    state[3] = 7;
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 2);
        EXPECT(strstr(s, "2 cells skipped") != NULL);
        EXPECT(strstr(s, "cells-other") != NULL);
        EXPECT(strstr(s, "1 cells of unknown state") != NULL);
        free(s);
    }
    small_membrane(&p, state, d, t);
    p.tension = NULL;
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(strstr(s, "no tension data") != NULL);
        free(s);
    }

    /* every node at one point: no area, fractions by count */
    small_membrane(&p, state, d, t);
    for (int i = 0; i < 27; i++)
        small_x[i] = 0.25;
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 4);
        EXPECT(strstr(s, "fractions by cell count") != NULL);
        EXPECT(strstr(s, ">taut 50.0 %<") != NULL);
        free(s);
    }

    /* a line of cells seen edge-on (all y equal) */
    small_membrane(&p, state, d, t);
    for (int i = 0; i < 9; i++)
        small_x[3 * i + 1] = 0.0;
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    free(s);

    /* caller bugs are refused, not crashed on */
    struct vl_error e2 = {0};
    struct vl_preview_membrane broken = {.n_cells = 3};
    EXPECT(vl_preview_membrane_write(dir, &broken, &e2) == VL_EINTERNAL);
    EXPECT(e2.msg[0] != '\0');
    EXPECT(vl_preview_membrane_write(dir, NULL, &e2) == VL_EINTERNAL);
    rm_tree(dir);
}

TEST(title_escaped)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_preview_membrane p;
    int8_t state[4];
    double d[8], t[4];
    small_membrane(&p, state, d, t);
    p.title = "a<b & \"c\" 'd' >e\x01\xff \xc3\xa9t\xc3\xa9 ]]>";
    struct vl_error err = {0};
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    char *s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(strstr(s, "<title>a&lt;b &amp; &quot;c&quot; &apos;d&apos; &gt;e?? "
                         "\xc3\xa9t\xc3\xa9 ]]&gt;</title>") != NULL);
        free(s);
    }
    /* a very long title is cut at a character boundary */
    char longt[2000];
    for (size_t i = 0; i + 2 < sizeof longt; i += 2) {
        longt[i] = '\xc3';
        longt[i + 1] = '\xa9';
    }
    longt[sizeof longt - 2] = 'x';
    longt[sizeof longt - 1] = '\0';
    p.title = longt;
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        const char *a = strstr(s, "<title>"), *b = strstr(s, "</title>");
        EXPECT(a != NULL && b != NULL && b - a < 200);
        EXPECT(strstr(s, "\xc3\xa9...</title>") != NULL);
        free(s);
    }
    rm_tree(dir);
}

/* An n x n grid of unit cells, states in stripes, tensions along x, written to DIR. */
static int grid_membrane(size_t N, const char *dir_)
{
    int rc = VL_EINTERNAL;
    size_t nn = (size_t)(N + 1) * (N + 1), nc = (size_t)N * N;
    double *x = malloc(nn * 3 * sizeof *x);
    int32_t *cells = malloc(nc * 4 * sizeof *cells);
    int8_t *state = malloc(nc);
    double *dir = malloc(nc * 2 * sizeof *dir);
    double *ten = malloc(nc * sizeof *ten);
    if (x == NULL || cells == NULL || state == NULL || dir == NULL || ten == NULL)
        goto out;
    for (size_t j = 0; j <= N; j++) {
        for (size_t i = 0; i <= N; i++) {
            size_t k = j * (N + 1) + i;
            x[3 * k] = (double)i;
            x[3 * k + 1] = (double)j;
            x[3 * k + 2] = 0.0;
        }
    }
    for (size_t j = 0; j < N; j++) {
        for (size_t i = 0; i < N; i++) {
            size_t m = j * N + i, a = j * (N + 1) + i;
            cells[4 * m] = (int32_t)a;
            cells[4 * m + 1] = (int32_t)(a + 1);
            cells[4 * m + 2] = (int32_t)(a + N + 2);
            cells[4 * m + 3] = (int32_t)(a + N + 1);
            state[m] = (int8_t)(i < N / 2 ? 0 : (i < 3 * N / 4 ? 1 : 2));
            dir[2 * m] = 1.0;
            dir[2 * m + 1] = 0.0;
            ten[m] = 1.0 + (double)j;
        }
    }
    struct vl_preview_membrane p = {.title = "big", .n_nodes = nn, .n_cells = nc, .x = x,
                                    .cells = cells, .state = state, .dir = dir, .tension = ten};
    struct vl_error err = {0};
    rc = vl_preview_membrane_write(dir_, &p, &err);
out:
    free(x);
    free(cells);
    free(state);
    free(dir);
    free(ten);
    return rc;
}

TEST(membrane_big_is_merged)
{
    char dir_[64];
    make_dir(dir_, sizeof dir_);
    EXPECT(grid_membrane(600, dir_) == VL_OK);
    size_t len = 0;
    char *s = check_svg(dir_, &len);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 0);
        /* a 400 px square drawing in 2 px squares: 200 x 200 at most, the sheet (600 of 624
         * units with the margin) covers 193 x 193 of them; plus the background and swatches */
        size_t nr = count_of(s, "<rect ");
        EXPECT(nr > 190 * 190 && nr < 200 * 200 + 10);
        EXPECT(strstr(s, "360000 cells merged onto") != NULL);
        EXPECT(strstr(s, ">taut 50.0 %<") != NULL);
        EXPECT(strstr(s, ">wrinkled 25.0 %<") != NULL);
        EXPECT(strstr(s, "segments shown for") != NULL);
        size_t nseg = count_of(s, "M") - count_of(s, "<path d=\"M");
        EXPECT(nseg <= 10000);
        EXPECT(len < (size_t)8 << 20);
        free(s);
    }
    /* under the cap but more cells than 2 px squares (250^2 > 200^2): merged too */
    EXPECT(grid_membrane(250, dir_) == VL_OK);
    s = check_svg(dir_, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 0);
        EXPECT(strstr(s, "62500 cells merged onto") != NULL);
        free(s);
    }
    /* fewer (150^2 < 200^2): one polygon each */
    EXPECT(grid_membrane(150, dir_) == VL_OK);
    s = check_svg(dir_, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<polygon ") == 150 * 150);
        EXPECT(strstr(s, "merged") == NULL);
        free(s);
    }
    rm_tree(dir_);
}

/* ---- damage ---------------------------------------------------------------------------------- */

TEST(damage_small)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    double x[60], dmg[20], u[60];
    for (int j = 0; j < 4; j++) {
        for (int i = 0; i < 5; i++) {
            int k = 5 * j + i;
            x[3 * k] = 0.1 * i;
            x[3 * k + 1] = 0.1 * j;
            x[3 * k + 2] = 0.0;
            dmg[k] = k / 19.0;
            u[3 * k] = 0.001 * i;
            u[3 * k + 1] = 0.0;
            u[3 * k + 2] = 0.0;
        }
    }
    dmg[3] = 1.7;  /* clamped to 1 */
    dmg[4] = -0.2; /* clamped to 0 */
    struct vl_preview_damage p = {.title = "plate", .n_nodes = 20, .x = x, .damage = dmg,
                                  .spacing = 0.1};
    struct vl_error err = {0};
    EXPECT(vl_preview_damage_write(dir, &p, &err) == VL_OK);
    char *s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<circle ") == 20);
        EXPECT(strstr(s, "<g fill=\"#440154\">") != NULL); /* damage 0: viridis start */
        EXPECT(strstr(s, "<g fill=\"#FDE725\">") != NULL); /* damage 1: viridis end */
        EXPECT(strstr(s, "damage (0 intact") != NULL);
        EXPECT(count_of(s, "<rect ") == 64 + 2); /* background + 64 bar steps + bar frame */
        /* dot radius: half the spacing; the drawing spans 0.4 + 2 * 0.1 by 0.3 + 2 * 0.1, at
         * s = min(560 / 0.6, 400 / 0.5) = 800 px per unit: r = 40 px */
        char want[32];
        snprintf(want, sizeof want, "r=\"%.0f\"", 0.5 * 0.1 * fmin(560.0 / 0.6, 400.0 / 0.5));
        EXPECT(strstr(s, want) != NULL);
        free(s);
    }
    /* deterministic */
    char *a = read_svg(dir, NULL);
    EXPECT(vl_preview_damage_write(dir, &p, &err) == VL_OK);
    char *b = read_svg(dir, NULL);
    EXPECT(a != NULL && b != NULL && strcmp(a, b) == 0);
    free(a);
    free(b);

    /* displacement instead of damage */
    p.damage = NULL;
    p.u = u;
    EXPECT(vl_preview_damage_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<circle ") == 20);
        EXPECT(strstr(s, "|displacement| (m)") != NULL);
        EXPECT(strstr(s, ">0.004</text>") != NULL); /* the largest |u| ends the bar */
        EXPECT(strstr(s, "<g fill=\"#FDE725\">") != NULL);
        free(s);
    }
    rm_tree(dir);
}

TEST(damage_degenerate)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_error err = {0};
    struct vl_preview_damage none = {0};
    EXPECT(vl_preview_damage_write(dir, &none, &err) == VL_OK);
    char *s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<circle ") == 0);
        EXPECT(strstr(s, "no nodes to draw") != NULL);
        free(s);
    }
    /* NaN damage and position skipped; zero or NaN spacing estimated; all at one point */
    double x[12] = {0, 0, 0, 1, 0, 0, NAN, 0, 0, 1, 1, 0};
    double dmg[4] = {0.0, NAN, 0.5, 1.0};
    struct vl_preview_damage p = {.n_nodes = 4, .x = x, .damage = dmg, .spacing = NAN};
    EXPECT(vl_preview_damage_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<circle ") == 2);
        EXPECT(strstr(s, "2 nodes skipped") != NULL);
        free(s);
    }
    double same[12] = {2, 2, 0, 2, 2, 0, 2, 2, 0, 2, 2, 0};
    double zero[12] = {0};
    p = (struct vl_preview_damage){.n_nodes = 4, .x = same, .u = zero, .spacing = 0.0};
    EXPECT(vl_preview_damage_write(dir, &p, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_of(s, "<circle ") == 4);
        free(s);
    }
    struct vl_error e2 = {0};
    struct vl_preview_damage broken = {.n_nodes = 2, .x = same};
    EXPECT(vl_preview_damage_write(dir, &broken, &e2) == VL_EINTERNAL);
    EXPECT(e2.msg[0] != '\0');
    rm_tree(dir);
}

TEST(damage_big_is_merged)
{
    enum { N = 500 };
    size_t n = (size_t)N * N;
    double *x = malloc(n * 3 * sizeof *x), *dmg = malloc(n * sizeof *dmg);
    if (x == NULL || dmg == NULL) {
        EXPECT(0);
        free(x);
        free(dmg);
        return;
    }
    for (size_t k = 0; k < n; k++) {
        x[3 * k] = (double)(k % N);
        x[3 * k + 1] = (double)(k / N);
        x[3 * k + 2] = 0.0;
        dmg[k] = (k / N == N / 2) ? 1.0 : 0.0; /* one broken row */
    }
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_preview_damage p = {.n_nodes = n, .x = x, .damage = dmg, .spacing = 1.0};
    struct vl_error err = {0};
    EXPECT(vl_preview_damage_write(dir, &p, &err) == VL_OK);
    size_t len = 0;
    char *s = check_svg(dir, &len);
    if (s != NULL) {
        EXPECT(count_of(s, "<circle ") == 0);
        EXPECT(strstr(s, "250000 nodes merged onto") != NULL);
        EXPECT(strstr(s, "<g fill=\"#FDE725\">") != NULL); /* the broken row survives */
        EXPECT(len < (size_t)8 << 20);
        free(s);
    }
    rm_tree(dir);
    free(x);
    free(dmg);
}

/* ---- study ----------------------------------------------------------------------------------- */

TEST(study_small)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    double wall[5] = {0.01, 0.04, 0.16, 0.64, 2.56};
    double error[5] = {0.1, 0.026, 0.0066, 0.0017, 0.0};
    const char *labels[5] = {"h=1/8", "h=1/16", "h=1/32 <fine>", NULL, "h=1/128"};
    struct vl_preview_study p = {.title = "Lame annulus", .parameter = "grid", .n = 5,
                                 .wall = wall, .error = error, .labels = labels};
    struct vl_error err = {0};
    EXPECT(vl_preview_study_write(dir, &p, &err) == VL_OK);
    char *s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_in_group(s, "rows", "<circle ") == 4); /* the row with error 0 is not drawn */
        EXPECT(count_of(s, "<polyline ") == 1);
        EXPECT(strstr(s, ">h=1/32 &lt;fine&gt;</text>") != NULL);
        EXPECT(strstr(s, "h=1/128") == NULL);
        EXPECT(strstr(s, ">wall time (s)</text>") != NULL);
        EXPECT(strstr(s, ">relative error</text>") != NULL);
        EXPECT(strstr(s, "1 of 5 rows not drawn") != NULL);
        EXPECT(strstr(s, "runs (grid)") != NULL);
        /* decades: wall 1e-2 .. 1e1 (0.64 -> ceil(log10 0.64 + 0.1) = 0; 2.56 not drawn),
         * error 1e-3 (0.0017 - 0.1 decade) .. 1e0 (0.1 sits on 1e-1 + 0.1 -> 0) */
        EXPECT(strstr(s, ">10<tspan dy=\"-6\" font-size=\"9\">&#8722;2</tspan>") != NULL);
        EXPECT(strstr(s, ">10<tspan dy=\"-6\" font-size=\"9\">0</tspan>") != NULL);
        EXPECT(strstr(s, ">10<tspan dy=\"-6\" font-size=\"9\">&#8722;3</tspan>") != NULL);
        /* the two guides pass through the quickest run with slopes in the ratio 2:1 (in any
         * axis scaling); endpoints are rounded to 0.1 px, so compare slopes to 1e-2 */
        const char *g = strstr(s, "id=\"slope-guides\"");
        EXPECT(g != NULL);
        double c[2][4];
        int got = 0;
        for (const char *q = g; q != NULL && got < 2; got++) {
            q = strstr(q, " d=\"M");
            if (q == NULL)
                break;
            q += 5;
            if (sscanf(q, "%lf %lfL%lf %lf", &c[got][0], &c[got][1], &c[got][2], &c[got][3]) !=
                4)
                break;
        }
        EXPECT(got == 2);
        const char *pt = strstr(s, "<circle cx=\"");
        double px = 0, py = 0;
        EXPECT(pt != NULL && sscanf(pt, "<circle cx=\"%lf\" cy=\"%lf\"", &px, &py) == 2);
        if (got == 2) {
            double k1 = (c[0][3] - c[0][1]) / (c[0][2] - c[0][0]);
            double k2 = (c[1][3] - c[1][1]) / (c[1][2] - c[1][0]);
            EXPECT_NEAR(k2 / k1, 2.0, 1e-2);
            for (int o = 0; o < 2; o++) {
                double k = (c[o][3] - c[o][1]) / (c[o][2] - c[o][0]);
                EXPECT_NEAR(c[o][1] + k * (px - c[o][0]), py, 0.3);
            }
        }
        free(s);
    }
    rm_tree(dir);
}

TEST(study_degenerate)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_error err = {0};
    struct vl_preview_study none = {0};
    EXPECT(vl_preview_study_write(dir, &none, &err) == VL_OK);
    char *s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_in_group(s, "rows", "<circle ") == 0);
        EXPECT(strstr(s, "no rows with positive error") != NULL);
        free(s);
    }
    double w1[1] = {0.5}, e1[1] = {1e-4};
    struct vl_preview_study one = {.n = 1, .wall = w1, .error = e1};
    EXPECT(vl_preview_study_write(dir, &one, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_in_group(s, "rows", "<circle ") == 1);
        EXPECT(count_of(s, "<polyline ") == 0);
        EXPECT(count_of(s, "stroke-dasharray=\"7 4\" d=") == 1);
        free(s);
    }
    double wn[4] = {NAN, -1.0, 1e-300, 1e300}, en[4] = {1e-3, 1e-3, INFINITY, 1e-200};
    struct vl_preview_study bad = {.n = 4, .wall = wn, .error = en};
    EXPECT(vl_preview_study_write(dir, &bad, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_in_group(s, "rows", "<circle ") == 1);
        EXPECT(strstr(s, "3 of 4 rows not drawn") != NULL);
        free(s);
    }
    /* thirty decades of wall time: labels thinned, still valid */
    double ww[2] = {1e-15, 1e15}, ee[2] = {1.0, 1e-30};
    struct vl_preview_study wide = {.n = 2, .wall = ww, .error = ee};
    EXPECT(vl_preview_study_write(dir, &wide, &err) == VL_OK);
    s = check_svg(dir, NULL);
    if (s != NULL) {
        EXPECT(count_in_group(s, "rows", "<circle ") == 2);
        EXPECT(count_of(s, "<tspan dy=\"-6\"") <= 2 * 9 + 2);
        free(s);
    }
    struct vl_error e2 = {0};
    struct vl_preview_study broken = {.n = 2};
    EXPECT(vl_preview_study_write(dir, &broken, &e2) == VL_EINTERNAL);
    rm_tree(dir);
}

/* ---- failures -------------------------------------------------------------------------------- */

TEST(write_failure)
{
    struct vl_preview_membrane p;
    int8_t state[4];
    double d[8], t[4];
    small_membrane(&p, state, d, t);
    struct vl_error err = {0};
    EXPECT(vl_preview_membrane_write("/nonexistent/velum/folder", &p, &err) == VL_EIO);
    EXPECT(strstr(err.msg, "/nonexistent/velum/folder") != NULL);
    double x[3] = {0, 0, 0}, dm[1] = {0.5};
    struct vl_preview_damage dp = {.n_nodes = 1, .x = x, .damage = dm, .spacing = 1.0};
    struct vl_error e2 = {0};
    EXPECT(vl_preview_damage_write("/nonexistent/velum/folder", &dp, &e2) == VL_EIO);
    EXPECT(e2.msg[0] != '\0');
    /* a file where the folder should be */
    char dir[64];
    make_dir(dir, sizeof dir);
    char file[VL_OUT_PATH_MAX];
    snprintf(file, sizeof file, "%s/plain", dir);
    FILE *f = fopen(file, "w");
    EXPECT(f != NULL);
    if (f != NULL)
        fclose(f);
    struct vl_preview_study sp = {0};
    struct vl_error e3 = {0};
    EXPECT(vl_preview_study_write(file, &sp, &e3) == VL_EIO);
    EXPECT(e3.msg[0] != '\0');
    /* an existing preview stays as it was after a failed write */
    EXPECT(vl_preview_membrane_write(dir, &p, &err) == VL_OK);
    char *before = read_svg(dir, NULL);
    if (geteuid() != 0) {
        chmod(dir, 0500);
        struct vl_error e4 = {0};
        EXPECT(vl_preview_study_write(dir, &sp, &e4) == VL_EIO);
        chmod(dir, 0700);
        char *after = read_svg(dir, NULL);
        EXPECT(before != NULL && after != NULL && strcmp(before, after) == 0);
        free(after);
    }
    free(before);
    rm_tree(dir);
}

/* ---- samples for the rendering test ---------------------------------------------------------- */

static int sample_dir(const char *root, const char *name, char *out, size_t cap)
{
    snprintf(out, cap, "%s/%s", root, name);
    if (mkdir(out, 0755) != 0 && errno != EEXIST) {
        perror(out);
        return 1;
    }
    return 0;
}

/* A sheared rectangle (2 x 1.2, nx x ny cells) with a wrinkled diagonal band, a slack corner and
 * taut elsewhere, written to ROOT/NAME. */
static int sample_membrane(const char *root, const char *name, const char *title, size_t nx,
                           size_t ny, struct vl_error *err)
{
    size_t nn = (nx + 1) * (ny + 1), nc = nx * ny;
    double *x = malloc(nn * 3 * sizeof *x);
    int32_t *cells = malloc(nc * 4 * sizeof *cells);
    int8_t *state = malloc(nc);
    double *dir = malloc(nc * 2 * sizeof *dir), *ten = malloc(nc * sizeof *ten);
    char d[VL_OUT_PATH_MAX];
    int bad = x == NULL || cells == NULL || state == NULL || dir == NULL || ten == NULL;
    for (size_t j = 0; !bad && j <= ny; j++) {
        for (size_t i = 0; i <= nx; i++) {
            double X = 2.0 * (double)i / (double)nx, Y = 1.2 * (double)j / (double)ny;
            size_t k = j * (nx + 1) + i;
            x[3 * k] = 1.05 * X + 0.25 * Y;
            x[3 * k + 1] = 0.97 * Y + 0.03 * sin(3.0 * X);
            x[3 * k + 2] = 0.0;
        }
    }
    for (size_t j = 0; !bad && j < ny; j++) {
        for (size_t i = 0; i < nx; i++) {
            size_t m = j * nx + i, a = j * (nx + 1) + i;
            cells[4 * m] = (int32_t)a;
            cells[4 * m + 1] = (int32_t)(a + 1);
            cells[4 * m + 2] = (int32_t)(a + nx + 2);
            cells[4 * m + 3] = (int32_t)(a + nx + 1);
            double X = 2.0 * ((double)i + 0.5) / (double)nx;
            double Y = 1.2 * ((double)j + 0.5) / (double)ny;
            double band = X - 1.4 * Y - 0.3;
            if (X < 0.45 && Y > 0.8) {
                state[m] = 2;
                dir[2 * m] = 1.0;
                dir[2 * m + 1] = 0.0;
                ten[m] = 0.0;
            } else if (fabs(band) < 0.35) {
                state[m] = 1;
                dir[2 * m] = 0.8;
                dir[2 * m + 1] = 0.6;
                ten[m] = 40.0 + 30.0 * Y;
            } else {
                state[m] = 0;
                double ang = 0.3 * sin(2.0 * X) + 0.2 * Y;
                dir[2 * m] = cos(ang);
                dir[2 * m + 1] = sin(ang);
                ten[m] = 80.0 + 60.0 * X;
            }
        }
    }
    struct vl_preview_membrane mp = {.title = title, .n_nodes = nn, .n_cells = nc, .x = x,
                                     .cells = cells, .state = state, .dir = dir, .tension = ten};
    if (!bad)
        bad = sample_dir(root, name, d, sizeof d);
    if (!bad && vl_preview_membrane_write(d, &mp, err) != VL_OK)
        bad = 1;
    free(x);
    free(cells);
    free(state);
    free(dir);
    free(ten);
    return bad;
}

/* The samples: the sheared sheet at 40 x 24 cells and at 500 x 450 (merged); a cracked plate
 * (80 x 50 nodes) coloured by damage (1 on the crack faces, falling to 0 three spacings away),
 * the same plate coloured by |u|; a 5-row study. */
static int write_samples(const char *root)
{
    enum { PX = 80, PY = 50 };
    static double px[PX * PY * 3], dmg[PX * PY], u[PX * PY * 3];
    char d[VL_OUT_PATH_MAX];
    struct vl_error err = {0};
    int bad = 0;

    bad |= sample_membrane(root, "membrane", "Sheared sheet: taut, wrinkled & slack", 40, 24,
                           &err);
    if (!bad)
        bad |= sample_membrane(root, "merged", "Sheared sheet, 225000 cells", 500, 450, &err);

    double h = 0.01, cy = 0.5 * (PY - 1) * h, tip = 0.45;
    for (int j = 0; j < PY; j++) {
        for (int i = 0; i < PX; i++) {
            size_t k = (size_t)j * PX + (size_t)i;
            double X = i * h, Y = j * h;
            double side = Y > cy ? 1.0 : -1.0;
            double open = X < tip ? 0.004 * (1.0 - X / tip) : 0.0;
            u[3 * k] = 0.0005 * X;
            u[3 * k + 1] = 0.002 * (Y - cy) + side * open;
            u[3 * k + 2] = 0.0;
            px[3 * k] = X + u[3 * k];
            px[3 * k + 1] = Y + u[3 * k + 1];
            px[3 * k + 2] = 0.0;
            /* distance from the crack (a segment on y = cy up to the tip); the two rows next to
             * it (half a spacing away) are fully damaged */
            double dist = X < tip ? fabs(Y - cy) : hypot(X - tip, Y - cy);
            double dm = 1.0 - fmax(0.0, dist - 0.5 * h) / (2.5 * h);
            dmg[k] = dm > 0.0 ? dm : 0.0;
        }
    }
    struct vl_preview_damage dp = {.title = "Edge-cracked plate: damage", .n_nodes = PX * PY,
                                   .x = px, .damage = dmg, .spacing = h};
    bad |= sample_dir(root, "damage", d, sizeof d);
    if (!bad && vl_preview_damage_write(d, &dp, &err) != VL_OK)
        bad = 1;
    dp.title = "Edge-cracked plate: |displacement|";
    dp.damage = NULL;
    dp.u = u;
    bad |= sample_dir(root, "displacement", d, sizeof d);
    if (!bad && vl_preview_damage_write(d, &dp, &err) != VL_OK)
        bad = 1;

    static const double wall[5] = {0.012, 0.05, 0.21, 0.83, 3.4};
    static const double error[5] = {0.045, 0.0121, 0.0031, 0.00079, 0.00021};
    static const char *const labels[5] = {"n=16", "n=32", "n=64", "n=128", "n=256"};
    struct vl_preview_study sp = {.title = "Lame annulus: work-precision", .parameter = "grid n",
                                  .n = 5, .wall = wall, .error = error, .labels = labels};
    bad |= sample_dir(root, "study", d, sizeof d);
    if (!bad && vl_preview_study_write(d, &sp, &err) != VL_OK)
        bad = 1;
    if (bad)
        fprintf(stderr, "write-sample: %s\n", err.msg[0] ? err.msg : "cannot make folders");
    return bad;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "--write-sample") == 0)
        return write_samples(argv[2]);
    RUN(membrane_small);
    RUN(membrane_curve);
    RUN(membrane_deterministic);
    RUN(membrane_degenerate);
    RUN(title_escaped);
    RUN(membrane_big_is_merged);
    RUN(damage_small);
    RUN(damage_degenerate);
    RUN(damage_big_is_merged);
    RUN(study_small);
    RUN(study_degenerate);
    RUN(write_failure);
    UNIT_END();
}
