/* Fuzz target: the JSON reader (strata_json_parse, in memory). See docs/fuzzing.md.
 *
 * Besides "no crash, no leak", an accepted document must keep the promises of
 * json.h: finite numbers, valid UTF-8 strings of the stated length, nesting
 * within STRATA_JSON_MAX_DEPTH, offsets inside the text, and
 * strata_json_get returning the first of duplicate keys. It is then written
 * back with the strata_strbuf JSON helpers and parsed again; the two trees
 * must be equal (skipped when a string holds an escaped NUL, which
 * strata_strbuf_json_string cannot write). */
#include "fuzz_common.h"
#include "io/json.h"
#include <math.h>

#define BASE 20 /* as in a GLB, where the JSON chunk starts at byte 20 */
#define T "fuzz_json"

static size_t text_len;

/* 1 when s[0..n) is well-formed UTF-8 (Unicode 15, table 3-7). */
static int valid_utf8(const unsigned char *s, size_t n) {
    size_t i = 0;
    while (i < n) {
        unsigned c = s[i];
        if (c < 0x80) { i++; continue; }
        size_t k;
        unsigned lo = 0x80, hi = 0xBF;
        if (c >= 0xC2 && c <= 0xDF) k = 1;
        else if (c >= 0xE0 && c <= 0xEF) { k = 2; if (c == 0xE0) lo = 0xA0; if (c == 0xED) hi = 0x9F; }
        else if (c >= 0xF0 && c <= 0xF4) { k = 3; if (c == 0xF0) lo = 0x90; if (c == 0xF4) hi = 0x8F; }
        else return 0;
        if (n - i <= k) return 0;
        if (s[i + 1] < lo || s[i + 1] > hi) return 0;
        for (size_t j = 2; j <= k; j++)
            if ((s[i + j] & 0xC0) != 0x80) return 0;
        i += k + 1;
    }
    return 1;
}

/* Checks v; returns 1 when it (and everything inside) can be written back exactly. */
static int check_value(const strata_json *v, int depth) {
    if (depth > STRATA_JSON_MAX_DEPTH + 1) fuzz_fail(T, "nesting deeper than STRATA_JSON_MAX_DEPTH");
    if (v->offset < BASE || v->offset >= BASE + text_len) fuzz_fail(T, "value offset outside the text");
    uint64_t u;
    switch (v->type) {
    case STRATA_JSON_NULL:
    case STRATA_JSON_BOOL:
        if (strata_json_uint(v, UINT64_MAX, &u)) fuzz_fail(T, "strata_json_uint accepted a non-number");
        return 1;
    case STRATA_JSON_NUMBER:
        if (!isfinite(v->number)) fuzz_fail(T, "a number is not finite");
        if (strata_json_uint(v, (uint64_t)1 << 53, &u) && (double)u != v->number)
            fuzz_fail(T, "strata_json_uint changed the value");
        return 1;
    case STRATA_JSON_STRING:
        if (!v->string || strata_json_str(v) != v->string) fuzz_fail(T, "string value without its text");
        if (v->string[v->length] != 0) fuzz_fail(T, "string is not NUL-terminated at its length");
        if (!valid_utf8((const unsigned char *)v->string, v->length)) fuzz_fail(T, "string is not valid UTF-8");
        return strlen(v->string) == v->length;
    case STRATA_JSON_ARRAY:
    case STRATA_JSON_OBJECT: {
        if (v->length && !v->items) fuzz_fail(T, "container without items");
        if (v->length > text_len) fuzz_fail(T, "more items than bytes of input");
        int exact = 1;
        for (size_t i = 0; i < v->length; i++) {
            if (v->type == STRATA_JSON_OBJECT) {
                if (!v->keys || !v->keys[i]) fuzz_fail(T, "object member without a key");
                if (!valid_utf8((const unsigned char *)v->keys[i], strlen(v->keys[i])))
                    fuzz_fail(T, "key is not valid UTF-8");
                const strata_json *first = strata_json_get(v, v->keys[i]);
                if (!first || first > &v->items[i] || strcmp(v->keys[first - v->items], v->keys[i]) != 0)
                    fuzz_fail(T, "strata_json_get does not return the first member with the key");
            } else if (strata_json_at(v, i) != &v->items[i]) {
                fuzz_fail(T, "strata_json_at does not return the item");
            }
            exact &= check_value(&v->items[i], depth + 1);
        }
        if (v->type == STRATA_JSON_ARRAY && strata_json_at(v, v->length)) fuzz_fail(T, "strata_json_at past the end");
        return exact;
    }
    }
    fuzz_fail(T, "unknown value type");
    return 0;
}

