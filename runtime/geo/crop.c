/* Crop: keep the faces whose centroid lies inside an XZ rectangle and drop the
 * points no kept face uses. With a terrain built larger than the level and
 * cropped after meshing, the level's border is ordinary terrain: no rim where
 * the extrusion's walls meet the top within a voxel (report 10.1's "gaps near
 * the level's edge"; SCALE-OUT.md's halo). */
#include "geo/crop.h"
#include "geo/fuse.h"

strata_status strata_mesh_keep_faces(strata_context *ctx, const strata_geo *mesh, const unsigned char *keep,
                                     const char *what, strata_geo **out) {
    *out = NULL;
    if (mesh->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: needs a mesh", what);
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    uint32_t *map = strata_malloc((mesh->npoints ? mesh->npoints : 1) * sizeof *map);
    if (!map) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", what);
    for (size_t i = 0; i < mesh->npoints; i++) map[i] = UINT32_MAX;
    for (size_t f = 0; f < mesh->nfaces; f++) {
        if ((f & 0xffff) == 0xffff) {
            strata_status st = strata_check_stop(ctx, what);
            if (st) {
                strata_free(map);
                return st;
            }
        }
        if (keep[f])
            for (uint32_t k = fs[f]; k < fs[f + 1]; k++) map[cp[k]] = 0;
    }
    uint32_t next = 0; /* kept points keep their order */
    for (size_t i = 0; i < mesh->npoints; i++)
        if (map[i] == 0) map[i] = next++;
    strata_status s = strata_mesh_remap(ctx, mesh, map, next, keep, NULL, out);
    strata_free(map);
    return s;
}

strata_status strata_mesh_crop_xz(strata_context *ctx, const strata_geo *mesh, const float min_xz[2],
                                  const float max_xz[2], strata_geo **out) {
    *out = NULL;
    if (mesh->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "crop: needs a mesh");
    if (!(min_xz[0] < max_xz[0]) || !(min_xz[1] < max_xz[1]))
        return strata_fail(ctx, STRATA_ERR_INVALID, "crop: the rectangle is empty (min must be below max)");
    const float *P = strata_geo_P(mesh);
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    unsigned char *keep = strata_calloc(mesh->nfaces ? mesh->nfaces : 1, 1);
    if (!keep) return strata_fail(ctx, STRATA_ERR_NOMEM, "crop: out of memory");
    for (size_t f = 0; f < mesh->nfaces; f++) {
        if ((f & 0xffff) == 0xffff) {
            strata_status st = strata_check_stop(ctx, "crop");
            if (st) {
                strata_free(keep);
                return st;
            }
        }
        double x = 0, z = 0;
        unsigned n = fs[f + 1] - fs[f];
        for (uint32_t k = fs[f]; k < fs[f + 1]; k++) { x += P[3 * cp[k]]; z += P[3 * cp[k] + 2]; }
        x /= n;
        z /= n;
        keep[f] = x >= min_xz[0] && x <= max_xz[0] && z >= min_xz[1] && z <= max_xz[1];
    }
    strata_status s = strata_mesh_keep_faces(ctx, mesh, keep, "crop", out);
    strata_free(keep);
    return s;
}
