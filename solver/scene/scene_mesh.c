/* SPDX-License-Identifier: MIT */
/* scene/scene_mesh.c: the `mesh` shape of a job spec (docs/job-spec.md, "Imported meshes"): a
 * gmsh .msh 4.1 file read from one of four places (a file next to the spec, inline text,
 * inline base64, a stored upload named by its SHA-256), checked to be one sheet, and the names
 * of its physical curve groups tied to the spec's conditions and loads. Every refusal is a
 * problem at the JSON Pointer of what is wrong. */

#include "scene_mesh.h"
#include "scene_edges.h"

#include "velum/mesh_shape.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PATH_LEN 4096

/* ---------------------------------------------------------------- the bytes */

static int b64_value(unsigned char c)
{
    if (c >= 'A' && c <= 'Z')
        return c - 'A';
    if (c >= 'a' && c <= 'z')
        return c - 'a' + 26;
    if (c >= '0' && c <= '9')
        return c - '0' + 52;
    if (c == '+')
        return 62;
    if (c == '/')
        return 63;
    return -1;
}

/* Standard base64 (RFC 4648 section 4, padding optional, line breaks and spaces skipped) into
 * out (at least 3 * len / 4 + 3 bytes). Returns the bytes written, or -1 at the first character
 * outside the alphabet (*bad is its offset). */
static long b64_decode(const char *in, size_t len, unsigned char *out, size_t *bad)
{
    size_t o = 0;
    unsigned acc = 0;
    int bits = 0;
    int pad = 0;
    for (size_t i = 0; i < len; i++) {
        unsigned char c = (unsigned char)in[i];
        if (c == '\n' || c == '\r' || c == ' ' || c == '\t')
            continue;
        if (c == '=' && pad < 2) {
            pad++;
            continue;
        }
        int v = b64_value(c);
        if (v < 0 || pad > 0) {
            *bad = i;
            return -1;
        }
        acc = (acc << 6) | (unsigned)v;
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out[o++] = (unsigned char)(acc >> bits);
            acc &= (1u << bits) - 1u;
        }
    }
    return (long)o;
}

