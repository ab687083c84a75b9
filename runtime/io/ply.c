/*
 * PLY reader and writer (Greg Turk's "The PLY Polygon File Format", 1994; the
 * header grammar, scalar types and list properties follow that document, the
 * int8/uint8/.../float64 type aliases follow later rply / Blender usage).
 *
 * Reading: ascii and binary_little_endian (binary_big_endian is refused).
 * Element "vertex": x y z (required), nx ny nz -> point "N", s t / u v /
 * texture_u texture_v / texture_s texture_t -> point "uv", red green blue
 * (integer types are scaled by their maximum: uchar /255, ushort /65535, other
 * integers /255; floats kept) -> point "Cd", alpha -> point "Alpha" (float x1).
 * Element "face": a list property vertex_indices (or vertex_index) with an
 * integer count and index type. Every other scalar vertex property becomes a
 * point attribute (docs/formats.md, "PLY"): a run of properties <b>_x <b>_y
 * [<b>_z [<b>_w]] of one type becomes attribute <b> with 2-4 components,
 * any other property an attribute of its own name; float and double become
 * float attributes, the integer types int attributes (a uint value above
 * 2^31 - 1, or a NaN / Inf float, drops that attribute with a warning, so a
 * file that loaded before still loads). Header lines
 * `comment strata <name> <integer>` whose name holds a ':' become int detail
 * attributes: the name tables ("asset:Trees.Pine" = 0) and mask channel names
 * ("mask:sand" = 0) strata writes. Other elements and list properties are
 * skipped.
 * Before anything is allocated, the element counts of the header are checked
 * against the bytes that follow it: each binary item needs at least its fixed
 * size, each ASCII value at least one character and a separator.
 *
 * Writing: binary_little_endian unless ascii; float x y z, float nx ny nz
 * (point "N"), float s t (point "uv"), uchar red green blue (point "Cd",
 * clamped to [0,1]) and uchar alpha (point "Alpha"); faces as
 * `property list uchar int vertex_indices` (int count when a face has more than
 * 255 corners); a point cloud (strata.Points, or a curve) has no face element.
 * Every other point attribute follows the vertex properties above: float as
 * `property float`, int as `property int`, one property named as the
 * attribute for 1 component, <name>_x <name>_y [<name>_z [<name>_w]] for 2-4
 * (strata_ply_writes says which: names of printable ASCII without spaces
 * whose properties clash with no other). Int detail attributes whose name
 * holds a ':' (name tables) are written as `comment strata <name> <value>`
 * header lines. PLY has no per-corner data: vertex-class "uv" / "N" are not
 * written (strata_save warns about them, once, with everything else the
 * format drops).
 */
#include "io/io.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum ptype { T_NONE = 0, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_F32, T_F64 } ptype;
static const int type_size[] = {0, 1, 1, 2, 2, 4, 4, 4, 8};

static ptype parse_type(const char *s) {
    static const struct { const char *name; ptype t; } names[] = {
        {"char", T_I8},    {"int8", T_I8},     {"uchar", T_U8},    {"uint8", T_U8},     {"short", T_I16},
        {"int16", T_I16},  {"ushort", T_U16},  {"uint16", T_U16},  {"int", T_I32},      {"int32", T_I32},
        {"uint", T_U32},   {"uint32", T_U32},  {"float", T_F32},   {"float32", T_F32},  {"double", T_F64},
        {"float64", T_F64}};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (strcmp(s, names[i].name) == 0) return names[i].t;
    return T_NONE;
}

enum role { R_NONE = 0, R_X, R_Y, R_Z, R_NX, R_NY, R_NZ, R_U, R_V, R_R, R_G, R_B, R_A, R_INDICES, R_COUNT };

typedef struct prop {
    char name[64];
    ptype type;        /* scalar type, or list item type */
    ptype count_type;  /* lists only */
    int is_list;
    int role;
    int gen;           /* vertex: 1 + index of the generic attribute it fills, 0 for none */
    int comp;          /* its component there */
} prop;

/* A point attribute from properties that have no role (header comment). */
typedef struct generic {
    char name[64];
    strata_attr_type type;
    int comps;
    void *data;         /* the attribute's storage in the geometry */
    const char *bad;    /* why it is dropped (a NaN, a uint too big), or NULL */
    uint64_t bad_item;
} generic;

/* A `comment strata <name> <value>` header line: an int detail attribute. */
typedef struct table_entry {
    char name[64];
    int32_t value;
} table_entry;

/* Caps on what one header may ask for: more generic attributes or table
 * entries than this are skipped with a warning (each costs a lookup in the
 * geometry's attribute list, which is linear). */
#define PLY_MAX_GENERIC 1024
#define PLY_MAX_TABLE 4096

typedef struct element {
    char name[64];
    uint64_t count;
    long line;
    prop *props;
    int nprops, cap;
} element;

typedef struct ply_reader {
    strata_context *ctx;
    const char *path;
    const unsigned char *buf;
    size_t len, pos;
    long line;
    int ascii;
    element *elems;
    int nelems, cap;
    uint64_t work;  /* values read, for the stop poll */
    table_entry *table;
    int ntable, cap_table, table_skipped;
} ply_reader;

