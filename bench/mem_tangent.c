/* SPDX-License-Identifier: MIT */
/* mem_tangent.c: the tangent stiffness of a converged membrane, for experiments with linear
 * solvers and preconditioners on it (bench/membrane_tangent.py). Relaxes SPEC at full load as one
 * load point of velum-solve does (grid sequencing from the coarsest level, then the fine level's
 * dynamic relaxation), then differentiates the residual r (the force, minus the gradient of the
 * discrete relaxed energy) by central differences, K = -dr/dx, over the in-plane components:
 * the nodes are coloured so that no two of a colour share a cell's neighbourhood, and each colour
 * and component costs two force evaluations (24 on a structured grid).
 *
 *   cc -std=c11 -D_POSIX_C_SOURCE=200809L -O2 -Wall -Wextra -Werror -fopenmp -Iinclude \
 *      bench/mem_tangent.c build/libvelum.a -ljansson -L/usr/lib/x86_64-linux-gnu/hdf5/serial \
 *      -lhdf5 -lm -o /tmp/mem_tangent
 *   OMP_NUM_THREADS=1 /tmp/mem_tangent SPEC OUT [EPS [start|converged [serve]]]
 *
 * EPS is the perturbation in metres (default 1e-9); with "start" the state is the fine level's
 * start (the coarse chain relaxed and prolonged) instead of its converged state. With "serve",
 * after writing OUT it evaluates residuals for another process: it reads positions x[N][3] from
 * stdin and writes r[N][3] and the relative residual (the convergence measure of velum-solve),
 * doubles in native byte order, until stdin ends (bench/membrane_tangent.py --npcg). OUT (native byte order): int64 N; double
 * X[N][2] (reference), x[N][3] (converged), r[N][3] (its residual), m[N] (DR's masses); uint8
 * held[N][3]; int64 C; int32 cells[C][4]; then records {int32 row, int32 col, double K} to the
 * end of the file, rows and columns 2 i + d for node i, component d (x or y). Prints the solve's
 * steps, coarse work and sub-triangle states on stderr. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "velum/output.h"
#include "velum/problems.h"

#include "../solver/membrane/mem_internal.h"

#define MAX_COLOURS 64

static char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return NULL;
    char *b = NULL;
    if (fseek(f, 0, SEEK_END) == 0) {
        long len = ftell(f);
        if (len >= 0 && fseek(f, 0, SEEK_SET) == 0 && (b = malloc((size_t)len + 1)) != NULL) {
            *n = fread(b, 1, (size_t)len, f);
            b[*n] = 0;
        }
    }
    fclose(f);
    return b;
}

/* Greedy colouring: a node's residual depends on the nodes of its cells, so two nodes of a colour
 * may not both lie in the cells of any node (distance two through cells). Returns the colours. */
static int colour_nodes(const struct vl_mem_grid *g, int *col)
{
    int ncol = 0;
    for (size_t i = 0; i < g->n_nodes; i++)
        col[i] = -1;
    for (size_t i = 0; i < g->n_nodes; i++) {
        char used[MAX_COLOURS] = {0};
        for (int32_t a = g->node_ptr[i]; a < g->node_ptr[i + 1]; a++) {
            const int32_t *c = g->cells + 4 * (g->node_ref[a] / 4);
            for (int k = 0; k < 4; k++) {
                for (int32_t b = g->node_ptr[c[k]]; b < g->node_ptr[c[k] + 1]; b++) {
                    const int32_t *c2 = g->cells + 4 * (g->node_ref[b] / 4);
                    for (int k2 = 0; k2 < 4; k2++)
                        if (col[c2[k2]] >= 0)
                            used[col[c2[k2]]] = 1;
                }
            }
        }
        int c = 0;
        while (c < MAX_COLOURS && used[c])
            c++;
        if (c == MAX_COLOURS)
            return -1;
        col[i] = c;
        if (c + 1 > ncol)
            ncol = c + 1;
    }
    return ncol;
}

/* The residual at x0 with the nodes of colour c moved by s along component d, into out. */
static void shifted_residual(struct mem *M, const double *x0, const int *col, int c, int d, double s,
                             double *out)
{
    memcpy(M->st.x, x0, sizeof(double) * 3 * M->N);
    for (size_t i = 0; i < M->N; i++)
        if (col[i] == c)
            M->st.x[3 * i + (size_t)d] += s;
    mem_residual(M, 0);
    memcpy(out, M->st.r, sizeof(double) * 3 * M->N);
}

/* Writes the entries K[2k+e][2j+d] for every node j of colour c and the nodes k of its cells. */
static void write_colour(FILE *f, const struct vl_mem_grid *g, const int *col, int c, int d, const double *rp,
                         const double *rm, double eps)
{
    for (size_t k = 0; k < g->n_nodes; k++) {
        int32_t seen[MAX_COLOURS];
        int ns = 0;
        for (int32_t a = g->node_ptr[k]; a < g->node_ptr[k + 1]; a++) {
            const int32_t *cell = g->cells + 4 * (g->node_ref[a] / 4);
            for (int q = 0; q < 4; q++) {
                int32_t j = cell[q];
                int dup = 0;
                for (int t = 0; t < ns; t++)
                    dup |= seen[t] == j;
                if (col[j] != c || dup || ns == MAX_COLOURS)
                    continue;
                seen[ns++] = j;
                for (int e = 0; e < 2; e++) {
                    double kv = -(rp[3 * k + (size_t)e] - rm[3 * k + (size_t)e]) / (2 * eps);
                    int32_t ij[2] = {(int32_t)(2 * k + (size_t)e), 2 * j + d};
                    fwrite(ij, sizeof ij[0], 2, f);
                    fwrite(&kv, sizeof kv, 1, f);
                }
            }
        }
    }
}

