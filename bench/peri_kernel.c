/* SPDX-License-Identifier: MIT */
/* bench/peri_kernel.c: times the peridynamic bond kernel alone (vl_peri_forces and the stored
 * energy) on a spec's plan, best of REPS calls, in thread CPU time (KB_WALL=1: wall time), so
 * that a loaded machine's time slices do not count. Build after `make`:
 *   cc -std=c11 -D_POSIX_C_SOURCE=200809L -O2 -fopenmp -Iinclude $(pkg-config --cflags jansson hdf5) \
 *      bench/peri_kernel.c build/libvelum.a $(pkg-config --libs jansson hdf5) -fopenmp -lm -o peri_kernel
 * Usage: peri_kernel SPEC.json [threads] [reps]. Prints plan time per node, the force kernel's and a
 * whole step's (vl_peri_step, and vl_peri_step_deferred as velum-solve runs it) bonds per second,
 * and the step that ends at a history sample (vl_peri_step_deferred_energy: the stored energy
 * summed in its force pass) against a step plus the energy pass (as velum-solve ran it before). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "velum/peri.h"
#include "velum/scene.h"
static double now(void){struct timespec t;clock_gettime(getenv("KB_WALL")?CLOCK_MONOTONIC:CLOCK_THREAD_CPUTIME_ID,&t);return t.tv_sec+1e-9*t.tv_nsec;}
int main(int argc, char **argv) {
  FILE *fp = fopen(argv[1], "rb"); static char buf[1<<20]; size_t len = fread(buf,1,sizeof buf,fp); fclose(fp);
  int threads = argc > 2 ? atoi(argv[2]) : 1; int reps = argc > 3 ? atoi(argv[3]) : 20;
  struct vl_scene *s = NULL; struct vl_problems pr; memset(&pr,0,sizeof pr); struct vl_error err = {0};
  if (vl_scene_parse(buf, len, &s, &pr, &err) != 0) { fprintf(stderr, "parse failed\n"); return 1; }
  double t0 = now(); struct vl_peri_plan *p = NULL; struct vl_peri_state *st = NULL;
  if (vl_peri_plan_new(s, threads, &p, &err)) return 1;
  double t1 = now();
  vl_peri_state_new(p, s, &st, &err);
  double best = 1e9, beste = 1e9;
  for (int r = 0; r < reps; r++) { double a = now(); vl_peri_forces(p, st, 1e-7); double b = now(); if (b - a < best) best = b - a; }
  for (int r = 0; r < reps/4+1; r++) { double a = now(); volatile double e = vl_peri_strain_energy(p, st); (void)e; double b = now(); if (b - a < beste) beste = b - a; }
  /* one whole velocity-Verlet step (drift, forces, kick, kinetic energy) at dt 1e-7 s */
  double bests = 1e9;
  for (int r = 0; r < reps; r++) { double a = now(); vl_peri_step(p, st, 1e-7); double b = now(); if (b - a < bests) bests = b - a; }
  /* the run's step (velum-solve): the second half kick left to the next step's first pass */
  double bestd = 1e9;
  for (int r = 0; r < reps; r++) { double a = now(); vl_peri_step_deferred(p, st, 1e-7); double b = now(); if (r > 0 && b - a < bestd) bestd = b - a; }
  /* the step before a history sample: the stored energy from the step, or a separate pass */
  double beste2 = 1e9, bestsep = 1e9;
  for (int r = 0; r < reps; r++) {
    double se = 0.0; double a = now(); vl_peri_step_deferred_energy(p, st, 1e-7, &se); double b = now(); if (r > 0 && b - a < beste2) beste2 = b - a;
    a = now(); vl_peri_step_deferred(p, st, 1e-7); volatile double e2 = vl_peri_strain_energy(p, st); (void)e2; b = now(); if (r > 0 && b - a < bestsep) bestsep = b - a; }
  vl_peri_sync(p, st);
  printf("sample step: with the energy %.3f ms, step + energy pass %.3f ms\n", beste2*1e3, bestsep*1e3);
  printf("n %zu nb %zu kernel %s: plan %.3f s (%.0f ns/node), forces %.3f ms = %.3g bonds/s, energy %.3f ms, step %.3f ms = %.3g bonds/s, run step %.3f ms = %.3g bonds/s\n", p->n, p->nb, p->kernel_name, t1-t0, 1e9*(t1-t0)/p->n, best*1e3, p->nb/best, beste*1e3, bests*1e3, p->nb/bests, bestd*1e3, p->nb/bestd);
  return 0;
}
