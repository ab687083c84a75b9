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
 * integer count and index type. Every other element and property is skipped.
 * Before anything is allocated, the element counts of the header are checked
 * against the bytes that follow it: each binary item needs at least its fixed
 * size, each ASCII value at least one character and a separator.
 *
 * Writing: binary_little_endian unless ascii; float x y z, float nx ny nz
 * (point "N"), float s t (point "uv"), uchar red green blue (point "Cd",
 * clamped to [0,1]) and uchar alpha (point "Alpha"); faces as
 * `property list uchar int vertex_indices` (int count when a face has more than
 * 255 corners). PLY has no per-corner data: vertex-class "uv" / "N" are not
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
} prop;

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
        if (strcmp(tok[0], "comment") == 0 || strcmp(tok[0], "obj_info") == 0) continue;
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
done:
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
    strata_outfile out;
    if ((s = strata_outfile_open(ctx, &out, path))) return s;
    strata_outfile_printf(&out, "ply\nformat %s 1.0\ncomment strata %s\nelement vertex %zu\n",
                          ascii ? "ascii" : "binary_little_endian", STRATA_VERSION, g->npoints);
    strata_outfile_puts(&out, "property float x\nproperty float y\nproperty float z\n");
    if (N) strata_outfile_puts(&out, "property float nx\nproperty float ny\nproperty float nz\n");
    if (uv) strata_outfile_puts(&out, "property float s\nproperty float t\n");
    if (cd) strata_outfile_puts(&out, "property uchar red\nproperty uchar green\nproperty uchar blue\n");
    if (alpha) strata_outfile_puts(&out, "property uchar alpha\n");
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
            char line[8 * 34 + 4 * 5 + 2];
            size_t k = 0;
            for (int j = 0; j < nf; j++) {
                if (j) line[k++] = ' ';
                k += (size_t)strata_format_float(line + k, fv[j]);
            }
            for (int j = 0; j < nc; j++) k += (size_t)snprintf(line + k, sizeof line - k, " %u", c[j]);
            line[k++] = '\n';
            strata_outfile_write(&out, line, k);
        } else {
            unsigned char rec[8 * 4 + 4];
            for (int j = 0; j < nf; j++) put_f32(rec + 4 * j, fv[j]);
            memcpy(rec + 4 * nf, c, (size_t)nc);
            strata_outfile_write(&out, rec, (size_t)(4 * nf + nc));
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
    if (s) {
        strata_outfile_abort(&out);
        return s;
    }
    return strata_outfile_commit(ctx, &out);
}
