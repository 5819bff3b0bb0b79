/* SPDX-License-Identifier: MIT */
/* mem_arc_kernel.c: the cost of the curved-edge term in the membrane force pass. Builds the
 * disk [32,128] twice, once as the polygon and once with vl_mem_grid_arcs on its outer edge,
 * and times vl_mem_forces (SVK, a taut state, one thread) on the two grids interleaved, R
 * rounds of N passes, thread CPU time; prints the median ns per cell of each.
 *
 *   cc -std=c11 -O2 -fopenmp -Iinclude bench/mem_arc_kernel.c build/libvelum.a -ljansson \
 *      -L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5 -lm -o /tmp/mem_arc_kernel
 *   OMP_NUM_THREADS=1 /tmp/mem_arc_kernel */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "velum/membrane.h"

#define ROUNDS 15
#define PASSES 100

static double thread_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int by_value(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(void)
{
    struct vl_geometry geo;
    memset(&geo, 0, sizeof geo);
    geo.shape = VL_SHAPE_DISK;
    geo.radius = 1;
    geo.cells[0] = 32;
    geo.cells[1] = 128;
    struct vl_mem_material m;
    memset(&m, 0, sizeof m);
    m.law = VL_LAW_SVK;
    m.wrinkling = 1;
    m.n_layers = 1;
    m.layers[0].law = VL_LAW_SVK;
    m.layers[0].young = 1;
    m.layers[0].poisson = 0.3;
    m.layers[0].thickness = 1;
    m.layers[0].density = 1;
    m.layers[0].reference_temperature = 293.15;
    struct vl_mat_plan plan;
    struct vl_mem_grid g[2];
    if (vl_mat_plan_init(&plan, &m, NULL) != VL_OK || vl_mem_grid_build(&geo, &g[0], NULL) != VL_OK ||
        vl_mem_grid_build(&geo, &g[1], NULL) != VL_OK)
        return 1;
    uint8_t *held = calloc(g[1].n_segs, 1);
    size_t n3 = 3 * g[0].n_nodes;
    double *x = malloc(n3 * sizeof *x), *f = calloc(n3, sizeof *f);
    if (held == NULL || x == NULL || f == NULL)
        return 1;
    for (size_t s = 0; s < g[1].n_segs; s++)
        held[s] = 1;
    if (vl_mem_grid_arcs(&geo, held, &g[1], NULL) != VL_OK)
        return 1;
    for (size_t i = 0; i < g[0].n_nodes; i++) {
        double X = g[0].X[2 * i], Y = g[0].X[2 * i + 1];
        x[3 * i] = 1.001 * X;
        x[3 * i + 1] = 1.001 * Y;
        x[3 * i + 2] = 0.01 * (1 - X * X - Y * Y); /* a taut cap */
    }
    double t[2][ROUNDS], sink = 0;
    for (int r = 0; r < ROUNDS; r++) {
        for (int k = 0; k < 2; k++) {
            double t0 = thread_seconds();
            for (int it = 0; it < PASSES; it++)
                sink += vl_mem_forces(&g[k], &plan, NULL, x, 0.0, f, NULL, NULL, NULL, NULL);
            t[k][r] = (thread_seconds() - t0) / PASSES / (double)g[k].n_cells * 1e9;
        }
    }
    for (int k = 0; k < 2; k++) {
        qsort(t[k], ROUNDS, sizeof(double), by_value);
        printf("%s: median %.1f ns per cell (min %.1f, max %.1f)\n", k ? "with arcs" : "polygon  ",
               t[k][ROUNDS / 2], t[k][0], t[k][ROUNDS - 1]);
    }
    printf("(checksum %g)\n", sink);
    vl_mem_grid_free(&g[0]);
    vl_mem_grid_free(&g[1]);
    free(held);
    free(x);
    free(f);
    return 0;
}
