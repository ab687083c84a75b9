/*
 * Cutting a level into tiles (issue 13; ../shared/design/SCALE-OUT.md): a
 * triangle mesh is split exactly along the lines x = origin_x + k * size and
 * z = origin_z + k * size (Y is up), so every tile's border is straight, and
 * a point cloud of instances is split into the same cells.
 *
 * The promise is that tiles meet without cracks: a point on a tile border is
 * computed from the cut edge's two end points taken in a canonical order
 * (their position bits), so two triangles that share the edge - by index, or
 * only by position as across a UV seam or in a triangle soup - make the same
 * point bit for bit, and every neighbouring tile holds an exact twin of it.
 *
 * Lines are at float positions: line k is (float)(origin + k * size). A tile
 * (ix, iz) is the half-open cell [line ix, line ix+1) x [line iz, line iz+1).
 * Messages start with "tiles: ".
 */
#ifndef STRATA_GEO_TILES_H
#define STRATA_GEO_TILES_H

#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_tiles_opts {
    double size_m;     /* tile edge length, > 0 */
    double origin[2];  /* x, z of the corner of tile (0, 0) */
    double snap_m;     /* >= 0 and < size / 4: a point this near a line moves onto it
                          (raised to a few float steps at the level's coordinates) */
} strata_tiles_opts;

/* One tile of a result: its cell and its geometry (owned by the array). */
typedef struct strata_tile {
    int64_t ix, iz;
    double min[2], max[2];  /* {x, z} of the cell's corners (the float line positions) */
    strata_geo *geo;
} strata_tile;

typedef struct strata_tiles_report {
    size_t split_faces;     /* triangles cut by a line (both passes: X lines, then Z lines) */
    size_t new_points;      /* points made where an edge crosses a line */
    size_t snapped_points;  /* points moved onto a line (within the snap distance) */
    double snap_m;          /* the snap distance used */
} strata_tiles_report;

/* The position of line k: (float)(origin + k * size), as a double. */
double strata_tile_line(double origin, double size, int64_t k);

/* Cuts a mesh into tiles. Polygons are triangulated first (strata_geo_triangulate).
 * Every triangle that crosses a line is split along it into convex pieces,
 * each triangulated as the fan with the largest smallest triangle; the pieces
 * go to the cell they lie in. A triangle lying on a line (a wall in the plane
 * x = line k) goes to the cell on the line's + side, as the half-open cells say.
 *  - a new point on an edge: t = (line - A) / (B - A) along the axis, with A, B
 *    the edge's end points ordered by their position bits; P = A + t (B - A) in
 *    double with the cut coordinate set to the line exactly; float point
 *    attributes interpolated at t, int ones taken from the nearer end (A at
 *    t = 0.5); "N" (float x3) renormalised. Vertex (corner) attributes the
 *    same way along the corner's edge; face attributes (source, group:*)
 *    copied to every piece; detail attributes shared by every tile.
 *  - a point closer than the snap distance to a line (along the axis) is moved
 *    onto it first: so no cut lands within that distance of an existing
 *    point, and the decision depends on the point's position alone.
 * The result is *out (ntiles tiles, in the order iz, then ix; cells without a
 * triangle are omitted), freed with strata_tiles_free. Each tile's points keep
 * their order (input points first, then the new ones). Deterministic and
 * single-threaded: the same input gives the same bytes. Cost O(n + pieces)
 * plus a sort of the faces by cell; the size is estimated and checked against
 * the memory cap before each pass. An empty mesh gives no tiles. */
strata_status strata_mesh_tiles(strata_context *ctx, const strata_geo *mesh, const strata_tiles_opts *o,
                                strata_tile **out, size_t *ntiles, strata_tiles_report *report);

/* Splits a point cloud (or the points of any geometry, faces ignored) into the
 * same cells: each point goes to the cell whose half-open core holds its x and
 * z (no snapping), so every point is in exactly one tile. Point attributes
 * follow their points (in order); detail attributes (name tables such as
 * "asset:<name>") are shared by every tile. Order and omission as
 * strata_mesh_tiles; the result's geometry has the input's kind (points). */
strata_status strata_points_tiles(strata_context *ctx, const strata_geo *points, const strata_tiles_opts *o,
                                  strata_tile **out, size_t *ntiles);

/* Releases every tile's geometry and the array; NULL is a no-op. */
void strata_tiles_free(strata_tile *tiles, size_t ntiles);

#ifdef __cplusplus
}
#endif
#endif
