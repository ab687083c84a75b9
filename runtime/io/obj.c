/*
 * Wavefront OBJ reader and writer (the polygonal subset of the format as
 * described in Wavefront's "Object Files (.obj)" appendix B1: v, vt, vn, f, g).
 *
 * Reading:
 *  - `v x y z [w]` and the common colour extension `v x y z r g b` (FORMATS.md):
 *    colours become point attribute "Cd" (float x3, values kept as written);
 *    points without a colour in a file that has some get white.
 *  - `vt u [v [w]]`, `vn x y z`, `f` with v, v/vt, v//vn, v/vt/vn, negative
 *    (relative) indices; faces keep all their corners (3 or more).
 *  - uv and normals: when every corner that uses a point carries the same value
 *    (and every corner carries one), they become point attributes "uv" / "N";
 *    otherwise vertex (corner) attributes; corners without one get zeros.
 *  - `g a b ...` puts the following faces into face groups (int face attributes
 *    "group:a", ...; at most 64 distinct groups, further ones are warned about
 *    and dropped). `o`, `s`, `usemtl`, `mtllib` are ignored; `l`, `p` and unknown
 *    statements are ignored with one warning. Line continuation ('\') is not
 *    supported.
 *  - A file without faces is read as a point cloud (STRATA_POINTS).
 *  - Indices must refer to elements defined earlier in the file (the spec's
 *    numbering is by order of definition), which also lets negative indices be
 *    resolved while reading.
 *
 * Writing: `v` (with colours when point "Cd" exists), `vt` from point or vertex
 * "uv", `vn` from point or vertex "N", `g` lines from "group:*" face attributes,
 * 1-based `f` lines; a curve is written as one `l` statement. Floats are the
 * shortest text that reads back to the same float32 (runtime/io/fmt.h), so a
 * written file reads back bit for bit; the bytes do not depend on the thread
 * count.
 */
#include "io/io.h"
#include "io/fmt.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define OBJ_MAX_GROUPS 64

typedef struct vec {
    unsigned char *data;
    size_t len, cap, elem;
} vec;

static void *vec_push(vec *v) {
    if (v->len == v->cap) {
        size_t cap = v->cap ? v->cap * 2 : 64, bytes;
        if (strata_mul_overflow(cap, v->elem, &bytes)) return NULL;
        void *d = strata_realloc(v->data, bytes);
        if (!d) return NULL;
        v->data = d;
        v->cap = cap;
    }
    return v->data + v->elem * v->len++;
}

typedef struct corner {
    uint32_t v;
    int64_t vt, vn; /* -1: none */
} corner;

typedef struct group_change {
    size_t face;    /* first face the membership applies to */
    uint64_t mask;  /* bit i: group i */
} group_change;

typedef struct obj_reader {
    strata_context *ctx;
    const char *path;
    long line;
    vec P, Cd, has_cd, vt, vn, corners, face_start, changes;
    size_t ncolour;
    char groups[OBJ_MAX_GROUPS][STRATA_ATTR_NAME_MAX];
    int ngroups;
    int warned_groups, warned_unknown;
    uint64_t work;  /* face corners and group names read, for the stop poll */
} obj_reader;

/* One line can hold millions of face corners or group names; poll inside it
 * too, every STRATA_IO_POLL of them. */
static strata_status poll_line(obj_reader *r) {
    if (++r->work % STRATA_IO_POLL) return STRATA_OK;
    return strata_check_stop(r->ctx, r->path);
}

static strata_status rerr(obj_reader *r, const char *msg, const char *detail) {
    return strata_fail(r->ctx, STRATA_ERR_PARSE, "%s:%ld: %s%s%s", r->path, r->line, msg,
                       detail ? ": " : "", detail ? detail : "");
}

static strata_status nomem(obj_reader *r) {
    return strata_fail(r->ctx, STRATA_ERR_NOMEM, "%s:%ld: out of memory", r->path, r->line);
}

static const char *skip_space(const char *s) {
    while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\f' || *s == '\v') s++;
    return s;
}

