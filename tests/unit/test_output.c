/* SPDX-License-Identifier: MIT */
/* test_output.c: unit tests of the output module (result.h5, result.xdmf, report.json, log.txt).
 *
 * Every file is written for real into a fresh folder under /tmp and read back with the HDF5 C
 * API, jansson or plain read(2). Values are compared exactly: the writer stores the caller's
 * doubles and integers bit for bit (same IEEE little-endian layout), so any difference is a bug.
 *
 * Failure paths are real too: an unwritable folder (as an unprivileged user when run as root),
 * and a full disk simulated with RLIMIT_FSIZE in a forked child (writes past the limit fail with
 * EFBIG exactly as they fail with ENOSPC on a full disk).
 *
 * `test_output --write-sample DIR` writes a membrane and a peridynamic sample result into
 * DIR/membrane and DIR/peri for tests/verification/test_output_h5.py (h5py, h5dump, xmllint). */

#include "velum/common.h"
#include "velum/output.h"
#include "velum/output_extra.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "unit.h"

/* ---- folders ------------------------------------------------------------------------------- */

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
    snprintf(out, cap, "/tmp/velum-test-output-XXXXXX");
    if (mkdtemp(out) == NULL) {
        perror("mkdtemp");
        exit(2);
    }
}

static int exists(const char *dir, const char *name)
{
    char p[VL_OUT_PATH_MAX];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    struct stat st;
    return stat(p, &st) == 0;
}

/* Entries of dir whose name starts with '.' (other than . and ..): leftover temporaries. */
static int hidden_entries(const char *dir)
{
    int n = 0;
    DIR *d = opendir(dir);
    if (d == NULL)
        return -1;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.' && strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) {
            fprintf(stderr, "  leftover: %s/%s\n", dir, e->d_name);
            n++;
        }
    }
    closedir(d);
    return n;
}

static char *read_text(const char *dir, const char *name, size_t *len)
{
    char p[VL_OUT_PATH_MAX];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "rb");
    if (f == NULL)
        return NULL;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    for (;;) {
        size_t r = fread(buf + n, 1, cap - n, f);
        n += r;
        if (n < cap)
            break;
        cap *= 2;
        buf = realloc(buf, cap + 1);
    }
    fclose(f);
    buf[n] = '\0';
    if (len != NULL)
        *len = n;
    return buf;
}

/* ---- the sample result --------------------------------------------------------------------- */

#define NX 3
#define NY 2
#define NN ((NX + 1) * (NY + 1)) /* 12 nodes */
#define NM (NX * NY)             /* 6 cells */
#define NF 3                     /* frames */
#define NH 5                     /* history rows */
#define SPEC_TEXT "{\"name\": \"sheet \xc3\xa9t\xc3\xa9 \xe2\x9c\x93\", \"model\": \"membrane\"}"

struct sample {
    double ref[NN][2];
    int32_t cells[NM][4];
    double times[NF];
    double pos[NF][NN][3];
    double disp[NF][NN][3];
    int8_t state[NF][NM];
    double tension[NF][NM][2];
    double temperature[NN];
    struct vl_history_row hist[NH];
};

static void sample_fill(struct sample *s)
{
    for (int j = 0; j <= NY; j++)
        for (int i = 0; i <= NX; i++) {
            int n = j * (NX + 1) + i;
            s->ref[n][0] = 0.5 * i;
            s->ref[n][1] = 0.25 * j;
            s->temperature[n] = 293.15 + 0.1 * n;
        }
    for (int j = 0; j < NY; j++)
        for (int i = 0; i < NX; i++) {
            int m = j * NX + i, n0 = j * (NX + 1) + i;
            s->cells[m][0] = n0;
            s->cells[m][1] = n0 + 1;
            s->cells[m][2] = n0 + NX + 2;
            s->cells[m][3] = n0 + NX + 1;
        }
    for (int k = 0; k < NF; k++) {
        s->times[k] = 0.5 * k;
        for (int n = 0; n < NN; n++) {
            double u[3] = {1e-3 * k * n, -2e-3 * k, 1.0 / 3.0 * k * (n % 4)};
            for (int c = 0; c < 3; c++) {
                s->disp[k][n][c] = u[c];
                s->pos[k][n][c] = (c < 2 ? s->ref[n][c] : 0.0) + u[c];
            }
        }
        for (int m = 0; m < NM; m++) {
            s->state[k][m] = (int8_t)((k + m) % 3);
            s->tension[k][m][0] = 1000.0 + 10.0 * k + m + 0.1;
            s->tension[k][m][1] = s->state[k][m] == 0 ? 500.0 + m : 0.0;
        }
    }
    for (int r = 0; r < NH; r++) {
        s->hist[r] = (struct vl_history_row){.step = 100.0 * r,
                                             .time = 1e-4 * r,
                                             .wall_seconds = 0.01 * r + 1e-9,
                                             .residual = pow(10.0, -r),
                                             .kinetic_energy = 0.5 / (r + 1),
                                             .strain_energy = 2.0 + r,
                                             .external_work = 2.5 + r,
                                             .dt = 1e-6 * (r + 1)};
    }
}

static const struct vl_xdmf_field membrane_fields[] = {
    {"displacement", "/fields/displacement", VL_XDMF_NODE, 3, VL_F64, 1},
    {"state", "/fields/state", VL_XDMF_CELL, 1, VL_I8, 1},
    {"tension", "/fields/tension", VL_XDMF_CELL, 2, VL_F64, 1},
    {"temperature", "/fields/temperature", VL_XDMF_NODE, 1, VL_F64, 0},
};

