/*
 * Ambient occlusion and a sun term per point (report chapter 6, the
 * "lighting pass"), with Embree occlusion rays (runtime/ray/scene.h).
 */
#ifndef STRATA_RAY_AO_H
#define STRATA_RAY_AO_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_ao_opts {
    int rays;          /* per point, >= 1 */
    float distance;    /* metres a ray looks for an occluder */
    float bias;        /* metres the ray starts off the surface, along the normal */
    uint64_t seed;
} strata_ao_opts;

/* Per point of mesh: the fraction of `rays` cosine-weighted hemisphere rays
 * (around the point normal "N", computed when missing) that reach `distance`
 * unblocked: 1 is open sky, 0 fully enclosed. Directions come from the
 * counter-based RNG keyed by seed, point and ray, and each result is a count
 * of boolean hits, so out[] is the same for any thread count. out has
 * npoints floats. Occluders: the mesh itself and the `others` meshes. */
strata_status strata_ambient_occlusion(strata_context *ctx, const strata_geo *mesh, const strata_geo *const *others,
                                       size_t nothers, const strata_ao_opts *o, float *out, uint64_t *rays_cast);

/* Per point: max(0, N . sun) (sun: the direction towards the sun, any length),
 * times 0 when shadows and a ray towards the sun is blocked within distance
 * (by the mesh or one of `others`). */
strata_status strata_sun_light(strata_context *ctx, const strata_geo *mesh, const strata_geo *const *others,
                               size_t nothers, const float sun[3], int shadows, float distance, float bias, float *out);

#ifdef __cplusplus
}
#endif
#endif
