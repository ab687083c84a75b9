/* The geometry data model: points, faces, corners and typed attributes with
 * copy-on-write buffers (see geo.h). */
#include "geo/geo.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *class_names[] = {"point", "vertex", "face", "detail"};

const char *strata_attr_class_name(strata_attr_class cls) {
    return (unsigned)cls < 4 ? class_names[cls] : "?";
}

int strata_attr_class_parse(const char *s, strata_attr_class *out) {
    for (int i = 0; i < 4; i++)
        if (strcmp(s, class_names[i]) == 0) { *out = (strata_attr_class)i; return 0; }
    return -1;
}

size_t strata_geo_count(const strata_geo *g, strata_attr_class cls) {
    switch (cls) {
    case STRATA_POINT: return g->npoints;
    case STRATA_VERTEX: return g->ncorners;
    case STRATA_FACE: return g->nfaces;
    case STRATA_DETAIL: return 1;
    }
    return 0;
}

strata_geo *strata_geo_new(strata_geo_kind kind, size_t npoints) {
    strata_geo *g = strata_calloc(1, sizeof *g);
    if (!g) return NULL;
    g->refcount = 1;
    g->kind = kind;
    g->npoints = npoints;
    if (!strata_geo_add(NULL, g, STRATA_POINT, "P", STRATA_FLOAT, 3)) {
        strata_geo_release(g);
        return NULL;
    }
    return g;
}

strata_geo *strata_geo_retain(strata_geo *g) {
    if (g) __atomic_add_fetch(&g->refcount, 1, __ATOMIC_RELAXED);
    return g;
}

void strata_geo_release(strata_geo *g) {
    if (!g || __atomic_sub_fetch(&g->refcount, 1, __ATOMIC_ACQ_REL) != 0) return;
    strata_buffer_release(g->face_start);
    strata_buffer_release(g->corner_point);
    for (size_t i = 0; i < g->nattrs; i++) strata_buffer_release(g->attrs[i].data);
    strata_free(g->attrs);
    strata_free(g);
}

strata_geo *strata_geo_clone(const strata_geo *g) {
    strata_geo *c = strata_malloc(sizeof *c);
    if (!c) return NULL;
    *c = *g;
    c->refcount = 1;
    c->attrs = strata_malloc((g->nattrs ? g->nattrs : 1) * sizeof *c->attrs);
    if (!c->attrs) { strata_free(c); return NULL; }
    c->cap_attrs = g->nattrs;
    memcpy(c->attrs, g->attrs, g->nattrs * sizeof *c->attrs);
    for (size_t i = 0; i < g->nattrs; i++) strata_buffer_retain(c->attrs[i].data);
    strata_buffer_retain(c->face_start);
    strata_buffer_retain(c->corner_point);
    return c;
}

static strata_attr *find_mut(strata_geo *g, strata_attr_class cls, const char *name) {
    for (size_t i = 0; i < g->nattrs; i++)
        if (g->attrs[i].cls == cls && strcmp(g->attrs[i].name, name) == 0) return &g->attrs[i];
    return NULL;
}

const strata_attr *strata_geo_find(const strata_geo *g, strata_attr_class cls, const char *name) {
    return find_mut((strata_geo *)g, cls, name);
}

const strata_attr *strata_geo_find_any(const strata_geo *g, const char *name) {
    for (int c = 0; c < 4; c++) {
        const strata_attr *a = strata_geo_find(g, (strata_attr_class)c, name);
        if (a) return a;
    }
    return NULL;
}

static strata_status attr_bytes(strata_context *ctx, const strata_geo *g, strata_attr_class cls,
                                int components, size_t *bytes) {
    size_t n;
    if (strata_mul_overflow(strata_geo_count(g, cls), (size_t)components * 4, &n))
        return strata_fail(ctx, STRATA_ERR_LIMIT, "attribute size overflows");
    *bytes = n;
    return STRATA_OK;
}

static int valid_name(const char *name) {
    size_t n = strlen(name);
    return n > 0 && n < STRATA_ATTR_NAME_MAX;
}

