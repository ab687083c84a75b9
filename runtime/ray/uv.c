/* UVs for the game mesh (see uv.h).
 *
 * Projection looks up each (point, source) pair once: the closest point on
 * the source's surfaces (Embree point queries, ties to the lowest triangle,
 * runtime/ray/scene.h) and the source's uv there by barycentric
 * interpolation; every corner of a face then takes its point's value for the
 * face's source. A source's faces thus get one continuous map, two sources
 * meet at a seam of split corners, and a face of a closed shell whose
 * corners straddle u = 0 / u = 1 is unwrapped by the period, so the wrap is a
 * seam too, never a band of stretched triangles (the report's known issue). */
#include "ray/uv.h"
#include "ray/scene.h"
#include "geo/crop.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SLOTS 4 /* sources per point looked up in the fast path */

/* ---- small helpers ---- */

static void barycentric(const float *p, const float *a, const float *b, const float *c, double w[3]) {
    double v0[3], v1[3], v2[3];
    for (int k = 0; k < 3; k++) {
        v0[k] = (double)b[k] - a[k];
        v1[k] = (double)c[k] - a[k];
        v2[k] = (double)p[k] - a[k];
    }
    double d00 = v0[0] * v0[0] + v0[1] * v0[1] + v0[2] * v0[2];
    double d01 = v0[0] * v1[0] + v0[1] * v1[1] + v0[2] * v1[2];
    double d11 = v1[0] * v1[0] + v1[1] * v1[1] + v1[2] * v1[2];
    double d20 = v2[0] * v0[0] + v2[1] * v0[1] + v2[2] * v0[2];
    double d21 = v2[0] * v1[0] + v2[1] * v1[1] + v2[2] * v1[2];
    double den = d00 * d11 - d01 * d01;
    if (!(fabs(den) > 0)) { w[0] = 1; w[1] = w[2] = 0; return; }
    w[1] = (d11 * d20 - d01 * d21) / den;
    w[2] = (d00 * d21 - d01 * d20) / den;
    w[0] = 1 - w[1] - w[2];
}

/* The uv of corner k (0..2) of triangle t of a triangulated mesh. */
static void corner_uv(const strata_geo *m, const strata_attr *uv, size_t t, int k, double out[2]) {
    const uint32_t *cp = strata_geo_corners(m);
    const float *d = uv->data->data;
    size_t i = uv->cls == STRATA_VERTEX ? 3 * t + (size_t)k : cp[3 * t + (size_t)k];
    out[0] = d[2 * i];
    out[1] = d[2 * i + 1];
}

static const strata_attr *find_uv(const strata_geo *m) {
    const strata_attr *a = strata_geo_find(m, STRATA_VERTEX, "uv");
    if (!a) a = strata_geo_find(m, STRATA_POINT, "uv");
    if (a && (a->type != STRATA_FLOAT || a->components != 2)) return NULL;
    return a;
}

/* Per face: the 0-based source it belongs to, or -1. */
static strata_status face_sources_w(strata_context *ctx, const strata_geo *mesh, const char *const *names, size_t n,
                                    const char *who, int allow_all, int warn_missing, int *out) {
    const strata_attr *g[STRATA_UV_MAX_SOURCES];
    int any = 0;
    for (size_t i = 0; i < n; i++) {
        char attr[STRATA_ATTR_NAME_MAX];
        snprintf(attr, sizeof attr, "group:%s", names[i]);
        const strata_attr *a = strata_geo_find(mesh, STRATA_FACE, attr);
        if (a && a->components != 1) a = NULL;
        g[i] = a;
        any |= a != NULL;
    }
    if (!any && !(allow_all && n == 1)) {
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "%s: the mesh has no face group 'group:%s'%s (mesh:keep_sourced makes one per source)",
                           who, names[0], n > 1 ? " or any other source's" : "");
    }
    if (warn_missing) {
        /* a misspelt source name would otherwise pass in silence */
        /* (a mesh keep_sourced tagged has "source": then a lone source whose
         * group is missing is most likely a misspelling) */
        int other_groups = strata_geo_find(mesh, STRATA_FACE, "source") != NULL;
        for (size_t i = 0; i < n; i++)
            if (!g[i] && (any || other_groups))
                strata_warn(ctx, "%s: the mesh has no face group 'group:%s'%s", who, names[i],
                            any ? ": that source gets no faces" : "; every face is taken as that source's");
    }
    for (size_t f = 0; f < mesh->nfaces; f++) {
        out[f] = -1;
        if (!any) { out[f] = 0; continue; }
        for (size_t i = 0; i < n; i++) {
            if (!g[i]) continue;
            /* an int group (keep_sourced's) or a float one (m:set): nonzero is in */
            int in = g[i]->type == STRATA_INT ? ((const int32_t *)g[i]->data->data)[f] != 0
                                              : ((const float *)g[i]->data->data)[f] != 0.0f;
            if (in) { out[f] = (int)i; break; }
        }
    }
    return STRATA_OK;
}

static strata_status face_sources(strata_context *ctx, const strata_geo *mesh, const char *const *names, size_t n,
                                  const char *who, int allow_all, int *out) {
    return face_sources_w(ctx, mesh, names, n, who, allow_all, 0, out);
}

/* Unwraps a face's corner u values across a period: each corner is moved by
 * whole periods to within half a period of the first. Returns 1 if any moved. */
static int unwrap(float *uv, const uint32_t *corners_of_face, unsigned n, double period) {
    if (!(period > 0)) return 0;
    int moved = 0;
    const double u0 = uv[2 * corners_of_face[0]];
    for (unsigned k = 1; k < n; k++) {
        float *u = &uv[2 * corners_of_face[k]];
        double d = *u - u0, shift = -period * floor(d / period + 0.5);
        if (shift != 0) { *u = (float)(*u + shift); moved = 1; }
    }
    return moved;
}

/* Point -> corner table: start (np + 1, any contents) and list (ncorners),
 * with at (np) as scratch; each point's corners in corner order. */
static void point_corner_table(const strata_geo *g, uint32_t *start, uint32_t *list, uint32_t *at) {
    const uint32_t *cp = strata_geo_corners(g);
    memset(start, 0, (g->npoints + 1) * sizeof *start);
    for (size_t c = 0; c < g->ncorners; c++) start[cp[c] + 1]++;
    for (size_t q = 0; q < g->npoints; q++) start[q + 1] += start[q];
    memcpy(at, start, g->npoints * sizeof *at);
    for (size_t c = 0; c < g->ncorners; c++) list[at[cp[c]]++] = (uint32_t)c;
}

/* ---- charts ---- */

static uint32_t chart_find(uint32_t *parent, uint32_t i) {
    while (parent[i] != i) { parent[i] = parent[parent[i]]; i = parent[i]; }
    return i;
}

/* Chart vertices and charts: at each point, the corners of one source (fsrc
 * per face, NULL: one source) that carry the same uv are one chart vertex
 * (cvert per corner, *nv of them); a chart is a connected set of faces
 * through shared chart vertices (root per chart vertex in *root, the lowest
 * chart vertex of its chart). The caller frees both arrays. */
static strata_status chart_build(strata_context *ctx, const strata_geo *mesh, const int *fsrc, const float *uv0,
                                 uint32_t **cvert_out, size_t *nv_out, uint32_t **root_out) {
    *cvert_out = *root_out = NULL;
    *nv_out = 0;
    const size_t np = mesh->npoints, nc = mesh->ncorners, nf = mesh->nfaces;
    const uint32_t *fs = strata_geo_face_start(mesh);
    uint32_t *pc_start = strata_calloc(np + 1, sizeof *pc_start), *pc = strata_malloc((nc ? nc : 1) * sizeof *pc);
    uint32_t *cface = strata_malloc((nc ? nc : 1) * sizeof *cface), *cvert = strata_malloc((nc ? nc : 1) * sizeof *cvert);
    uint32_t *at = strata_malloc((np ? np : 1) * sizeof *at), *parent = NULL;
    size_t nv = 0;
    strata_status s = STRATA_OK;
    if (!pc_start || !pc || !cface || !cvert || !at) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "uv charts: out of memory for %zu corners", nc);
        goto done;
    }
    for (size_t f = 0; f < nf; f++)
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) cface[c] = (uint32_t)f;
    point_corner_table(mesh, pc_start, pc, at);
    for (size_t q = 0; q < np; q++)
        for (uint32_t k = pc_start[q]; k < pc_start[q + 1]; k++) {
            uint32_t c = pc[k];
            int e = fsrc ? fsrc[cface[c]] : 0;
            uint32_t id = UINT32_MAX;
            for (uint32_t m = pc_start[q]; m < k && id == UINT32_MAX; m++) {
                uint32_t d = pc[m];
                if ((fsrc ? fsrc[cface[d]] : 0) == e && uv0[2 * d] == uv0[2 * c] && uv0[2 * d + 1] == uv0[2 * c + 1])
                    id = cvert[d];
            }
            cvert[c] = id == UINT32_MAX ? (uint32_t)nv++ : id;
        }
    parent = strata_malloc((nv ? nv : 1) * sizeof *parent);
    if (!parent) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "uv charts: out of memory"); goto done; }
    for (size_t i = 0; i < nv; i++) parent[i] = (uint32_t)i;
    for (size_t f = 0; f < nf; f++) {
        uint32_t a = chart_find(parent, cvert[fs[f]]);
        for (uint32_t c = fs[f] + 1; c < fs[f + 1]; c++) {
            uint32_t b = chart_find(parent, cvert[c]);
            if (a != b) { if (a < b) parent[b] = a; else { parent[a] = b; a = b; } }
        }
    }
    for (size_t i = 0; i < nv; i++) parent[i] = chart_find(parent, (uint32_t)i);
