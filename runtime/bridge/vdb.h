/*
 * strata volumes: OpenVDB float level sets behind a C ABI (runtime/bridge/vdb.cpp).
 * Every entry point catches every C++ exception and returns a status with the
 * message in the context; no exception or Lua error ever crosses this line.
 */
#ifndef STRATA_VDB_H
#define STRATA_VDB_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_volume strata_volume;

/* How the inside of the mesh is found. */
typedef enum strata_volume_fill {
    /* the mesh must be closed (every edge shared by two faces); open meshes are
     * refused, naming an open edge */
    STRATA_FILL_CLOSED = 0,
    /* meshes with holes, cracks or overlapping pieces: the sign comes from the
     * generalised winding number (inside where |w| > 1/2; runtime/geo/winding.h),
     * which closes gaps up to about the band's width with a smooth membrane */
    STRATA_FILL_WINDING = 1,
    /* open sheets (a terrain card, a cliff face): the solid is the shell of
     * every point within thickness / 2 of the surface (unsigned distance
     * minus thickness / 2), closed on both sides */
    STRATA_FILL_SHELL = 2
} strata_volume_fill;

typedef struct strata_volume_opts {
    double voxel_size;   /* metres, > 0 */
    double band;         /* half-width of the narrow band in voxels; 0 = 3 */
    double pad;          /* extra metres around the mesh bounds in the estimate; 0 = band */
    strata_volume_fill fill;
    double thickness;    /* STRATA_FILL_SHELL: full thickness in metres; 0 = 2 voxels */
} strata_volume_opts;

/* Estimated active voxels for a mesh at a voxel size (upper bound used before
 * allocating: surface area / voxel^2 * band width, capped by the bounding box). */
strata_status strata_volume_estimate(strata_context *ctx, const strata_geo *mesh,
                                     const strata_volume_opts *o, double *voxels, double *bytes);
/* Mesh -> narrow-band signed distance level set. With STRATA_FILL_CLOSED it
 * refuses open meshes (naming an open edge); every fill refuses estimates past
 * the context's memory cap before allocating. */
strata_status strata_volume_from_mesh(strata_context *ctx, const strata_geo *mesh,
                                      const strata_volume_opts *o, strata_volume **out);
strata_volume *strata_volume_retain(strata_volume *v);
void strata_volume_release(strata_volume *v);

uint64_t strata_volume_voxel_count(const strata_volume *v);    /* active voxels */
double strata_volume_voxel_size(const strata_volume *v);
/* World bounds of the active voxels (min > max when empty). */
void strata_volume_bounds(const strata_volume *v, double min[3], double max[3]);
double strata_volume_band(const strata_volume *v); /* half-width in voxels */
uint64_t strata_volume_memory_bytes(const strata_volume *v);
/* Content hash (XXH64) of the grid, computed once and cached, written to *out.
 * Fails (message in ctx, *out = 0) rather than return a hash that could be real. */
strata_status strata_volume_hash(strata_context *ctx, const strata_volume *v, uint64_t *out);

typedef struct strata_to_mesh_opts {
    double isovalue;     /* metres; 0 = surface */
    double adaptivity;   /* 0..1 */
    double resolution;   /* mesh at k times the volume's voxel density (voxel / k), k in
                            [0.125, 16]; 0 or 1 = as is. The grid is rebuilt at the finer
                            voxel first (k^2 more voxels and triangles, checked against the cap). */
    /* With adaptivity > 0: within detail_distance metres of the surfaces of
     * these volumes (same voxel grid as the meshed one) every voxel is meshed
     * as with adaptivity 0, so thin or sharp features keep their shape while
     * flat ground around them is merged. NULL / 0: adaptivity everywhere. */
    const strata_volume *const *detail;
    size_t ndetail;
    double detail_distance; /* metres; 0 = the volumes' own narrow bands */
} strata_to_mesh_opts;
/* Level set -> triangle mesh (quads split deterministically). */
strata_status strata_volume_to_mesh(strata_context *ctx, const strata_volume *v,
                                    const strata_to_mesh_opts *o, strata_geo **out);

/* ---- operations (runtime/bridge/vdb_ops.cpp). Volumes are values: every
 * operation returns a new volume and leaves its inputs unchanged. ---- */

