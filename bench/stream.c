/* SPDX-License-Identifier: MIT */
/* bench/stream.c: a STREAM-like triad a[i] = b[i] + s c[i] (McCalpin's byte count: 24 bytes per
 * element, write-allocate not counted), best of REPS, to put the memory roof beside the bond
 * rates of bench/peri_vs_lammps.sh. Usage: stream [threads] [million elements per array].
 * Portable build: cc -O2 -fopenmp bench/stream.c -o stream (no -march). */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>

#define REPS 10

int main(int argc, char **argv)
{
    int threads = argc > 1 ? atoi(argv[1]) : 1;
    size_t n = (size_t)(argc > 2 ? atof(argv[2]) : 20.0) * 1000000u;
    double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b), *c = malloc(n * sizeof *c);
    if (a == NULL || b == NULL || c == NULL || threads < 1) {
        fprintf(stderr, "stream: cannot allocate 3 x %zu doubles\n", n);
        return 1;
    }
    omp_set_num_threads(threads);
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n; i++) {
        a[i] = 0.0;
        b[i] = 1.0;
        c[i] = 2.0;
    }
    double best = 1e30, s = 3.0;
    for (int r = 0; r < REPS; r++) {
        double t = omp_get_wtime();
#pragma omp parallel for schedule(static)
        for (size_t i = 0; i < n; i++)
            a[i] = b[i] + s * c[i];
        t = omp_get_wtime() - t;
        if (t < best)
            best = t;
    }
    double check = 0.0;
    for (size_t i = 0; i < n; i += n / 16 + 1)
        check += a[i];
    printf("triad threads %d arrays %zu MB: %.1f GB/s (check %g)\n", threads,
           n * sizeof(double) >> 20, 24.0 * (double)n / best / 1e9, check);
    free(a);
    free(b);
    free(c);
    return 0;
}