/* Reads at most max bytes of path into a new buffer. 0, or -1 with errno (EFBIG: too large). */
static int read_limited(const char *path, size_t max, char **buf, size_t *len)
{
    *buf = NULL;
    *len = 0;
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return -1;
    size_t cap = 65536;
    char *b = malloc(cap);
    int rc = b == NULL ? -1 : 0;
    size_t n = 0;
    while (rc == 0) {
        if (n == cap) {
            char *nb = cap > max ? NULL : realloc(b, 2 * cap);
            if (nb == NULL) {
                errno = cap > max ? EFBIG : ENOMEM;
                rc = -1;
                break;
            }
            b = nb;
            cap *= 2;
        }
        size_t got = fread(b + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
    }
    if (rc == 0 && ferror(f)) {
        errno = EIO;
        rc = -1;
    }
    if (rc == 0 && n > max) {
        errno = EFBIG;
        rc = -1;
    }
    fclose(f);
    if (rc != 0) {
        int e = errno;
        free(b);
        errno = e;
        return -1;
    }
    *buf = b;
    *len = n;
    return 0;
}

/* The mesh's bytes from the spec's geometry.mesh object: *buf is borrowed from the spec
 * (inline text) or malloc'd (*owned). A problem at *ptr when they cannot be had. */
static int mesh_bytes(const json_t *mo, const struct vl_mesh_source *src, const char **ptr,
                      const char **buf, size_t *len, char **owned, struct vl_problems *p)
{
    size_t max = src != NULL && src->max_bytes > 0 ? src->max_bytes : VL_MESH_MAX_BYTES;
    const json_t *v;
    *owned = NULL;
    if ((v = json_object_get(mo, "msh")) != NULL) {
        *ptr = "/geometry/mesh/msh";
        *buf = json_string_value(v);
        *len = json_string_length(v);
        return 0;
    }
    if ((v = json_object_get(mo, "msh_base64")) != NULL) {
        *ptr = "/geometry/mesh/msh_base64";
        size_t n = json_string_length(v), bad = 0;
        unsigned char *out = malloc(n / 4 * 3 + 4);
        if (out == NULL)
            return -1;
        long m = b64_decode(json_string_value(v), n, out, &bad);
        if (m < 0) {
            free(out);
            vl_problems_add(p, *ptr, "is not base64: character %zu is outside its alphabet", bad);
            return 1;
        }
        *owned = (char *)out;
        *buf = *owned;
        *len = (size_t)m;
        return 0;
    }
    char path[PATH_LEN];
    const char *name;
    int w;
    if ((name = json_string_value(json_object_get(mo, "sha256"))) != NULL) {
        *ptr = "/geometry/mesh/sha256";
        if (src == NULL || src->store == NULL) {
            vl_problems_add(p, *ptr, "meshes named by sha256 are read from a service's mesh "
                                     "store (PUT /v1/meshes/{sha256}) or, for velum-solve, "
                                     "from meshes/<sha256>.msh beside the spec; none is here");
            return 1;
        }
        w = snprintf(path, sizeof path, "%s/%s.msh", src->store, name);
    } else {
        name = json_string_value(json_object_get(mo, "file"));
        *ptr = "/geometry/mesh/file";
        if (src == NULL || src->dir == NULL) {
            vl_problems_add(p, *ptr, "a service reads no files of its clients: upload the mesh "
                                     "(PUT /v1/meshes/{sha256}) and name its sha256, or put it "
                                     "inline (msh, msh_base64)");
            return 1;
        }
        w = name[0] == '/' ? snprintf(path, sizeof path, "%s", name)
                           : snprintf(path, sizeof path, "%s/%s", src->dir, name);
    }
    if (w < 0 || (size_t)w >= sizeof path) {
        vl_problems_add(p, *ptr, "the path is longer than %d bytes", PATH_LEN - 1);
        return 1;
    }
    if (read_limited(path, max, owned, len) != 0) {
        int e = errno;
        if (e == ENOMEM)
            return -1;
        if (e == ENOENT && strcmp(*ptr, "/geometry/mesh/sha256") == 0)
            vl_problems_add(p, *ptr, "no mesh with this sha256 has been uploaded "
                                     "(PUT /v1/meshes/%s)", name);
        else if (e == EFBIG)
            vl_problems_add(p, *ptr, "the mesh file is over the limit of %zu bytes", max);
        else
            vl_problems_add(p, *ptr, "cannot read %s: %s", name, strerror(e));
        return 1;
    }
    *buf = *owned;
    return 0;
}

/* Exactly one source, and a sha256 that is one: a problem otherwise. */
static int source_ok(const json_t *mo, struct vl_problems *p)
{
    static const char *const keys[] = {"file", "msh", "msh_base64", "sha256"};
    int n = 0;
    for (int k = 0; k < 4; k++)
        n += json_object_get(mo, keys[k]) != NULL;
    if (n != 1) {
        vl_problems_add(p, "/geometry/mesh", "give exactly one of file, msh, msh_base64 and "
                                             "sha256 (%d given)", n);
        return 0;
    }
    const char *h = json_string_value(json_object_get(mo, "sha256"));
    for (size_t i = 0; h != NULL && h[i] != '\0'; i++) {
        if (!((h[i] >= '0' && h[i] <= '9') || (h[i] >= 'a' && h[i] <= 'f'))) {
            vl_problems_add(p, "/geometry/mesh/sha256", "is not a SHA-256 in lowercase hex "
                                                        "(64 of 0-9, a-f)");
            return 0;
        }
    }
    return 1;
}

/* ---------------------------------------------------------------- loading */

int vl_scene_mesh_load(struct vl_scene *s, const struct vl_mesh_source *src,
                       struct vl_problems *p, struct vl_error *err)
{
    int rc = VL_OK;
    const json_t *mo = json_object_get(json_object_get(s->spec, "geometry"), "mesh");
    const char *ptr = "/geometry/mesh";
    const char *buf = NULL;
    size_t len = 0;
    char *owned = NULL;
    struct vl_mesh m;
    struct vl_error merr = {0};
    memset(&m, 0, sizeof m);
    if (!source_ok(mo, p))
        goto cleanup;
    int got = mesh_bytes(mo, src, &ptr, &buf, &len, &owned, p);
    if (got < 0)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory while reading the mesh");
    if (got > 0)
        goto cleanup;
    int mrc = vl_mesh_read_msh(buf, len, (size_t)VL_MAX_NODES, &m, &merr);
    if (mrc == VL_OK)
        mrc = vl_mesh_check(&m, &merr);
    if (mrc == VL_ENOMEM)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory while reading the mesh");
    if (mrc != VL_OK) {
        vl_problems_add(p, ptr, "%s", merr.msg);
        goto cleanup;
    }
    s->geom.mesh = vl_calloc(1, sizeof *s->geom.mesh);
    if (s->geom.mesh == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory");
    VL_CHECK(vl_mesh_shape_build(&m, s->geom.mesh, err));
cleanup:
    vl_mesh_free(&m);
    free(owned);
    return rc;
}

void vl_scene_mesh_free(struct vl_scene *s)
{
    vl_mesh_shape_free(s->geom.mesh);
    free(s->geom.mesh);
    s->geom.mesh = NULL;
}

/* ---------------------------------------------------------------- names */

static const char *group_name(const struct vl_mesh_shape *M, int k)
{
    return k > 0 ? M->m.group_name[k - 1] : "all";
}

static const char *nth_group(const void *ctx, int k)
{
    return ((const struct vl_mesh_shape *)ctx)->m.group_name[k];
}

void vl_scene_mesh_check(struct vl_scene *s, struct vl_problems *p)
{
    const struct vl_mesh_shape *M = s->geom.mesh;
    if (M == NULL)
        return; /* the mesh itself had a problem */
    const struct vl_edge_names E = {.ctx = M, .n = M->m.n_groups, .name = nth_group,
                                    .missing = "the mesh has no physical curve group named",
                                    .listed = "its groups", .same_says_is = 1};
    vl_edges_check(s, &E, p);
}

const char *vl_scene_mesh_bc_name(const struct vl_scene *s, int b)
{
    return group_name(s->geom.mesh, s->bcs[b].segment);
}

double vl_scene_mesh_cell_side(const struct vl_scene *s)
{
    const struct vl_mesh_shape *M = s->geom.mesh;
    if (M == NULL)
        return 0.0;
    double cells = (double)vl_mesh_level0_cells(&M->m) * pow(4.0, s->geom.splits);
    return cells > 0 ? sqrt(M->area / cells) : 0.0;
}

double vl_scene_mesh_bytes(const struct vl_scene *s)
{
    const struct vl_mesh_shape *M = s->geom.mesh;
    if (M == NULL)
        return 0.0;
    /* nodes 16, cells 16, boundary and group lines 8 + 4 each, buckets 4 per entry */
    return 16.0 * (double)M->m.n_nodes + 16.0 * (double)M->m.n_cells +
           12.0 * (double)(M->n_bnd + M->m.n_edges) * 3.0;
}

int vl_scene_mesh_group_part(const struct vl_scene *s, int g, double *length)
{
    const struct vl_mesh_shape *M = s->geom.mesh;
    if (M == NULL || g < 0 || g >= M->m.n_groups)
        return -1;
    *length = M->group_length[g];
    return M->group_chain[g] ? 1 : 0;
}

double vl_scene_mesh_parameter(const struct vl_scene *s, int g, const double X[2])
{
    return s->geom.mesh != NULL ? vl_mesh_shape_parameter(s->geom.mesh, g, X[0], X[1]) : NAN;
}