done:
    strata_free(pc_start);
    strata_free(pc);
    strata_free(cface);
    strata_free(at);
    if (s) { strata_free(cvert); strata_free(parent); return s; }
    *cvert_out = cvert;
    *nv_out = nv;
    *root_out = parent;
    return STRATA_OK;
}

/* Faces' sources from a mesh's "uv_source:*" details (none: all 0). */
static strata_status uv_face_sources(strata_context *ctx, const strata_geo *mesh, const char *who, int *fsrc) {
    const char *names[STRATA_UV_MAX_SOURCES];
    size_t n = 0;
    for (size_t i = 0; i < mesh->nattrs && n < STRATA_UV_MAX_SOURCES; i++)
        if (mesh->attrs[i].cls == STRATA_DETAIL && strncmp(mesh->attrs[i].name, "uv_source:", 10) == 0)
            names[n++] = mesh->attrs[i].name + 10;
    if (n == 0) {
        for (size_t f = 0; f < mesh->nfaces; f++) fsrc[f] = 0;
        return STRATA_OK;
    }
    return face_sources(ctx, mesh, names, n, who, 1, fsrc);
}

/* ---- projection ---- */

/* One part of a source: a swept shell's sides or its caps (their uv are
 * different maps: u around the profile and v along the path on the sides,
 * the profile plane in metres on the caps), or the whole source. */
typedef struct part_data {
    strata_geo **tri;         /* triangulated faces of this part of each source mesh (NULL: none) */
    const strata_attr **uv;   /* their uv (NULL for top) */
    unsigned *geom_mesh;      /* scene geometry -> index into tri */
    size_t n;                 /* meshes in the scene */
    strata_ray_scene *scene;
    double su;                /* metres per unit of u (shell sides), else 1 */
} part_data;

typedef struct src_data {
    part_data part[2];        /* 0: sides (or everything), 1: caps */
    int nparts;
    double period;            /* uv units; 0: none */
} src_data;

typedef struct project_job {
    const strata_geo *mesh;
    const strata_uv_source *sources;
    src_data *sd;
    const signed char *slot_src;  /* SLOTS per point: 2 * source + part, or -1 */
    float *slot_uv;               /* SLOTS * 2 per point; (0, 0) where a source has no surface */
} project_job;

/* The uv of a source's part at the closest point to p; 0 when it is empty. */
static int lookup(const strata_uv_source *src, const src_data *sd, int part, const float *p, float out[2]) {
    strata_closest_hit h;
    const part_data *pd = &sd->part[part];
    if (!pd->scene || !strata_ray_scene_closest_prim(pd->scene, p, 1e30f, &h)) return 0;
    if (src->mode == STRATA_UV_TOP) {
        out[0] = (float)((double)h.point[0] * src->scale);
        out[1] = (float)(-(double)h.point[2] * src->scale);
        return 1;
    }
    const unsigned mi = pd->geom_mesh[h.geom];
    const strata_geo *m = pd->tri[mi];
    const uint32_t *cp = strata_geo_corners(m);
    const float *P = strata_geo_P(m);
    double w[3], uv[3][2];
    /* the barycentrics of p itself (projected onto the triangle's plane, not
     * clamped to the triangle): past a shell's open end or a sharp edge the
     * nearest triangle's map is extended, where a clamped closest point would
     * send a whole strip of points to one line of uv (zero area, flips) */
    barycentric(p, P + 3 * (size_t)cp[3 * (size_t)h.prim], P + 3 * (size_t)cp[3 * (size_t)h.prim + 1],
                P + 3 * (size_t)cp[3 * (size_t)h.prim + 2], w);
    for (int k = 0; k < 3; k++) corner_uv(m, pd->uv[mi], h.prim, k, uv[k]);
    double u = w[0] * uv[0][0] + w[1] * uv[1][0] + w[2] * uv[2][0];
    double v = w[0] * uv[0][1] + w[1] * uv[1][1] + w[2] * uv[2][1];
    if (src->mode == STRATA_UV_SHELL) {
        u *= (part == 0 ? pd->su : 1.0) * src->scale; /* caps: the profile plane, metres already */
        v *= src->scale;
    }
    out[0] = (float)u;
    out[1] = (float)v;
    return 1;
}

/* Distance from p to a part's surfaces (INFINITY when it has none). */
static float part_distance(const part_data *pd, const float *p) {
    strata_closest_hit h;
    if (!pd->scene || !strata_ray_scene_closest_prim(pd->scene, p, 1e30f, &h)) return INFINITY;
    return h.distance;
}

static strata_status project_range(void *user, size_t begin, size_t end) {
    project_job *j = user;
    const float *P = strata_geo_P(j->mesh);
    for (size_t i = begin; i < end; i++) {
        size_t p = i / SLOTS;
        int e = j->slot_src[i];
        if (e < 0) continue;
        float *uv = j->slot_uv + 2 * i;
        if (!lookup(&j->sources[e / 2], &j->sd[e / 2], e % 2, P + 3 * p, uv)) uv[0] = uv[1] = 0;
    }
    return STRATA_OK;
}

/* Metres per unit of a sweep's u: the area-weighted mean of |dP/du| over the
 * faces, from each triangle's uv -> surface map. The sweep's u runs 0..1
 * around the profile, so this is the profile's length times the path's mean
 * width. */
static void metres_per_u(const strata_geo *tri, const strata_attr *uv, double *sum, double *area) {
    const float *P = strata_geo_P(tri);
    const uint32_t *cp = strata_geo_corners(tri);
    for (size_t t = 0; t < tri->nfaces; t++) {
        double q[3][2];
        for (int k = 0; k < 3; k++) corner_uv(tri, uv, t, k, q[k]);
        double du1 = q[1][0] - q[0][0], dv1 = q[1][1] - q[0][1], du2 = q[2][0] - q[0][0], dv2 = q[2][1] - q[0][1];
        double det = du1 * dv2 - du2 * dv1;
        if (!(fabs(det) > 1e-20)) continue;
        const float *a = P + 3 * (size_t)cp[3 * t], *b = P + 3 * (size_t)cp[3 * t + 1], *c = P + 3 * (size_t)cp[3 * t + 2];
        double e1[3], e2[3], Ju[3], n[3];
        for (int k = 0; k < 3; k++) { e1[k] = (double)b[k] - a[k]; e2[k] = (double)c[k] - a[k]; }
        /* J = [e1 e2] [d1 d2]^-1: its first column is dP/du */
        for (int k = 0; k < 3; k++) Ju[k] = (e1[k] * dv2 - e2[k] * dv1) / det;
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        double A = 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        *sum += A * sqrt(Ju[0] * Ju[0] + Ju[1] * Ju[1] + Ju[2] * Ju[2]);
        *area += A;
    }
}

/* Whether a sweep's profile is closed: some point carries corners with u = 0
 * and with u = 1 (the wrap seam). */
static int wraps(const strata_geo *tri, const strata_attr *uv) {
    if (uv->cls != STRATA_VERTEX) return 0;
    const uint32_t *cp = strata_geo_corners(tri);
    const float *d = uv->data->data;
    unsigned char *seen = strata_calloc(tri->npoints ? tri->npoints : 1, 1);
    if (!seen) return 0;
    int w = 0;
    for (size_t c = 0; c < tri->ncorners; c++)
        if (d[2 * c] == 0.0f) seen[cp[c]] |= 1;
    for (size_t c = 0; c < tri->ncorners && !w; c++)
        if (d[2 * c] == 1.0f && (seen[cp[c]] & 1)) w = 1;
    strata_free(seen);
    return w;
}

static void free_sources(src_data *sd, size_t n) {
    for (size_t e = 0; e < n; e++)
        for (int k = 0; k < 2; k++) {
            part_data *pd = &sd[e].part[k];
            for (size_t i = 0; i < pd->n; i++) strata_geo_release(pd->tri[i]);
            strata_free(pd->tri);
            strata_free((void *)pd->uv);
            strata_free(pd->geom_mesh);
            strata_ray_scene_release(pd->scene);
        }
}

