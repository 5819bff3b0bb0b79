/* SPDX-License-Identifier: MIT */
/* scene/jschema.c: JSON Schema (draft 2020-12 subset) validation with default filling.
 *
 * The job-spec schema is the single source of truth for the structure of a spec: the daemon
 * serves it, python3-jsonschema checks the test corpus with it, and this validator applies it in
 * C, so the three cannot drift. Cross-field rules a schema cannot state live in scene.c.
 *
 * The schema document is compiled once into a tree of nodes (one per subschema object, $refs
 * resolved to their node, keyword values decoded: type masks, bounds, property tables with their
 * keys hashed), and a spec is validated by walking that tree: no keyword is looked up by name
 * while a spec is checked. JSON Pointers of problems are built only when a problem is reported,
 * from a chain of (parent, member) links on the stack. */
#include "jschema.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define JS_MAX_DEPTH 64
#define JS_LOCAL_PROPS 32 /* the members' table of an object is on the stack up to this size */

enum { N_ANY, N_TRUE, N_FALSE, N_SCHEMA }; /* a non-object schema, true, false, an object */

/* The instance types a "type" keyword accepts (a bit each; integers also count as numbers). */
enum {
    T_OBJECT = 1,
    T_ARRAY = 2,
    T_STRING = 4,
    T_NUMBER = 8,
    T_INTEGER = 16,
    T_BOOLEAN = 32,
    T_NULL = 64
};

/* What of the numeric and size keywords a node has. */
enum {
    K_MIN = 1,
    K_XMIN = 2,
    K_MAX = 4,
    K_XMAX = 8,
    K_MIN_ITEMS = 16,
    K_MAX_ITEMS = 32,
    K_MIN_LEN = 64,
    K_MAX_LEN = 128
};

struct jnode;

struct jprop {
    const char *key;
    size_t len;
    uint32_t hash;
    const struct jnode *sub;
    json_t *dflt; /* the "default" of sub itself when sub is an object */
};

struct jreq {
    const char *key;
    size_t len;
    int prop; /* its index in the node's properties, -1 when it has none */
};

struct jlist {
    int present; /* the keyword is there (an empty or malformed list still counts) */
    size_t n;
    const struct jnode **v;
};

/* One subschema, compiled. */
struct jnode {
    int kind;
    const json_t *xmsg;
    int has_ref;
    const struct jnode *ref; /* NULL when the $ref does not resolve */
    const json_t *type;      /* for the message */
    unsigned type_mask;
    const json_t *enum_; /* for the message */
    size_t n_enum;
    const json_t **enum_v;
    const json_t *konst;
    unsigned bounds; /* K_* */
    double minimum, xminimum, maximum, xmaximum;
    long long min_items, max_items, min_length, max_length;
    int has_props;
    size_t n_props;
    struct jprop *props;
    uint32_t pmask;      /* property hash slots - 1 */
    int *pslot;          /* property index per slot, -1 empty */
    size_t n_req;
    struct jreq *req;
    const struct jnode *addl; /* NULL: no additionalProperties */
    int addl_false;
    const struct jnode *items;
    struct jlist all_of, any_of, one_of;
    const struct jnode *not_, *if_, *then_, *else_;
    int disc; /* a condition on one member alone (mark_discriminators) */
};

/* Compiled schema memory comes from a chain of blocks freed together. */
struct arena {
    struct arena *next;
    size_t used, cap;
    unsigned char *mem;
};

/* A compiled schema: a node per object of the document (found by the object's address in an
 * open-addressing table; the document is immutable while the compiled form lives). */
struct vl_jschema {
    const json_t *root;
    size_t mask;          /* address table slots - 1 */
    const json_t **addr;  /* the object of each slot (NULL: empty) */
    struct jnode **node;  /* its node */
    struct jnode any, yes, no;
    struct arena *arena;
    int oom;
};

/* The JSON Pointer of an instance value: its member key (or array index) below up. */
struct jptr {
    const struct jptr *up; /* NULL: the document itself */
    const char *key;       /* NULL: an array element */
    size_t index;
};

struct js {
    struct vl_problems *probs;
    int depth;
};

static int check(struct js *c, const struct jnode *n, json_t *inst, const struct jptr *ptr,
                 int collect, int fill);

/* ---- compilation ---- */

static void *arena_alloc(struct vl_jschema *t, size_t size)
{
    size = (size + 15) & ~(size_t)15;
    struct arena *a = t->arena;
    if (a == NULL || a->cap - a->used < size) {
        size_t cap = size > 65536 ? size : 65536;
        a = malloc(sizeof *a + cap);
        if (a == NULL) {
            t->oom = 1;
            return NULL;
        }
        a->next = t->arena;
        a->used = 0;
        a->cap = cap;
        a->mem = (unsigned char *)(a + 1);
        t->arena = a;
    }
    void *p = a->mem + a->used;
    a->used += size;
    memset(p, 0, size);
    return p;
}

