/* SPDX-License-Identifier: MIT */
/* scene/model_registry.c: the table of models (velum/model.h).
 *
 * The table is build/gen/model_table.h, one VL_MODEL_ENTRY(vl_model_NAME) per `const struct
 * vl_model_def vl_model_NAME = ` definition of solver/models/ *.c (the Makefile writes it), in
 * file-name order. The spec layer holds the interface and the lookups; the entries live with the
 * models, one layer up, and are linked in: the spec reader names no model. Models with an id of
 * scene.h keep it; the others are numbered VL_MODEL_PERIDYNAMIC + 1 + k (k counting them in table
 * order), as the law registry numbers its laws. */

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

enum vl_model vl_model_id_at(int k)
{
    if (k < 0 || k >= N_MODELS)
        return VL_MODEL_NONE;
    if (table[k]->id != VL_MODEL_NONE)
        return table[k]->id;
    int extra = 0;
    for (int i = 0; i < k; i++)
        extra += table[i]->id == VL_MODEL_NONE;
    return (enum vl_model)(VL_MODEL_PERIDYNAMIC + 1 + extra);
}

const struct vl_model_def *vl_model_get(enum vl_model id)
{
    for (int k = 0; id != VL_MODEL_NONE && k < N_MODELS; k++) {
        if (vl_model_id_at(k) == id)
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

enum vl_model vl_model_id(const char *name)
{
    for (int k = 0; name != NULL && k < N_MODELS; k++) {
        if (strcmp(name, table[k]->name) == 0)
            return vl_model_id_at(k);
    }
    return VL_MODEL_NONE;
}

double vl_spec_num(const json_t *o, const char *key, double dflt)
{
    const json_t *v = json_object_get(o, key);
    return json_is_number(v) ? json_number_value(v) : dflt;
}

const char *vl_spec_str(const json_t *o, const char *key)
{
    return json_string_value(json_object_get(o, key));
}
