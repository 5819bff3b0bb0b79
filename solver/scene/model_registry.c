/* SPDX-License-Identifier: MIT */
/* scene/model_registry.c: the table of models (velum/model.h).
 *
 * The table is build/gen/model_table.h, one VL_MODEL_ENTRY(vl_model_NAME) per `const struct
 * vl_model_def vl_model_NAME = ` definition of solver/models/ *.c (the Makefile writes it), in
 * file-name order. The spec layer holds the interface and the lookups; the entries live with the
 * models, one layer up, and are linked in: the spec reader names no model. */

#include <string.h>

#include "velum/model.h"

#define VL_MODEL_ENTRY(sym) extern const struct vl_model_def sym;
#include "model_table.h"
#undef VL_MODEL_ENTRY

static const struct vl_model_def *const table[] = {
#define VL_MODEL_ENTRY(sym) &sym,
#include "model_table.h"
#undef VL_MODEL_ENTRY
};

#define N_MODELS ((int)(sizeof table / sizeof table[0]))

int vl_model_count(void)
{
    return N_MODELS;
}

const struct vl_model_def *vl_model_at(int k)
{
    return k >= 0 && k < N_MODELS ? table[k] : NULL;
}

const struct vl_model_def *vl_model_get(enum vl_model id)
{
    for (int k = 0; k < N_MODELS; k++) {
        if (table[k]->id == id)
            return table[k];
    }
    return NULL;
}

const struct vl_model_def *vl_model_lookup(const char *name)
{
    for (int k = 0; name != NULL && k < N_MODELS; k++) {
        if (strcmp(name, table[k]->name) == 0)
            return table[k];
    }
    return NULL;
}
