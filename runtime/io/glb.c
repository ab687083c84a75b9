/*
 * Binary glTF 2.0 (.glb) writer and reader (Khronos glTF 2.0 specification:
 * section 4.4 "Binary glTF Layout", 3.6 "Binary Data Storage", 3.7 "Geometry").
 *
 * Writing: one scene, one node, one mesh, one primitive (mode 4, TRIANGLES) with
 * POSITION (+ min/max, spec 3.6.2.5 requires them), NORMAL (the mesh's "N", or
 * normals computed on a copy; normalised as spec 3.7.2.1 requires unit length),
 * TEXCOORD_0 from "uv", COLOR_0 from "Cd" (VEC3; VEC4 when "Cd" has 4
 * components or an "Alpha" attribute exists; clamped to [0,1], treated as linear) and UNSIGNED_INT indices. Polygons are
 * fan triangulated. "uv"/"N"/"Cd" may be point, vertex (corner) or face
 * attributes; when any is not a point attribute a glTF vertex is a unique
 * (point, corner values) combination, ordered by point index then first use,
 * so output is deterministic. glTF puts the texture origin top-left (spec
 * 3.8.4.1 "texture coordinates"), strata/OBJ bottom-left: v is written as 1 - v
 * (as Blender's exporter does) and flipped back on reading.
 *
 * Reading: the first mesh, every primitive whose mode is TRIANGLES (4 or
 * absent; others are skipped with a warning), merged into one mesh. POSITION
 * and NORMAL must be float VEC3; TEXCOORD_0 float or normalised ubyte/ushort
 * VEC2; COLOR_0 float or normalised ubyte/ushort VEC3/VEC4; indices ubyte,
 * ushort or uint. byteStride and byteOffset are honoured and every range is
 * checked against its bufferView and the BIN chunk. glTF vertices become
 * points (seams stay split). "N" is kept only when every primitive has NORMAL;
 * missing uv are 0 and missing colours white; a VEC4 colour's alpha goes to
 * point "Alpha". External / data-URI buffers, sparse accessors and files that
 * require extensions are refused.
 */
#include "io/io.h"
#include "io/json.h"
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GLB_MAGIC 0x46546C67u      /* "glTF" */
#define CHUNK_JSON 0x4E4F534Au     /* "JSON" */
#define CHUNK_BIN 0x004E4942u      /* "BIN\0" */
#define GL_BYTE 5120
#define GL_UNSIGNED_BYTE 5121
#define GL_SHORT 5122
#define GL_UNSIGNED_SHORT 5123
#define GL_UNSIGNED_INT 5125
#define GL_FLOAT 5126
#define GL_ARRAY_BUFFER 34962
#define GL_ELEMENT_ARRAY_BUFFER 34963

static void put_u32(unsigned char *d, uint32_t v) {
    for (int i = 0; i < 4; i++) d[i] = (unsigned char)(v >> (8 * i));
}

static uint32_t get_u32(const unsigned char *d) {
    return (uint32_t)d[0] | (uint32_t)d[1] << 8 | (uint32_t)d[2] << 16 | (uint32_t)d[3] << 24;
}

/* ======================================================================= writer */

typedef struct corner_attr {
    const strata_attr *a;
    const float *data;
} corner_attr;

/* The value of an attribute at a corner of a triangle mesh. */
static const float *corner_value(const corner_attr *ca, const uint32_t *cp, size_t c) {
    size_t e = ca->a->cls == STRATA_POINT ? cp[c] : ca->a->cls == STRATA_VERTEX ? c : c / 3;
    return ca->data + (size_t)ca->a->components * e;
}

static int find_attr(const strata_geo *g, const char *name, int min_comps, corner_attr *out) {
    static const strata_attr_class order[] = {STRATA_POINT, STRATA_VERTEX, STRATA_FACE};
    for (int i = 0; i < 3; i++) {
        const strata_attr *a = strata_geo_find(g, order[i], name);
        if (a && a->type == STRATA_FLOAT && a->components >= min_comps) {
            out->a = a;
            out->data = a->data->data;
            return 1;
        }
    }
    out->a = NULL;
    out->data = NULL;
    return 0;
}

typedef struct split_ctx {
    const uint32_t *cp;
    corner_attr *attrs[4];
    int comps[4];
} split_ctx;

static size_t corner_key(const split_ctx *s, size_t c, unsigned char *key) {
    size_t n = 0;
    memcpy(key, &s->cp[c], 4);
    n += 4;
    for (int i = 0; i < 4; i++)
        if (s->attrs[i]) {
            memcpy(key + n, corner_value(s->attrs[i], s->cp, c), (size_t)s->comps[i] * 4);
            n += (size_t)s->comps[i] * 4;
        }
    return n;
}

/* Assigns a glTF vertex to every corner: unique (point, corner values), in
 * order of point index and then first use. Returns the vertex count and the
 * representative corner of each vertex. */
static strata_status split_vertices(strata_context *ctx, const strata_geo *t, split_ctx *sc, uint32_t *corner_vertex,
                                    uint32_t **rep_out, size_t *nverts) {
    size_t nc = t->ncorners, cap = 16;
    while (cap < nc * 2) cap *= 2;
    uint32_t *table = strata_malloc(cap * 4);
    uint32_t *rep = strata_malloc((nc ? nc : 1) * 4);
    uint32_t *first = NULL; /* per point: where its vertices start in the final order */
    uint32_t *final_id = NULL;
    strata_status s = STRATA_OK;
    if (!table || !rep) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory splitting glTF vertices"); goto done; }
    memset(table, 0xFF, cap * 4);
    size_t n = 0;
    unsigned char key[64], other[64];
    for (size_t c = 0; c < nc; c++) {
        if (c % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, "glTF vertex split"))) goto done;
        size_t kl = corner_key(sc, c, key);
        size_t h = (size_t)strata_hash_bytes(key, kl, 0) & (cap - 1);
        for (;;) {
            uint32_t id = table[h];
            if (id == UINT32_MAX) {
                table[h] = (uint32_t)n;
                rep[n] = (uint32_t)c;
                corner_vertex[c] = (uint32_t)n++;
                break;
            }
            corner_key(sc, rep[id], other);
            if (memcmp(key, other, kl) == 0) { corner_vertex[c] = id; break; }
            h = (h + 1) & (cap - 1);
        }
    }
    /* Final order: by point, then by first use. Vertex ids are handed out in
     * order of first use, so a counting sort by point (stable) gives exactly
     * that, in O(n + points) and with stop polls (qsort, used before, gives
     * the same order but cannot poll while it sorts millions of vertices). */
    size_t np = t->npoints;
    first = strata_calloc(np + 1, 4);
    final_id = strata_malloc((n ? n : 1) * 4);
    if (!first || !final_id) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory splitting glTF vertices"); goto done; }
    for (size_t i = 0; i < n; i++) first[sc->cp[rep[i]] + 1]++;
    for (size_t p = 0; p < np; p++) first[p + 1] += first[p];
    uint32_t *sorted_rep = table; /* reuse: cap >= n */
    for (size_t i = 0; i < n; i++) {
        if (i % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, "glTF vertex split"))) goto done;
        uint32_t at = first[sc->cp[rep[i]]]++;
        final_id[i] = at;
        sorted_rep[at] = rep[i];
    }
    for (size_t c = 0; c < nc; c++) {
        if (c % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, "glTF vertex split"))) goto done;
        corner_vertex[c] = final_id[corner_vertex[c]];
    }
    memcpy(rep, sorted_rep, n * 4);
    *nverts = n;
done:
    strata_free(table);
    strata_free(first);
    strata_free(final_id);
    if (s) { strata_free(rep); return s; }
    *rep_out = rep;
    return STRATA_OK;
}

static void put_f32(unsigned char *d, float f) {
    uint32_t u;
    memcpy(&u, &f, 4);
    put_u32(d, u);
}

static float clamp01(float v) { return v > 0 ? (v < 1 ? v : 1) : 0; }

/* ---- COLOR_1 and application-specific attributes ----
 * The point attribute "mask" (material masks, mesh:pack_masks) is COLOR_1:
 * spec 3.7.2.1 allows COLOR_n as float VEC3 / VEC4 in [0, 1], so it is
 * clamped, and 1-3 components are written as VEC3 (missing ones 0). Every
 * other float point attribute of 1-4 components whose name starts with '_'
 * is an application-specific attribute, whose semantic "MUST start with an
 * underscore" (same section): the name in upper case ("_wet" -> "_WET"), the
 * strata name kept in the primitive's extras when it differs. Channel names
 * come from int detail attributes "<attribute>:<label>" = component. */