static uint32_t key_hash(const char *s, size_t n)
{
    uint32_t h = 2166136261u; /* FNV-1a */
    for (size_t i = 0; i < n; i++)
        h = (h ^ (unsigned char)s[i]) * 16777619u;
    return h;
}

static size_t addr_hash(const json_t *p, size_t mask)
{
    return (size_t)(((uint64_t)(uintptr_t)p * 0x9E3779B97F4A7C15ull) >> 29) & mask;
}

/* The slot of object v in the address table (its own or the empty one it would take). */
static size_t addr_slot(const struct vl_jschema *t, const json_t *v)
{
    size_t h = addr_hash(v, t->mask);
    while (t->addr[h] != NULL && t->addr[h] != v)
        h = (h + 1) & t->mask;
    return h;
}

/* The node of a schema value: its compiled object, or one of the three shared ones. */
static const struct jnode *node_of(const struct vl_jschema *t, const json_t *v)
{
    if (json_is_true(v))
        return &t->yes;
    if (json_is_false(v))
        return &t->no;
    if (!json_is_object(v))
        return &t->any;
    size_t h = addr_slot(t, v);
    return t->addr[h] == v ? t->node[h] : &t->any;
}

static size_t count_objects(const json_t *v)
{
    size_t n = 0, i;
    const char *key;
    const json_t *e;
    if (json_is_object(v)) {
        n++;
        json_object_foreach((json_t *)v, key, e)
            n += count_objects(e);
    } else if (json_is_array(v)) {
        json_array_foreach(v, i, e)
            n += count_objects(e);
    }
    return n;
}

/* Gives every object of the document its (still empty) node. */
static void place_objects(struct vl_jschema *t, const json_t *v)
{
    size_t i;
    const char *key;
    const json_t *e;
    if (json_is_object(v)) {
        size_t h = addr_slot(t, v);
        if (t->addr[h] == NULL) {
            t->addr[h] = v;
            t->node[h] = arena_alloc(t, sizeof(struct jnode));
            if (t->node[h] == NULL)
                return;
        }
        json_object_foreach((json_t *)v, key, e)
            place_objects(t, e);
    } else if (json_is_array(v)) {
        json_array_foreach(v, i, e)
            place_objects(t, e);
    }
}

/* Resolves a local reference "#/a/b" (RFC 6901 unescaping) in the root schema. */
static const json_t *resolve_ref(const json_t *root, const char *ref)
{
    if (ref[0] != '#')
        return NULL;
    const json_t *node = root;
    const char *p = ref + 1;
    char tok[128];
    while (*p == '/') {
        p++;
        size_t n = 0;
        while (*p && *p != '/' && n + 1 < sizeof tok) {
            if (p[0] == '~' && p[1] == '0') {
                tok[n++] = '~';
                p += 2;
            } else if (p[0] == '~' && p[1] == '1') {
                tok[n++] = '/';
                p += 2;
            } else {
                tok[n++] = *p++;
            }
        }
        tok[n] = '\0';
        if (json_is_object(node)) {
            node = json_object_get(node, tok);
        } else if (json_is_array(node)) {
            node = json_array_get(node, (size_t)strtoul(tok, NULL, 10));
        } else {
            return NULL;
        }
        if (node == NULL)
            return NULL;
    }
    return node;
}

static unsigned type_bit(const char *t)
{
    static const char *const names[] = {"object", "array",   "string", "number",
                                        "integer", "boolean", "null"};
    for (unsigned i = 0; t != NULL && i < sizeof names / sizeof names[0]; i++) {
        if (strcmp(t, names[i]) == 0)
            return 1u << i;
    }
    return 0; /* an unknown type name matches nothing */
}

static unsigned type_mask_of(const json_t *type)
{
    if (json_is_string(type))
        return type_bit(json_string_value(type));
    unsigned m = 0;
    size_t i;
    const json_t *e;
    json_array_foreach(type, i, e)
        m |= type_bit(json_string_value(e));
    return m;
}

static void compile_list(struct vl_jschema *t, const json_t *v, struct jlist *l)
{
    l->present = v != NULL;
    l->n = json_array_size(v);
    if (l->n == 0)
        return;
    l->v = arena_alloc(t, l->n * sizeof *l->v);
    for (size_t i = 0; l->v != NULL && i < l->n; i++)
        l->v[i] = node_of(t, json_array_get(v, i));
}

