/* Embree 3 triangle scene wrapper (see scene.h), and the closest point on a
 * triangle after Christer Ericson, "Real-Time Collision Detection" (Morgan
 * Kaufmann, 2005), section 5.1.5 "Closest Point on Triangle to Point": the
 * point is classified against the Voronoi regions of the vertices, then the
 * edges, and only then projected onto the face, using barycentric terms built
 * from dot products (no square roots, no division until the face case). */
#define _POSIX_C_SOURCE 200809L
#include "ray/scene.h"
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Rough Embree memory per triangle (BVH nodes + leaf data), for the memory
 * cap estimate only (same figure as preview.c). */
#define SCENE_EMBREE_BYTES_PER_TRIANGLE 160u

typedef struct scene_mesh {
    strata_geo *triangles;   /* triangulated copy (retained or owned): keeps the index buffer alive */
    float *vertices;         /* P copied with one float of padding */
    const uint32_t *corners; /* 3 point indices per triangle */
    size_t ntriangles;
} scene_mesh;

typedef struct scene_errors {
    int recorded;
    char message[512];
} scene_errors;

struct strata_ray_scene {
    RTCDevice device;
    RTCScene scene;
    scene_mesh *meshes;
    size_t nmeshes;
    size_t ntriangles;
    scene_errors errors;
};

/* Embree build progress monitor: keeps building unless a stop was requested. */
static bool keep_building(void *user, double fraction) {
    (void)user;
    (void)fraction;
    return !strata_stop_requested();
}

static void on_embree_error(void *user, enum RTCError code, const char *str) {
    scene_errors *e = user;
    if (__atomic_exchange_n(&e->recorded, 1, __ATOMIC_ACQ_REL)) return;
    snprintf(e->message, sizeof e->message, "%s (Embree error %d)", str ? str : "no message", (int)code);
}

static strata_status embree_status(strata_context *ctx, strata_ray_scene *s, const char *who, const char *what) {
    enum RTCError code = rtcGetDeviceError(s->device);
    if (code == RTC_ERROR_NONE && !__atomic_load_n(&s->errors.recorded, __ATOMIC_ACQUIRE)) return STRATA_OK;
    strata_status st = code == RTC_ERROR_OUT_OF_MEMORY ? STRATA_ERR_NOMEM : STRATA_ERR_INTERNAL;
    return strata_fail(ctx, st, "%s: %s failed: %s", who, what,
                       s->errors.recorded ? s->errors.message : "Embree reported an error without a message");
}

void strata_ray_scene_release(strata_ray_scene *s) {
    if (!s) return;
    if (s->scene) rtcReleaseScene(s->scene);
    if (s->device) rtcReleaseDevice(s->device);
    for (size_t i = 0; i < s->nmeshes; i++) {
        strata_geo_release(s->meshes[i].triangles);
        strata_free(s->meshes[i].vertices);
    }
    strata_free(s->meshes);
    strata_free(s);
}

size_t strata_ray_scene_triangle_count(const strata_ray_scene *s) { return s ? s->ntriangles : 0; }

static strata_status prepare(strata_context *ctx, const strata_geo *g, const char *who, size_t index,
                             scene_mesh *m) {
    if (g->kind != STRATA_MESH || g->nfaces == 0) return STRATA_OK;
    if (strata_geo_all_triangles(g)) {
        m->triangles = strata_geo_retain((strata_geo *)g);
    } else {
        strata_status st = strata_geo_triangulate(ctx, g, &m->triangles);
        if (st) return st;
    }
    const float *P = strata_geo_P(m->triangles);
    if (!P) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh %zu has no P", who, index);
    for (size_t i = 0; i < 3 * m->triangles->npoints; i++)
        if (!isfinite(P[i]))
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh %zu: point %zu is not finite", who, index, i / 3 + 1);
    size_t bytes;
    if (strata_mul_overflow(3 * m->triangles->npoints + 1, sizeof(float), &bytes))
        return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: mesh %zu is too large", who, index);
    m->vertices = strata_malloc(bytes);
    if (!m->vertices) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who);
    memcpy(m->vertices, P, bytes - sizeof(float));
    m->vertices[3 * m->triangles->npoints] = 0.0f;
    m->corners = strata_geo_corners(m->triangles);
    m->ntriangles = m->triangles->nfaces;
    return STRATA_OK;
}