#define GLB_MAX_EXTRA 64

typedef struct extra_attr {
    const strata_attr *a;
    char semantic[STRATA_ATTR_NAME_MAX];
    int comps;       /* written components */
    int colour;      /* COLOR_1: clamped to [0, 1] */
    size_t size;     /* bytes in the BIN chunk */
    unsigned char *out;
} extra_attr;

static int app_specific(const strata_attr *a) {
    return a->cls == STRATA_POINT && a->type == STRATA_FLOAT && a->name[0] == '_' && a->name[1];
}

/* The extra attributes of g in the order they are written; returns the count. */
static size_t plan_extras(const strata_geo *g, extra_attr *x) {
    size_t n = 0;
    const strata_attr *mask = strata_geo_find(g, STRATA_POINT, "mask");
    if (mask && mask->type == STRATA_FLOAT) {
        memset(&x[n], 0, sizeof x[n]);
        x[n].a = mask;
        snprintf(x[n].semantic, sizeof x[n].semantic, "COLOR_1");
        x[n].comps = mask->components == 4 ? 4 : 3;
        x[n].colour = 1;
        n++;
    }
    for (size_t i = 0; i < g->nattrs && n < GLB_MAX_EXTRA; i++) {
        const strata_attr *a = &g->attrs[i];
        if (!app_specific(a)) continue;
        char sem[STRATA_ATTR_NAME_MAX];
        size_t k = 0;
        for (; a->name[k] && k + 1 < sizeof sem; k++)
            sem[k] = a->name[k] >= 'a' && a->name[k] <= 'z' ? (char)(a->name[k] - 'a' + 'A') : a->name[k];
        sem[k] = 0;
        int taken = 0; /* "_wet" and "_WET" cannot both be "_WET": the first one is written */
        for (size_t j = 0; j < n && !taken; j++) taken = strcmp(x[j].semantic, sem) == 0;
        if (taken) continue;
        memset(&x[n], 0, sizeof x[n]);
        x[n].a = a;
        memcpy(x[n].semantic, sem, k + 1);
        x[n].comps = a->components;
        n++;
    }
    return n;
}

int strata_glb_writes(const strata_geo *g, const strata_attr *a) {
    extra_attr x[GLB_MAX_EXTRA];
    size_t n = plan_extras(g, x);
    for (size_t i = 0; i < n; i++) {
        if (x[i].a == a) return 1;
        /* a channel label "<attribute>:<label>" of a written attribute goes to the extras */
        size_t nl = strlen(x[i].a->name);
        if (a->cls == STRATA_DETAIL && a->type == STRATA_INT && a->components == 1 &&
            !strncmp(a->name, x[i].a->name, nl) && a->name[nl] == ':' && a->name[nl + 1]) {
            int32_t v = ((const int32_t *)a->data->data)[0];
            if (v >= 0 && v < x[i].comps) return 1;
        }
    }
    return 0;
}

/* The channel labels of attribute `name` (comps of them, NULL when unnamed)
 * from int detail attributes "<name>:<label>" = component; 1 when any. */
static int channel_labels(const strata_geo *g, const char *name, int comps, const char **labels) {
    size_t nl = strlen(name);
    int any = 0;
    for (int k = 0; k < comps; k++) labels[k] = NULL;
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *d = &g->attrs[i];
        if (d->cls != STRATA_DETAIL || d->type != STRATA_INT || d->components != 1) continue;
        if (strncmp(d->name, name, nl) != 0 || d->name[nl] != ':' || !d->name[nl + 1]) continue;
        int32_t v = ((const int32_t *)d->data->data)[0];
        if (v < 0 || v >= comps || labels[v]) continue;
        labels[v] = d->name + nl + 1;
        any = 1;
    }
    return any;
}

/* The primitive's extras (spec 3.12: application-specific data, any JSON):
 * "strata_masks" names the channels of COLOR_1 and of application-specific
 * attributes, "strata_names" gives the strata name of an application-specific
 * attribute whose semantic differs from it, "strata_color_0": "filler" marks a
 * white COLOR_0 written only because COLOR_1 needs a COLOR_0. Nothing when
 * none applies. */
static void extras_json(strata_strbuf *js, const strata_geo *g, const extra_attr *x, size_t n, int white_cd) {
    int open = 0, masks = 0;
    if (white_cd) {
        strata_strbuf_puts(js, ",\"extras\":{\"strata_color_0\":\"filler\"");
        open = 1;
    }
    for (size_t i = 0; i < n; i++) {
        const char *labels[4];
        if (!channel_labels(g, x[i].a->name, x[i].comps, labels)) continue;
        strata_strbuf_puts(js, masks ? "," : open ? ",\"strata_masks\":{" : ",\"extras\":{\"strata_masks\":{");
        open = masks = 1;
        strata_strbuf_json_string(js, x[i].semantic);
        strata_strbuf_puts(js, ":[");
        for (int k = 0; k < x[i].comps; k++) {
            if (k) strata_strbuf_puts(js, ",");
            strata_strbuf_json_string(js, labels[k] ? labels[k] : "");
        }
        strata_strbuf_puts(js, "]");
    }
    if (masks) strata_strbuf_puts(js, "}");
    int names = 0;
    for (size_t i = 0; i < n; i++) {
        if (x[i].colour || strcmp(x[i].semantic, x[i].a->name) == 0) continue;
        strata_strbuf_puts(js, names ? "," : open ? ",\"strata_names\":{" : ",\"extras\":{\"strata_names\":{");
        names = open = 1;
        strata_strbuf_json_string(js, x[i].semantic);
        strata_strbuf_puts(js, ":");
        strata_strbuf_json_string(js, x[i].a->name);
    }
    if (names) strata_strbuf_puts(js, "}");
    if (open) strata_strbuf_puts(js, "}");
}

/* ---- the writer: a scene built mesh by mesh into one BIN buffer ----
 * Every mesh's arrays go into one buffer, each in its own bufferView with one
 * accessor (spec 3.6); views start at multiples of 4 (every element here is a
 * multiple of 4 bytes, spec 3.6.2.4). Nodes reference meshes, optionally with
 * EXT_mesh_gpu_instancing (Khronos extension: TRANSLATION / ROTATION / SCALE
 * accessors, one element per instance, applied as T * R * S before the node). */
typedef struct glb_builder {
    strata_strbuf meshes, accessors, views, nodes;
    int nmeshes, naccessors, nviews, nnodes, instancing;
    unsigned char *bin;
    size_t len, cap;
} glb_builder;

static void builder_init(glb_builder *b) {
    memset(b, 0, sizeof *b);
    strata_strbuf_init(&b->meshes); strata_strbuf_init(&b->accessors);
    strata_strbuf_init(&b->views); strata_strbuf_init(&b->nodes);
}
static void builder_free(glb_builder *b) {
    strata_strbuf_free(&b->meshes); strata_strbuf_free(&b->accessors);
    strata_strbuf_free(&b->views); strata_strbuf_free(&b->nodes);
    strata_free(b->bin);
    memset(b, 0, sizeof *b);
}
static int builder_failed(const glb_builder *b) {
    return b->meshes.failed || b->accessors.failed || b->views.failed || b->nodes.failed;
}
/* Room for `bytes` more (the caller checks the 4 GiB limit first); NULL on OOM. */
static unsigned char *bin_grow(glb_builder *b, size_t bytes) {
    if (b->len + bytes > b->cap) {
        size_t cap = b->cap ? b->cap : 1 << 16;
        while (cap < b->len + bytes) cap *= 2;
        unsigned char *n = strata_realloc(b->bin, cap);
        if (!n) return NULL;
        b->bin = n;
        b->cap = cap;
    }
    unsigned char *p = b->bin + b->len;
    b->len += bytes;
    return p;
}
/* A view over the last `bytes` of the buffer and one accessor on it; returns the accessor. */
static int add_accessor(glb_builder *b, size_t bytes, int target, int ctype, size_t count, const char *type,
                        const float *mn, const float *mx) {
    strata_strbuf_printf(&b->views, "%s{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu", b->nviews ? "," : "",
                         b->len - bytes, bytes);
    if (target) strata_strbuf_printf(&b->views, ",\"target\":%d", target);
    strata_strbuf_puts(&b->views, "}");
    strata_strbuf_printf(&b->accessors, "%s{\"bufferView\":%d,\"componentType\":%d,\"count\":%zu,\"type\":\"%s\"",
                         b->naccessors ? "," : "", b->nviews, ctype, count, type);
    if (mn) {
        /* the exact value of each float, so min/max match the data bit for bit */
        strata_strbuf_puts(&b->accessors, ",\"min\":[");
        for (int j = 0; j < 3; j++) { if (j) strata_strbuf_puts(&b->accessors, ","); strata_strbuf_double(&b->accessors, (double)mn[j]); }
        strata_strbuf_puts(&b->accessors, "],\"max\":[");
        for (int j = 0; j < 3; j++) { if (j) strata_strbuf_puts(&b->accessors, ","); strata_strbuf_double(&b->accessors, (double)mx[j]); }
        strata_strbuf_puts(&b->accessors, "]");
    }
    strata_strbuf_puts(&b->accessors, "}");
    b->nviews++;
    return b->naccessors++;
}