static void compile_enum(struct vl_jschema *t, struct jnode *n, const json_t *en)
{
    n->enum_ = en;
    n->n_enum = json_array_size(en);
    if (n->n_enum == 0)
        return;
    n->enum_v = arena_alloc(t, n->n_enum * sizeof *n->enum_v);
    for (size_t i = 0; n->enum_v != NULL && i < n->n_enum; i++)
        n->enum_v[i] = json_array_get(en, i);
}

static void compile_bounds(struct jnode *n, const json_t *s)
{
    static const char *const num[] = {"minimum", "exclusiveMinimum", "maximum",
                                      "exclusiveMaximum"};
    static const char *const size[] = {"minItems", "maxItems", "minLength", "maxLength"};
    double *nv[] = {&n->minimum, &n->xminimum, &n->maximum, &n->xmaximum};
    long long *sv[] = {&n->min_items, &n->max_items, &n->min_length, &n->max_length};
    for (int i = 0; i < 4; i++) {
        const json_t *k = json_object_get(s, num[i]);
        if (k != NULL) {
            n->bounds |= K_MIN << i;
            *nv[i] = json_number_value(k);
        }
        k = json_object_get(s, size[i]);
        if (k != NULL) {
            n->bounds |= K_MIN_ITEMS << i;
            *sv[i] = (long long)json_integer_value(k);
        }
    }
}

/* The property table of n: the members of "properties" in order, and their keys hashed. */
static void compile_props(struct vl_jschema *t, struct jnode *n, const json_t *props)
{
    n->has_props = props != NULL;
    n->n_props = json_is_object(props) ? json_object_size(props) : 0;
    if (n->n_props == 0)
        return;
    uint32_t cap = 4;
    while (cap < 2 * n->n_props)
        cap *= 2;
    n->props = arena_alloc(t, n->n_props * sizeof *n->props);
    n->pslot = arena_alloc(t, cap * sizeof *n->pslot);
    if (n->props == NULL || n->pslot == NULL)
        return;
    n->pmask = cap - 1;
    for (uint32_t s = 0; s < cap; s++)
        n->pslot[s] = -1;
    size_t i = 0;
    const char *key;
    json_t *sub;
    json_object_foreach((json_t *)props, key, sub) {
        struct jprop *p = &n->props[i];
        p->key = key;
        p->len = strlen(key);
        p->hash = key_hash(key, p->len);
        p->sub = node_of(t, sub);
        p->dflt = json_is_object(sub) ? json_object_get(sub, "default") : NULL;
        uint32_t s = p->hash & n->pmask;
        while (n->pslot[s] >= 0)
            s = (s + 1) & n->pmask;
        n->pslot[s] = (int)i++;
    }
}

/* The index of key in n's properties, or -1. */
static int prop_index(const struct jnode *n, const char *key, size_t len)
{
    if (n->n_props == 0)
        return -1;
    uint32_t h = key_hash(key, len);
    for (uint32_t s = h & n->pmask;; s = (s + 1) & n->pmask) {
        int i = n->pslot[s];
        if (i < 0)
            return -1;
        const struct jprop *p = &n->props[i];
        if (p->hash == h && p->len == len && memcmp(p->key, key, len) == 0)
            return i;
    }
}

static void compile_required(struct vl_jschema *t, struct jnode *n, const json_t *req)
{
    size_t m = json_array_size(req);
    if (m == 0)
        return;
    n->req = arena_alloc(t, m * sizeof *n->req);
    if (n->req == NULL)
        return;
    for (size_t i = 0; i < m; i++) {
        const char *key = json_string_value(json_array_get(req, i));
        if (key == NULL)
            continue; /* not a key name: nothing can be required by it */
        struct jreq *r = &n->req[n->n_req++];
        r->key = key;
        r->len = strlen(key);
        r->prop = prop_index(n, key, r->len);
    }
}