strata_status strata_geo_set_buffer(strata_context *ctx, strata_geo *g, strata_attr_class cls,
                                    const char *name, strata_attr_type type, int components,
                                    strata_buffer *buf) {
    if (!valid_name(name))
        return strata_fail(ctx, STRATA_ERR_INVALID, "attribute name '%s' must have 1 to %d characters",
                           name, STRATA_ATTR_NAME_MAX - 1);
    if (components < 1 || components > 4)
        return strata_fail(ctx, STRATA_ERR_INVALID, "attribute '%s': %d components (1 to 4 allowed)",
                           name, components);
    if ((unsigned)cls > STRATA_DETAIL)
        return strata_fail(ctx, STRATA_ERR_INVALID, "attribute '%s': bad class", name);
    size_t bytes = 0;
    strata_status s = attr_bytes(ctx, g, cls, components, &bytes);
    if (s) return s;
    if (buf->bytes != bytes)
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "attribute '%s': %zu bytes given, %zu needed for %zu %s elements", name,
                           buf->bytes, bytes, strata_geo_count(g, cls), strata_attr_class_name(cls));
    if (strcmp(name, "P") == 0 && (cls != STRATA_POINT || type != STRATA_FLOAT || components != 3))
        return strata_fail(ctx, STRATA_ERR_INVALID, "attribute 'P' must be a float x3 point attribute");
    strata_attr *a = find_mut(g, cls, name);
    if (!a) {
        if (g->nattrs == g->cap_attrs) {
            size_t cap = g->cap_attrs ? g->cap_attrs * 2 : 8;
            strata_attr *p = strata_realloc(g->attrs, cap * sizeof *p);
            if (!p) return strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory adding attribute '%s'", name);
            g->attrs = p;
            g->cap_attrs = cap;
        }
        a = &g->attrs[g->nattrs++];
        memset(a, 0, sizeof *a);
        snprintf(a->name, sizeof a->name, "%s", name);
        a->cls = cls;
    } else {
        strata_buffer_release(a->data);
    }
    a->type = type;
    a->components = components;
    a->data = strata_buffer_retain(buf);
    return STRATA_OK;
}

void *strata_geo_add(strata_context *ctx, strata_geo *g, strata_attr_class cls, const char *name,
                     strata_attr_type type, int components) {
    strata_attr *a = find_mut(g, cls, name);
    if (a && a->type == type && a->components == components) {
        if (strata_buffer_make_unique(&a->data)) {
            strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory copying attribute '%s'", name);
            return NULL;
        }
        return a->data->data;
    }
    size_t bytes = 0;
    if (attr_bytes(ctx, g, cls, components, &bytes)) return NULL;
    strata_buffer *b = strata_buffer_new(bytes);
    if (!b) {
        strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory: attribute '%s' needs %zu bytes", name, bytes);
        return NULL;
    }
    strata_status s = strata_geo_set_buffer(ctx, g, cls, name, type, components, b);
    strata_buffer_release(b);
    if (s) return NULL;
    return find_mut(g, cls, name)->data->data;
}

void *strata_geo_write(strata_geo *g, strata_attr_class cls, const char *name) {
    strata_attr *a = find_mut(g, cls, name);
    if (!a || strata_buffer_make_unique(&a->data)) return NULL;
    return a->data->data;
}

float *strata_geo_P_write(strata_geo *g) { return strata_geo_write(g, STRATA_POINT, "P"); }

int strata_geo_remove(strata_geo *g, strata_attr_class cls, const char *name) {
    strata_attr *a = find_mut(g, cls, name);
    if (!a || strcmp(name, "P") == 0) return -1;
    strata_buffer_release(a->data);
    size_t i = (size_t)(a - g->attrs);
    memmove(&g->attrs[i], &g->attrs[i + 1], (g->nattrs - i - 1) * sizeof *a);
    g->nattrs--;
    return 0;
}

static void drop_class(strata_geo *g, strata_attr_class cls) {
    for (size_t i = g->nattrs; i-- > 0;)
        if (g->attrs[i].cls == cls) strata_geo_remove(g, cls, g->attrs[i].name);
}

