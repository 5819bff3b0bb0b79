/* SPDX-License-Identifier: MIT */
/* srv_fault.c: VELUM_FAULT and VELUM_FAULT_COUNTS for velumd (see srv_fault.h). */
#include "srv_fault.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/fault.h"

static char counts_path[4096]; /* VELUM_FAULT_COUNTS, copied before it leaves the environment */

static void write_counts(void)
{
    FILE *f = fopen(counts_path, "w");
    if (f == NULL)
        return;
    for (int site = 1; site < VL_FAULT_SITES; site++)
        fprintf(f, "%s %ld\n", vl_fault_name(site), vl_fault_calls((enum vl_fault_site)site));
    fclose(f);
}

int srv_fault_from_env(void)
{
    const char *arm = getenv("VELUM_FAULT");
    if (arm != NULL && arm[0] != '\0' && vl_fault_arm_text(arm) != 0) {
        fprintf(stderr, "velumd: VELUM_FAULT=%s is not SITE:K (K >= 1)\n", arm);
        return -1;
    }
    const char *counts = getenv("VELUM_FAULT_COUNTS");
    if (counts != NULL && counts[0] != '\0' && strlen(counts) < sizeof counts_path) {
        memcpy(counts_path, counts, strlen(counts) + 1);
        atexit(write_counts);
    }
    unsetenv("VELUM_FAULT");
    unsetenv("VELUM_FAULT_COUNTS");
    return 0;
}
