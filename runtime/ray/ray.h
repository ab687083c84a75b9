/*
 * strata ray layer over Embree 3's C API: preview rendering (and later AO,
 * projection and stamping rays).
 */
#ifndef STRATA_RAY_H
#define STRATA_RAY_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_preview_opts {
    int width, height;      /* pixels; 0 = 1280 x 720 */
    float azimuth_deg;      /* camera direction around +Y; 0 = default 35 */
    float elevation_deg;    /* above the horizon; 0 = default 35 */
    int use_colour;         /* 1: shade vertex/point colour "Cd" when present */
    int angles_given;       /* 1: the two angles are used as given, 0 included (the Lua layer) */
} strata_preview_opts;

/* Renders meshes (an array of n) shaded by their normals (and "Cd" when present
 * and use_colour) with a key light and simple sky, from an automatic camera that
 * frames the union of their bounds. Writes rgb (width*height*3 bytes, caller
 * frees with strata_free). Deterministic for any thread count. */
strata_status strata_render_preview(strata_context *ctx, const strata_geo *const *meshes, size_t n,
                                    const strata_preview_opts *opts, unsigned char **rgb,
                                    int *width, int *height);
/* Renders and writes a PNG atomically. */
strata_status strata_preview_png(strata_context *ctx, const strata_geo *const *meshes, size_t n,
                                 const strata_preview_opts *opts, const char *path);

#ifdef __cplusplus
}
#endif
#endif
