/* SPDX-License-Identifier: MIT */
/* unit.h: a minimal unit-test harness. Each test binary has TEST(name) functions registered in
 * main via RUN(name); every failed expectation prints file:line and the values. The binary exits
 * 0 only when every expectation held, and prints one "ok N/N" or "FAIL" summary line. */
#ifndef VELUM_UNIT_H
#define VELUM_UNIT_H

#include <math.h>
#include <stdio.h>
#include <string.h>

static int unit_failed_checks;
static int unit_tests_run, unit_tests_failed;
static int unit_cur_failed;

#define EXPECT(cond)                                                                     \
    do {                                                                                 \
        if (!(cond)) {                                                                   \
            fprintf(stderr, "%s:%d: expected %s\n", __FILE__, __LINE__, #cond);          \
            unit_failed_checks++;                                                        \
            unit_cur_failed = 1;                                                         \
        }                                                                                \
    } while (0)

/* |a - b| <= tol * max(1, |b|) is NOT what this does: tol is absolute unless REL is used. */
#define EXPECT_NEAR(a, b, tol)                                                           \
    do {                                                                                 \
        double ua_ = (a), ub_ = (b), ut_ = (tol);                                        \
        if (!(fabs(ua_ - ub_) <= ut_)) {                                                 \
            fprintf(stderr, "%s:%d: %s = %.17g, expected %s = %.17g (tol %.3g)\n",       \
                    __FILE__, __LINE__, #a, ua_, #b, ub_, ut_);                          \
            unit_failed_checks++;                                                        \
            unit_cur_failed = 1;                                                         \
        }                                                                                \
    } while (0)

#define EXPECT_REL(a, b, rtol)                                                           \
    do {                                                                                 \
        double ua_ = (a), ub_ = (b), ut_ = (rtol);                                       \
        if (!(fabs(ua_ - ub_) <= ut_ * fabs(ub_))) {                                     \
            fprintf(stderr, "%s:%d: %s = %.17g, expected %s = %.17g (rel tol %.3g)\n",   \
                    __FILE__, __LINE__, #a, ua_, #b, ub_, ut_);                          \
            unit_failed_checks++;                                                        \
            unit_cur_failed = 1;                                                         \
        }                                                                                \
    } while (0)

#define TEST(name) static void test_##name(void)
#define RUN(name)                                                                        \
    do {                                                                                 \
        unit_cur_failed = 0;                                                             \
        test_##name();                                                                   \
        unit_tests_run++;                                                                \
        if (unit_cur_failed) {                                                           \
            unit_tests_failed++;                                                         \
            fprintf(stderr, "  FAIL %s\n", #name);                                       \
        }                                                                                \
    } while (0)

#define UNIT_END()                                                                       \
    do {                                                                                 \
        printf("%s: %d/%d tests ok\n", __FILE__, unit_tests_run - unit_tests_failed,     \
               unit_tests_run);                                                          \
        return unit_tests_failed ? 1 : 0;                                                \
    } while (0)

#endif