strata_status strata_geo_set_faces(strata_context *ctx, strata_geo *g, size_t nfaces,
                                   const uint32_t *face_start, const uint32_t *corner_point,
                                   size_t ncorners) {
    if (g->kind != STRATA_MESH && nfaces)
        return strata_fail(ctx, STRATA_ERR_INVALID, "only meshes have faces");
    if (nfaces > UINT32_MAX / 4 || ncorners > UINT32_MAX)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "%zu faces / %zu corners exceed the 32-bit index limit",
                           nfaces, ncorners);
    if (!face_start && ncorners != nfaces * 3)
        return strata_fail(ctx, STRATA_ERR_INVALID, "triangle faces need 3 corners each");
    for (size_t c = 0; c < ncorners; c++)
        if (corner_point[c] >= g->npoints)
            return strata_fail(ctx, STRATA_ERR_INVALID, "corner %zu refers to point %u of %zu", c,
                               corner_point[c], g->npoints);
    strata_buffer *fs = strata_buffer_new((nfaces + 1) * 4);
    strata_buffer *cp = strata_buffer_new(ncorners * 4);
    if (!fs || !cp) {
        strata_buffer_release(fs);
        strata_buffer_release(cp);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory for %zu faces", nfaces);
    }
    uint32_t *s = fs->data;
    for (size_t f = 0; f <= nfaces; f++) s[f] = face_start ? face_start[f] : (uint32_t)(3 * f);
    if (s[0] != 0 || s[nfaces] != ncorners) goto bad;
    for (size_t f = 0; f < nfaces; f++)
        if (s[f + 1] < s[f] + 3) goto bad;
    if (ncorners) memcpy(cp->data, corner_point, ncorners * 4);
    drop_class(g, STRATA_VERTEX);
    drop_class(g, STRATA_FACE);
    strata_buffer_release(g->face_start);
    strata_buffer_release(g->corner_point);
    g->face_start = fs;
    g->corner_point = cp;
    g->nfaces = nfaces;
    g->ncorners = ncorners;
    return STRATA_OK;
bad:
    strata_buffer_release(fs);
    strata_buffer_release(cp);
    return strata_fail(ctx, STRATA_ERR_INVALID, "face offsets must start at 0, grow by at least 3 and end at %zu",
                       ncorners);
}