static strata_status prepare_source(strata_context *ctx, const strata_uv_source *src, src_data *sd) {
    memset(sd, 0, sizeof *sd);
    const size_t n = src->nmeshes;
    strata_status s;
    for (int k = 0; k < 2; k++) {
        part_data *pd = &sd->part[k];
        pd->tri = strata_calloc(n ? n : 1, sizeof *pd->tri);
        pd->uv = strata_calloc(n ? n : 1, sizeof *pd->uv);
        pd->geom_mesh = strata_calloc(n ? n : 1, sizeof *pd->geom_mesh);
        pd->su = 1.0;
        if (!pd->tri || !pd->uv || !pd->geom_mesh) return strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:project_uvs: out of memory");
    }
    double su_sum = 0, su_area = 0;
    int closed = 0;
    sd->nparts = 1;
    for (size_t i = 0; i < n; i++) {
        const strata_geo *m = src->meshes[i];
        if (m->kind != STRATA_MESH || m->nfaces == 0)
            return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:project_uvs: source '%s' mesh %zu has no faces", src->name, i + 1);
        strata_geo *tri = NULL;
        if ((s = strata_geo_triangulate(ctx, m, &tri))) return s;
        const strata_attr *uv = NULL;
        if (src->mode != STRATA_UV_TOP) {
            uv = find_uv(tri);
            if (!uv) {
                strata_geo_release(tri);
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "mesh:project_uvs: source '%s' mesh %zu has no float x2 \"uv\" (mode \"%s\" reads it; "
                                   "sweeps make one, or use mode = \"top\")",
                                   src->name, i + 1, src->mode == STRATA_UV_SHELL ? "shell" : "source");
            }
            closed |= wraps(tri, uv);
        }
        /* a shell's caps are a map of their own: split them off */
        const strata_attr *caps = src->mode == STRATA_UV_TOP ? NULL : strata_geo_find(tri, STRATA_FACE, "group:caps");
        size_t ncaps = 0;
        if (caps && caps->type == STRATA_INT && caps->components == 1)
            for (size_t f = 0; f < tri->nfaces; f++) ncaps += ((const int32_t *)caps->data->data)[f] != 0;
        if (ncaps == 0 || ncaps == tri->nfaces) {
            part_data *pd = &sd->part[0];
            pd->geom_mesh[pd->n] = (unsigned)pd->n;
            pd->uv[pd->n] = uv;
            pd->tri[pd->n++] = tri;
        } else {
            unsigned char *keep = strata_malloc(tri->nfaces);
            if (!keep) { strata_geo_release(tri); return strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:project_uvs: out of memory"); }
            for (int k = 0; k < 2; k++) {
                part_data *pd = &sd->part[k];
                for (size_t f = 0; f < tri->nfaces; f++) keep[f] = (((const int32_t *)caps->data->data)[f] != 0) == k;
                strata_geo *sub = NULL;
                if ((s = strata_mesh_keep_faces(ctx, tri, keep, "mesh:project_uvs", &sub))) {
                    strata_free(keep);
                    strata_geo_release(tri);
                    return s;
                }
                pd->geom_mesh[pd->n] = (unsigned)pd->n;
                pd->uv[pd->n] = find_uv(sub);
                pd->tri[pd->n++] = sub;
            }
            sd->nparts = 2;
            strata_free(keep);
            strata_geo_release(tri);
        }
    }
    if (src->mode == STRATA_UV_SHELL) {
        for (size_t i = 0; i < sd->part[0].n; i++) metres_per_u(sd->part[0].tri[i], sd->part[0].uv[i], &su_sum, &su_area);
        sd->part[0].su = su_area > 0 ? su_sum / su_area : 1.0;
    }
    if (src->mode == STRATA_UV_SHELL && closed) sd->period = sd->part[0].su * src->scale;
    else if (src->mode == STRATA_UV_SOURCE && closed) sd->period = 1.0;
    for (int k = 0; k < 2; k++) {
        part_data *pd = &sd->part[k];
        if (pd->n && (s = strata_ray_scene_new(ctx, (const strata_geo *const *)pd->tri, pd->n, "mesh:project_uvs", &pd->scene)))
            return s;
    }
    return STRATA_OK;
}

/* Counts points whose corners carry more than one uv. */
static size_t count_seam_points(const strata_geo *g, const float *uv) {
    const uint32_t *cp = strata_geo_corners(g);
    float *first = strata_malloc((g->npoints ? g->npoints : 1) * 2 * sizeof *first);
    unsigned char *st = strata_calloc(g->npoints ? g->npoints : 1, 1);
    size_t n = 0;
    if (first && st)
        for (size_t c = 0; c < g->ncorners; c++) {
            uint32_t p = cp[c];
            if (!st[p]) { st[p] = 1; first[2 * p] = uv[2 * c]; first[2 * p + 1] = uv[2 * c + 1]; }
            else if (st[p] == 1 && (first[2 * p] != uv[2 * c] || first[2 * p + 1] != uv[2 * c + 1])) { st[p] = 2; n++; }
        }
    strata_free(first);
    strata_free(st);
    return n;
}

strata_status strata_project_uvs(strata_context *ctx, const strata_geo *mesh, const strata_uv_source *sources,
                                 size_t nsources, strata_geo **out, strata_uv_report *report) {
    *out = NULL;
    if (report) memset(report, 0, sizeof *report);
    if (mesh->kind != STRATA_MESH || mesh->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:project_uvs: needs a mesh with faces");
    if (nsources == 0 || nsources > STRATA_UV_MAX_SOURCES)
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:project_uvs: give 1 to %d sources", STRATA_UV_MAX_SOURCES);
    const size_t np = mesh->npoints, nf = mesh->nfaces;
    strata_status s = STRATA_OK;
    double bytes = (double)np * SLOTS * 13 + (double)nf * 4 + (double)mesh->ncorners * 8;
    if ((s = strata_check_memory(ctx, "mesh:project_uvs", bytes, NULL))) return s;
    src_data sd[STRATA_UV_MAX_SOURCES];
    memset(sd, 0, sizeof sd);
    const char *names[STRATA_UV_MAX_SOURCES];
    for (size_t e = 0; e < nsources; e++) names[e] = sources[e].name;
    int *fsrc = strata_malloc(nf * sizeof *fsrc);
    unsigned char *fpart = strata_calloc(nf, 1);
    signed char *slot_src = strata_malloc(np * SLOTS);
    float *slot_uv = strata_malloc(np * SLOTS * 2 * sizeof *slot_uv);
    strata_geo *g = NULL;
    size_t prepared = 0;
    if (!fsrc || !fpart || !slot_src || !slot_uv) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:project_uvs: out of memory for %zu points", np);
        goto done;
    }
    if ((s = face_sources_w(ctx, mesh, names, nsources, "mesh:project_uvs", 1, 1, fsrc))) goto done;
    for (size_t e = 0; e < nsources; e++) {
        prepared = e + 1;
        if ((s = prepare_source(ctx, &sources[e], &sd[e]))) goto done;
    }
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    const float *P = strata_geo_P(mesh);
    /* a face of a capped shell belongs to the part (sides or caps) nearer its centre */
    for (size_t f = 0; f < nf; f++) {
        int e = fsrc[f];
        if (e < 0 || sd[e].nparts < 2) continue;
        if ((f & 0xfff) == 0xfff && (s = strata_check_stop(ctx, "mesh:project_uvs"))) goto done;
        float c[3] = {0, 0, 0};
        for (uint32_t k = fs[f]; k < fs[f + 1]; k++)
            for (int q = 0; q < 3; q++) c[q] += P[3 * (size_t)cp[k] + q];
        for (int q = 0; q < 3; q++) c[q] /= (float)(fs[f + 1] - fs[f]);
        fpart[f] = part_distance(&sd[e].part[1], c) < part_distance(&sd[e].part[0], c);
    }
    memset(slot_src, -1, np * SLOTS);
    size_t overflow = 0;
    for (size_t f = 0; f < nf; f++) {
        int e = fsrc[f] < 0 ? -1 : 2 * fsrc[f] + fpart[f];
        if (e < 0) continue;
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            signed char *sl = slot_src + (size_t)cp[c] * SLOTS;
            int k = 0;
            while (k < SLOTS && sl[k] >= 0 && sl[k] != e) k++;
            if (k == SLOTS) overflow++;
            else sl[k] = (signed char)e;
        }
    }
    project_job job = {mesh, sources, sd, slot_src, slot_uv};
    if ((s = strata_parallel_for(ctx, np * SLOTS, 4096, project_range, &job))) {
        if (s == STRATA_ERR_INTERRUPTED) s = strata_check_stop(ctx, "mesh:project_uvs");
        goto done;
    }
    g = strata_geo_clone(mesh);
    float *uv = g ? strata_geo_add(ctx, g, STRATA_VERTEX, "uv", STRATA_FLOAT, 2) : NULL;
    if (!uv) { s = g ? strata_last_status(ctx) : strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:project_uvs: out of memory"); goto done; }
    strata_geo_remove(g, STRATA_POINT, "uv"); /* the corners' uv replace a point uv */
    size_t wrapped = 0, unassigned = 0;
    for (size_t f = 0; f < nf; f++) {
        int e = fsrc[f];
        if (e < 0) {
            /* a face no source owns: world (x, -z) in metres */
            for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
                uv[2 * c] = P[3 * (size_t)cp[c]];
                uv[2 * c + 1] = -P[3 * (size_t)cp[c] + 2];
            }
            unassigned++;
            continue;
        }
        if (report) report->faces[e]++;
        const int key = 2 * e + fpart[f];
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            const size_t p = cp[c];
            const signed char *sl = slot_src + p * SLOTS;
            int k = 0;
            while (k < SLOTS && sl[k] != key) k++;
            if (k < SLOTS) {
                uv[2 * c] = slot_uv[2 * (p * SLOTS + (size_t)k)];
                uv[2 * c + 1] = slot_uv[2 * (p * SLOTS + (size_t)k) + 1];
            } else {
                float t[2] = {0, 0};
                lookup(&sources[e], &sd[e], fpart[f], P + 3 * p, t); /* a miss leaves (0, 0) */
                uv[2 * c] = t[0];
                uv[2 * c + 1] = t[1];
            }
        }
        uint32_t idx[64];
        unsigned n = fs[f + 1] - fs[f];
        if (n <= 64 && sd[e].period > 0 && fpart[f] == 0) {
            for (unsigned k = 0; k < n; k++) idx[k] = fs[f] + k;
            wrapped += (size_t)unwrap(uv, idx, n, sd[e].period);
        }
    }
    for (size_t e = 0; e < nsources; e++) {
        char attr[STRATA_ATTR_NAME_MAX];
        snprintf(attr, sizeof attr, "uv_source:%s", sources[e].name);
        float *d = strata_geo_add(ctx, g, STRATA_DETAIL, attr, STRATA_FLOAT, 1);
        if (!d) { s = strata_last_status(ctx); goto done; }
        d[0] = (float)sd[e].period;
    }
    if (report) {
        report->unassigned = unassigned;
        report->wrapped = wrapped;
        report->seam_points = count_seam_points(g, uv);
    }
done:
    free_sources(sd, prepared);
    strata_free(fsrc);
    strata_free(fpart);
    strata_free(slot_src);
    strata_free(slot_uv);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

/* ---- smoothing ---- */

typedef struct smooth_job {
    const uint32_t *pc_start, *pc;   /* point -> its corners */
    const uint32_t *next, *prev;     /* corner -> the next / previous corner of its face */
    const float *w_next, *w_prev;    /* mean-value weights of those two neighbours, seen from the corner */
    const unsigned char *movable;
    const float *uv_in;
    float *point_out;                /* 2 per point */
    float strength;
} smooth_job;

