/* A regular grid in the XZ plane: the usual terrain source (report 2.1.1). */
#include "geo/geo.h"
#include <math.h>
#include <stdio.h>

strata_status strata_grid(strata_context *ctx, const strata_grid_opts *o, strata_geo **out) {
    int nx = o->cells[0], nz = o->cells[1];
    if (!(o->size[0] > 0) || !(o->size[1] > 0) || !isfinite(o->size[0]) || !isfinite(o->size[1]))
        return strata_fail(ctx, STRATA_ERR_INVALID, "grid: size must be positive and finite (got %g x %g)",
                           (double)o->size[0], (double)o->size[1]);
    if (nx < 1 || nz < 1 || nx > 65535 || nz > 65535)
        return strata_fail(ctx, STRATA_ERR_INVALID, "grid: cells must be 1 to 65535 per side (got %d x %d)", nx, nz);
    size_t np = (size_t)(nx + 1) * (size_t)(nz + 1), nt = (size_t)nx * (size_t)nz * 2;
    char what[64];
    snprintf(what, sizeof what, "grid: %d x %d cells", nx, nz);
    strata_status cs = strata_check_memory(ctx, what, (double)np * 40 + (double)nt * 12, "use fewer cells");
    if (cs != STRATA_OK) return cs;
    strata_geo *g = strata_geo_new(STRATA_MESH, np);
    if (!g) return strata_fail(ctx, STRATA_ERR_NOMEM, "grid: out of memory for %zu points", np);
    float *P = strata_geo_P_write(g);
    float *uv = strata_geo_add(ctx, g, STRATA_POINT, "uv", STRATA_FLOAT, 2);
    float *N = strata_geo_add(ctx, g, STRATA_POINT, "N", STRATA_FLOAT, 3);
    uint32_t *tri = strata_malloc(nt * 3 * sizeof *tri);
    if (!uv || !N || !tri) {
        strata_free(tri);
        strata_geo_release(g);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "grid: out of memory");
    }
    /* a stop poll every 64 rows: a big grid takes seconds */
    strata_status s = STRATA_OK;
    for (int j = 0; j <= nz && !s; j++) {
        if (j % 64 == 0) s = strata_check_stop(ctx, "grid");
        for (int i = 0; i <= nx; i++) {
            size_t k = (size_t)j * (nx + 1) + i;
            float u = (float)i / nx, v = (float)j / nz;
            P[3 * k + 0] = o->center[0] + (u - 0.5f) * o->size[0];
            P[3 * k + 1] = o->center[1];
            P[3 * k + 2] = o->center[2] + (v - 0.5f) * o->size[1];
            uv[2 * k] = u;
            uv[2 * k + 1] = v;
            N[3 * k + 1] = 1;
        }
    }
    /* Counter-clockwise seen from +Y (right-handed, +Y up): normals point up. */
    size_t t = 0;
    for (int j = 0; j < nz && !s; j++) {
        if (j % 64 == 0) s = strata_check_stop(ctx, "grid");
        for (int i = 0; i < nx; i++) {
            uint32_t a = (uint32_t)(j * (nx + 1) + i), b = a + 1, c = a + (uint32_t)(nx + 1), d = c + 1;
            uint32_t *q = tri + 6 * t++;
            q[0] = a; q[1] = c; q[2] = b;
            q[3] = b; q[4] = c; q[5] = d;
        }
    }
    if (!s) s = strata_geo_set_faces(ctx, g, nt, NULL, tri, nt * 3);
    strata_free(tri);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}
