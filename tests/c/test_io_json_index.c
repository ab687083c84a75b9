/* JSON key lookups stay O(log n) per lookup (sorted key index) and keep the
 * duplicate-key rule (the first one wins) and every other answer a plain
 * linear scan would give; a .glb whose accessors and bufferViews carry 100k
 * padding keys, looked up again for each of 5000 primitives, loads with work
 * counted in key comparisons, not seconds (a file like this took 243 s when
 * every lookup scanned all keys). */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/io.h"
#include "io/json.h"
#include <stdlib.h>
#include <string.h>

/* What the lookup gave before the index: the first key equal by strcmp. */
static const strata_json *linear_get(const strata_json *v, const char *key) {
    for (size_t i = 0; v && v->type == STRATA_JSON_OBJECT && i < v->length; i++)
        if (strcmp(v->keys[i], key) == 0) return &v->items[i];
    return NULL;
}

static int log2_ceil(size_t n) {
    int k = 0;
    while (((size_t)1 << k) < n) k++;
    return k;
}

static void test_lookup(strata_context *ctx) {
    enum { N = 100000 };
    strata_strbuf b;
    strata_strbuf_init(&b);
    strata_strbuf_puts(&b, "{");
    /* keys in a scrambled order, three copies of "dup" and one key that holds
     * an escaped NUL (strcmp sees "nul" there, as it always did) */
    for (int i = 0; i < N; i++) {
        int k = (int)(((long long)i * 7919) % N);
        strata_strbuf_printf(&b, "%s\"k%06d\":%d", i ? "," : "", k, k);
        if (i == 10) strata_strbuf_puts(&b, ",\"dup\":1,\"nul\\u0000x\":5");
        if (i == N / 2) strata_strbuf_puts(&b, ",\"dup\":2,\"nul\":6");
    }
    strata_strbuf_puts(&b, ",\"dup\":3}");
    strata_json *v = NULL;
    CHECK_OK(ctx, strata_json_parse(ctx, "big", b.data, b.len, 0, &v));
    strata_strbuf_free(&b);
    if (!v) return;
    CHECK(v->length == N + 5 && v->order != NULL);
    const strata_json *d = strata_json_get(v, "dup");
    CHECK(d && d->number == 1);
    const strata_json *z = strata_json_get(v, "nul");
    CHECK(z && z->number == 5 && z == linear_get(v, "nul"));
    /* present, absent, before the first and after the last key */
    const char *probes[] = {"k000000", "k099999", "k050000", "k1", "", "a", "zzz", "k05000", "k0500000", "dup", "nul"};
    int same = 1;
    for (size_t i = 0; i < sizeof probes / sizeof probes[0]; i++) same &= strata_json_get(v, probes[i]) == linear_get(v, probes[i]);
    CHECK(same);
    uint64_t before = strata_json_lookup_comparisons();
    int found = 1;
    char key[16];
    for (int i = 0; i < 2000; i++) {
        snprintf(key, sizeof key, "k%06d", (i * 37) % (N + 100)); /* some beyond the last key */
        const strata_json *x = strata_json_get(v, key);
        int want = (i * 37) % (N + 100) < N;
        found &= want ? x && x->number == (i * 37) % (N + 100) : x == NULL;
    }
    uint64_t used = strata_json_lookup_comparisons() - before;
    CHECK(found);
    /* binary search: at most ceil(log2(n)) + 1 comparisons per lookup */
    CHECK(used <= 2000u * (uint64_t)(log2_ceil(N + 5) + 1));
    if (used > 2000u * (uint64_t)(log2_ceil(N + 5) + 1)) fprintf(stderr, "lookups: %llu comparisons\n", (unsigned long long)used);
    strata_json_free(v);

    /* small objects (no index) keep the same rule */
    const char *t = "{\"a\":1,\"b\":2,\"a\":3}";
    CHECK_OK(ctx, strata_json_parse(ctx, "small", t, strlen(t), 0, &v));
    CHECK(v && v->order == NULL && strata_json_get(v, "a")->number == 1 && !strata_json_get(v, "c"));
    strata_json_free(v);
    /* just past the index threshold, every key and a few absent ones */
    const char *u = "{\"i\":0,\"h\":1,\"g\":2,\"f\":3,\"e\":4,\"d\":5,\"c\":6,\"b\":7,\"a\":8,\"h\":9}";
    CHECK_OK(ctx, strata_json_parse(ctx, "nine", u, strlen(u), 0, &v));
    if (v) {
        CHECK(v->order != NULL);
        const char *ks[] = {"a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "", "aa"};
        int ok = 1;
        for (size_t i = 0; i < sizeof ks / sizeof ks[0]; i++) ok &= strata_json_get(v, ks[i]) == linear_get(v, ks[i]);
        CHECK(ok);
        CHECK(strata_json_get(v, "h")->number == 1);
    }
    strata_json_free(v);
}

static void put_u32(unsigned char *d, uint32_t v) {
    for (int i = 0; i < 4; i++) d[i] = (unsigned char)(v >> (8 * i));
}

static void test_padded_glb(strata_context *ctx) {
    enum { PAD_ACC = 100000, PAD_VIEW = 50000, PRIMS = 5000 };
    strata_strbuf js;
    strata_strbuf_init(&js);
    strata_strbuf_puts(&js, "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[{\"primitives\":[");
    for (int i = 0; i < PRIMS; i++) strata_strbuf_printf(&js, "%s{\"attributes\":{\"POSITION\":0},\"mode\":4}", i ? "," : "");
    /* the accessor's first "count" wins; the second would run past the view */
    strata_strbuf_puts(&js, "]}],\"accessors\":[{\"count\":3");
    for (int i = 0; i < PAD_ACC; i++) strata_strbuf_printf(&js, ",\"p%06d\":0", i);
    strata_strbuf_puts(&js, ",\"bufferView\":0,\"componentType\":5126,\"type\":\"VEC3\",\"count\":7}],\"bufferViews\":[{\"buffer\":0");
    for (int i = 0; i < PAD_VIEW; i++) strata_strbuf_printf(&js, ",\"q%06d\":0", i);
    strata_strbuf_puts(&js, ",\"byteLength\":36}],\"buffers\":[{\"byteLength\":36}]}");
    while (js.len % 4) strata_strbuf_puts(&js, " ");
    CHECK(!js.failed);
    size_t total = 12 + 8 + js.len + 8 + 36;
    unsigned char *glb = malloc(total);
    put_u32(glb, 0x46546C67u);
    put_u32(glb + 4, 2);
    put_u32(glb + 8, (uint32_t)total);
    put_u32(glb + 12, (uint32_t)js.len);
    put_u32(glb + 16, 0x4E4F534Au);
    memcpy(glb + 20, js.data, js.len);
    unsigned char *bin = glb + 20 + js.len;
    put_u32(bin, 36);
    put_u32(bin + 4, 0x004E4942u);
    float P[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    memcpy(bin + 8, P, 36); /* little-endian host, as glTF */
    const char *path = test_write("padded.glb", glb, total);
    free(glb);
    strata_strbuf_free(&js);

    strata_geo *g = NULL;
    uint64_t before = strata_json_lookup_comparisons();
    double t0 = strata_now();
    CHECK_OK(ctx, strata_glb_read(ctx, path, &g));
    double took = strata_now() - t0;
    uint64_t used = strata_json_lookup_comparisons() - before;
    CHECK(g && g->npoints == 3 * PRIMS && g->nfaces == PRIMS);
    /* each primitive looks up about 20 keys, 11 of them in the padded objects:
     * with the index that is some 250 comparisons, with a linear scan it was
     * 900 000 */
    CHECK(used < (uint64_t)PRIMS * 400);
    /* the load takes well under 0.5 s; a linear scan takes minutes */
    CHECK(took < 10.0);
    printf("padded glb: %llu key comparisons, %.3f s\n", (unsigned long long)used, took);
    strata_geo_release(g);
}

/* Parses an object big enough to be indexed; every allocation failure
 * (including the index and its sort buffer) is an out-of-memory error. */
static strata_status parse_indexed(strata_context *ctx, void *user) {
    const char *t = user;
    strata_json *v = NULL;
    strata_status s = strata_json_parse(ctx, "oom", t, strlen(t), 0, &v);
    if (s == STRATA_OK) CHECK(v && v->order && strata_json_get(v, "m")->number == 13);
    strata_json_free(v);
    return s;
}

static void test_oom(strata_context *ctx) {
    const char *t = "{\"a\":1,\"b\":2,\"c\":3,\"d\":4,\"e\":5,\"f\":6,\"g\":7,\"h\":8,\"i\":9,\"j\":10,"
                    "\"k\":{\"x\":[1,2],\"y\":1,\"z\":2,\"w\":3,\"v\":4,\"u\":5,\"t\":6,\"s\":7,\"r\":8},\"l\":12,\"m\":13}";
    CHECK(test_survives_oom(ctx, 200, parse_indexed, (void *)t));
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, NULL, NULL);
    test_lookup(ctx);
    test_padded_glb(ctx);
    test_oom(ctx);
    strata_context_release(ctx);
    return test_finish();
}
