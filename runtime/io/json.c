/* Strict JSON reader (RFC 8259) and JSON text writer; see json.h for the limits. */
#include "io/json.h"
#include "io/io.h"
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* Objects with more members than this get a sorted key index; below it a
 * linear scan is as fast and costs no memory. */
#define JSON_INDEX_MIN 8
/* Values parsed between two stop polls (each value is at least one byte, so
 * this is well under a millisecond of work). */
#define JSON_POLL_VALUES 65536u
/* Bytes of nodes allocated between two memory checks (each check reads
 * /proc/self/statm, so not on every small container). */
#define JSON_CHECK_BYTES ((uint64_t)1 << 20)
/* Without a context there is no cap to ask; this bounds the tree instead. */
#define JSON_NO_CONTEXT_LIMIT ((uint64_t)1 << 30)

typedef struct parser {
    strata_context *ctx;
    const char *what;
    const unsigned char *s;
    size_t len, pos, base;
    uint64_t node_bytes;  /* bytes of nodes and indexes allocated so far */
    uint64_t unchecked;   /* of which not yet counted against the memory cap */
    uint64_t values;      /* values parsed so far, for the stop poll */
    strata_status status;
} parser;

static strata_status perr(parser *p, size_t at, const char *msg) {
    if (p->status == STRATA_OK)
        p->status = strata_fail(p->ctx, STRATA_ERR_PARSE, "%s: offset %zu: %s", p->what, p->base + at, msg);
    return p->status;
}

static void skip_ws(parser *p) {
    /* RFC 8259 section 2: only space, tab, LF and CR are whitespace. */
    while (p->pos < p->len) {
        unsigned char c = p->s[p->pos];
        if (c != ' ' && c != '\t' && c != '\n' && c != '\r') break;
        p->pos++;
    }
}

/* Counts bytes about to be allocated for the tree. Every JSON_CHECK_BYTES the
 * bytes not yet counted are checked against the memory cap on top of what the
 * process holds now (strata_check_memory), so a small file of many tiny
 * values cannot grow a tree past the cap. Returns -1 with p->status set. */
static int charge(parser *p, uint64_t bytes) {
    p->node_bytes += bytes;
    p->unchecked += bytes;
    if (!p->ctx) {
        if (p->node_bytes <= JSON_NO_CONTEXT_LIMIT) return 0;
        if (p->status == STRATA_OK) p->status = STRATA_ERR_LIMIT;
        return -1;
    }
    if (p->unchecked < JSON_CHECK_BYTES) return 0;
    char what[256];
    snprintf(what, sizeof what, "%s: offset %zu: JSON document too large for the memory cap", p->what, p->base + p->pos);
    strata_status s = strata_check_memory(p->ctx, what, (double)p->unchecked, NULL);
    p->unchecked = 0;
    if (s == STRATA_OK) return 0;
    if (p->status == STRATA_OK) p->status = s;
    return -1;
}

static strata_status nomem(parser *p) {
    return p->status = strata_fail(p->ctx, STRATA_ERR_NOMEM, "%s: out of memory parsing JSON", p->what);
}

static void free_inner(strata_json *v) {
    if (v->type == STRATA_JSON_STRING) strata_free(v->string);
    if (v->type == STRATA_JSON_ARRAY || v->type == STRATA_JSON_OBJECT) {
        for (size_t i = 0; i < v->length; i++) {
            free_inner(&v->items[i]);
            if (v->keys) strata_free(v->keys[i]);
        }
        strata_free(v->items);
        strata_free(v->keys);
        strata_free(v->order);
    }
    memset(v, 0, sizeof *v);
}

void strata_json_free(strata_json *v) {
    if (!v) return;
    free_inner(v);
    strata_free(v);
}

static int hex4(parser *p, size_t at, unsigned *out) {
    if (p->len - at < 4) return -1;
    unsigned v = 0;
    for (int i = 0; i < 4; i++) {
        unsigned char c = p->s[at + i];
        v <<= 4;
        if (c >= '0' && c <= '9') v |= (unsigned)(c - '0');
        else if (c >= 'a' && c <= 'f') v |= (unsigned)(c - 'a' + 10);
        else if (c >= 'A' && c <= 'F') v |= (unsigned)(c - 'A' + 10);
        else return -1;
    }
    *out = v;
    return 0;
}

