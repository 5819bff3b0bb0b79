/* SPDX-License-Identifier: MIT */
/* test_srv_sweep.c: JSON Pointers (RFC 6901 escapes, array indices, missing locations),
 * sweep bodies (product and zip counts, the size limit, every malformed part named by its
 * pointer), the expansion order (last parameter fastest), and RFC 4180 quoting of the CSV
 * table. */
#include <stdlib.h>
#include <string.h>

#include "srv_sweep.h"
#include "unit.h"

TEST(pointers)
{
    json_error_t je;
    json_t *d = json_loads("{\"a/b\":{\"m~n\":[10,20,{\"x\":1}]},\"c\":0}", 0, &je);
    EXPECT(srv_json_pointer_get(d, "") == d);
    EXPECT(json_integer_value(srv_json_pointer_get(d, "/a~1b/m~0n/1")) == 20);
    EXPECT(json_integer_value(srv_json_pointer_get(d, "/a~1b/m~0n/2/x")) == 1);
    EXPECT(srv_json_pointer_get(d, "/a~1b/m~0n/3") == NULL);  /* past the end */
    EXPECT(srv_json_pointer_get(d, "/a~1b/m~0n/01") == NULL); /* leading zero */
    EXPECT(srv_json_pointer_get(d, "/a~1b/m~0n/-") == NULL);
    EXPECT(srv_json_pointer_get(d, "/a~2b") == NULL);         /* bad escape */
    EXPECT(srv_json_pointer_get(d, "c") == NULL);             /* no leading slash */
    EXPECT(srv_json_pointer_set(d, "/a~1b/m~0n/0", json_integer(7)) == 0);
    EXPECT(json_integer_value(srv_json_pointer_get(d, "/a~1b/m~0n/0")) == 7);
    EXPECT(srv_json_pointer_set(d, "/c", json_string("s")) == 0);
    EXPECT(strcmp(json_string_value(srv_json_pointer_get(d, "/c")), "s") == 0);
    EXPECT(srv_json_pointer_set(d, "/new", json_integer(1)) == -1); /* only existing ones */
    EXPECT(srv_json_pointer_set(d, "", json_integer(1)) == -1);
    json_decref(d);
}

static struct srv_sweep_plan *parse(const char *body, size_t max, json_t **errs)
{
    int syntax = 0;
    *errs = json_array();
    return srv_sweep_parse(body, strlen(body), max, *errs, &syntax);
}

static const char *first_ptr(json_t *errs)
{
    return json_string_value(json_object_get(json_array_get(errs, 0), "pointer"));
}

TEST(plans)
{
    json_t *e = NULL;
    const char *b = "{\"base\":{\"p\":1,\"q\":[0,0]},\"parameters\":["
                    "{\"pointer\":\"/p\",\"values\":[1,2,3]},"
                    "{\"pointer\":\"/q/1\",\"values\":[\"a\",\"b\"]}]}";
    struct srv_sweep_plan *p = parse(b, 100, &e);
    EXPECT(p != NULL && p->n_jobs == 6 && p->mode == SRV_SWEEP_PRODUCT);
    if (p != NULL) {
        json_t *vals = NULL;
        json_t *s = srv_sweep_spec(p, 1, &vals); /* (1, "b"): the last one varies fastest */
        char *t = json_dumps(s, JSON_COMPACT | JSON_SORT_KEYS);
        char *v = json_dumps(vals, JSON_COMPACT);
        EXPECT(strcmp(t, "{\"p\":1,\"q\":[0,\"b\"]}") == 0);
        EXPECT(strcmp(v, "[1,\"b\"]") == 0);
        free(t);
        free(v);
        json_decref(s);
        json_decref(vals);
        s = srv_sweep_spec(p, 4, &vals);
        EXPECT(json_integer_value(json_object_get(s, "p")) == 3);
        json_decref(s);
        json_decref(vals);
    }
    srv_sweep_plan_free(p);
    json_decref(e);
    p = parse(b, 5, &e);
    EXPECT(p == NULL && strcmp(first_ptr(e), "/parameters") == 0);
    json_decref(e);
    const char *z = "{\"base\":{\"p\":1,\"q\":2},\"mode\":\"zip\",\"parameters\":["
                    "{\"pointer\":\"/p\",\"values\":[1,2]},{\"pointer\":\"/q\",\"values\":[3,4]}]}";
    p = parse(z, 100, &e);
    EXPECT(p != NULL && p->n_jobs == 2 && p->mode == SRV_SWEEP_ZIP);
    srv_sweep_plan_free(p);
    json_decref(e);
}

TEST(bad_plans)
{
    static const char *cases[][2] = {
        {"{\"base\":{\"p\":1},\"parameters\":[{\"pointer\":\"/x\",\"values\":[1]}]}",
         "/parameters/0/pointer"},
        {"{\"base\":{\"p\":1},\"parameters\":[{\"pointer\":\"/p\",\"values\":[]}]}",
         "/parameters/0/values"},
        {"{\"base\":{\"p\":1},\"parameters\":[]}", "/parameters"},
        {"{\"base\":3,\"parameters\":[{\"pointer\":\"/p\",\"values\":[1]}]}", "/base"},
        {"{\"base\":{\"p\":1},\"mode\":\"cross\",\"parameters\":[{\"pointer\":\"/p\","
         "\"values\":[1]}]}", "/mode"},
        {"{\"base\":{\"p\":1},\"priority\":1001,\"parameters\":[{\"pointer\":\"/p\","
         "\"values\":[1]}]}", "/priority"},
        {"{\"base\":{\"p\":{\"a\":1}},\"parameters\":[{\"pointer\":\"/p\",\"values\":[1]},"
         "{\"pointer\":\"/p/a\",\"values\":[1]}]}", "/parameters/1/pointer"},
        {"{\"base\":{\"p\":1},\"extra\":1,\"parameters\":[{\"pointer\":\"/p\",\"values\":[1]}]}",
         "/extra"},
        {"{\"base\":{\"p\":1},\"callback_events\":[\"sometimes\"],\"parameters\":["
         "{\"pointer\":\"/p\",\"values\":[1]}]}", "/callback_events/0"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        json_t *e = NULL;
        struct srv_sweep_plan *p = parse(cases[i][0], 100, &e);
        EXPECT(p == NULL);
        const char *ptr = first_ptr(e);
        EXPECT(ptr != NULL && strcmp(ptr, cases[i][1]) == 0);
        if (ptr == NULL || strcmp(ptr, cases[i][1]) != 0)
            fprintf(stderr, "case %zu: %s\n", i, ptr ? ptr : "(none)");
        srv_sweep_plan_free(p);
        json_decref(e);
    }
}

TEST(csv)
{
    json_error_t je;
    json_t *t = json_loads("{\"columns\":[\"a\",\"b,c\",\"d\"],\"rows\":[{\"a\":\"x\\\"y\","
                           "\"b,c\":0.1,\"d\":null},{\"a\":[1,2],\"b,c\":3,\"d\":\"l1\\nl2\"}]}",
                           0, &je);
    size_t len = 0;
    char *s = srv_sweep_csv(t, &len);
    EXPECT(s != NULL && strlen(s) == len);
    EXPECT(s != NULL && strcmp(s, "a,\"b,c\",d\r\n\"x\"\"y\",0.10000000000000001,\r\n"
                                  "\"[1,2]\",3,\"l1\nl2\"\r\n") == 0);
    free(s);
    json_decref(t);
}

int main(void)
{
    RUN(pointers);
    RUN(plans);
    RUN(bad_plans);
    RUN(csv);
    UNIT_END();
}