strata_status strata_ray_scene_new(strata_context *ctx, const strata_geo *const *meshes, size_t n,
                                   const char *who, strata_ray_scene **out) {
    if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: missing output", who);
    *out = NULL;
    if (n > 0 && !meshes) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: no mesh array", who);
    uint64_t estimate = 0;
    for (size_t i = 0; i < n; i++) {
        if (!meshes[i]) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh %zu is NULL", who, i);
        if (meshes[i]->kind == STRATA_MESH && meshes[i]->nfaces > 0)
            estimate += (uint64_t)(meshes[i]->ncorners - 2 * meshes[i]->nfaces) * SCENE_EMBREE_BYTES_PER_TRIANGLE +
                        (uint64_t)meshes[i]->npoints * 16;
    }
    char what[160];
    snprintf(what, sizeof what, "%s: the ray scene", who);
    strata_status cs = strata_check_memory(ctx, what, (double)estimate, NULL);
    if (cs) return cs;

    strata_ray_scene *s = strata_calloc(1, sizeof *s);
    if (!s) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who);
    strata_status st = STRATA_OK;
    if (n > 0) {
        s->meshes = strata_calloc(n, sizeof *s->meshes);
        if (!s->meshes) { strata_free(s); return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who); }
    }
    s->nmeshes = n;
    for (size_t i = 0; i < n && !st; i++) {
        st = prepare(ctx, meshes[i], who, i, &s->meshes[i]);
        s->ntriangles += s->meshes[i].ntriangles;
    }
    if (st) goto fail;

    char config[64];
    snprintf(config, sizeof config, "threads=%d", strata_context_threads(ctx));
    s->device = rtcNewDevice(config);
    if (!s->device) {
        st = strata_fail(ctx, STRATA_ERR_INTERNAL, "%s: cannot create the Embree device (error %d)", who,
                         (int)rtcGetDeviceError(NULL));
        goto fail;
    }
    rtcSetDeviceErrorFunction(s->device, on_embree_error, &s->errors);
    s->scene = rtcNewScene(s->device);
    if ((st = embree_status(ctx, s, who, "creating the scene"))) goto fail;
    /* Robust traversal: vertical rays along a terrain's grid lines hit shared
     * edges exactly; the robust mode does not let them slip between triangles. */
    rtcSetSceneFlags(s->scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(s->scene, RTC_BUILD_QUALITY_MEDIUM);
    for (size_t k = 0; k < n; k++) {
        scene_mesh *m = &s->meshes[k];
        if (!m->ntriangles) continue;
        RTCGeometry geom = rtcNewGeometry(s->device, RTC_GEOMETRY_TYPE_TRIANGLE);
        if ((st = embree_status(ctx, s, who, "creating a triangle geometry"))) {
            if (geom) rtcReleaseGeometry(geom);
            goto fail;
        }
        rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m->vertices, 0,
                                   3 * sizeof(float), m->triangles->npoints);
        rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m->corners, 0,
                                   3 * sizeof(uint32_t), m->ntriangles);
        rtcCommitGeometry(geom);
        rtcAttachGeometryByID(s->scene, geom, (unsigned)k);
        rtcReleaseGeometry(geom);
        if ((st = embree_status(ctx, s, who, "setting up a triangle geometry"))) goto fail;
    }
    /* Embree's builder calls the monitor as it goes; false cancels the build */
    rtcSetSceneProgressMonitorFunction(s->scene, keep_building, NULL);
    rtcCommitScene(s->scene);
    if ((st = strata_check_stop(ctx, who))) goto fail;
    if ((st = embree_status(ctx, s, who, "building the scene"))) goto fail;
    *out = s;
    return STRATA_OK;
fail:
    strata_ray_scene_release(s);
    return st;
}

static void init_ray(struct RTCRay *r, const float org[3], const float dir[3], float tnear, float tfar) {
    memset(r, 0, sizeof *r);
    r->org_x = org[0]; r->org_y = org[1]; r->org_z = org[2];
    r->dir_x = dir[0]; r->dir_y = dir[1]; r->dir_z = dir[2];
    r->tnear = tnear;
    r->tfar = tfar;
    r->mask = 0xFFFFFFFFu;
}

