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

typedef struct strata_volume_opts {
    double voxel_size;   /* metres, > 0 */
    double band;         /* half-width of the narrow band in voxels; 0 = 3 */
    double pad;          /* extra metres around the mesh bounds in the estimate; 0 = band */
} strata_volume_opts;

/* Estimated active voxels for a mesh at a voxel size (upper bound used before
 * allocating: surface area / voxel^2 * band width, capped by the bounding box). */
strata_status strata_volume_estimate(strata_context *ctx, const strata_geo *mesh,
                                     const strata_volume_opts *o, double *voxels, double *bytes);
/* Closed mesh -> narrow-band signed distance level set. Refuses open meshes
 * (naming an open edge) and estimates past the context's memory cap. */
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
uint64_t strata_volume_hash(const strata_volume *v);

typedef struct strata_to_mesh_opts {
    double isovalue;     /* metres; 0 = surface */
    double adaptivity;   /* 0..1 */
} strata_to_mesh_opts;
/* Level set -> triangle mesh (quads split deterministically). */
strata_status strata_volume_to_mesh(strata_context *ctx, const strata_volume *v,
                                    const strata_to_mesh_opts *o, strata_geo **out);

strata_status strata_volume_save(strata_context *ctx, const strata_volume *v, const char *path);
strata_status strata_volume_load(strata_context *ctx, const char *path, strata_volume **out);

/* Applies the context's thread count to TBB for the calls that follow. */
void strata_vdb_set_threads(int n);

#ifdef __cplusplus
}
#endif
#endif