static void compile_node(struct vl_jschema *t, struct jnode *n, const json_t *s)
{
    n->kind = N_SCHEMA;
    n->xmsg = json_object_get(s, "x-message");
    const json_t *ref = json_object_get(s, "$ref");
    n->has_ref = ref != NULL;
    if (json_is_string(ref)) {
        const json_t *target = resolve_ref(t->root, json_string_value(ref));
        n->ref = target != NULL ? node_of(t, target) : NULL;
    }
    n->type = json_object_get(s, "type");
    n->type_mask = type_mask_of(n->type);
    const json_t *en = json_object_get(s, "enum");
    if (en != NULL)
        compile_enum(t, n, en);
    n->konst = json_object_get(s, "const");
    compile_bounds(n, s);
    compile_props(t, n, json_object_get(s, "properties"));
    compile_required(t, n, json_object_get(s, "required"));
    const json_t *addl = json_object_get(s, "additionalProperties");
    if (addl != NULL) {
        n->addl = node_of(t, addl);
        n->addl_false = json_is_false(addl);
    }
    const json_t *items = json_object_get(s, "items");
    n->items = items != NULL ? node_of(t, items) : NULL;
    compile_list(t, json_object_get(s, "allOf"), &n->all_of);
    compile_list(t, json_object_get(s, "anyOf"), &n->any_of);
    compile_list(t, json_object_get(s, "oneOf"), &n->one_of);
    const json_t *k;
    n->not_ = (k = json_object_get(s, "not")) != NULL ? node_of(t, k) : NULL;
    n->if_ = (k = json_object_get(s, "if")) != NULL ? node_of(t, k) : NULL;
    n->then_ = (k = json_object_get(s, "then")) != NULL ? node_of(t, k) : NULL;
    n->else_ = (k = json_object_get(s, "else")) != NULL ? node_of(t, k) : NULL;
}

/* 1 when n has no keyword outside mask (bits: 1 properties, 2 required, 4 const, 8 enum). */
static int only_keywords(const struct jnode *n, unsigned mask)
{
    if (n->kind != N_SCHEMA || n->xmsg != NULL || n->has_ref || n->type != NULL ||
        n->bounds != 0 || n->addl != NULL || n->items != NULL || n->all_of.present ||
        n->any_of.present || n->one_of.present || n->not_ != NULL || n->if_ != NULL ||
        n->then_ != NULL || n->else_ != NULL)
        return 0;
    return ((mask & 1) || (!n->has_props && n->n_props == 0)) && ((mask & 2) || n->n_req == 0) &&
           ((mask & 4) || n->konst == NULL) && ((mask & 8) || n->enum_ == NULL);
}

/* Marks the `if` schemas that test one member against a const or an enum and nothing else
 * ({"properties": {"type": {"const": "arc"}}, "required": ["type"]}: 31 of the schema's 41),
 * which cond_holds() answers from one look-up of that member instead of a walk. Needs every
 * node compiled. */
static void mark_discriminators(struct vl_jschema *t)
{
    for (size_t h = 0; h <= t->mask; h++) {
        struct jnode *n = t->addr[h] != NULL ? t->node[h] : NULL;
        if (n == NULL || !only_keywords(n, 3) || n->n_props != 1 ||
            (n->n_req != 0 && !(n->n_req == 1 && n->req[0].prop == 0)))
            continue;
        const struct jnode *m = n->props[0].sub;
        n->disc = only_keywords(m, 12) && (m->konst != NULL) != (m->enum_ != NULL);
    }
}

struct vl_jschema *vl_jschema_compile(const json_t *root)
{
    size_t n = count_objects(root), cap = 16;
    while (cap < 2 * n)
        cap *= 2;
    struct vl_jschema *t = calloc(1, sizeof *t);
    if (t == NULL)
        return NULL;
    t->root = root;
    t->mask = cap - 1;
    t->addr = calloc(cap, sizeof *t->addr);
    t->node = calloc(cap, sizeof *t->node);
    t->any.kind = N_ANY;
    t->yes.kind = N_TRUE;
    t->no.kind = N_FALSE;
    if (t->addr != NULL && t->node != NULL)
        place_objects(t, root);
    for (size_t h = 0; h < cap && !t->oom && t->addr != NULL && t->node != NULL; h++) {
        if (t->addr[h] != NULL)
            compile_node(t, t->node[h], t->addr[h]);
    }
    if (t->addr == NULL || t->node == NULL || t->oom) {
        vl_jschema_free(t);
        return NULL;
    }
    mark_discriminators(t);
    return t;
}

void vl_jschema_free(struct vl_jschema *t)
{
    if (t == NULL)
        return;
    while (t->arena != NULL) {
        struct arena *next = t->arena->next;
        free(t->arena);
        t->arena = next;
    }
    free(t->addr);
    free(t->node);
    free(t);
}

/* ---- problems ---- */

/* The text of a pointer chain (caller frees), escaped as vl_pointer_join does; NULL when out
 * of memory. */
