/* Stamping (report chapter 3, "shaping the environment"): "the procedure
 * projects the points of the original terrain onto the target surfaces";
 * 3.1: "the original surface will be projected onto the target and the
 * vertical difference will make up the shape of the terrain ... If they
 * [targets] overlap the closest surface will be used".
 *
 * Per terrain point:
 *  1. Vertical rays both ways (scene.c's strata_ray_scene_vertical, two layers
 *     per side so overlaps can be counted). Any crossing, in either
 *     direction, means the point is inside a target's footprint.
 *  2. Inside: the nearest crossing the mode allows (both: smallest |dy|, an
 *     exact tie to the lower; down: the nearest below; up: the nearest above)
 *     becomes the new height. The mode is also applied as a clamp (down never
 *     raises, up never lowers), which matters only within the ray tolerance.
 *  3. Outside every footprint, within blend_m of an open boundary edge in XZ
 *     (boundary.c's grid): the height moves toward the boundary's height at
 *     the nearest boundary point by w = 1 - smootherstep(d / blend_m). Ken
 *     Perlin's quintic ("Improving Noise", SIGGRAPH 2002) has zero first and
 *     second derivatives at both ends, so the bank leaves the path edge with
 *     w = 1 (no step) and meets the untouched terrain without a crease.
 * Points are independent and the boundary query breaks ties by edge index, so
 * the result does not depend on the thread count. */
#define _POSIX_C_SOURCE 200809L
#include "ray/stamp.h"
#include "ray/scene.h"
#include "ray/boundary.h"
#include <math.h>
#include <string.h>

#define STAMP_GRAIN 1024

enum { POINT_MOVED = 1, POINT_BLENDED = 2, POINT_OVERLAP = 4 };

typedef struct stamp_job {
    const strata_ray_scene *scene;
    const strata_xz_boundary *boundary; /* NULL: no blend */
    float blend_m;
    strata_stamp_mode mode;
    float *P;
    unsigned char *flags;
} stamp_job;

static float smootherstep(float t) {
    t = t < 0.0f ? 0.0f : t > 1.0f ? 1.0f : t;
    return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f);
}

/* The mode as a clamp on the new height. */
static float allowed(strata_stamp_mode mode, float y, float target) {
    if (mode == STRATA_STAMP_DOWN) return target < y ? target : y;
    if (mode == STRATA_STAMP_UP) return target > y ? target : y;
    return target;
}

/* Distinct layers among the crossings the mode looks at. */
static int layer_count(const strata_vertical *v, strata_stamp_mode mode) {
    if (mode == STRATA_STAMP_DOWN) return v->nbelow;
    if (mode == STRATA_STAMP_UP) return v->nabove;
    int n = v->nbelow > v->nabove ? v->nbelow : v->nabove;
    /* the nearest crossings below and above are one layer when the point lies
     * on a surface (both rays start STRATA_RAY_SURFACE_EPS_M behind it) */
    if (v->nbelow && v->nabove && fabsf(v->above[0] - v->below[0]) > STRATA_RAY_LAYER_M) n = v->nbelow + v->nabove;
    return n;
}

static strata_status stamp_range(void *user, size_t begin, size_t end) {
    const stamp_job *job = user;
    for (size_t i = begin; i < end; i++) {
        float *p = job->P + 3 * i, y = p[1], target;
        unsigned char flags = 0;
        strata_vertical v;
        strata_ray_scene_vertical(job->scene, p, 2, &v);
        if (v.nbelow || v.nabove) {
            int have = 0;
            if (job->mode == STRATA_STAMP_BOTH) have = strata_vertical_nearest(&v, y, &target);
            else if (job->mode == STRATA_STAMP_DOWN && v.nbelow) { target = v.below[0]; have = 1; }
            else if (job->mode == STRATA_STAMP_UP && v.nabove) { target = v.above[0]; have = 1; }
            if (have) {
                p[1] = allowed(job->mode, y, target);
                flags |= POINT_MOVED;
            }
            if (layer_count(&v, job->mode) > 1) flags |= POINT_OVERLAP;
        } else if (job->boundary) {
            float d, edge_y;
            /* only boundaries the mode can move toward take part, so a
             * target below does not hide the edge of one above in mode up */
            float lo = job->mode == STRATA_STAMP_UP ? y : -INFINITY, hi = job->mode == STRATA_STAMP_DOWN ? y : INFINITY;
            if (strata_xz_boundary_nearest(job->boundary, p[0], y, p[2], lo, hi, &d, &edge_y)) {
                float w = 1.0f - smootherstep(d / job->blend_m);
                float ny = allowed(job->mode, y, y + w * (edge_y - y));
                if (ny != y) {
                    p[1] = ny;
                    flags |= POINT_BLENDED;
                }
            }
        }
        job->flags[i] = flags;
    }
    return STRATA_OK;
}

/* XZ bounds of a, grown by margin, against those of b. */
static int overlaps_xz(const float amin[3], const float amax[3], float margin, const float bmin[3], const float bmax[3]) {
    return amin[0] - margin <= bmax[0] && amax[0] + margin >= bmin[0] && amin[2] - margin <= bmax[2] &&
           amax[2] + margin >= bmin[2];
}