static void write_value(strata_strbuf *b, const strata_json *v) {
    switch (v->type) {
    case STRATA_JSON_NULL: strata_strbuf_puts(b, "null"); break;
    case STRATA_JSON_BOOL: strata_strbuf_puts(b, v->boolean ? "true" : "false"); break;
    case STRATA_JSON_NUMBER: strata_strbuf_double(b, v->number); break;
    case STRATA_JSON_STRING: strata_strbuf_json_string(b, v->string); break;
    case STRATA_JSON_ARRAY:
    case STRATA_JSON_OBJECT:
        strata_strbuf_puts(b, v->type == STRATA_JSON_ARRAY ? "[" : "{");
        for (size_t i = 0; i < v->length; i++) {
            if (i) strata_strbuf_puts(b, ",");
            if (v->type == STRATA_JSON_OBJECT) {
                strata_strbuf_json_string(b, v->keys[i]);
                strata_strbuf_puts(b, ":");
            }
            write_value(b, &v->items[i]);
        }
        strata_strbuf_puts(b, v->type == STRATA_JSON_ARRAY ? "]" : "}");
        break;
    }
}

static int same(const strata_json *a, const strata_json *b) {
    if (a->type != b->type) return 0;
    switch (a->type) {
    case STRATA_JSON_NULL: return 1;
    case STRATA_JSON_BOOL: return !a->boolean == !b->boolean;
    case STRATA_JSON_NUMBER: return a->number == b->number;
    case STRATA_JSON_STRING: return a->length == b->length && memcmp(a->string, b->string, a->length) == 0;
    case STRATA_JSON_ARRAY:
    case STRATA_JSON_OBJECT:
        if (a->length != b->length) return 0;
        for (size_t i = 0; i < a->length; i++) {
            if (a->type == STRATA_JSON_OBJECT && strcmp(a->keys[i], b->keys[i]) != 0) return 0;
            if (!same(&a->items[i], &b->items[i])) return 0;
        }
        return 1;
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    strata_context *ctx = fuzz_context();
    strata_json *doc = NULL;
    text_len = size;
    strata_status s = strata_json_parse(ctx, "fuzz.json", (const char *)data, size, BASE, &doc);
    if (s != STRATA_OK) {
        if (doc) fuzz_fail(T, "a refusal left a tree in *out");
        fuzz_check_refusal(T, ctx, "fuzz.json");
        return 0;
    }
    if (!doc) fuzz_fail(T, "STRATA_OK without a tree");
    if (check_value(doc, 0)) {
        strata_strbuf b;
        strata_strbuf_init(&b);
        write_value(&b, doc);
        if (b.failed) fuzz_fail(T, "writing the document back failed");
        strata_json *again = NULL;
        text_len = b.len;
        if (strata_json_parse(ctx, "fuzz.json (written back)", b.data, b.len, BASE, &again) != STRATA_OK) {
            fprintf(stderr, "%s: %s\n", T, strata_last_error(ctx));
            fuzz_fail(T, "the document written back does not parse");
        }
        if (!same(doc, again)) fuzz_fail(T, "the document written back parses to a different tree");
        strata_json_free(again);
        strata_strbuf_free(&b);
    }
    strata_json_free(doc);
    return 0;
}
