/* SPDX-License-Identifier: MIT */
/* membrane/mem_loads.c: boundary conditions, temperatures and dead loads at a load factor (mem_internal.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/common.h"

#include "mem_internal.h"

/* --- loads and boundary conditions --- */

double mem_load_mult(double t, double ramp)
{
    if (ramp > 0)
        return t >= ramp ? 1.0 : t / ramp;
    return t;
}

/* The follower pressure acting at the current load factor: the sum of the pressure loads, each
 * with its own ramp (they act on the same surface, so one force pass applies them all). */
double mem_pressure_now(const struct mem *M)
{
    double p = 0;
    for (int l = 0; l < M->s->n_loads; l++) {
        const struct vl_load *L = &M->s->loads[l];
        if (L->type == VL_LOAD_PRESSURE)
            p += L->value * mem_load_mult(M->st.t, L->ramp);
    }
    return p;
}

static void bc_position(const struct vl_bc *b, const double X[2], double t, double x[3])
{
    x[0] = X[0];
    x[1] = X[1];
    x[2] = 0;
    switch (b->type) {
    case VL_BC_FIXED:
        break;
    case VL_BC_DISPLACE:
        x[0] += t * b->value[0];
        x[1] += t * b->value[1];
        x[2] += t * b->value[2];
        break;
    case VL_BC_ROTATE: {
        double a = t * b->angle, c = cos(a), s = sin(a);
        x[0] = c * X[0] - s * X[1];
        x[1] = s * X[0] + c * X[1];
        break;
    }
    case VL_BC_STRETCH:
        x[0] = (1 + t * (b->value[0] - 1)) * X[0];
        x[1] = (1 + t * (b->value[1] - 1)) * X[1];
        break;
    case VL_BC_VELOCITY:
        break;
    }
}

/* The curved prescribed edges' F0 (vl_mem_grid_arc_motion) follows the linear part M of each
 * edge's prescribed motion at load factor t: every bc_position is affine in X, so
 * M e_j = x(e_j) - x(0). */
static void arc_motion(struct mem *M, double t)
{
    for (size_t j = 0; j < M->g.n_arcs; j++) {
        const struct vl_bc *b = &M->s->bcs[M->ld.bc_of[M->g.segs[2 * (size_t)M->g.arc_seg[j]]]];
        const double O[2] = {0, 0}, E1[2] = {1, 0}, E2[2] = {0, 1};
        double x0[3], x1[3], x2[3], L[6];
        bc_position(b, O, t, x0);
        bc_position(b, E1, t, x1);
        bc_position(b, E2, t, x2);
        for (int d = 0; d < 3; d++) {
            L[d] = x1[d] - x0[d];
            L[3 + d] = x2[d] - x0[d];
        }
        vl_mem_grid_arc_motion(&M->g, j, L);
    }
    M->ld.arc_t = t;
}

/* Sets the curved edges' motion of M and of every coarser level at the level's own load factor:
 * a level's arcs follow its last mem_apply_bcs, which a level restored from a checkpoint has not
 * had (a coarse level's multigrid correction evaluates its residual before its first). */
void mem_restore_motion(struct mem *M)
{
    for (struct mem *L = M; L != NULL; L = L->sq.child != NULL ? &L->sq.child->m : NULL) {
        if (L->g.n_arcs > 0)
            arc_motion(L, L->st.t);
    }
}

void mem_apply_bcs(struct mem *M, double t)
{
    if (M->g.n_arcs > 0 && !(t == M->ld.arc_t))
        arc_motion(M, t);
    for (size_t i = 0; i < M->N; i++) {
        if (M->ld.bc_of[i] < 0)
            continue;
        if (M->ld.bc_c == NULL) {
            bc_position(&M->s->bcs[M->ld.bc_of[i]], M->g.X + 2 * i, t, M->st.x + 3 * i);
            M->st.v[3 * i] = M->st.v[3 * i + 1] = M->st.v[3 * i + 2] = 0;
            continue;
        }
        for (int d = 0; d < 3; d++) { /* each prescribed component from its own condition */
            const int16_t b = M->ld.bc_c[3 * i + (size_t)d];
            if (b < 0)
                continue;
            double x[3];
            bc_position(&M->s->bcs[b], M->g.X + 2 * i, t, x);
            M->st.x[3 * i + (size_t)d] = x[d];
            M->st.v[3 * i + (size_t)d] = 0;
        }
    }
}

void mem_set_temperature(struct mem *M, double t)
{
    if (M->ld.theta_q == NULL)
        return; /* isothermal: no thermal arrays */
    for (size_t q = 0; q < M->Q; q++)
        M->ld.theta_q[q] = M->ld.theta_start + t * (M->ld.theta_target[q] - M->ld.theta_start);
}

/* Dead nodal loads at full load: tractions per reference length on boundary segments (half to
 * each end) and gravity rho h g on the lumped nodal areas. */
