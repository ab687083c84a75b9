/*
 * Reduction of a triangle mesh to a triangle budget (report 5.2, the two
 * PolyReduce passes): quadric error edge collapses (Garland & Heckbert,
 * "Surface Simplification Using Quadric Error Metrics", SIGGRAPH 1997) whose
 * cost is scaled by a per-point importance weight, on flat arrays (see
 * reduce.c for why not OpenMesh's DecimaterT, with numbers).
 *
 * Collapses are half-edge collapses: a point is removed onto one of its
 * neighbours, which keeps its position. So every output point is an input
 * point, bit for bit, with all its attributes; surviving faces keep their
 * face attributes; nothing is interpolated and nothing drifts.
 */
#ifndef STRATA_GEO_REDUCE_H
#define STRATA_GEO_REDUCE_H

#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_reduce_opts {
    size_t target;           /* triangles to keep; 0: use ratio */
    double ratio;            /* fraction of the triangles to keep, used when target == 0 */
    const float *weight;     /* per-point importance >= 0 (npoints), NULL: 1 everywhere */
    int keep_boundary;       /* 1: points on open edges never move or go */
    int keep_groups;         /* 1: points on a border between faces of different
                                "source" / "group:*" values only slide along it */
    double max_error;        /* metres (the square root of the quadric error); 0: no limit */
    double regularize;       /* adds this times the squared edge length to each cost (before the
                                weight): 0 is pure quadric error; a little evens out triangle
                                sizes and lets the weight act on flat ground too */
} strata_reduce_opts;

typedef struct strata_reduce_report {
    size_t faces_before, faces_after;
    size_t points_before, points_after;
    double max_error;        /* metres: the largest collapse cost taken (sqrt of the quadric error) */
    int passes;              /* collapse passes run */
    int stopped_by_error;    /* 1: max_error, not the target, ended the reduction */
    int target_met;          /* 1: the target (or one less) was reached */
} strata_reduce_report;

/* Reduces a triangle mesh (polygons are refused: triangulate first). Refuses
 * a mesh with non-manifold edges, naming one edge's points. No collapse flips a
 * face normal (more than 90 degrees) or makes an edge non-manifold (the link
 * condition, Dey et al. 1999). Deterministic for any thread count. */
strata_status strata_mesh_reduce(strata_context *ctx, const strata_geo *mesh, const strata_reduce_opts *o,
                                 strata_geo **out, strata_reduce_report *report);

#ifdef __cplusplus
}
#endif
#endif