typedef enum strata_csg_op {
    STRATA_CSG_UNION = 0,     /* a or b */
    STRATA_CSG_SUBTRACT = 1,  /* a and not b */
    STRATA_CSG_INTERSECT = 2  /* a and b */
} strata_csg_op;

/* CSG of two level sets of the same voxel size (different sizes are refused:
 * build both at one voxel size). smooth_radius_m = 0: OpenVDB's exact boolean
 * (csg*Copy). > 0: polynomial smooth minimum of that radius on the signed
 * distances (Quilez); inputs whose band is too narrow for the radius are
 * widened first (fast sweeping; a warning says so), and the result is
 * re-normalised to a signed distance (fast sweeping, tools::sdfToSdf) with the
 * wider of the two inputs' bands. The result estimate is checked
 * against the memory cap before anything is allocated. Deterministic for any
 * thread count. */
strata_status strata_volume_csg(strata_context *ctx, const strata_volume *a, const strata_volume *b,
                                strata_csg_op op, double smooth_radius_m, strata_volume **out);

/* Offsets the surface by metres along its normal: > 0 grows (dilates), < 0
 * shrinks (erodes). OpenVDB LevelSetFilter::offset (steps of half a voxel,
 * re-normalised after each). */
strata_status strata_volume_offset(strata_context *ctx, const strata_volume *v, double metres,
                                   strata_volume **out);

typedef enum strata_volume_smooth_method {
    STRATA_VOLUME_SMOOTH_MEAN_CURVATURE = 0, /* mean-curvature flow: removes bumps, keeps flat areas */
    STRATA_VOLUME_SMOOTH_GAUSSIAN = 1        /* Gaussian-like (box) filter of the distance field */
} strata_volume_smooth_method;

typedef struct strata_volume_smooth_opts {
    strata_volume_smooth_method method;
    int iterations;   /* >= 1; 0 = 1 */
    int width;        /* Gaussian kernel half-width in voxels, >= 1; 0 = 1 (unused by mean curvature) */
} strata_volume_smooth_opts;
strata_status strata_volume_smooth(strata_context *ctx, const strata_volume *v, const strata_volume_smooth_opts *o,
                                   strata_volume **out);

/* Noise on the distance field, for 3D rock shapes before meshing (issue 4):
 * adds amplitude * fbm(world position of the voxel centre) to the signed
 * distance of every active voxel (runtime/geo/noise.h, strata_noise_fbm with
 * these octaves, lacunarity, gain, frequency and seed). Keyed by world
 * position only, so neighbouring tiles with one seed agree where they meet.
 * The surface moves by up to |amplitude|, so the band is widened by
 * |amplitude| / voxel first (a warning says so when the amplitude is more than
 * the band's half-width); the result is re-normalised to a signed distance
 * with the input's band (fast sweeping). amplitude = 0 returns the input (same hash). Deterministic for
 * any thread count. */
typedef struct strata_volume_noise_opts {
    double amplitude;     /* metres, finite; > 0 and < 0 both allowed */
    double frequency[3];  /* cycles per metre per axis, finite, >= 0 */
    int octaves;          /* 1..16; 0 = 5 */
    double lacunarity;    /* > 0; 0 = 2 */
    double gain;          /* > 0; 0 = 0.5 */
    uint64_t seed;
} strata_volume_noise_opts;
strata_status strata_volume_noise(strata_context *ctx, const strata_volume *v, const strata_volume_noise_opts *o,
                                  strata_volume **out);

strata_status strata_volume_save(strata_context *ctx, const strata_volume *v, const char *path);
strata_status strata_volume_load(strata_context *ctx, const char *path, strata_volume **out);

