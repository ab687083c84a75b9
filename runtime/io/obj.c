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
 * 1-based `f` lines; a curve is written as one `l` statement.
 */
#include "io/io.h"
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
        if (fabs(d) > FLT_MAX) { rerr(r, "number is infinite or out of range for a 32-bit float", NULL); return -1; }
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

/* ---- writer ---- */

static void put_floats(strata_outfile *f, const char *prefix, const float *v, int n) {
    char line[8 + 4 * 33];
    size_t k = strlen(prefix);
    memcpy(line, prefix, k);
    for (int j = 0; j < n; j++) {
        line[k++] = ' ';
        k += (size_t)strata_format_float(line + k, v[j]);
    }
    line[k++] = '\n';
    strata_outfile_write(f, line, k);
}

static const strata_attr *float_attr(const strata_geo *g, const char *name, int min_comps, int allow_vertex) {
    const strata_attr *a = strata_geo_find(g, STRATA_POINT, name);
    if (!a && allow_vertex) a = strata_geo_find(g, STRATA_VERTEX, name);
    if (a && (a->type != STRATA_FLOAT || a->components < min_comps)) a = NULL;
    return a;
}

/* Called before element i of a writing loop: every STRATA_IO_POLL elements a
 * stop request ends the write (*s set); a failed write ends it too (the
 * commit then reports its errno). Returns 1 when the loop must end. */
static int write_poll(strata_context *ctx, strata_outfile *f, size_t i, strata_status *s) {
    if (i % STRATA_IO_POLL == 0 && (*s = strata_check_stop(ctx, f->path)) != STRATA_OK) return 1;
    return f->error != 0;
}

strata_status strata_obj_write(strata_context *ctx, const strata_geo *g, const char *path) {
    if (strata_geo_has_nonfinite(g, 1))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: geometry has NaN or Inf values; not written", path);
    strata_status s = strata_check_stop(ctx, path);
    if (s) return s;
    strata_outfile f;
    if ((s = strata_outfile_open(ctx, &f, path))) return s;
    const float *P = strata_geo_P(g);
    const strata_attr *cd = float_attr(g, "Cd", 3, 0);
    const strata_attr *uv = g->kind == STRATA_MESH ? float_attr(g, "uv", 2, 1) : NULL;
    const strata_attr *N = g->kind == STRATA_MESH ? float_attr(g, "N", 3, 1) : NULL;
    strata_outfile_puts(&f, "# strata " STRATA_VERSION "\n");
    for (size_t i = 0; i < g->npoints; i++) {
        if (write_poll(ctx, &f, i, &s)) goto end;
        float v[6];
        memcpy(v, P + 3 * i, 12);
        if (cd) memcpy(v + 3, (const float *)cd->data->data + (size_t)cd->components * i, 12);
        put_floats(&f, "v", v, cd ? 6 : 3);
    }
    size_t n_uv = uv ? strata_geo_count(g, uv->cls) : 0, n_N = N ? strata_geo_count(g, N->cls) : 0;
    for (size_t i = 0; i < n_uv; i++) {
        if (write_poll(ctx, &f, i, &s)) goto end;
        put_floats(&f, "vt", (const float *)uv->data->data + (size_t)uv->components * i, 2);
    }
    for (size_t i = 0; i < n_N; i++) {
        if (write_poll(ctx, &f, i, &s)) goto end;
        put_floats(&f, "vn", (const float *)N->data->data + (size_t)N->components * i, 3);
    }
    char tok[80];
    if (g->kind == STRATA_CURVE && g->npoints) {
        strata_outfile_puts(&f, "l");
        for (size_t i = 0; i < g->npoints; i++) {
            if (write_poll(ctx, &f, i, &s)) goto end;
            strata_outfile_write(&f, tok, (size_t)snprintf(tok, sizeof tok, " %zu", i + 1));
        }
        if (g->closed) strata_outfile_puts(&f, " 1");
        strata_outfile_puts(&f, "\n");
    }
    /* group attributes, in attribute order */
    const strata_attr *groups[OBJ_MAX_GROUPS];
    int ngroups = 0;
    for (size_t i = 0; i < g->nattrs && ngroups < OBJ_MAX_GROUPS; i++) {
        const strata_attr *a = &g->attrs[i];
        if (a->cls == STRATA_FACE && a->type == STRATA_INT && a->components == 1 && strncmp(a->name, "group:", 6) == 0 &&
            a->name[6] && !strpbrk(a->name + 6, " \t#"))
            groups[ngroups++] = a;
    }
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    uint64_t prev_mask = 0;
    for (size_t fi = 0; g->kind == STRATA_MESH && fi < g->nfaces; fi++) {
        if (write_poll(ctx, &f, fi, &s)) goto end;
        uint64_t mask = 0;
        for (int k = 0; k < ngroups; k++)
            if (((const int32_t *)groups[k]->data->data)[fi]) mask |= (uint64_t)1 << k;
        if (mask != prev_mask) {
            strata_outfile_puts(&f, "g");
            for (int k = 0; k < ngroups; k++)
                if (mask & ((uint64_t)1 << k)) {
                    strata_outfile_puts(&f, " ");
                    strata_outfile_puts(&f, groups[k]->name + 6);
                }
            strata_outfile_puts(&f, "\n");
            prev_mask = mask;
        }
        strata_outfile_puts(&f, "f");
        for (uint32_t c = fs[fi]; c < fs[fi + 1]; c++) {
            if (c % STRATA_IO_POLL == 0 && write_poll(ctx, &f, 0, &s)) goto end; /* one huge polygon */
            unsigned long long v = (unsigned long long)cp[c] + 1;
            unsigned long long t = uv ? (uv->cls == STRATA_POINT ? v : (unsigned long long)c + 1) : 0;
            unsigned long long n = N ? (N->cls == STRATA_POINT ? v : (unsigned long long)c + 1) : 0;
            int k;
            if (uv && N) k = snprintf(tok, sizeof tok, " %llu/%llu/%llu", v, t, n);
            else if (uv) k = snprintf(tok, sizeof tok, " %llu/%llu", v, t);
            else if (N) k = snprintf(tok, sizeof tok, " %llu//%llu", v, n);
            else k = snprintf(tok, sizeof tok, " %llu", v);
            strata_outfile_write(&f, tok, (size_t)k);
        }
        strata_outfile_puts(&f, "\n");
    }
end:
    if (s) {
        strata_outfile_abort(&f);
        return s;
    }
    return strata_outfile_commit(ctx, &f);
}
