/*
 * Rule-based scattering (report chapter 6.2): instances drawn on a mesh's
 * triangles by area times an interpolated density, thinned to a minimum
 * distance, rule after rule so that big vegetation takes the best places and
 * pushes the small away. Also placement along curves (the report's railroad
 * planks) and proxy meshes for previews.
 *
 * The result is a point cloud (STRATA_POINTS) with point attributes
 *   P      float x3  position on the surface
 *   N      float x3  the surface normal there (unit)
 *   up     float x3  where the asset's up axis (+Y) goes: N, +Y or a slerp between
 *   roll   float x1  degrees about `up` (applied first, about the asset's +Y)
 *   orient float x4  quaternion (x, y, z, w) from asset space to world space:
 *                    q_align(+Y -> up) * q_roll(+Y, roll) (FORMATS.md)
 *   scale  float x1  uniform scale
 *   asset  int x1    index into the asset names, rule int x1 likewise
 *   id     int x1    0, 1, 2 ... in output order
 * and int detail attributes "asset:<name>" and "rule:<name>" whose values are
 * the indices (the name tables; face groups use the same naming scheme).
 *
 * Determinism and tiling: every candidate is keyed by its triangle's three
 * corner positions (bit patterns, in a canonical order) and its number within
 * the triangle; its position, acceptance, priority, scale, roll and asset come
 * from the counter-based RNG under that key and the rule's seed. Nothing
 * depends on triangle order, thread count or the other rules' instance counts.
 * Thinning is greedy in the candidates' random priority order (random
 * sequential adsorption): whether a candidate survives depends only on
 * candidates within a few radii, so a tile carrying a margin of a few radii
 * gets the instances of the whole level in its core.
 */
#ifndef STRATA_GEO_SCATTER_H
#define STRATA_GEO_SCATTER_H

#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum strata_roll_mode { STRATA_ROLL_RANDOM = 0, STRATA_ROLL_FIXED = 1 } strata_roll_mode;

typedef struct strata_scatter_rule {
    const char *name;
    const float *density;   /* per point of the mesh: instances per m^2 (>= 0), or NULL for `density_const` */
    float density_const;
    double radius;          /* minimum distance between this rule's own instances (0: none) */
    const double *avoid;    /* avoid[k] for every earlier rule k (k < this rule's index): metres, 0 none; may be NULL */
    uint64_t seed;
    float scale_min, scale_max;
    float align;            /* 0: up = +Y (world), 1: up = N (normal), between: slerp */
    strata_roll_mode roll_mode;
    float roll_deg;         /* STRATA_ROLL_FIXED */
    int nassets;            /* >= 1 */
    const int *assets;      /* global asset indices */
    const double *weights;  /* nassets weights > 0 */
} strata_scatter_rule;

typedef struct strata_scatter_stats {
    double area;            /* m^2 of triangles with a non-zero density */
    double expected;        /* sum of area * density over the surface: instances before thinning */
    size_t candidates;      /* drawn and kept by the density */
    size_t removed_radius;  /* too close to an instance of the same rule */
    size_t removed_avoid;   /* too close to an earlier rule's instance */
    size_t placed;
} strata_scatter_stats;

/* Scatters nrules rules (in this order: the caller sorts them by priority) on
 * mesh. asset_names / rule names become the name tables (nasset_names entries;
 * rule k is "rule:<rules[k].name>" = k). keep: names of mesh attributes copied
 * onto the instances (point floats interpolated barycentrically, point ints
 * from the nearest corner, face attributes from the triangle); NULL-terminated
 * or NULL. max_instances caps the candidates (the estimate is checked before
 * anything is allocated). stats: nrules entries or NULL. */
strata_status strata_scatter(strata_context *ctx, const strata_geo *mesh, const strata_scatter_rule *rules,
                             int nrules, const char *const *asset_names, int nasset_names,
                             const char *const *keep, double max_instances, strata_geo **out,
                             strata_scatter_stats *stats);

