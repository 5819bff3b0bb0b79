/* SPDX-License-Identifier: MIT */
/* velum/output_extra.h: additions to output.h (which is fixed) used by other writers in the
 * output module (preview.svg) and by the tests.
 *
 * output.h stays the interface of record; these functions follow its conventions. */
#ifndef VELUM_OUTPUT_EXTRA_H
#define VELUM_OUTPUT_EXTRA_H

#include <stddef.h>

#include "velum/common.h"
#include "velum/files.h" /* vl_file_write_atomic, declared here before it moved to util/files.c */
#include "velum/output.h"

/* Longest path (directory + name) the output module builds; longer ones are VL_EIO. */
#define VL_OUT_PATH_MAX 4096

/* How many log lines could not be written to log.txt (each failure after the first is only
 * counted; the first is reported once on stderr). NULL gives 0. */
unsigned long vl_log_failures(const struct vl_log *log);

#endif
