/* SPDX-License-Identifier: MIT */
/* mesh/gmsh.c: a region meshed by the gmsh program (velum/mesh_gmsh.h): the .geo writer, the
 * time-limited subprocess, and the read-back. gmsh runs as its own process group with its
 * output in a log file, so a timeout kills everything it started and a failure can be quoted. */

#include "velum/common.h"
#include "velum/mesh.h"
#include "velum/mesh_gmsh.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define PI 3.14159265358979323846
#define POLL_NS 5000000L /* 5 ms between looks at a running gmsh */

/* ---------------------------------------------------------------- the .geo text */

struct buf {
    char *s;
    size_t n, cap;
    int oom;
};

__attribute__((format(printf, 2, 3))) static void put(struct buf *b, const char *fmt, ...)
{
    if (b->oom)
        return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int w = vsnprintf(b->s + b->n, b->cap - b->n, fmt, ap);
        va_end(ap);
        if (w < 0) {
            b->oom = 1;
            return;
        }
        if ((size_t)w < b->cap - b->n) {
            b->n += (size_t)w;
            return;
        }
        size_t cap = 2 * b->cap + (size_t)w + 256;
        char *s = realloc(b->s, cap);
        if (s == NULL) {
            b->oom = 1;
            return;
        }
        b->s = s;
        b->cap = cap;
    }
}

/* Points that must be nodes of the mesh: the refinement points (r->refine[i] with segment -1,
 * placed exactly: a point on the boundary is a vertex or a break of its segment) and r->points
 * (placed within their snap). A point inside the sheet is embedded in the surface; one outside
 * (a refinement centre in a hole) is only a field's point. */
struct node_pt {
    enum vl_place kind;
    int seg;      /* VERTEX: the segment that starts there; SEGMENT: the one broken there */
    double t;     /* SEGMENT: fraction along it */
    double at[2]; /* where the node lies */
    int id;       /* gmsh point id, 0 until written */
    double patch; /* a refinement point's uniform patch: its half-width, 0 for none */
};

struct nodes {
    int n;
    struct node_pt p[VL_REGION_MAX_REFINE + VL_REGION_MAX_POINTS];
    int of_refine[VL_REGION_MAX_REFINE]; /* index into p, -1 for a segment's refinement */
};

static void nodes_place(const struct vl_region *r, struct nodes *N)
{
    N->n = 0;
    for (int i = 0; i < r->n_refine + r->n_points; i++) {
        int is_ref = i < r->n_refine;
        const double *P = is_ref ? r->refine[i].point : r->points[i - r->n_refine];
        if (is_ref) {
            N->of_refine[i] = -1;
            if (r->refine[i].segment >= 0)
                continue;
            N->of_refine[i] = N->n;
        }
        struct node_pt *q = &N->p[N->n++];
        q->kind = vl_outline_place(r, P, is_ref ? 0.0 : r->point_snap[i - r->n_refine], &q->seg,
                                   &q->t, q->at);
        q->id = 0;
        q->patch = 0.0;
    }
}

/* The node point that coincides with q (one written before it), or NULL. */
static struct node_pt *nodes_same(struct nodes *N, const struct node_pt *q, double tol)
{
    for (struct node_pt *o = N->p; o < q; o++) {
        if (o->kind == q->kind && hypot(o->at[0] - q->at[0], o->at[1] - q->at[1]) <= tol)
            return o;
    }
    return NULL;
}

/* An arc's pieces: quarter turns at most (gmsh's Circle needs less than half a turn). */
static int arc_pieces(const struct vl_segment *s)
{
    int pieces = (int)ceil(fabs(s->sweep) / (0.5 * PI) - 1e-9);
    return pieces < 1 ? 1 : pieces;
}

/* The breaks of segment k: the fractions along it where a piece ends, sorted, with the node
 * point of each (NULL: an arc's quarter-turn break). Returns their count. */