static strata_status smooth_range(void *user, size_t begin, size_t end) {
    smooth_job *j = user;
    for (size_t p = begin; p < end; p++) {
        if (!j->movable[p]) continue;
        double su = 0, sv = 0, sw = 0;
        for (uint32_t k = j->pc_start[p]; k < j->pc_start[p + 1]; k++) {
            uint32_t c = j->pc[k];
            su += j->w_next[c] * j->uv_in[2 * j->next[c]] + j->w_prev[c] * j->uv_in[2 * j->prev[c]];
            sv += j->w_next[c] * j->uv_in[2 * j->next[c] + 1] + j->w_prev[c] * j->uv_in[2 * j->prev[c] + 1];
            sw += j->w_next[c] + j->w_prev[c];
        }
        uint32_t c0 = j->pc[j->pc_start[p]];
        double u = j->uv_in[2 * c0], v = j->uv_in[2 * c0 + 1];
        if (sw > 0) {
            u += j->strength * (su / sw - u);
            v += j->strength * (sv / sw - v);
        }
        j->point_out[2 * p] = (float)u;
        j->point_out[2 * p + 1] = (float)v;
    }
    return STRATA_OK;
}

strata_status strata_smooth_uvs(strata_context *ctx, const strata_geo *mesh, int iterations, float strength,
                                strata_geo **out) {
    *out = NULL;
    if (mesh->kind != STRATA_MESH || mesh->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:smooth_uvs: needs a mesh with faces");
    const strata_attr *uva = strata_geo_find(mesh, STRATA_VERTEX, "uv");
    if (!uva || uva->type != STRATA_FLOAT || uva->components != 2)
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "mesh:smooth_uvs: needs a vertex (corner) float x2 \"uv\" (from mesh:project_uvs)");
    if (iterations < 0 || !(strength >= 0 && strength <= 1))
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:smooth_uvs: iterations >= 0 and strength in [0, 1]");
    const size_t np = mesh->npoints, nc = mesh->ncorners, nf = mesh->nfaces;
    strata_status s = STRATA_OK;
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    const float *P = strata_geo_P(mesh);
    uint32_t *pc_start = strata_calloc(np + 1, sizeof *pc_start), *pc = strata_malloc((nc ? nc : 1) * sizeof *pc);
    uint32_t *next = strata_malloc((nc ? nc : 1) * sizeof *next), *prev = strata_malloc((nc ? nc : 1) * sizeof *prev);
    float *w_next = strata_malloc((nc ? nc : 1) * sizeof *w_next), *w_prev = strata_malloc((nc ? nc : 1) * sizeof *w_prev);
    unsigned char *movable = strata_malloc(np ? np : 1);
    float *point_uv = strata_malloc((np ? np : 1) * 2 * sizeof *point_uv);
    int *fsrc = strata_malloc(nf * sizeof *fsrc);
    strata_geo *g = NULL;
    if (!pc_start || !pc || !next || !prev || !w_next || !w_prev || !movable || !point_uv || !fsrc) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:smooth_uvs: out of memory for %zu corners", nc);
        goto done;
    }
    /* faces' sources, from the projection's "uv_source:*" details (none: all one) */
    if ((s = uv_face_sources(ctx, mesh, "mesh:smooth_uvs", fsrc))) goto done;
    {
        uint32_t *at = strata_malloc((np ? np : 1) * sizeof *at);
        if (!at) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:smooth_uvs: out of memory"); goto done; }
        point_corner_table(mesh, pc_start, pc, at);
        strata_free(at);
    }
    /* corner neighbours and Floater's mean value weights: tan(alpha / 2) / |p - q|
     * for each of the corner's two edges, alpha the face's angle at p */
    for (size_t f = 0; f < nf; f++) {
        const uint32_t b = fs[f], e = fs[f + 1];
        for (uint32_t c = b; c < e; c++) {
            uint32_t cn = c + 1 < e ? c + 1 : b, cq = c > b ? c - 1 : e - 1;
            next[c] = cn;
            prev[c] = cq;
            const float *p = P + 3 * (size_t)cp[c], *a = P + 3 * (size_t)cp[cn], *q = P + 3 * (size_t)cp[cq];
            double u[3], v[3];
            for (int k = 0; k < 3; k++) { u[k] = (double)a[k] - p[k]; v[k] = (double)q[k] - p[k]; }
            double lu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]), lv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            double cosa = lu > 0 && lv > 0 ? (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (lu * lv) : 1;
            if (cosa > 1) cosa = 1;
            if (cosa < -1) cosa = -1;
            double t = tan(0.5 * acos(cosa));
            w_next[c] = lu > 0 ? (float)(t / lu) : 0;
            w_prev[c] = lv > 0 ? (float)(t / lv) : 0;
        }
    }
    /* free points: every corner the same uv, every face the same source, and
     * no open edge at the point (an edge used once: its next corner's point
     * appears as a prev neighbour in no other corner of the point) */
    const float *uv0 = uva->data->data;
    for (size_t p = 0; p < np; p++) {
        movable[p] = pc_start[p + 1] > pc_start[p];
        uint32_t c0 = movable[p] ? pc[pc_start[p]] : 0;
        for (uint32_t k = pc_start[p]; k < pc_start[p + 1] && movable[p]; k++) {
            uint32_t c = pc[k];
            if (uv0[2 * c] != uv0[2 * c0] || uv0[2 * c + 1] != uv0[2 * c0 + 1]) movable[p] = 0;
            /* edge (p, next): closed when some corner of p has it as prev */
            uint32_t qn = cp[next[c]];
            int closed = 0;
            for (uint32_t m = pc_start[p]; m < pc_start[p + 1] && !closed; m++) closed = cp[prev[pc[m]]] == qn;
            if (!closed) movable[p] = 0;
        }
    }
    /* faces of different sources around a point: a source border stays */
    {
        int *psrc = strata_malloc((np ? np : 1) * sizeof *psrc);
        if (!psrc) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:smooth_uvs: out of memory"); goto done; }
        for (size_t p = 0; p < np; p++) psrc[p] = -2;
        for (size_t f = 0; f < nf; f++)
            for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
                int *ps = &psrc[cp[c]];
                if (*ps == -2) *ps = fsrc[f];
                else if (*ps != fsrc[f]) movable[cp[c]] = 0;
            }
        strata_free(psrc);
    }
    g = strata_geo_clone(mesh);
    float *uv = g ? strata_geo_write(g, STRATA_VERTEX, "uv") : NULL;
    if (!uv) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:smooth_uvs: out of memory"); goto done; }
    smooth_job job = {pc_start, pc, next, prev, w_next, w_prev, movable, uv, point_uv, strength};
    for (int it = 0; it < iterations; it++) {
        if ((s = strata_check_stop(ctx, "mesh:smooth_uvs"))) goto done;
        if ((s = strata_parallel_for(ctx, np, 4096, smooth_range, &job))) {
            if (s == STRATA_ERR_INTERRUPTED) s = strata_check_stop(ctx, "mesh:smooth_uvs");
            goto done;
        }
        for (size_t p = 0; p < np; p++)
            if (movable[p])
                for (uint32_t k = pc_start[p]; k < pc_start[p + 1]; k++) {
                    uv[2 * pc[k]] = point_uv[2 * p];
                    uv[2 * pc[k] + 1] = point_uv[2 * p + 1];
                }
    }
done:
    strata_free(pc_start);
    strata_free(pc);
    strata_free(next);
    strata_free(prev);
    strata_free(w_next);
    strata_free(w_prev);
    strata_free(movable);
    strata_free(point_uv);
    strata_free(fsrc);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

/* ---- transfer ---- */

typedef struct transfer_src {
    strata_geo *sub;              /* hi's faces of this source, triangulated, with their uv */
    const strata_attr *uv;
    strata_ray_scene *scene;
} transfer_src;

typedef struct transfer_job {
    const strata_geo *lo;
    transfer_src *ts;
    const int *lsrc;              /* per lo face: source or -1 */
    const uint32_t *cface;        /* per lo corner: its face */
    float *uv, *dist;             /* per lo corner */
    /* hi's points sorted by position, for corners that sit exactly on one */
    const strata_geo *hi;
    const uint32_t *sorted;       /* hi point indices by (x, y, z) */
    const uint32_t *pc_start, *pc; /* hi point -> its corners */
    const uint32_t *hcface;       /* hi corner -> its face */
    const int *hsrc_face;         /* hi face -> source */
    const float *hcentre;         /* hi face centres, 3 per face */
    const float *hnormal;         /* hi face unit normals, 3 per face */
    const float *huv;             /* hi corner uv (vertex class), or NULL */
    const float *lo_uv;           /* lo's own vertex uv, or NULL */
    int fallback;                 /* 0: exact matches only (others marked in need); 1: the marked ones */
    unsigned char *need;          /* per lo corner: 1 when it needs the closest-point lookup */
} transfer_job;

/* Whether the uv a lo corner carries is one of the dense corners' at that
 * point (same source): then it came from hi (a reduction carries each
 * corner's uv, on its own side of every seam) and is kept as it is. */
static int carries_dense_uv(const transfer_job *j, uint32_t hp, int e, const float *uv) {
    for (uint32_t k = j->pc_start[hp]; k < j->pc_start[hp + 1]; k++) {
        uint32_t c = j->pc[k];
        if (j->hsrc_face[j->hcface[c]] == e && j->huv[2 * c] == uv[0] && j->huv[2 * c + 1] == uv[1]) return 1;
    }
    return 0;
}

static int pos_cmp(const float *a, const float *b) {
    for (int k = 0; k < 3; k++)
        if (a[k] != b[k]) return a[k] < b[k] ? -1 : 1;
    return 0;
}

