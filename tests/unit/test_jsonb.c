/* SPDX-License-Identifier: MIT */
/* test_jsonb.c: the checked JSON builder (velum/jsonb.h) and a report part built with it.
 *
 * The setters record the first failure (a NULL value, a NULL parent) and the check names its key.
 * Then a real report writer, vl_thermal_report (report.thermal), runs under a counting allocator
 * installed with json_set_alloc_funcs: a normal build counts its N jansson allocations, and for
 * every k = 1..N the build runs again with the k-th allocation and every later one failing (as
 * exhausted memory stays so). Each of the N allocations holds a part of the document, so every
 * such build must give NULL, never an object with a key missing, and must free what it made. */

#include "velum/jsonb.h"
#include "velum/thermal.h"

#include <stdlib.h>
#include <string.h>

#include "unit.h"

static long n_allocs; /* allocations since the counter was reset */
static long fail_at;  /* 0 = never; else the allocation index from which malloc fails */
static long live;     /* allocations not yet freed */

#define HDR 16 /* each block carries a tag, so that free can check and count it */

static void *count_malloc(size_t n)
{
    n_allocs++;
    if (fail_at > 0 && n_allocs >= fail_at)
        return NULL;
    unsigned char *p = malloc(n + HDR);
    if (p == NULL)
        return NULL;
    memcpy(p, "velum-jsonb-tag", HDR);
    live++;
    return p + HDR;
}

static void count_free(void *p)
{
    if (p == NULL)
        return;
    unsigned char *b = (unsigned char *)p - HDR;
    if (memcmp(b, "velum-jsonb-tag", HDR) != 0)
        abort();
    live--;
    free(b);
}

TEST(setters_record_the_first_failure)
{
    struct vl_jb b = {0};
    json_t *o = json_object(), *a = json_array();
    EXPECT(vl_jb_set(&b, o, "x", json_real(1.5)) == 0 && vl_jb_append(&b, a, json_integer(2)) == 0);
    EXPECT(!b.failed && vl_jb_take(&b, json_incref(o)) == o);
    json_decref(o);
    struct vl_error err = {0};
    EXPECT(vl_jb_check(&b, "report.json", &err) == VL_OK);
    EXPECT(vl_jb_set(&b, o, "lost", NULL) == -1); /* a json_real that ran out of memory */
    EXPECT(vl_jb_set(&b, NULL, "second", json_real(2)) == -1); /* a parent that did */
    EXPECT(vl_jb_append(&b, a, NULL) == -1);
    EXPECT(vl_jb_fail(&b, "third") == -1);
    EXPECT(b.failed && strcmp(b.key, "lost") == 0);
    EXPECT(json_object_get(o, "second") == NULL && json_object_size(o) == 1);
    EXPECT(vl_jb_check(&b, "report.json", &err) == VL_ENOMEM);
    EXPECT(strstr(err.msg, "report.json") != NULL && strstr(err.msg, "lost") != NULL);
    EXPECT(vl_jb_take(&b, o) == NULL); /* released, not returned without its key */
    json_decref(a);
}

static struct vl_thermal_info info(void)
{
    struct vl_thermal_info i = {.converged = 0, .newton_iterations = 7, .cg_iterations = 91,
                                .residual = 3e-9, .tolerance = 1e-10, .t_min = 250, .t_max = 390,
                                .conductance = 0.02, .absorbed = 5, .emitted = 4.5,
                                .edge_flux = 0.25, .edge_reaction = 0.25, .balance = 1e-6,
                                .nodes = 81, .cells = 64, .grid_cells = {8, 8}, .seconds = 0.01};
    snprintf(i.why, sizeof i.why, "Newton stalled");
    return i;
}

TEST(report_part_is_whole_or_nothing)
{
    const struct vl_thermal_info in = info();
    long live0 = live;
    n_allocs = 0;
    fail_at = 0;
    json_t *normal = vl_thermal_report(&in);
    long n = n_allocs;
    EXPECT(normal != NULL && n > 10);
    EXPECT(json_object_size(normal) == 15); /* method .. balance, and detail (not converged) */
    int whole = 0, none = 0;
    for (long k = 1; k <= n; k++) {
        n_allocs = 0;
        fail_at = k;
        json_t *r = vl_thermal_report(&in);
        fail_at = 0;
        if (r == NULL)
            none++;
        else if (json_equal(r, normal))
            whole++;
        else
            fprintf(stderr, "allocation %ld of %ld failed: report.thermal without a key\n", k, n);
        json_decref(r);
    }
    EXPECT(none == n && whole == 0); /* every allocation is needed: none may fail silently */
    json_decref(normal);
    EXPECT(live == live0);
}

int main(void)
{
    json_set_alloc_funcs(count_malloc, count_free);
    RUN(setters_record_the_first_failure);
    RUN(report_part_is_whole_or_nothing);
    UNIT_END();
}