static int seg_breaks(const struct vl_segment *s, int k, struct nodes *N, double tol, double *bt,
                      struct node_pt **bp, int max)
{
    int nb = 0;
    if (s->kind == VL_SEGMENT_ARC) {
        int pieces = arc_pieces(s);
        for (int q = 1; q < pieces; q++) {
            bt[nb] = (double)q / pieces;
            bp[nb++] = NULL;
        }
    }
    double len = vl_segment_length(s);
    for (int i = 0; i < N->n && nb < max; i++) {
        struct node_pt *q = &N->p[i];
        if (q->kind != VL_PLACE_SEGMENT || q->seg != k)
            continue;
        int j = 0;
        while (j < nb && bt[j] * len < q->t * len - tol)
            j++;
        if (j < nb && fabs(bt[j] - q->t) * len <= tol) { /* one break: the first point's */
            if (bp[j] == NULL)
                bp[j] = q;
            continue;
        }
        memmove(bt + j + 1, bt + j, (size_t)(nb - j) * sizeof *bt);
        memmove(bp + j + 1, bp + j, (size_t)(nb - j) * sizeof *bp);
        bt[j] = q->t;
        bp[j] = q;
        nb++;
    }
    return nb;
}

/* Points and curves of segment k; *pt and *cv are the next free ids. The segment's start is
 * point `start`, its end `end` (the next segment's start). Arcs go in pieces of at most a
 * quarter turn, and every segment is broken at the node points on it. Records its curve ids
 * in ids (room for 4 + VL_REGION_MAX_REFINE + VL_REGION_MAX_POINTS). */
static int geo_segment(struct buf *b, const struct vl_region *r, int k, struct nodes *N,
                       int start, int end, int *pt, int *cv, int *ids)
{
    const struct vl_segment *s = &r->seg[k];
    double bt[4 + VL_REGION_MAX_REFINE + VL_REGION_MAX_POINTS];
    struct node_pt *bp[4 + VL_REGION_MAX_REFINE + VL_REGION_MAX_POINTS];
    int nb = seg_breaks(s, k, N, r->tol, bt, bp, (int)(sizeof bt / sizeof bt[0]));
    int centre = 0;
    if (s->kind == VL_SEGMENT_ARC) {
        centre = (*pt)++;
        put(b, "Point(%d) = {%.17g, %.17g, 0};\n", centre, s->center[0], s->center[1]);
    }
    int prev = start;
    for (int q = 0; q <= nb; q++) {
        int next = end;
        if (q < nb) {
            double xy[2];
            if (bp[q] != NULL) {
                xy[0] = bp[q]->at[0];
                xy[1] = bp[q]->at[1];
            } else {
                int pieces = arc_pieces(s);
                int quarter = (int)lround(bt[q] * pieces);
                double a = s->angle0 + s->sweep * quarter / pieces;
                xy[0] = s->center[0] + s->radius * cos(a);
                xy[1] = s->center[1] + s->radius * sin(a);
            }
            next = (*pt)++;
            put(b, "Point(%d) = {%.17g, %.17g, 0};\n", next, xy[0], xy[1]);
            for (int i = 0; i < N->n; i++) { /* every point of this break is this node */
                if (N->p[i].kind == VL_PLACE_SEGMENT && N->p[i].seg == k &&
                    (N->p[i].id == 0) && bp[q] != NULL &&
                    hypot(N->p[i].at[0] - xy[0], N->p[i].at[1] - xy[1]) <= r->tol)
                    N->p[i].id = next;
            }
        }
        if (s->kind == VL_SEGMENT_ARC)
            put(b, "Circle(%d) = {%d, %d, %d};\n", *cv, prev, centre, next);
        else
            put(b, "Line(%d) = {%d, %d};\n", *cv, prev, next);
        ids[q] = (*cv)++;
        prev = next;
    }
    return nb + 1;
}

