/* SPDX-License-Identifier: MIT */
/* test_error_trace.c: the error trace of velum/common.h (issue 18: one error convention with a
 * trace). VL_FAIL records where a failure was raised (function and line) as the first frame;
 * every VL_CHECK it passes adds its own; vl_error_trace writes the chain innermost first. The
 * lines are taken with __LINE__ on the same source line as the macro, so a frame that records
 * the wrong line or function fails the comparison. */
#include "velum/common.h"

#include <stdio.h>
#include <string.h>

#include "unit.h"

static int line_raise, line_mid, line_top, line_local;

static int leaf(int code, struct vl_error *err)
{
    line_raise = __LINE__; return VL_FAIL(err, code, "leaf failed with %d", code);
}

static int mid(struct vl_error *err)
{
    int rc = VL_OK;
    line_mid = __LINE__; VL_CHECK(leaf(VL_EIO, err));
cleanup:
    return rc;
}

static int top(struct vl_error *err)
{
    int rc = VL_OK;
    line_top = __LINE__; VL_CHECK(mid(err));
cleanup:
    return rc;
}

/* the record is a local struct (not a pointer): VL_CHECK takes its address */
static int with_local(char *msg, size_t size)
{
    int rc = VL_OK;
    struct vl_error err = {0};
    line_local = __LINE__; VL_CHECK(mid(&err));
cleanup:
    vl_error_trace(&err, msg, size);
    return rc;
}

/* depth calls deep, each through a VL_CHECK */
static int deep(int depth, struct vl_error *err)
{
    int rc = VL_OK;
    if (depth == 0)
        return leaf(VL_ENOMEM, err);
    VL_CHECK(deep(depth - 1, err));
cleanup:
    return rc;
}

TEST(chain)
{
    struct vl_error err = {0};
    EXPECT(top(&err) == VL_EIO);
    EXPECT(err.code == VL_EIO);
    EXPECT(strcmp(err.msg, "leaf failed with 4") == 0);
    EXPECT(err.line == line_raise);
    EXPECT(err.n_frames == 3);
    char want[256], got[256];
    snprintf(want, sizeof want, "leaf:%d <- mid:%d <- top:%d", line_raise, line_mid, line_top);
    vl_error_trace(&err, got, sizeof got);
    if (strcmp(want, got) != 0)
        fprintf(stderr, "trace \"%s\", expected \"%s\"\n", got, want);
    EXPECT(strcmp(want, got) == 0);
}

TEST(local_record)
{
    char want[256], got[256];
    EXPECT(with_local(got, sizeof got) == VL_EIO);
    snprintf(want, sizeof want, "leaf:%d <- mid:%d <- with_local:%d", line_raise, line_mid,
             line_local);
    EXPECT(strcmp(want, got) == 0);
}

TEST(first_failure_kept)
{
    struct vl_error err = {0};
    EXPECT(leaf(VL_EIO, &err) == VL_EIO);
    /* a second raise into the same record returns its code but keeps the root cause */
    EXPECT(leaf(VL_ENOMEM, &err) == VL_ENOMEM);
    EXPECT(err.code == VL_EIO && strcmp(err.msg, "leaf failed with 4") == 0);
    EXPECT(err.n_frames == 1);
}

TEST(bounded)
{
    struct vl_error err = {0};
    EXPECT(deep(20, &err) == VL_ENOMEM);
    /* 1 raise + 20 checks: the first VL_ERR_FRAMES kept, the rest counted */
    EXPECT(err.n_frames == VL_ERR_FRAMES);
    EXPECT(err.frames_lost == 21 - VL_ERR_FRAMES);
    char got[VL_ERR_FRAMES * 48];
    vl_error_trace(&err, got, sizeof got);
    char tail[64];
    snprintf(tail, sizeof tail, " <- ... (%d more)", 21 - VL_ERR_FRAMES);
    EXPECT(strlen(got) > strlen(tail) && strcmp(got + strlen(got) - strlen(tail), tail) == 0);
    /* a buffer too small for the chain is truncated, never overrun */
    char small[12];
    memset(small, 'x', sizeof small);
    vl_error_trace(&err, small, sizeof small);
    EXPECT(strlen(small) == sizeof small - 1);
}

TEST(no_record)
{
    /* NULL records and records without a failure take no frame */
    EXPECT(vl_error_frame(NULL, VL_EIO, "f", 1) == VL_EIO);
    EXPECT(leaf(VL_EIO, NULL) == VL_EIO);
    struct vl_error err = {0};
    EXPECT(vl_error_frame(&err, VL_EIO, "f", 1) == VL_EIO);
    EXPECT(err.n_frames == 0);
    char got[16] = "junk";
    EXPECT(strcmp(vl_error_trace(&err, got, sizeof got), "") == 0);
}

int main(void)
{
    RUN(chain);
    RUN(local_record);
    RUN(first_failure_kept);
    RUN(bounded);
    RUN(no_record);
    UNIT_END();
}