/* Length of the valid UTF-8 sequence at s[0..n) (RFC 3629 section 4), 0 if invalid. */
static size_t utf8_len(const unsigned char *s, size_t n) {
    unsigned char c = s[0];
    if (c < 0x80) return 1;
    size_t k;
    unsigned cp;
    if (c >= 0xC2 && c <= 0xDF) { k = 2; cp = c & 0x1F; }
    else if (c >= 0xE0 && c <= 0xEF) { k = 3; cp = c & 0x0F; }
    else if (c >= 0xF0 && c <= 0xF4) { k = 4; cp = c & 0x07; }
    else return 0;
    if (n < k) return 0;
    for (size_t i = 1; i < k; i++) {
        if ((s[i] & 0xC0) != 0x80) return 0;
        cp = (cp << 6) | (s[i] & 0x3F);
    }
    if ((k == 3 && cp < 0x800) || (k == 4 && (cp < 0x10000 || cp > 0x10FFFF))) return 0; /* overlong */
    if (cp >= 0xD800 && cp <= 0xDFFF) return 0;                                             /* surrogate */
    return k;
}

static size_t put_utf8(char *d, unsigned cp) {
    if (cp < 0x80) { d[0] = (char)cp; return 1; }
    if (cp < 0x800) { d[0] = (char)(0xC0 | (cp >> 6)); d[1] = (char)(0x80 | (cp & 0x3F)); return 2; }
    if (cp < 0x10000) {
        d[0] = (char)(0xE0 | (cp >> 12)); d[1] = (char)(0x80 | ((cp >> 6) & 0x3F));
        d[2] = (char)(0x80 | (cp & 0x3F));
        return 3;
    }
    d[0] = (char)(0xF0 | (cp >> 18)); d[1] = (char)(0x80 | ((cp >> 12) & 0x3F));
    d[2] = (char)(0x80 | ((cp >> 6) & 0x3F)); d[3] = (char)(0x80 | (cp & 0x3F));
    return 4;
}

/* Parses a string starting at the opening quote. The decoded text is never
 * longer than the source, so one allocation of the source length suffices. */
static strata_status parse_string(parser *p, char **out, size_t *out_len) {
    size_t start = p->pos++;
    size_t end = p->pos;
    while (end < p->len && p->s[end] != '"') {
        if (p->s[end] == '\\') end++;
        end++;
    }
    if (end >= p->len) return perr(p, start, "unterminated string");
    char *d = strata_malloc(end - p->pos + 1);
    if (!d) return p->status = strata_fail(p->ctx, STRATA_ERR_NOMEM, "%s: out of memory parsing JSON", p->what);
    size_t n = 0;
    for (size_t step = 1; p->pos < end; step++) {
        /* one string can be most of the file: poll every Mi characters */
        if (step % ((size_t)1 << 20) == 0) {
            strata_status s = strata_check_stop(p->ctx, p->what);
            if (s) { strata_free(d); return p->status = s; }
        }
        unsigned char c = p->s[p->pos];
        if (c < 0x20) { strata_free(d); return perr(p, p->pos, "control character in string"); }
        if (c == '\\') {
            unsigned char e = p->s[p->pos + 1];
            size_t at = p->pos;
            p->pos += 2;
            switch (e) {
            case '"': d[n++] = '"'; break;
            case '\\': d[n++] = '\\'; break;
            case '/': d[n++] = '/'; break;
            case 'b': d[n++] = '\b'; break;
            case 'f': d[n++] = '\f'; break;
            case 'n': d[n++] = '\n'; break;
            case 'r': d[n++] = '\r'; break;
            case 't': d[n++] = '\t'; break;
            case 'u': {
                unsigned cp, lo;
                if (p->pos + 4 > end || hex4(p, p->pos, &cp)) { strata_free(d); return perr(p, at, "bad \\u escape"); }
                p->pos += 4;
                /* RFC 8259 section 7: characters outside the BMP are a surrogate pair. */
                if (cp >= 0xD800 && cp <= 0xDBFF) {
                    if (p->pos + 6 > end || p->s[p->pos] != '\\' || p->s[p->pos + 1] != 'u' ||
                        hex4(p, p->pos + 2, &lo) || lo < 0xDC00 || lo > 0xDFFF) {
                        strata_free(d);
                        return perr(p, at, "unpaired surrogate in \\u escape");
                    }
                    p->pos += 6;
                    cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
                } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
                    strata_free(d);
                    return perr(p, at, "unpaired surrogate in \\u escape");
                }
                /* A \uXXXX escape is 6 source bytes and decodes to at most 4. */
                n += put_utf8(d + n, cp);
                break;
            }
            default: strata_free(d); return perr(p, at, "bad escape in string");
            }
            continue;
        }
        size_t k = utf8_len(p->s + p->pos, end - p->pos);
        if (!k) { strata_free(d); return perr(p, p->pos, "invalid UTF-8 in string"); }
        memcpy(d + n, p->s + p->pos, k);
        n += k;
        p->pos += k;
    }
    p->pos = end + 1;
    d[n] = 0;
    *out = d;
    *out_len = n;
    return STRATA_OK;
}