static char *ptr_text(const struct jptr *p)
{
    size_t len = 0;
    char idx[32];
    for (const struct jptr *q = p; q != NULL; q = q->up) {
        len++;
        if (q->key == NULL) {
            len += (size_t)snprintf(idx, sizeof idx, "%zu", q->index);
            continue;
        }
        for (const char *s = q->key; *s; s++)
            len += (*s == '~' || *s == '/') ? 2 : 1;
    }
    char *out = malloc(len + 1);
    if (out == NULL)
        return NULL;
    char *w = out + len;
    *w = '\0';
    for (const struct jptr *q = p; q != NULL; q = q->up) {
        const char *s = q->key;
        size_t n = s != NULL ? strlen(s) : (size_t)snprintf(idx, sizeof idx, "%zu", q->index);
        if (s == NULL) {
            w -= n;
            memcpy(w, idx, n);
        }
        for (size_t i = n; s != NULL && i-- > 0;) {
            if (s[i] == '~' || s[i] == '/') {
                *--w = s[i] == '~' ? '0' : '1';
                *--w = '~';
            } else {
                *--w = s[i];
            }
        }
        *--w = '/';
    }
    return out;
}

static void report(struct js *c, int collect, const struct jptr *ptr, const char *msg)
{
    if (!collect)
        return;
    char *p = ptr_text(ptr);
    if (p == NULL) {
        c->probs->oom = 1;
        return;
    }
    vl_problems_add(c->probs, p, "%s", msg);
    free(p);
}

/* ---- keywords ---- */

static int is_integer(const json_t *v)
{
    if (json_is_integer(v))
        return 1;
    if (json_is_real(v)) {
        double d = json_real_value(v);
        return isfinite(d) && floor(d) == d;
    }
    return 0;
}

/* The T_* bits of an instance value. */
static unsigned inst_types(const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_OBJECT:
        return T_OBJECT;
    case JSON_ARRAY:
        return T_ARRAY;
    case JSON_STRING:
        return T_STRING;
    case JSON_INTEGER:
        return T_NUMBER | T_INTEGER;
    case JSON_REAL:
        return T_NUMBER | (is_integer(v) ? T_INTEGER : 0);
    case JSON_TRUE:
    case JSON_FALSE:
        return T_BOOLEAN;
    default:
        return T_NULL;
    }
}

static const char *type_phrase(const char *t)
{
    static const char *const phrase[] = {"an object", "an array",     "a string", "a number",
                                         "an integer", "true or false", "null"};
    unsigned b = type_bit(t);
    for (unsigned i = 0; i < 7; i++) {
        if (b == 1u << i)
            return phrase[i];
    }
    return "null";
}

/* JSON equality in the schema sense: numbers compare by value (1 == 1.0). */
static int json_same(const json_t *a, const json_t *b)
{
    if (json_is_string(a) && json_is_string(b)) {
        size_t n = json_string_length(a);
        return n == json_string_length(b) &&
               memcmp(json_string_value(a), json_string_value(b), n) == 0;
    }
    if (json_is_number(a) && json_is_number(b))
        return json_number_value(a) == json_number_value(b);
    return json_equal(a, b);
}

static void describe(const json_t *v, char *buf, size_t len)
{
    if (json_is_string(v)) {
        snprintf(buf, len, "\"%s\"", json_string_value(v));
        return;
    }
    char *s = json_dumps(v, JSON_ENCODE_ANY | JSON_COMPACT);
    snprintf(buf, len, "%s", s ? s : "?");
    free(s);
}

static int check_type(struct js *c, const struct jnode *n, const json_t *inst,
                      const struct jptr *ptr, int collect)
{
    if (inst_types(inst) & n->type_mask)
        return 1;
    if (!collect)
        return 0;
    char msg[160];
    const json_t *t = n->type;
    if (json_is_string(t)) {
        snprintf(msg, sizeof msg, "must be %s", type_phrase(json_string_value(t)));
        report(c, collect, ptr, msg);
        return 0;
    }
    size_t i;
    const json_t *e;
    size_t off = (size_t)snprintf(msg, sizeof msg, "must be");
    json_array_foreach(t, i, e) {
        if (off < sizeof msg)
            off += (size_t)snprintf(msg + off, sizeof msg - off, "%s %s", i ? " or" : "",
                                    type_phrase(json_string_value(e)));
    }
    report(c, collect, ptr, msg);
    return 0;
}

static int check_enum(struct js *c, const struct jnode *n, const json_t *inst,
                      const struct jptr *ptr, int collect)
{
    for (size_t i = 0; i < n->n_enum; i++) {
        if (json_same(n->enum_v[i], inst))
            return 1;
    }
    if (collect) {
        char msg[480], item[96];
        size_t off = (size_t)snprintf(msg, sizeof msg, "must be one of");
        for (size_t i = 0; i < n->n_enum; i++) {
            describe(n->enum_v[i], item, sizeof item);
            if (off < sizeof msg)
                off += (size_t)snprintf(msg + off, sizeof msg - off, "%s %s", i ? "," : "", item);
        }
        report(c, collect, ptr, msg);
    }
    return 0;
}

