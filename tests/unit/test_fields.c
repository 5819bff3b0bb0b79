/* SPDX-License-Identifier: MIT */
/* test_fields.c: unit tests of the output-field registry (velum/fields.h).
 *
 * The table is checked against the contract (every field bit has exactly one entry, its
 * dataset is /fields/NAME, its name looks up its bit), the writers are run into a real result.h5 under /tmp and read back
 * with the HDF5 C API, and the result.xdmf description is checked for the attribute order both
 * models' result.xdmf files have. Values are compared exactly: displacement is x - (X, 0) in
 * double arithmetic, written as it is. */

#include "velum/common.h"
#include "velum/fields.h"
#include "velum/output_extra.h"
#include "velum/scene.h"

#include <hdf5.h>
#include <stdint.h>
#include <stdlib.h>
#include <unistd.h>

#include "unit.h"

/* One past the registry's highest bit. */
static unsigned bits_end(void)
{
    unsigned top = 0;
    for (size_t i = 0; i < vl_field_count(); i++)
        top = vl_field_bit_at(i) > top ? vl_field_bit_at(i) : top;
    return top << 1;
}

TEST(table_matches_the_contract)
{
    unsigned seen = 0;
    for (size_t i = 0; i < vl_field_count(); i++) {
        const struct vl_field_def *f = vl_field_at(i);
        const unsigned bit = vl_field_bit_at(i);
        char path[64];
        snprintf(path, sizeof path, "/fields/%s", f->name);
        EXPECT(bit != 0 && (bit & (bit - 1)) == 0); /* one bit */
        EXPECT(f->bit == 0 || f->bit == bit);
        EXPECT(!(seen & bit));
        seen |= bit;
        EXPECT(strcmp(f->path, path) == 0);
        EXPECT(f->components >= 1 && f->components <= 3);
        EXPECT(f->scratch >= 0 && f->scratch <= f->components && f->scratch <= VL_FIELD_SCRATCH_MAX);
        EXPECT(f->compute == NULL || f->per_frame);
        EXPECT(vl_field_get(bit) == f);
        EXPECT(strcmp(vl_field_path(bit), f->path) == 0);
        /* the names the spec reader asks for (velum/field_list.h) */
        EXPECT(vl_field_lookup(f->name) == bit);
        EXPECT(strcmp(vl_field_name(bit), f->name) == 0);
        EXPECT(vl_field_missing(bit) != NULL && vl_field_missing(bit)[0] != '\0');
        EXPECT(!(vl_fields_default() & bit) || (vl_fields_every() & bit));
    }
    EXPECT(vl_field_bit_at(vl_field_count()) == 0 && vl_field_lookup("no_such_field") == 0);
    EXPECT(vl_field_lookup(NULL) == 0 && strcmp(vl_field_name(0), "?") == 0);
    /* output.fields' default: position and displacement, which every scene has */
    EXPECT(vl_fields_default() == (VL_FIELD_POSITION | VL_FIELD_DISPLACEMENT));
    EXPECT((vl_fields_every() & vl_fields_default()) == vl_fields_default());
    /* every enum vl_field bit up to the highest, each once (velum/scene.h numbers them from 0) */
    EXPECT(seen == bits_end() - 1u);
    EXPECT(seen & VL_FIELD_PLASTIC_STRETCH);
    EXPECT(vl_field_count() <= VL_FIELDS_MAX);
    EXPECT(vl_field_at(vl_field_count()) == NULL);
    EXPECT(vl_field_get(bits_end()) == NULL);
    EXPECT(vl_fields_scratch(VL_FIELD_POSITION | VL_FIELD_VELOCITY, 10) == 0);
    EXPECT(vl_fields_scratch(VL_FIELD_DISPLACEMENT | VL_FIELD_DAMAGE, 10) == 30);
    unsigned computed = VL_FIELD_POSITION | VL_FIELD_DISPLACEMENT | VL_FIELD_VELOCITY;
    EXPECT((vl_fields_computed() & computed) == computed);
    EXPECT(!(vl_fields_computed() & (VL_FIELD_STATE | VL_FIELD_DAMAGE | VL_FIELD_TEMPERATURE)));
}

TEST(xdmf_order)
{
    struct vl_xdmf_field fl[VL_FIELDS_MAX];
    double t[1] = {0};
    /* peridynamic: per-frame attributes first, then the temperature written once */
    unsigned peri = VL_FIELD_POSITION | VL_FIELD_DISPLACEMENT | VL_FIELD_VELOCITY |
                    VL_FIELD_TEMPERATURE | VL_FIELD_DAMAGE | VL_FIELD_PLASTIC_STRETCH;
    struct vl_xdmf x = vl_fields_xdmf(peri, VL_XDMF_POLYVERTEX, 5, 0, 1, t, fl);
    const char *want[] = {"displacement", "velocity", "damage", "plastic_stretch", "temperature"};
    EXPECT(x.n_fields == 5);
    for (int i = 0; i < x.n_fields && i < 5; i++)
        EXPECT(strcmp(x.fields[i].name, want[i]) == 0);
    EXPECT(x.geometry_path != NULL && strcmp(x.geometry_path, "/fields/position") == 0);
    EXPECT(x.fields[4].per_frame == 0 && x.fields[0].per_frame == 1);
    /* membrane without position: the reference coordinates are the geometry; cell fields */
    x = vl_fields_xdmf(VL_FIELD_STATE | VL_FIELD_TENSION, VL_XDMF_QUAD, 4, 1, 1, t, fl);
    EXPECT(x.geometry_path == NULL && x.n_fields == 2);
    EXPECT(x.fields[0].center == VL_XDMF_CELL && x.fields[0].type == VL_I8);
    EXPECT(x.fields[1].components == 2 && x.nodes == 4 && x.cells == 1);
}