strata_status strata_mesh_from_triangles(strata_context *ctx, const float *P, size_t npoints,
                                         const uint32_t *tris, size_t ntris, strata_geo **out) {
    strata_geo *g = strata_geo_new(STRATA_MESH, npoints);
    if (!g) return strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory for %zu points", npoints);
    memcpy(strata_geo_P_write(g), P, npoints * 12);
    strata_status s = strata_geo_set_faces(ctx, g, ntris, NULL, tris, ntris * 3);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

int strata_geo_all_triangles(const strata_geo *g) {
    return g->ncorners == g->nfaces * 3;
}

strata_status strata_geo_triangulate(strata_context *ctx, const strata_geo *g, strata_geo **out) {
    if (strata_geo_all_triangles(g)) {
        *out = strata_geo_clone(g);
        return *out ? STRATA_OK : strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory");
    }
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    size_t ntri = g->ncorners - 2 * g->nfaces;
    uint32_t *tri_corner = strata_malloc(ntri * 3 * 4); /* source corner of each new corner */
    uint32_t *tri_face = strata_malloc(ntri * 4);
    uint32_t *pts = strata_malloc(ntri * 3 * 4);
    strata_geo *r = strata_geo_clone(g);
    strata_status s = STRATA_OK;
    if (!tri_corner || !tri_face || !pts || !r) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory"); goto done; }
    size_t t = 0;
    for (size_t f = 0; f < g->nfaces; f++)
        for (uint32_t k = fs[f] + 1; k + 1 < fs[f + 1]; k++, t++) {
            uint32_t c[3] = {fs[f], k, k + 1};
            for (int j = 0; j < 3; j++) { tri_corner[3 * t + j] = c[j]; pts[3 * t + j] = cp[c[j]]; }
            tri_face[t] = (uint32_t)f;
        }
    /* keep the old vertex/face attributes aside, then remap them */
    strata_geo *old = strata_geo_clone(g);
    if (!old) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory"); goto done; }
    s = strata_geo_set_faces(ctx, r, ntri, NULL, pts, ntri * 3);
    for (size_t i = 0; s == STRATA_OK && i < old->nattrs; i++) {
        const strata_attr *a = &old->attrs[i];
        if (a->cls != STRATA_VERTEX && a->cls != STRATA_FACE) continue;
        unsigned char *dst = strata_geo_add(ctx, r, a->cls, a->name, a->type, a->components);
        if (!dst) { s = STRATA_ERR_NOMEM; break; }
        size_t es = (size_t)a->components * 4, n = a->cls == STRATA_VERTEX ? ntri * 3 : ntri;
        const uint32_t *map = a->cls == STRATA_VERTEX ? tri_corner : tri_face;
        for (size_t e = 0; e < n; e++) memcpy(dst + e * es, (const unsigned char *)a->data->data + map[e] * es, es);
    }
    strata_geo_release(old);
done:
    strata_free(tri_corner);
    strata_free(tri_face);
    strata_free(pts);
    if (s) { strata_geo_release(r); return s; }
    *out = r;
    return STRATA_OK;
}

strata_status strata_geo_compute_normals(strata_context *ctx, strata_geo *g) {
    float *N = strata_geo_add(ctx, g, STRATA_POINT, "N", STRATA_FLOAT, 3);
    if (!N) return strata_last_status(ctx);
    const float *P = strata_geo_P(g);
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    double *acc = strata_calloc(g->npoints ? g->npoints * 3 : 1, sizeof(double));
    if (!acc) return strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory for normals");
    /* Newell's method per face (robust for polygons), area weighted; summed in
     * face order (deterministic). */
    for (size_t f = 0; f < g->nfaces; f++) {
        double n[3] = {0, 0, 0};
        uint32_t b = fs[f], e = fs[f + 1];
        for (uint32_t k = b; k < e; k++) {
            const float *p = P + 3 * cp[k], *q = P + 3 * cp[k + 1 < e ? k + 1 : b];
            n[0] += ((double)p[1] - q[1]) * ((double)p[2] + q[2]);
            n[1] += ((double)p[2] - q[2]) * ((double)p[0] + q[0]);
            n[2] += ((double)p[0] - q[0]) * ((double)p[1] + q[1]);
        }
        for (uint32_t k = b; k < e; k++)
            for (int j = 0; j < 3; j++) acc[3 * cp[k] + j] += n[j];
    }
    for (size_t i = 0; i < g->npoints; i++) {
        double *a = acc + 3 * i, l = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        if (l > 0) for (int j = 0; j < 3; j++) N[3 * i + j] = (float)(a[j] / l);
        else { N[3 * i] = 0; N[3 * i + 1] = 1; N[3 * i + 2] = 0; }
    }
    strata_free(acc);
    return STRATA_OK;
}

void strata_geo_bounds(const strata_geo *g, float mn[3], float mx[3]) {
    const float *P = strata_geo_P(g);
    for (int j = 0; j < 3; j++) { mn[j] = INFINITY; mx[j] = -INFINITY; }
    for (size_t i = 0; i < g->npoints; i++)
        for (int j = 0; j < 3; j++) {
            float v = P[3 * i + j];
            if (v < mn[j]) mn[j] = v;
            if (v > mx[j]) mx[j] = v;
        }
}

int strata_geo_has_nonfinite(const strata_geo *g, int all_attrs) {
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        if (a->type != STRATA_FLOAT) continue;
        if (!all_attrs && !(a->cls == STRATA_POINT && strcmp(a->name, "P") == 0)) continue;
        const float *d = a->data->data;
        size_t n = a->data->bytes / 4;
        for (size_t k = 0; k < n; k++)
            if (!isfinite(d[k])) return 1;
    }
    return 0;
}

static int cmp_u64(const void *x, const void *y) {
    uint64_t p = *(const uint64_t *)x, q = *(const uint64_t *)y;
    return p < q ? -1 : p > q;
}

#define EDGE_POLL 65536u /* faces or points between two stop polls */

/* The edges bucketed by their smaller point (a counting sort), each bucket
 * sorted by the other point: the order a sort of (a, b) gives, in linear
 * time and with a stop poll every EDGE_POLL faces or points. It used to be
 * one qsort of every corner, seconds without a poll on a 6 M-quad mesh
 * (volume.from_mesh checks that a mesh is closed with this). */