/* Chain c's points, curves and curve loop; records each segment's curves. */
static void geo_chain(struct buf *b, const struct vl_region *r, int c, struct nodes *N, int *pt,
                      int *cv, int *first_curve, int *n_curves)
{
    int lo = r->chain_first[c], hi = r->chain_first[c + 1];
    int p0 = *pt;
    for (int k = lo; k < hi; k++)
        put(b, "Point(%d) = {%.17g, %.17g, 0};\n", (*pt)++, r->seg[k].from[0], r->seg[k].from[1]);
    for (int i = 0; i < N->n; i++) {
        if (N->p[i].kind == VL_PLACE_VERTEX && N->p[i].seg >= lo && N->p[i].seg < hi)
            N->p[i].id = p0 + (N->p[i].seg - lo);
    }
    int ids[4 + VL_REGION_MAX_REFINE + VL_REGION_MAX_POINTS];
    int loop_first = *cv;
    for (int k = lo; k < hi; k++) {
        int start = p0 + (k - lo);
        int end = k + 1 < hi ? start + 1 : p0;
        first_curve[k] = *cv;
        n_curves[k] = geo_segment(b, r, k, N, start, end, pt, cv, ids);
    }
    put(b, "Curve Loop(%d) = {", c + 1);
    for (int q = loop_first; q < *cv; q++)
        put(b, "%s%d", q > loop_first ? ", " : "", q);
    put(b, "};\n");
}

/* ---------------------------------------------------------------- uniform patches */

/* Does a patch of half-width w about node point q fit: its square (reach w sqrt 2) at least one
 * cell of size h from every segment, from every other node point and from every patch placed
 * before it? (A point at q's place is q's node: it lies at the patch's centre.) */
static int patch_fits(const struct vl_region *r, const struct nodes *N, const struct node_pt *q,
                      double w, double h)
{
    double reach = w * sqrt(2.0);
    for (int k = 0; k < r->n_segments; k++) {
        if (vl_outline_distance(r, k, q->at[0], q->at[1]) < reach + h)
            return 0;
    }
    for (const struct node_pt *o = N->p; o < N->p + N->n; o++) {
        double d = hypot(o->at[0] - q->at[0], o->at[1] - q->at[1]);
        if (o == q || o->kind != VL_PLACE_INSIDE || d <= r->tol)
            continue;
        if (d < reach + o->patch * sqrt(2.0) + h)
            return 0;
    }
    return 1;
}

/* The refinement points inside the sheet that get a patch: in quadrangle mode, each that fits
 * (patch_fits), the first of several at one place. */
static void patches_choose(const struct vl_region *r, const struct vl_gmsh_opts *o, struct nodes *N)
{
    if (!o->quads)
        return;
    for (int i = 0; i < r->n_refine; i++) {
        if (N->of_refine[i] < 0)
            continue;
        struct node_pt *q = &N->p[N->of_refine[i]];
        if (q->kind != VL_PLACE_INSIDE || nodes_same(N, q, r->tol) != NULL)
            continue;
        double w = 0.5 * r->refine[i].size;
        if (patch_fits(r, N, q, w, r->refine[i].size))
            q->patch = w;
    }
}

/* The patch about q: four squares of side q->patch meeting at q (a gmsh point, so q is exactly
 * a node), each a transfinite quadrangle, surfaces *surf onwards; the curve loop of its rim
 * (*loop) is a hole of the sheet's surface 1. Splitting keeps every level's cells around q one
 * uniform grid, which a point of gmsh's own mesh is not (docs/membrane.md, "Meshes"). */