static int is_end(char c) { return c == 0 || c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/* Reads up to max numbers; returns how many, or -1 with the error set. */
static int read_numbers(obj_reader *r, const char **sp, double *out, int max) {
    const char *s = *sp;
    int n = 0;
    for (;;) {
        s = skip_space(s);
        if (*s == 0 || *s == '#') break;
        if (n == max) { rerr(r, "too many values", NULL); return -1; }
        const char *e;
        double d;
        if (strata_parse_double(s, &e, &d) || !is_end(*e)) {
            char tok[32];
            size_t k = 0;
            while (!is_end(s[k]) && k < sizeof tok - 1) { tok[k] = s[k]; k++; }
            tok[k] = 0;
            rerr(r, "bad number", tok);
            return -1;
        }
        if (isnan(d)) { rerr(r, "NaN is not a valid number", NULL); return -1; }
        /* out of range: rounds to an infinite float. The shortest text of
         * FLT_MAX ("3.4028235e+38") is above FLT_MAX and still rounds to it,
         * so the bound is the halfway point to 2^128. */
        if (fabs(d) >= 0x1.ffffffp127) { rerr(r, "number is infinite or out of range for a 32-bit float", NULL); return -1; }
        out[n++] = d;
        s = e;
    }
    *sp = s;
    return n;
}

/* One OBJ index: 1-based, or negative counting back from the last defined element. */
static int read_index(obj_reader *r, const char **sp, size_t count, const char *what, int64_t *out) {
    const char *s = *sp;
    int neg = 0;
    if (*s == '-') { neg = 1; s++; } else if (*s == '+') s++;
    if (*s < '0' || *s > '9') { rerr(r, "bad face index", what); return -1; }
    uint64_t v = 0;
    while (*s >= '0' && *s <= '9') {
        v = v * 10 + (uint64_t)(*s++ - '0');
        if (v > ((uint64_t)1 << 40)) { rerr(r, "face index out of range", what); return -1; }
    }
    if (v == 0) { rerr(r, "index 0 (OBJ indices start at 1)", what); return -1; }
    int64_t idx = neg ? (int64_t)count - (int64_t)v : (int64_t)v - 1;
    if (idx < 0 || (uint64_t)idx >= count) {
        char msg[160];
        snprintf(msg, sizeof msg, "%s index %s%llu out of range (%zu defined so far)", what, neg ? "-" : "",
                 (unsigned long long)v, count);
        strata_fail(r->ctx, STRATA_ERR_PARSE, "%s:%ld: %s", r->path, r->line, msg);
        return -1;
    }
    *sp = s;
    *out = idx;
    return 0;
}

static strata_status parse_face(obj_reader *r, const char *s) {
    size_t nv = r->P.len, nt = r->vt.len, nn = r->vn.len;
    size_t first = r->corners.len;
    int fmt_t = -1, fmt_n = -1;
    for (;;) {
        s = skip_space(s);
        if (*s == 0 || *s == '#') break;
        corner c = {0, -1, -1};
        int64_t idx;
        strata_status ps = poll_line(r);
        if (ps) return ps;
        if (read_index(r, &s, nv, "vertex", &idx)) return STRATA_ERR_PARSE;
        c.v = (uint32_t)idx;
        if (*s == '/') {
            s++;
            if (*s != '/') {
                if (read_index(r, &s, nt, "texture coordinate", &c.vt)) return STRATA_ERR_PARSE;
            }
            if (*s == '/') {
                s++;
                if (read_index(r, &s, nn, "normal", &c.vn)) return STRATA_ERR_PARSE;
            }
        }
        if (!is_end(*s)) return rerr(r, "bad face corner (expected v, v/vt, v//vn or v/vt/vn)", NULL);
        int has_t = c.vt >= 0, has_n = c.vn >= 0;
        if (fmt_t < 0) { fmt_t = has_t; fmt_n = has_n; }
        else if (fmt_t != has_t || fmt_n != has_n) return rerr(r, "face corners mix index formats", NULL);
        corner *slot = vec_push(&r->corners);
        if (!slot) return nomem(r);
        *slot = c;
    }
    size_t n = r->corners.len - first;
    if (n < 3) {
        char d[48];
        snprintf(d, sizeof d, "%zu corner%s, at least 3 needed", n, n == 1 ? "" : "s");
        return rerr(r, "face has too few corners", d);
    }
    if (r->corners.len > UINT32_MAX) return strata_fail(r->ctx, STRATA_ERR_LIMIT, "%s:%ld: more than 2^32 face corners", r->path, r->line);
    uint32_t *fs = vec_push(&r->face_start);
    if (!fs) return nomem(r);
    *fs = (uint32_t)r->corners.len; /* end of this face; face_start[0] = 0 is pushed up front */
    return STRATA_OK;
}

static strata_status parse_group(obj_reader *r, const char *s) {
    uint64_t mask = 0;
    for (;;) {
        s = skip_space(s);
        if (*s == 0 || *s == '#') break;
        strata_status ps = poll_line(r);
        if (ps) return ps;
        size_t k = 0;
        while (!is_end(s[k]) && s[k] != '#') k++;
        char name[STRATA_ATTR_NAME_MAX];
        if (k + 6 >= STRATA_ATTR_NAME_MAX) {
            if (!r->warned_groups++) strata_warn(r->ctx, "%s:%ld: group name too long, ignored", r->path, r->line);
            s += k;
            continue;
        }
        snprintf(name, sizeof name, "group:%.*s", (int)k, s);
        s += k;
        int gi = -1;
        for (int i = 0; i < r->ngroups; i++)
            if (strcmp(r->groups[i], name) == 0) { gi = i; break; }
        if (gi < 0) {
            if (r->ngroups == OBJ_MAX_GROUPS) {
                if (!r->warned_groups++)
                    strata_warn(r->ctx, "%s:%ld: more than %d groups; further groups ignored", r->path, r->line,
                                OBJ_MAX_GROUPS);
                continue;
            }
            gi = r->ngroups++;
            memcpy(r->groups[gi], name, sizeof name);
        }
        mask |= (uint64_t)1 << gi;
    }
    group_change *c = vec_push(&r->changes);
    if (!c) return nomem(r);
    c->face = r->face_start.len - 1;
    c->mask = mask;
    return STRATA_OK;
}

static strata_status parse_line(obj_reader *r, const char *s) {
    s = skip_space(s);
    if (*s == 0 || *s == '#') return STRATA_OK;
    const char *kw = s;
    size_t k = 0;
    while (!is_end(s[k])) k++;
    s += k;
    double d[8];
    if (k == 1 && kw[0] == 'v') {
        int n = read_numbers(r, &s, d, 7);
        if (n < 0) return STRATA_ERR_PARSE;
        if (n != 3 && n != 4 && n != 6) return rerr(r, "'v' needs x y z, x y z w or x y z r g b", NULL);
        float *p = vec_push(&r->P);
        unsigned char *has = vec_push(&r->has_cd);
        float *c = vec_push(&r->Cd);
        if (!p || !has || !c) return nomem(r);
        for (int j = 0; j < 3; j++) p[j] = (float)d[j];
        *has = n == 6;
        for (int j = 0; j < 3; j++) c[j] = n == 6 ? (float)d[3 + j] : 1.0f;
        if (n == 6) r->ncolour++;
        if (r->P.len > UINT32_MAX) return strata_fail(r->ctx, STRATA_ERR_LIMIT, "%s:%ld: more than 2^32 vertices", r->path, r->line);
    } else if (k == 2 && kw[0] == 'v' && kw[1] == 't') {
        int n = read_numbers(r, &s, d, 3);
        if (n < 0) return STRATA_ERR_PARSE;
        if (n < 1) return rerr(r, "'vt' needs u [v [w]]", NULL);
        float *t = vec_push(&r->vt);
        if (!t) return nomem(r);
        t[0] = (float)d[0];
        t[1] = n > 1 ? (float)d[1] : 0.0f;
    } else if (k == 2 && kw[0] == 'v' && kw[1] == 'n') {
        int n = read_numbers(r, &s, d, 3);
        if (n < 0) return STRATA_ERR_PARSE;
        if (n != 3) return rerr(r, "'vn' needs x y z", NULL);
        float *v = vec_push(&r->vn);
        if (!v) return nomem(r);
        for (int j = 0; j < 3; j++) v[j] = (float)d[j];
    } else if (k == 1 && kw[0] == 'f') {
        return parse_face(r, s);
    } else if (k == 1 && kw[0] == 'g') {
        return parse_group(r, s);
    } else if ((k == 1 && (kw[0] == 'o' || kw[0] == 's')) || (k == 6 && memcmp(kw, "usemtl", 6) == 0) ||
               (k == 6 && memcmp(kw, "mtllib", 6) == 0)) {
        /* names, smoothing groups and materials carry nothing strata keeps */
    } else if (!r->warned_unknown++) {
        strata_warn(r->ctx, "%s:%ld: '%.*s' statements are not supported and are ignored", r->path, r->line,
                    (int)(k > 16 ? 16 : k), kw);
    }
    return STRATA_OK;
}

/* Stores per-corner values (uv: 2 floats from vt, N: 3 floats from vn) as point
 * attributes when every point's corners agree, else as vertex attributes. */
static strata_status store_corner_attr(obj_reader *r, strata_geo *g, const char *name, int comps, int use_vt) {
    const corner *cs = (const corner *)r->corners.data;
    const float *table = (const float *)(use_vt ? r->vt.data : r->vn.data);
    size_t nc = r->corners.len, np = g->npoints;
    int any = 0, all = 1;
    strata_status s;
    for (size_t c = 0; c < nc; c++) {
        int64_t t = use_vt ? cs[c].vt : cs[c].vn;
        if (t >= 0) any = 1; else all = 0;
    }
    if (!any) return STRATA_OK;
    int consistent = all;
    int64_t *first = NULL;
    if (consistent) {
        first = strata_malloc((np ? np : 1) * sizeof *first);
        if (!first) return nomem(r);
        for (size_t i = 0; i < np; i++) first[i] = -1;
        for (size_t c = 0; c < nc && consistent; c++) {
            if (c % STRATA_IO_POLL == 0 && (s = strata_check_stop(r->ctx, r->path))) {
                strata_free(first);
                return s;
            }
            int64_t t = use_vt ? cs[c].vt : cs[c].vn;
            int64_t *f = &first[cs[c].v];
            if (*f < 0) *f = t;
            else if (*f != t && memcmp(table + comps * *f, table + comps * t, (size_t)comps * 4) != 0) consistent = 0;
        }
    }
    float *dst = strata_geo_add(r->ctx, g, consistent ? STRATA_POINT : STRATA_VERTEX, name, STRATA_FLOAT, comps);
    if (!dst) { strata_free(first); return strata_last_status(r->ctx); }
    if (consistent) {
        for (size_t i = 0; i < np; i++)
            if (first[i] >= 0) memcpy(dst + comps * i, table + comps * first[i], (size_t)comps * 4);
    } else {
        for (size_t c = 0; c < nc; c++) {
            if (c % STRATA_IO_POLL == 0 && (s = strata_check_stop(r->ctx, r->path))) {
                strata_free(first);
                return s;
            }
            int64_t t = use_vt ? cs[c].vt : cs[c].vn;
            if (t >= 0) memcpy(dst + comps * c, table + comps * t, (size_t)comps * 4);
        }
    }
    strata_free(first);
    return STRATA_OK;
}

static strata_status build(obj_reader *r, strata_geo **out) {
    size_t np = r->P.len, nf = r->face_start.len - 1;
    strata_geo *g = strata_geo_new(nf ? STRATA_MESH : STRATA_POINTS, np);
    if (!g) return strata_fail(r->ctx, STRATA_ERR_NOMEM, "%s: out of memory for %zu points", r->path, np);
    strata_status s = STRATA_OK;
    if (np) memcpy(strata_geo_P_write(g), r->P.data, np * 12);
    if (nf) {
        size_t nc = r->corners.len;
        uint32_t *cp = strata_malloc(nc * 4);
        if (!cp) { s = strata_fail(r->ctx, STRATA_ERR_NOMEM, "%s: out of memory", r->path); goto done; }
        const corner *cs = (const corner *)r->corners.data;
        for (size_t c = 0; c < nc; c++) cp[c] = cs[c].v;
        s = strata_geo_set_faces(r->ctx, g, nf, (const uint32_t *)r->face_start.data, cp, nc);
        strata_free(cp);
        if (s) goto done;
        s = store_corner_attr(r, g, "uv", 2, 1);
        if (!s) s = store_corner_attr(r, g, "N", 3, 0);
        if (s) goto done;
    }
    if (r->ncolour) {
        float *cd = strata_geo_add(r->ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
        if (!cd) { s = strata_last_status(r->ctx); goto done; }
        memcpy(cd, r->Cd.data, np * 12);
    }
    /* face groups: membership from each `g` statement until the next one */
    const group_change *ch = (const group_change *)r->changes.data;
    for (int gi = 0; gi < r->ngroups && nf; gi++) {
        uint64_t bit = (uint64_t)1 << gi;
        size_t members = 0;
        for (size_t i = 0; i < r->changes.len; i++) {
            size_t end = i + 1 < r->changes.len ? ch[i + 1].face : nf;
            if (ch[i].mask & bit) members += end - ch[i].face;
        }
        if (!members) continue;
        int32_t *dst = strata_geo_add(r->ctx, g, STRATA_FACE, r->groups[gi], STRATA_INT, 1);
        if (!dst) { s = strata_last_status(r->ctx); goto done; }
        for (size_t i = 0; i < r->changes.len; i++) {
            size_t end = i + 1 < r->changes.len ? ch[i + 1].face : nf;
            if (ch[i].mask & bit)
                for (size_t f = ch[i].face; f < end; f++) dst[f] = 1;
        }
    }
done:
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

strata_status strata_obj_read(strata_context *ctx, const char *path, strata_geo **out) {
    *out = NULL;
    unsigned char *buf;
    size_t len;
    strata_status s = strata_read_file(ctx, path, SIZE_MAX, &buf, &len);
    if (s) return s;
    obj_reader r;
    memset(&r, 0, sizeof r);
    r.ctx = ctx;
    r.path = path;
    r.P.elem = 12; r.Cd.elem = 12; r.has_cd.elem = 1; r.vt.elem = 8; r.vn.elem = 12;
    r.corners.elem = sizeof(corner); r.face_start.elem = 4; r.changes.elem = sizeof(group_change);
    uint32_t *fs0 = vec_push(&r.face_start);
    if (!fs0) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
    *fs0 = 0;
    char *p = (char *)buf, *end = (char *)buf + len;
    r.line = 0;
    while (p < end) {
        if (r.line % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, path))) goto done;
        r.line++;
        char *nl = memchr(p, '\n', (size_t)(end - p));
        char *le = nl ? nl : end;
        if (memchr(p, 0, (size_t)(le - p))) { s = rerr(&r, "NUL byte in a text file", NULL); goto done; }
        *le = 0;
        s = parse_line(&r, p);
        if (s) goto done;
        p = le + 1;
    }
    s = build(&r, out);
done:
    strata_free(buf);
    strata_free(r.P.data); strata_free(r.Cd.data); strata_free(r.has_cd.data); strata_free(r.vt.data);
    strata_free(r.vn.data); strata_free(r.corners.data); strata_free(r.face_start.data); strata_free(r.changes.data);
    return s;
}

/* ---- writer ----
 * libc's float formatting held the old writer to about 18 MB/s. The text is
 * now made with strata_fmt_f32 / strata_fmt_u64 (runtime/io/fmt.h: shortest
 * round-trip digits) in chunks of OBJ_CHUNK elements (points, uvs, normals,
 * curve points or face corners), each chunk in its own buffer, formatted in
 * parallel by strata_parallel_for and written in chunk order. Each element's
 * text depends only on the element, so the bytes are the same for any thread
 * count. A batch of chunks is formatted and written before the next, which
 * keeps the buffers a few MiB and polls for a stop between batches. */

#define OBJ_CHUNK 8192
/* bytes an element can take: "v" + 6 x (' ' + 15) + '\n'; per corner
 * ' ' + three 10-digit indices (at most 2^32) + two '/', plus the "f" and
 * '\n' of a face, which has at least one corner */
#define OBJ_V_MAX (1 + 6 * (STRATA_FMT_F32_MAX) + 1)
#define OBJ_CORNER_MAX (1 + 3 * 10 + 2 + 2)
#define OBJ_SLACK 8 /* the formatters' NUL after the last element */
#define OBJ_BATCH_MAX 64

typedef enum obj_section { OBJ_V, OBJ_VT, OBJ_VN, OBJ_L, OBJ_F } obj_section;

typedef struct obj_chunk {
    char *text;
    size_t cap, len;
} obj_chunk;

typedef struct obj_writer {
    const strata_geo *g;
    const float *P, *cd, *uv, *N;
    int cd_comps, uv_comps, N_comps;
    int uv_per_point, N_per_point;
    const uint32_t *face_start, *corners;
    const int32_t *groups[OBJ_MAX_GROUPS];
    const char *group_names[OBJ_MAX_GROUPS]; /* after "group:" */
    int ngroups;
    size_t group_line_max;
    /* the batch being formatted: section, element count, first element */
    obj_section section;
    size_t n, start;
    obj_chunk *chunks;
    size_t nchunks;
} obj_writer;

static const strata_attr *float_attr(const strata_geo *g, const char *name, int min_comps, int allow_vertex) {
    const strata_attr *a = strata_geo_find(g, STRATA_POINT, name);
    if (!a && allow_vertex) a = strata_geo_find(g, STRATA_VERTEX, name);
    if (a && (a->type != STRATA_FLOAT || a->components < min_comps)) a = NULL;
    return a;
}

static uint64_t face_mask(const obj_writer *w, size_t face) {
    uint64_t mask = 0;
    for (int k = 0; k < w->ngroups; k++)
        if (w->groups[k][face]) mask |= (uint64_t)1 << k;
    return mask;
}

static char *put_floats(char *p, const float *v, int n) {
    for (int j = 0; j < n; j++) {
        *p++ = ' ';
        p += strata_fmt_f32(p, v[j]);
    }
    *p++ = '\n';
    return p;
}

static char *put_group_line(const obj_writer *w, char *p, uint64_t mask) {
    *p++ = 'g';
    for (int k = 0; k < w->ngroups; k++)
        if (mask & ((uint64_t)1 << k)) {
            size_t len = strlen(w->group_names[k]);
            *p++ = ' ';
            memcpy(p, w->group_names[k], len);
            p += len;
        }
    *p++ = '\n';
    return p;
}

/* The last face starting at or before corner c. */
static size_t face_of_corner(const obj_writer *w, size_t c) {
    size_t lo = 0, hi = w->g->nfaces;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (w->face_start[mid] <= c) lo = mid;
        else hi = mid;
    }
    return lo;
}

