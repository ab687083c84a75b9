/*
 * Layout rays (report chapter 3 and 3.1): draping curves onto a terrain,
 * stamping terrain onto target surfaces, and distance masks to a surface.
 * All three work with vertical rays (+Y is up) through Embree 3 and are
 * deterministic for any thread count. Each returns a new geometry; inputs are
 * never changed (the result shares every untouched attribute copy-on-write).
 */
#ifndef STRATA_RAY_STAMP_H
#define STRATA_RAY_STAMP_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- projection (runtime/ray/project.c) ----
 * Moves every point of `curve` (any geometry kind; usually a curve) vertically
 * onto the nearest point of `surface` straight above or below it (smallest
 * |dy|; on an exact tie the lower one), then adds offset_dy metres to Y. A point
 * whose vertical line misses the surface keeps its height (the offset is not
 * applied) and is counted in *missed (may be NULL). Other attributes are kept.
 * The caller releases *out. O(n log T) for n points and T triangles. */
strata_status strata_curve_project(strata_context *ctx, const strata_geo *curve, const strata_geo *surface,
                                   float offset_dy, strata_geo **out, size_t *missed);

/* ---- stamping (runtime/ray/stamp.c) ---- */
typedef enum strata_stamp_mode {
    STRATA_STAMP_BOTH = 0,  /* move up or down, onto whichever target is nearer */
    STRATA_STAMP_DOWN = 1,  /* only lower points (targets below them) */
    STRATA_STAMP_UP = 2     /* only raise points (targets above them) */
} strata_stamp_mode;

typedef struct strata_stamp_opts {
    float blend_m;          /* width of the falloff band outside the targets' edges; 0 = none */
    strata_stamp_mode mode;
} strata_stamp_opts;

typedef struct strata_stamp_report {
    size_t moved;           /* points moved fully onto a target (inside its footprint) */
    size_t blended;         /* points moved part of the way (blend band) */
    size_t overlapping;     /* points whose vertical line met more than one target layer (nearest used) */
    size_t missed_targets;  /* targets with no XZ overlap with the terrain (warned, no effect) */
} strata_stamp_report;

/* Stamps `terrain` onto the target meshes (report chapter 3): every terrain
 * point whose vertical line crosses a target moves onto the nearest crossing
 * (smallest |dy|, ties to the lower one), within what `mode` allows. Points
 * outside every target's footprint but within blend_m (horizontal distance)
 * of a target's open boundary move toward the boundary's height there by
 * w = 1 - smootherstep(d / blend_m) (Perlin's quintic 6t^5 - 15t^4 + 10t^3),
 * so w = 1 at the edge (no step) and the slope and curvature fade to 0 at
 * blend_m. Attributes other than P are kept; point "N" is recomputed when the
 * terrain has it and has faces. Targets with no XZ overlap (bounds grown by
 * blend_m) are warned about through strata_warn and counted. opts may be NULL
 * (no blend, both ways); report may be NULL. The caller releases *out. */
strata_status strata_stamp(strata_context *ctx, const strata_geo *terrain, const strata_geo *const *targets,
                           size_t ntargets, const strata_stamp_opts *opts, strata_geo **out,
                           strata_stamp_report *report);

/* ---- distances (runtime/ray/distance.c) ---- */
typedef enum strata_distance_mode {
    STRATA_DISTANCE_VERTICAL = 0, /* |dy| to the surface inside its footprint; outside, the 3D distance to its
                                     nearest open boundary point within blend_m horizontally */
    STRATA_DISTANCE_3D = 1        /* Euclidean distance to the closest point of the surface */
} strata_distance_mode;

typedef struct strata_distance_opts {
    float blend_m;               /* > 0: distance at which the mask reaches 1 */
    strata_distance_mode mode;
    const char *name;            /* point attribute name; NULL = "mask" */
} strata_distance_opts;

/* Writes a float point attribute (name, default "mask") = clamp(d / blend_m, 0, 1)
 * with d the distance of each point to `other` in the chosen mode: 0 on the
 * surface, rising linearly to 1 at blend_m and beyond (linear so range maps and
 * ramps downstream get an unbent input; smooth it there if wanted). Points with
 * nothing within reach get 1. Never NaN. The caller releases *out. */
strata_status strata_distance_to(strata_context *ctx, const strata_geo *geo, const strata_geo *other,
                                 const strata_distance_opts *opts, strata_geo **out);

#ifdef __cplusplus
}
#endif
#endif
