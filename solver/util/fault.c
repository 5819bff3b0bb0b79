/* SPDX-License-Identifier: MIT */
/* util/fault.c: the fault-injection sites of velum/fault.h: one counter and one armed index per
 * site, atomic because allocations also happen inside parallel regions. */
#include "velum/fault.h"

#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

static atomic_long calls[VL_FAULT_SITES];
static atomic_long armed[VL_FAULT_SITES]; /* 0: never fail */

static const char *const names[VL_FAULT_SITES] = {
    NULL,         "alloc",          "h5_create",   "h5_write",     "h5_close",     "file_write",
    "file_fsync", "file_rename", "sqlite_prepare", "sqlite_step", "sqlite_commit"};

int vl_fault_sim(enum vl_fault_site site)
{
    if ((int)site <= 0 || (int)site >= VL_FAULT_SITES)
        return 0;
    long n = atomic_fetch_add_explicit(&calls[site], 1, memory_order_relaxed) + 1;
    long k = atomic_load_explicit(&armed[site], memory_order_relaxed);
    return k > 0 && n >= k;
}

void vl_fault_arm(enum vl_fault_site site, long k)
{
    if ((int)site <= 0 || (int)site >= VL_FAULT_SITES)
        return;
    atomic_store(&calls[site], 0);
    atomic_store(&armed[site], k > 0 ? k : 0);
}

long vl_fault_calls(enum vl_fault_site site)
{
    if ((int)site <= 0 || (int)site >= VL_FAULT_SITES)
        return 0;
    return atomic_load(&calls[site]);
}

const char *vl_fault_name(int site)
{
    return site > 0 && site < VL_FAULT_SITES ? names[site] : NULL;
}

int vl_fault_site_named(const char *name)
{
    for (int s = 1; name != NULL && s < VL_FAULT_SITES; s++)
        if (strcmp(names[s], name) == 0)
            return s;
    return 0;
}

int vl_fault_arm_text(const char *text)
{
    const char *colon = text != NULL ? strchr(text, ':') : NULL;
    if (colon == NULL || colon - text >= 32)
        return -1;
    char name[32];
    memcpy(name, text, (size_t)(colon - text));
    name[colon - text] = '\0';
    int site = vl_fault_site_named(name);
    char *end = NULL;
    long k = strtol(colon + 1, &end, 10);
    if (site == 0 || end == colon + 1 || *end != '\0' || k <= 0)
        return -1;
    vl_fault_arm((enum vl_fault_site)site, k);
    return 0;
}
