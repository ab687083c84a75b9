/*
 * The open boundary of target surfaces seen from above: every edge used by
 * exactly one face, projected to the XZ plane (keeping its heights), in a
 * uniform grid for "nearest boundary point within r" queries. Stamping blends
 * terrain toward it outside a target's footprint (stamp.c); distances use it
 * in the vertical mode (distance.c).
 */
#ifndef STRATA_RAY_BOUNDARY_H
#define STRATA_RAY_BOUNDARY_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_xz_boundary strata_xz_boundary;

/* Collects the boundary edges of n meshes (non-meshes contribute nothing) and
 * indexes them for queries of radius up to `radius` metres (> 0). The caller
 * releases *out. O(E log E) for E corners, plus the grid. */
strata_status strata_xz_boundary_new(strata_context *ctx, const strata_geo *const *meshes, size_t n, float radius,
                                     const char *who, strata_xz_boundary **out);
void strata_xz_boundary_release(strata_xz_boundary *b);
size_t strata_xz_boundary_edge_count(const strata_xz_boundary *b);
/* The boundary edges of mesh i (before indexing), for reports. */
size_t strata_xz_boundary_edges_of(const strata_xz_boundary *b, size_t mesh);

/* The nearest boundary point to (x, z) in XZ within the indexed radius whose
 * height lies in [min_y, max_y] (pass -INFINITY, INFINITY for any): returns 1
 * with its horizontal distance and the boundary's height there (linear along
 * the edge), 0 when none is that close. An exact tie in distance goes to the
 * height nearest y (the report's "closest surface"), then to the lowest edge
 * index, so the answer does not depend on the grid or the thread count.
 * Thread-safe. */
int strata_xz_boundary_nearest(const strata_xz_boundary *b, float x, float y, float z, float min_y, float max_y,
                               float *distance_xz, float *height);

#ifdef __cplusplus
}
#endif
#endif