/* "must be OP LIMIT" */
static int bound_fails(struct js *c, int collect, const struct jptr *ptr, const char *op,
                       double limit)
{
    char msg[96];
    if (collect) {
        snprintf(msg, sizeof msg, "must be %s %g", op, limit);
        report(c, collect, ptr, msg);
    }
    return 0;
}

static int check_numeric(struct js *c, const struct jnode *n, const json_t *inst,
                         const struct jptr *ptr, int collect)
{
    if (!(n->bounds & (K_MIN | K_XMIN | K_MAX | K_XMAX)) || !json_is_number(inst))
        return 1;
    double v = json_number_value(inst);
    int ok = 1;
    if ((n->bounds & K_MIN) && !(v >= n->minimum))
        ok = bound_fails(c, collect, ptr, ">=", n->minimum);
    if ((n->bounds & K_XMIN) && !(v > n->xminimum))
        ok = bound_fails(c, collect, ptr, ">", n->xminimum);
    if ((n->bounds & K_MAX) && !(v <= n->maximum))
        ok = bound_fails(c, collect, ptr, "<=", n->maximum);
    if ((n->bounds & K_XMAX) && !(v < n->xmaximum))
        ok = bound_fails(c, collect, ptr, "<", n->xmaximum);
    return ok;
}

static size_t utf8_length(const char *s)
{
    size_t n = 0;
    for (; *s; s++) {
        if (((unsigned char)*s & 0xC0) != 0x80)
            n++;
    }
    return n;
}

/* "must have at least 3 items" (chars = 0), "must be at most 8 characters long" (chars = 1) */
static int size_fails(struct js *c, int collect, const struct jptr *ptr, int chars,
                      const char *bound, long long limit)
{
    char msg[96];
    if (collect) {
        if (chars)
            snprintf(msg, sizeof msg, "must be %s %lld characters long", bound, limit);
        else
            snprintf(msg, sizeof msg, "must have %s %lld items", bound, limit);
        report(c, collect, ptr, msg);
    }
    return 0;
}

static int check_sizes(struct js *c, const struct jnode *n, const json_t *inst,
                       const struct jptr *ptr, int collect)
{
    int ok = 1;
    unsigned b = n->bounds;
    if (json_is_array(inst) && (b & (K_MIN_ITEMS | K_MAX_ITEMS))) {
        size_t m = json_array_size(inst);
        if ((b & K_MIN_ITEMS) && m < (size_t)n->min_items)
            ok = size_fails(c, collect, ptr, 0, "at least", n->min_items);
        if ((b & K_MAX_ITEMS) && m > (size_t)n->max_items)
            ok = size_fails(c, collect, ptr, 0, "at most", n->max_items);
    }
    if (json_is_string(inst) && (b & (K_MIN_LEN | K_MAX_LEN))) {
        size_t m = utf8_length(json_string_value(inst));
        if ((b & K_MIN_LEN) && m < (size_t)n->min_length)
            ok = size_fails(c, collect, ptr, 1, "at least", n->min_length);
        if ((b & K_MAX_LEN) && m > (size_t)n->max_length)
            ok = size_fails(c, collect, ptr, 1, "at most", n->max_length);
    }
    return ok;
}

/* ---- objects ---- */

/* vals[i] = the member of inst named by property i (NULL: absent). A node with many properties
 * reads inst's members once; one with few looks its keys up. */
static void member_values(const struct jnode *n, const json_t *inst, json_t **vals)
{
    size_t np = n->n_props;
    if (np <= 2 || np * 2 < json_object_size(inst)) {
        for (size_t i = 0; i < np; i++)
            vals[i] = json_object_getn(inst, n->props[i].key, n->props[i].len);
        return;
    }
    memset(vals, 0, np * sizeof *vals);
    for (void *it = json_object_iter((json_t *)inst); it != NULL;
         it = json_object_iter_next((json_t *)inst, it)) {
        int i = prop_index(n, json_object_iter_key(it), json_object_iter_key_len(it));
        if (i >= 0)
            vals[i] = json_object_iter_value(it);
    }
}

static int check_required(struct js *c, const struct jnode *n, const json_t *inst,
                          json_t *const *vals, const struct jptr *ptr, int collect)
{
    int ok = 1;
    for (size_t i = 0; i < n->n_req; i++) {
        const struct jreq *r = &n->req[i];
        int present = r->prop >= 0 ? vals[r->prop] != NULL
                                   : json_object_getn(inst, r->key, r->len) != NULL;
        if (!present) {
            ok = 0;
            struct jptr p = {ptr, r->key, 0};
            report(c, collect, &p, "is required");
        }
    }
    return ok;
}