/* Errors: "path:LINE: ..." in the header and ASCII data, "path: offset N: ..." in binary data. */
static strata_status perr(ply_reader *r, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static strata_status perr(ply_reader *r, const char *fmt, ...) {
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (r->ascii || r->line > 0)
        return strata_fail(r->ctx, STRATA_ERR_PARSE, "%s:%ld: %s", r->path, r->line, msg);
    return strata_fail(r->ctx, STRATA_ERR_PARSE, "%s: offset %zu: %s", r->path, r->pos, msg);
}

static int vertex_role(const char *n) {
    static const struct { const char *name; int role; } roles[] = {
        {"x", R_X},          {"y", R_Y},          {"z", R_Z},           {"nx", R_NX},          {"ny", R_NY},
        {"nz", R_NZ},        {"s", R_U},          {"t", R_V},           {"u", R_U},            {"v", R_V},
        {"texture_u", R_U},  {"texture_v", R_V},  {"texture_s", R_U},   {"texture_t", R_V},    {"red", R_R},
        {"green", R_G},      {"blue", R_B},       {"alpha", R_A}};
    for (size_t i = 0; i < sizeof roles / sizeof roles[0]; i++)
        if (strcmp(n, roles[i].name) == 0) return roles[i].role;
    return R_NONE;
}

/* Splits a header line into at most 8 tokens (in place). */
static int tokens(char *s, char **tok, int max) {
    int n = 0;
    for (;;) {
        while (*s == ' ' || *s == '\t' || *s == '\r') s++;
        if (!*s) break;
        if (n == max) return max + 1;
        tok[n++] = s;
        while (*s && *s != ' ' && *s != '\t' && *s != '\r') s++;
        if (*s) *s++ = 0;
    }
    return n;
}

static int parse_count(const char *s, uint64_t *out) {
    uint64_t v = 0;
    if (!*s) return -1;
    for (; *s; s++) {
        if (*s < '0' || *s > '9') return -1;
        if (v > (UINT64_MAX - 9) / 10) return -1;
        v = v * 10 + (uint64_t)(*s - '0');
    }
    *out = v;
    return 0;
}

/* "comment strata <name> <integer>" with a ':' in the name: one entry of a
 * name table (docs/formats.md). Any other comment is ignored, as is a value
 * that is not a decimal int32 (other tools' comments stay comments). */
static strata_status table_comment(ply_reader *r, char **tok, int nt) {
    if (nt != 4 || strcmp(tok[1], "strata") != 0 || !strchr(tok[2], ':') || strlen(tok[2]) >= 64) return STRATA_OK;
    const char *v = tok[3];
    int neg = *v == '-';
    if (neg) v++;
    if (!*v) return STRATA_OK;
    int64_t x = 0;
    for (; *v; v++) {
        if (*v < '0' || *v > '9') return STRATA_OK;
        x = x * 10 + (*v - '0');
        if (x > (int64_t)INT32_MAX + 1) return STRATA_OK;
    }
    if (neg) x = -x;
    if (x > INT32_MAX || x < INT32_MIN) return STRATA_OK;
    if (r->ntable == PLY_MAX_TABLE) { r->table_skipped++; return STRATA_OK; }
    if (r->ntable == r->cap_table) {
        int cap = r->cap_table ? r->cap_table * 2 : 16;
        table_entry *t = strata_realloc(r->table, (size_t)cap * sizeof *t);
        if (!t) return strata_fail(r->ctx, STRATA_ERR_NOMEM, "%s: out of memory", r->path);
        r->table = t;
        r->cap_table = cap;
    }
    table_entry *e = &r->table[r->ntable++];
    snprintf(e->name, sizeof e->name, "%s", tok[2]);
    e->value = (int32_t)x;
    return STRATA_OK;
}

static strata_status parse_header(ply_reader *r) {
    const unsigned char *b = r->buf;
    size_t n = r->len;
    if (n < 4 || memcmp(b, "ply", 3) != 0 || (b[3] != '\n' && b[3] != '\r')) {
        r->line = 1;
        return perr(r, "not a PLY file (first line must be 'ply')");
    }
    int have_format = 0;
    size_t pos = 0;
    r->line = 0;
    for (;;) {
        if (pos >= n) return perr(r, "missing end_header");
        const unsigned char *nl = memchr(b + pos, '\n', n - pos);
        if (!nl) { r->line++; return perr(r, "missing end_header"); }
        size_t ll = (size_t)(nl - (b + pos));
        r->line++;
        if (ll > 4096) return perr(r, "header line too long");
        if (memchr(b + pos, 0, ll)) return perr(r, "NUL byte in the header");
        char line[4097];
        memcpy(line, b + pos, ll);
        line[ll] = 0;
        pos += ll + 1;
        char *tok[9];
        int nt = tokens(line, tok, 8);
        if (r->line == 1) continue; /* "ply" */
        if (nt == 0) continue;
        if (strcmp(tok[0], "comment") == 0) {
            strata_status ts = table_comment(r, tok, nt);
            if (ts) return ts;
            continue;
        }
        if (strcmp(tok[0], "obj_info") == 0) continue;
        if (nt > 8) return perr(r, "too many words in header line");
        if (strcmp(tok[0], "end_header") == 0) {
            if (!have_format) return perr(r, "missing 'format' line");
            r->pos = pos;
            return STRATA_OK;
        }
        if (strcmp(tok[0], "format") == 0) {
            if (nt != 3 || have_format) return perr(r, "bad 'format' line");
            if (strcmp(tok[1], "ascii") == 0) r->ascii = 1;
            else if (strcmp(tok[1], "binary_little_endian") == 0) r->ascii = 0;
            else if (strcmp(tok[1], "binary_big_endian") == 0)
                return perr(r, "binary_big_endian PLY is not supported (convert to binary_little_endian or ascii)");
            else return perr(r, "unknown PLY format '%.40s'", tok[1]);
            if (strcmp(tok[2], "1.0") != 0) return perr(r, "unsupported PLY version '%.20s'", tok[2]);
            have_format = 1;
        } else if (strcmp(tok[0], "element") == 0) {
            if (nt != 3) return perr(r, "'element' needs a name and a count");
            if (r->nelems == r->cap) {
                if (r->cap >= 1024) return perr(r, "too many elements");
                int cap = r->cap ? r->cap * 2 : 4;
                element *e = strata_realloc(r->elems, (size_t)cap * sizeof *e);
                if (!e) return strata_fail(r->ctx, STRATA_ERR_NOMEM, "%s: out of memory", r->path);
                r->elems = e;
                r->cap = cap;
            }
            element *e = &r->elems[r->nelems++];
            memset(e, 0, sizeof *e);
            snprintf(e->name, sizeof e->name, "%s", tok[1]);
            e->line = r->line;
            if (parse_count(tok[2], &e->count)) return perr(r, "bad element count '%.40s'", tok[2]);
            for (int i = 0; i < r->nelems - 1; i++)
                if (strcmp(r->elems[i].name, e->name) == 0) return perr(r, "element '%s' declared twice", e->name);
        } else if (strcmp(tok[0], "property") == 0) {
            if (!r->nelems) return perr(r, "'property' before any 'element'");
            element *e = &r->elems[r->nelems - 1];
            prop p;
            memset(&p, 0, sizeof p);
            if (nt >= 2 && strcmp(tok[1], "list") == 0) {
                if (nt != 5) return perr(r, "'property list' needs a count type, an item type and a name");
                p.is_list = 1;
                p.count_type = parse_type(tok[2]);
                p.type = parse_type(tok[3]);
                if (!p.count_type || !p.type) return perr(r, "unknown property type");
                if (p.count_type == T_F32 || p.count_type == T_F64) return perr(r, "list count type must be an integer type");
                snprintf(p.name, sizeof p.name, "%s", tok[4]);
            } else {
                if (nt != 3) return perr(r, "'property' needs a type and a name");
                p.type = parse_type(tok[1]);
                if (!p.type) return perr(r, "unknown property type '%.40s'", tok[1]);
                snprintf(p.name, sizeof p.name, "%s", tok[2]);
            }
            if (strcmp(e->name, "vertex") == 0 && !p.is_list) p.role = vertex_role(p.name);
            if (strcmp(e->name, "face") == 0 && p.is_list &&
                (strcmp(p.name, "vertex_indices") == 0 || strcmp(p.name, "vertex_index") == 0)) {
                if (p.type == T_F32 || p.type == T_F64) return perr(r, "face indices must have an integer type");
                p.role = R_INDICES;
            }
            for (int i = 0; i < e->nprops; i++) {
                if (strcmp(e->props[i].name, p.name) == 0) return perr(r, "property '%s' declared twice", p.name);
                if (p.role && e->props[i].role == p.role) p.role = R_NONE; /* an alias already claimed it */
            }
            if (e->nprops == e->cap) {
                if (e->cap >= 4096) return perr(r, "too many properties");
                int cap = e->cap ? e->cap * 2 : 8;
                prop *pp = strata_realloc(e->props, (size_t)cap * sizeof *pp);
                if (!pp) return strata_fail(r->ctx, STRATA_ERR_NOMEM, "%s: out of memory", r->path);
                e->props = pp;
                e->cap = cap;
            }
            e->props[e->nprops++] = p;
        } else {
            return perr(r, "unknown header keyword '%.40s'", tok[0]);
        }
    }
}

/* ---- data cursor ---- */

static int is_space(unsigned char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

/* Reads one value of type t as a double. Every STRATA_IO_POLL values it
 * polls for a stop, which also bounds the work inside one long list. */
static strata_status read_value(ply_reader *r, ptype t, double *out) {
    if (r->work++ % STRATA_IO_POLL == 0) {
        strata_status s = strata_check_stop(r->ctx, r->path);
        if (s) return s;
    }
    if (!r->ascii) {
        size_t k = (size_t)type_size[t];
        if (r->len - r->pos < k) return perr(r, "unexpected end of file (truncated data)");
        const unsigned char *b = r->buf + r->pos;
        uint64_t u = 0;
        for (size_t i = 0; i < k; i++) u |= (uint64_t)b[i] << (8 * i); /* little endian */
        switch (t) {
        case T_I8: *out = (int8_t)u; break;
        case T_U8: *out = (uint8_t)u; break;
        case T_I16: *out = (int16_t)u; break;
        case T_U16: *out = (uint16_t)u; break;
        case T_I32: *out = (int32_t)(uint32_t)u; break;
        case T_U32: *out = (uint32_t)u; break;
        case T_F32: { uint32_t w = (uint32_t)u; float f; memcpy(&f, &w, 4); *out = f; break; }
        case T_F64: { double d; memcpy(&d, &u, 8); *out = d; break; }
        default: *out = 0;
        }
        r->pos += k;
        return STRATA_OK;
    }
    while (r->pos < r->len && is_space(r->buf[r->pos])) {
        if (r->buf[r->pos] == '\n') r->line++;
        r->pos++;
    }
    if (r->pos >= r->len) return perr(r, "unexpected end of file (more values expected)");
    size_t start = r->pos, end = start;
    while (end < r->len && !is_space(r->buf[end])) end++;
    char tok[64];
    if (end - start >= sizeof tok) return perr(r, "number too long");
    memcpy(tok, r->buf + start, end - start);
    tok[end - start] = 0;
    r->pos = end;
    if (t == T_F32 || t == T_F64) {
        const char *e;
        if (strata_parse_double(tok, &e, out) || *e) return perr(r, "bad number '%s'", tok);
        return STRATA_OK;
    }
    /* integers: optional sign and digits, in range of the declared type */
    const char *s = tok;
    int neg = 0;
    if (*s == '-' || *s == '+') neg = *s++ == '-';
    if (!*s) return perr(r, "bad integer '%s'", tok);
    double v = 0;
    for (; *s; s++) {
        if (*s < '0' || *s > '9') return perr(r, "bad integer '%s'", tok);
        v = v * 10 + (*s - '0');
        if (v > 1e10) return perr(r, "integer '%s' out of range", tok);
    }
    if (neg) v = -v;
    static const double lo[] = {0, -128, 0, -32768, 0, -2147483648.0, 0, 0, 0};
    static const double hi[] = {0, 127, 255, 32767, 65535, 2147483647.0, 4294967295.0, 0, 0};
    if (v < lo[t] || v > hi[t]) return perr(r, "integer '%s' out of range for its type", tok);
    *out = v;
    return STRATA_OK;
}

static strata_status check_sizes(ply_reader *r) {
    /* Refuse counts the remaining bytes cannot hold before allocating anything. */
    size_t remaining = r->len - r->pos;
    uint64_t need = 0;
    for (int i = 0; i < r->nelems; i++) {
        element *e = &r->elems[i];
        uint64_t per = 0;
        for (int j = 0; j < e->nprops; j++) {
            const prop *p = &e->props[j];
            if (r->ascii) per += 2; /* a digit and a separator */
            else per += (uint64_t)type_size[p->is_list ? p->count_type : p->type];
        }
        if (!per) {
            /* items of no bytes: no file size bounds their count, and reading
             * them would loop count times over nothing */
            if (!e->count) continue;
            long saved = r->line;
            r->line = e->line;
            strata_status s = perr(r, "element '%s' declares %llu items but has no properties", e->name,
                                   (unsigned long long)e->count);
            r->line = saved;
            return s;
        }
        if (e->count > (UINT64_MAX - need) / per) need = UINT64_MAX;
        else need += e->count * per;
        uint64_t slack = r->ascii ? 1 : 0; /* the last value may end the file without a separator */
        if (need > remaining + slack) {
            long saved = r->line;
            r->line = r->ascii ? e->line : 0;
            strata_status s = r->ascii
                ? perr(r, "element '%s' declares %llu items but only %zu bytes of data follow the header", e->name,
                       (unsigned long long)e->count, remaining)
                : strata_fail(r->ctx, STRATA_ERR_PARSE,
                              "%s: offset %zu: element '%s' declares %llu items (at least %llu bytes) but only %zu bytes follow the header",
                              r->path, r->pos, e->name, (unsigned long long)e->count,
                              (unsigned long long)need, remaining);
            r->line = saved;
            return s;
        }
    }
    return STRATA_OK;
}

static int finite_float(double v) { return isfinite(v) && fabs(v) <= FLT_MAX; }

/* The attribute names the vertex roles fill; a generic property may not take them. */
static int standard_name(const char *n) {
    return !strcmp(n, "P") || !strcmp(n, "N") || !strcmp(n, "uv") || !strcmp(n, "Cd") || !strcmp(n, "Alpha");
}

/* 0..3 when n ends in "_x", "_y", "_z" or "_w" after at least one character
 * (the base's length in *base_len), otherwise -1. */
static int axis_suffix(const char *n, size_t *base_len) {
    size_t l = strlen(n);
    if (l < 3 || n[l - 2] != '_') return -1;
    static const char axes[] = "xyzw";
    for (int k = 0; k < 4; k++)
        if (n[l - 1] == axes[k]) { *base_len = l - 2; return k; }
    return -1;
}

static strata_attr_type attr_type_of(ptype t) { return t == T_F32 || t == T_F64 ? STRATA_FLOAT : STRATA_INT; }

/* Plans the point attributes of the vertex properties without a role: a run
 * <b>_x <b>_y [<b>_z [<b>_w]] of one type is one attribute <b>, any other
 * property one attribute of its own name. A name taken twice (or by a
 * standard attribute) and attributes past PLY_MAX_GENERIC are skipped, with
 * one warning. Sets each property's gen / comp; the plan goes to *out. */
static strata_status plan_generics(ply_reader *r, element *ve, generic **out, int *nout) {
    generic *gen = NULL;
    int n = 0, cap = 0, skipped = 0;
    char first_skipped[64] = "";
    for (int j = 0; j < ve->nprops;) {
        const prop *p = &ve->props[j];
        if (p->is_list || p->role || vertex_role(p->name) != R_NONE) { j++; continue; }
        int run = 1;
        size_t base_len = 0;
        if (axis_suffix(p->name, &base_len) == 0) {
            while (run < 4 && j + run < ve->nprops) {
                const prop *q = &ve->props[j + run];
                size_t ql = 0;
                if (q->is_list || q->role || q->type != p->type || axis_suffix(q->name, &ql) != run || ql != base_len ||
                    strncmp(q->name, p->name, base_len) != 0)
                    break;
                run++;
            }
        }
        char name[64];
        if (run > 1) { memcpy(name, p->name, base_len); name[base_len] = 0; }
        else snprintf(name, sizeof name, "%s", p->name);
        int taken = standard_name(name) || n == PLY_MAX_GENERIC;
        for (int k = 0; k < n && !taken; k++) taken = strcmp(gen[k].name, name) == 0;
        if (taken) {
            if (!skipped++) snprintf(first_skipped, sizeof first_skipped, "%s", p->name);
            j += run;
            continue;
        }
        if (n == cap) {
            cap = cap ? cap * 2 : 8;
            generic *g2 = strata_realloc(gen, (size_t)cap * sizeof *g2);
            if (!g2) { strata_free(gen); return strata_fail(r->ctx, STRATA_ERR_NOMEM, "%s: out of memory", r->path); }
            gen = g2;
        }
        generic *a = &gen[n];
        memset(a, 0, sizeof *a);
        snprintf(a->name, sizeof a->name, "%s", name);
        a->type = attr_type_of(p->type);
        a->comps = run;
        for (int k = 0; k < run; k++) {
            ve->props[j + k].gen = n + 1;
            ve->props[j + k].comp = k;
        }
        n++;
        j += run;
    }
    if (skipped)
        strata_warn(r->ctx, "%s: %d vertex propert%s skipped (the first, '%s': its attribute name is taken, or more than %d attributes)",
                    r->path, skipped, skipped == 1 ? "y" : "ies", first_skipped, PLY_MAX_GENERIC);
    *out = gen;
    *nout = n;
    return STRATA_OK;
}

/* Stores value v of a generic attribute's component; a value the attribute
 * cannot hold marks it dropped (the first offending vertex is reported). */
static void store_generic(generic *a, const prop *p, uint64_t item, double v) {
    if (a->bad) return;
    size_t at = (size_t)item * (size_t)a->comps + (size_t)p->comp;
    if (a->type == STRATA_FLOAT) {
        if (!finite_float(v)) { a->bad = "is not a finite float"; a->bad_item = item; return; }
        ((float *)a->data)[at] = (float)v;
    } else {
        if (v > (double)INT32_MAX) { a->bad = "is above 2^31 - 1 (an int attribute's limit)"; a->bad_item = item; return; }
        ((int32_t *)a->data)[at] = (int32_t)v;
    }
}

static double colour_scale(ptype t) {
    switch (t) {
    case T_U16: return 1.0 / 65535.0;
    case T_F32: case T_F64: return 1.0;
    default: return 1.0 / 255.0;
    }
}

strata_status strata_ply_read(strata_context *ctx, const char *path, strata_geo **out) {
    *out = NULL;
    unsigned char *buf;
    size_t len;
    strata_status s = strata_read_file(ctx, path, SIZE_MAX, &buf, &len);
    if (s) return s;
    ply_reader r;
    memset(&r, 0, sizeof r);
    r.ctx = ctx;
    r.path = path;
    r.buf = buf;
    r.len = len;
    strata_geo *g = NULL;
    uint32_t *face_start = NULL, *corners = NULL;
    float *attr[R_COUNT] = {0};
    generic *gen = NULL;
    int ngen = 0;
    size_t ncorners = 0, cap_corners = 0, nfaces = 0;
    s = parse_header(&r);
    if (s) goto done;
    if (r.ascii) r.line++; /* the data starts on the line after end_header */
    else r.line = 0;
    s = check_sizes(&r);
    if (s) goto done;
    element *ve = NULL, *fe = NULL;
    for (int i = 0; i < r.nelems; i++) {
        if (strcmp(r.elems[i].name, "vertex") == 0) ve = &r.elems[i];
        if (strcmp(r.elems[i].name, "face") == 0) fe = &r.elems[i];
    }
    if (!ve) { r.line = 1; s = perr(&r, "no 'vertex' element"); goto done; }
    int has[R_COUNT] = {0};
    for (int j = 0; j < ve->nprops; j++) has[ve->props[j].role] = 1;
    if (!has[R_X] || !has[R_Y] || !has[R_Z]) {
        long l = r.line; r.line = ve->line;
        s = perr(&r, "element 'vertex' needs properties x, y and z");
        r.line = l;
        goto done;
    }
    if (ve->count > UINT32_MAX) { s = strata_fail(ctx, STRATA_ERR_LIMIT, "%s: more than 2^32 vertices", path); goto done; }
    int has_faces = fe && fe->count > 0;
    if (fe) {
        int idx = 0;
        for (int j = 0; j < fe->nprops; j++) idx |= fe->props[j].role == R_INDICES;
        if (!idx) {
            long l = r.line; r.line = fe->line;
            s = perr(&r, "element 'face' has no 'vertex_indices' list property");
            r.line = l;
            goto done;
        }
        if (fe->count > UINT32_MAX / 4) { s = strata_fail(ctx, STRATA_ERR_LIMIT, "%s: too many faces", path); goto done; }
    }
    size_t np = (size_t)ve->count;
    g = strata_geo_new(has_faces ? STRATA_MESH : STRATA_POINTS, np);
    if (!g) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for %zu points", path, np); goto done; }
    /* scratch per role (one float per point) */
    for (int k = R_X; k <= R_A; k++)
        if (has[k]) {
            attr[k] = strata_malloc((np ? np : 1) * sizeof(float));
            if (!attr[k]) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
        }
    /* generic point attributes: planned from the header, their storage is
     * the geometry's own (checked against the memory cap first; the size
     * check above already bounds it by the file: at least a byte per value) */
    if ((s = plan_generics(&r, ve, &gen, &ngen))) goto done;
    if (ngen) {
        double bytes = 0;
        for (int k = 0; k < ngen; k++) bytes += (double)np * 4.0 * gen[k].comps;
        char what[300];
        snprintf(what, sizeof what, "%s: %d point attributes", path, ngen);
        if ((s = strata_check_memory(ctx, what, bytes, NULL))) goto done;
        for (int k = 0; k < ngen; k++) {
            gen[k].data = strata_geo_add(ctx, g, STRATA_POINT, gen[k].name, gen[k].type, gen[k].comps);
            if (!gen[k].data) { s = strata_last_status(ctx); goto done; }
        }
    }
    if (has_faces) {
        face_start = strata_malloc(((size_t)fe->count + 1) * 4);
        if (!face_start) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
        face_start[0] = 0;
    }
    for (int i = 0; i < r.nelems; i++) {
        element *e = &r.elems[i];
        for (uint64_t item = 0; item < e->count; item++) {
            int counted = 0; /* a face with several index lists uses only the first */
            for (int j = 0; j < e->nprops; j++) {
                const prop *p = &e->props[j];
                double v;
                if (!p->is_list) {
                    if ((s = read_value(&r, p->type, &v))) goto done;
                    if (e == ve && p->gen) store_generic(&gen[p->gen - 1], p, item, v);
                    if (e == ve && p->role) {
                        if (!finite_float(v)) {
                            s = perr(&r, "vertex %llu: property '%s' is not a finite float", (unsigned long long)item, p->name);
                            goto done;
                        }
                        if (p->role >= R_R && p->role <= R_A) v *= colour_scale(p->type);
                        attr[p->role][item] = (float)v;
                    }
                    continue;
                }
                double cnt;
                if ((s = read_value(&r, p->count_type, &cnt))) goto done;
                if (cnt < 0) { s = perr(&r, "%s %llu: negative list length", e->name, (unsigned long long)item); goto done; }
                size_t n = (size_t)cnt;
                /* the list's items must fit in what is left of the file */
                size_t min_item = r.ascii ? 2 : (size_t)type_size[p->type];
                if (n > (r.len - r.pos + 1) / min_item) {
                    s = perr(&r, "%s %llu: list of %zu items runs past the end of the file", e->name,
                             (unsigned long long)item, n);
                    goto done;
                }
                int use = e == fe && p->role == R_INDICES && !counted;
                if (use) {
                    if (n < 3) {
                        s = perr(&r, "face %llu has too few corners (%zu, at least 3 needed)", (unsigned long long)item, n);
                        goto done;
                    }
                    if (ncorners + n > UINT32_MAX) { s = strata_fail(ctx, STRATA_ERR_LIMIT, "%s: more than 2^32 corners", path); goto done; }
                    if (ncorners + n > cap_corners) {
                        size_t cap = cap_corners ? cap_corners : 256;
                        while (cap < ncorners + n) cap *= 2;
                        uint32_t *c = strata_realloc(corners, cap * 4);
                        if (!c) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
                        corners = c;
                        cap_corners = cap;
                    }
                }
                for (size_t k = 0; k < n; k++) {
                    if ((s = read_value(&r, p->type, &v))) goto done;
                    if (use) {
                        if (!(v >= 0 && v < (double)np)) {
                            s = perr(&r, "face %llu: vertex index %.0f out of range (%zu vertices)",
                                     (unsigned long long)item, v, np);
                            goto done;
                        }
                        corners[ncorners++] = (uint32_t)v;
                    }
                }
                if (use) {
                    counted = 1;
                    face_start[++nfaces] = (uint32_t)ncorners;
                }
            }
        }
    }
    if (!r.ascii && r.pos != r.len)
        strata_warn(ctx, "%s: offset %zu: %zu bytes after the last element ignored", path, r.pos, r.len - r.pos);
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < np; i++) {
        P[3 * i] = attr[R_X][i];
        P[3 * i + 1] = attr[R_Y][i];
        P[3 * i + 2] = attr[R_Z][i];
    }
    if (has_faces && (s = strata_geo_set_faces(ctx, g, nfaces, face_start, corners, ncorners))) goto done;
    static const struct { const char *name; int roles[3]; int n; } outs[] = {
        {"N", {R_NX, R_NY, R_NZ}, 3}, {"uv", {R_U, R_V, 0}, 2}, {"Cd", {R_R, R_G, R_B}, 3}, {"Alpha", {R_A, 0, 0}, 1}};
    for (size_t o = 0; o < sizeof outs / sizeof outs[0]; o++) {
        int any = 0;
        for (int k = 0; k < outs[o].n; k++) any |= has[outs[o].roles[k]];
        if (!any) continue;
        float *d = strata_geo_add(ctx, g, STRATA_POINT, outs[o].name, STRATA_FLOAT, outs[o].n);
        if (!d) { s = strata_last_status(ctx); goto done; }
        for (int k = 0; k < outs[o].n; k++) {
            const float *src = attr[outs[o].roles[k]];
            if (src) for (size_t i = 0; i < np; i++) d[(size_t)outs[o].n * i + k] = src[i];
        }
    }
    for (int k = 0; k < ngen; k++)
        if (gen[k].bad) {
            strata_warn(ctx, "%s: vertex %llu: a value of attribute '%s' %s; the attribute is not read", path,
                        (unsigned long long)gen[k].bad_item, gen[k].name, gen[k].bad);
            strata_geo_remove(g, STRATA_POINT, gen[k].name);
        }
    /* the name tables of the header comments */
    for (int k = 0; k < r.ntable; k++) {
        if (k % 256 == 0 && (s = strata_check_stop(ctx, path))) goto done;
        int32_t *d = strata_geo_add(ctx, g, STRATA_DETAIL, r.table[k].name, STRATA_INT, 1);
        if (!d) { s = strata_last_status(ctx); goto done; }
        d[0] = r.table[k].value;
    }
    if (r.table_skipped)
        strata_warn(ctx, "%s: %d 'comment strata' name table entries past the first %d skipped", path, r.table_skipped,
                    PLY_MAX_TABLE);
done:
    strata_free(gen);
    strata_free(r.table);
    for (int k = 0; k < R_COUNT; k++) strata_free(attr[k]);
    strata_free(face_start);
    strata_free(corners);
    for (int i = 0; i < r.nelems; i++) strata_free(r.elems[i].props);
    strata_free(r.elems);
    strata_free(buf);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

/* ---- writer ---- */

static void put_u32(unsigned char *d, uint32_t v) {
    for (int i = 0; i < 4; i++) d[i] = (unsigned char)(v >> (8 * i));
}

static void put_f32(unsigned char *d, float f) {
    uint32_t u;
    memcpy(&u, &f, 4);
    put_u32(d, u);
}

static unsigned char to_u8(float v) {
    if (!(v > 0)) return 0;
    if (v >= 1) return 255;
    return (unsigned char)lrintf(v * 255.0f);
}

/* A point float attribute with at least comps components, or NULL. Vertex
 * (corner) attributes PLY cannot hold are not warned about here: strata_save
 * already lists every attribute a format drops in one warning, and a second
 * one from the writer said the same thing twice. */
static const strata_attr *point_float(const strata_geo *g, const char *name, int comps) {
    const strata_attr *a = strata_geo_find(g, STRATA_POINT, name);
    if (a && (a->type != STRATA_FLOAT || a->components < comps)) a = NULL;
    return a;
}

/* ---- generic point attributes and name tables (docs/formats.md, "PLY") ---- */

/* Printable ASCII without spaces: a PLY header word (the header is split on
 * whitespace, so a name with a space would read back as two words). */
static int header_word(const char *n) {
    if (!*n) return 0;
    for (; *n; n++)
        if ((unsigned char)*n <= 0x20 || (unsigned char)*n >= 0x7F) return 0;
    return 1;
}

/* Callers check that a vector attribute's name leaves room for the suffix. */
static void generic_prop_name(const strata_attr *a, int k, char out[64]) {
    size_t n = strlen(a->name); /* < STRATA_ATTR_NAME_MAX (64) */
    memcpy(out, a->name, n);
    if (a->components > 1 && n + 2 < 64) {
        out[n++] = '_';
        out[n++] = "xyzw"[k];
    }
    out[n] = 0;
}

/* The index of an attribute of plan that the reader's grouping would take
 * into the previous attribute's run (a vector "q" written as q_x q_y q_z
 * followed by a scalar "q_w", or scalars "b_x" and "b_y" of one type), or -1
 * when the reader gets back exactly the planned attributes. */
static int misread(const strata_attr *const *plan, int n) {
    for (int i = 0; i + 1 < n; i++) {
        const strata_attr *a = plan[i], *b = plan[i + 1];
        size_t base_len = strlen(a->name);
        int len = a->components;
        if (len == 1 && axis_suffix(a->name, &base_len) != 0) continue;
        if (len == 4 || b->type != a->type) continue;
        char first[64];
        generic_prop_name(b, 0, first);
        size_t bl = 0;
        if (axis_suffix(first, &bl) == len && bl == base_len && strncmp(first, a->name, base_len) == 0) return i + 1;
    }
    return -1;
}

/* The generic point attributes the writer writes, in the order it writes
 * them, into plan (PLY_MAX_GENERIC entries); returns their count. Not
 * written: the standard names, names that are not header words, names whose
 * properties would clash with a standard property or another attribute's,
 * and an attribute the reader would merge with its neighbour even after it
 * was moved to the end of the list. */
static int plan_writes(const strata_geo *g, const strata_attr **plan) {
    int n = 0;
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        if (a->cls != STRATA_POINT || standard_name(a->name) || !header_word(a->name)) continue;
        if (a->components > 1 && strlen(a->name) + 2 >= 64) continue;
        int ok = n < PLY_MAX_GENERIC;
        for (int k = 0; k < a->components && ok; k++) {
            char pn[64], other[64];
            generic_prop_name(a, k, pn);
            if (vertex_role(pn) != R_NONE) ok = 0;
            for (int j = 0; j < n && ok; j++)
                for (int kk = 0; kk < plan[j]->components && ok; kk++) {
                    generic_prop_name(plan[j], kk, other);
                    ok = strcmp(pn, other) != 0;
                }
        }
        if (ok) plan[n++] = a;
    }
    const strata_attr *moved[PLY_MAX_GENERIC];
    int nmoved = 0;
    for (int bad; (bad = misread(plan, n)) >= 0;) {
        const strata_attr *a = plan[bad];
        int was_moved = 0;
        for (int j = 0; j < nmoved; j++) was_moved |= moved[j] == a;
        memmove(plan + bad, plan + bad + 1, (size_t)(n - bad - 1) * sizeof *plan);
        if (was_moved) n--;
        else { plan[n - 1] = a; moved[nmoved++] = a; }
    }
    return n;
}

/* An int detail attribute written as a `comment strata <name> <value>` line. */
static int table_attr(const strata_attr *a) {
    return a->cls == STRATA_DETAIL && a->type == STRATA_INT && a->components == 1 && strchr(a->name, ':') &&
           header_word(a->name);
}

int strata_ply_writes(const strata_geo *g, const strata_attr *a) {
    if (a->cls == STRATA_POINT) {
        if (!strcmp(a->name, "P")) return 1;
        if (!strcmp(a->name, "N")) return point_float(g, "N", 3) == a;
        if (!strcmp(a->name, "uv")) return point_float(g, "uv", 2) == a;
        if (!strcmp(a->name, "Cd")) return point_float(g, "Cd", 3) == a;
        if (!strcmp(a->name, "Alpha")) return point_float(g, "Alpha", 1) == a;
        const strata_attr *plan[PLY_MAX_GENERIC];
        int n = plan_writes(g, plan);
        for (int i = 0; i < n; i++)
            if (plan[i] == a) return 1;
        return 0;
    }
    if (table_attr(a)) {
        size_t k = 0;
        for (size_t i = 0; i < g->nattrs && &g->attrs[i] != a; i++) k += table_attr(&g->attrs[i]);
        return k < PLY_MAX_TABLE;
    }
    return 0;
}

/* Before element i of a writing loop: every STRATA_IO_POLL elements a stop
 * ends the write (*s set); a failed write ends it too (the commit reports its
 * errno). Returns 1 when the loop must end. */
static int write_poll(strata_context *ctx, strata_outfile *f, size_t i, strata_status *s) {
    if (i % STRATA_IO_POLL == 0 && (*s = strata_check_stop(ctx, f->path)) != STRATA_OK) return 1;
    return f->error != 0;
}

strata_status strata_ply_write(strata_context *ctx, const strata_geo *g, const char *path, int ascii) {
    if (strata_geo_has_nonfinite(g, 1))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: geometry has NaN or Inf values; not written", path);
    const strata_attr *N = point_float(g, "N", 3);
    const strata_attr *uv = point_float(g, "uv", 2);
    const strata_attr *cd = point_float(g, "Cd", 3);
    const strata_attr *alpha = point_float(g, "Alpha", 1);
    int faces = g->kind == STRATA_MESH;
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    int big_faces = 0;
    for (size_t f = 0; faces && f < g->nfaces; f++) big_faces |= fs[f + 1] - fs[f] > 255;
    strata_status s = strata_check_stop(ctx, path);
    if (s) return s;
    const strata_attr **plan = strata_malloc(PLY_MAX_GENERIC * sizeof *plan);
    if (!plan) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path);
    int ngen = plan_writes(g, plan);
    size_t gen_values = 0;
    for (int i = 0; i < ngen; i++) gen_values += (size_t)plan[i]->components;
    /* one vertex record: 8 floats of the standard properties, 4 colour bytes,
     * then the generic values (4 bytes binary, at most 34 characters ASCII) */
    size_t rec_cap = 8 * 34 + 4 * 5 + 2 + gen_values * 34;
    char *rec = strata_malloc(rec_cap);
    if (!rec) { strata_free(plan); return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); }
    strata_outfile out;
    if ((s = strata_outfile_open(ctx, &out, path))) { strata_free(plan); strata_free(rec); return s; }
    strata_outfile_printf(&out, "ply\nformat %s 1.0\ncomment strata %s\n", ascii ? "ascii" : "binary_little_endian",
                          STRATA_VERSION);
    for (size_t i = 0, k = 0; i < g->nattrs; i++)
        if (table_attr(&g->attrs[i]) && k++ < PLY_MAX_TABLE)
            strata_outfile_printf(&out, "comment strata %s %d\n", g->attrs[i].name,
                                  (int)((const int32_t *)g->attrs[i].data->data)[0]);
    strata_outfile_printf(&out, "element vertex %zu\n", g->npoints);
    strata_outfile_puts(&out, "property float x\nproperty float y\nproperty float z\n");
    if (N) strata_outfile_puts(&out, "property float nx\nproperty float ny\nproperty float nz\n");
    if (uv) strata_outfile_puts(&out, "property float s\nproperty float t\n");
    if (cd) strata_outfile_puts(&out, "property uchar red\nproperty uchar green\nproperty uchar blue\n");
    if (alpha) strata_outfile_puts(&out, "property uchar alpha\n");
    for (int i = 0; i < ngen; i++)
        for (int k = 0; k < plan[i]->components; k++) {
            char pn[64];
            generic_prop_name(plan[i], k, pn);
            strata_outfile_printf(&out, "property %s %s\n", plan[i]->type == STRATA_FLOAT ? "float" : "int", pn);
        }
    if (faces)
        strata_outfile_printf(&out, "element face %zu\nproperty list %s int vertex_indices\n", g->nfaces,
                              big_faces ? "int" : "uchar");
    strata_outfile_puts(&out, "end_header\n");
    const float *P = strata_geo_P(g);
    for (size_t i = 0; i < g->npoints; i++) {
        if (write_poll(ctx, &out, i, &s)) goto end;
        float fv[8];
        int nf = 0;
        for (int j = 0; j < 3; j++) fv[nf++] = P[3 * i + j];
        if (N) for (int j = 0; j < 3; j++) fv[nf++] = ((const float *)N->data->data)[(size_t)N->components * i + j];
        if (uv) for (int j = 0; j < 2; j++) fv[nf++] = ((const float *)uv->data->data)[(size_t)uv->components * i + j];
        unsigned char c[4];
        int nc = 0;
        if (cd) for (int j = 0; j < 3; j++) c[nc++] = to_u8(((const float *)cd->data->data)[(size_t)cd->components * i + j]);
        if (alpha) c[nc++] = to_u8(((const float *)alpha->data->data)[(size_t)alpha->components * i]);
        if (ascii) {
            char *line = rec;
            size_t k = 0;
            for (int j = 0; j < nf; j++) {
                if (j) line[k++] = ' ';
                k += (size_t)strata_format_float(line + k, fv[j]);
            }
            for (int j = 0; j < nc; j++) k += (size_t)snprintf(line + k, rec_cap - k, " %u", c[j]);
            for (int a = 0; a < ngen; a++)
                for (int j = 0; j < plan[a]->components; j++) {
                    size_t at = (size_t)plan[a]->components * i + (size_t)j;
                    line[k++] = ' ';
                    if (plan[a]->type == STRATA_FLOAT) k += (size_t)strata_format_float(line + k, ((const float *)plan[a]->data->data)[at]);
                    else k += (size_t)snprintf(line + k, rec_cap - k, "%d", (int)((const int32_t *)plan[a]->data->data)[at]);
                }
            line[k++] = '\n';
            strata_outfile_write(&out, line, k);
        } else {
            unsigned char *b = (unsigned char *)rec;
            for (int j = 0; j < nf; j++) put_f32(b + 4 * j, fv[j]);
            memcpy(b + 4 * nf, c, (size_t)nc);
            size_t k = (size_t)(4 * nf + nc);
            for (int a = 0; a < ngen; a++)
                for (int j = 0; j < plan[a]->components; j++, k += 4) {
                    /* floats and int32 alike: the 4 bytes, little endian */
                    uint32_t u;
                    memcpy(&u, (const unsigned char *)plan[a]->data->data + 4 * ((size_t)plan[a]->components * i + (size_t)j), 4);
                    put_u32(b + k, u);
                }
            strata_outfile_write(&out, b, k);
        }
    }
    for (size_t f = 0; faces && f < g->nfaces; f++) {
        if (write_poll(ctx, &out, f, &s)) goto end;
        uint32_t n = fs[f + 1] - fs[f];
        char tok[16];
        if (ascii) strata_outfile_write(&out, tok, (size_t)snprintf(tok, sizeof tok, "%u", n));
        else {
            unsigned char b[4];
            if (big_faces) { put_u32(b, n); strata_outfile_write(&out, b, 4); }
            else { b[0] = (unsigned char)n; strata_outfile_write(&out, b, 1); }
        }
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            if (c % STRATA_IO_POLL == 0 && write_poll(ctx, &out, 0, &s)) goto end; /* one huge polygon */
            if (ascii) strata_outfile_write(&out, tok, (size_t)snprintf(tok, sizeof tok, " %u", cp[c]));
            else {
                unsigned char b[4];
                put_u32(b, cp[c]);
                strata_outfile_write(&out, b, 4);
            }
        }
        if (ascii) strata_outfile_write(&out, "\n", 1);
    }
end:
    strata_free(plan);
    strata_free(rec);
    if (s) {
        strata_outfile_abort(&out);
        return s;
    }
    return strata_outfile_commit(ctx, &out);
}
