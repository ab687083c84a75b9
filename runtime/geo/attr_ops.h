/*
 * Attribute maths that needs the mesh's connectivity (report chapter 6, the
 * mask chain: "AO to the power 7, smoothed, times clamp(N.y, 0, 1), minus
 * the walls", and "recognises sharp corners facing outwards"): smoothing a
 * point attribute over the edges, signed mean curvature, slope and height.
 * Every function reads a mesh and writes npoints (x components) floats into a
 * caller-owned array; none changes the mesh. Results are the same for any
 * thread count (each point is computed alone, its sums in a fixed order).
 */
#ifndef STRATA_GEO_ATTR_OPS_H
#define STRATA_GEO_ATTR_OPS_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Valid when zero-initialised: 0 iterations copy the input. */
typedef struct strata_smooth_opts {
    int iterations;  /* Jacobi sweeps, >= 0 */
    float strength;  /* 0..1: how far a sweep moves a value towards its neighbours' mean */
} strata_smooth_opts;

/* Smooths per-point values (npoints x components floats, components 1..4)
 * over the mesh's edges (the sides of its polygons; a point's neighbours are
 * the points it shares an edge with, each counted once). Every iteration is
 * one Jacobi sweep of the uniform "umbrella" Laplacian,
 *     v_i <- v_i + strength * (mean_{j in N(i)} v_j - v_i),
 * every point reading the previous sweep's values (Taubin, "A Signal
 * Processing Approach to Fair Surface Design", SIGGRAPH 1995, eq. 4 with
 * uniform weights). Points without a neighbour keep their value. `out` may be
 * `in`. O(iterations x corners) time, O(corners + npoints x components) memory. */
strata_status strata_smooth_point_values(strata_context *ctx, const strata_geo *mesh, const float *in,
                                         int components, const strata_smooth_opts *o, float *out);

typedef struct strata_curvature_report {
    double min, max, mean;  /* 1/m, over every point (0 for an empty mesh) */
    size_t boundary_points; /* points on an open edge (they get the one-sided estimate) */
} strata_curvature_report;

/* Signed mean curvature H per point, in 1/m, from the cotangent
 * Laplace-Beltrami operator with mixed Voronoi areas (Meyer, Desbrun,
 * Schroeder, Barr, "Discrete Differential-Geometry Operators for Triangulated
 * 2-Manifolds", VisMath 2002 / 2003): the mean curvature normal K(x_i) =
 * 1 / (2 A_mixed) sum_j (cot a_ij + cot b_ij)(x_i - x_j), H = |K| / 2 with the
 * sign of K . N: positive where the surface bulges out along its normal (a
 * sphere with outward normals: +1/r; a ridge, a ledge's lip), negative where
 * it is concave (a crevice, a wall's foot), 0 on a plane; a cylinder gives
 * 1/(2r). N is the point attribute "N" when the mesh has one (float x3), else
 * area-weighted normals. Polygons are fan-triangulated. Points on an open edge
 * get the one-sided estimate K . N / 2 (the normal part of the half umbrella:
 * its tangential part is the missing boundary term, not curvature), so an open
 * plane is 0 up to its rim. Degenerate triangles add nothing; cotangents are
 * clamped to [-cot 1 deg, cot 1 deg] so slivers cannot dominate. Then
 * `smooth_iterations` sweeps of strata_smooth_point_values at strength 0.5.
 * out has npoints floats; rep may be NULL. */
strata_status strata_mean_curvature(strata_context *ctx, const strata_geo *mesh, int smooth_iterations,
                                    float *out, strata_curvature_report *rep);

/* Per point: the angle in degrees between N (the "N" point attribute, else
 * area-weighted normals) and +Y: 0 on flat ground, 90 on a wall, 180 under a
 * ceiling. A zero normal gives 0. out has npoints floats. */
strata_status strata_slope_deg(strata_context *ctx, const strata_geo *mesh, float *out);

/* Per point: (P.y - min_y) / (max_y - min_y) clamped to [0, 1]. An empty
 * range (max_y == min_y, e.g. the bounds of a flat mesh) gives 0 everywhere;
 * max_y < min_y or a non-finite bound is STRATA_ERR_INVALID. out has npoints
 * floats. Works on any geometry with points. */
strata_status strata_height01(strata_context *ctx, const strata_geo *mesh, double min_y, double max_y, float *out);

#ifdef __cplusplus
}
#endif
#endif
