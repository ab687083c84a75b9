/*
 * Fusing points after meshing (report 3.4 "Topology": "a fuse is set to
 * average the positions on half the conversions division size, merging all
 * vertices that are closer than half an appropriate sized polygon together"),
 * and the point/face remapping it shares with keep_sourced (runtime/ray/keep_sourced.c).
 */
#ifndef STRATA_GEO_FUSE_H
#define STRATA_GEO_FUSE_H

#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_fuse_report {
    size_t merged_points;   /* input points minus output points */
    size_t removed_faces;   /* faces left with fewer than 3 distinct corners */
    size_t removed_corners; /* repeated consecutive corners dropped from surviving polygons */
    float distance_m;       /* the distance used (the default when 0 was asked for) */
} strata_fuse_report;

/* Merges points at most distance_m apart that are joined by an edge, or
 * that both lie on open edges (a weld of split seams or a triangle soup),
 * transitively (a chain of such points is one cluster). Two points that share
 * no edge and lie inside a surface never merge: across a thin gap that would
 * join surfaces that must stay apart. A merge that would leave an edge used by
 * more than two faces is undone (its clusters stay apart, and the rest is
 * fused again, up to 32 rounds), so fusing never adds non-manifold edges.
 * distance_m == 0 means the default: half the median edge length.
 * Deterministic: clusters come from union-find whose root is always the
 * lowest point index (boundary pairs from a sorted cell grid, cell =
 * distance); output points are numbered in the order of their lowest input point.
 *  - position and every float point attribute: the cluster's mean, summed in
 *    double in input index order; int point attributes: the lowest index's value;
 *  - faces: corners re-indexed, repeated consecutive corners dropped (cyclic),
 *    faces left with fewer than 3 distinct points removed; vertex and face
 *    attributes follow the surviving corners and faces; detail attributes kept.
 * Unused points are kept (fusing does not delete geometry).
 * Cost: O(n log n) per round plus the boundary pairs in neighbouring cells. */
strata_status strata_mesh_fuse(strata_context *ctx, const strata_geo *mesh, float distance_m, strata_geo **out,
                               strata_fuse_report *report);

/* Mean and median length of the face edges (each face's consecutive corner
 * pairs, so an edge shared by two faces counts twice). Either output may be
 * NULL. Fails on a mesh without faces. */
strata_status strata_mesh_edge_lengths(strata_context *ctx, const strata_geo *mesh, double *mean, double *median);

/* Rebuilds a mesh on a new point set: point_map[i] is the new index of input
 * point i (or UINT32_MAX: dropped, then no kept face may use it); float point
 * attributes are averaged over the input points mapped to each new point (in
 * input order), int ones taken from the lowest such point. keep_face[f] == 0
 * drops face f (NULL keeps all); keep_corner[c] == 0 drops corner c (NULL
 * keeps all). Every kept face must keep at least 3 corners. Vertex, face and
 * detail attributes follow what is kept. */
strata_status strata_mesh_remap(strata_context *ctx, const strata_geo *mesh, const uint32_t *point_map,
                                size_t new_npoints, const unsigned char *keep_face,
                                const unsigned char *keep_corner, strata_geo **out);

#ifdef __cplusplus
}
#endif
#endif