/* Appends mesh g as glTF mesh number *index (its name when not NULL). */
static strata_status add_mesh(strata_context *ctx, glb_builder *b, const strata_geo *g, const char *path,
                              const char *name, int *index) {
    if (g->kind != STRATA_MESH || g->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: glTF export needs a mesh with at least one face", path);
    if (strata_geo_has_nonfinite(g, 1))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: geometry has NaN or Inf values; not written", path);
    strata_geo *t = NULL;
    strata_status s = strata_geo_triangulate(ctx, g, &t);
    if (s) return s;
    corner_attr N, uv, cd;
    if (!find_attr(t, "N", 3, &N)) {
        strata_geo *c = strata_geo_clone(t);
        if (!c) { strata_geo_release(t); return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); }
        strata_geo_release(t);
        t = c;
        if ((s = strata_geo_compute_normals(ctx, t))) { strata_geo_release(t); return s; }
        find_attr(t, "N", 3, &N);
    }
    find_attr(t, "uv", 2, &uv);
    find_attr(t, "Cd", 3, &cd);
    /* a separate point/vertex/face "Alpha" makes a 3-component colour VEC4 */
    corner_attr alpha = {NULL, NULL};
    if (cd.a && cd.a->components == 3) find_attr(t, "Alpha", 1, &alpha);
    extra_attr extra[GLB_MAX_EXTRA];
    size_t nextra = plan_extras(t, extra);
    int cd_comps = cd.a ? (cd.a->components >= 4 || alpha.a ? 4 : 3) : 0;
    /* Spec 3.7.2.1 numbers each semantic's sets from 0 without gaps (the
     * validator's MESH_PRIMITIVE_INDEXED_SEMANTIC_CONTINUITY), so COLOR_1
     * without "Cd" needs a COLOR_0: white, which leaves a material's base
     * colour as it is; the extras mark it as filler so that reading the
     * file back makes no "Cd". */
    int white_cd = !cd.a && nextra && extra[0].colour;
    if (white_cd) cd_comps = 3;
    const uint32_t *cp = strata_geo_corners(t);
    size_t nc = t->ncorners;
    const float *P = strata_geo_P(t);
    uint32_t *corner_vertex = strata_malloc(nc * 4), *rep = NULL;
    size_t nv = 0;
    if (!corner_vertex) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
    int split = N.a->cls != STRATA_POINT || (uv.a && uv.a->cls != STRATA_POINT) || (cd.a && cd.a->cls != STRATA_POINT) ||
                (alpha.a && alpha.a->cls != STRATA_POINT);
    if (split) {
        split_ctx sc = {cp, {&N, uv.a ? &uv : NULL, cd.a ? &cd : NULL, alpha.a ? &alpha : NULL},
                         {3, 2, cd.a ? cd.a->components : 0, 1}};
        if ((s = split_vertices(ctx, t, &sc, corner_vertex, &rep, &nv))) goto done;
    } else {
        nv = t->npoints;
        memcpy(corner_vertex, cp, nc * 4);
    }
    size_t sz_pos = nv * 12, sz_nrm = nv * 12, sz_uv = uv.a ? nv * 8 : 0, sz_cd = nv * 4 * (size_t)cd_comps,
           sz_idx = nc * 4;
    uint64_t total = (uint64_t)sz_pos + sz_nrm + sz_uv + sz_cd + sz_idx;
    for (size_t i = 0; i < nextra; i++) {
        extra[i].size = nv * 4 * (size_t)extra[i].comps;
        total += extra[i].size;
    }
    if (total + b->len > (uint64_t)UINT32_MAX - (1u << 20)) {
        s = strata_fail(ctx, STRATA_ERR_LIMIT, "%s: %llu bytes of mesh data exceed the 4 GiB GLB limit", path,
                        (unsigned long long)(total + b->len));
        goto done;
    }
    if ((s = strata_check_memory(ctx, path, (double)total * 2, NULL))) goto done;
    size_t base = b->len;
    if (!bin_grow(b, (size_t)total)) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for %llu bytes", path, (unsigned long long)total);
        goto done;
    }
    b->len = base; /* the views below claim the bytes one array at a time */
    unsigned char *o_pos = b->bin + base, *o_nrm = o_pos + sz_pos, *o_uv = o_nrm + sz_nrm, *o_cd = o_uv + sz_uv,
                  *o_idx = o_cd + sz_cd;
    for (size_t i = 0; i < nextra; i++) {
        extra[i].out = o_idx;
        o_idx += extra[i].size;
    }
    float mn[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, mx[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (size_t v = 0; v < nv; v++) {
        if (v % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, path))) goto done;
        size_t c = split ? rep[v] : 0;
        const float *p = P + 3 * (split ? cp[c] : v);
        for (int j = 0; j < 3; j++) {
            put_f32(o_pos + 12 * v + 4 * j, p[j]);
            if (p[j] < mn[j]) mn[j] = p[j];
            if (p[j] > mx[j]) mx[j] = p[j];
        }
        const float *n = split ? corner_value(&N, cp, c) : N.data + (size_t)N.a->components * v;
        double l = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
        float un[3] = {0, 1, 0};
        if (l > 1e-20) for (int j = 0; j < 3; j++) un[j] = (float)(n[j] / l);
        for (int j = 0; j < 3; j++) put_f32(o_nrm + 12 * v + 4 * j, un[j]);
        if (uv.a) {
            const float *u = split ? corner_value(&uv, cp, c) : uv.data + (size_t)uv.a->components * v;
            put_f32(o_uv + 8 * v, u[0]);
            put_f32(o_uv + 8 * v + 4, 1.0f - u[1]);
        }
        if (white_cd)
            for (int j = 0; j < 3; j++) put_f32(o_cd + 4 * (3 * v + (size_t)j), 1.0f);
        if (cd.a) {
            const float *k = split ? corner_value(&cd, cp, c) : cd.data + (size_t)cd.a->components * v;
            for (int j = 0; j < cd_comps; j++) {
                float x = j < 3 || !alpha.a ? k[j] : *(split ? corner_value(&alpha, cp, c) : alpha.data + (size_t)alpha.a->components * v);
                put_f32(o_cd + 4 * ((size_t)cd_comps * v + (size_t)j), clamp01(x));
            }
        }
        /* point attributes only: a split vertex takes its point's value */
        size_t pt = split ? cp[c] : v;
        for (size_t i = 0; i < nextra; i++) {
            const extra_attr *x = &extra[i];
            const float *src = (const float *)x->a->data->data + (size_t)x->a->components * pt;
            for (int j = 0; j < x->comps; j++) {
                float val = j < x->a->components ? src[j] : 0.0f;
                put_f32(x->out + 4 * ((size_t)x->comps * v + (size_t)j), x->colour ? clamp01(val) : val);
            }
        }
    }
    for (size_t c = 0; c < nc; c++) {
        if (c % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, path))) goto done;
        put_u32(o_idx + 4 * c, corner_vertex[c]);
    }
    /* the views and accessors, in the order the arrays lie in the buffer */
    b->len += sz_pos;
    int a_pos = add_accessor(b, sz_pos, GL_ARRAY_BUFFER, GL_FLOAT, nv, "VEC3", mn, mx);
    b->len += sz_nrm;
    int a_nrm = add_accessor(b, sz_nrm, GL_ARRAY_BUFFER, GL_FLOAT, nv, "VEC3", NULL, NULL);
    int a_uv = -1, a_cd = -1, a_extra[GLB_MAX_EXTRA];
    if (sz_uv) { b->len += sz_uv; a_uv = add_accessor(b, sz_uv, GL_ARRAY_BUFFER, GL_FLOAT, nv, "VEC2", NULL, NULL); }
    if (sz_cd) {
        b->len += sz_cd;
        a_cd = add_accessor(b, sz_cd, GL_ARRAY_BUFFER, GL_FLOAT, nv, cd_comps == 4 ? "VEC4" : "VEC3", NULL, NULL);
    }
    static const char *const vec_type[] = {"", "SCALAR", "VEC2", "VEC3", "VEC4"};
    for (size_t i = 0; i < nextra; i++) {
        b->len += extra[i].size;
        a_extra[i] = add_accessor(b, extra[i].size, GL_ARRAY_BUFFER, GL_FLOAT, nv, vec_type[extra[i].comps], NULL, NULL);
    }
    b->len += sz_idx;
    int a_idx = add_accessor(b, sz_idx, GL_ELEMENT_ARRAY_BUFFER, GL_UNSIGNED_INT, nc, "SCALAR", NULL, NULL);
    strata_strbuf *js = &b->meshes;
    strata_strbuf_puts(js, b->nmeshes ? ",{" : "{");
    if (name) { strata_strbuf_puts(js, "\"name\":"); strata_strbuf_json_string(js, name); strata_strbuf_puts(js, ","); }
    strata_strbuf_printf(js, "\"primitives\":[{\"attributes\":{\"POSITION\":%d,\"NORMAL\":%d", a_pos, a_nrm);
    if (a_uv >= 0) strata_strbuf_printf(js, ",\"TEXCOORD_0\":%d", a_uv);
    if (a_cd >= 0) strata_strbuf_printf(js, ",\"COLOR_0\":%d", a_cd);
    for (size_t i = 0; i < nextra; i++) {
        strata_strbuf_puts(js, ",");
        strata_strbuf_json_string(js, extra[i].semantic);
        strata_strbuf_printf(js, ":%d", a_extra[i]);
    }
    strata_strbuf_printf(js, "},\"indices\":%d,\"mode\":4", a_idx);
    extras_json(js, t, extra, nextra, white_cd);
    strata_strbuf_puts(js, "}]}");
    *index = b->nmeshes++;
