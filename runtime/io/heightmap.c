/* Heightmap import: a PNG (any colour type, read as grey by
 * strata_png_read_grey: colours by their Rec. 709 luma, alpha and palette
 * transparency ignored; 16-bit precision is kept) becomes
 * a terrain grid in the XZ plane, one point per pixel, height = low + value *
 * (high - low). Image row 0 is the far edge (-Z), column 0 the left (-X), as a
 * top view of the terrain with +X to the right and +Z toward the viewer, which
 * is how terrain tools (World Machine, Gaea, Unreal's landscape import) lay out
 * their heightmaps. */
#include "io/io.h"
#include <math.h>

strata_status strata_heightmap_png(strata_context *ctx, const char *path, const strata_heightmap_opts *o,
                                   strata_geo **out) {
    *out = NULL;
    if (!(o->size[0] > 0) || !(o->size[1] > 0) || !isfinite(o->size[0]) || !isfinite(o->size[1]))
        return strata_fail(ctx, STRATA_ERR_INVALID, "heightmap: size must be positive and finite");
    if (!isfinite(o->height[0]) || !isfinite(o->height[1]))
        return strata_fail(ctx, STRATA_ERR_INVALID, "heightmap: height range must be finite");
    int w = 0, h = 0;
    float *grey = NULL;
    strata_status s = strata_png_read_grey(ctx, path, &w, &h, &grey);
    if (s) return s;
    if (w < 2 || h < 2) {
        strata_free(grey);
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: a heightmap needs at least 2 x 2 pixels (got %d x %d)", path, w, h);
    }
    strata_grid_opts go = {{o->size[0], o->size[1]}, {w - 1, h - 1}, {o->center[0], o->center[1], o->center[2]}};
    strata_geo *g = NULL;
    s = strata_grid(ctx, &go, &g);
    if (s) { strata_free(grey); return s; }
    float *P = strata_geo_P_write(g);
    /* strata_grid numbers points row by row along +X, rows along +Z: point
     * (i, j) is pixel (column i, row j) */
    for (int j = 0; j < h; j++) {
        /* a row is at most 32768 points: poll once per row */
        if ((s = strata_check_stop(ctx, path))) {
            strata_free(grey);
            strata_geo_release(g);
            return s;
        }
        for (int i = 0; i < w; i++) {
            size_t k = (size_t)j * (size_t)w + (size_t)i;
            P[3 * k + 1] = o->center[1] + o->height[0] + grey[k] * (o->height[1] - o->height[0]);
        }
    }
    strata_free(grey);
    s = strata_geo_compute_normals(ctx, g);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}