strata_status strata_stamp(strata_context *ctx, const strata_geo *terrain, const strata_geo *const *targets,
                           size_t ntargets, const strata_stamp_opts *opts, strata_geo **out,
                           strata_stamp_report *report) {
    if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "stamp: missing output");
    *out = NULL;
    strata_stamp_report rep;
    memset(&rep, 0, sizeof rep);
    if (report) *report = rep;
    if (!terrain) return strata_fail(ctx, STRATA_ERR_INVALID, "stamp: missing terrain");
    if (ntargets > 0 && !targets) return strata_fail(ctx, STRATA_ERR_INVALID, "stamp: no target array");
    strata_stamp_opts o = {0.0f, STRATA_STAMP_BOTH};
    if (opts) o = *opts;
    if (!isfinite(o.blend_m) || o.blend_m < 0.0f)
        return strata_fail(ctx, STRATA_ERR_INVALID, "stamp: blend must be finite and >= 0 (got %g)", (double)o.blend_m);
    if (o.mode != STRATA_STAMP_BOTH && o.mode != STRATA_STAMP_DOWN && o.mode != STRATA_STAMP_UP)
        return strata_fail(ctx, STRATA_ERR_INVALID, "stamp: unknown mode %d", (int)o.mode);
    for (size_t t = 0; t < ntargets; t++) {
        if (!targets[t]) return strata_fail(ctx, STRATA_ERR_INVALID, "stamp: target %zu is NULL", t + 1);
        if (targets[t]->kind != STRATA_MESH)
            return strata_fail(ctx, STRATA_ERR_INVALID, "stamp: target %zu is not a mesh", t + 1);
    }
    if (strata_geo_has_nonfinite(terrain, 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "stamp: the terrain has non-finite points");
    strata_status st = strata_progress(ctx, "stamp", 0.0);
    if (st) return st;

    /* A target that cannot reach the terrain is almost always a recipe
     * mistake (wrong units, wrong offset), but not a fatal one: warn. */
    float tmin[3], tmax[3];
    strata_geo_bounds(terrain, tmin, tmax);
    for (size_t t = 0; t < ntargets; t++) {
        float gmin[3], gmax[3];
        strata_geo_bounds(targets[t], gmin, gmax);
        if (targets[t]->nfaces == 0) {
            rep.missed_targets++;
            strata_warn(ctx, "stamp: target %zu of %zu has no faces; it has no effect", t + 1, ntargets);
        } else if (terrain->npoints == 0 || !overlaps_xz(gmin, gmax, o.blend_m, tmin, tmax)) {
            rep.missed_targets++;
            strata_warn(ctx,
                        "stamp: target %zu of %zu (%zu faces, x %.2f..%.2f, z %.2f..%.2f) does not overlap the "
                        "terrain (%zu points, x %.2f..%.2f, z %.2f..%.2f) in XZ; it has no effect",
                        t + 1, ntargets, targets[t]->nfaces, (double)gmin[0], (double)gmax[0], (double)gmin[2],
                        (double)gmax[2], terrain->npoints, (double)tmin[0], (double)tmax[0], (double)tmin[2],
                        (double)tmax[2]);
        }
    }

    strata_ray_scene *scene = NULL;
    strata_xz_boundary *boundary = NULL;
    strata_geo *result = NULL;
    unsigned char *flags = NULL;
    if ((st = strata_ray_scene_new(ctx, targets, ntargets, "stamp", &scene))) goto done;
    if (o.blend_m > 0.0f && (st = strata_xz_boundary_new(ctx, targets, ntargets, o.blend_m, "stamp", &boundary)))
        goto done;
    result = strata_geo_clone(terrain);
    flags = strata_calloc(terrain->npoints ? terrain->npoints : 1, 1);
    float *P = result ? strata_geo_P_write(result) : NULL;
    if (!result || !flags || (!P && terrain->npoints)) {
        st = strata_fail(ctx, STRATA_ERR_NOMEM, "stamp: out of memory");
        goto done;
    }
    stamp_job job = {scene, boundary, o.blend_m, o.mode, P, flags};
    if ((st = strata_parallel_for(ctx, terrain->npoints, STAMP_GRAIN, stamp_range, &job))) {
        if (st == STRATA_ERR_INTERRUPTED && strata_stop_requested()) st = strata_check_stop(ctx, "stamp");
        goto done;
    }
    for (size_t i = 0; i < terrain->npoints; i++) {
        rep.moved += (flags[i] & POINT_MOVED) != 0;
        rep.blended += (flags[i] & POINT_BLENDED) != 0;
        rep.overlapping += (flags[i] & POINT_OVERLAP) != 0;
    }
    if (result->nfaces > 0 && strata_geo_find(result, STRATA_POINT, "N") &&
        (st = strata_geo_compute_normals(ctx, result)))
        goto done;
    if ((st = strata_progress(ctx, "stamp", 1.0))) goto done;
    if (report) *report = rep;
    *out = result;
    result = NULL;
done:
    strata_geo_release(result);
    strata_free(flags);
    strata_xz_boundary_release(boundary);
    strata_ray_scene_release(scene);
    return st;
}