int mem_traction_segment(const struct vl_mem_grid *g, const struct vl_load *L, size_t k,
                         int32_t *a, int32_t *b, double d[2], double *len)
{
    if (g->seg_name != NULL) { /* a mesh of a region: the load's named segment, or all */
        if (!mem_seg_on(g, k, L->segment))
            return 0;
    } else if (L->edge != VL_EDGE_ALL && g->seg_edge[k] != L->edge) {
        return 0;
    }
    *a = g->segs[2 * k];
    *b = g->segs[2 * k + 1];
    d[0] = g->X[2 * *b] - g->X[2 * *a];
    d[1] = g->X[2 * *b + 1] - g->X[2 * *a + 1];
    *len = hypot(d[0], d[1]);
    return 1;
}

double mem_traction_length(const struct mem *M, size_t k, double len)
{
    const struct vl_geometry *geo = &M->s->geom;
    if (geo->shape != VL_SHAPE_REGION || M->g.seg_name == NULL || M->g.seg_name[k] < 0)
        return len;
    const struct vl_segment *seg = &geo->region.seg[M->g.seg_name[k]];
    if (seg->kind != VL_SEGMENT_ARC)
        return len;
    /* the chord of an arc of radius R subtends 2 asin(len / 2R) */
    return 2 * asin(fmin(1.0, len / (2 * seg->radius))) * seg->radius;
}

/* The group of dead loads with this ramp (groups are made by mem_dead_groups()). */
static double *dead_group(struct mem *M, double ramp)
{
    for (int k = 0; k < M->ld.n_dead; k++) {
        if (M->ld.dead_ramp[k] == ramp)
            return M->ld.fdead + (size_t)k * 3 * M->N;
    }
    return NULL;
}

/* Counts the distinct ramps of the scene's tractions and gravity (each a group of dead loads). */
int mem_dead_groups(struct mem *M)
{
    M->ld.n_dead = 0;
    for (int l = 0; l < M->s->n_loads; l++) {
        const struct vl_load *L = &M->s->loads[l];
        if (L->type != VL_LOAD_TRACTION && L->type != VL_LOAD_GRAVITY && L->type != VL_LOAD_POINT)
            continue;
        int seen = 0;
        for (int k = 0; k < M->ld.n_dead; k++)
            seen |= M->ld.dead_ramp[k] == L->ramp;
        if (!seen)
            M->ld.dead_ramp[M->ld.n_dead++] = L->ramp;
    }
    return M->ld.n_dead;
}

void mem_build_dead_loads(struct mem *M)
{
    const struct vl_scene *s = M->s;
    const struct vl_mem_grid *g = &M->g;
    for (int l = 0; l < s->n_loads; l++) {
        const struct vl_load *L = &s->loads[l];
        double *fdead = (L->type == VL_LOAD_TRACTION || L->type == VL_LOAD_GRAVITY ||
                         L->type == VL_LOAD_POINT)
                            ? dead_group(M, L->ramp)
                            : NULL;
        if (L->type == VL_LOAD_TRACTION) {
            for (size_t k = 0; k < g->n_segs; k++) {
                int32_t a, b;
                double dd[2], len;
                if (!mem_traction_segment(g, L, k, &a, &b, dd, &len))
                    continue;
                const double dx = dd[0], dy = dd[1];
                double t[3], w = mem_traction_length(M, k, len);
                if (L->has_normal) {
                    /* outward normal of a segment with the domain on its left */
                    t[0] = L->normal * dy / len;
                    t[1] = -L->normal * dx / len;
                    t[2] = 0;
                } else {
                    memcpy(t, L->vec, sizeof t);
                }
                for (int d = 0; d < 3; d++) {
                    fdead[3 * (size_t)a + (size_t)d] += 0.5 * w * t[d];
                    fdead[3 * (size_t)b + (size_t)d] += 0.5 * w * t[d];
                }
            }
        } else if (L->type == VL_LOAD_GRAVITY) {
            for (size_t i = 0; i < M->N; i++) {
                for (int d = 0; d < 3; d++)
                    fdead[3 * i + (size_t)d] += M->plan.rho_h * g->node_area[i] * L->vec[d];
            }
        } else if (L->type == VL_LOAD_POINT && M->ld.point_node[l] >= 0) {
            for (int d = 0; d < 3; d++) /* a force at one node (velum/conditions.h) */
                fdead[3 * (size_t)M->ld.point_node[l] + (size_t)d] += L->vec[d];
        }
    }
}

/* Residual r = f_int + f_ext at x; zeroes prescribed rows; returns the residual norms. With
 * bound set it also refreshes the stiffness bounds kq (and kg) that update_masses reads; only
 * the evaluation just before a mass update needs them, so the other steps skip their cost. */

/* Work done by the dead loads over a load point: during relaxation they act at their new level. */
double mem_dead_work(const struct mem *M, const double *x_from)
{
    double w = 0;
    const size_t n3 = 3 * M->N;
    for (int g = 0; g < M->ld.n_dead; g++) {
        double m = mem_load_mult(M->st.t, M->ld.dead_ramp[g]);
        for (size_t k = 0; k < n3; k++)
            w += m * M->ld.fdead[(size_t)g * n3 + k] * (M->st.x[k] - x_from[k]);
    }
    return w;
}