static int geo_patch(struct buf *b, struct node_pt *q, int *pt, int *cv, int *loop, int *surf)
{
    static const int dx[8] = {1, 1, 0, -1, -1, -1, 0, 1}, dy[8] = {0, 1, 1, 1, 0, -1, -1, -1};
    double w = q->patch;
    q->id = (*pt)++;
    put(b, "Point(%d) = {%.17g, %.17g, 0};\n", q->id, q->at[0], q->at[1]);
    int p0 = *pt, rim = *cv, spoke = *cv + 8;
    for (int j = 0; j < 8; j++)
        put(b, "Point(%d) = {%.17g, %.17g, 0};\n", p0 + j, q->at[0] + w * dx[j], q->at[1] + w * dy[j]);
    for (int j = 0; j < 8; j++)
        put(b, "Line(%d) = {%d, %d};\n", rim + j, p0 + j, p0 + (j + 1) % 8);
    for (int k = 0; k < 4; k++)
        put(b, "Line(%d) = {%d, %d};\n", spoke + k, q->id, p0 + 2 * k);
    *pt += 8;
    *cv += 12;
    put(b, "Transfinite Curve{%d:%d} = 2;\n", rim, spoke + 3);
    for (int k = 0; k < 4; k++) {
        put(b, "Curve Loop(%d) = {%d, %d, %d, %d};\n", *loop, spoke + k, rim + 2 * k,
            rim + 2 * k + 1, -(spoke + (k + 1) % 4));
        put(b, "Plane Surface(%d) = {%d};\nTransfinite Surface{%d};\nRecombine Surface{%d};\n",
            *surf, *loop, *surf, *surf);
        (*loop)++;
        (*surf)++;
    }
    put(b, "Curve Loop(%d) = {%d:%d};\n", *loop, rim, rim + 7);
    return (*loop)++;
}

/* Node point q inside the sheet (or outside, for a field only) as a point of its own, unless
 * one before it lies there; *fresh says whether it is new (then the caller embeds it). */
static int geo_free_point(struct buf *b, struct nodes *N, struct node_pt *q, double tol, int *pt,
                          int *fresh)
{
    struct node_pt *o = nodes_same(N, q, tol);
    *fresh = !(o != NULL && o->id > 0);
    if (!*fresh)
        return q->id = o->id;
    q->id = (*pt)++;
    put(b, "Point(%d) = {%.17g, %.17g, 0};\n", q->id, q->at[0], q->at[1]);
    return q->id;
}

/* A point inside is a node of the mesh (and of every mesh split from it). */
static void geo_embed(struct buf *b, const struct node_pt *q, int fresh)
{
    if (fresh && q->kind == VL_PLACE_INSIDE)
        put(b, "Point{%d} In Surface{1};\n", q->id);
}

static void geo_fields(struct buf *b, const struct vl_region *r, const struct vl_gmsh_opts *o,
                       const int *first_curve, const int *n_curves, struct nodes *N, int *pt)
{
    if (r->n_refine == 0)
        return;
    for (int i = 0; i < r->n_refine; i++) {
        const struct vl_refine *f = &r->refine[i];
        put(b, "Field[%d] = Distance;\n", 2 * i + 1);
        if (f->segment >= 0) {
            put(b, "Field[%d].CurvesList = {", 2 * i + 1);
            for (int q = 0; q < n_curves[f->segment]; q++)
                put(b, "%s%d", q ? ", " : "", first_curve[f->segment] + q);
            put(b, "};\n");
        } else {
            struct node_pt *q = &N->p[N->of_refine[i]];
            int fresh = 0;
            int id = q->id > 0 ? q->id : geo_free_point(b, N, q, r->tol, pt, &fresh);
            put(b, "Field[%d].PointsList = {%d};\n", 2 * i + 1, id);
            geo_embed(b, q, fresh);
        }
        put(b, "Field[%d].NumPointsPerCurve = 100;\n", 2 * i + 1);
        /* the size holds within distance, then grows linearly to the target over o->grow (by
         * default 4 target sizes) */
        put(b, "Field[%d] = Threshold;\nField[%d].InField = %d;\n", 2 * i + 2, 2 * i + 2, 2 * i + 1);
        put(b, "Field[%d].SizeMin = %.17g;\nField[%d].SizeMax = %.17g;\n", 2 * i + 2, f->size,
            2 * i + 2, o->size);
        put(b, "Field[%d].DistMin = %.17g;\nField[%d].DistMax = %.17g;\n", 2 * i + 2,
            f->distance, 2 * i + 2, f->distance + (o->grow > 0 ? o->grow : 4.0 * o->size));
    }
    put(b, "Field[%d] = Min;\nField[%d].FieldsList = {", 2 * r->n_refine + 1, 2 * r->n_refine + 1);
    for (int i = 0; i < r->n_refine; i++)
        put(b, "%s%d", i ? ", " : "", 2 * i + 2);
    put(b, "};\nBackground Field = %d;\n", 2 * r->n_refine + 1);
}