strata_status strata_geo_edge_report(strata_context *ctx, const strata_geo *g, strata_edge_report *out) {
    memset(out, 0, sizeof *out);
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    size_t np = g->npoints, n = g->ncorners;
    uint32_t *start = strata_calloc(np + 2, sizeof *start);
    uint64_t *e = strata_malloc((n ? n : 1) * sizeof *e); /* the other point << 1 | direction */
    if (!start || !e) {
        strata_free(start);
        strata_free(e);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory for %zu edges", n);
    }
    strata_status s = STRATA_OK;
    for (int pass = 0; pass < 2 && !s; pass++) {
        for (size_t f = 0; f < g->nfaces; f++) {
            if (f % EDGE_POLL == 0 && (s = strata_check_stop(ctx, "mesh edges"))) break;
            for (uint32_t k = fs[f]; k < fs[f + 1]; k++) {
                uint32_t p = cp[k], q = cp[k + 1 < fs[f + 1] ? k + 1 : fs[f]];
                uint32_t a = p < q ? p : q, b = p < q ? q : p;
                if (pass == 0) start[a + 2]++;
                else e[start[a + 1]++] = (uint64_t)b << 1 | (p < q ? 0u : 1u);
            }
        }
        /* after the prefix sum, start[a + 1] is where bucket a begins; filling
         * moves it to the bucket's end, so start[a] .. start[a + 1] is bucket a */
        if (pass == 0)
            for (size_t a = 0; a < np; a++) start[a + 2] += start[a + 1];
    }
    for (size_t a = 0; a < np && !s; a++) {
        if (a % EDGE_POLL == 0 && (s = strata_check_stop(ctx, "mesh edges"))) break;
        uint64_t *b = e + start[a];
        size_t m = start[a + 1] - start[a];
        if (m > 16) qsort(b, m, sizeof *b, cmp_u64);
        else
            for (size_t i = 1; i < m; i++) { /* a point has a handful of edges */
                uint64_t v = b[i];
                size_t j = i;
                for (; j > 0 && b[j - 1] > v; j--) b[j] = b[j - 1];
                b[j] = v;
            }
        for (size_t i = 0; i < m;) {
            size_t j = i, fwd = 0;
            while (j < m && b[j] >> 1 == b[i] >> 1) { fwd += (b[j] & 1u) == 0; j++; }
            size_t uses = j - i;
            out->edges++;
            if (uses == 1) {
                if (!out->open_edges) { out->first_open[0] = (uint32_t)a; out->first_open[1] = (uint32_t)(b[i] >> 1); }
                out->open_edges++;
            } else if (uses > 2) out->nonmanifold_edges++;
            else if (fwd != 1) out->misoriented_edges++;
            i = j;
        }
    }
    strata_free(start);
    strata_free(e);
    if (s) memset(out, 0, sizeof *out);
    return s;
}

double strata_geo_signed_volume(const strata_geo *g) {
    const float *P = strata_geo_P(g);
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    double v = 0;
    for (size_t f = 0; f < g->nfaces; f++) {
        const float *a = P + 3 * cp[fs[f]];
        for (uint32_t k = fs[f] + 1; k + 1 < fs[f + 1]; k++) {
            const float *b = P + 3 * cp[k], *c = P + 3 * cp[k + 1];
            v += ((double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) -
                  (double)a[1] * ((double)b[0] * c[2] - (double)b[2] * c[0]) +
                  (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0])) / 6.0;
        }
    }
    return v;
}

static int attr_order(const void *x, const void *y) {
    const strata_attr *const *p = x, *const *q = y;
    if ((*p)->cls != (*q)->cls) return (int)(*p)->cls - (int)(*q)->cls;
    return strcmp((*p)->name, (*q)->name);
}