done:
    strata_free(rep);
    strata_free(corner_vertex);
    strata_geo_release(t);
    return s;
}

/* A node showing mesh `mesh`, instanced when inst is not NULL. */
static strata_status add_node(strata_context *ctx, glb_builder *b, const char *path, int mesh, const char *name,
                              const strata_glb_instances *inst) {
    strata_strbuf *js = &b->nodes;
    int a_t = -1, a_r = -1, a_s = -1;
    if (inst) {
        size_t n = inst->count;
        if (n == 0) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: an instanced node needs at least one instance", path);
        size_t bytes = n * 40;
        if ((uint64_t)b->len + bytes > (uint64_t)UINT32_MAX - (1u << 20))
            return strata_fail(ctx, STRATA_ERR_LIMIT, "%s: the instances exceed the 4 GiB GLB limit", path);
        if (!bin_grow(b, bytes)) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path);
        b->len -= bytes;
        unsigned char *o = b->bin + b->len;
        for (size_t i = 0; i < n; i++) {
            for (int k = 0; k < 3; k++) put_f32(o + 12 * i + 4 * k, inst->translation[3 * i + k]);
            for (int k = 0; k < 4; k++) put_f32(o + 12 * n + 16 * i + 4 * k, inst->rotation[4 * i + k]);
            for (int k = 0; k < 3; k++) put_f32(o + 28 * n + 12 * i + 4 * k, inst->scale[3 * i + k]);
        }
        /* instance attributes are not vertex data: their views have no target */
        b->len += 12 * n; a_t = add_accessor(b, 12 * n, 0, GL_FLOAT, n, "VEC3", NULL, NULL);
        b->len += 16 * n; a_r = add_accessor(b, 16 * n, 0, GL_FLOAT, n, "VEC4", NULL, NULL);
        b->len += 12 * n; a_s = add_accessor(b, 12 * n, 0, GL_FLOAT, n, "VEC3", NULL, NULL);
        b->instancing = 1;
    }
    strata_strbuf_puts(js, b->nnodes ? ",{" : "{");
    if (name) { strata_strbuf_puts(js, "\"name\":"); strata_strbuf_json_string(js, name); strata_strbuf_puts(js, ","); }
    strata_strbuf_printf(js, "\"mesh\":%d", mesh);
    if (inst)
        strata_strbuf_printf(js, ",\"extensions\":{\"EXT_mesh_gpu_instancing\":{\"attributes\":"
                                 "{\"TRANSLATION\":%d,\"ROTATION\":%d,\"SCALE\":%d}}}", a_t, a_r, a_s);
    strata_strbuf_puts(js, "}");
    b->nnodes++;
    return STRATA_OK;
}

/* The JSON chunk (spec 3.1: asset.version is required; 3.5: scenes and
 * nodes) and the BIN chunk (spec 4.4.2 header, 4.4.3 chunks). The extension
 * goes into extensionsUsed only, not extensionsRequired, so viewers without
 * it still open the file (they show one copy of each asset). */
static strata_status builder_write(strata_context *ctx, glb_builder *b, const char *path) {
    strata_strbuf js;
    strata_strbuf_init(&js);
    strata_strbuf_puts(&js, "{\"asset\":{\"generator\":\"strata\",\"version\":\"2.0\"},");
    if (b->instancing) strata_strbuf_puts(&js, "\"extensionsUsed\":[\"EXT_mesh_gpu_instancing\"],");
    strata_strbuf_puts(&js, "\"scene\":0,\"scenes\":[{\"nodes\":[");
    for (int i = 0; i < b->nnodes; i++) strata_strbuf_printf(&js, "%s%d", i ? "," : "", i);
    strata_strbuf_puts(&js, "]}],\"nodes\":[");
    strata_strbuf_append(&js, b->nodes.data, b->nodes.len);
    strata_strbuf_puts(&js, "],\"meshes\":[");
    strata_strbuf_append(&js, b->meshes.data, b->meshes.len);
    strata_strbuf_puts(&js, "],\"accessors\":[");
    strata_strbuf_append(&js, b->accessors.data, b->accessors.len);
    strata_strbuf_puts(&js, "],\"bufferViews\":[");
    strata_strbuf_append(&js, b->views.data, b->views.len);
    strata_strbuf_printf(&js, "],\"buffers\":[{\"byteLength\":%zu}]}", b->len);
    while (js.len % 4 && !js.failed) strata_strbuf_append(&js, " ", 1); /* spec 4.4.3.1: JSON chunk padded with spaces */
    strata_status s = STRATA_OK;
    if (js.failed || builder_failed(b)) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
    unsigned char hdr[20], bhdr[8];
    uint32_t length = (uint32_t)(12 + 8 + js.len + 8 + b->len);
    put_u32(hdr, GLB_MAGIC);
    put_u32(hdr + 4, 2);
    put_u32(hdr + 8, length);
    put_u32(hdr + 12, (uint32_t)js.len);
    put_u32(hdr + 16, CHUNK_JSON);
    put_u32(bhdr, (uint32_t)b->len);
    put_u32(bhdr + 4, CHUNK_BIN);
    strata_outfile f;
    if ((s = strata_outfile_open(ctx, &f, path))) goto done;
    strata_outfile_write(&f, hdr, 20);
    strata_outfile_write(&f, js.data, js.len);
    strata_outfile_write(&f, bhdr, 8);
    /* the BIN chunk in pieces, polling for a stop between them; a failed
     * write ends the loop and the commit reports its errno */
    for (size_t done_bytes = 0; done_bytes < b->len && !f.error;) {
        if ((s = strata_check_stop(ctx, path))) {
            strata_outfile_abort(&f);
            goto done;
        }
        size_t k = b->len - done_bytes < STRATA_IO_CHUNK ? b->len - done_bytes : STRATA_IO_CHUNK;
        strata_outfile_write(&f, b->bin + done_bytes, k);
        done_bytes += k;
    }
    s = strata_outfile_commit(ctx, &f);
done:
    strata_strbuf_free(&js);
    return s;
}