/* Face corners [b, e): "f" where a face starts (after a `g` line when its
 * groups differ from the face before), the corner, '\n' where it ends. A
 * chunk may begin or end inside a face, so a huge polygon is cut too. */
static char *put_corners(const obj_writer *w, size_t b, size_t e, char *p) {
    const uint32_t *fs = w->face_start, *cp = w->corners;
    size_t f = face_of_corner(w, b);
    uint64_t prev = 0;
    if (w->ngroups) prev = b == fs[f] ? (f ? face_mask(w, f - 1) : 0) : face_mask(w, f);
    for (size_t c = b; c < e; c++) {
        if (c == fs[f]) {
            if (w->ngroups) {
                uint64_t mask = face_mask(w, f);
                if (mask != prev) p = put_group_line(w, p, mask);
                prev = mask;
            }
            *p++ = 'f';
        }
        *p++ = ' ';
        char *v = p;
        p += strata_fmt_u64(p, (uint64_t)cp[c] + 1);
        size_t vlen = (size_t)(p - v);
        if (w->uv || w->N) {
            *p++ = '/';
            if (w->uv) {
                if (w->uv_per_point) { memmove(p, v, vlen); p += vlen; }
                else p += strata_fmt_u64(p, (uint64_t)c + 1);
            }
            if (w->N) {
                *p++ = '/';
                if (w->N_per_point) { memmove(p, v, vlen); p += vlen; }
                else p += strata_fmt_u64(p, (uint64_t)c + 1);
            }
        }
        if (c + 1 == fs[f + 1]) {
            *p++ = '\n';
            f++;
        }
    }
    return p;
}