/* ---- a level set straight from a heightfield grid (runtime/bridge/vdb_heightfield.cpp) ----
 *
 * Why: the terrain solid of every recipe is a heightfield grid extruded down,
 * and strata_volume_from_mesh of that extrusion rasterises every triangle of
 * the top, walls and bottom with OpenVDB's meshToLevelSet (a closest-triangle
 * index grid, per-thread partial grids, a flood fill and a layer-by-layer band
 * growth: ~48 bytes per active voxel at its peak). A grid knows where its
 * surface is above every voxel column, so each 8^3 leaf can be computed once,
 * in place, from the few triangles near its columns.
 *
 * How: the lattice (origin, cell sizes, cells per side, each cell's diagonal)
 * is found from the mesh itself; anything that is not a triangle grid in XZ
 * (as S.grid makes it, then moved only in Y) is refused, naming the first
 * point, face or cell that breaks it. The solid is {(x, z) in the rectangle
 * [min, max] clipped to the grid, bottom <= y <= h(x, z)}, h the triangles'
 * piecewise-linear surface. Values: the exact Euclidean distance to the
 * triangles in the band around the top, the exact distance to the prism
 * rectangle x [bottom, oo) around the walls and bottom, and the max of the two
 * (the intersection's signed distance) where they meet. The grid is what
 * strata_volume_from_mesh makes of the extruded surface: the same transform
 * (voxel centres at integer multiples of the voxel size), band half-width,
 * background and trim (active where |d| < band * voxel), inactive inside at
 * -background, so CSG with from_mesh volumes works. Deterministic for any
 * thread count; polls for stops; the voxels and bytes are estimated before
 * anything is allocated (an upper bound of the leaves it will make, from the
 * cells' height ranges) and refused over the memory cap. Cost: the active
 * voxels times the few triangles within reach of each (no pass over the
 * triangles), about 2.1 KiB per leaf of memory: the result and the grid's
 * tables, no more. */
typedef struct strata_heightfield_opts {
    double voxel_size;   /* metres, > 0 */
    double band;         /* half-width of the narrow band in voxels; 0 = 3 */
    double depth;        /* bottom = the lowest height inside the rectangle - depth (m, > 0); 0 = 20.
                            Must be 0 when has_bottom is set. */
    int has_bottom;      /* nonzero: the bottom is `bottom`, an absolute y below the lowest height */
    double bottom;
    int has_min, has_max; /* nonzero: the rectangle's corner {x, z}; else the grid's own */
    double min[2], max[2];
} strata_heightfield_opts;
/* Heightfield grid mesh -> narrow-band signed distance level set of the
 * solid under it (see above). The caller owns *out (strata_volume_release).
 * Refuses: a mesh that is not a regular XZ triangle grid, an empty rectangle
 * or one outside the grid, depth with has_bottom, a bottom not below the
 * ground, voxel sizes larger than the solid, and estimates over the memory
 * cap. */
strata_status strata_volume_from_heightfield(strata_context *ctx, const strata_geo *ground,
                                             const strata_heightfield_opts *o, strata_volume **out);

/* Testing aids (tests/lua/test_heightfield.lua, bench/bench_heightfield.lua).
 *
 * from_mesh's grid before its last pass: OpenVDB's meshToVolume of a closed
 * mesh with DISABLE_RENORMALIZATION, the exact closest-triangle distances
 * meshToLevelSet computes first. Its last pass (MeshToVolume.h, "renormalize
 * distances to smooth out bumps caused by self intersecting and overlapping
 * portions of the mesh": one Godunov upwind step on the values shifted by 0.8
 * voxel, min-combined) moves values within 0.8 voxel of the surface, by up to
 * half a voxel at the creases of a stamped terrain; this is what
 * from_heightfield's exact values are held to. The caller owns *out. */
strata_status strata_volume_from_mesh_unrenormalised(strata_context *ctx, const strata_geo *mesh, double voxel,
                                                   double band, strata_volume **out);
/* Voxel by voxel comparison of volume a with a reference b of the same
 * voxel size. Over the active voxels whose centres lie in the box (when
 * has_box): `both` are active in a and b; of those, the ones with
 * |b| < near metres (near 0: all) are `compared`: max and mean of |a - b| in
 * metres (of ||a| - |b|| with `absolute`: the distances whatever their
 * signs). only_a / only_b are active in one volume only; sign_differs counts
 * the voxels (active in either) whose values in a and b (inactive ones too)
 * have different signs. The same figures for any thread count. */
typedef struct strata_volume_compare_opts {
    double near;         /* metres; 0 = every voxel active in both */
    int absolute;        /* nonzero: compare |a| with |b| */
    int has_box;
    double min[3], max[3];
} strata_volume_compare_opts;
typedef struct strata_volume_comparison {
    uint64_t both, compared, only_a, only_b, sign_differs;
    double max_difference, mean_difference; /* metres */
} strata_volume_comparison;
strata_status strata_volume_compare(strata_context *ctx, const strata_volume *a, const strata_volume *b,
                                    const strata_volume_compare_opts *o, strata_volume_comparison *out);

#ifdef __cplusplus
}
#endif
#endif