strata_status strata_geo_hash(strata_context *ctx, const strata_geo *g, uint64_t *out) {
    /* Failure is a status, never a sentinel hash: 0 is a possible XXH64
     * value, so a cache keyed on it could not tell "failed" from "equal". */
    if (out) *out = 0;
    if (!g || !out) return strata_fail(ctx, STRATA_ERR_INVALID, "geo.hash: geometry or result missing");
    strata_hasher h;
    strata_hash_init(&h, 0);
    strata_hash_u64(&h, (uint64_t)g->kind);
    strata_hash_u64(&h, (uint64_t)g->closed);
    strata_hash_u64(&h, g->npoints);
    strata_hash_u64(&h, g->nfaces);
    strata_hash_u64(&h, g->ncorners);
    if (g->face_start) strata_hash_update(&h, g->face_start->data, g->face_start->bytes);
    if (g->corner_point) strata_hash_update(&h, g->corner_point->data, g->corner_point->bytes);
    const strata_attr **order = strata_malloc((g->nattrs ? g->nattrs : 1) * sizeof *order);
    if (!order) return strata_fail(ctx, STRATA_ERR_NOMEM, "geo.hash: out of memory sorting %zu attributes", g->nattrs);
    for (size_t i = 0; i < g->nattrs; i++) order[i] = &g->attrs[i];
    qsort(order, g->nattrs, sizeof *order, attr_order);
    for (size_t i = 0; i < g->nattrs; i++) {
        strata_hash_u64(&h, (uint64_t)order[i]->cls);
        strata_hash_str(&h, order[i]->name);
        strata_hash_u64(&h, (uint64_t)order[i]->type * 8 + (uint64_t)order[i]->components);
        strata_hash_update(&h, order[i]->data->data, order[i]->data->bytes);
    }
    strata_free(order);
    *out = strata_hash_final(&h);
    return STRATA_OK;
}

/* Closest point on a triangle (see geo.h). */
static double geo_dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void strata_closest_on_triangle_d(const double p[3], const double a[3], const double b[3], const double c[3],
                                  double out[3]) {
    double ab[3], ac[3], ap[3], bp[3], cp[3];
    for (int k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k]; ac[k] = c[k] - a[k]; ap[k] = p[k] - a[k];
        bp[k] = p[k] - b[k]; cp[k] = p[k] - c[k];
    }
    /* vertex region A */
    double d1 = geo_dot3(ab, ap), d2 = geo_dot3(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) { memcpy(out, a, 3 * sizeof *out); return; }
    /* vertex region B */
    double d3 = geo_dot3(ab, bp), d4 = geo_dot3(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) { memcpy(out, b, 3 * sizeof *out); return; }
    /* edge region AB */
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        double v = d1 / (d1 - d3);
        for (int k = 0; k < 3; k++) out[k] = a[k] + v * ab[k];
        return;
    }
    /* vertex region C */
    double d5 = geo_dot3(ab, cp), d6 = geo_dot3(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) { memcpy(out, c, 3 * sizeof *out); return; }
    /* edge region AC */
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        double w = d2 / (d2 - d6);
        for (int k = 0; k < 3; k++) out[k] = a[k] + w * ac[k];
        return;
    }
    /* edge region BC */
    double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (int k = 0; k < 3; k++) out[k] = b[k] + w * (c[k] - b[k]);
        return;
    }
    /* inside the face: barycentric (u, v, w) from the three region terms */
    double denom = va + vb + vc;
    if (!(denom > 0.0)) { memcpy(out, a, 3 * sizeof *out); return; } /* degenerate: every region test failed */
    double v = vb / denom, w = vc / denom;
    for (int k = 0; k < 3; k++) out[k] = a[k] + ab[k] * v + ac[k] * w;
}

strata_status strata_geo_point_normals(strata_context *ctx, const strata_geo *g, strata_geo **tmp, const float **N) {
    *tmp = NULL;
    const strata_attr *a = strata_geo_find(g, STRATA_POINT, "N");
    if (a && a->type == STRATA_FLOAT && a->components == 3) { *N = a->data->data; return STRATA_OK; }
    strata_geo *c = strata_geo_clone(g);
    if (!c) return strata_fail(ctx, STRATA_ERR_NOMEM, "normals: out of memory");
    strata_status s = strata_geo_compute_normals(ctx, c);
    if (s) { strata_geo_release(c); return s; }
    *tmp = c;
    *N = strata_geo_find(c, STRATA_POINT, "N")->data->data;
    return STRATA_OK;
}
