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

/* What the renderer chose, for the caller to report (all optional). */
typedef struct strata_preview_info {
    float target[3];        /* the point the camera looks at (map view: the centre of the map, at the top of the bounds) */
    float distance;         /* camera to target along the view, world units (map view: 0) */
    float range[2];         /* false colour: the value range the ramp spans */
} strata_preview_info;

typedef enum strata_preview_view {
    STRATA_PREVIEW_PERSPECTIVE = 0, /* a perspective camera around the level */
    STRATA_PREVIEW_MAP = 1          /* orthographic, straight down, +X right and -Z up in the image */
} strata_preview_view;

/* Zero-initialised is valid: every zero means the default (see preview.c for
 * the conventions of each). The first six fields keep their order for
 * positional initialisers. */
typedef struct strata_preview_opts {
    int width, height;      /* pixels; 0 = 1280 x 720 */
    float azimuth_deg;      /* camera direction around +Y; 0 = default 35 */
    float elevation_deg;    /* above the horizon; 0 = default 35 */
    int use_colour;         /* 1: shade vertex/point colour "Cd" when present */
    int angles_given;       /* 1: the two angles are used as given, 0 included (the Lua layer) */
    int view;               /* strata_preview_view */
    float fov_deg;          /* vertical field of view, perspective only; 0 = 40, else in (1, 170) */
    int target_given;       /* 1: look at target instead of framing */
    float target[3];
    float distance;         /* camera to target (world units); 0 = framed; < 0 is an error */
    int sun_given;          /* 1: sun_azimuth/elevation_deg as given; 0: a sun beside the camera */
    float sun_azimuth_deg;  /* from +Z toward +X (the camera's azimuth convention) */
    float sun_elevation_deg;/* above the horizon, -90..90 */
    float exposure;         /* stops: linear light times 2^exposure before tone mapping */
    const char *ao;         /* ambient occlusion attribute (point, vertex or face float); NULL = "ao", "" = none */
    int sky_rays;           /* sky occlusion rays per sample on meshes without the AO attribute; 0 = none, at most 64 */
    const char *false_colour; /* NULL = shaded; else a float attribute's name, or "slope" (degrees, from the normals) */
    int range_given;        /* 1: range[] is the false colour's range, else the attribute's min..max */
    float range[2];
    strata_preview_info *info; /* filled when not NULL */
} strata_preview_opts;

/* Renders meshes (an array of n): lit by a sun with ray-traced shadows and a
 * sky (hemisphere light times ambient occlusion), base colour "Cd" when present
 * and use_colour, from a camera that fits the meshes' projection to the image
 * (or a top-down map), or in false colour. Writes rgb (width*height*3 bytes,
 * caller frees with strata_free). Deterministic for any thread count. */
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