typedef struct strata_place_opts {
    double spacing;         /* metres between instances along the curve */
    double offset[3];       /* in the curve's frame: right, up, along */
    int align_world;        /* up = +Y and forward = the tangent made horizontal, instead of the curve's frame */
    uint64_t seed;
    float scale_min, scale_max;
    strata_roll_mode roll_mode;
    float roll_deg;
    int nassets;
    const double *weights;  /* nassets weights > 0 */
} strata_place_opts;

/* Instances every `spacing` metres along a curve (ends included), oriented by
 * the curve's rotation-minimising frame and its tilt: the asset's +Y on the
 * frame's up, its +Z along the direction of travel. Same attributes as
 * strata_scatter (N is the frame's up) with the one rule "rule:<rule_name>";
 * the random numbers are keyed by the seed and the point number. */
strata_status strata_place_along(strata_context *ctx, const strata_geo *curve, const strata_place_opts *o,
                                 const char *rule_name, const char *const *asset_names, strata_geo **out);

/* An asset's placement (the asset table of the export issue, FORMATS.md):
 * the axis of the asset's own space that goes onto the instance's `up`, a
 * rotation applied to the asset first (a fix-up of how it was modelled), a
 * pivot offset in metres along `up` (negative sinks it) and a scale range. */
typedef struct strata_asset_spec {
    double up[3];         /* unit vector, asset space */
    double offset[4];     /* unit quaternion (x, y, z, w) applied before everything */
    double pivot;
    double scale_min, scale_max;
} strata_asset_spec;

/* For every instance of `points` (attributes P, up, roll, scale, asset, id):
 *   orient = q_align(a -> up) * q_roll(a, roll) * offset    (a: the asset's up axis)
 *   P'     = P + pivot * up
 *   scale' = scale * (min + (max - min) * u),  u from the RNG keyed by the
 *            instance's position bits and `seed` (so a tile gets the same value)
 * into q (4 floats each), pos (3) and scale_out (1). specs indexed by the
 * "asset" attribute; an instance whose asset has no spec is an error. */
strata_status strata_instances_resolve(strata_context *ctx, const strata_geo *points, const strata_asset_spec *specs,
                                       int nspecs, uint64_t seed, float *q, float *pos, float *scale_out);

/* Recomputes "orient" from "up" and "roll" (after a recipe set its own roll). */
strata_status strata_scatter_orient(strata_context *ctx, strata_geo *points);

typedef enum strata_proxy_shape { STRATA_PROXY_CONE = 0, STRATA_PROXY_SPHERE = 1, STRATA_PROXY_BOX = 2 } strata_proxy_shape;

typedef struct strata_proxy_style {
    strata_proxy_shape shape;
    float width, height;    /* metres at scale 1 */
    float depth;            /* boxes and spheres: metres along z (0: the width) */
    float colour[3];        /* linear RGB, written to "Cd" */
} strata_proxy_style;

/* A triangle mesh with one small shape per instance (styles indexed by the
 * "asset" attribute; nstyles >= 1, out-of-range assets use style 0), placed
 * by orient, scale and P: cones for trees, spheres for shrubs, boxes for rocks. */
strata_status strata_scatter_proxies(strata_context *ctx, const strata_geo *points, const strata_proxy_style *styles,
                                     int nstyles, strata_geo **out);

/* Instances of several point clouds in one (S.merge_instances): the point
 * attributes every input has (same type and size) are kept; the "asset" and
 * "rule" indices are remapped onto the union of the inputs' name tables (names
 * in order of first appearance); "id" becomes 0, 1, ... in output order. */
strata_status strata_points_merge(strata_context *ctx, const strata_geo *const *in, size_t n, strata_geo **out);

/* The instances with keep[i] != 0 (npoints entries), their attributes and
 * name tables kept (ids too: a subset keeps its ids). */
strata_status strata_points_keep(strata_context *ctx, const strata_geo *p, const unsigned char *keep, strata_geo **out);

/* One proxy shape in an asset's own space, standing along `up` (unit),
 * coloured; what an export uses as the asset's mesh when it has no file. */
strata_status strata_proxy_mesh(strata_context *ctx, const strata_proxy_style *style, const double up[3], strata_geo **out);

#ifdef __cplusplus
}
#endif
#endif