/* The hi point at exactly p, or UINT32_MAX. */
static uint32_t find_point(const transfer_job *j, const float *p) {
    const float *P = strata_geo_P(j->hi);
    size_t lo = 0, hi = j->hi->npoints;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (pos_cmp(P + 3 * (size_t)j->sorted[mid], p) < 0) lo = mid + 1;
        else hi = mid;
    }
    return lo < j->hi->npoints && pos_cmp(P + 3 * (size_t)j->sorted[lo], p) == 0 ? j->sorted[lo] : UINT32_MAX;
}

/* A corner on a dense point: the uv of that point's dense corner (of the same
 * source) whose face lies most in the direction of the lo face, so a face
 * beside a seam or a shell's wrap reads its own side, even where the reduced
 * face lies off the dense surface. 0 when no such corner exists. */
static int exact_lookup(const transfer_job *j, uint32_t hp, int e, const float *p, const float *centre,
                        const double *nlo, float uv[2]) {
    double d[3] = {(double)centre[0] - p[0], (double)centre[1] - p[1], (double)centre[2] - p[2]};
    double dl = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    int found = 0;
    double best = -INFINITY;
    for (uint32_t k = j->pc_start[hp]; k < j->pc_start[hp + 1]; k++) {
        uint32_t c = j->pc[k], f = j->hcface[c];
        if (j->hsrc_face[f] != e) continue;
        const float *hc = j->hcentre + 3 * (size_t)f, *hn = j->hnormal + 3 * (size_t)f;
        double q[3] = {(double)hc[0] - p[0], (double)hc[1] - p[1], (double)hc[2] - p[2]};
        double ql = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        /* the side of a crease (a cap against a shell's side) shows in the
         * normals, the side of a smooth seam (a tube's wrap) in the direction */
        double score = (dl > 0 && ql > 0 ? (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / (dl * ql) : 0) +
                       2.0 * (nlo[0] * hn[0] + nlo[1] * hn[1] + nlo[2] * hn[2]);
        if (!found || score > best) {
            best = score;
            uv[0] = j->huv[2 * c];
            uv[1] = j->huv[2 * c + 1];
            found = 1;
        }
    }
    return found;
}

/* Unit normal of face f of g (Newell's method over its corners). */
static void face_normal(const strata_geo *g, size_t f, double n[3]) {
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    const float *P = strata_geo_P(g);
    n[0] = n[1] = n[2] = 0;
    for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
        const float *a = P + 3 * (size_t)cp[c], *b = P + 3 * (size_t)cp[c + 1 < fs[f + 1] ? c + 1 : fs[f]];
        n[0] += ((double)a[1] - b[1]) * ((double)a[2] + b[2]);
        n[1] += ((double)a[2] - b[2]) * ((double)a[0] + b[0]);
        n[2] += ((double)a[0] - b[0]) * ((double)a[1] + b[1]);
    }
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (l > 0) for (int k = 0; k < 3; k++) n[k] /= l;
}

/* The dense triangle nearest to a point just inside the lo face from the
 * corner (so a corner on a seam or a shell's wrap reads the side its face
 * lies on), evaluated at the corner: for corners that are not dense points. */
static int transfer_lookup(const transfer_src *t, const float *p, const float *inside, float uv[2], float *dist) {
    strata_closest_hit h;
    if (!t->scene || !strata_ray_scene_closest_prim(t->scene, inside, 1e30f, &h)) return 0;
    const uint32_t *cp = strata_geo_corners(t->sub);
    const float *P = strata_geo_P(t->sub);
    const float *v[3] = {P + 3 * (size_t)cp[3 * (size_t)h.prim], P + 3 * (size_t)cp[3 * (size_t)h.prim + 1],
                         P + 3 * (size_t)cp[3 * (size_t)h.prim + 2]};
    double w[3], q[3][2];
    for (int k = 0; k < 3; k++) corner_uv(t->sub, t->uv, h.prim, k, q[k]);
    barycentric(p, v[0], v[1], v[2], w);
    uv[0] = (float)(w[0] * q[0][0] + w[1] * q[1][0] + w[2] * q[2][0]);
    uv[1] = (float)(w[0] * q[0][1] + w[1] * q[1][1] + w[2] * q[2][1]);
    float c[3];
    strata_closest_point_on_triangle(p, v[0], v[1], v[2], c);
    *dist = sqrtf((c[0] - p[0]) * (c[0] - p[0]) + (c[1] - p[1]) * (c[1] - p[1]) + (c[2] - p[2]) * (c[2] - p[2]));
    return 1;
}

/* How far into its face a corner's lookup point moves, as a fraction of the
 * way to the face's centre. */
#define TRANSFER_INSIDE 0.01f

static strata_status transfer_range(void *user, size_t begin, size_t end) {
    transfer_job *j = user;
    const float *P = strata_geo_P(j->lo);
    const uint32_t *fs = strata_geo_face_start(j->lo), *cp = strata_geo_corners(j->lo);
    for (size_t c = begin; c < end; c++) {
        if (j->fallback && !j->need[c]) continue;
        const uint32_t f = j->cface[c];
        const int e = j->lsrc[f];
        const float *p = P + 3 * (size_t)cp[c];
        if (e < 0) { /* in no source: world (x, -z) */
            j->uv[2 * c] = p[0];
            j->uv[2 * c + 1] = -p[2];
            j->dist[c] = 0;
            continue;
        }
        float centre[3] = {0, 0, 0}, inside[3];
        for (uint32_t k = fs[f]; k < fs[f + 1]; k++)
            for (int q = 0; q < 3; q++) centre[q] += P[3 * (size_t)cp[k] + q];
        for (int q = 0; q < 3; q++) {
            centre[q] /= (float)(fs[f + 1] - fs[f]);
            inside[q] = p[q] + TRANSFER_INSIDE * (centre[q] - p[q]);
        }
        if (j->huv && !j->fallback) {
            uint32_t hp = find_point(j, p);
            if (hp != UINT32_MAX && j->lo_uv && carries_dense_uv(j, hp, e, j->lo_uv + 2 * c)) {
                j->uv[2 * c] = j->lo_uv[2 * c];
                j->uv[2 * c + 1] = j->lo_uv[2 * c + 1];
                j->dist[c] = 0;
                continue;
            }
            double nlo[3];
            face_normal(j->lo, f, nlo);
            if (hp != UINT32_MAX && exact_lookup(j, hp, e, p, centre, nlo, j->uv + 2 * c)) {
                j->dist[c] = 0;
                continue;
            }
        }
        if (!j->fallback) { j->need[c] = 1; continue; }
        if (!transfer_lookup(&j->ts[e], p, inside, j->uv + 2 * c, j->dist + c)) {
            j->uv[2 * c] = j->uv[2 * c + 1] = 0;
            j->dist[c] = INFINITY;
        }
    }
    return STRATA_OK;
}

/* A point's position with its index, sorted by position then index (qsort
 * takes no user pointer, so the key carries the position). */
typedef struct point_key { float p[3]; uint32_t i; } point_key;
static int cmp_point_key(const void *x, const void *y) {
    const point_key *a = x, *b = y;
    int c = pos_cmp(a->p, b->p);
    return c ? c : (a->i < b->i ? -1 : a->i > b->i);
}