int strata_ray_scene_cast(const strata_ray_scene *s, const float org[3], const float dir[3], float tnear,
                          float tfar, float *t_hit, unsigned *geom) {
    if (!s || !s->ntriangles) return 0;
    struct RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    init_ray(&rh.ray, org, dir, tnear, tfar);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(s->scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return 0;
    if (t_hit) *t_hit = rh.ray.tfar;
    if (geom) *geom = rh.hit.geomID;
    return 1;
}

int strata_ray_scene_occluded(const strata_ray_scene *s, const float org[3], const float dir[3], float tnear,
                              float tfar) {
    if (!s || !s->ntriangles) return 0;
    struct RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    struct RTCRay r;
    init_ray(&r, org, dir, tnear, tfar);
    rtcOccluded1(s->scene, &context, &r);
    /* Embree sets tfar to -inf when the ray is blocked. */
    return r.tfar < 0.0f;
}

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Ericson 5.1.5, in double precision so that long thin triangles (path
 * strips, kilometres from the origin) keep their accuracy. */

void strata_closest_point_on_triangle(const float p[3], const float a[3], const float b[3], const float c[3],
                                      float out[3]) {
    double pd[3], ad[3], bd[3], cd[3], r[3];
    for (int k = 0; k < 3; k++) { pd[k] = p[k]; ad[k] = a[k]; bd[k] = b[k]; cd[k] = c[k]; }
    strata_closest_on_triangle_d(pd, ad, bd, cd, r);
    for (int k = 0; k < 3; k++) out[k] = (float)r[k];
}

typedef struct closest_query {
    const strata_ray_scene *scene;
    double best_d2;
    double best[3];
    int found;
    int ties;              /* 1: an exact tie goes to the lowest (geometry, primitive) */
    unsigned geom, prim;
} closest_query;

static bool closest_callback(struct RTCPointQueryFunctionArguments *args) {
    closest_query *q = args->userPtr;
    if (args->geomID >= q->scene->nmeshes) return false;
    const scene_mesh *m = &q->scene->meshes[args->geomID];
    if (args->primID >= m->ntriangles) return false;
    const uint32_t *t = m->corners + 3 * (size_t)args->primID;
    double p[3] = {args->query->x, args->query->y, args->query->z}, v[3][3], r[3];
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) v[i][k] = m->vertices[3 * (size_t)t[i] + (size_t)k];
    strata_closest_on_triangle_d(p, v[0], v[1], v[2], r);
    double d[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    double d2 = dot3(d, d);
    /* Strictly smaller only: an exact tie keeps the earlier candidate, but the
     * distance (all callers use) is the same either way. With ties asked for,
     * the lowest (geometry, primitive) wins a tie, and the radius shrinks to
     * a little more than the best distance so every tied triangle is still
     * visited: the winner is then the same whatever Embree's traversal order. */
    if (q->found) {
        if (d2 > q->best_d2) return false;
        if (d2 == q->best_d2 &&
            (!q->ties || args->geomID > q->geom || (args->geomID == q->geom && args->primID >= q->prim)))
            return false;
    }
    float radius = (float)sqrt(d2);
    if (radius > args->query->radius) return false;
    q->found = 1;
    q->best_d2 = d2;
    q->geom = args->geomID;
    q->prim = args->primID;
    memcpy(q->best, r, sizeof q->best);
    args->query->radius = q->ties ? radius * 1.0001f + 1e-6f : radius;
    return true;
}

/* One closest-point query (ties: see closest_callback). */
static int closest_run(const strata_ray_scene *s, const float p[3], float radius, int ties, closest_query *q) {
    if (!s || !s->ntriangles || !(radius >= 0.0f)) return 0;
    struct RTCPointQuery query;
    query.x = p[0]; query.y = p[1]; query.z = p[2];
    query.time = 0.0f;
    query.radius = radius;
    struct RTCPointQueryContext context;
    rtcInitPointQueryContext(&context);
    memset(q, 0, sizeof *q);
    q->scene = s;
    q->ties = ties;
    rtcPointQuery(s->scene, &query, &context, closest_callback, q);
    return q->found;
}

int strata_ray_scene_closest(const strata_ray_scene *s, const float p[3], float radius, float *distance,
                             float closest[3]) {
    closest_query q;
    if (!closest_run(s, p, radius, 0, &q)) return 0;
    if (distance) *distance = (float)sqrt(q.best_d2);
    if (closest)
        for (int k = 0; k < 3; k++) closest[k] = (float)q.best[k];
    return 1;
}

int strata_ray_scene_closest_prim(const strata_ray_scene *s, const float p[3], float radius,
                                  strata_closest_hit *hit) {
    closest_query q;
    if (!closest_run(s, p, radius, 1, &q)) return 0;
    hit->distance = (float)sqrt(q.best_d2);
    for (int k = 0; k < 3; k++) hit->point[k] = (float)q.best[k];
    hit->geom = q.geom;
    hit->prim = q.prim;
    return 1;
}

void strata_ray_scene_vertical(const strata_ray_scene *s, const float p[3], int layers, strata_vertical *v) {
    memset(v, 0, sizeof *v);
    if (!s || !s->ntriangles) return;
    static const float down[3] = {0.0f, -1.0f, 0.0f}, up[3] = {0.0f, 1.0f, 0.0f};
    const float e = STRATA_RAY_SURFACE_EPS_M;
    float org[3] = {p[0], p[1] + e, p[2]}, t;
    /* Heights come from the ray's t: a tie between triangles sharing an edge
     * is the same height whichever triangle Embree reports. */
    if (strata_ray_scene_cast(s, org, down, 0.0f, INFINITY, &t, NULL)) {
        v->below[v->nbelow++] = org[1] - t;
        if (layers > 1 && strata_ray_scene_cast(s, org, down, t + STRATA_RAY_LAYER_M, INFINITY, &t, NULL))
            v->below[v->nbelow++] = org[1] - t;
    }
    org[1] = p[1] - e;
    if (strata_ray_scene_cast(s, org, up, 0.0f, INFINITY, &t, NULL)) {
        v->above[v->nabove++] = org[1] + t;
        if (layers > 1 && strata_ray_scene_cast(s, org, up, t + STRATA_RAY_LAYER_M, INFINITY, &t, NULL))
            v->above[v->nabove++] = org[1] + t;
    }
}

int strata_vertical_nearest(const strata_vertical *v, float y, float *height) {
    if (v->nbelow && v->nabove) {
        float db = fabsf(y - v->below[0]), da = fabsf(v->above[0] - y);
        *height = da < db ? v->above[0] : v->below[0];
        return 1;
    }
    if (v->nbelow) { *height = v->below[0]; return 1; }
    if (v->nabove) { *height = v->above[0]; return 1; }
    return 0;
}
