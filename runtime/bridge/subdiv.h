/*
 * strata subdivision: uniform subdivision of a strata_geo mesh with
 * OpenSubdiv 3 (Far: TopologyRefiner + PrimvarRefiner) behind a C ABI
 * (runtime/bridge/subdiv.cpp). Every entry point catches every C++ exception
 * and returns a status with the message in the context.
 *
 * What happens to the data (docs/subdivision.md):
 *  - topology: catmark and bilinear give quads (an n-gon becomes n quads on
 *    the first level), loop needs triangles and gives triangles (4 per face
 *    per level). Orientation is kept.
 *  - boundaries: open borders stay (OpenSubdiv's "edge and corner" boundary
 *    interpolation: boundary edges are infinitely sharp creases and boundary
 *    points with one face are corners); on top of that every border point
 *    where the border turns by more than corner_angle (default 30 degrees)
 *    is an infinitely sharp corner, so the border of an open, flat terrain
 *    grid stays on its border lines and its corners stay put.
 *  - points: the input points come first, in their order (OpenSubdiv's
 *    uniform refinement numbers the children of vertices before the new
 *    edge and face points). Float point attributes (P, masks, colours, point
 *    uv...) are refined with the scheme's weights, like P.
 *  - point "N" (float x3) is not interpolated: it is recomputed on the result
 *    (strata_geo_compute_normals) when the input had it.
 *  - int point attributes: a child of an input point keeps its value; a new
 *    point on an edge or in a face takes, per component, the smallest value
 *    among that edge's or face's points (orientation-free and deterministic;
 *    a 0/1 mark only spreads where every parent had it).
 *  - float vertex (corner) attributes (uv...) are face-varying channels:
 *    corners of one point with identical values are welded, different values
 *    stay seams. Linear in each face by default; smooth_uv smooths them with
 *    the corners kept (FVAR_LINEAR_CORNERS_ONLY). A vertex "N" (float x3) is
 *    re-normalised afterwards. Int vertex attributes are dropped (warning).
 *  - face attributes (int and float, any name: "source", "group:*", ...)
 *    are inherited exactly: each child face has its parent's value.
 *  - detail attributes are shared unchanged.
 *
 * Size: the output is estimated exactly (faces, points, corners) from the
 * input's counts and edge count before anything large is allocated; an
 * estimate past the context's memory cap is refused with the numbers.
 * Deterministic: the same input and options give the same bytes.
 */
#ifndef STRATA_SUBDIV_H
#define STRATA_SUBDIV_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum strata_subdiv_scheme {
    STRATA_SUBDIV_CATMARK = 0,  /* Catmull-Clark: any polygons, quads out */
    STRATA_SUBDIV_LOOP = 1,     /* Loop: triangles only, triangles out */
    STRATA_SUBDIV_BILINEAR = 2  /* split only (points stay on the input faces), quads out */
} strata_subdiv_scheme;

#define STRATA_SUBDIV_MAX_LEVELS 6

typedef struct strata_subdiv_opts {
    int levels;                   /* 1..STRATA_SUBDIV_MAX_LEVELS; 0 = 1 */
    strata_subdiv_scheme scheme;  /* zero = catmark */
    int smooth_uv;                /* non-zero: face-varying attributes smoothed (corners kept) */
    double corner_angle;          /* degrees, 0..180; 0 = 30: border points where the open border
                                     turns by more than this stay fixed (sharp corners); 180 = none
                                     beyond OpenSubdiv's own (border points with one face) */
} strata_subdiv_opts;

typedef struct strata_subdiv_estimate {
    size_t faces, points, corners;  /* exact counts of the result */
    double bytes;                   /* peak memory estimate of the whole operation */
} strata_subdiv_estimate;

typedef struct strata_subdiv_report {
    strata_subdiv_estimate estimate;
    double refine_s;   /* OpenSubdiv topology refinement */
    double build_s;    /* attribute interpolation and building the output mesh */
    int dropped;       /* attributes dropped (each also warned) */
} strata_subdiv_report;

/* Parses "catmark" / "loop" / "bilinear" (also "catmull-clark"). Returns 0 on success. */
int strata_subdiv_scheme_parse(const char *name, strata_subdiv_scheme *out);
const char *strata_subdiv_scheme_name(strata_subdiv_scheme s);

/* Checks the mesh and options and fills the estimate (no refinement). */
strata_status strata_subdiv_estimate_size(strata_context *ctx, const strata_geo *mesh,
                                          const strata_subdiv_opts *o, strata_subdiv_estimate *out);

/* Uniform subdivision: a new mesh in *out; report may be NULL. The input is unchanged. */
strata_status strata_subdivide(strata_context *ctx, const strata_geo *mesh, const strata_subdiv_opts *o,
                               strata_geo **out, strata_subdiv_report *report);

#ifdef __cplusplus
}
#endif
#endif