strata_status strata_transfer_uvs(strata_context *ctx, const strata_geo *lo, const strata_geo *hi, strata_geo **out,
                                  strata_uv_transfer_report *report) {
    *out = NULL;
    if (report) memset(report, 0, sizeof *report);
    if (lo->kind != STRATA_MESH || lo->nfaces == 0 || hi->kind != STRATA_MESH || hi->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:transfer_uvs: needs two meshes with faces");
    if (!find_uv(hi))
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:transfer_uvs: the dense mesh has no float x2 \"uv\"");
    const char *names[STRATA_UV_MAX_SOURCES];
    size_t n = 0;
    for (size_t i = 0; i < hi->nattrs && n < STRATA_UV_MAX_SOURCES; i++) {
        const strata_attr *a = &hi->attrs[i];
        if (a->cls == STRATA_DETAIL && strncmp(a->name, "uv_source:", 10) == 0) names[n++] = a->name + 10;
    }
    const int one = n == 0;
    if (one) { names[0] = "(all)"; n = 1; }
    const size_t nf = lo->nfaces, nc = lo->ncorners;
    strata_status s = STRATA_OK;
    transfer_src ts[STRATA_UV_MAX_SOURCES];
    memset(ts, 0, sizeof ts);
    int *lsrc = strata_malloc(nf * sizeof *lsrc), *hsrc = NULL;
    uint32_t *cface = strata_malloc(nc * sizeof *cface);
    float *cuv = strata_malloc(nc * 2 * sizeof *cuv), *cdist = strata_malloc(nc * sizeof *cdist);
    unsigned char *keep = NULL;
    strata_geo *g = NULL, *tri_hi = NULL;
    uint32_t *sorted = NULL, *hpc_start = NULL, *hpc = NULL, *hcface = NULL;
    int *hfsrc = NULL;
    float *hcentre = NULL, *hnormal = NULL;
    unsigned char *need = NULL;
    if (!lsrc || !cface || !cuv || !cdist) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:transfer_uvs: out of memory for %zu corners", nc);
        goto done;
    }
    if ((s = strata_geo_triangulate(ctx, hi, &tri_hi))) goto done;
    hsrc = strata_malloc((tri_hi->nfaces ? tri_hi->nfaces : 1) * sizeof *hsrc);
    keep = strata_malloc(tri_hi->nfaces ? tri_hi->nfaces : 1);
    if (!hsrc || !keep) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:transfer_uvs: out of memory"); goto done; }
    if (one) {
        for (size_t f = 0; f < nf; f++) lsrc[f] = 0;
        for (size_t f = 0; f < tri_hi->nfaces; f++) hsrc[f] = 0;
    } else {
        if ((s = face_sources(ctx, lo, names, n, "mesh:transfer_uvs (reduced mesh)", 1, lsrc))) goto done;
        if ((s = face_sources(ctx, tri_hi, names, n, "mesh:transfer_uvs (dense mesh)", 1, hsrc))) goto done;
    }
    const uint32_t *fs = strata_geo_face_start(lo);
    for (size_t f = 0; f < nf; f++)
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) cface[c] = (uint32_t)f;
    transfer_job job = {lo, ts, lsrc, cface, cuv, cdist, hi, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL, 0, NULL};
    const strata_attr *lv = strata_geo_find(lo, STRATA_VERTEX, "uv");
    if (lv && lv->type == STRATA_FLOAT && lv->components == 2) job.lo_uv = lv->data->data;
    /* exact matches on hi's points (a reduced mesh keeps its points): hi's
     * points sorted by position, point -> corners, face centres */
    const strata_attr *hv = strata_geo_find(hi, STRATA_VERTEX, "uv");
    if (hv && hv->type == STRATA_FLOAT && hv->components == 2) {
        const size_t hnp = hi->npoints, hnc = hi->ncorners, hnf = hi->nfaces;
        sorted = strata_malloc((hnp ? hnp : 1) * sizeof *sorted);
        hpc_start = strata_calloc(hnp + 1, sizeof *hpc_start);
        hpc = strata_malloc((hnc ? hnc : 1) * sizeof *hpc);
        hcface = strata_malloc((hnc ? hnc : 1) * sizeof *hcface);
        hfsrc = strata_malloc((hnf ? hnf : 1) * sizeof *hfsrc);
        hcentre = strata_malloc((hnf ? hnf : 1) * 3 * sizeof *hcentre);
        hnormal = strata_malloc((hnf ? hnf : 1) * 3 * sizeof *hnormal);
        uint32_t *at = strata_malloc((hnp ? hnp : 1) * sizeof *at);
        if (!sorted || !hpc_start || !hpc || !hcface || !hfsrc || !hcentre || !hnormal || !at) {
            strata_free(at);
            s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:transfer_uvs: out of memory for %zu dense points", hnp);
            goto done;
        }
        if (one) for (size_t f = 0; f < hnf; f++) hfsrc[f] = 0;
        else if ((s = face_sources(ctx, hi, names, n, "mesh:transfer_uvs (dense mesh)", 1, hfsrc))) { strata_free(at); goto done; }
        const uint32_t *hfs = strata_geo_face_start(hi), *hcp = strata_geo_corners(hi);
        const float *HP = strata_geo_P(hi);
        for (size_t f = 0; f < hnf; f++) {
            float c3[3] = {0, 0, 0};
            for (uint32_t c = hfs[f]; c < hfs[f + 1]; c++) {
                hcface[c] = (uint32_t)f;
                for (int q = 0; q < 3; q++) c3[q] += HP[3 * (size_t)hcp[c] + q];
            }
            for (int q = 0; q < 3; q++) hcentre[3 * f + (size_t)q] = c3[q] / (float)(hfs[f + 1] - hfs[f]);
            double nn[3];
            face_normal(hi, f, nn);
            for (int q = 0; q < 3; q++) hnormal[3 * f + (size_t)q] = (float)nn[q];
        }
        point_corner_table(hi, hpc_start, hpc, at);
        strata_free(at);
        point_key *keys = strata_malloc((hnp ? hnp : 1) * sizeof *keys);
        if (!keys) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:transfer_uvs: out of memory"); goto done; }
        for (size_t q = 0; q < hnp; q++) {
            memcpy(keys[q].p, HP + 3 * q, sizeof keys[q].p);
            keys[q].i = (uint32_t)q;
        }
        qsort(keys, hnp, sizeof *keys, cmp_point_key);
        for (size_t q = 0; q < hnp; q++) sorted[q] = keys[q].i;
        strata_free(keys);
        job.sorted = sorted;
        job.pc_start = hpc_start;
        job.pc = hpc;
        job.hcface = hcface;
        job.hsrc_face = hfsrc;
        job.hcentre = hcentre;
        job.hnormal = hnormal;
        job.huv = hv->data->data;
    }
    need = strata_calloc(nc, 1);
    if (!need) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:transfer_uvs: out of memory"); goto done; }
    job.need = need;
    /* first the corners on dense points; the closest-point scenes are built
     * only for the sources some other corner needs */
    if ((s = strata_parallel_for(ctx, nc, 4096, transfer_range, &job))) {
        if (s == STRATA_ERR_INTERRUPTED) s = strata_check_stop(ctx, "mesh:transfer_uvs");
        goto done;
    }
    {
        int wanted[STRATA_UV_MAX_SOURCES] = {0}, any = 0;
        for (size_t c = 0; c < nc; c++)
            if (job.need[c]) { wanted[lsrc[cface[c]]] = 1; any = 1; }
        for (size_t e = 0; e < n; e++) {
            if (!wanted[e]) continue;
            size_t cnt = 0;
            for (size_t f = 0; f < tri_hi->nfaces; f++) cnt += (keep[f] = hsrc[f] == (int)e);
            if (cnt == 0) continue;
            if ((s = strata_mesh_keep_faces(ctx, tri_hi, keep, "mesh:transfer_uvs", &ts[e].sub))) goto done;
            ts[e].uv = find_uv(ts[e].sub);
            if (!ts[e].uv) { s = strata_fail(ctx, STRATA_ERR_INTERNAL, "mesh:transfer_uvs: uv lost"); goto done; }
            if ((s = strata_ray_scene_new(ctx, (const strata_geo *const *)&ts[e].sub, 1, "mesh:transfer_uvs",
                                          &ts[e].scene)))
                goto done;
        }
        job.fallback = 1;
        if (any && (s = strata_parallel_for(ctx, nc, 4096, transfer_range, &job))) {
            if (s == STRATA_ERR_INTERRUPTED) s = strata_check_stop(ctx, "mesh:transfer_uvs");
            goto done;
        }
    }
    g = strata_geo_clone(lo);
    float *uv = g ? strata_geo_add(ctx, g, STRATA_VERTEX, "uv", STRATA_FLOAT, 2) : NULL;
    if (!uv) { s = g ? strata_last_status(ctx) : strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:transfer_uvs: out of memory"); goto done; }
    strata_geo_remove(g, STRATA_POINT, "uv");
    memcpy(uv, cuv, nc * 2 * sizeof *uv);
    double maxd = 0;
    size_t far = 0, faces = 0;
    for (size_t c = 0; c < nc; c++) {
        if (cdist[c] > 1.0f) far++;
        if (isfinite(cdist[c]) && cdist[c] > maxd) maxd = cdist[c];
    }
    for (size_t f = 0; f < nf; f++) faces += lsrc[f] >= 0;
    /* the projection's record of its sources travels with the uv */
    for (size_t i = 0; i < hi->nattrs && !one; i++) {
        const strata_attr *a = &hi->attrs[i];
        if (a->cls == STRATA_DETAIL && strncmp(a->name, "uv_source:", 10) == 0 &&
            (s = strata_geo_set_buffer(ctx, g, STRATA_DETAIL, a->name, a->type, a->components, a->data)))
            goto done;
    }
    if (report) {
        report->faces = faces;
        report->far_points = far;
        report->max_distance = maxd;
    }
done:
    for (size_t e = 0; e < STRATA_UV_MAX_SOURCES; e++) {
        strata_geo_release(ts[e].sub);
        strata_ray_scene_release(ts[e].scene);
    }
    strata_geo_release(tri_hi);
    strata_free(lsrc);
    strata_free(hsrc);
    strata_free(cface);
    strata_free(cuv);
    strata_free(cdist);
    strata_free(keep);
    strata_free(sorted);
    strata_free(hpc_start);
    strata_free(hpc);
    strata_free(hcface);
    strata_free(hfsrc);
    strata_free(hcentre);
    strata_free(hnormal);
    strata_free(need);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

/* ---- quality ---- */

static int cmp_double(const void *x, const void *y) {
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : a > b;
}

strata_status strata_uv_quality_of(strata_context *ctx, const strata_geo *mesh, const char *name,
                                   strata_uv_quality *q, int32_t *flipped_faces) {
    memset(q, 0, sizeof *q);
    const strata_attr *uva = find_uv(mesh);
    if (mesh->kind != STRATA_MESH || !uva)
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:uv_quality: needs a mesh with a float x2 \"uv\"");
    const int32_t *grp = NULL;
    if (name) {
        char attr[STRATA_ATTR_NAME_MAX];
        snprintf(attr, sizeof attr, "group:%s", name);
        const strata_attr *a = strata_geo_find(mesh, STRATA_FACE, attr);
        if (!a || a->type != STRATA_INT)
            return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:uv_quality: no face group '%s'", attr);
        grp = a->data->data;
    }
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    const float *P = strata_geo_P(mesh);
    /* per-corner uv, whatever the class */
    float *uvc = NULL;
    const float *uv;
    if (uva->cls == STRATA_VERTEX) uv = uva->data->data;
    else {
        uvc = strata_malloc((mesh->ncorners ? mesh->ncorners : 1) * 2 * sizeof *uvc);
        if (!uvc) return strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:uv_quality: out of memory");
        for (size_t c = 0; c < mesh->ncorners; c++) {
            uvc[2 * c] = ((const float *)uva->data->data)[2 * (size_t)cp[c]];
            uvc[2 * c + 1] = ((const float *)uva->data->data)[2 * (size_t)cp[c] + 1];
        }
        uv = uvc;
    }
    /* flips are judged per chart (a connected piece of one source's uv): a
     * chart may be mirrored as a whole (a sweep's winding, an end cap), a
     * triangle wound against its own chart is folded */
    const size_t nfc = mesh->ncorners > mesh->nfaces ? mesh->ncorners : mesh->nfaces;
    double *st = strata_malloc((nfc ? nfc : 1) * sizeof *st);
    double *tdet = strata_malloc((nfc ? nfc : 1) * sizeof *tdet);
    uint32_t *tchart = strata_malloc((nfc ? nfc : 1) * sizeof *tchart), *tface = strata_malloc((nfc ? nfc : 1) * sizeof *tface);
    int *fsrc = strata_malloc((mesh->nfaces ? mesh->nfaces : 1) * sizeof *fsrc);
    uint32_t *cvert = NULL, *root = NULL;
    double *chart_sign = NULL;
    size_t nv = 0;
    strata_status s = STRATA_OK;
    if (!st || !tdet || !tchart || !tface || !fsrc) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:uv_quality: out of memory");
        goto done;
    }
    if (uva->cls == STRATA_VERTEX) {
        if (uv_face_sources(ctx, mesh, "mesh:uv_quality", fsrc) != STRATA_OK)
            for (size_t f = 0; f < mesh->nfaces; f++) fsrc[f] = 0;
        if ((s = chart_build(ctx, mesh, fsrc, uva->data->data, &cvert, &nv, &root))) goto done;
    }
    chart_sign = strata_calloc(nv ? nv : 1, sizeof *chart_sign);
    if (!chart_sign) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:uv_quality: out of memory"); goto done; }
    size_t n = 0, zero_uv = 0, ntri = 0;
    for (size_t f = 0; f < mesh->nfaces; f++) {
        if (grp && !grp[f]) continue;
        /* each face as a fan of triangles from its first corner */
        for (uint32_t c = fs[f] + 1; c + 1 < fs[f + 1]; c++) {
            uint32_t k[3] = {fs[f], c, c + 1};
            const float *a = P + 3 * (size_t)cp[k[0]], *b = P + 3 * (size_t)cp[k[1]], *d = P + 3 * (size_t)cp[k[2]];
            double e1[3], e2[3];
            for (int i = 0; i < 3; i++) { e1[i] = (double)b[i] - a[i]; e2[i] = (double)d[i] - a[i]; }
            double nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2], nz = e1[0] * e2[1] - e1[1] * e2[0];
            double area = 0.5 * sqrt(nx * nx + ny * ny + nz * nz);
            if (!(area > 0)) continue;
            double u1 = (double)uv[2 * k[1]] - uv[2 * k[0]], v1 = (double)uv[2 * k[1] + 1] - uv[2 * k[0] + 1];
            double u2 = (double)uv[2 * k[2]] - uv[2 * k[0]], v2 = (double)uv[2 * k[2] + 1] - uv[2 * k[0] + 1];
            double det = u1 * v2 - u2 * v1;
            if (!(fabs(det) > 1e-14 * (u1 * u1 + v1 * v1 + u2 * u2 + v2 * v2)) || !(fabs(det) > 0)) {
                zero_uv++; /* counted as flipped; no finite stretch */
                if (flipped_faces) flipped_faces[f] = 1;
                continue;
            }
            double Ju[3], Jv[3];
            for (int i = 0; i < 3; i++) {
                Ju[i] = (e1[i] * v2 - e2[i] * v1) / det;
                Jv[i] = (e2[i] * u1 - e1[i] * u2) / det;
            }
            double A = Ju[0] * Ju[0] + Ju[1] * Ju[1] + Ju[2] * Ju[2], B = Ju[0] * Jv[0] + Ju[1] * Jv[1] + Ju[2] * Jv[2];
            double C = Jv[0] * Jv[0] + Jv[1] * Jv[1] + Jv[2] * Jv[2];
            double m = 0.5 * (A + C), r = sqrt(0.25 * (A - C) * (A - C) + B * B);
            double s1 = m + r, s2 = m - r;
            if (!(s2 > 0) || !isfinite(s1 / s2)) {
                zero_uv++;
                if (flipped_faces) flipped_faces[f] = 1;
                continue;
            }
            st[n++] = sqrt(s1 / s2);
            /* the uv winding, weighted by the surface area (det alone would
             * weigh by uv area) */
            uint32_t ch = cvert ? root[cvert[k[0]]] : 0;
            double wdet = det > 0 ? area : -area;
            tdet[ntri] = wdet;
            tchart[ntri] = ch;
            tface[ntri++] = (uint32_t)f;
            if (cvert) chart_sign[ch] += wdet;
        }
    }
    /* flipped: against the area-weighted majority winding of its chart */
    size_t flipped = zero_uv;
    double all = 0;
    for (size_t i = 0; i < ntri; i++) all += tdet[i];
    uint32_t last = UINT32_MAX;
    for (size_t i = 0; i < ntri; i++) {
        double major = cvert ? chart_sign[tchart[i]] : all;
        if ((major >= 0) != (tdet[i] > 0)) {
            if (tface[i] != last) flipped++;
            last = tface[i];
            if (flipped_faces) flipped_faces[tface[i]] = 1;
        }
    }
    if (n > 0) {
        qsort(st, n, sizeof *st, cmp_double);
        q->stretch_median = n % 2 ? st[n / 2] : 0.5 * (st[n / 2 - 1] + st[n / 2]);
        size_t i95 = (size_t)ceil(0.95 * (double)n) - 1;
        q->stretch_p95 = st[i95 < n ? i95 : n - 1];
        q->stretch_max = st[n - 1];
    }
    q->faces = n;
    q->flipped = flipped;