/* The default of property p put into inst, shared with the schema when it is a scalar (no one
 * changes a spec's scalars), copied when it is a container (defaults are filled into it).
 * Returns the value now in inst, or NULL with probs->oom set. */
static json_t *fill_default(struct js *c, json_t *inst, const struct jprop *p)
{
    json_t *def = p->dflt;
    json_t *v = json_is_object(def) || json_is_array(def) ? json_deep_copy(def) : json_incref(def);
    /* a default that cannot be filled in is out of memory, never a smaller spec */
    if (json_object_setn_new(inst, p->key, p->len, v) != 0) {
        c->probs->oom = 1;
        return NULL;
    }
    return v;
}

static int check_additional(struct js *c, const struct jnode *n, json_t *inst,
                            const struct jptr *ptr, int collect, int fill, int ok)
{
    for (void *it = json_object_iter(inst); it != NULL; it = json_object_iter_next(inst, it)) {
        const char *key = json_object_iter_key(it);
        if (n->has_props && prop_index(n, key, json_object_iter_key_len(it)) >= 0)
            continue;
        struct jptr p = {ptr, key, 0};
        if (n->addl_false) {
            ok = 0;
            report(c, collect, &p, "unknown key");
        } else if (!check(c, n->addl, json_object_iter_value(it), &p, collect, fill)) {
            ok = 0;
        }
        if (!ok && !collect)
            return 0;
    }
    return ok;
}

static int check_object(struct js *c, const struct jnode *n, json_t *inst, const struct jptr *ptr,
                        int collect, int fill)
{
    if (!json_is_object(inst) || (n->n_req == 0 && n->n_props == 0 && n->addl == NULL))
        return 1;
    json_t *local[JS_LOCAL_PROPS], **vals = local;
    if (n->n_props > JS_LOCAL_PROPS && (vals = malloc(n->n_props * sizeof *vals)) == NULL) {
        c->probs->oom = 1;
        return 0;
    }
    member_values(n, inst, vals);
    int ok = check_required(c, n, inst, vals, ptr, collect);
    for (size_t i = 0; i < n->n_props; i++) {
        const struct jprop *p = &n->props[i];
        json_t *v = vals[i];
        if (v == NULL && fill && p->dflt != NULL && (v = fill_default(c, inst, p)) == NULL) {
            ok = 0;
            goto done;
        }
        if (v == NULL)
            continue;
        struct jptr pp = {ptr, p->key, 0};
        if (!check(c, p->sub, v, &pp, collect, fill))
            ok = 0;
        if (!ok && !collect)
            goto done;
    }
    if (n->addl != NULL)
        ok = check_additional(c, n, inst, ptr, collect, fill, ok);
done:
    if (vals != local)
        free(vals);
    return ok;
}

static int check_array(struct js *c, const struct jnode *n, json_t *inst, const struct jptr *ptr,
                       int collect, int fill)
{
    if (!json_is_array(inst) || n->items == NULL)
        return 1;
    int ok = 1;
    size_t i;
    json_t *v;
    json_array_foreach(inst, i, v) {
        struct jptr p = {ptr, NULL, i};
        if (!check(c, n->items, v, &p, collect, fill))
            ok = 0;
        if (!ok && !collect)
            return 0;
    }
    return ok;
}

/* ---- combinators ---- */

/* check(c, x, inst, ptr, 0, 0) for an `if` schema x: for a discriminator, the same answer
 * from the member itself (properties and required ignore a non-object; an absent member
 * passes unless required; then the member's const or enum; the depth limits as check()
 * would meet them, on x and then on the member's schema). */
static int cond_holds(struct js *c, const struct jnode *x, json_t *inst, const struct jptr *ptr)
{
    if (!x->disc)
        return check(c, x, inst, ptr, 0, 0);
    if (c->depth >= JS_MAX_DEPTH)
        return 0;
    if (!json_is_object(inst))
        return 1;
    const struct jprop *p = &x->props[0];
    const json_t *v = json_object_getn(inst, p->key, p->len);
    if (v == NULL)
        return x->n_req == 0;
    if (c->depth + 1 >= JS_MAX_DEPTH)
        return 0;
    const struct jnode *m = p->sub;
    if (m->konst != NULL)
        return json_same(m->konst, v);
    for (size_t i = 0; i < m->n_enum; i++) {
        if (json_same(m->enum_v[i], v))
            return 1;
    }
    return 0;
}