strata_status strata_glb_write(strata_context *ctx, const strata_geo *g, const char *path) {
    glb_builder b;
    builder_init(&b);
    int mesh = 0;
    strata_status s = add_mesh(ctx, &b, g, path, NULL, &mesh);
    if (!s) s = add_node(ctx, &b, path, mesh, NULL, NULL);
    if (!s) s = builder_write(ctx, &b, path);
    builder_free(&b);
    return s;
}

strata_status strata_glb_write_scene(strata_context *ctx, const char *path, const strata_glb_item *items, size_t n) {
    if (n == 0) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: a glTF scene needs at least one mesh", path);
    glb_builder b;
    builder_init(&b);
    strata_status s = STRATA_OK;
    for (size_t i = 0; i < n && !s; i++) {
        int mesh = 0;
        if ((s = add_mesh(ctx, &b, items[i].mesh, path, items[i].name, &mesh))) break;
        s = add_node(ctx, &b, path, mesh, items[i].name, items[i].instances);
    }
    if (!s) s = builder_write(ctx, &b, path);
    builder_free(&b);
    return s;
}

/* ======================================================================= reader */

typedef struct glb_reader {
    strata_context *ctx;
    const char *path;
    const unsigned char *file;
    size_t file_len;
    const unsigned char *bin;  /* BIN chunk data, NULL when absent */
    size_t bin_len;
    const strata_json *root, *accessors, *views, *buffers;
} glb_reader;