done:
    strata_free(st);
    strata_free(tdet);
    strata_free(tchart);
    strata_free(tface);
    strata_free(fsrc);
    strata_free(cvert);
    strata_free(root);
    strata_free(chart_sign);
    strata_free(uvc);
    return s;
}

/* ---- least-squares conformal relaxation (Levy, Petitjean, Ray, Maillot,
 * "Least Squares Conformal Maps for Automatic Texture Atlas Generation",
 * SIGGRAPH 2002) ----
 *
 * Per chart (the corners of one source that share a uv at a point are one
 * chart vertex; a seam splits them), minimise the sum over triangles of
 * area * |dU/dx + i dU/dy|^2 with U = u + i v and (x, y) the triangle's own
 * orthonormal frame: zero exactly for a conformal (angle-keeping) map. Two
 * vertices per chart are pinned where the projection put them (the lowest
 * and highest u + v), which fixes the similarity the energy cannot see, so
 * scale and place stay the projection's. Solved by conjugate gradients,
 * matrix-free over the triangles, from the projection as the initial guess,
 * in a fixed order (the same bits for any thread count). A chart wound
 * clockwise in uv (a sweep's winding can be either) is solved mirrored, so
 * its winding is kept. */

typedef struct lscm_tri { uint32_t v[3]; double a[3], b[3]; } lscm_tri;

/* y = J^T J x, with pinned entries of x taken as 0 and the pinned rows of y
 * left 0 (the free block of the normal equations). */
typedef struct lscm_op {
    const lscm_tri *t;
    size_t nt, nv;
} lscm_op;

static strata_status lscm_apply(strata_context *ctx, lscm_op *o, const double *x, const unsigned char *pinned,
                                double *y) {
    /* one sequential scatter over the triangles, in a fixed order (the same
     * bits for any thread count); a parallel gather per chart vertex measured
     * three times slower on the canyon's 560 k triangles */
    (void)ctx;
    memset(y, 0, 2 * o->nv * sizeof *y);
    const lscm_tri *t = o->t;
    for (size_t i = 0; i < o->nt; i++) {
        double re = 0, im = 0;
        for (int j = 0; j < 3; j++) {
            uint32_t k = t[i].v[j];
            if (pinned[k]) continue;
            double u = x[2 * k], v = x[2 * k + 1];
            re += t[i].a[j] * u - t[i].b[j] * v;
            im += t[i].b[j] * u + t[i].a[j] * v;
        }
        for (int j = 0; j < 3; j++) {
            uint32_t k = t[i].v[j];
            if (pinned[k]) continue;
            y[2 * k] += t[i].a[j] * re + t[i].b[j] * im;
            y[2 * k + 1] += -t[i].b[j] * re + t[i].a[j] * im;
        }
    }
    return STRATA_OK;
}