/* strata_range_fn: elements [start + b, start + e) of the section into
 * chunk b / OBJ_CHUNK, whose buffer the caller sized (no allocation, no
 * failure here). */
static strata_status format_chunk(void *user, size_t b, size_t e) {
    obj_writer *w = user;
    obj_chunk *chunk = &w->chunks[b / OBJ_CHUNK];
    char *p = chunk->text;
    b += w->start;
    e += w->start;
    switch (w->section) {
    case OBJ_V:
        for (size_t i = b; i < e; i++) {
            *p++ = 'v';
            if (w->cd) {
                float v[6];
                memcpy(v, w->P + 3 * i, 12);
                memcpy(v + 3, w->cd + (size_t)w->cd_comps * i, 12);
                p = put_floats(p, v, 6);
            } else {
                p = put_floats(p, w->P + 3 * i, 3);
            }
        }
        break;
    case OBJ_VT:
        for (size_t i = b; i < e; i++) {
            *p++ = 'v';
            *p++ = 't';
            p = put_floats(p, w->uv + (size_t)w->uv_comps * i, 2);
        }
        break;
    case OBJ_VN:
        for (size_t i = b; i < e; i++) {
            *p++ = 'v';
            *p++ = 'n';
            p = put_floats(p, w->N + (size_t)w->N_comps * i, 3);
        }
        break;
    case OBJ_L:
        if (b == 0) *p++ = 'l';
        for (size_t i = b; i < e; i++) {
            *p++ = ' ';
            p += strata_fmt_u64(p, (uint64_t)i + 1);
        }
        if (e == w->n) {
            if (w->g->closed) { memcpy(p, " 1", 2); p += 2; }
            *p++ = '\n';
        }
        break;
    case OBJ_F:
        p = put_corners(w, b, e, p);
        break;
    }
    chunk->len = (size_t)(p - chunk->text);
    return STRATA_OK;
}