/* Does any refinement's field reach arc k (ask for less than o->size somewhere on it)? A
 * refinement's size holds within its distance and grows to o->size over o->grow beyond it; the
 * arc is sampled at a quarter of o->size against a refined segment, exactly against a point. */
static int arc_refined(const struct vl_region *r, const struct vl_gmsh_opts *o, int k)
{
    const struct vl_segment *s = &r->seg[k];
    double grow = o->grow > 0 ? o->grow : 4.0 * o->size;
    int samples = 2 + (int)ceil(vl_segment_length(s) / (0.25 * o->size));
    for (int i = 0; i < r->n_refine; i++) {
        const struct vl_refine *f = &r->refine[i];
        double reach = f->distance + grow;
        if (f->segment == k)
            return 1;
        if (f->segment < 0) {
            if (vl_outline_distance(r, k, f->point[0], f->point[1]) < reach)
                return 1;
            continue;
        }
        for (int j = 0; j < samples; j++) {
            double a = s->angle0 + s->sweep * j / (samples - 1);
            double x = s->center[0] + s->radius * cos(a), y = s->center[1] + s->radius * sin(a);
            if (vl_outline_distance(r, f->segment, x, y) < reach)
                return 1;
        }
    }
    return 0;
}

/* Segment counts of the arcs that no refinement reaches (the size is o->size all along them):
 * Transfinite Curve with the nearest whole number of cells to each piece's length over the
 * size. gmsh's own count rounds up, and up again to an even number next to its recombination,
 * so a quarter turn of 4.1 sizes got 6 cells: a rim up to half finer than the sheet beside it,
 * whose band of transition cells cost the Lame annulus's wrinkle radius up to 5x per node
 * (docs/accuracy.md, "Region cells and arc loads"). A refined arc keeps gmsh's count (its extra
 * cells are where resolution was asked for: Kirsch's hole loses accuracy with the nearest
 * count), and so does an arc broken at node points. */
static void geo_arc_counts(struct buf *b, const struct vl_region *r, const struct vl_gmsh_opts *o,
                           const int *first_curve, const int *n_curves)
{
    for (int k = 0; k < r->n_segments; k++) {
        const struct vl_segment *s = &r->seg[k];
        int pieces = arc_pieces(s);
        if (s->kind != VL_SEGMENT_ARC || n_curves[k] != pieces || arc_refined(r, o, k))
            continue;
        /* at least one cell per eighth of a turn, as gmsh gives: with a quarter turn on one
         * chord a split's new node moves by 0.29 R onto the arc and can invert its cells */
        long n = lround(vl_segment_length(s) / pieces / o->size);
        long n_min = (long)ceil(fabs(s->sweep) / pieces / (0.25 * PI) - 1e-9);
        if (n < n_min)
            n = n_min;
        put(b, "Transfinite Curve{");
        for (int q = 0; q < pieces; q++)
            put(b, "%s%d", q ? ", " : "", first_curve[k] + q);
        put(b, "} = %ld;\n", n + 1);
    }
}

