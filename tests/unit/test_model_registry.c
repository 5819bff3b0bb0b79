/* SPDX-License-Identifier: MIT */
/* test_model_registry.c: the model registry (velum/model.h) against the job-spec schema and
 * against what the spec reader makes of a spec of each model.
 *
 * The schema's "model" enum and the registry name the same models both ways; every entry is
 * complete (in libvelum.a its run is linked; velumd's library leaves it NULL, which
 * tests/specs/test_velumd_link.sh covers); ids round trip; and a minimal valid spec of each
 * model parses into a scene of that model whose default output fields are the model's own plus
 * position and displacement, and whose memory estimate names the model's sizing member. */

#include <jansson.h>
#include <string.h>

#include "unit.h"
#include "velum/model.h"
#include "velum/scene_limits.h"

TEST(schema_and_registry_agree)
{
    json_error_t e;
    json_t *s = json_loads(vl_scene_schema_text(), 0, &e);
    EXPECT(s != NULL);
    const json_t *en =
        json_object_get(json_object_get(json_object_get(s, "properties"), "model"), "enum");
    EXPECT(json_array_size(en) == (size_t)vl_model_count());
    size_t i;
    const json_t *v;
    json_array_foreach(en, i, v) {
        const struct vl_model_def *m = vl_model_lookup(json_string_value(v));
        if (m == NULL)
            fprintf(stderr, "schema model \"%s\" has no registry entry\n", json_string_value(v));
        EXPECT(m != NULL);
    }
    for (int k = 0; k < vl_model_count(); k++) {
        int found = 0;
        json_array_foreach(en, i, v) {
            found += strcmp(json_string_value(v), vl_model_at(k)->name) == 0;
        }
        EXPECT(found == 1);
    }
    json_decref(s);
}

TEST(entries_complete)
{
    EXPECT(vl_model_count() >= 2);
    for (int k = 0; k < vl_model_count(); k++) {
        const struct vl_model_def *m = vl_model_at(k);
        EXPECT(m->name != NULL && m->validate != NULL && m->bytes_estimate != NULL &&
               m->size_pointer != NULL && m->fields != NULL && m->run != NULL);
        EXPECT((m->clamp_min_depth == NULL) == (m->clamp_default_depth == NULL));
        enum vl_model id = vl_model_id_at(k);
        EXPECT(id != VL_MODEL_NONE && (m->id == VL_MODEL_NONE || m->id == id));
        EXPECT(vl_model_get(id) == m);
        EXPECT(vl_model_lookup(m->name) == m);
        EXPECT(vl_model_id(m->name) == id);
        for (int j = 0; j < k; j++)
            EXPECT(vl_model_id_at(j) != id);
    }
    EXPECT(vl_model_lookup("no_such_model") == NULL && vl_model_lookup(NULL) == NULL);
    EXPECT(vl_model_id("no_such_model") == VL_MODEL_NONE && vl_model_id(NULL) == VL_MODEL_NONE);
    EXPECT(vl_model_get(VL_MODEL_NONE) == NULL && vl_model_id_at(vl_model_count()) == VL_MODEL_NONE);
}

static const char *const specs[] = {
    "{\"model\": \"membrane\", \"geometry\": {\"shape\": \"rectangle\", \"width\": 1,"
    " \"height\": 1, \"cells\": [4, 4]}, \"material\": {\"law\": \"neo_hookean\","
    " \"shear_modulus\": 1e5, \"thickness\": 1e-3}}",
    "{\"model\": \"peridynamic\", \"geometry\": {\"shape\": \"rectangle\", \"width\": 0.1,"
    " \"height\": 0.1, \"spacing\": 0.01}, \"material\": {\"law\": \"bond_based\","
    " \"young\": 1e9, \"density\": 1000, \"thickness\": 1e-3},"
    " \"solver\": {\"end_time\": 1e-5}}",
};

TEST(scenes_ask_their_model)
{
    for (size_t k = 0; k < sizeof specs / sizeof specs[0]; k++) {
        struct vl_problems probs;
        vl_problems_init(&probs);
        struct vl_error err;
        memset(&err, 0, sizeof err);
        struct vl_scene *s = NULL;
        int rc = vl_scene_parse(specs[k], strlen(specs[k]), &s, &probs, &err);
        for (size_t i = 0; i < probs.n; i++)
            fprintf(stderr, "%s: %s\n", probs.items[i].pointer, probs.items[i].message);
        EXPECT(rc == VL_OK);
        if (rc == VL_OK) {
            const struct vl_model_def *m = vl_model_get(s->model);
            EXPECT(m != NULL);
            unsigned want = VL_FIELD_POSITION | VL_FIELD_DISPLACEMENT | m->fields(s);
            EXPECT(s->output.fields == want);
            const char *ptr = NULL;
            double bytes = vl_scene_memory_estimate(s, &ptr);
            EXPECT(ptr == m->size_pointer);
            EXPECT(bytes == VL_RUN_BASE_BYTES + m->bytes_estimate(s));
            EXPECT(m->bytes_estimate(s) > 0);
        }
        vl_scene_free(s);
        vl_problems_free(&probs);
    }
}

int main(void)
{
    RUN(schema_and_registry_agree);
    RUN(entries_complete);
    RUN(scenes_ask_their_model);
    UNIT_END();
}