static void write_state(FILE *f, const struct mem *M, const double *x0, const double *r0)
{
    int64_t n = (int64_t)M->N, nc = (int64_t)M->g.n_cells;
    fwrite(&n, sizeof n, 1, f);
    fwrite(M->g.X, sizeof(double), 2 * M->N, f);
    fwrite(x0, sizeof(double), 3 * M->N, f);
    fwrite(r0, sizeof(double), 3 * M->N, f);
    fwrite(M->ms.m, sizeof(double), M->N, f);
    for (size_t i = 0; i < M->N; i++) {
        for (int d = 0; d < 3; d++) {
            uint8_t h = M->ld.bc_of[i] >= 0 && mem_held(M, i, d);
            fwrite(&h, 1, 1, f);
        }
    }
    fwrite(&nc, sizeof nc, 1, f);
    fwrite(M->g.cells, sizeof(int32_t), 4 * M->g.n_cells, f);
}

static int dump(struct mem *M, const char *out, double eps)
{
    const size_t n3 = 3 * M->N;
    int *col = malloc(M->N * sizeof *col);
    double *x0 = malloc(3 * n3 * sizeof *x0), *rp = x0 + n3, *rm = x0 + 2 * n3;
    FILE *f = fopen(out, "wb");
    int ncol = col != NULL && x0 != NULL && f != NULL ? colour_nodes(&M->g, col) : -1;
    if (ncol > 0) {
        memcpy(x0, M->st.x, n3 * sizeof *x0);
        mem_residual(M, 0);
        write_state(f, M, x0, M->st.r);
        for (int c = 0; c < ncol; c++) {
            for (int d = 0; d < 2; d++) {
                shifted_residual(M, x0, col, c, d, eps, rp);
                shifted_residual(M, x0, col, c, d, -eps, rm);
                write_colour(f, &M->g, col, c, d, rp, rm, eps);
            }
        }
        fprintf(stderr, "tangent: %d colours, %d force evaluations\n", ncol, 4 * ncol);
    }
    int ok = ncol > 0 && f != NULL && !ferror(f);
    if (f != NULL && fclose(f) != 0)
        ok = 0;
    free(col);
    free(x0);
    return ok ? 0 : 1;
}

/* Residuals at the positions read from stdin, written to stdout, until stdin ends. */
static void serve(struct mem *M)
{
    while (fread(M->st.x, sizeof(double), 3 * M->N, stdin) == 3 * M->N) {
        mem_residual(M, 0);
        fwrite(M->st.r, sizeof(double), 3 * M->N, stdout);
        fwrite(&M->st.residual, sizeof(double), 1, stdout);
        if (fflush(stdout) != 0)
            break;
    }
}

/* One load point at full load, as velum-solve relaxes it; at_start: only up to the fine level's
 * start (the coarse chain relaxed and prolonged). */
static int relax(struct mem *M, int at_start, struct vl_error *err)
{
    if (mem_setup(M, err) != VL_OK)
        return 1;
    M->st.t = 1;
    mem_set_temperature(M, 1);
    mem_apply_bcs(M, 1);
    if (M->s->solver.sequencing && mem_coarse_start(M, 0, 1, err) == DR_CANCELED)
        return 1;
    if (at_start) {
        fprintf(stderr, "start: coarse steps %ld, coarse work %.1f fine steps\n", M->sq.coarse_steps,
                M->sq.coarse_work / (double)M->g.n_cells);
        return 0;
    }
    enum dr_status st = mem_dr_solve(M);
    fprintf(stderr, "solve: status %d, steps %ld, coarse steps %ld, work %.1f, taut/wrinkled/slack %ld/%ld/%ld\n",
            (int)st, M->st.steps, M->sq.coarse_steps, (double)M->st.steps + M->sq.coarse_work / (double)M->g.n_cells,
            M->st.stats.states[0], M->st.stats.states[1], M->st.stats.states[2]);
    return st == DR_CONVERGED ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: mem_tangent SPEC OUT [EPS [start]]\n");
        return 2;
    }
    size_t n = 0;
    char *txt = slurp(argv[1], &n), dir[] = "/tmp/mem-tangent.XXXXXX";
    struct vl_problems probs;
    struct vl_error err = {0};
    struct vl_scene *s = NULL;
    struct vl_log *log = NULL;
    vl_problems_init(&probs);
    if (txt == NULL || vl_scene_parse(txt, n, &s, &probs, &err) != VL_OK || mkdtemp(dir) == NULL ||
        vl_log_open(dir, NULL, &log, &err) != VL_OK) {
        fprintf(stderr, "mem_tangent: cannot read or set up %s: %s\n", argv[1], err.msg);
        return 1;
    }
    volatile sig_atomic_t cancel = 0;
    struct vl_run run = {0};
    run.scene = s;
    run.out_dir = dir;
    run.job_id = "";
    run.log = log;
    run.progress_fd = -1;
    run.threads = 1;
    run.cancel = &cancel;
    run.t_start = vl_wall_seconds();
    struct mem M = {0};
    M.s = s;
    M.run = &run;
    int rc = relax(&M, argc > 4 && strcmp(argv[4], "start") == 0, &err);
    if (rc == 0)
        rc = dump(&M, argv[2], argc > 3 ? atof(argv[3]) : 1e-9);
    if (rc == 0 && argc > 5 && strcmp(argv[5], "serve") == 0)
        serve(&M);
    mem_teardown(&M);
    vl_log_close(log);
    char path[64];
    snprintf(path, sizeof path, "%s/log.txt", dir);
    unlink(path);
    rmdir(dir);
    vl_scene_free(s);
    vl_problems_free(&probs);
    free(txt);
    return rc;
}
