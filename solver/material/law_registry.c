/* SPDX-License-Identifier: MIT */
/* material/law_registry.c: the table of membrane laws (velum/law.h) and the names the spec
 * reader asks for (velum/scene.h: vl_law_name, vl_law_lookup).
 *
 * The table is build/gen/law_table.h, one VL_LAW_ENTRY(vl_law_NAME) per `const struct vl_law_def
 * vl_law_NAME = ` definition of solver/material/law_*.c (the Makefile writes it), in file-name
 * order. Laws with an id of scene.h keep it; the others are numbered VL_LAW_LAMINATE + 1 + k
 * (k counting them in table order), so ids stay fixed while the build does not change. */

#include <string.h>

#include "velum/law.h"

#define VL_LAW_ENTRY(sym) extern const struct vl_law_def sym;
#include "law_table.h"
#undef VL_LAW_ENTRY

static const struct vl_law_def *const table[] = {
#define VL_LAW_ENTRY(sym) &sym,
#include "law_table.h"
#undef VL_LAW_ENTRY
};

#define N_LAWS ((int)(sizeof table / sizeof table[0]))

int vl_law_count(void)
{
    return N_LAWS;
}

const struct vl_law_def *vl_law_at(int k)
{
    return k >= 0 && k < N_LAWS ? table[k] : NULL;
}

enum vl_law vl_law_id_at(int k)
{
    if (k < 0 || k >= N_LAWS)
        return VL_LAW_NONE;
    if (table[k]->id != VL_LAW_NONE)
        return table[k]->id;
    int extra = 0;
    for (int i = 0; i < k; i++)
        extra += table[i]->id == VL_LAW_NONE;
    return (enum vl_law)(VL_LAW_LAMINATE + 1 + extra);
}

const struct vl_law_def *vl_law_get(enum vl_law id)
{
    if (id == VL_LAW_NONE || id == VL_LAW_LAMINATE)
        return NULL;
    for (int k = 0; k < N_LAWS; k++) {
        if (vl_law_id_at(k) == id)
            return table[k];
    }
    return NULL;
}

enum vl_law vl_law_lookup(const char *name)
{
    for (int k = 0; name != NULL && k < N_LAWS; k++) {
        if (strcmp(name, table[k]->name) == 0)
            return vl_law_id_at(k);
    }
    return VL_LAW_NONE;
}

const char *vl_law_name(enum vl_law l)
{
    if (l == VL_LAW_LAMINATE)
        return "laminate";
    const struct vl_law_def *law = vl_law_get(l);
    return law != NULL ? law->name : "?";
}