/* Bytes chunk [b, e) of the section can take: fixed per element, except that
 * face corners may also carry `g` lines, counted here (only with groups). */
static size_t chunk_bound(const obj_writer *w, size_t b, size_t e) {
    size_t n = e - b;
    switch (w->section) {
    case OBJ_V: return n * (w->cd ? OBJ_V_MAX : 1 + 3 * STRATA_FMT_F32_MAX + 1) + OBJ_SLACK;
    case OBJ_VT: return n * (2 + 2 * STRATA_FMT_F32_MAX + 1) + OBJ_SLACK;
    case OBJ_VN: return n * (2 + 3 * STRATA_FMT_F32_MAX + 1) + OBJ_SLACK;
    case OBJ_L: return 1 + n * 11 + 3 + OBJ_SLACK;
    case OBJ_F: break;
    }
    size_t bytes = n * OBJ_CORNER_MAX + OBJ_SLACK;
    if (w->ngroups) {
        size_t f = face_of_corner(w, b), lines = 0;
        uint64_t prev = b == w->face_start[f] ? (f ? face_mask(w, f - 1) : 0) : face_mask(w, f);
        if (b != w->face_start[f]) f++;
        for (; f < w->g->nfaces && w->face_start[f] < e; f++) {
            uint64_t mask = face_mask(w, f);
            lines += mask != prev;
            prev = mask;
        }
        bytes += lines * w->group_line_max;
    }
    return bytes;
}