static strata_status gerr(glb_reader *r, size_t offset, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static strata_status gerr(glb_reader *r, size_t offset, const char *fmt, ...) {
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return strata_fail(r->ctx, STRATA_ERR_PARSE, "%s: offset %zu: %s", r->path, offset, msg);
}

typedef struct accessor {
    const unsigned char *data;  /* first element */
    size_t count, stride, comps, csize;
    int ctype, normalized;
    size_t json_offset;
    char what[48];
} accessor;

static int csize_of(int ctype) {
    switch (ctype) {
    case GL_BYTE: case GL_UNSIGNED_BYTE: return 1;
    case GL_SHORT: case GL_UNSIGNED_SHORT: return 2;
    case GL_UNSIGNED_INT: case GL_FLOAT: return 4;
    }
    return 0;
}

static int comps_of(const char *type) {
    static const struct { const char *name; int n; } t[] = {
        {"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}, {"MAT2", 4}, {"MAT3", 9}, {"MAT4", 16}};
    for (size_t i = 0; type && i < sizeof t / sizeof t[0]; i++)
        if (strcmp(type, t[i].name) == 0) return t[i].n;
    return 0;
}

/* Optional non-negative integer member (def when absent). */
static int opt_uint(glb_reader *r, const strata_json *obj, const char *key, uint64_t max, uint64_t def, uint64_t *out,
                    const char *what, strata_status *s) {
    const strata_json *v = strata_json_get(obj, key);
    if (!v) { *out = def; return 0; }
    if (!strata_json_uint(v, max, out)) {
        *s = gerr(r, v->offset, "%s: '%s' must be an integer in [0, %llu]", what, key, (unsigned long long)max);
        return -1;
    }
    return 0;
}

/* Resolves accessor `idx` and checks that every element lies inside its
 * bufferView, the view inside its buffer and the buffer inside the BIN chunk
 * (spec 3.6.2.4 "Data alignment" and 3.6.2.1 bounds). */
static strata_status get_accessor(glb_reader *r, const strata_json *idx, const char *what, accessor *a) {
    memset(a, 0, sizeof *a);
    snprintf(a->what, sizeof a->what, "%s", what);
    uint64_t ai, vi, bi, u;
    strata_status s = STRATA_OK;
    if (!strata_json_uint(idx, UINT32_MAX, &ai) || ai >= (r->accessors ? r->accessors->length : 0))
        return gerr(r, idx->offset, "%s: accessor index out of range", what);
    const strata_json *acc = strata_json_at(r->accessors, (size_t)ai);
    if (acc->type != STRATA_JSON_OBJECT) return gerr(r, acc->offset, "accessors[%llu] is not an object", (unsigned long long)ai);
    char label[96];
    snprintf(label, sizeof label, "accessors[%llu] (%s)", (unsigned long long)ai, what);
    a->json_offset = acc->offset;
    if (strata_json_get(acc, "sparse")) return gerr(r, acc->offset, "%s: sparse accessors are not supported", label);
    const strata_json *bv = strata_json_get(acc, "bufferView");
    if (!bv) return gerr(r, acc->offset, "%s: accessors without a bufferView are not supported", label);
    if (!strata_json_uint(bv, UINT32_MAX, &vi) || vi >= (r->views ? r->views->length : 0))
        return gerr(r, bv->offset, "%s: bufferView index out of range", label);
    const strata_json *ct = strata_json_get(acc, "componentType");
    if (!strata_json_uint(ct, 65535, &u) || !csize_of((int)u))
        return gerr(r, ct ? ct->offset : acc->offset, "%s: bad componentType", label);
    a->ctype = (int)u;
    a->csize = (size_t)csize_of(a->ctype);
    const strata_json *ty = strata_json_get(acc, "type");
    a->comps = (size_t)comps_of(strata_json_str(ty));
    if (!a->comps) return gerr(r, ty ? ty->offset : acc->offset, "%s: bad type", label);
    const strata_json *cnt = strata_json_get(acc, "count");
    if (!strata_json_uint(cnt, UINT32_MAX, &u) || u == 0)
        return gerr(r, cnt ? cnt->offset : acc->offset, "%s: 'count' must be a positive integer", label);
    a->count = (size_t)u;
    const strata_json *nz = strata_json_get(acc, "normalized");
    a->normalized = nz && nz->type == STRATA_JSON_BOOL && nz->boolean;
    uint64_t acc_off, view_off, view_len, stride, buf_len;
    if (opt_uint(r, acc, "byteOffset", UINT32_MAX, 0, &acc_off, label, &s)) return s;
    const strata_json *view = strata_json_at(r->views, (size_t)vi);
    char vlabel[64];
    snprintf(vlabel, sizeof vlabel, "bufferViews[%llu]", (unsigned long long)vi);
    if (view->type != STRATA_JSON_OBJECT) return gerr(r, view->offset, "%s is not an object", vlabel);
    const strata_json *vb = strata_json_get(view, "buffer");
    if (!strata_json_uint(vb, UINT32_MAX, &bi) || bi >= (r->buffers ? r->buffers->length : 0))
        return gerr(r, vb ? vb->offset : view->offset, "%s: buffer index out of range", vlabel);
    if (opt_uint(r, view, "byteOffset", UINT32_MAX, 0, &view_off, vlabel, &s)) return s;
    const strata_json *vl = strata_json_get(view, "byteLength");
    if (!strata_json_uint(vl, UINT32_MAX, &view_len) || view_len == 0)
        return gerr(r, vl ? vl->offset : view->offset, "%s: 'byteLength' must be a positive integer", vlabel);
    if (opt_uint(r, view, "byteStride", 252, 0, &stride, vlabel, &s)) return s;
    const strata_json *buf = strata_json_at(r->buffers, (size_t)bi);
    if (bi != 0 || strata_json_get(buf, "uri"))
        return gerr(r, buf->offset, "buffers[%llu]: only the GLB's own BIN chunk is supported as a buffer", (unsigned long long)bi);
    if (!strata_json_uint(strata_json_get(buf, "byteLength"), UINT32_MAX, &buf_len))
        return gerr(r, buf->offset, "buffers[0]: 'byteLength' must be an integer");
    if (!r->bin) return gerr(r, buf->offset, "buffers[0] is used but the file has no BIN chunk");
    if (buf_len > r->bin_len)
        return gerr(r, buf->offset, "buffers[0]: byteLength %llu exceeds the %zu byte BIN chunk", (unsigned long long)buf_len,
                    r->bin_len);
    if (view_off + view_len > buf_len)
        return gerr(r, view->offset, "%s: bytes %llu..%llu lie outside the %llu byte buffer", vlabel,
                    (unsigned long long)view_off, (unsigned long long)(view_off + view_len), (unsigned long long)buf_len);
    size_t elem = a->comps * a->csize;
    if (stride && (stride < elem || stride < 4 || stride % 4))
        return gerr(r, view->offset, "%s: byteStride %llu is invalid for %zu-byte elements", vlabel,
                    (unsigned long long)stride, elem);
    a->stride = stride ? (size_t)stride : elem;
    /* last byte of the last element, computed in 64 bits: count <= 2^32, stride <= 252 */
    uint64_t end = acc_off + (uint64_t)(a->count - 1) * a->stride + elem;
    if (end > view_len)
        return gerr(r, acc->offset, "%s: %zu elements from byteOffset %llu need %llu bytes, bufferView has %llu", label,
                    a->count, (unsigned long long)acc_off, (unsigned long long)end, (unsigned long long)view_len);
    a->data = r->bin + view_off + acc_off;
    return STRATA_OK;
}

static double read_component(const accessor *a, size_t i, size_t k) {
    const unsigned char *p = a->data + i * a->stride + k * a->csize;
    switch (a->ctype) {
    case GL_BYTE: { double v = (int8_t)p[0]; return a->normalized ? fmax(v / 127.0, -1.0) : v; }
    case GL_UNSIGNED_BYTE: return a->normalized ? p[0] / 255.0 : p[0];
    case GL_SHORT: { double v = (int16_t)(uint16_t)(p[0] | p[1] << 8); return a->normalized ? fmax(v / 32767.0, -1.0) : v; }
    case GL_UNSIGNED_SHORT: { double v = (uint16_t)(p[0] | p[1] << 8); return a->normalized ? v / 65535.0 : v; }
    case GL_UNSIGNED_INT: return get_u32(p);
    case GL_FLOAT: { uint32_t u = get_u32(p); float f; memcpy(&f, &u, 4); return f; }
    }
    return 0;
}

/* Checks an accessor's format: allowed component types and component counts. */
static strata_status check_format(glb_reader *r, const accessor *a, int allow_float, int allow_norm_int,
                                  int allow_index, size_t comps_a, size_t comps_b) {
    int ok_type = (allow_float && a->ctype == GL_FLOAT) ||
                  (allow_norm_int && a->normalized && (a->ctype == GL_UNSIGNED_BYTE || a->ctype == GL_UNSIGNED_SHORT)) ||
                  (allow_index && !a->normalized &&
                   (a->ctype == GL_UNSIGNED_BYTE || a->ctype == GL_UNSIGNED_SHORT || a->ctype == GL_UNSIGNED_INT));
    if (!ok_type) return gerr(r, a->json_offset, "%s: unsupported componentType %d%s", a->what, a->ctype, a->normalized ? " (normalized)" : "");
    if (a->comps != comps_a && a->comps != comps_b)
        return gerr(r, a->json_offset, "%s: unsupported type with %zu components", a->what, a->comps);
    return STRATA_OK;
}

typedef struct primitive {
    accessor pos, nrm, uv, col, idx, mask;
    int has_nrm, has_uv, has_col, has_idx, has_mask;
    const strata_json *extras;
} primitive;

/* An application-specific attribute ("_X") of the file, as a point attribute:
 * named by the primitive's extras.strata_names or as in the file, with the
 * most components any primitive gives it (missing ones and primitives 0). */
typedef struct custom_attr {
    char name[STRATA_ATTR_NAME_MAX];
    int comps;
    float *data;
} custom_attr;

/* One primitive's accessor of a custom attribute. */
typedef struct prim_custom {
    size_t prim;
    int id;  /* into the custom_attr list */
    accessor acc;
} prim_custom;

/* The accessor's "type" is SCALAR or VECn (a matrix is not an attribute strata keeps). */
static int vector_type(glb_reader *r, const strata_json *idx) {
    uint64_t ai;
    if (!strata_json_uint(idx, UINT32_MAX, &ai)) return 0;
    const char *t = strata_json_str(strata_json_get(strata_json_at(r->accessors, (size_t)ai), "type"));
    return t && (!strcmp(t, "SCALAR") || !strncmp(t, "VEC", 3));
}

/* The strata name of application-specific attribute `semantic`: the
 * primitive's extras.strata_names entry when it is a '_' name that fits, else
 * the semantic itself; NULL when neither fits an attribute name. */
static const char *custom_name(const strata_json *extras, const char *semantic) {
    const strata_json *n = strata_json_get(strata_json_get(extras, "strata_names"), semantic);
    const char *s = strata_json_str(n);
    if (s && s[0] == '_' && s[1] && strlen(s) == n->length && n->length < STRATA_ATTR_NAME_MAX) return s;
    return strlen(semantic) < STRATA_ATTR_NAME_MAX ? semantic : NULL;
}

/* extras.strata_masks[semantic] = [labels]: int detail attributes
 * "<name>:<label>" = component (the first primitive that names one wins). */
static strata_status read_labels(strata_context *ctx, strata_geo *g, const strata_json *extras, const char *semantic,
                                 const char *name, int comps) {
    const strata_json *list = strata_json_get(strata_json_get(extras, "strata_masks"), semantic);
    if (!list || list->type != STRATA_JSON_ARRAY) return STRATA_OK;
    for (size_t k = 0; k < list->length && k < (size_t)comps; k++) {
        const strata_json *l = strata_json_at(list, k);
        const char *label = strata_json_str(l);
        if (!label || !*label || strlen(label) != l->length) continue;
        char dname[STRATA_ATTR_NAME_MAX];
        if ((size_t)snprintf(dname, sizeof dname, "%s:%s", name, label) >= sizeof dname) continue;
        if (strata_geo_find(g, STRATA_DETAIL, dname)) continue;
        int32_t *d = strata_geo_add(ctx, g, STRATA_DETAIL, dname, STRATA_INT, 1);
        if (!d) return strata_last_status(ctx);
        d[0] = (int32_t)k;
    }
    return STRATA_OK;
}

static strata_status parse_glb(glb_reader *r, strata_json **doc) {
    const unsigned char *b = r->file;
    size_t n = r->file_len;
    /* spec 4.4.2: magic, version, length */
    if (n < 12) return gerr(r, 0, "file too short for a GLB header (%zu bytes)", n);
    if (get_u32(b) != GLB_MAGIC) return gerr(r, 0, "bad magic (not a binary glTF file)");
    if (get_u32(b + 4) != 2) return gerr(r, 4, "unsupported GLB version %u (2 expected)", get_u32(b + 4));
    if (get_u32(b + 8) != n) return gerr(r, 8, "header length %u does not match the file size %zu", get_u32(b + 8), n);
    /* spec 4.4.3: the first chunk is JSON, an optional BIN chunk follows */
    if (n < 20) return gerr(r, 12, "missing JSON chunk");
    uint32_t jlen = get_u32(b + 12);
    if (get_u32(b + 16) != CHUNK_JSON) return gerr(r, 16, "first chunk is not JSON");
    if (jlen > n - 20) return gerr(r, 12, "JSON chunk length %u runs past the end of the file", jlen);
    if (jlen % 4) return gerr(r, 12, "JSON chunk length %u is not a multiple of 4", jlen);
    size_t pos = 20 + (size_t)jlen;
    while (pos < n) {
        if (n - pos < 8) return gerr(r, pos, "truncated chunk header");
        uint32_t clen = get_u32(b + pos), ctype = get_u32(b + pos + 4);
        if (clen > n - pos - 8) return gerr(r, pos, "chunk length %u runs past the end of the file", clen);
        if (clen % 4) return gerr(r, pos, "chunk length %u is not a multiple of 4", clen);
        if (ctype == CHUNK_BIN) {
            if (r->bin) return gerr(r, pos, "second BIN chunk");
            if (pos != 20 + (size_t)jlen) return gerr(r, pos, "BIN chunk must directly follow the JSON chunk");
            r->bin = b + pos + 8;
            r->bin_len = clen;
        } else if (ctype == CHUNK_JSON) {
            return gerr(r, pos, "second JSON chunk");
        } /* other chunk types are skipped (spec 4.4.3.1) */
        pos += 8 + (size_t)clen;
    }
    return strata_json_parse(r->ctx, r->path, (const char *)b + 20, jlen, 20, doc);
}

strata_status strata_glb_read(strata_context *ctx, const char *path, strata_geo **out) {
    *out = NULL;
    unsigned char *file;
    size_t len;
    strata_status s = strata_read_file(ctx, path, SIZE_MAX, &file, &len);
    if (s) return s;
    glb_reader r;
    memset(&r, 0, sizeof r);
    r.ctx = ctx;
    r.path = path;
    r.file = file;
    r.file_len = len;
    strata_json *doc = NULL;
    primitive *prims = NULL;
    strata_geo *g = NULL;
    uint32_t *corners = NULL;
    size_t nprims = 0;
    custom_attr custom[GLB_MAX_EXTRA];
    int ncustom = 0, custom_skipped = 0;
    prim_custom *pc = NULL;
    size_t npc = 0, cap_pc = 0;
    if ((s = parse_glb(&r, &doc))) goto done;
    r.root = doc;
    if (doc->type != STRATA_JSON_OBJECT) { s = gerr(&r, doc->offset, "JSON root is not an object"); goto done; }
    const strata_json *asset = strata_json_get(doc, "asset");
    const char *version = strata_json_str(strata_json_get(asset, "version"));
    if (!version || strncmp(version, "2.", 2) != 0) { s = gerr(&r, asset ? asset->offset : doc->offset, "asset.version \"2.x\" required"); goto done; }
    const strata_json *req = strata_json_get(doc, "extensionsRequired");
    if (req && req->type == STRATA_JSON_ARRAY && req->length) {
        const char *e = strata_json_str(strata_json_at(req, 0));
        s = gerr(&r, req->offset, "requires extension '%s', which is not supported", e ? e : "?");
        goto done;
    }
    r.accessors = strata_json_get(doc, "accessors");
    r.views = strata_json_get(doc, "bufferViews");
    r.buffers = strata_json_get(doc, "buffers");
    if ((r.accessors && r.accessors->type != STRATA_JSON_ARRAY) || (r.views && r.views->type != STRATA_JSON_ARRAY) ||
        (r.buffers && r.buffers->type != STRATA_JSON_ARRAY)) {
        s = gerr(&r, doc->offset, "accessors, bufferViews and buffers must be arrays");
        goto done;
    }
    const strata_json *mesh = strata_json_at(strata_json_get(doc, "meshes"), 0);
    const strata_json *plist = strata_json_get(mesh, "primitives");
    if (!plist || plist->type != STRATA_JSON_ARRAY || plist->length == 0) {
        s = gerr(&r, mesh ? mesh->offset : doc->offset, "no mesh with primitives");
        goto done;
    }
    prims = strata_calloc(plist->length, sizeof *prims);
    if (!prims) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
    uint64_t total_points = 0, total_corners = 0;
    int all_nrm = 1, any_uv = 0, any_col = 0, any_alpha = 0, mask_comps = 0;
    for (size_t i = 0; i < plist->length; i++) {
        /* each primitive costs a few dozen O(log n) key lookups */
        if (i % 4096 == 0 && (s = strata_check_stop(ctx, path))) goto done;
        const strata_json *pj = &plist->items[i];
        uint64_t mode;
        if (opt_uint(&r, pj, "mode", 6, 4, &mode, "primitive", &s)) goto done;
        if (mode != 4) { strata_warn(ctx, "%s: primitive %zu has mode %llu, not TRIANGLES; skipped", path, i, (unsigned long long)mode); continue; }
        const strata_json *attrs = strata_json_get(pj, "attributes");
        const strata_json *jp = strata_json_get(attrs, "POSITION");
        if (!jp) { s = gerr(&r, pj->offset, "primitive %zu has no POSITION", i); goto done; }
        primitive *p = &prims[nprims];
        if ((s = get_accessor(&r, jp, "POSITION", &p->pos)) || (s = check_format(&r, &p->pos, 1, 0, 0, 3, 3))) goto done;
        const strata_json *jn = strata_json_get(attrs, "NORMAL"), *jt = strata_json_get(attrs, "TEXCOORD_0"),
                          *jc = strata_json_get(attrs, "COLOR_0"), *ji = strata_json_get(pj, "indices"),
                          *jm = strata_json_get(attrs, "COLOR_1");
        p->extras = strata_json_get(pj, "extras");
        const char *filler = strata_json_str(strata_json_get(p->extras, "strata_color_0"));
        if (filler && !strcmp(filler, "filler")) jc = NULL; /* the writer's white COLOR_0 beside a COLOR_1 */
        if (jm) {
            if ((s = get_accessor(&r, jm, "COLOR_1", &p->mask)) || (s = check_format(&r, &p->mask, 1, 1, 0, 3, 4))) goto done;
            if (p->mask.count != p->pos.count) {
                s = gerr(&r, p->mask.json_offset, "COLOR_1 has %zu elements but POSITION has %zu", p->mask.count, p->pos.count);
                goto done;
            }
            p->has_mask = 1;
            if ((int)p->mask.comps > mask_comps) mask_comps = (int)p->mask.comps;
        }
        /* application-specific attributes (spec 3.7.2.1: semantics starting with '_') */
        for (size_t k = 0; attrs && attrs->type == STRATA_JSON_OBJECT && k < attrs->length; k++) {
            const char *sem = attrs->keys[k];
            if (sem[0] != '_' || strata_json_get(attrs, sem) != &attrs->items[k]) continue; /* a repeated key: the first counts */
            const char *name = custom_name(p->extras, sem);
            if (!name || !vector_type(&r, &attrs->items[k])) {
                strata_warn(ctx, "%s: primitive %zu: attribute '%.64s' is not a SCALAR or VECn with a name that fits; skipped", path, i, sem);
                continue;
            }
            char what[80];
            snprintf(what, sizeof what, "%.64s", sem);
            accessor acc;
            if ((s = get_accessor(&r, &attrs->items[k], what, &acc))) goto done;
            if (acc.count != p->pos.count) {
                s = gerr(&r, acc.json_offset, "%s has %zu elements but POSITION has %zu", acc.what, acc.count, p->pos.count);
                goto done;
            }
            int id = -1;
            for (int c = 0; c < ncustom && id < 0; c++)
                if (!strcmp(custom[c].name, name)) id = c;
            if (id >= 0) {
                int taken = 0; /* two semantics of one primitive named alike by strata_names */
                for (size_t e = npc; e-- > 0 && pc[e].prim == nprims && !taken;) taken = pc[e].id == id;
                if (taken) continue;
            }
            if (id < 0) {
                if (ncustom == GLB_MAX_EXTRA) { custom_skipped++; continue; }
                id = ncustom++;
                snprintf(custom[id].name, sizeof custom[id].name, "%s", name);
                custom[id].comps = 0;
                custom[id].data = NULL;
            }
            if ((int)acc.comps > custom[id].comps) custom[id].comps = (int)acc.comps;
            if (npc == cap_pc) {
                size_t cap = cap_pc ? cap_pc * 2 : 8;
                prim_custom *q = strata_realloc(pc, cap * sizeof *q);
                if (!q) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path); goto done; }
                pc = q;
                cap_pc = cap;
            }
            pc[npc].prim = nprims;
            pc[npc].id = id;
            pc[npc].acc = acc;
            npc++;
        }
        if (jn) {
            if ((s = get_accessor(&r, jn, "NORMAL", &p->nrm)) || (s = check_format(&r, &p->nrm, 1, 0, 0, 3, 3))) goto done;
            p->has_nrm = 1;
        }
        if (jt) {
            if ((s = get_accessor(&r, jt, "TEXCOORD_0", &p->uv)) || (s = check_format(&r, &p->uv, 1, 1, 0, 2, 2))) goto done;
            p->has_uv = 1;
        }
        if (jc) {
            if ((s = get_accessor(&r, jc, "COLOR_0", &p->col)) || (s = check_format(&r, &p->col, 1, 1, 0, 3, 4))) goto done;
            p->has_col = 1;
        }
        if (ji) {
            if ((s = get_accessor(&r, ji, "indices", &p->idx)) || (s = check_format(&r, &p->idx, 0, 0, 1, 1, 1))) goto done;
            p->has_idx = 1;
        }
        /* spec 3.7.2.1: all attribute accessors of a primitive have the same count */
        const accessor *others[3] = {p->has_nrm ? &p->nrm : NULL, p->has_uv ? &p->uv : NULL, p->has_col ? &p->col : NULL};
        for (int k = 0; k < 3; k++)
            if (others[k] && others[k]->count != p->pos.count) {
                s = gerr(&r, others[k]->json_offset, "%s has %zu elements but POSITION has %zu", others[k]->what,
                         others[k]->count, p->pos.count);
                goto done;
            }
        size_t ncorner = p->has_idx ? p->idx.count : p->pos.count;
        if (ncorner % 3) {
            s = gerr(&r, p->has_idx ? p->idx.json_offset : p->pos.json_offset,
                     "primitive %zu: %zu indices is not a multiple of 3", i, ncorner);
            goto done;
        }
        total_points += p->pos.count;
        total_corners += ncorner;
        all_nrm &= p->has_nrm;
        any_uv |= p->has_uv;
        any_col |= p->has_col;
        any_alpha |= p->has_col && p->col.comps == 4;
        nprims++;
    }
    if (!nprims) { s = gerr(&r, plist->offset, "the first mesh has no TRIANGLES primitive"); goto done; }
    if (custom_skipped)
        strata_warn(ctx, "%s: more than %d application-specific attributes; %d skipped", path, GLB_MAX_EXTRA, custom_skipped);
    /* Accessors may be shared by primitives; cap the output so a small file
     * cannot expand into a huge mesh by reusing one accessor many times (the
     * masks and application-specific attributes count too: each is a float
     * per component and point, whichever primitives have it). */
    uint64_t floats_per_point = (uint64_t)mask_comps;
    for (int c = 0; c < ncustom; c++) floats_per_point += (uint64_t)custom[c].comps;
    if (total_points > UINT32_MAX || total_corners > UINT32_MAX ||
        total_points * (12 + 4 * floats_per_point) + total_corners * 4 > (uint64_t)len * 8 + (1u << 20)) {
        s = strata_fail(ctx, STRATA_ERR_LIMIT, "%s: primitives reference %llu vertices and %llu indices, too many for a %zu byte file",
                        path, (unsigned long long)total_points, (unsigned long long)total_corners, len);
        goto done;
    }
    size_t np = (size_t)total_points, nc = (size_t)total_corners;
    g = strata_geo_new(STRATA_MESH, np);
    corners = strata_malloc((nc ? nc : 1) * 4);
    if (!g || !corners) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for %zu points", path, np); goto done; }
    float *P = strata_geo_P_write(g);
    size_t base = 0, c = 0;
    for (size_t i = 0; i < nprims; i++) {
        const primitive *p = &prims[i];
        for (size_t v = 0; v < p->pos.count; v++) {
            if (v % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, path))) goto done;
            for (size_t k = 0; k < 3; k++) {
                double x = read_component(&p->pos, v, k);
                if (!isfinite(x)) {
                    s = gerr(&r, (size_t)(p->pos.data + v * p->pos.stride - file), "POSITION %zu is not finite", v);
                    goto done;
                }
                P[3 * (base + v) + k] = (float)x;
            }
        }
        size_t n = p->has_idx ? p->idx.count : p->pos.count;
        for (size_t k = 0; k < n; k++) {
            if (k % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, path))) goto done;
            double x = p->has_idx ? read_component(&p->idx, k, 0) : (double)k;
            if (x >= (double)p->pos.count) {
                s = gerr(&r, (size_t)(p->idx.data + k * p->idx.stride - file), "index %.0f out of range (%zu vertices)", x,
                         p->pos.count);
                goto done;
            }
            corners[c++] = (uint32_t)(base + (size_t)x);
        }
        base += p->pos.count;
    }
    if ((s = strata_geo_set_faces(ctx, g, nc / 3, NULL, corners, nc))) goto done;
    float *N = all_nrm ? strata_geo_add(ctx, g, STRATA_POINT, "N", STRATA_FLOAT, 3) : NULL;
    float *uv = any_uv ? strata_geo_add(ctx, g, STRATA_POINT, "uv", STRATA_FLOAT, 2) : NULL;
    float *cd = any_col ? strata_geo_add(ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3) : NULL;
    float *al = any_alpha ? strata_geo_add(ctx, g, STRATA_POINT, "Alpha", STRATA_FLOAT, 1) : NULL;
    if ((all_nrm && !N) || (any_uv && !uv) || (any_col && !cd) || (any_alpha && !al)) { s = strata_last_status(ctx); goto done; }
    /* COLOR_1 -> "mask", the application-specific attributes, zero-filled
     * where a primitive has none */
    float *mask = mask_comps ? strata_geo_add(ctx, g, STRATA_POINT, "mask", STRATA_FLOAT, mask_comps) : NULL;
    if (mask_comps && !mask) { s = strata_last_status(ctx); goto done; }
    for (int c = 0; c < ncustom; c++)
        if (!(custom[c].data = strata_geo_add(ctx, g, STRATA_POINT, custom[c].name, STRATA_FLOAT, custom[c].comps))) {
            s = strata_last_status(ctx);
            goto done;
        }
    size_t at_pc = 0;
    base = 0;
    for (size_t i = 0; i < nprims; i++) {
        const primitive *p = &prims[i];
        for (; at_pc < npc && pc[at_pc].prim < i; at_pc++) {}
        for (int pass = -1; pass < (int)npc; pass++) {
            const accessor *src;
            float *dst;
            int comps;
            if (pass < 0) {
                if (!p->has_mask) continue;
                src = &p->mask, dst = mask, comps = mask_comps;
            } else {
                size_t e = at_pc + (size_t)pass;
                if (e >= npc || pc[e].prim != i) break;
                src = &pc[e].acc, dst = custom[pc[e].id].data, comps = custom[pc[e].id].comps;
            }
            for (size_t v = 0; v < p->pos.count; v++) {
                if (v % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, path))) goto done;
                for (size_t k = 0; k < src->comps; k++) {
                    double x = read_component(src, v, k);
                    if (!isfinite(x) || fabs(x) > FLT_MAX) {
                        s = gerr(&r, (size_t)(src->data + v * src->stride - file), "%s %zu is not a finite float", src->what, v);
                        goto done;
                    }
                    dst[(size_t)comps * (base + v) + k] = (float)x;
                }
            }
        }
        base += p->pos.count;
    }
    /* channel names from the extras */
    for (size_t i = 0; i < nprims; i++) {
        const primitive *p = &prims[i];
        if (i % 4096 == 0 && (s = strata_check_stop(ctx, path))) goto done;
        if (!p->extras) continue;
        if (p->has_mask && (s = read_labels(ctx, g, p->extras, "COLOR_1", "mask", mask_comps))) goto done;
        const strata_json *masks = strata_json_get(p->extras, "strata_masks");
        for (size_t k = 0; masks && masks->type == STRATA_JSON_OBJECT && k < masks->length; k++) {
            const char *sem = masks->keys[k];
            if (sem[0] != '_') continue;
            const char *name = custom_name(p->extras, sem);
            const strata_attr *a = name ? strata_geo_find(g, STRATA_POINT, name) : NULL;
            if (a && (s = read_labels(ctx, g, p->extras, sem, name, a->components))) goto done;
        }
    }
    base = 0;
    for (size_t i = 0; i < nprims; i++) {
        const primitive *p = &prims[i];
        const accessor *src[3] = {p->has_nrm ? &p->nrm : NULL, p->has_uv ? &p->uv : NULL, p->has_col ? &p->col : NULL};
        float *dst[3] = {N, uv, cd};
        const int comps[3] = {3, 2, 3};
        for (size_t v = 0; v < p->pos.count; v++) {
            if (v % STRATA_IO_POLL == 0 && (s = strata_check_stop(ctx, path))) goto done;
            size_t pt = base + v;
            if (cd) for (int k = 0; k < 3; k++) cd[3 * pt + k] = 1.0f;
            if (al) al[pt] = 1.0f;
            for (int a = 0; a < 3; a++) {
                if (!dst[a] || !src[a]) continue;
                for (int k = 0; k < comps[a]; k++) {
                    double x = read_component(src[a], v, (size_t)k);
                    if (!isfinite(x)) {
                        s = gerr(&r, (size_t)(src[a]->data + v * src[a]->stride - file), "%s %zu is not finite", src[a]->what, v);
                        goto done;
                    }
                    if (a == 1 && k == 1) x = 1.0 - x; /* glTF v runs downwards */
                    dst[a][(size_t)comps[a] * pt + (size_t)k] = (float)x;
                }
                if (a == 2 && al && src[a]->comps == 4) {
                    double x = read_component(src[a], v, 3);
                    if (!isfinite(x)) {
                        s = gerr(&r, (size_t)(src[a]->data + v * src[a]->stride - file), "COLOR_0 %zu is not finite", v);
                        goto done;
                    }
                    al[pt] = (float)x;
                }
            }
        }
        base += p->pos.count;
    }
done:
    strata_free(pc);
    strata_free(corners);
    strata_free(prims);
    strata_json_free(doc);
    strata_free(file);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}