strata_status strata_relax_uvs(strata_context *ctx, const strata_geo *mesh, int max_iterations, double tolerance,
                               strata_geo **out, strata_uv_relax_report *report) {
    *out = NULL;
    if (report) memset(report, 0, sizeof *report);
    if (mesh->kind != STRATA_MESH || mesh->nfaces == 0 || !strata_geo_all_triangles(mesh))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "mesh:smooth_uvs: the conformal relaxation needs a triangle mesh (mesh:triangulate() first)");
    const strata_attr *uva = strata_geo_find(mesh, STRATA_VERTEX, "uv");
    if (!uva || uva->type != STRATA_FLOAT || uva->components != 2)
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "mesh:smooth_uvs: needs a vertex (corner) float x2 \"uv\" (from mesh:project_uvs)");
    const size_t nc = mesh->ncorners, nf = mesh->nfaces;
    double bytes = (double)nc * (4 + 4 + 16 * 8) + (double)nf * sizeof(lscm_tri);
    strata_status s;
    if ((s = strata_check_memory(ctx, "mesh:smooth_uvs (conformal)", bytes, NULL))) return s;
    const uint32_t *cp = strata_geo_corners(mesh);
    const float *P = strata_geo_P(mesh), *uv0 = uva->data->data;
    int *fsrc = strata_malloc(nf * sizeof *fsrc);
    uint32_t *cvert = NULL, *parent = NULL; /* corner -> chart vertex; chart vertex -> its chart */
    lscm_tri *tri = strata_malloc(nf * sizeof *tri);
    double *x = NULL, *r = NULL, *p = NULL, *Ap = NULL, *b = NULL, *sign = NULL;
    unsigned char *pinned = NULL, *none = NULL;
    strata_geo *g = NULL;
    size_t nv = 0;
    if (!fsrc || !tri) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:smooth_uvs: out of memory for %zu corners", nc);
        goto done;
    }
    if ((s = uv_face_sources(ctx, mesh, "mesh:smooth_uvs", fsrc))) goto done;
    if ((s = chart_build(ctx, mesh, fsrc, uv0, &cvert, &nv, &parent))) goto done;
    x = strata_malloc(2 * nv * sizeof *x);
    r = strata_malloc(2 * nv * sizeof *r);
    p = strata_malloc(2 * nv * sizeof *p);
    Ap = strata_malloc(2 * nv * sizeof *Ap);
    b = strata_malloc(2 * nv * sizeof *b);
    sign = strata_calloc(nv, sizeof *sign);
    pinned = strata_calloc(nv, 1);
    none = strata_calloc(nv, 1);
    if (!x || !r || !p || !Ap || !b || !sign || !pinned || !none) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:smooth_uvs: out of memory for %zu chart vertices", nv);
        goto done;
    }
    for (size_t c = 0; c < nc; c++) {
        x[2 * cvert[c]] = uv0[2 * c];
        x[2 * cvert[c] + 1] = uv0[2 * c + 1];
    }
    /* each chart's winding in uv (area-weighted); clockwise charts are solved mirrored (v -> -v) */
    for (size_t f = 0; f < nf; f++) {
        const double *u0 = x + 2 * cvert[3 * f], *u1 = x + 2 * cvert[3 * f + 1], *u2 = x + 2 * cvert[3 * f + 2];
        sign[parent[cvert[3 * f]]] += (u1[0] - u0[0]) * (u2[1] - u0[1]) - (u2[0] - u0[0]) * (u1[1] - u0[1]);
    }
    size_t ncharts = 0;
    for (size_t i = 0; i < nv; i++) ncharts += parent[i] == i;
    for (size_t i = 0; i < nv; i++)
        if (sign[parent[i]] < 0) x[2 * i + 1] = -x[2 * i + 1];
    /* pins: per chart the lowest and highest u + v (the lowest index on ties) */
    {
        uint32_t *lo = strata_malloc(nv * sizeof *lo), *hi = strata_malloc(nv * sizeof *hi);
        if (!lo || !hi) {
            strata_free(lo);
            strata_free(hi);
            s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:smooth_uvs: out of memory");
            goto done;
        }
        for (size_t i = 0; i < nv; i++) lo[i] = hi[i] = UINT32_MAX;
        for (size_t i = 0; i < nv; i++) {
            uint32_t root = parent[i];
            double k = x[2 * i] + x[2 * i + 1];
            if (lo[root] == UINT32_MAX || k < x[2 * lo[root]] + x[2 * lo[root] + 1]) lo[root] = (uint32_t)i;
            if (hi[root] == UINT32_MAX || k > x[2 * hi[root]] + x[2 * hi[root] + 1]) hi[root] = (uint32_t)i;
        }
        for (size_t i = 0; i < nv; i++)
            if (lo[i] != UINT32_MAX) { pinned[lo[i]] = 1; pinned[hi[i]] = 1; }
        strata_free(lo);
        strata_free(hi);
    }
    /* the triangles' conformality coefficients: c_j = ((y_j+1 - y_j+2) + i (x_j+2 - x_j+1)) / 2A
     * (the complex gradient of the linear basis function j), times sqrt(area) */
    size_t nt = 0;
    for (size_t f = 0; f < nf; f++) {
        const float *q0 = P + 3 * (size_t)cp[3 * f], *q1 = P + 3 * (size_t)cp[3 * f + 1], *q2 = P + 3 * (size_t)cp[3 * f + 2];
        double e1[3], e2[3], n[3];
        for (int k = 0; k < 3; k++) { e1[k] = (double)q1[k] - q0[k]; e2[k] = (double)q2[k] - q0[k]; }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        double l1 = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
        double ln = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (!(l1 > 0) || !(ln > 0)) continue;
        double ex[3], ey[3];
        for (int k = 0; k < 3; k++) ex[k] = e1[k] / l1;
        ey[0] = (n[1] * ex[2] - n[2] * ex[1]) / ln;
        ey[1] = (n[2] * ex[0] - n[0] * ex[2]) / ln;
        ey[2] = (n[0] * ex[1] - n[1] * ex[0]) / ln;
        double X[3] = {0, l1, e2[0] * ex[0] + e2[1] * ex[1] + e2[2] * ex[2]};
        double Y[3] = {0, 0, e2[0] * ey[0] + e2[1] * ey[1] + e2[2] * ey[2]};
        double w = sqrt(0.5 * ln) / ln; /* sqrt(area) / (2 area) */
        lscm_tri *t = &tri[nt++];
        for (int j = 0; j < 3; j++) {
            int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
            t->v[j] = cvert[3 * f + (size_t)j];
            t->a[j] = (Y[j1] - Y[j2]) * w;
            t->b[j] = (X[j2] - X[j1]) * w;
        }
    }
    lscm_op op = {tri, nt, nv};
    /* conjugate gradients on the free block: A y = -(J^T J x_pins), from the projection */
    {
        double *xp = Ap; /* scratch: only the pins non-zero */
        memset(xp, 0, 2 * nv * sizeof *xp);
        for (size_t i = 0; i < nv; i++)
            if (pinned[i]) { xp[2 * i] = x[2 * i]; xp[2 * i + 1] = x[2 * i + 1]; }
        if ((s = lscm_apply(ctx, &op, xp, none, b))) goto done;
        for (size_t i = 0; i < 2 * nv; i++) b[i] = pinned[i / 2] ? 0 : -b[i];
        /* Jacobi preconditioner: the diagonal of J^T J (the same for a chart
         * vertex's u and v rows), so small and large triangles converge alike */
        double *dinv = xp; /* xp is done with */
        memset(dinv, 0, 2 * nv * sizeof *dinv);
        for (size_t i = 0; i < nt; i++)
            for (int j = 0; j < 3; j++) dinv[2 * (size_t)tri[i].v[j]] += tri[i].a[j] * tri[i].a[j] + tri[i].b[j] * tri[i].b[j];
        for (size_t i = 0; i < nv; i++) {
            double d = dinv[2 * i];
            dinv[2 * i] = dinv[2 * i + 1] = d > 0 ? 1.0 / d : 0;
        }
        double *z = strata_malloc(2 * nv * sizeof *z);
        double *Aq = strata_malloc(2 * nv * sizeof *Aq);
        if (!z || !Aq) {
            strata_free(z);
            strata_free(Aq);
            s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:smooth_uvs: out of memory");
            goto done;
        }
        if ((s = lscm_apply(ctx, &op, x, pinned, Aq))) { strata_free(z); strata_free(Aq); goto done; }
        double rz = 0, rr = 0, bb = 0;
        for (size_t i = 0; i < 2 * nv; i++) {
            r[i] = pinned[i / 2] ? 0 : b[i] - Aq[i];
            z[i] = dinv[i] * r[i];
            p[i] = z[i];
            rz += r[i] * z[i];
            rr += r[i] * r[i];
            bb += b[i] * b[i];
        }
        const double ref = bb > 0 ? bb : rr;
        int it = 0;
        while (it < max_iterations && rr > tolerance * tolerance * ref && rr > 0) {
            if ((it & 15) == 15 && (s = strata_check_stop(ctx, "mesh:smooth_uvs"))) break;
            if ((s = lscm_apply(ctx, &op, p, pinned, Aq))) break;
            double pAp = 0;
            for (size_t i = 0; i < 2 * nv; i++) pAp += p[i] * Aq[i];
            if (!(pAp > 0)) break;
            double alpha = rz / pAp, rz_new = 0, rr_new = 0;
            for (size_t i = 0; i < 2 * nv; i++) {
                if (pinned[i / 2]) continue;
                x[i] += alpha * p[i];
                r[i] -= alpha * Aq[i];
                z[i] = dinv[i] * r[i];
                rz_new += r[i] * z[i];
                rr_new += r[i] * r[i];
            }
            double beta = rz_new / rz;
            for (size_t i = 0; i < 2 * nv; i++) p[i] = pinned[i / 2] ? 0 : z[i] + beta * p[i];
            rz = rz_new;
            rr = rr_new;
            it++;
        }
        strata_free(z);
        strata_free(Aq);
        if (s) goto done;
        if (report) {
            report->charts = ncharts;
            report->iterations = it;
            report->residual = ref > 0 ? sqrt(rr / ref) : 0;
        }
    }
    for (size_t i = 0; i < nv; i++)
        if (sign[parent[i]] < 0) x[2 * i + 1] = -x[2 * i + 1];
    g = strata_geo_clone(mesh);
    float *uv = g ? strata_geo_write(g, STRATA_VERTEX, "uv") : NULL;
    if (!uv) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:smooth_uvs: out of memory"); goto done; }
    for (size_t c = 0; c < nc; c++) {
        uv[2 * c] = (float)x[2 * cvert[c]];
        uv[2 * c + 1] = (float)x[2 * cvert[c] + 1];
    }
done:
    strata_free(fsrc);
    strata_free(cvert);
    strata_free(parent);
    strata_free(tri);
    strata_free(x);
    strata_free(r);
    strata_free(p);
    strata_free(Ap);
    strata_free(b);
    strata_free(sign);
    strata_free(pinned);
    strata_free(none);
    if (s) {
        if (s == STRATA_ERR_INTERRUPTED) s = strata_check_stop(ctx, "mesh:smooth_uvs");
        strata_geo_release(g);
        return s;
    }
    *out = g;
    return STRATA_OK;
}
