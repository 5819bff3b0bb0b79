/* SPDX-License-Identifier: MIT */
/* velum/output.h: result files (docs/results.md): result.h5 written under a temporary name
 * and published by rename, result.xdmf, report.json and log.txt.
 *
 * Nothing half-written is ever visible under a final name: vl_h5_publish() flushes, fsyncs,
 * closes and renames; vl_h5_abort() removes the temporary. */
#ifndef VELUM_OUTPUT_H
#define VELUM_OUTPUT_H

#include <jansson.h>
#include <stddef.h>
#include <stdio.h>

#include "velum/common.h"

enum vl_dtype { VL_F64, VL_I8, VL_I32 };

struct vl_h5; /* an open result file (opaque) */

/* Creates DIR/.result.h5.tmp (DIR must exist). */
int vl_h5_open(const char *dir, struct vl_h5 **out, struct vl_error *err);
/* Root attributes. */
int vl_h5_attr_string(struct vl_h5 *h, const char *name, const char *value, struct vl_error *err);
int vl_h5_attr_int(struct vl_h5 *h, const char *name, long value, struct vl_error *err);
/* A whole dataset at an absolute path ("/mesh/reference"); groups are created as needed. */
int vl_h5_write(struct vl_h5 *h, const char *path, enum vl_dtype t, int rank, const size_t *dims,
                const void *data, struct vl_error *err);
/* A frame dataset F x dims[0] (x dims[1]) created once, then written one frame at a time. */
int vl_h5_frames_create(struct vl_h5 *h, const char *path, enum vl_dtype t, size_t frames,
                        int rank, const size_t *dims, struct vl_error *err);
int vl_h5_frame_write(struct vl_h5 *h, const char *path, size_t frame, const void *data,
                      struct vl_error *err);

/* One row of /history (a compound table with these member names). */
struct vl_history_row {
    double step, time, wall_seconds, residual, kinetic_energy, strain_energy, external_work, dt;
};
int vl_h5_history(struct vl_h5 *h, const struct vl_history_row *rows, size_t n,
                  struct vl_error *err);

/* Flush, fsync, close and rename to DIR/result.h5. Frees h in every case. */
int vl_h5_publish(struct vl_h5 *h, struct vl_error *err);
/* Close and unlink the temporary; frees h. NULL is allowed. */
void vl_h5_abort(struct vl_h5 *h);

/* XDMF description of result.h5 (for ParaView/VisIt). */
enum vl_xdmf_topology { VL_XDMF_QUAD, VL_XDMF_TRIANGLE, VL_XDMF_POLYVERTEX };
enum vl_xdmf_center { VL_XDMF_NODE, VL_XDMF_CELL };
struct vl_xdmf_field {
    const char *name;   /* attribute name, e.g. "position" */
    const char *path;   /* dataset path in result.h5, e.g. "/fields/position" */
    enum vl_xdmf_center center;
    int components;     /* 1, 2 or 3 */
    enum vl_dtype type;
    int per_frame;      /* 1: dataset is F x ...; 0: one field for all frames */
};
struct vl_xdmf {
    size_t nodes, cells, frames;
    enum vl_xdmf_topology topology;
    const double *times; /* frames values */
    int n_fields;
    const struct vl_xdmf_field *fields;
    const char *geometry_path; /* per-frame positions, e.g. "/fields/position", or NULL for the
                                  reference coordinates (/mesh/reference, z = 0) */
};
/* Writes DIR/result.xdmf atomically. */
int vl_xdmf_write(const char *dir, const struct vl_xdmf *x, struct vl_error *err);

/* Writes json to DIR/NAME atomically (tmp + fsync + rename), pretty-printed, real numbers with
 * 17 significant digits. */
int vl_json_write_atomic(const char *dir, const char *name, const json_t *j,
                         struct vl_error *err);

/* The job log (DIR/log.txt): line-buffered, each line prefixed by the elapsed wall time; lines
 * are also copied to `echo` when it is not NULL. */
struct vl_log;
int vl_log_open(const char *dir, FILE *echo, struct vl_log **out, struct vl_error *err);
void vl_log_printf(struct vl_log *log, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void vl_log_close(struct vl_log *log); /* NULL allowed */

#endif