/* A failure of strata_parallel_for, worded with the file's name. */
static strata_status parallel_failure(strata_context *ctx, const char *path, strata_status s) {
    if (s == STRATA_ERR_INTERRUPTED) {
        strata_status t = strata_check_stop(ctx, path);
        if (t) return t;
    }
    char msg[256];
    snprintf(msg, sizeof msg, "%s", strata_last_error(ctx));
    return strata_fail(ctx, s, "%s: %s", path, msg);
}

/* Formats and writes n elements of one section, batch after batch. */
static strata_status write_section(strata_context *ctx, obj_writer *w, strata_outfile *f, obj_section section,
                                   size_t n) {
    size_t batch = w->nchunks * OBJ_CHUNK;
    w->section = section;
    w->n = n;
    for (size_t start = 0; start < n; start += batch) {
        strata_status s = strata_check_stop(ctx, f->path);
        if (s) return s;
        if (f->error) return STRATA_OK; /* the commit reports it */
        size_t count = n - start < batch ? n - start : batch, nchunks = (count + OBJ_CHUNK - 1) / OBJ_CHUNK;
        w->start = start;
        /* size the buffers, checking the memory cap before growing them */
        size_t bound[OBJ_BATCH_MAX], grow = 0;
        for (size_t c = 0; c < nchunks; c++) {
            size_t b = start + c * OBJ_CHUNK, e = b + OBJ_CHUNK < start + count ? b + OBJ_CHUNK : start + count;
            bound[c] = chunk_bound(w, b, e);
            if (bound[c] > w->chunks[c].cap) grow += bound[c] - w->chunks[c].cap;
        }
        if (grow && (s = strata_check_memory(ctx, f->path, (double)grow, NULL))) return s;
        for (size_t c = 0; c < nchunks; c++) {
            obj_chunk *chunk = &w->chunks[c];
            if (bound[c] <= chunk->cap) continue;
            strata_free(chunk->text);
            chunk->cap = 0;
            if (!(chunk->text = strata_malloc(bound[c])))
                return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for %zu bytes of text", f->path, bound[c]);
            chunk->cap = bound[c];
        }
        if ((s = strata_parallel_for(ctx, count, OBJ_CHUNK, format_chunk, w))) return parallel_failure(ctx, f->path, s);
        for (size_t c = 0; c < nchunks; c++) strata_outfile_write(f, w->chunks[c].text, w->chunks[c].len);
    }
    return STRATA_OK;
}

