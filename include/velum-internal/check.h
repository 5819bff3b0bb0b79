/* SPDX-License-Identifier: MIT */
/* velum-internal/check.h (not installed): the unprefixed names of the error macros of
 * velum/common.h, kept as aliases while the tree moves to VL_CHECK / VL_FAIL_GOTO. */
#ifndef VELUM_INTERNAL_CHECK_H
#define VELUM_INTERNAL_CHECK_H

#include "velum/common.h"

#define CHECK(expr) VL_CHECK(expr)
#define FAIL(err, code, ...) VL_FAIL_GOTO(err, code, __VA_ARGS__)

#endif