/* Writes the membrane sample (every kind of dataset) into dir and publishes it. */
static int write_membrane(const char *dir, const struct sample *s, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_h5 *h = NULL;
    size_t d_ref[2] = {NN, 2}, d_cells[2] = {NM, 4}, d_f[1] = {NF}, d_n[1] = {NN};
    size_t d_vec[2] = {NN, 3}, d_cell[1] = {NM}, d_ten[2] = {NM, 2};

    VL_CHECK(vl_h5_open(dir, &h, err));
    VL_CHECK(vl_h5_attr_string(h, "format", "velum-result", err));
    VL_CHECK(vl_h5_attr_int(h, "format_version", 1, err));
    VL_CHECK(vl_h5_attr_string(h, "model", "membrane", err));
    VL_CHECK(vl_h5_attr_string(h, "job_id", "job-0001", err));
    VL_CHECK(vl_h5_attr_string(h, "spec", SPEC_TEXT, err));
    VL_CHECK(vl_h5_attr_string(h, "velum_version", VL_VERSION, err));
    VL_CHECK(vl_h5_write(h, "/mesh/reference", VL_F64, 2, d_ref, s->ref, err));
    VL_CHECK(vl_h5_write(h, "/mesh/cells", VL_I32, 2, d_cells, s->cells, err));
    VL_CHECK(vl_h5_write(h, "/time", VL_F64, 1, d_f, s->times, err));
    VL_CHECK(vl_h5_frames_create(h, "/fields/position", VL_F64, NF, 2, d_vec, err));
    VL_CHECK(vl_h5_frames_create(h, "/fields/displacement", VL_F64, NF, 2, d_vec, err));
    VL_CHECK(vl_h5_frames_create(h, "/fields/state", VL_I8, NF, 1, d_cell, err));
    VL_CHECK(vl_h5_frames_create(h, "/fields/tension", VL_F64, NF, 2, d_ten, err));
    for (size_t k = 0; k < NF; k++) {
        VL_CHECK(vl_h5_frame_write(h, "/fields/position", k, s->pos[k], err));
        VL_CHECK(vl_h5_frame_write(h, "/fields/displacement", k, s->disp[k], err));
        VL_CHECK(vl_h5_frame_write(h, "/fields/state", k, s->state[k], err));
        VL_CHECK(vl_h5_frame_write(h, "/fields/tension", k, s->tension[k], err));
    }
    VL_CHECK(vl_h5_write(h, "/fields/temperature", VL_F64, 1, d_n, s->temperature, err));
    VL_CHECK(vl_h5_history(h, s->hist, NH, err));
    struct vl_xdmf x = {.nodes = NN,
                        .cells = NM,
                        .frames = NF,
                        .topology = VL_XDMF_QUAD,
                        .times = s->times,
                        .n_fields = (int)(sizeof membrane_fields / sizeof membrane_fields[0]),
                        .fields = membrane_fields,
                        .geometry_path = "/fields/position"};
    VL_CHECK(vl_xdmf_views(h, &x, err));
    rc = vl_h5_publish(h, err);
    h = NULL;
    if (rc != VL_OK)
        goto cleanup;
    VL_CHECK(vl_xdmf_write(dir, &x, err));
cleanup:
    vl_h5_abort(h);
    return rc;
}

/* A peridynamic-like sample: node cloud, reference geometry, F x N damage. */
#define PN 7
static int write_peri(const char *dir, struct vl_error *err)
{
    int rc = VL_OK;
    struct vl_h5 *h = NULL;
    double ref[PN][2], area[PN], damage[NF][PN], vel[NF][PN][3], times[NF];
    size_t d_ref[2] = {PN, 2}, d_n[1] = {PN}, d_f[1] = {NF}, d_vec[2] = {PN, 3};

    for (int n = 0; n < PN; n++) {
        ref[n][0] = 0.1 * n;
        ref[n][1] = 0.05 * (n % 2);
        area[n] = 1e-4;
    }
    for (int k = 0; k < NF; k++) {
        times[k] = 1e-5 * k;
        for (int n = 0; n < PN; n++) {
            damage[k][n] = k == 0 ? 0.0 : (double)(n % 3) / (3.0 * k);
            for (int c = 0; c < 3; c++)
                vel[k][n][c] = 0.5 * k - 0.1 * c + 0.01 * n;
        }
    }
    VL_CHECK(vl_h5_open(dir, &h, err));
    VL_CHECK(vl_h5_attr_string(h, "format", "velum-result", err));
    VL_CHECK(vl_h5_attr_int(h, "format_version", 1, err));
    VL_CHECK(vl_h5_attr_string(h, "model", "peridynamic", err));
    VL_CHECK(vl_h5_write(h, "/mesh/reference", VL_F64, 2, d_ref, ref, err));
    VL_CHECK(vl_h5_write(h, "/mesh/area", VL_F64, 1, d_n, area, err));
    VL_CHECK(vl_h5_write(h, "/time", VL_F64, 1, d_f, times, err));
    VL_CHECK(vl_h5_frames_create(h, "/fields/damage", VL_F64, NF, 1, d_n, err));
    VL_CHECK(vl_h5_frames_create(h, "/fields/velocity", VL_F64, NF, 2, d_vec, err));
    for (size_t k = 0; k < NF; k++) {
        VL_CHECK(vl_h5_frame_write(h, "/fields/damage", k, damage[k], err));
        VL_CHECK(vl_h5_frame_write(h, "/fields/velocity", k, vel[k], err));
    }
    VL_CHECK(vl_h5_history(h, NULL, 0, err));
    static const struct vl_xdmf_field f[] = {
        {"damage", "/fields/damage", VL_XDMF_NODE, 1, VL_F64, 1},
        {"velocity", "/fields/velocity", VL_XDMF_NODE, 3, VL_F64, 1},
        {"area", "/mesh/area", VL_XDMF_NODE, 1, VL_F64, 0},
    };
    struct vl_xdmf x = {.nodes = PN,
                        .cells = 0,
                        .frames = NF,
                        .topology = VL_XDMF_POLYVERTEX,
                        .times = times,
                        .n_fields = 3,
                        .fields = f,
                        .geometry_path = NULL};
    VL_CHECK(vl_xdmf_views(h, &x, err));
    rc = vl_h5_publish(h, err);
    h = NULL;
    if (rc != VL_OK)
        goto cleanup;
    VL_CHECK(vl_xdmf_write(dir, &x, err));
cleanup:
    vl_h5_abort(h);
    return rc;
}

/* ---- reading back -------------------------------------------------------------------------- */

