/* SPDX-License-Identifier: MIT */
/* fuzz_spec.c: libFuzzer target of the job-spec parser and validator (vl_scene_parse).
 *
 * Input: any bytes, handed to vl_scene_parse as the body of POST /v1/jobs would be. Besides
 * the sanitizers' own findings (overflow, use after free, leak, undefined behaviour) it checks
 * the parser's contract (velum/scene.h): VL_OK gives a scene with a normalized spec and no
 * problems; VL_ESPEC gives at least one problem, each with a JSON Pointer ("" or "/...") and a
 * message; nothing else but VL_ENOMEM is returned. A spec that passed is normalized
 * (defaults filled in), and the normalized text must pass again: what the daemon stores and the
 * solver re-reads cannot be refused the second time. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "velum/scene.h"

static void fail(const char *what, const uint8_t *data, size_t size)
{
    fprintf(stderr, "fuzz_spec: contract broken: %s (input %zu bytes)\n", what, size);
    (void)data;
    abort();
}

static void check_problems(const struct vl_problems *p, const uint8_t *data, size_t size)
{
    if (p->n == 0 && !p->oom)
        fail("VL_ESPEC without a problem", data, size);
    for (size_t i = 0; i < p->n; i++) {
        const char *ptr = p->items[i].pointer;
        const char *msg = p->items[i].message;
        if (ptr == NULL || msg == NULL || msg[0] == '\0')
            fail("problem without pointer or message", data, size);
        if (ptr[0] != '\0' && ptr[0] != '/')
            fail("pointer is not \"\" or /...", data, size);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    struct vl_scene *sc = NULL;
    struct vl_problems probs;
    struct vl_error err = {0};
    vl_problems_init(&probs);
    int rc = vl_scene_parse((const char *)data, size, &sc, &probs, &err);
    if (rc == VL_OK) {
        if (sc == NULL || sc->spec == NULL || probs.n != 0)
            fail("VL_OK without a scene or with problems", data, size);
        char *norm = json_dumps(sc->spec, JSON_COMPACT | JSON_REAL_PRECISION(17));
        if (norm == NULL)
            fail("normalized spec does not serialize", data, size);
        struct vl_scene *again = NULL;
        struct vl_problems p2;
        struct vl_error e2 = {0};
        vl_problems_init(&p2);
        int rc2 = vl_scene_parse(norm, strlen(norm), &again, &p2, &e2);
        if (rc2 != VL_OK) {
            fprintf(stderr, "normalized: %s\n", norm);
            for (size_t i = 0; i < p2.n; i++)
                fprintf(stderr, "  %s: %s\n", p2.items[i].pointer, p2.items[i].message);
            fail("the normalized spec of a valid spec is refused", data, size);
        }
        vl_scene_free(again);
        vl_problems_free(&p2);
        free(norm);
    } else if (rc == VL_ESPEC) {
        if (sc != NULL)
            fail("a scene returned with VL_ESPEC", data, size);
        check_problems(&probs, data, size);
    } else if (rc != VL_ENOMEM) {
        fprintf(stderr, "rc %d: %s\n", rc, err.msg);
        fail("unexpected status", data, size);
    }
    vl_scene_free(sc);
    vl_problems_free(&probs);
    return 0;
}