char *vl_gmsh_geo(const struct vl_region *r, const struct vl_gmsh_opts *o)
{
    struct buf b = {0};
    int first_curve[VL_REGION_MAX_SEGMENTS], n_curves[VL_REGION_MAX_SEGMENTS];
    int pt = 1, cv = 1;
    struct nodes *N = malloc(sizeof *N);
    if (N == NULL)
        return NULL;
    nodes_place(r, N);
    put(&b, "// a Velum region (docs/job-spec.md, \"Regions\"), written for gmsh\n");
    for (int c = 0; c < r->n_chains; c++)
        geo_chain(&b, r, c, N, &pt, &cv, first_curve, n_curves);
    patches_choose(r, o, N);
    int loop = r->n_chains + 1, surf = 2, rims[VL_REGION_MAX_REFINE], n_rims = 0;
    for (int i = 0; i < N->n; i++) {
        if (N->p[i].patch > 0.0)
            rims[n_rims++] = geo_patch(&b, &N->p[i], &pt, &cv, &loop, &surf);
    }
    put(&b, "Plane Surface(1) = {");
    for (int c = 0; c < r->n_chains; c++)
        put(&b, "%s%d", c ? ", " : "", c + 1);
    for (int k = 0; k < n_rims; k++)
        put(&b, ", %d", rims[k]);
    put(&b, "};\n");
    for (int k = 0; k < r->n_segments; k++) {
        put(&b, "Physical Curve(\"%s\", %d) = {", r->seg[k].name, k + 1);
        for (int q = 0; q < n_curves[k]; q++)
            put(&b, "%s%d", q ? ", " : "", first_curve[k] + q);
        put(&b, "};\n");
    }
    put(&b, "Physical Surface(\"sheet\", %d) = {1", r->n_segments + 1);
    for (int k = 2; k < surf; k++)
        put(&b, ", %d", k);
    put(&b, "};\n");
    geo_fields(&b, r, o, first_curve, n_curves, N, &pt);
    if (o->quads)
        geo_arc_counts(&b, r, o, first_curve, n_curves);
    for (int i = 0; i < N->n; i++) { /* the conditions' points inside the sheet */
        int fresh = 0;
        if (N->p[i].kind == VL_PLACE_INSIDE && N->p[i].id == 0) {
            geo_free_point(&b, N, &N->p[i], r->tol, &pt, &fresh);
            geo_embed(&b, &N->p[i], fresh);
        }
    }
    free(N);
    put(&b, "Mesh.MeshSizeMax = %.17g;\nMesh.MeshSizeMin = 0;\n", o->size);
    put(&b, "Mesh.MeshSizeFromPoints = 0;\nMesh.MeshSizeFromCurvature = 0;\n");
    put(&b, "Mesh.MeshSizeExtendFromBoundary = %d;\n", r->n_refine > 0 ? 0 : 1);
    /* quadrangles: Frontal-Delaunay triangles recombined (Blossom). gmsh's own quad-frontal
     * algorithm (Mesh.Algorithm = 8) crashes on a plate with a hole in Debian's gmsh 4.8.4. */
    if (o->quads)
        put(&b, "Mesh.Algorithm = 6;\nMesh.RecombinationAlgorithm = 1;\nMesh.RecombineAll = 1;\n");
    /* all quadrangles: gmsh splits every cell (quads in four, triangles in three) and puts the
     * new boundary nodes on the curves, so the cells are about half o->size */
    if (o->subdivide)
        put(&b, "Mesh.SubdivisionAlgorithm = 1;\n");
    put(&b, "Mesh.MshFileVersion = 4.1;\nMesh.Binary = %d;\nGeneral.NumThreads = 1;\n",
        o->binary ? 1 : 0);
    if (b.oom) {
        free(b.s);
        return NULL;
    }
    return b.s;
}

/* ---------------------------------------------------------------- the subprocess */

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* The first line of the log that says "Error" (gmsh's cause; its summary box follows), or its
 * last line, into out. */
static void log_tail(const char *path, char *out, size_t len)
{
    out[0] = '\0';
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return;
    char line[512];
    char last[512] = "";
    while (fgets(line, sizeof line, f) != NULL) {
        line[strcspn(line, "\r\n")] = '\0';
        if (out[0] == '\0' && strstr(line, "Error") != NULL)
            snprintf(out, len, "%s", line);
        if (line[0] != '\0')
            snprintf(last, sizeof last, "%s", line);
    }
    fclose(f);
    if (out[0] == '\0')
        snprintf(out, len, "%s", last);
}

static pid_t spawn(const char *program, const char *geo, const char *msh, const char *log)
{
    pid_t pid = fork();
    if (pid != 0)
        return pid;
    /* the child: its own process group (a timeout kills all of it), output to the log */
    setpgid(0, 0);
    int fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
        dup2(fd, 1);
        dup2(fd, 2);
        close(fd);
    }
    int null = open("/dev/null", O_RDONLY);
    if (null >= 0) {
        dup2(null, 0);
        close(null);
    }
    char *argv[] = {(char *)program, (char *)geo, "-2", "-format", "msh41", "-o", (char *)msh,
                    "-nt", "1", NULL};
    execvp(program, argv);
    _exit(127);
}

