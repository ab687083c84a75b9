/*
 * Closed primitives: box, sphere, torus. Each is a closed, 2-manifold,
 * outward-oriented quad mesh (positive strata_geo_signed_volume) with point
 * "N" (float x3) and vertex (corner) "uv" (float x2), ready for subdivision
 * (runtime/bridge/subdiv.h). Zeroed options mean the defaults; negative,
 * NaN or infinite sizes and out-of-range counts are refused by name, and the
 * output size is checked against the context's memory cap before allocating.
 */
#ifndef STRATA_PRIMITIVES_H
#define STRATA_PRIMITIVES_H

#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

#define STRATA_PRIM_MAX_DIVISIONS 65535

typedef struct strata_box_opts {
    float size[3];     /* metres per axis, > 0; 0 = 1 */
    float center[3];
    int divisions[3];  /* quads per edge along X, Y, Z, 1..65535; 0 = 1 */
} strata_box_opts;
/* An axis-aligned box; each side is a grid of quads with uv 0..1 over the
 * side. N: area-weighted point normals (diagonal at edges and corners). */
strata_status strata_box(strata_context *ctx, const strata_box_opts *o, strata_geo **out);

typedef struct strata_sphere_opts {
    float radius;      /* metres, > 0; 0 = 1 */
    float center[3];
    int segments;      /* quads along each edge of the underlying cube, 1..65535; 0 = 8
                          (6 * segments^2 faces, 4 * segments edges around the equator) */
} strata_sphere_opts;
/* A quad sphere: a cube of segments^3 lattice whose surface points are
 * pushed onto the sphere through the equal-angle map tan(pi/4 * t) (cells
 * more even than a plain normalised cube). No poles, no degenerate faces.
 * uv: 0..1 over each of the six cube sides. N: exact radial normal. */
strata_status strata_sphere(strata_context *ctx, const strata_sphere_opts *o, strata_geo **out);

typedef struct strata_torus_opts {
    float major;       /* ring radius (centre to tube centre), m, > 0; 0 = 1 */
    float minor;       /* tube radius, m, 0 < minor < major; 0 = major / 4 */
    float center[3];
    int segments;      /* quads around the ring (around +Y), 3..65535; 0 = 32 */
    int rings;         /* quads around the tube, 3..65535; 0 = 16 */
} strata_torus_opts;
/* A torus around the +Y axis. uv: u around the ring, v around the tube, 0..1
 * with a seam (corner attribute). N: exact normal of the tube. */
strata_status strata_torus(strata_context *ctx, const strata_torus_opts *o, strata_geo **out);

#ifdef __cplusplus
}
#endif
#endif
