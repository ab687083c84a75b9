/* Boundary edges in a uniform XZ grid (see boundary.h).
 *
 * Boundary edges are found by sorting undirected edge keys (min, max point) and
 * keeping the keys that occur once: the usual edge-count definition of a
 * mesh's open boundary. The grid is the classic uniform grid of Akenine-Moller,
 * Haines, Hoffman, "Real-Time Rendering" (4th ed., 2018), 25.1 / 22.3 "spatial
 * data structures": cells of the query radius, so a query visits at most 3 x 3
 * cells; an edge is listed in every cell whose circumscribed circle it touches,
 * which is conservative (no cell it crosses is missed). */
#define _POSIX_C_SOURCE 200809L
#include "ray/boundary.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Upper bound of grid cells: the cell grows past the radius on huge extents. */
#define BOUNDARY_MAX_CELLS (1u << 22)

typedef struct xz_edge { double ax, az, ay, bx, bz, by; } xz_edge;

struct strata_xz_boundary {
    xz_edge *edges;
    size_t nedges;
    size_t *edges_per_mesh;
    size_t nmeshes;
    float radius;
    double x0, z0, cell;
    size_t nx, nz;
    size_t *cell_start;   /* nx * nz + 1 */
    uint32_t *cell_edges; /* edge indices, ascending within a cell */
};

void strata_xz_boundary_release(strata_xz_boundary *b) {
    if (!b) return;
    strata_free(b->edges);
    strata_free(b->edges_per_mesh);
    strata_free(b->cell_start);
    strata_free(b->cell_edges);
    strata_free(b);
}

size_t strata_xz_boundary_edge_count(const strata_xz_boundary *b) { return b ? b->nedges : 0; }
size_t strata_xz_boundary_edges_of(const strata_xz_boundary *b, size_t mesh) {
    return b && mesh < b->nmeshes ? b->edges_per_mesh[mesh] : 0;
}

static int cmp_u64(const void *a, const void *b) {
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Appends the boundary edges of one mesh to *edges (grown as needed). */
static strata_status mesh_boundary(strata_context *ctx, const strata_geo *g, const char *who, xz_edge **edges,
                                   size_t *nedges, size_t *cap) {
    if (g->kind != STRATA_MESH || g->nfaces == 0) return STRATA_OK;
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    const float *P = strata_geo_P(g);
    uint64_t *keys = strata_malloc((g->ncorners ? g->ncorners : 1) * sizeof *keys);
    if (!keys) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who);
    size_t nk = 0;
    for (size_t f = 0; f < g->nfaces; f++)
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            uint32_t a = cp[c], b = cp[c + 1 < fs[f + 1] ? c + 1 : fs[f]];
            uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
            keys[nk++] = ((uint64_t)lo << 32) | hi;
        }
    qsort(keys, nk, sizeof *keys, cmp_u64);
    for (size_t i = 0; i < nk;) {
        size_t j = i + 1;
        while (j < nk && keys[j] == keys[i]) j++;
        if (j - i == 1) {
            if (*nedges == *cap) {
                size_t ncap = *cap ? 2 * *cap : 256;
                xz_edge *e = strata_realloc(*edges, ncap * sizeof *e);
                if (!e) { strata_free(keys); return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who); }
                *edges = e;
                *cap = ncap;
            }
            const float *a = P + 3 * (size_t)(keys[i] >> 32), *b = P + 3 * (size_t)(keys[i] & 0xFFFFFFFFu);
            xz_edge e = {a[0], a[2], a[1], b[0], b[2], b[1]};
            (*edges)[(*nedges)++] = e;
        }
        i = j;
    }
    strata_free(keys);
    return STRATA_OK;
}

/* Squared XZ distance from (x, z) to edge e, with the parameter along it. */
static double edge_distance2(const xz_edge *e, double x, double z, double *t_out) {
    double dx = e->bx - e->ax, dz = e->bz - e->az, len2 = dx * dx + dz * dz;
    double t = len2 > 0.0 ? ((x - e->ax) * dx + (z - e->az) * dz) / len2 : 0.0;
    t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
    double px = e->ax + t * dx - x, pz = e->az + t * dz - z;
    *t_out = t;
    return px * px + pz * pz;
}

static size_t clamp_cell(double v, size_t n) {
    if (!(v > 0.0)) return 0;
    if (v >= (double)(n - 1)) return n - 1;
    return (size_t)v;
}

