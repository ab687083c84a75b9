/* Cropping meshes to a region, and the face-subset compaction it shares. */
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
/* Keeps the faces with keep[f] != 0 (nfaces entries) and the points they use,
 * in their order; point, vertex, face and detail attributes follow (the
 * compaction crop, select and delete share). `what` names the caller in
 * messages. No face kept gives an empty mesh. */
strata_status strata_mesh_keep_faces(strata_context *ctx, const strata_geo *mesh, const unsigned char *keep,
                                     const char *what, strata_geo **out);
#ifdef __cplusplus
}
#endif
#endif
