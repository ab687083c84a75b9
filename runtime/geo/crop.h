/* Cropping meshes to a region. */
#ifndef STRATA_CROP_H
#define STRATA_CROP_H
#include "geo/geo.h"
#ifdef __cplusplus
extern "C" {
#endif
/* Keeps the faces whose centroid's (x, z) lies inside [min, max] (inclusive)
 * and the points they use; attributes follow. */
strata_status strata_mesh_crop_xz(strata_context *ctx, const strata_geo *mesh, const float min_xz[2],
                                  const float max_xz[2], strata_geo **out);
#ifdef __cplusplus
}
#endif
#endif
