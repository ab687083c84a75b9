/* Draping curves onto a surface with vertical rays: report 3.1.1, "an option
 * is available to project the curves onto the landscape ... This projection
 * can be offset by any amount in Y". Each point goes to the nearest surface
 * crossing straight above or below it, so a curve drawn under an overhang
 * drapes onto the layer it was drawn nearest to instead of the top-most one.
 * Points are independent: fixed chunks of strata_parallel_for, one status
 * byte each, counted in order afterwards (deterministic for any thread count). */
#define _POSIX_C_SOURCE 200809L
#include "ray/stamp.h"
#include "ray/scene.h"
#include <math.h>

#define PROJECT_GRAIN 1024

typedef struct project_job {
    const strata_ray_scene *scene;
    float *P;
    float offset_dy;
    unsigned char *missed;
} project_job;

static strata_status project_range(void *user, size_t begin, size_t end) {
    const project_job *job = user;
    for (size_t i = begin; i < end; i++) {
        float *p = job->P + 3 * i, h;
        strata_vertical v;
        strata_ray_scene_vertical(job->scene, p, 1, &v);
        if (strata_vertical_nearest(&v, p[1], &h)) p[1] = h + job->offset_dy;
        else job->missed[i] = 1;
    }
    return STRATA_OK;
}

strata_status strata_curve_project(strata_context *ctx, const strata_geo *curve, const strata_geo *surface,
                                   float offset_dy, strata_geo **out, size_t *missed) {
    if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "project: missing output");
    *out = NULL;
    if (missed) *missed = 0;
    if (!curve || !surface) return strata_fail(ctx, STRATA_ERR_INVALID, "project: missing curve or surface");
    if (surface->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "project: the surface must be a mesh");
    if (!isfinite(offset_dy)) return strata_fail(ctx, STRATA_ERR_INVALID, "project: offset must be finite");
    if (strata_geo_has_nonfinite(curve, 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "project: the curve has non-finite points");

    strata_ray_scene *scene = NULL;
    strata_status st = strata_ray_scene_new(ctx, &surface, 1, "project", &scene);
    if (st) return st;
    strata_geo *result = strata_geo_clone(curve);
    unsigned char *flags = strata_calloc(curve->npoints ? curve->npoints : 1, 1);
    float *P = result ? strata_geo_P_write(result) : NULL;
    if (!result || !flags || (!P && curve->npoints)) {
        st = strata_fail(ctx, STRATA_ERR_NOMEM, "project: out of memory");
        goto done;
    }
    project_job job = {scene, P, offset_dy, flags};
    if ((st = strata_parallel_for(ctx, curve->npoints, PROJECT_GRAIN, project_range, &job))) goto done;
    size_t n_missed = 0;
    for (size_t i = 0; i < curve->npoints; i++) n_missed += flags[i];
    if (missed) *missed = n_missed;
    *out = result;
    result = NULL;
done:
    strata_geo_release(result);
    strata_free(flags);
    strata_ray_scene_release(scene);
    return st;
}