strata_status strata_xz_boundary_new(strata_context *ctx, const strata_geo *const *meshes, size_t n, float radius,
                                     const char *who, strata_xz_boundary **out) {
    if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: missing output", who);
    *out = NULL;
    if (!(radius > 0.0f) || !isfinite(radius))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: boundary radius must be finite and > 0", who);
    strata_xz_boundary *b = strata_calloc(1, sizeof *b);
    if (!b) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who);
    b->radius = radius;
    b->nmeshes = n;
    b->edges_per_mesh = strata_calloc(n ? n : 1, sizeof *b->edges_per_mesh);
    strata_status st = b->edges_per_mesh ? STRATA_OK : strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who);
    size_t cap = 0;
    for (size_t i = 0; i < n && !st; i++) {
        size_t before = b->nedges;
        st = mesh_boundary(ctx, meshes[i], who, &b->edges, &b->nedges, &cap);
        b->edges_per_mesh[i] = b->nedges - before;
    }
    if (st) goto fail;
    if (b->nedges > 0xFFFFFFFFu) { st = strata_fail(ctx, STRATA_ERR_LIMIT, "%s: too many boundary edges", who); goto fail; }

    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (size_t i = 0; i < b->nedges; i++) {
        const xz_edge *e = &b->edges[i];
        lo[0] = fmin(lo[0], fmin(e->ax, e->bx)); hi[0] = fmax(hi[0], fmax(e->ax, e->bx));
        lo[1] = fmin(lo[1], fmin(e->az, e->bz)); hi[1] = fmax(hi[1], fmax(e->az, e->bz));
    }
    if (b->nedges == 0) { lo[0] = lo[1] = 0.0; hi[0] = hi[1] = 0.0; }
    b->x0 = lo[0] - radius;
    b->z0 = lo[1] - radius;
    double wx = hi[0] - lo[0] + 2.0 * radius, wz = hi[1] - lo[1] + 2.0 * radius;
    b->cell = radius;
    if ((wx / b->cell + 1.0) * (wz / b->cell + 1.0) > (double)BOUNDARY_MAX_CELLS)
        b->cell = sqrt(wx * wz / (double)BOUNDARY_MAX_CELLS) * 1.01 + 1e-9;
    b->nx = (size_t)(wx / b->cell) + 1;
    b->nz = (size_t)(wz / b->cell) + 1;
    size_t ncells = b->nx * b->nz;
    b->cell_start = strata_calloc(ncells + 1, sizeof *b->cell_start);
    if (!b->cell_start) { st = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who); goto fail; }

    /* Two passes (count, then fill) over the same cell test give a compact,
     * ascending list per cell. */
    double half_diag = b->cell * 0.70710678118654752 * 1.0001;
    uint32_t *fill = NULL;
    for (int pass = 0; pass < 2; pass++) {
        for (size_t i = 0; i < b->nedges; i++) {
            const xz_edge *e = &b->edges[i];
            size_t i0 = clamp_cell((fmin(e->ax, e->bx) - b->x0) / b->cell, b->nx);
            size_t i1 = clamp_cell((fmax(e->ax, e->bx) - b->x0) / b->cell, b->nx);
            size_t k0 = clamp_cell((fmin(e->az, e->bz) - b->z0) / b->cell, b->nz);
            size_t k1 = clamp_cell((fmax(e->az, e->bz) - b->z0) / b->cell, b->nz);
            for (size_t k = k0; k <= k1; k++)
                for (size_t j = i0; j <= i1; j++) {
                    double t, cx = b->x0 + ((double)j + 0.5) * b->cell, cz = b->z0 + ((double)k + 0.5) * b->cell;
                    if (edge_distance2(e, cx, cz, &t) > half_diag * half_diag) continue;
                    size_t c = k * b->nx + j;
                    if (pass == 0) b->cell_start[c + 1]++;
                    else b->cell_edges[fill[c]++] = (uint32_t)i;
                }
        }
        if (pass == 0) {
            for (size_t c = 0; c < ncells; c++) b->cell_start[c + 1] += b->cell_start[c];
            b->cell_edges = strata_malloc((b->cell_start[ncells] ? b->cell_start[ncells] : 1) * sizeof *b->cell_edges);
            fill = strata_malloc(ncells * sizeof *fill);
            if (!b->cell_edges || !fill) {
                strata_free(fill);
                st = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who);
                goto fail;
            }
            for (size_t c = 0; c < ncells; c++) fill[c] = (uint32_t)b->cell_start[c];
        }
    }
    strata_free(fill);
    *out = b;
    return STRATA_OK;
fail:
    strata_xz_boundary_release(b);
    return st;
}

int strata_xz_boundary_nearest(const strata_xz_boundary *b, float x, float y, float z, float min_y, float max_y,
                               float *distance_xz, float *height) {
    if (!b || b->nedges == 0) return 0;
    double r = b->radius, px = x, pz = z;
    double fi0 = (px - r - b->x0) / b->cell, fi1 = (px + r - b->x0) / b->cell;
    double fk0 = (pz - r - b->z0) / b->cell, fk1 = (pz + r - b->z0) / b->cell;
    if (fi1 < 0.0 || fk1 < 0.0 || fi0 >= (double)b->nx || fk0 >= (double)b->nz) return 0;
    size_t i0 = clamp_cell(fi0, b->nx), i1 = clamp_cell(fi1, b->nx);
    size_t k0 = clamp_cell(fk0, b->nz), k1 = clamp_cell(fk1, b->nz);
    double best = r * r, best_dy = INFINITY, best_h = 0.0;
    uint32_t best_edge = UINT32_MAX;
    for (size_t k = k0; k <= k1; k++)
        for (size_t j = i0; j <= i1; j++) {
            size_t c = k * b->nx + j;
            for (size_t q = b->cell_start[c]; q < b->cell_start[c + 1]; q++) {
                uint32_t e = b->cell_edges[q];
                const xz_edge *ed = &b->edges[e];
                double t, d2 = edge_distance2(ed, px, pz, &t);
                if (d2 > best) continue;
                double h = ed->ay + t * (ed->by - ed->ay);
                if (h < min_y || h > max_y) continue;
                double dy = fabs(h - y);
                /* smaller distance, then nearer height, then lower index: an
                 * order on candidates, not on the order they are met in */
                if (d2 < best || dy < best_dy || (dy == best_dy && e < best_edge)) {
                    best = d2;
                    best_dy = dy;
                    best_h = h;
                    best_edge = e;
                }
            }
        }
    if (best_edge == UINT32_MAX) return 0;
    if (distance_xz) *distance_xz = (float)sqrt(best);
    if (height) *height = (float)best_h;
    return 1;
}