int vl_gmsh_run(const struct vl_gmsh_opts *o, const char *geo, const char *msh,
                struct vl_error *err)
{
    const char *program = o->program != NULL ? o->program : "gmsh";
    char log[4096];
    if (snprintf(log, sizeof log, "%s/gmsh.log", o->dir) >= (int)sizeof log)
        return VL_FAIL(err, VL_EIO, "folder name too long: %s", o->dir);
    unlink(msh);
    double t0 = now();
    pid_t pid = spawn(program, geo, msh, log);
    if (pid < 0)
        return VL_FAIL(err, VL_EIO, "cannot start %s: %s", program, strerror(errno));
    int status = 0;
    for (;;) {
        pid_t w = waitpid(pid, &status, WNOHANG);
        if (w == pid)
            break;
        if (w < 0 && errno != EINTR)
            return VL_FAIL(err, VL_EIO, "waiting for %s: %s", program, strerror(errno));
        if (now() - t0 > o->timeout) {
            kill(-pid, SIGKILL);
            kill(pid, SIGKILL);
            while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
            }
            return VL_FAIL(err, VL_EIO, "%s did not finish meshing within %g s (killed); a "
                                        "larger cell size or a longer limit may do", program,
                           o->timeout);
        }
        struct timespec d = {0, POLL_NS};
        nanosleep(&d, NULL);
    }
    char why[512];
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
        return VL_FAIL(err, VL_EIO, "cannot run %s (is gmsh installed and on the PATH?)", program);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || access(msh, R_OK) != 0) {
        log_tail(log, why, sizeof why);
        if (WIFSIGNALED(status))
            return VL_FAIL(err, VL_EIO, "%s was killed by signal %d: %s", program,
                           WTERMSIG(status), why);
        return VL_FAIL(err, VL_EIO, "%s failed (exit %d): %s", program,
                       WIFEXITED(status) ? WEXITSTATUS(status) : -1, why);
    }
    return VL_OK;
}

int vl_gmsh_mesh_region(const struct vl_region *r, const struct vl_gmsh_opts *o,
                        struct vl_mesh *m, struct vl_error *err)
{
    int rc = VL_OK;
    char *text = NULL;
    FILE *f = NULL;
    char geo[4096], msh[4096];
    memset(m, 0, sizeof *m);
    if (!(o->size > 0.0) || !(o->timeout > 0.0))
        VL_FAIL_GOTO(err, VL_ESPEC, "meshing needs a cell size and a time limit above 0");
    if (snprintf(geo, sizeof geo, "%s/region.geo", o->dir) >= (int)sizeof geo ||
        snprintf(msh, sizeof msh, "%s/region.msh", o->dir) >= (int)sizeof msh)
        VL_FAIL_GOTO(err, VL_EIO, "folder name too long: %s", o->dir);
    text = vl_gmsh_geo(r, o);
    if (text == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory for the .geo");
    f = fopen(geo, "w");
    if (f == NULL)
        VL_FAIL_GOTO(err, VL_EIO, "cannot write %s: %s", geo, strerror(errno));
    size_t len = strlen(text);
    int bad = fwrite(text, 1, len, f) != len;
    bad |= fclose(f) != 0;
    f = NULL;
    if (bad)
        VL_FAIL_GOTO(err, VL_EIO, "cannot write %s", geo);
    VL_CHECK(vl_gmsh_run(o, geo, msh, err));
    VL_CHECK(vl_mesh_read_msh_file(msh, o->max_nodes, m, err));
    VL_CHECK(vl_mesh_check(m, err));
cleanup:
    if (f != NULL)
        fclose(f);
    free(text);
    if (rc != VL_OK)
        vl_mesh_free(m);
    return rc;
}
