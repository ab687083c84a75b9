/* Extrusion of a height-field-like surface into a closed solid (report 3.2:
 * "the surface is extruded downwards so the volume has an inside").
 * Top faces keep their orientation (made to face +Y on average), the bottom
 * is a reversed copy at (lowest y - depth), and each boundary edge gets a wall
 * quad split into two triangles. Faces are tagged group:top / walls / bottom
 * so a later stage can drop everything that is not the surface. */
#include "geo/geo.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct half { uint32_t a, b; } half; /* directed edge a->b */

static int half_cmp(const void *x, const void *y) {
    const half *p = x, *q = y;
    uint32_t pa = p->a < p->b ? p->a : p->b, pb = p->a < p->b ? p->b : p->a;
    uint32_t qa = q->a < q->b ? q->a : q->b, qb = q->a < q->b ? q->b : q->a;
    if (pa != qa) return pa < qa ? -1 : 1;
    if (pb != qb) return pb < qb ? -1 : 1;
    return 0;
}

strata_status strata_extrude(strata_context *ctx, const strata_geo *surface, const strata_extrude_opts *o,
                             strata_geo **out) {
    if (!(o->depth > 0) || !isfinite(o->depth))
        return strata_fail(ctx, STRATA_ERR_INVALID, "extrude: depth must be positive and finite (got %g)", (double)o->depth);
    if (surface->kind != STRATA_MESH || surface->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "extrude: needs a mesh with faces");
    strata_geo *tri = NULL;
    strata_status s = strata_geo_triangulate(ctx, surface, &tri);
    if (s) return s;
    size_t np = tri->npoints, nt = tri->nfaces;
    const float *P = strata_geo_P(tri);
    const uint32_t *cp = strata_geo_corners(tri);
    /* Orientation: which way does the surface face on average? */
    double ny = 0;
    float mn[3], mx[3];
    strata_geo_bounds(tri, mn, mx);
    for (size_t t = 0; t < nt; t++) {
        const float *a = P + 3 * cp[3 * t], *b = P + 3 * cp[3 * t + 1], *c = P + 3 * cp[3 * t + 2];
        ny += ((double)b[2] - a[2]) * ((double)c[0] - a[0]) - ((double)b[0] - a[0]) * ((double)c[2] - a[2]);
    }
    /* the surface faces out of the solid: up for a solid below it, down for one
     * above (the same construction, mirrored: walls and cap follow the surface's
     * orientation, so turning it turns them all) */
    int flip = o->up ? ny > 0 : ny < 0;
    half *h = strata_malloc(nt * 3 * sizeof *h);
    if (!h) { strata_geo_release(tri); return strata_fail(ctx, STRATA_ERR_NOMEM, "extrude: out of memory"); }
    for (size_t t = 0; t < nt; t++)
        for (int k = 0; k < 3; k++) {
            uint32_t a = cp[3 * t + k], b = cp[3 * t + (k + 1) % 3];
            h[3 * t + k] = flip ? (half){b, a} : (half){a, b};
        }
    qsort(h, nt * 3, sizeof *h, half_cmp);
    /* boundary edges: used once */
    size_t nb = 0;
    for (size_t i = 0; i < nt * 3;) {
        size_t j = i + 1;
        while (j < nt * 3 && half_cmp(&h[i], &h[j]) == 0) j++;
        if (j - i == 1) h[nb++] = h[i];
        i = j;
    }
    size_t nt_out = 2 * nt + 2 * nb;
    strata_geo *g = strata_geo_new(STRATA_MESH, 2 * np);
    uint32_t *faces = strata_malloc(nt_out * 3 * sizeof *faces);
    if (!g || !faces) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "extrude: out of memory"); goto done; }
    /* point attributes are carried to both copies */
    for (size_t i = 0; i < tri->nattrs; i++) {
        const strata_attr *a = &tri->attrs[i];
        if (a->cls != STRATA_POINT) continue;
        unsigned char *d = strata_geo_add(ctx, g, STRATA_POINT, a->name, a->type, a->components);
        if (!d) { s = strata_last_status(ctx); goto done; }
        size_t es = (size_t)a->components * 4;
        memcpy(d, a->data->data, np * es);
        memcpy(d + np * es, a->data->data, np * es);
    }
    float *Q = strata_geo_P_write(g);
    float bottom = o->up ? mx[1] + o->depth : mn[1] - o->depth;
    for (size_t i = 0; i < np; i++) Q[3 * (np + i) + 1] = bottom;
    size_t f = 0;
    for (size_t t = 0; t < nt; t++, f++) {
        uint32_t a = cp[3 * t], b = cp[3 * t + 1], c = cp[3 * t + 2];
        if (flip) { uint32_t x = b; b = c; c = x; }
        faces[3 * f] = a; faces[3 * f + 1] = b; faces[3 * f + 2] = c;
    }
    for (size_t t = 0; t < nt; t++, f++) {
        uint32_t a = cp[3 * t], b = cp[3 * t + 1], c = cp[3 * t + 2];
        if (flip) { uint32_t x = b; b = c; c = x; }
        faces[3 * f] = (uint32_t)np + a; faces[3 * f + 1] = (uint32_t)np + c; faces[3 * f + 2] = (uint32_t)np + b;
    }
    for (size_t e = 0; e < nb; e++) {
        /* top edge a->b belongs to a top face; the wall runs b->a on top, then down */
        uint32_t a = h[e].a, b = h[e].b, a2 = (uint32_t)np + a, b2 = (uint32_t)np + b;
        uint32_t *q = faces + 3 * f;
        q[0] = b; q[1] = a; q[2] = a2;
        q[3] = b; q[4] = a2; q[5] = b2;
        f += 2;
    }
    s = strata_geo_set_faces(ctx, g, nt_out, NULL, faces, nt_out * 3);
    if (s) goto done;
    int *top = strata_geo_add(ctx, g, STRATA_FACE, "group:top", STRATA_INT, 1);
    int *walls = strata_geo_add(ctx, g, STRATA_FACE, "group:walls", STRATA_INT, 1);
    int *bot = strata_geo_add(ctx, g, STRATA_FACE, "group:bottom", STRATA_INT, 1);
    if (!top || !walls || !bot) { s = strata_last_status(ctx); goto done; }
    for (size_t i = 0; i < nt; i++) { top[i] = 1; bot[nt + i] = 1; }
    for (size_t i = 2 * nt; i < nt_out; i++) walls[i] = 1;
    strata_geo_remove(g, STRATA_POINT, "N");
    s = strata_geo_compute_normals(ctx, g);
done:
    strata_free(h);
    strata_free(faces);
    strata_geo_release(tri);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}