/* Reads a whole dataset of the expected file type and shape into buf (exactly bytes long). */
static int read_ds(hid_t file, const char *path, hid_t want_ftype, hid_t mtype, int rank,
                   const hsize_t *dims, void *buf)
{
    int ok = 0;
    hid_t ds = H5Dopen2(file, path, H5P_DEFAULT);
    if (ds < 0) {
        fprintf(stderr, "  missing dataset %s\n", path);
        return 0;
    }
    hid_t sp = H5Dget_space(ds), tp = H5Dget_type(ds);
    hsize_t have[4] = {0};
    int r = H5Sget_simple_extent_ndims(sp);
    if (r == rank && H5Sget_simple_extent_dims(sp, have, NULL) == rank &&
        H5Tequal(tp, want_ftype) > 0) {
        ok = 1;
        for (int i = 0; i < rank; i++)
            ok = ok && have[i] == dims[i];
    }
    if (!ok)
        fprintf(stderr, "  %s: wrong rank, shape or type\n", path);
    if (ok && H5Dread(ds, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
        ok = 0;
    H5Tclose(tp);
    H5Sclose(sp);
    H5Dclose(ds);
    return ok;
}

static char *read_str_attr(hid_t file, const char *name)
{
    hid_t at = H5Aopen(file, name, H5P_DEFAULT);
    if (at < 0)
        return NULL;
    hid_t tp = H5Tcopy(H5T_C_S1);
    H5Tset_size(tp, H5T_VARIABLE);
    H5Tset_cset(tp, H5T_CSET_UTF8);
    char *v = NULL, *out = NULL;
    if (H5Aread(at, tp, &v) >= 0 && v != NULL) {
        out = strdup(v);
        H5free_memory(v);
    }
    H5Tclose(tp);
    H5Aclose(at);
    return out;
}

static hid_t open_result(const char *dir)
{
    char p[VL_OUT_PATH_MAX];
    snprintf(p, sizeof p, "%s/result.h5", dir);
    return H5Fopen(p, H5F_ACC_RDONLY, H5P_DEFAULT);
}

static int layout_of(hid_t file, const char *path, hsize_t *chunk, int *chunk_rank)
{
    hid_t ds = H5Dopen2(file, path, H5P_DEFAULT);
    hid_t pl = H5Dget_create_plist(ds);
    int lay = (int)H5Pget_layout(pl);
    if (lay == H5D_CHUNKED && chunk != NULL)
        *chunk_rank = H5Pget_chunk(pl, 4, chunk);
    H5Pclose(pl);
    H5Dclose(ds);
    return lay;
}

/* ---- tests --------------------------------------------------------------------------------- */

TEST(result_round_trip)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    static struct sample s, b;
    sample_fill(&s);
    struct vl_error err = {0};
    int rc = write_membrane(dir, &s, &err);
    if (rc != VL_OK)
        fprintf(stderr, "  write_membrane: %s\n", err.msg);
    EXPECT(rc == VL_OK);
    EXPECT(exists(dir, "result.h5"));
    EXPECT(exists(dir, "result.xdmf"));
    EXPECT(hidden_entries(dir) == 0);

    hid_t f = open_result(dir);
    EXPECT(f >= 0);
    if (f < 0)
        goto done;
    memset(&b, 0, sizeof b);
    hsize_t d_ref[2] = {NN, 2}, d_cells[2] = {NM, 4}, d_f[1] = {NF}, d_n[1] = {NN};
    hsize_t d_vec[3] = {NF, NN, 3}, d_state[2] = {NF, NM}, d_ten[3] = {NF, NM, 2};
    EXPECT(read_ds(f, "/mesh/reference", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, d_ref, b.ref));
    EXPECT(read_ds(f, "/mesh/cells", H5T_STD_I32LE, H5T_NATIVE_INT32, 2, d_cells, b.cells));
    EXPECT(read_ds(f, "/time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, d_f, b.times));
    EXPECT(read_ds(f, "/fields/position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, d_vec, b.pos));
    EXPECT(read_ds(f, "/fields/displacement", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, d_vec,
                   b.disp));
    EXPECT(read_ds(f, "/fields/state", H5T_STD_I8LE, H5T_NATIVE_INT8, 2, d_state, b.state));
    EXPECT(read_ds(f, "/fields/tension", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 3, d_ten,
                   b.tension));
    EXPECT(read_ds(f, "/fields/temperature", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, d_n,
                   b.temperature));
    /* Bit-for-bit: every stored value is the caller's value (no conversion on the way). */
    EXPECT(memcmp(b.ref, s.ref, sizeof s.ref) == 0);
    EXPECT(memcmp(b.cells, s.cells, sizeof s.cells) == 0);
    EXPECT(memcmp(b.times, s.times, sizeof s.times) == 0);
    EXPECT(memcmp(b.pos, s.pos, sizeof s.pos) == 0);
    EXPECT(memcmp(b.disp, s.disp, sizeof s.disp) == 0);
    EXPECT(memcmp(b.state, s.state, sizeof s.state) == 0);
    EXPECT(memcmp(b.tension, s.tension, sizeof s.tension) == 0);
    EXPECT(memcmp(b.temperature, s.temperature, sizeof s.temperature) == 0);
    for (int k = 0; k < NF; k++)
        for (int n = 0; n < NN; n++)
            EXPECT(b.pos[k][n][0] == s.pos[k][n][0] && b.pos[k][n][2] == s.pos[k][n][2]);

    /* Layout: frame datasets are chunked one frame per chunk, whole datasets contiguous. */
    hsize_t chunk[4] = {0};
    int crank = 0;
    EXPECT(layout_of(f, "/fields/position", chunk, &crank) == H5D_CHUNKED);
    EXPECT(crank == 3 && chunk[0] == 1 && chunk[1] == NN && chunk[2] == 3);
    EXPECT(layout_of(f, "/fields/state", chunk, &crank) == H5D_CHUNKED);
    EXPECT(crank == 2 && chunk[0] == 1 && chunk[1] == NM);
    EXPECT(layout_of(f, "/mesh/reference", NULL, NULL) == H5D_CONTIGUOUS);
    EXPECT(layout_of(f, "/fields/temperature", NULL, NULL) == H5D_CONTIGUOUS);

    /* The views result.xdmf names are virtual datasets that read their frame (and component)
     * of the frame datasets above, value for value. */
    EXPECT(layout_of(f, "/xdmf/frame_1/position", NULL, NULL) == H5D_VIRTUAL);
    for (int k = 0; k < NF; k++) {
        char p[64];
        double vpos[NN][3], vten[NM];
        int8_t vst[NM];
        hsize_t dv[2] = {NN, 3}, dm[1] = {NM};
        snprintf(p, sizeof p, "/xdmf/frame_%d/position", k);
        EXPECT(read_ds(f, p, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, dv, vpos));
        EXPECT(memcmp(vpos, s.pos[k], sizeof vpos) == 0);
        snprintf(p, sizeof p, "/xdmf/frame_%d/state", k);
        EXPECT(read_ds(f, p, H5T_STD_I8LE, H5T_NATIVE_INT8, 1, dm, vst));
        EXPECT(memcmp(vst, s.state[k], sizeof vst) == 0);
        for (int c = 0; c < 2; c++) {
            snprintf(p, sizeof p, "/xdmf/frame_%d/tension_%d", k, c + 1);
            EXPECT(read_ds(f, p, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, dm, vten));
            for (int m = 0; m < NM; m++)
                EXPECT(vten[m] == s.tension[k][m][c]);
        }
    }

    /* /history: a compound of exactly these eight float64 members, in this order. */
    hid_t hd = H5Dopen2(f, "/history", H5P_DEFAULT);
    hid_t ht = H5Dget_type(hd);
    static const char *names[] = {"step",          "time",           "wall_seconds",
                                  "residual",      "kinetic_energy", "strain_energy",
                                  "external_work", "dt"};
    EXPECT(H5Tget_class(ht) == H5T_COMPOUND);
    EXPECT(H5Tget_nmembers(ht) == 8);
    for (unsigned i = 0; i < 8 && H5Tget_nmembers(ht) == 8; i++) {
        char *mn = H5Tget_member_name(ht, i);
        hid_t mt = H5Tget_member_type(ht, i);
        EXPECT(mn != NULL && strcmp(mn, names[i]) == 0);
        EXPECT(H5Tequal(mt, H5T_IEEE_F64LE) > 0);
        H5Tclose(mt);
        H5free_memory(mn);
    }
    hid_t mem = H5Tcreate(H5T_COMPOUND, sizeof(struct vl_history_row));
    for (unsigned i = 0; i < 8; i++)
        H5Tinsert(mem, names[i], i * sizeof(double), H5T_NATIVE_DOUBLE);
    struct vl_history_row rows[NH];
    hid_t hs = H5Dget_space(hd);
    EXPECT(H5Sget_simple_extent_npoints(hs) == NH);
    EXPECT(H5Dread(hd, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows) >= 0);
    EXPECT(memcmp(rows, s.hist, sizeof rows) == 0);
    EXPECT(rows[2].step == 200.0 && rows[2].strain_energy == 4.0 && rows[3].external_work == 5.5);
    H5Sclose(hs);
    H5Tclose(mem);
    H5Tclose(ht);
    H5Dclose(hd);

    /* Root attributes. */
    char *fmt = read_str_attr(f, "format"), *model = read_str_attr(f, "model");
    char *spec = read_str_attr(f, "spec"), *ver = read_str_attr(f, "velum_version");
    EXPECT(fmt != NULL && strcmp(fmt, "velum-result") == 0);
    EXPECT(model != NULL && strcmp(model, "membrane") == 0);
    EXPECT(spec != NULL && strcmp(spec, SPEC_TEXT) == 0); /* UTF-8 kept byte for byte */
    EXPECT(ver != NULL && strcmp(ver, VL_VERSION) == 0);
    free(fmt);
    free(model);
    free(spec);
    free(ver);
    long fv = 0;
    hid_t at = H5Aopen(f, "format_version", H5P_DEFAULT);
    hid_t att = H5Aget_type(at);
    EXPECT(H5Tget_class(att) == H5T_INTEGER);
    EXPECT(H5Aread(at, H5T_NATIVE_LONG, &fv) >= 0 && fv == 1);
    H5Tclose(att);
    H5Aclose(at);
    H5Fclose(f);

    /* The XDMF describes every frame. */
    char *xml = read_text(dir, "result.xdmf", NULL);
    EXPECT(xml != NULL);
    if (xml != NULL) {
        int grids = 0;
        for (const char *p = xml; (p = strstr(p, "<Grid Name=\"frame_")) != NULL; p++)
            grids++;
        EXPECT(grids == NF);
        EXPECT(strstr(xml, "<Xdmf Version=\"3.0\"") != NULL);
        EXPECT(strstr(xml, "Name=\"tension_1\"") != NULL);
        EXPECT(strstr(xml, "Name=\"tension_2\"") != NULL);
        EXPECT(strstr(xml, "NumberType=\"Char\" Precision=\"1\"") != NULL); /* int8 state */
        EXPECT(strstr(xml, "<Time Value=\"0.5\"/>") != NULL);
    }
    free(xml);
done:
    rm_tree(dir);
}

TEST(unwritten_frame_reads_fill)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_error err = {0};
    struct vl_h5 *h = NULL;
    size_t dims[1] = {4};
    double fr[4] = {1, 2, 3, 4};
    int8_t st[4] = {0, 1, 2, 0};
    EXPECT(vl_h5_open(dir, &h, &err) == VL_OK);
    EXPECT(vl_h5_frames_create(h, "/fields/damage", VL_F64, 3, 1, dims, &err) == VL_OK);
    EXPECT(vl_h5_frames_create(h, "/fields/state", VL_I8, 2, 1, dims, &err) == VL_OK);
    EXPECT(vl_h5_frame_write(h, "/fields/damage", 1, fr, &err) == VL_OK);
    EXPECT(vl_h5_frame_write(h, "/fields/state", 0, st, &err) == VL_OK);
    EXPECT(vl_h5_publish(h, &err) == VL_OK);
    hid_t f = open_result(dir);
    double back[3][4];
    int8_t sb[2][4];
    hsize_t d[2] = {3, 4}, ds[2] = {2, 4};
    EXPECT(read_ds(f, "/fields/damage", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, d, back));
    EXPECT(read_ds(f, "/fields/state", H5T_STD_I8LE, H5T_NATIVE_INT8, 2, ds, sb));
    H5Fclose(f);
    /* Frames never written read as NaN / -1, not as a plausible 0. */
    for (int i = 0; i < 4; i++) {
        EXPECT(isnan(back[0][i]) && isnan(back[2][i]));
        EXPECT(back[1][i] == fr[i]);
        EXPECT(sb[0][i] == st[i] && sb[1][i] == -1);
    }
    rm_tree(dir);
}

TEST(failure_is_sticky_and_not_published)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_error err = {0};
    struct vl_h5 *h = NULL;
    size_t dims[1] = {2};
    double v[2] = {1, 2};
    EXPECT(vl_h5_open(dir, &h, &err) == VL_OK);
    EXPECT(vl_h5_frames_create(h, "/fields/damage", VL_F64, 2, 1, dims, &err) == VL_OK);
    EXPECT(vl_h5_frame_write(h, "/fields/damage", 2, v, &err) == VL_EINTERNAL);
    EXPECT(strstr(err.msg, "/fields/damage") != NULL && strstr(err.msg, "out of range") != NULL);
    struct vl_error e2 = {0};
    EXPECT(vl_h5_write(h, "/mesh/area", VL_F64, 1, dims, v, &e2) == VL_EIO);
    struct vl_error e3 = {0};
    EXPECT(vl_h5_publish(h, &e3) == VL_EIO);
    EXPECT(strstr(e3.msg, "not published") != NULL);
    EXPECT(!exists(dir, "result.h5"));
    EXPECT(hidden_entries(dir) == 0);

    /* Writing the same dataset twice is an HDF5 failure: VL_EIO naming file and dataset. */
    struct vl_error e4 = {0};
    EXPECT(vl_h5_open(dir, &h, &e4) == VL_OK);
    EXPECT(vl_h5_write(h, "/mesh/area", VL_F64, 1, dims, v, &e4) == VL_OK);
    EXPECT(vl_h5_write(h, "/mesh/area", VL_F64, 1, dims, v, &e4) == VL_EIO);
    EXPECT(strstr(e4.msg, "/mesh/area") != NULL && strstr(e4.msg, ".result.h5.tmp") != NULL);
    vl_h5_abort(h);
    EXPECT(hidden_entries(dir) == 0);
    EXPECT(!exists(dir, "result.h5"));

    /* A bad path is refused before HDF5 sees it. */
    struct vl_error e5 = {0};
    EXPECT(vl_h5_open(dir, &h, &e5) == VL_OK);
    EXPECT(vl_h5_write(h, "mesh/area", VL_F64, 1, dims, v, &e5) == VL_EINTERNAL);
    vl_h5_abort(h);
    vl_h5_abort(NULL);
    EXPECT(hidden_entries(dir) == 0);
    rm_tree(dir);
}

TEST(reopen_replaces_old_result)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_error err = {0};
    static struct sample s;
    sample_fill(&s);
    EXPECT(write_membrane(dir, &s, &err) == VL_OK);
    EXPECT(exists(dir, "result.h5") && exists(dir, "result.xdmf"));
    /* A new run in the same folder that fails leaves no result (old or new) behind. */
    struct vl_h5 *h = NULL;
    EXPECT(vl_h5_open(dir, &h, &err) == VL_OK);
    EXPECT(!exists(dir, "result.h5") && !exists(dir, "result.xdmf"));
    vl_h5_abort(h);
    EXPECT(hidden_entries(dir) == 0);
    rm_tree(dir);
}

TEST(xdmf_refuses_missing_or_misshapen)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_error err = {0};
    static struct sample s;
    sample_fill(&s);
    double t[NF] = {0, 1, 2};

    /* Before publish there is no result.h5 to describe. */
    struct vl_xdmf x0 = {.nodes = NN, .cells = NM, .frames = NF, .topology = VL_XDMF_QUAD,
                         .times = t, .n_fields = 0, .fields = NULL, .geometry_path = NULL};
    EXPECT(vl_xdmf_write(dir, &x0, &err) == VL_EINTERNAL);
    EXPECT(strstr(err.msg, "vl_h5_publish") != NULL);

    EXPECT(write_membrane(dir, &s, &(struct vl_error){0}) == VL_OK);
    unlink(strcat(strcpy((char[128]){0}, dir), "/result.xdmf"));
    struct vl_xdmf_field missing = {"bogus", "/fields/bogus", VL_XDMF_NODE, 1, VL_F64, 1};
    struct vl_xdmf x1 = x0;
    x1.n_fields = 1;
    x1.fields = &missing;
    struct vl_error e1 = {0};
    EXPECT(vl_xdmf_write(dir, &x1, &e1) == VL_EINTERNAL);
    EXPECT(strstr(e1.msg, "/fields/bogus") != NULL);
    /* position is F x N x 3: as a cell field it has the wrong shape. */
    struct vl_xdmf_field wrong = {"p", "/fields/position", VL_XDMF_CELL, 3, VL_F64, 1};
    x1.fields = &wrong;
    struct vl_error e2 = {0};
    EXPECT(vl_xdmf_write(dir, &x1, &e2) == VL_EINTERNAL);
    EXPECT(strstr(e2.msg, "[3 12 3]") != NULL && strstr(e2.msg, "[3 6 3]") != NULL);
    /* Declared int32 but stored int8. */
    struct vl_xdmf_field badtype = {"state", "/fields/state", VL_XDMF_CELL, 1, VL_I32, 1};
    x1.fields = &badtype;
    struct vl_error e3 = {0};
    EXPECT(vl_xdmf_write(dir, &x1, &e3) == VL_EINTERNAL);
    /* Wrong cell count. */
    struct vl_xdmf x2 = x0;
    x2.cells = NM + 1;
    struct vl_error e4 = {0};
    EXPECT(vl_xdmf_write(dir, &x2, &e4) == VL_EINTERNAL);
    EXPECT(strstr(e4.msg, "/mesh/cells") != NULL);
    /* A per-frame field whose views vl_xdmf_views() never wrote. */
    struct vl_xdmf_field noview = {"pos", "/fields/position", VL_XDMF_NODE, 3, VL_F64, 1};
    x1.fields = &noview;
    struct vl_error e6 = {0};
    EXPECT(vl_xdmf_write(dir, &x1, &e6) == VL_EINTERNAL);
    EXPECT(strstr(e6.msg, "/xdmf/frame_0/pos") != NULL);
    /* A 2-component field shows as two per-frame views, so it must be per frame. */
    struct vl_xdmf_field still = {"tension", "/fields/tension", VL_XDMF_CELL, 2, VL_F64, 0};
    x1.fields = &still;
    struct vl_error e7 = {0};
    EXPECT(vl_xdmf_write(dir, &x1, &e7) == VL_EINTERNAL);
    EXPECT(strstr(e7.msg, "tension must be per frame") != NULL);
    EXPECT(!exists(dir, "result.xdmf"));
    /* Reference geometry (XY) works. */
    struct vl_error e5 = {0};
    EXPECT(vl_xdmf_write(dir, &x0, &e5) == VL_OK);
    char *xml = read_text(dir, "result.xdmf", NULL);
    EXPECT(xml != NULL && strstr(xml, "GeometryType=\"XY\"") != NULL);
    free(xml);
    EXPECT(hidden_entries(dir) == 0);
    rm_tree(dir);
}

/* Checks run where writing into a 0555 folder must fail; returns the number of failed checks. */
static int unwritable_checks(const char *ro)
{
    int before = unit_failed_checks;
    struct vl_error err = {0};
    struct vl_h5 *h = NULL;
    EXPECT(vl_h5_open(ro, &h, &err) == VL_EIO);
    EXPECT(h == NULL);
    EXPECT(strstr(err.msg, ro) != NULL && strstr(err.msg, "Permission denied") != NULL);
    fprintf(stderr, "  (message: %s)\n", err.msg);
    json_t *j = json_pack("{s:i}", "a", 1);
    struct vl_error e2 = {0};
    EXPECT(vl_json_write_atomic(ro, "report.json", j, &e2) == VL_EIO);
    EXPECT(strstr(e2.msg, "Permission denied") != NULL);
    json_decref(j);
    struct vl_log *log = NULL;
    struct vl_error e3 = {0};
    EXPECT(vl_log_open(ro, NULL, &log, &e3) == VL_EIO && log == NULL);
    EXPECT(strstr(e3.msg, "log.txt") != NULL && strstr(e3.msg, "Permission denied") != NULL);
    return unit_failed_checks - before;
}

/* A view of a frame or component the source does not have is refused, names the view, and
 * poisons the handle like every other bad write (nothing is published). */
TEST(view_refuses_what_the_source_lacks)
{
    const struct {
        size_t frame;
        int comp;
        const char *src;
        int code;
    } bad[] = {
        {3, -1, "/fields/damage", VL_EINTERNAL}, /* 3 frames: 0..2 */
        {0, 0, "/fields/damage", VL_EINTERNAL},  /* F x N has no component axis */
        {0, 2, "/fields/tension", VL_EINTERNAL}, /* 2 components: 0 and 1 */
        {0, -1, "/fields/none", VL_EIO},         /* no such dataset */
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char dir[64];
        make_dir(dir, sizeof dir);
        struct vl_error err = {0};
        struct vl_h5 *h = NULL;
        size_t dn[1] = {4}, dt[2] = {4, 2};
        EXPECT(vl_h5_open(dir, &h, &err) == VL_OK);
        EXPECT(vl_h5_frames_create(h, "/fields/damage", VL_F64, 3, 1, dn, &err) == VL_OK);
        EXPECT(vl_h5_frames_create(h, "/fields/tension", VL_F64, 3, 2, dt, &err) == VL_OK);
        EXPECT(vl_h5_view(h, "/xdmf/frame_0/t", "/fields/tension", 2, 1, &err) == VL_OK);
        struct vl_error e = {0};
        EXPECT(vl_h5_view(h, "/xdmf/v", bad[i].src, bad[i].frame, bad[i].comp, &e) ==
               bad[i].code);
        EXPECT(strstr(e.msg, "/xdmf/v") != NULL);
        struct vl_error e2 = {0};
        EXPECT(vl_h5_publish(h, &e2) == VL_EIO);
        EXPECT(!exists(dir, "result.h5") && hidden_entries(dir) == 0);
        rm_tree(dir);
    }
}

TEST(unwritable_folder)
{
    char dir[64], ro[96];
    make_dir(dir, sizeof dir);
    snprintf(ro, sizeof ro, "%s/ro", dir);
    EXPECT(mkdir(ro, 0555) == 0);
    chmod(dir, 0755);
    chmod(ro, 0555);
    if (geteuid() != 0) {
        unwritable_checks(ro);
    } else {
        /* Root writes anywhere: check as the unprivileged user "nobody" in a child. */
        pid_t pid = fork();
        if (pid == 0) {
            if (setgid(65534) != 0 || setuid(65534) != 0)
                _exit(100);
            _exit(unwritable_checks(ro) == 0 ? 0 : 1);
        }
        int st = 0;
        waitpid(pid, &st, 0);
        EXPECT(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    }
    EXPECT(hidden_entries(ro) == 0);

    /* A folder that does not exist, and a "folder" that is a file. */
    struct vl_error e1 = {0}, e2 = {0};
    struct vl_h5 *h = NULL;
    char nodir[128], file[128];
    snprintf(nodir, sizeof nodir, "%s/missing", dir);
    EXPECT(vl_h5_open(nodir, &h, &e1) == VL_EIO);
    EXPECT(strstr(e1.msg, nodir) != NULL && strstr(e1.msg, "No such file or directory") != NULL);
    snprintf(file, sizeof file, "%s/plain", dir);
    close(open(file, O_WRONLY | O_CREAT, 0644));
    EXPECT(vl_h5_open(file, &h, &e2) == VL_EIO);
    EXPECT(strstr(e2.msg, "Not a directory") != NULL);
    rm_tree(dir);
}

/* Full disk: in a child with RLIMIT_FSIZE = limit (SIGXFSZ ignored, so writes fail with EFBIG
 * just as they fail with ENOSPC). `what` selects the scenario; the child exits with the number of
 * failed checks. */
enum full_case { FULL_BIG_DATASET, FULL_FRAMES, FULL_AT_PUBLISH, FULL_JSON, FULL_XDMF };

static int full_disk_child(const char *dir, enum full_case what, const char *why)
{
    int before = unit_failed_checks;
    struct vl_error err = {0};
    struct vl_h5 *h = NULL;
    int rc = VL_OK;
    const char *step = "?";
    static double big[1 << 17]; /* 1 MiB */
    for (size_t i = 0; i < sizeof big / sizeof big[0]; i++)
        big[i] = (double)i * 0.5;

    if (what == FULL_JSON) {
        json_t *j = json_object();
        json_object_set_new(j, "big", json_string_nocheck("x"));
        char *text = malloc(200000);
        memset(text, 'y', 199999);
        text[199999] = '\0';
        json_object_set_new(j, "text", json_string(text));
        free(text);
        rc = vl_json_write_atomic(dir, "report.json", j, &err);
        json_decref(j);
        EXPECT(rc == VL_EIO);
        EXPECT(strstr(err.msg, why) != NULL);
        EXPECT(!exists(dir, "report.json"));
        EXPECT(hidden_entries(dir) == 0);
        return unit_failed_checks - before;
    }
    if (what == FULL_XDMF) {
        /* result.h5 fits; result.xdmf (3000 frames of XML) does not. */
        double t[3000];
        for (int k = 0; k < 3000; k++)
            t[k] = k;
        size_t d2[2] = {1, 2};
        struct vl_xdmf x = {.nodes = 1, .cells = 0, .frames = 3000,
                            .topology = VL_XDMF_POLYVERTEX, .times = t, .n_fields = 0,
                            .fields = NULL, .geometry_path = NULL};
        rc = vl_h5_open(dir, &h, &err);
        if (rc == VL_OK)
            rc = vl_h5_write(h, "/mesh/reference", VL_F64, 2, d2, big, &err);
        if (rc == VL_OK)
            rc = vl_xdmf_views(h, &x, &err);
        if (rc == VL_OK)
            rc = vl_h5_publish(h, &err);
        else
            vl_h5_abort(h);
        EXPECT(rc == VL_OK);
        struct vl_error e2 = {0};
        EXPECT(vl_xdmf_write(dir, &x, &e2) == VL_EIO);
        EXPECT(strstr(e2.msg, ".result.xdmf.tmp") != NULL && strstr(e2.msg, why) != NULL);
        EXPECT(!exists(dir, "result.xdmf"));
        EXPECT(hidden_entries(dir) == 0);
        return unit_failed_checks - before;
    }

    step = "open";
    rc = vl_h5_open(dir, &h, &err);
    if (rc == VL_OK && what == FULL_BIG_DATASET) {
        size_t d[1] = {sizeof big / sizeof big[0]};
        step = "write";
        rc = vl_h5_write(h, "/fields/temperature", VL_F64, 1, d, big, &err);
        EXPECT(rc == VL_EIO);
    }
    if (rc == VL_OK && what == FULL_FRAMES) {
        size_t d[2] = {2048, 3}; /* 48 KiB a frame */
        step = "frames_create";
        rc = vl_h5_frames_create(h, "/fields/position", VL_F64, 8, 2, d, &err);
        for (size_t k = 0; k < 8 && rc == VL_OK; k++) {
            step = "frame_write";
            rc = vl_h5_frame_write(h, "/fields/position", k, big + 6144 * (k % 16), &err);
        }
    }
    if (rc == VL_OK && what == FULL_AT_PUBLISH) {
        /* Small writes that HDF5 keeps in its metadata cache: the failure comes at flush. */
        char *spec = malloc(20000);
        memset(spec, 's', 19999);
        spec[19999] = '\0';
        step = "attr";
        rc = vl_h5_attr_string(h, "spec", spec, &err);
        free(spec);
    }
    if (rc == VL_OK) {
        step = "publish";
        rc = vl_h5_publish(h, &err);
    } else {
        vl_h5_abort(h);
    }
    fprintf(stderr, "  (case %d failed at %s: %s)\n", (int)what, step, err.msg);
    EXPECT(rc == VL_EIO);
    EXPECT(strstr(err.msg, ".result.h5.tmp") != NULL || strstr(err.msg, "result.h5") != NULL);
    EXPECT(strstr(err.msg, why) != NULL);
    EXPECT(!exists(dir, "result.h5"));
    EXPECT(hidden_entries(dir) == 0);
    return unit_failed_checks - before;
}

/* Runs one case in a child. limit > 0: RLIMIT_FSIZE = limit in dir (EFBIG). tmpfs > 0: a real
 * full disk, a tmpfs of that many bytes mounted on dir/full (ENOSPC; needs root, else skipped). */
static void run_full_disk(enum full_case what, rlim_t limit, size_t tmpfs)
{
    char dir[64], where[96];
    make_dir(dir, sizeof dir);
    snprintf(where, sizeof where, "%s", dir);
    if (tmpfs > 0) {
        char opt[64];
        snprintf(where, sizeof where, "%s/full", dir);
        snprintf(opt, sizeof opt, "size=%zu", tmpfs);
        mkdir(where, 0755);
        if (geteuid() != 0 || mount("tmpfs", where, "tmpfs", 0, opt) != 0) {
            fprintf(stderr, "  (real-ENOSPC case %d not run: cannot mount a tmpfs: %s)\n",
                    (int)what, geteuid() != 0 ? "not root" : strerror(errno));
            /* under CI=true a case that could not run is a failure, as a skipped test is */
            const char *ci = getenv("CI");
            EXPECT(ci == NULL || strcmp(ci, "true") != 0);
            rm_tree(dir);
            return;
        }
    }
    fflush(stderr);
    pid_t pid = fork();
    if (pid == 0) {
        signal(SIGXFSZ, SIG_IGN);
        if (limit > 0) {
            struct rlimit rl = {limit, limit};
            if (setrlimit(RLIMIT_FSIZE, &rl) != 0)
                _exit(100);
        }
        int failed = full_disk_child(where, what,
                                     limit > 0 ? "File too large" : "No space left on device");
        fflush(stderr);
        _exit(failed == 0 ? 0 : 1); /* _exit: HDF5's atexit would retry the failed file */
    }
    int st = 0;
    waitpid(pid, &st, 0);
    EXPECT(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    if (what != FULL_XDMF) /* there result.h5 fits and is published; the XDMF is what fails */
        EXPECT(!exists(where, "result.h5"));
    EXPECT(!exists(where, "result.xdmf") && !exists(where, "report.json"));
    EXPECT(hidden_entries(where) == 0);
    if (tmpfs > 0 && umount(where) != 0)
        fprintf(stderr, "  umount %s: %s\n", where, strerror(errno));
    rm_tree(dir);
}

TEST(full_disk)
{
    /* File-size limit: runs everywhere. */
    run_full_disk(FULL_BIG_DATASET, 64 * 1024, 0);
    run_full_disk(FULL_FRAMES, 128 * 1024, 0);
    run_full_disk(FULL_AT_PUBLISH, 4096, 0);
    run_full_disk(FULL_JSON, 64 * 1024, 0);
    run_full_disk(FULL_XDMF, 64 * 1024, 0);
    /* A really full file system (tmpfs sizes are whole pages). */
    run_full_disk(FULL_BIG_DATASET, 0, 256 * 1024);
    run_full_disk(FULL_FRAMES, 0, 256 * 1024);
    run_full_disk(FULL_AT_PUBLISH, 0, 8 * 1024);
    run_full_disk(FULL_JSON, 0, 64 * 1024);
    run_full_disk(FULL_XDMF, 0, 64 * 1024);
}

TEST(json_atomic)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    json_t *j = json_pack("{s:s, s:f, s:f, s:f, s:[i,f], s:{s:b}}", "model",
                          "membrane \xc3\xa9\xe2\x9c\x93", "third", 1.0 / 3.0, "tiny", 1e-300,
                          "tenth", 0.1, "list", 7, 2.5, "nested", "ok", 1);
    struct vl_error err = {0};
    EXPECT(vl_json_write_atomic(dir, "report.json", j, &err) == VL_OK);
    EXPECT(hidden_entries(dir) == 0);
    char p[128];
    snprintf(p, sizeof p, "%s/report.json", dir);
    json_error_t je;
    json_t *back = json_load_file(p, 0, &je);
    EXPECT(back != NULL && json_equal(back, j));
    /* 17 significant digits: every double reads back as the same double. */
    EXPECT(back != NULL && json_real_value(json_object_get(back, "third")) == 1.0 / 3.0);
    EXPECT(back != NULL && json_real_value(json_object_get(back, "tiny")) == 1e-300);
    json_decref(back);
    char *text = read_text(dir, "report.json", NULL);
    EXPECT(text != NULL && strstr(text, "\xc3\xa9\xe2\x9c\x93") != NULL); /* raw UTF-8 */
    EXPECT(text != NULL && strstr(text, "\\u") == NULL);
    EXPECT(text != NULL && strncmp(text, "{\n \"", 4) == 0); /* indented by one space */
    EXPECT(text != NULL && text[strlen(text) - 1] == '\n');
    free(text);
    /* Replacing: the new content wins, still no temporary. */
    json_t *j2 = json_pack("{s:i}", "v", 2);
    EXPECT(vl_json_write_atomic(dir, "report.json", j2, &err) == VL_OK);
    back = json_load_file(p, 0, &je);
    EXPECT(back != NULL && json_equal(back, j2));
    json_decref(back);
    EXPECT(vl_json_write_atomic(dir, "../x.json", j2, &err) == VL_EINTERNAL);
    EXPECT(hidden_entries(dir) == 0);
    json_decref(j);
    json_decref(j2);
    rm_tree(dir);
}

/* "[%9.3f s] " prefix: returns the message after it, or NULL. */
static const char *after_prefix(const char *line)
{
    double t = -1;
    int n = 0;
    if (strlen(line) < 14 || line[0] != '[' || line[10] != ' ' || line[11] != 's' ||
        line[12] != ']' || line[13] != ' ')
        return NULL;
    if (sscanf(line, "[%lf s]%n", &t, &n) != 1 || n != 13 || t < 0 || line[6] != '.')
        return NULL;
    return line + 14;
}

TEST(log_lines)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    struct vl_error err = {0};
    struct vl_log *log = NULL;
    FILE *echo = tmpfile();
    EXPECT(vl_log_open(dir, echo, &log, &err) == VL_OK);
    vl_log_printf(log, "step %d residual %.3e", 42, 1.5e-3);
    vl_log_printf(log, "two\nlines\n");
    static char longmsg[10000];
    memset(longmsg, 'z', sizeof longmsg - 1);
    vl_log_printf(log, "%s", longmsg);
    EXPECT(vl_log_failures(log) == 0);
    vl_log_close(log);
    vl_log_close(NULL);
    /* Reopening appends. */
    EXPECT(vl_log_open(dir, NULL, &log, &err) == VL_OK);
    vl_log_printf(log, "again");
    vl_log_close(log);

    size_t len = 0;
    char *text = read_text(dir, "log.txt", &len);
    EXPECT(text != NULL);
    if (text == NULL)
        goto done;
    char *lines[8] = {0};
    int nl = 0;
    for (char *s = text, *e; nl < 8 && (e = strchr(s, '\n')) != NULL; s = e + 1) {
        *e = '\0';
        lines[nl++] = s;
    }
    EXPECT(nl == 4);
    EXPECT(text[len - 1] == '\0'); /* the last line ended in '\n' (replaced above) */
    for (int i = 0; i < nl; i++)
        EXPECT(after_prefix(lines[i]) != NULL);
    if (nl == 4 && after_prefix(lines[0]) != NULL) {
        EXPECT(strcmp(after_prefix(lines[0]), "step 42 residual 1.500e-03") == 0);
        EXPECT(strcmp(after_prefix(lines[1]), "two lines") == 0);
        const char *lm = after_prefix(lines[2]);
        EXPECT(lm != NULL && strlen(lm) < sizeof longmsg && strlen(lm) > 4000);
        EXPECT(lm != NULL && strcmp(lm + strlen(lm) - 3, "...") == 0);
        EXPECT(strcmp(after_prefix(lines[3]), "again") == 0);
    }
    /* The echo got the same first three lines. */
    rewind(echo);
    char ebuf[16384];
    size_t en = fread(ebuf, 1, sizeof ebuf - 1, echo);
    ebuf[en] = '\0';
    EXPECT(strncmp(ebuf, "[", 1) == 0 && strstr(ebuf, "] step 42 residual 1.500e-03\n") != NULL);
    EXPECT(strstr(ebuf, "again") == NULL);
    fclose(echo);
done:
    free(text);
    rm_tree(dir);
}

/* Four processes append 300 lines each to one log.txt: every line arrives whole. */
TEST(log_concurrent_whole_lines)
{
    char dir[64];
    make_dir(dir, sizeof dir);
    enum { WRITERS = 4, LINES = 300 };
    pid_t pids[WRITERS];
    for (int w = 0; w < WRITERS; w++) {
        pids[w] = fork();
        if (pids[w] == 0) {
            struct vl_error err = {0};
            struct vl_log *log = NULL;
            if (vl_log_open(dir, NULL, &log, &err) != VL_OK)
                _exit(1);
            for (int i = 0; i < LINES; i++)
                vl_log_printf(log, "writer %d line %d %s", w, i,
                              "padding-padding-padding-padding-padding-padding-padding");
            vl_log_close(log);
            _exit(0);
        }
    }
    for (int w = 0; w < WRITERS; w++) {
        int st = 0;
        waitpid(pids[w], &st, 0);
        EXPECT(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    }
    char *text = read_text(dir, "log.txt", NULL);
    int count[WRITERS] = {0}, bad = 0;
    for (char *s = text, *e; text != NULL && (e = strchr(s, '\n')) != NULL; s = e + 1) {
        *e = '\0';
        const char *m = after_prefix(s);
        int w = -1, i = -1;
        char pad[80];
        if (m == NULL || sscanf(m, "writer %d line %d %79s", &w, &i, pad) != 3 || w < 0 ||
            w >= WRITERS || strcmp(pad, "padding-padding-padding-padding-padding-padding-padding"))
            bad++;
        else
            count[w]++;
    }
    EXPECT(bad == 0);
    for (int w = 0; w < WRITERS; w++)
        EXPECT(count[w] == LINES);
    free(text);
    rm_tree(dir);
}

/* A log that cannot be written (file-size limit, SIGXFSZ left at its default, which would
 * kill the process) must not stop the run: failures are counted, reported once on stderr. */
TEST(log_failure_does_not_crash)
{
    char dir[64], errpath[128];
    make_dir(dir, sizeof dir);
    snprintf(errpath, sizeof errpath, "%s/stderr.txt", dir);
    fflush(stderr);
    pid_t pid = fork();
    if (pid == 0) {
        int fd = open(errpath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, 2);
        close(fd);
        signal(SIGXFSZ, SIG_DFL);
        struct vl_error err = {0};
        struct vl_log *log = NULL;
        if (vl_log_open(dir, NULL, &log, &err) != VL_OK)
            _exit(1);
        struct rlimit rl = {1024, 1024};
        if (setrlimit(RLIMIT_FSIZE, &rl) != 0)
            _exit(2);
        for (int i = 0; i < 100; i++)
            vl_log_printf(log, "line %d of a log that outgrows its limit", i);
        unsigned long failures = vl_log_failures(log);
        vl_log_close(log);
        _exit(failures >= 50 && failures < 100 ? 0 : 3);
    }
    int st = 0;
    waitpid(pid, &st, 0);
    EXPECT(WIFEXITED(st));
    EXPECT(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    if (WIFSIGNALED(st))
        fprintf(stderr, "  child killed by signal %d\n", WTERMSIG(st));
    char *e = read_text(dir, "stderr.txt", NULL);
    int reports = 0;
    for (const char *p = e; p != NULL && (p = strstr(p, "velum: cannot write")) != NULL; p++)
        reports++;
    EXPECT(reports == 1);
    EXPECT(e != NULL && strstr(e, "log.txt") != NULL && strstr(e, "File too large") != NULL);
    free(e);
    rm_tree(dir);
}

/* ---- main ---------------------------------------------------------------------------------- */

static int write_sample(const char *root)
{
    char m[VL_OUT_PATH_MAX], p[VL_OUT_PATH_MAX];
    snprintf(m, sizeof m, "%s/membrane", root);
    snprintf(p, sizeof p, "%s/peri", root);
    mkdir(m, 0755);
    mkdir(p, 0755);
    static struct sample s;
    sample_fill(&s);
    struct vl_error err = {0};
    if (write_membrane(m, &s, &err) != VL_OK || write_peri(p, &err) != VL_OK) {
        fprintf(stderr, "write-sample: %s\n", err.msg);
        return 1;
    }
    json_t *rep = json_pack("{s:s, s:{s:s}, s:f}", "model", "membrane", "termination", "reason",
                            "converged", "wall_seconds", 0.1);
    int rc = vl_json_write_atomic(m, "report.json", rep, &err);
    json_decref(rep);
    struct vl_log *log = NULL;
    if (rc == VL_OK)
        rc = vl_log_open(m, NULL, &log, &err);
    vl_log_printf(log, "sample written");
    vl_log_close(log);
    if (rc != VL_OK)
        fprintf(stderr, "write-sample: %s\n", err.msg);
    return rc == VL_OK ? 0 : 1;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "--write-sample") == 0)
        return write_sample(argv[2]);
    RUN(result_round_trip);
    RUN(unwritten_frame_reads_fill);
    RUN(failure_is_sticky_and_not_published);
    RUN(reopen_replaces_old_result);
    RUN(xdmf_refuses_missing_or_misshapen);
    RUN(view_refuses_what_the_source_lacks);
    RUN(unwritable_folder);
    RUN(full_disk);
    RUN(json_atomic);
    RUN(log_lines);
    RUN(log_concurrent_whole_lines);
    RUN(log_failure_does_not_crash);
    UNIT_END();
}