static strata_status parse_number(parser *p, strata_json *v) {
    /* RFC 8259 section 6 grammar: -? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)? */
    size_t i = p->pos, start = p->pos;
    const unsigned char *s = p->s;
    if (i < p->len && s[i] == '-') i++;
    if (i >= p->len || !(s[i] >= '0' && s[i] <= '9')) return perr(p, start, "bad number");
    if (s[i] == '0') i++;
    else while (i < p->len && s[i] >= '0' && s[i] <= '9') i++;
    if (i < p->len && s[i] == '.') {
        i++;
        if (i >= p->len || !(s[i] >= '0' && s[i] <= '9')) return perr(p, start, "bad number: digit expected after '.'");
        while (i < p->len && s[i] >= '0' && s[i] <= '9') i++;
    }
    if (i < p->len && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < p->len && (s[i] == '+' || s[i] == '-')) i++;
        if (i >= p->len || !(s[i] >= '0' && s[i] <= '9')) return perr(p, start, "bad number: digit expected in exponent");
        while (i < p->len && s[i] >= '0' && s[i] <= '9') i++;
    }
    if (i - start > 400) return perr(p, start, "number too long");
    char buf[401];
    memcpy(buf, s + start, i - start);
    buf[i - start] = 0;
    double d;
    if (strata_parse_double(buf, NULL, &d) || !isfinite(d)) return perr(p, start, "number out of range");
    v->type = STRATA_JSON_NUMBER;
    v->number = d;
    p->pos = i;
    return STRATA_OK;
}

static int literal(parser *p, const char *word) {
    size_t n = strlen(word);
    if (p->len - p->pos < n || memcmp(p->s + p->pos, word, n) != 0) return 0;
    p->pos += n;
    return 1;
}

static strata_status parse_value(parser *p, strata_json *v, int depth);

/* Merges the runs a[lo, mid) and a[mid, hi) of item indices into out[lo, hi),
 * taking from the left run on ties so equal keys keep their file order. */
static void merge_runs(char *const *keys, const size_t *a, size_t *out, size_t lo, size_t mid, size_t hi) {
    size_t i = lo, j = mid, k = lo;
    while (i < mid && j < hi) out[k++] = strcmp(keys[a[j]], keys[a[i]]) < 0 ? a[j++] : a[i++];
    while (i < mid) out[k++] = a[i++];
    while (j < hi) out[k++] = a[j++];
}

/* Gives a parsed object its sorted key index (v->order): a bottom-up merge
 * sort, O(n log n) comparisons whatever the keys (no hash an input could be
 * built to collide), stable, so the first of equal keys sorts first and
 * strata_json_get keeps "first one wins". */
static strata_status index_object(parser *p, strata_json *v) {
    size_t n = v->length;
    if (n <= JSON_INDEX_MIN) return STRATA_OK;
    /* n items already take sizeof(strata_json) bytes each, so this cannot overflow */
    size_t bytes = n * sizeof(size_t);
    if (charge(p, 2 * (uint64_t)bytes)) return p->status;
    size_t *a = strata_malloc(bytes), *tmp = strata_malloc(bytes);
    if (!a || !tmp) {
        strata_free(a);
        strata_free(tmp);
        return nomem(p);
    }
    for (size_t i = 0; i < n; i++) a[i] = i;
    for (size_t width = 1; width < n; width *= 2) {
        /* one pass is O(n) comparisons; poll between passes */
        strata_status s = strata_check_stop(p->ctx, p->what);
        if (s) {
            strata_free(a);
            strata_free(tmp);
            return p->status = s;
        }
        for (size_t lo = 0; lo < n; lo += 2 * width) {
            size_t mid = n - lo > width ? lo + width : n;
            size_t hi = n - lo > 2 * width ? lo + 2 * width : n;
            merge_runs(v->keys, a, tmp, lo, mid, hi);
        }
        size_t *t = a;
        a = tmp;
        tmp = t;
    }
    strata_free(tmp);
    v->order = a;
    return STRATA_OK;
}

