/* strata_load / strata_save: pick the mesh format by file extension. */
#define _POSIX_C_SOURCE 200809L
#include "io/io.h"
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

/* 1 when path ends with ext (case-insensitive, ext includes the dot). */
static int ends_with(const char *path, const char *ext) {
    size_t n = strlen(path), k = strlen(ext);
    return n > k && strcasecmp(path + n - k, ext) == 0 && path[n - k - 1] != '/';
}

#define SUPPORTED "supported: .obj, .ply, .glb"

strata_status strata_load(strata_context *ctx, const char *path, strata_geo **out) {
    *out = NULL;
    if (ends_with(path, ".obj")) return strata_obj_read(ctx, path, out);
    if (ends_with(path, ".ply")) return strata_ply_read(ctx, path, out);
    if (ends_with(path, ".glb")) return strata_glb_read(ctx, path, out);
    return strata_fail(ctx, STRATA_ERR_INVALID, "%s: unknown mesh file extension (" SUPPORTED ")", path);
}

/* Names the first float attribute with a NaN or Inf, so the message says what to fix. */
static strata_status refuse_nonfinite(strata_context *ctx, const strata_geo *g, const char *path) {
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        if (a->type != STRATA_FLOAT) continue;
        const float *d = a->data->data;
        size_t n = a->data->bytes / 4;
        for (size_t k = 0; k < n; k++)
            if (!isfinite(d[k]))
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "%s: %s attribute '%s' has %s at element %zu; not written", path,
                                   strata_attr_class_name(a->cls), a->name, isnan(d[k]) ? "NaN" : "Inf",
                                   k / (size_t)a->components);
    }
    return strata_fail(ctx, STRATA_ERR_INVALID, "%s: geometry has NaN or Inf values; not written", path);
}

/* Which attributes a format stores (see docs/formats.md). PLY's and glTF's
 * writers say for their generic attributes (PLY: every point attribute whose
 * name is a header word, name tables; glTF: "mask", "_name" and their labels). */
static int stored(const strata_geo *g, const strata_attr *a, int obj, int ply) {
    const char *n = a->name;
    if (ply) return strata_ply_writes(g, a);
    if (!obj && strata_glb_writes(g, a)) return 1;
    if (a->cls == STRATA_DETAIL) return 0;
    if (!strcmp(n, "P")) return 1;
    /* OBJ and glTF from here on (PLY answered above) */
    if (!strcmp(n, "N") || !strcmp(n, "uv")) return a->cls == STRATA_POINT || a->cls == STRATA_VERTEX;
    if (!strcmp(n, "Cd")) return obj ? a->cls == STRATA_POINT : a->cls != STRATA_DETAIL;
    if (!strcmp(n, "Alpha")) return !obj && a->cls == STRATA_POINT;
    if (!strncmp(n, "group:", 6)) return obj && a->cls == STRATA_FACE;
    return 0;
}

/* One warning listing what the format cannot hold, so nothing disappears
 * silently (a Houdini user expects to be told). */
static void warn_dropped(strata_context *ctx, const strata_geo *g, const char *path, int obj, int ply) {
    char list[512];
    size_t len = 0, dropped = 0;
    list[0] = 0;
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        if (stored(g, a, obj, ply)) continue;
        if (dropped++ < 8 && len < sizeof list - 80)
            len += (size_t)snprintf(list + len, sizeof list - len, "%s%s %s", dropped > 1 ? ", " : "",
                                    strata_attr_class_name(a->cls), a->name);
    }
    if (dropped > 8) snprintf(list + len, sizeof list - len, " and %zu more", dropped - 8);
    if (dropped) strata_warn(ctx, "%s: the format cannot store these attributes, not written: %s", path, list);
}

strata_status strata_save(strata_context *ctx, const strata_geo *g, const char *path, const strata_save_opts *opts) {
    if (!g) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: no geometry to save", path);
    int obj = ends_with(path, ".obj"), ply = ends_with(path, ".ply"), glb = ends_with(path, ".glb");
    if (!obj && !ply && !glb)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: unknown mesh file extension (" SUPPORTED ")", path);
    if (strata_geo_has_nonfinite(g, 1)) return refuse_nonfinite(ctx, g, path);
    warn_dropped(ctx, g, path, obj, ply);
    if (obj) return strata_obj_write(ctx, g, path);
    if (glb) return strata_glb_write(ctx, g, path);
    int ascii = (opts && opts->ply_ascii) || ends_with(path, ".ascii.ply");
    return strata_ply_write(ctx, g, path, ascii);
}
