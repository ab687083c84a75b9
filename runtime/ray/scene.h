/*
 * A small reusable Embree 3 triangle scene over strata meshes: build once,
 * then cast rays and closest-point queries from any thread. Used by
 * projection, stamping and distances (runtime/ray/project.c, stamp.c,
 * distance.c); the preview renderer could use it too.
 *
 * Conventions shared with preview.c: one device per scene configured with
 * "threads=N" from the context, an error callback that keeps the first
 * message, vertices copied with padding (Embree reads the last vertex with a
 * 16-byte load), the triangulated index buffer shared, RTC_SCENE_FLAG_ROBUST.
 *
 * Determinism: Embree may build a different BVH for another thread count, but
 * a closest hit (smallest t) and a closest point (smallest distance) are the
 * same minimum whatever the traversal order; only which primitive wins an exact
 * tie can change, so callers use heights and distances, never primitive ids.
 */
#ifndef STRATA_RAY_SCENE_H
#define STRATA_RAY_SCENE_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_ray_scene strata_ray_scene;

/* Builds a scene of n meshes (geometry id = index in the array). Meshes
 * without faces (and point clouds, curves) are kept as empty slots. `who`
 * names the caller in error messages ("stamp", "project", ...). Refuses, with
 * the estimate, a scene over the context's memory cap. The meshes are not
 * referenced after the call returns (the scene keeps its own copies / retains).
 * The caller releases *out with strata_ray_scene_release. */
strata_status strata_ray_scene_new(strata_context *ctx, const strata_geo *const *meshes, size_t n,
                                   const char *who, strata_ray_scene **out);
void strata_ray_scene_release(strata_ray_scene *s);

/* Number of triangles in the whole scene (0: every ray misses). */
size_t strata_ray_scene_triangle_count(const strata_ray_scene *s);

/* The nearest hit along org + t dir for t in [tnear, tfar]. Returns 1 and
 * writes *t_hit on a hit (and the geometry id when geom is not NULL), 0 on a
 * miss. dir need not be normalised (t is then in units of |dir|).
 * Thread-safe. */
int strata_ray_scene_cast(const strata_ray_scene *s, const float org[3], const float dir[3], float tnear,
                          float tfar, float *t_hit, unsigned *geom);

/* 1 when anything lies along org + t dir for t in [tnear, tfar]. Thread-safe. */
int strata_ray_scene_occluded(const strata_ray_scene *s, const float org[3], const float dir[3], float tnear,
                              float tfar);

/* The closest point of any triangle to p within radius (Embree's
 * rtcPointQuery with an exact closest-point-on-triangle callback). Returns 1
 * and writes the distance (and the point when closest is not NULL), 0 when no
 * triangle is within radius. Thread-safe. */
int strata_ray_scene_closest(const strata_ray_scene *s, const float p[3], float radius, float *distance,
                             float closest[3]);

/* The closest point as above, with the triangle it lies on: geom is the
 * mesh's index in the scene, prim the triangle's index in that mesh's
 * triangulation (its face index when the mesh is all triangles). An exact tie
 * in distance (a point on an edge or a vertex shared by several triangles)
 * goes to the lowest (geom, prim), so the answer is the same for any thread
 * count or BVH. Thread-safe. */
typedef struct strata_closest_hit {
    float distance;
    float point[3];
    unsigned geom, prim;
} strata_closest_hit;
int strata_ray_scene_closest_prim(const strata_ray_scene *s, const float p[3], float radius,
                                  strata_closest_hit *hit);

/* Surface crossings of the vertical line through a point, nearest first on
 * each side. A crossing within STRATA_RAY_SURFACE_EPS_M of the point counts on
 * both sides (the rays start that far behind the point), so a point lying on a
 * surface always finds it. A second layer on a side is one more than
 * STRATA_RAY_LAYER_M beyond the first: closer crossings (adjacent triangles
 * meeting at an edge) are one layer. */
#define STRATA_RAY_SURFACE_EPS_M 1e-3f
#define STRATA_RAY_LAYER_M 1e-2f
typedef struct strata_vertical {
    int nbelow, nabove;         /* 0, 1 or 2 */
    float below[2], above[2];   /* heights (Y) of the crossings */
} strata_vertical;
/* Casts up to `layers` (1 or 2) rays down and up from p. Thread-safe. */
void strata_ray_scene_vertical(const strata_ray_scene *s, const float p[3], int layers, strata_vertical *v);
/* The nearest crossing's height (smallest |dy|; an exact tie goes to the lower
 * one). Returns 0 when there is none. */
int strata_vertical_nearest(const strata_vertical *v, float y, float *height);

/* Closest point on triangle abc to p (Ericson, "Real-Time Collision
 * Detection", 2005, section 5.1.5). Exposed for tests. */
void strata_closest_point_on_triangle(const float p[3], const float a[3], const float b[3], const float c[3],
                                      float out[3]);

#ifdef __cplusplus
}
#endif
#endif
