/*
 * Regional carving (issue 14; lua/strata/ops_carve.lua is S.carve): a level's
 * ground is a heightfield, and only the few regions around tunnels, arches
 * and overhangs need a signed distance volume. Each region's volume is meshed
 * and stitched into the ground along the region's rectangle, whose sides lie
 * on the ground's own grid lines, so the ground outside keeps its triangles
 * bit for bit and no ground triangle is cut.
 *
 * Two pieces live here:
 *  - the heightfield grid a ground mesh is (strata_hgrid): detected from the
 *    mesh itself (a rectilinear grid of lines in X and Z, points moved only in
 *    Y, two triangles per cell), and a patch of it over any range of cells,
 *    extended past the ground's border with the border's heights (a skirt), so
 *    a region at the level's edge has no extrusion rim inside the level;
 *  - the stitch: the region's surface clipped exactly to the rectangle, the
 *    ground's faces inside it removed, and the two joined along the sides into
 *    one manifold surface with shared seam points.
 * Messages start with "carve: ".
 */
#ifndef STRATA_GEO_CARVE_H
#define STRATA_GEO_CARVE_H

#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A ground mesh as a grid: nx lines in X at X[0] < ... < X[nx-1] (the points'
 * float x, widened), nz lines in Z likewise; point[i + nx * k] is the mesh
 * point at line crossing (i, k); diag[c] for cell c = i + (nx - 1) * k is 0
 * when the cell's two triangles share the diagonal (i, k)-(i+1, k+1), 1 when
 * they share (i+1, k)-(i, k+1). */
typedef struct strata_hgrid {
    size_t nx, nz;
    double *X, *Z;
    uint32_t *point;
    unsigned char *diag;
} strata_hgrid;

/* Detects the grid of a triangle mesh: every point on a line crossing, one
 * point per crossing, two triangles per cell and nothing else. Fails with
 * STRATA_ERR_INVALID and a message saying what does not fit (the first point
 * or face, numbered from 1) when the mesh is not such a grid. O(n log n). */
strata_status strata_hgrid_detect(strata_context *ctx, const strata_geo *mesh, strata_hgrid *out);
void strata_hgrid_free(strata_hgrid *g);

/* The line positions of line index i (X when axis 0, Z when 1), also past the
 * grid: lines go on at the spacing of the last cell on that side. */
double strata_hgrid_line(const strata_hgrid *g, int axis, int64_t i);

/* A grid mesh over the lines i0..i1 (X) and k0..k1 (Z), which may reach past
 * the ground's grid: inside it the triangles are the ground's own (same
 * points, same diagonals, bit for bit); outside, the heights of the nearest
 * border point (a flat skirt). Faces face +Y. Point attribute P only. */
strata_status strata_hgrid_patch(strata_context *ctx, const strata_geo *mesh, const strata_hgrid *g, int64_t i0,
                                 int64_t i1, int64_t k0, int64_t k1, strata_geo **out);

typedef struct strata_stitch_opts {
    float rect[4];     /* x0, z0, x1, z1: the region, on lines of the ground (x0 < x1, z0 < z1) */
    int stitch[4];     /* sides x = x0, x = x1, z = z0, z = z1: 1 joins the side to the ground,
                          0 only clips the region there (the side is the ground's own border) */
    double snap_m;     /* region points nearer than this to a side move onto it before the clip,
                          and region seam points nearer than this to a ground seam point merge with it */
    const char *terrain; /* when the ground has no face attribute "source": the name of its faces'
                            source (source 1, group:<terrain> = 1) */
} strata_stitch_opts;

typedef struct strata_stitch_report {
    size_t removed_faces;  /* ground faces inside the rectangle */
    size_t region_faces;   /* faces of the clipped region kept */
    size_t seam_points;    /* points on the stitched sides */
    size_t merged_points;  /* region seam points merged with a ground seam point */
    size_t split_faces;    /* faces split so that both sides share every seam point */
    double max_seam_dy;    /* the largest vertical move of a region seam point onto the ground */
} strata_stitch_report;

/* Joins `region` (a triangle mesh reaching past the rectangle, e.g. a meshed
 * volume) into `ground` (a triangle mesh whose faces do not cross the
 * rectangle's sides: a grid, or a grid with earlier regions stitched in):
 *  1. region points within snap_m of a side move onto it; every region
 *     triangle crossing a side is clipped to the rectangle (a new point on an
 *     edge is made from the edge's end points in the order of their position
 *     bits, with the side's coordinate exact, so neighbours agree), the
 *     pieces triangulated as the fan with the largest smallest triangle;
 *  2. ground faces whose centroid lies inside the rectangle are removed;
 *  3. on each stitched side the region's open edges form one monotone
 *     polyline from corner to corner (else the call fails: a feature reaches
 *     the side); its points move vertically onto the ground's seam polyline
 *     (or onto a ground seam point within snap_m), and each side's seam
 *     points are inserted into the other side's seam edges (the face fanned
 *     from its opposite corner), so both share every seam point: no T-joint,
 *     no crack, no duplicate point;
 *  4. the result is the ground's kept faces (in order, their points bit for
 *     bit) followed by the region's, with P and every face attribute of
 *     either (missing ones 0), and area-weighted point normals N; the ground's
 *     faces are turned to face +Y when they faced down. Other point and vertex
 *     attributes are dropped.
 * Deterministic and single-threaded. */
strata_status strata_carve_stitch(strata_context *ctx, const strata_geo *ground, const strata_geo *region,
                                  const strata_stitch_opts *o, strata_geo **out, strata_stitch_report *report);

#ifdef __cplusplus
}
#endif
#endif
