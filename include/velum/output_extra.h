/* SPDX-License-Identifier: MIT */
/* velum/output_extra.h: additions to output.h (which is fixed) used by other writers in the
 * output module (preview.svg) and by the tests.
 *
 * output.h stays the interface of record; these functions follow its conventions. */
#ifndef VELUM_OUTPUT_EXTRA_H
#define VELUM_OUTPUT_EXTRA_H

#include <stddef.h>
#include <stdint.h>

#include "velum/common.h"
#include "velum/files.h" /* vl_file_write_atomic, declared here before it moved to util/files.c */
#include "velum/output.h"

/* Longest path (directory + name) the output module builds; longer ones are VL_EIO. */
#define VL_OUT_PATH_MAX 4096

/* How many log lines could not be written to log.txt (each failure after the first is only
 * counted; the first is reported once on stderr). NULL gives 0. */
unsigned long vl_log_failures(const struct vl_log *log);

/* Frame `frame` of the frame dataset `src` (F x N [x C]) of the result being written, as a
 * dataset of its own at `path` (N [x C]; with component >= 0 only that component of the last
 * axis: N). An HDF5 virtual dataset mapped onto `src` in the same file: nothing is copied, and
 * `src` stays as it is. Used for the per-frame items of result.xdmf. */
int vl_h5_view(struct vl_h5 *h, const char *path, const char *src, size_t frame, int component,
               struct vl_error *err);

/* What result.xdmf needs inside result.h5 besides the contract's datasets, written before
 * vl_h5_publish(): under /xdmf, one view (vl_h5_view) per frame of every per-frame item, and
 * for a Polyvertex grid the vertex list 0..N-1. Call vl_xdmf_write() with the same description
 * after publishing. */
int vl_xdmf_views(struct vl_h5 *h, const struct vl_xdmf *x, struct vl_error *err);

/* /history with extra columns: the members of struct vl_history_row, then n_extra more f64
 * members named names[0 .. n_extra-1] whose values are extra[k * n_extra + j] for row k
 * (velum/reactions.h's columns). n_extra = 0 is vl_h5_history. Borrows everything. */
int vl_h5_history_columns(struct vl_h5 *h, const struct vl_history_row *rows, size_t n,
                          size_t n_extra, const char *const *names, const double *extra,
                          struct vl_error *err);

/* The frame journal of a run that writes checkpoints (velum/checkpoint.h): from this call on,
 * every frame written to h is also appended to DIR/.frames.journal. replay = 0 starts a new
 * journal; replay > 0 (a resumed run) first writes the frames of the journal's first `replay`
 * bytes (the length its checkpoint recorded) into h, then cuts it there and appends from there.
 * VL_ESPEC when the journal is shorter or corrupt. vl_h5_publish and vl_h5_abort close it and
 * leave it for a later resume; vl_h5_journal_remove removes it once the run has finished. */
int vl_h5_journal_open(struct vl_h5 *h, uint64_t replay, struct vl_error *err);
/* fsyncs the journal and gives its length (0 when there is none), for a checkpoint. */
int vl_h5_journal_sync(struct vl_h5 *h, uint64_t *length, struct vl_error *err);
void vl_h5_journal_remove(const char *dir);

#endif
