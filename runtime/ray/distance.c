/* Distance masks to a surface (report 4: "mask = distance to the path with a
 * blend distance", used to keep detail noise off the path).
 *
 *  - 3d: Euclidean distance to the closest point of the other mesh, from
 *    Embree's rtcPointQuery with a closest-point-on-triangle callback
 *    (scene.c; Ericson, "Real-Time Collision Detection", 5.1.5). The query
 *    radius starts at blend_m: nothing farther can change a clamped mask.
 *  - vertical: inside the other surface's footprint, |dy| to its nearest
 *    crossing straight above or below; outside, the 3D distance to its
 *    nearest open boundary point within blend_m horizontally (the point the
 *    stamp blends toward). The two agree at the footprint's edge, so the mask
 *    is continuous there; on a stamped terrain it is 0 on the path and rises
 *    with the horizontal distance from the path's edge.
 * mask = clamp(d / blend_m, 0, 1): linear, so later range maps and ramps see
 * the distance itself. Points with nothing within reach get 1. */
#define _POSIX_C_SOURCE 200809L
#include "ray/stamp.h"
#include "ray/scene.h"
#include "ray/boundary.h"
#include <math.h>
#include <string.h>

#define DISTANCE_GRAIN 1024

typedef struct distance_job {
    const strata_ray_scene *scene;
    const strata_xz_boundary *boundary; /* vertical mode only */
    strata_distance_mode mode;
    float blend_m;
    const float *P;
    float *mask;
} distance_job;

static strata_status distance_range(void *user, size_t begin, size_t end) {
    const distance_job *job = user;
    for (size_t i = begin; i < end; i++) {
        const float *p = job->P + 3 * i;
        float d = job->blend_m;
        if (job->mode == STRATA_DISTANCE_3D) {
            float found;
            if (strata_ray_scene_closest(job->scene, p, job->blend_m, &found, NULL)) d = found;
        } else {
            strata_vertical v;
            float h, dxz, edge_y;
            strata_ray_scene_vertical(job->scene, p, 1, &v);
            if (strata_vertical_nearest(&v, p[1], &h)) d = fabsf(p[1] - h);
            else if (job->boundary && strata_xz_boundary_nearest(job->boundary, p[0], p[1], p[2], -INFINITY, INFINITY, &dxz, &edge_y))
                d = sqrtf(dxz * dxz + (p[1] - edge_y) * (p[1] - edge_y));
        }
        float m = d / job->blend_m;
        job->mask[i] = m < 1.0f ? m : 1.0f; /* d >= 0 and finite: never NaN */
    }
    return STRATA_OK;
}

strata_status strata_distance_to(strata_context *ctx, const strata_geo *geo, const strata_geo *other,
                                 const strata_distance_opts *opts, strata_geo **out) {
    if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "distance_to: missing output");
    *out = NULL;
    if (!geo || !other) return strata_fail(ctx, STRATA_ERR_INVALID, "distance_to: missing geometry");
    if (!opts) return strata_fail(ctx, STRATA_ERR_INVALID, "distance_to: options (blend) are required");
    if (other->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "distance_to: the other geometry must be a mesh");
    if (!isfinite(opts->blend_m) || !(opts->blend_m > 0.0f))
        return strata_fail(ctx, STRATA_ERR_INVALID, "distance_to: blend must be finite and > 0 (got %g)", (double)opts->blend_m);
    if (opts->mode != STRATA_DISTANCE_VERTICAL && opts->mode != STRATA_DISTANCE_3D)
        return strata_fail(ctx, STRATA_ERR_INVALID, "distance_to: unknown mode %d", (int)opts->mode);
    const char *name = opts->name ? opts->name : "mask";
    if (!*name || strlen(name) >= STRATA_ATTR_NAME_MAX || strcmp(name, "P") == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "distance_to: bad attribute name '%s' (1..%d characters, not P)",
                           name, STRATA_ATTR_NAME_MAX - 1);
    if (strata_geo_has_nonfinite(geo, 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "distance_to: the geometry has non-finite points");

    strata_ray_scene *scene = NULL;
    strata_xz_boundary *boundary = NULL;
    strata_geo *result = NULL;
    strata_status st = strata_ray_scene_new(ctx, &other, 1, "distance_to", &scene);
    if (st) goto done;
    if (opts->mode == STRATA_DISTANCE_VERTICAL &&
        (st = strata_xz_boundary_new(ctx, &other, 1, opts->blend_m, "distance_to", &boundary)))
        goto done;
    result = strata_geo_clone(geo);
    if (!result) { st = strata_fail(ctx, STRATA_ERR_NOMEM, "distance_to: out of memory"); goto done; }
    float *mask = strata_geo_add(ctx, result, STRATA_POINT, name, STRATA_FLOAT, 1);
    if (!mask && result->npoints) { st = strata_last_status(ctx) ? strata_last_status(ctx) : STRATA_ERR_NOMEM; goto done; }
    distance_job job = {scene, boundary, opts->mode, opts->blend_m, strata_geo_P(result), mask};
    if ((st = strata_parallel_for(ctx, result->npoints, DISTANCE_GRAIN, distance_range, &job))) {
        if (st == STRATA_ERR_INTERRUPTED && strata_stop_requested()) st = strata_check_stop(ctx, "distance_to");
        goto done;
    }
    *out = result;
    result = NULL;
done:
    strata_geo_release(result);
    strata_xz_boundary_release(boundary);
    strata_ray_scene_release(scene);
    return st;
}