strata_status strata_obj_write(strata_context *ctx, const strata_geo *g, const char *path) {
    if (strata_geo_has_nonfinite(g, 1))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: geometry has NaN or Inf values; not written", path);
    strata_status s = strata_check_stop(ctx, path);
    if (s) return s;
    obj_writer w;
    memset(&w, 0, sizeof w);
    w.g = g;
    w.P = strata_geo_P(g);
    const strata_attr *cd = float_attr(g, "Cd", 3, 0);
    const strata_attr *uv = g->kind == STRATA_MESH ? float_attr(g, "uv", 2, 1) : NULL;
    const strata_attr *N = g->kind == STRATA_MESH ? float_attr(g, "N", 3, 1) : NULL;
    if (cd) { w.cd = cd->data->data; w.cd_comps = cd->components; }
    if (uv) { w.uv = uv->data->data; w.uv_comps = uv->components; w.uv_per_point = uv->cls == STRATA_POINT; }
    if (N) { w.N = N->data->data; w.N_comps = N->components; w.N_per_point = N->cls == STRATA_POINT; }
    w.face_start = strata_geo_face_start(g);
    w.corners = strata_geo_corners(g);
    /* group attributes, in attribute order */
    w.group_line_max = 2;
    for (size_t i = 0; i < g->nattrs && w.ngroups < OBJ_MAX_GROUPS; i++) {
        const strata_attr *a = &g->attrs[i];
        if (a->cls == STRATA_FACE && a->type == STRATA_INT && a->components == 1 && strncmp(a->name, "group:", 6) == 0 &&
            a->name[6] && !strpbrk(a->name + 6, " \t#")) {
            w.groups[w.ngroups] = a->data->data;
            w.group_names[w.ngroups++] = a->name + 6;
            w.group_line_max += 1 + strlen(a->name + 6);
        }
    }
    /* a batch: four chunks a thread, to keep every thread busy, and at most
     * OBJ_BATCH_MAX, so the buffers stay small (points with colours take
     * 800 KiB a chunk) */
    int threads = strata_context_threads(ctx);
    w.nchunks = threads < 2 ? 8 : threads * 4 > OBJ_BATCH_MAX ? OBJ_BATCH_MAX : (size_t)threads * 4;
    w.chunks = strata_calloc(w.nchunks, sizeof *w.chunks);
    if (!w.chunks) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path);
    strata_outfile f;
    if ((s = strata_outfile_open(ctx, &f, path))) goto done;
    strata_outfile_puts(&f, "# strata " STRATA_VERSION "\n");
    size_t n_uv = uv ? strata_geo_count(g, uv->cls) : 0, n_N = N ? strata_geo_count(g, N->cls) : 0;
    if (!(s = write_section(ctx, &w, &f, OBJ_V, g->npoints)) && !(s = write_section(ctx, &w, &f, OBJ_VT, n_uv)) &&
        !(s = write_section(ctx, &w, &f, OBJ_VN, n_N)) &&
        !(s = write_section(ctx, &w, &f, OBJ_L, g->kind == STRATA_CURVE ? g->npoints : 0)))
        s = write_section(ctx, &w, &f, OBJ_F, g->kind == STRATA_MESH && g->nfaces ? g->ncorners : 0);
    if (s) strata_outfile_abort(&f);
    else s = strata_outfile_commit(ctx, &f);
done:
    for (size_t c = 0; c < w.nchunks; c++) strata_free(w.chunks[c].text);
    strata_free(w.chunks);
    return s;
}