static void dims_of(hid_t file, const char *path, int *rank, hsize_t d[3])
{
    hid_t ds = H5Dopen2(file, path, H5P_DEFAULT);
    hid_t sp = H5Dget_space(ds);
    *rank = H5Sget_simple_extent_ndims(sp);
    H5Sget_simple_extent_dims(sp, d, NULL);
    H5Sclose(sp);
    H5Dclose(ds);
}

TEST(write_and_read_back)
{
    char dir[] = "/tmp/velum-test-fields-XXXXXX";
    EXPECT(mkdtemp(dir) != NULL);
    struct vl_error err = {0};
    struct vl_h5 *h = NULL;
    const double x[12] = {0.5, 0, 1e-3, 1.25, 0, -2e-3, 1.25, 1, 0, 0, 1.5, 0.25};
    const double X[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    const double v[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    const int8_t state[1] = {2};
    const double temp[4] = {300, 301, 302, 303};
    double scratch[12];
    unsigned f = VL_FIELD_POSITION | VL_FIELD_DISPLACEMENT | VL_FIELD_STATE | VL_FIELD_TEMPERATURE;
    struct vl_field_state st = {4, x, X, v};
    EXPECT(vl_h5_open(dir, &h, &err) == VL_OK);
    EXPECT(vl_fields_frames_create(h, f, 2, 4, 1, &err) == VL_OK);
    for (size_t k = 0; k < 2; k++) {
        EXPECT(vl_fields_frame_write_state(h, f, k, &st, scratch, &err) == VL_OK);
        EXPECT(vl_field_frame_write(h, VL_FIELD_STATE, k, state, &err) == VL_OK);
    }
    EXPECT(vl_field_write(h, VL_FIELD_TEMPERATURE, 4, 1, temp, &err) == VL_OK);
    EXPECT(vl_h5_publish(h, &err) == VL_OK);

    char path[256];
    snprintf(path, sizeof path, "%s/result.h5", dir);
    hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    EXPECT(file >= 0);
    int rank;
    hsize_t d[3];
    dims_of(file, "/fields/displacement", &rank, d);
    EXPECT(rank == 3 && d[0] == 2 && d[1] == 4 && d[2] == 3);
    dims_of(file, "/fields/state", &rank, d);
    EXPECT(rank == 2 && d[0] == 2 && d[1] == 1);
    dims_of(file, "/fields/temperature", &rank, d);
    EXPECT(rank == 1 && d[0] == 4);
    double u[24];
    hid_t ds = H5Dopen2(file, "/fields/displacement", H5P_DEFAULT);
    EXPECT(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, u) >= 0);
    H5Dclose(ds);
    for (size_t k = 0; k < 2; k++)
        for (size_t i = 0; i < 4; i++) {
            EXPECT(u[12 * k + 3 * i] == x[3 * i] - X[2 * i]);
            EXPECT(u[12 * k + 3 * i + 1] == x[3 * i + 1] - X[2 * i + 1]);
            EXPECT(u[12 * k + 3 * i + 2] == x[3 * i + 2]);
        }
    H5Fclose(file);
    unlink(path);
    rmdir(dir);
}

TEST(refuses_what_it_cannot_write)
{
    char dir[] = "/tmp/velum-test-fields-XXXXXX";
    EXPECT(mkdtemp(dir) != NULL);
    struct vl_error err = {0};
    struct vl_h5 *h = NULL;
    const double x[3] = {0, 0, 0}, X[2] = {0, 0};
    EXPECT(vl_h5_open(dir, &h, &err) == VL_OK);
    EXPECT(vl_field_frame_write(h, bits_end(), 0, x, &err) == VL_EINTERNAL);
    EXPECT(strstr(err.msg, "not in the registry") != NULL);
    /* velocity asked of a model without velocities (the membrane's state) */
    memset(&err, 0, sizeof err);
    struct vl_field_state st = {1, x, X, NULL};
    EXPECT(vl_fields_frames_create(h, VL_FIELD_VELOCITY, 1, 1, 0, &err) == VL_OK);
    EXPECT(vl_fields_frame_write_state(h, VL_FIELD_VELOCITY, 0, &st, NULL, &err) == VL_EINTERNAL);
    EXPECT(strstr(err.msg, "velocity") != NULL);
    vl_h5_abort(h);
    rmdir(dir);
}

int main(void)
{
    RUN(table_matches_the_contract);
    RUN(xdmf_order);
    RUN(write_and_read_back);
    RUN(refuses_what_it_cannot_write);
    UNIT_END();
}
