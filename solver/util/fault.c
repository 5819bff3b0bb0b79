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
    "file_fsync", "file_rename", "sqlite_prepare", "sqlite_step", "sqlite_commit", "h5_direct"};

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

/* One "SITE:K" item of text ending at *end (a comma or the end): its site and K, or -1. */
static int parse_item(const char *text, const char **end, int *site, long *k)
{
    const char *colon = strchr(text, ':');
    if (colon == NULL || colon - text >= 32)
        return -1;
    char name[32];
    memcpy(name, text, (size_t)(colon - text));
    name[colon - text] = '\0';
    *site = vl_fault_site_named(name);
    char *e = NULL;
    *k = strtol(colon + 1, &e, 10);
    if (*site == 0 || e == colon + 1 || (*e != '\0' && *e != ',') || *k <= 0)
        return -1;
    *end = e;
    return 0;
}

int vl_fault_arm_text(const char *text)
{
    int site[VL_FAULT_SITES];
    long k[VL_FAULT_SITES];
    int n = 0;
    if (text == NULL)
        return -1;
    for (const char *t = text; t != NULL; n++) {
        const char *end = NULL;
        if (n == VL_FAULT_SITES || parse_item(t, &end, &site[n], &k[n]) != 0)
            return -1;
        t = *end == ',' ? end + 1 : NULL;
    }
    for (int i = 0; i < n; i++)
        vl_fault_arm((enum vl_fault_site)site[i], k[i]);
    return 0;
}