/* Arrays and objects collect their items in a doubling vector. */
static strata_status parse_container(parser *p, strata_json *v, int depth, int is_object) {
    char close = is_object ? '}' : ']';
    v->type = is_object ? STRATA_JSON_OBJECT : STRATA_JSON_ARRAY;
    p->pos++;
    skip_ws(p);
    if (p->pos < p->len && p->s[p->pos] == close) { p->pos++; return STRATA_OK; }
    size_t cap = 0;
    for (;;) {
        if (v->length == cap) {
            size_t ncap = cap ? cap * 2 : 4;
            if (charge(p, (uint64_t)(ncap - cap) * (sizeof(strata_json) + (is_object ? sizeof(char *) : 0))))
                return p->status;
            strata_json *items = strata_realloc(v->items, ncap * sizeof *items);
            if (!items) return nomem(p);
            v->items = items;
            if (is_object) {
                char **keys = strata_realloc(v->keys, ncap * sizeof *keys);
                if (!keys) return nomem(p);
                v->keys = keys;
            }
            cap = ncap;
        }
        strata_json *item = &v->items[v->length];
        memset(item, 0, sizeof *item);
        if (is_object) {
            v->keys[v->length] = NULL;
            skip_ws(p);
            if (p->pos >= p->len || p->s[p->pos] != '"') return perr(p, p->pos, "object key (string) expected");
            size_t klen;
            char *key = NULL;
            if (parse_string(p, &key, &klen)) return p->status;
            v->keys[v->length] = key;
            v->length++; /* counted now so that free_inner releases the key on error */
            skip_ws(p);
            if (p->pos >= p->len || p->s[p->pos] != ':') return perr(p, p->pos, "':' expected after object key");
            p->pos++;
        } else {
            v->length++;
        }
        if (parse_value(p, item, depth + 1)) return p->status;
        skip_ws(p);
        if (p->pos >= p->len) return perr(p, p->pos, is_object ? "unterminated object" : "unterminated array");
        if (p->s[p->pos] == ',') { p->pos++; continue; }
        if (p->s[p->pos] == close) { p->pos++; return is_object ? index_object(p, v) : STRATA_OK; }
        return perr(p, p->pos, is_object ? "',' or '}' expected" : "',' or ']' expected");
    }
}

static strata_status parse_value(parser *p, strata_json *v, int depth) {
    if (depth > STRATA_JSON_MAX_DEPTH) return perr(p, p->pos, "nesting too deep");
    if (p->values++ % JSON_POLL_VALUES == 0) {
        strata_status s = strata_check_stop(p->ctx, p->what);
        if (s) return p->status = s;
    }
    skip_ws(p);
    if (p->pos >= p->len) return perr(p, p->pos, "value expected, end of text found");
    v->offset = p->base + p->pos;
    unsigned char c = p->s[p->pos];
    switch (c) {
    case '{': return parse_container(p, v, depth, 1);
    case '[': return parse_container(p, v, depth, 0);
    case '"':
        if (parse_string(p, &v->string, &v->length)) return p->status;
        v->type = STRATA_JSON_STRING;
        return STRATA_OK;
    case 't': if (literal(p, "true")) { v->type = STRATA_JSON_BOOL; v->boolean = 1; return STRATA_OK; } break;
    case 'f': if (literal(p, "false")) { v->type = STRATA_JSON_BOOL; return STRATA_OK; } break;
    case 'n': if (literal(p, "null")) { v->type = STRATA_JSON_NULL; return STRATA_OK; } break;
    default:
        if (c == '-' || (c >= '0' && c <= '9')) return parse_number(p, v);
    }
    return perr(p, p->pos, "invalid JSON value");
}

strata_status strata_json_parse(strata_context *ctx, const char *what, const char *text, size_t len,
                                size_t base_offset, strata_json **out) {
    *out = NULL;
    parser p = {ctx, what ? what : "json", (const unsigned char *)text, len, 0, base_offset, 0, 0, 0, STRATA_OK};
    strata_json *root = strata_calloc(1, sizeof *root);
    if (!root) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory parsing JSON", p.what);
    if (parse_value(&p, root, 0) == STRATA_OK) {
        skip_ws(&p);
        if (p.pos != p.len) perr(&p, p.pos, "unexpected text after the JSON value");
    }
    if (p.status) {
        strata_json_free(root);
        return p.status;
    }
    *out = root;
    return STRATA_OK;
}

