/* Ambient occlusion and sun light per point (see ao.h).
 *
 * Cosine-weighted hemisphere sampling (Malley's method: a uniform point on
 * the unit disc lifted onto the hemisphere, Pharr, Jakob, Humphreys,
 * "Physically Based Rendering", 3rd ed., 13.6.3), in a frame built from the
 * normal with Duff et al.'s branchless orthonormal basis ("Building an
 * Orthonormal Basis, Revisited", JCGT 6(1), 2017). With cosine-weighted
 * directions the unoccluded fraction is the cosine-weighted visibility
 * integral itself, so AO = unblocked / rays. */
#include "ray/ao.h"
#include "ray/scene.h"
#include <math.h>
#include <string.h>

typedef struct ao_job {
    const strata_ray_scene *scene;
    const float *P, *N;
    const strata_ao_opts *o;
    uint64_t stream;
    float *out;
} ao_job;

static void basis(const float n[3], float t[3], float b[3]) {
    float sign = copysignf(1.0f, n[2]);
    float a = -1.0f / (sign + n[2]), c = n[0] * n[1] * a;
    t[0] = 1.0f + sign * n[0] * n[0] * a; t[1] = sign * c; t[2] = -sign * n[0];
    b[0] = c; b[1] = sign + n[1] * n[1] * a; b[2] = -n[1];
}

static strata_status ao_range(void *user, size_t begin, size_t end) {
    ao_job *j = user;
    const int rays = j->o->rays;
    for (size_t p = begin; p < end; p++) {
        const float *n = j->N + 3 * p, *x = j->P + 3 * p;
        float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (!(len > 0)) { j->out[p] = 1.0f; continue; } /* no normal: no hemisphere */
        float nn[3] = {n[0] / len, n[1] / len, n[2] / len}, t[3], b[3];
        basis(nn, t, b);
        float org[3];
        for (int k = 0; k < 3; k++) org[k] = x[k] + j->o->bias * nn[k];
        int open = 0;
        for (int r = 0; r < rays; r++) {
            strata_rng_out u = strata_philox(j->o->seed, j->stream, (uint64_t)p * (uint64_t)rays + (uint64_t)r);
            float u1 = (float)(u.v[0] >> 8) * (1.0f / 16777216.0f), u2 = (float)(u.v[1] >> 8) * (1.0f / 16777216.0f);
            float rad = sqrtf(u1), phi = 6.28318530717958647692f * u2;
            float dx = rad * cosf(phi), dy = rad * sinf(phi), dz = sqrtf(fmaxf(0.0f, 1.0f - u1));
            float d[3];
            for (int k = 0; k < 3; k++) d[k] = dx * t[k] + dy * b[k] + dz * nn[k];
            open += !strata_ray_scene_occluded(j->scene, org, d, 0.0f, j->o->distance);
        }
        j->out[p] = (float)open / (float)rays;
    }
    return STRATA_OK;
}

static strata_status make_scene(strata_context *ctx, const strata_geo *mesh, const strata_geo *const *others,
                                size_t nothers, const char *who, strata_ray_scene **out) {
    const strata_geo *list[65];
    if (nothers > 64) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: at most 64 occluder meshes", who);
    list[0] = mesh;
    for (size_t i = 0; i < nothers; i++) list[i + 1] = others[i];
    return strata_ray_scene_new(ctx, list, nothers + 1, who, out);
}

strata_status strata_ambient_occlusion(strata_context *ctx, const strata_geo *mesh, const strata_geo *const *others,
                                       size_t nothers, const strata_ao_opts *o, float *out, uint64_t *rays_cast) {
    if (rays_cast) *rays_cast = 0;
    if (mesh->kind != STRATA_MESH || mesh->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:ambient_occlusion: needs a mesh with faces");
    if (o->rays < 1 || !(o->distance > 0) || !isfinite(o->distance) || !(o->bias >= 0) || !isfinite(o->bias))
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:ambient_occlusion: rays >= 1, distance > 0, bias >= 0");
    strata_geo *tmp = NULL;
    const float *N = NULL;
    strata_status s = strata_geo_point_normals(ctx, mesh, &tmp, &N);
    if (s) return s;
    strata_ray_scene *scene = NULL;
    if ((s = make_scene(ctx, mesh, others, nothers, "mesh:ambient_occlusion", &scene))) { strata_geo_release(tmp); return s; }
    ao_job j = {scene, strata_geo_P(mesh), N, o, strata_rng_stream("ambient_occlusion"), out};
    /* a chunk of 256 points is tens of thousands of rays: a stop lands fast */
    s = strata_parallel_for(ctx, mesh->npoints, 256, ao_range, &j);
    if (s == STRATA_ERR_INTERRUPTED) s = strata_check_stop(ctx, "mesh:ambient_occlusion");
    strata_ray_scene_release(scene);
    strata_geo_release(tmp);
    if (!s && rays_cast) *rays_cast = (uint64_t)mesh->npoints * (uint64_t)o->rays;
    return s;
}

typedef struct sun_job {
    const strata_ray_scene *scene;
    const float *P, *N;
    float sun[3], distance, bias;
    int shadows;
    float *out;
} sun_job;

static strata_status sun_range(void *user, size_t begin, size_t end) {
    sun_job *j = user;
    for (size_t p = begin; p < end; p++) {
        const float *n = j->N + 3 * p, *x = j->P + 3 * p;
        float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        float c = len > 0 ? (n[0] * j->sun[0] + n[1] * j->sun[1] + n[2] * j->sun[2]) / len : 0.0f;
        if (!(c > 0)) { j->out[p] = 0.0f; continue; }
        if (j->shadows) {
            float org[3];
            for (int k = 0; k < 3; k++) org[k] = x[k] + j->bias * n[k] / len;
            if (strata_ray_scene_occluded(j->scene, org, j->sun, 0.0f, j->distance)) c = 0.0f;
        }
        j->out[p] = c;
    }
    return STRATA_OK;
}

strata_status strata_sun_light(strata_context *ctx, const strata_geo *mesh, const strata_geo *const *others,
                               size_t nothers, const float sun[3], int shadows, float distance, float bias, float *out) {
    if (mesh->kind != STRATA_MESH || mesh->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:light: needs a mesh with faces");
    double l = sqrt((double)sun[0] * sun[0] + (double)sun[1] * sun[1] + (double)sun[2] * sun[2]);
    if (!(l > 0) || !isfinite(l)) return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:light: sun must be a non-zero direction");
    strata_geo *tmp = NULL;
    const float *N = NULL;
    strata_status s = strata_geo_point_normals(ctx, mesh, &tmp, &N);
    if (s) return s;
    strata_ray_scene *scene = NULL;
    if (shadows && (s = make_scene(ctx, mesh, others, nothers, "mesh:light", &scene))) {
        strata_geo_release(tmp);
        return s;
    }
    sun_job j = {scene, strata_geo_P(mesh), N, {(float)(sun[0] / l), (float)(sun[1] / l), (float)(sun[2] / l)},
                 distance, bias, shadows, out};
    s = strata_parallel_for(ctx, mesh->npoints, 1024, sun_range, &j);
    if (s == STRATA_ERR_INTERRUPTED) s = strata_check_stop(ctx, "mesh:light");
    strata_ray_scene_release(scene);
    strata_geo_release(tmp);
    return s;
}