static int check_combinators(struct js *c, const struct jnode *n, json_t *inst,
                             const struct jptr *ptr, int collect, int fill)
{
    int ok = 1;
    for (size_t i = 0; i < n->all_of.n; i++) {
        if (!check(c, n->all_of.v[i], inst, ptr, collect, fill)) {
            ok = 0;
            if (!collect)
                return 0;
        }
    }
    if (n->any_of.present) {
        int any = 0;
        for (size_t i = 0; !any && i < n->any_of.n; i++)
            any = check(c, n->any_of.v[i], inst, ptr, 0, 0);
        if (!any) {
            ok = 0;
            report(c, collect, ptr, "must match one of the alternatives");
        }
    }
    if (n->one_of.present) {
        int m = 0;
        for (size_t i = 0; i < n->one_of.n; i++)
            m += check(c, n->one_of.v[i], inst, ptr, 0, 0) != 0;
        if (m != 1) {
            ok = 0;
            report(c, collect, ptr, "must match exactly one of the alternatives");
        }
    }
    if (n->not_ != NULL && check(c, n->not_, inst, ptr, 0, 0)) {
        ok = 0;
        report(c, collect, ptr, "is not allowed");
    }
    if (n->if_ != NULL) {
        const struct jnode *branch = cond_holds(c, n->if_, inst, ptr) ? n->then_ : n->else_;
        if (branch != NULL && !check(c, branch, inst, ptr, collect, fill))
            ok = 0;
    }
    return ok;
}

/* The keywords of n after $ref and x-message, in the order the problems are listed. */
static int check_keywords(struct js *c, const struct jnode *n, json_t *inst,
                          const struct jptr *ptr, int collect, int fill, int ok)
{
    if ((ok || collect) && n->type != NULL && !check_type(c, n, inst, ptr, collect))
        return 0; /* the other keywords would only repeat the type error */
    if (n->enum_ != NULL && !check_enum(c, n, inst, ptr, collect))
        ok = 0;
    if (n->konst != NULL && !json_same(n->konst, inst)) {
        if (collect) { /* an alternative tried (collect = 0) needs no message */
            char item[96], msg[128];
            describe(n->konst, item, sizeof item);
            snprintf(msg, sizeof msg, "must be %s", item);
            report(c, collect, ptr, msg);
        }
        ok = 0;
    }
    if ((ok || collect) && !check_numeric(c, n, inst, ptr, collect))
        ok = 0;
    if ((ok || collect) && !check_sizes(c, n, inst, ptr, collect))
        ok = 0;
    if ((ok || collect) && !check_object(c, n, inst, ptr, collect, fill))
        ok = 0;
    if ((ok || collect) && !check_array(c, n, inst, ptr, collect, fill))
        ok = 0;
    if ((ok || collect) && !check_combinators(c, n, inst, ptr, collect, fill))
        ok = 0;
    return ok;
}

static int check(struct js *c, const struct jnode *n, json_t *inst, const struct jptr *ptr,
                 int collect, int fill)
{
    if (n->kind == N_TRUE || n->kind == N_ANY)
        return 1;
    if (n->kind == N_FALSE) {
        report(c, collect, ptr, "is not allowed here");
        return 0;
    }
    if (c->depth >= JS_MAX_DEPTH) {
        report(c, collect, ptr, "is nested too deeply");
        return 0;
    }
    if (n->xmsg != NULL && collect) {
        /* One clear message for the whole subschema; defaults are still filled on success. */
        if (check(c, n, inst, ptr, 0, 0)) {
            if (fill)
                (void)check(c, n, inst, ptr, 0, fill);
            return 1;
        }
        report(c, collect, ptr, json_string_value(n->xmsg));
        return 0;
    }
    c->depth++;
    int ok = 1;
    if (n->has_ref) {
        if (n->ref == NULL) {
            report(c, collect, ptr, "schema error: unresolvable $ref");
            ok = 0;
        } else if (!check(c, n->ref, inst, ptr, collect, fill)) {
            ok = 0;
        }
    }
    ok = check_keywords(c, n, inst, ptr, collect, fill, ok);
    c->depth--;
    return ok;
}

int vl_jschema_validate(const json_t *root, const json_t *schema, json_t *inst,
                        struct vl_problems *probs, int fill)
{
    struct vl_jschema *t = vl_jschema_compile(root);
    if (t == NULL) {
        probs->oom = 1;
        return 0;
    }
    struct js c = {.probs = probs, .depth = 0};
    int ok = check(&c, node_of(t, schema), inst, NULL, 1, fill);
    vl_jschema_free(t);
    return ok;
}

int vl_jschema_check(const struct vl_jschema *t, json_t *inst, struct vl_problems *probs,
                     int fill)
{
    struct js c = {.probs = probs, .depth = 0};
    return check(&c, node_of(t, t->root), inst, NULL, 1, fill);
}