/* Per thread, so readers on several threads never race on it. */
static _Thread_local uint64_t lookup_comparisons;

uint64_t strata_json_lookup_comparisons(void) { return lookup_comparisons; }

const strata_json *strata_json_get(const strata_json *v, const char *key) {
    if (!v || v->type != STRATA_JSON_OBJECT) return NULL;
    if (!v->order) {
        for (size_t i = 0; i < v->length; i++) {
            lookup_comparisons++;
            if (strcmp(v->keys[i], key) == 0) return &v->items[i];
        }
        return NULL;
    }
    /* lower bound: the first index whose key is not less than key, which is
     * the first occurrence of key when it is present (the sort is stable) */
    size_t lo = 0, hi = v->length;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        lookup_comparisons++;
        if (strcmp(v->keys[v->order[mid]], key) < 0) lo = mid + 1;
        else hi = mid;
    }
    if (lo == v->length) return NULL;
    lookup_comparisons++;
    return strcmp(v->keys[v->order[lo]], key) == 0 ? &v->items[v->order[lo]] : NULL;
}

const strata_json *strata_json_at(const strata_json *v, size_t i) {
    if (!v || v->type != STRATA_JSON_ARRAY || i >= v->length) return NULL;
    return &v->items[i];
}

int strata_json_uint(const strata_json *v, uint64_t max, uint64_t *out) {
    if (!v || v->type != STRATA_JSON_NUMBER) return 0;
    double d = v->number;
    if (!(d >= 0) || d > (double)max || d != floor(d)) return 0;
    *out = (uint64_t)d;
    return 1;
}

const char *strata_json_str(const strata_json *v) {
    return v && v->type == STRATA_JSON_STRING ? v->string : NULL;
}

/* ---- writing ---- */

void strata_strbuf_init(strata_strbuf *b) { memset(b, 0, sizeof *b); }

void strata_strbuf_free(strata_strbuf *b) {
    strata_free(b->data);
    memset(b, 0, sizeof *b);
}

static int reserve(strata_strbuf *b, size_t extra) {
    if (b->failed) return -1;
    if (b->cap - b->len > extra) return 0;
    size_t cap = b->cap ? b->cap : 256;
    while (cap - b->len <= extra) {
        if (cap > ((size_t)-1) / 2) { b->failed = 1; return -1; }
        cap *= 2;
    }
    char *d = strata_realloc(b->data, cap);
    if (!d) { b->failed = 1; return -1; }
    b->data = d;
    b->cap = cap;
    return 0;
}

void strata_strbuf_append(strata_strbuf *b, const void *data, size_t len) {
    if (reserve(b, len)) return;
    memcpy(b->data + b->len, data, len);
    b->len += len;
    b->data[b->len] = 0;
}

void strata_strbuf_puts(strata_strbuf *b, const char *s) { strata_strbuf_append(b, s, strlen(s)); }

void strata_strbuf_printf(strata_strbuf *b, const char *fmt, ...) {
    char small[256];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) { b->failed = 1; return; }
    if ((size_t)n < sizeof small) { strata_strbuf_append(b, small, (size_t)n); return; }
    if (reserve(b, (size_t)n)) return;
    va_start(ap, fmt);
    vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
}

void strata_strbuf_float(strata_strbuf *b, float v) {
    char buf[32];
    int n = strata_format_float(buf, v);
    strata_strbuf_append(b, buf, (size_t)n);
}

void strata_strbuf_double(strata_strbuf *b, double v) {
    char buf[32];
    int n = strata_format_double(buf, v);
    strata_strbuf_append(b, buf, (size_t)n);
}

void strata_strbuf_json_string(strata_strbuf *b, const char *s) {
    strata_strbuf_append(b, "\"", 1);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\') {
            char e[2] = {'\\', (char)*p};
            strata_strbuf_append(b, e, 2);
        } else if (*p < 0x20) {
            strata_strbuf_printf(b, "\\u%04x", *p);
        } else {
            strata_strbuf_append(b, p, 1);
        }
    }
    strata_strbuf_append(b, "\"", 1);
}
