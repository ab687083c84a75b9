/* Point fusing (see fuse.h). Report 3.4 merges the points the volume-to-mesh
 * conversion leaves along its "cutting lines" closer than half a polygon,
 * averaging their positions (Houdini's Fuse SOP, "average" snapping).
 * Unlike a plain distance weld it merges only along short edges and between
 * open boundaries, and undoes any merge that makes an edge non-manifold: the
 * canyon's 18 non-manifold edges after fusing (issue 11) were points half a
 * voxel apart on the two sides of a thin gap, which a distance weld joins.
 *
 * Neighbour search: a uniform grid of cubic cells with side = distance, so
 * two points within distance lie in the same or adjacent cells (the classic
 * fixed-radius near-neighbour grid; e.g. Ericson, "Real-Time Collision
 * Detection", 2005, section 7.1). Instead of a hash table the points are
 * sorted by (cell, index), which gives each cell a contiguous run found by
 * binary search and a traversal order fixed by the data alone.
 * Clusters: union-find (Tarjan 1975) where the union always makes the smaller
 * index the root, so each cluster is represented by its lowest point index
 * whatever order the pairs are met in. */
#include "geo/fuse.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- remapping (shared with keep_sourced) ---- */

strata_status strata_mesh_remap(strata_context *ctx, const strata_geo *mesh, const uint32_t *point_map,
                                size_t new_npoints, const unsigned char *keep_face,
                                const unsigned char *keep_corner, strata_geo **out) {
    *out = NULL;
    if (mesh->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "remap: needs a mesh");
    if (new_npoints > UINT32_MAX - 1)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "remap: %zu points exceed the 32-bit index limit", new_npoints);
    const size_t np = mesh->npoints, nf = mesh->nfaces, nc = mesh->ncorners;
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    strata_status s = STRATA_OK;
    uint32_t *old_face = strata_malloc((nf ? nf : 1) * sizeof *old_face);
    uint32_t *old_corner = strata_malloc((nc ? nc : 1) * sizeof *old_corner);
    uint32_t *new_fs = strata_malloc((nf + 1) * sizeof *new_fs);
    uint32_t *new_cp = strata_malloc((nc ? nc : 1) * sizeof *new_cp);
    uint32_t *count = strata_calloc(new_npoints ? new_npoints : 1, sizeof *count);
    double *acc = strata_malloc((new_npoints ? new_npoints : 1) * 4 * sizeof *acc);
    strata_geo *g = strata_geo_new(STRATA_MESH, new_npoints);
    if (!old_face || !old_corner || !new_fs || !new_cp || !count || !acc || !g) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "remap: out of memory for %zu points / %zu corners", new_npoints, nc);
        goto done;
    }
    size_t kf = 0, kc = 0;
    new_fs[0] = 0;
    for (size_t f = 0; f < nf; f++) {
        if ((f & 0xffff) == 0xffff && (s = strata_check_stop(ctx, "remap"))) goto done;
        if (keep_face && !keep_face[f]) continue;
        size_t start = kc;
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            if (keep_corner && !keep_corner[c]) continue;
            uint32_t p = point_map[cp[c]];
            if (p >= new_npoints) {
                s = strata_fail(ctx, STRATA_ERR_INVALID, "remap: face %zu keeps a dropped point (%u)", f, cp[c]);
                goto done;
            }
            new_cp[kc] = p;
            old_corner[kc++] = c;
        }
        if (kc - start < 3) {
            s = strata_fail(ctx, STRATA_ERR_INVALID, "remap: face %zu would keep only %zu corners", f, kc - start);
            goto done;
        }
        old_face[kf++] = (uint32_t)f;
        new_fs[kf] = (uint32_t)kc;
    }
    for (size_t i = 0; i < np; i++)
        if (point_map[i] < new_npoints) count[point_map[i]]++;

    for (size_t i = 0; i < mesh->nattrs; i++) {
        const strata_attr *a = &mesh->attrs[i];
        if (a->cls != STRATA_POINT) continue;
        void *d = strata_geo_add(ctx, g, STRATA_POINT, a->name, a->type, a->components);
        if (!d) { s = strata_last_status(ctx); goto done; }
        const size_t k = (size_t)a->components;
        if (a->type == STRATA_FLOAT) {
            /* the mean in double, summed in input index order: the same bits for
             * any thread count or platform with IEEE doubles */
            const float *src = a->data->data;
            float *dst = d;
            memset(acc, 0, new_npoints * k * sizeof *acc);
            for (size_t p = 0; p < np; p++) {
                uint32_t m = point_map[p];
                if (m >= new_npoints) continue;
                for (size_t j = 0; j < k; j++) acc[m * k + j] += src[p * k + j];
            }
            for (size_t m = 0; m < new_npoints; m++)
                for (size_t j = 0; j < k; j++)
                    dst[m * k + j] = count[m] ? (float)(acc[m * k + j] / count[m]) : 0.0f;
        } else {
            /* ints (ids, flags) cannot be averaged: the lowest input index wins,
             * which is the point that represents the cluster */
            const int32_t *src = a->data->data;
            int32_t *dst = d;
            memset(acc, 0, new_npoints * sizeof *acc); /* acc[m] != 0: already taken */
            for (size_t p = 0; p < np; p++) {
                uint32_t m = point_map[p];
                if (m >= new_npoints || acc[m] != 0.0) continue;
                acc[m] = 1.0;
                memcpy(dst + m * k, src + p * k, k * sizeof *dst);
            }
        }
    }
    /* an empty face list stays NULL (geo.h: face_start is NULL without faces) */
    if (kf > 0 && (s = strata_geo_set_faces(ctx, g, kf, new_fs, new_cp, kc))) goto done;
    for (size_t i = 0; i < mesh->nattrs; i++) {
        const strata_attr *a = &mesh->attrs[i];
        if (a->cls == STRATA_DETAIL) {
            if ((s = strata_geo_set_buffer(ctx, g, STRATA_DETAIL, a->name, a->type, a->components, a->data))) goto done;
            continue;
        }
        if (a->cls != STRATA_VERTEX && a->cls != STRATA_FACE) continue;
        unsigned char *d = strata_geo_add(ctx, g, a->cls, a->name, a->type, a->components);
        if (!d) { s = strata_last_status(ctx); goto done; }
        const size_t es = (size_t)a->components * 4, n = a->cls == STRATA_VERTEX ? kc : kf;
        const uint32_t *map = a->cls == STRATA_VERTEX ? old_corner : old_face;
        const unsigned char *src = a->data->data;
        for (size_t e = 0; e < n; e++) memcpy(d + e * es, src + (size_t)map[e] * es, es);
    }
    g->closed = mesh->closed;
done:
    strata_free(old_face);
    strata_free(old_corner);
    strata_free(new_fs);
    strata_free(new_cp);
    strata_free(count);
    strata_free(acc);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

/* ---- edge statistics (the Lua defaults) ---- */

static int cmp_double(const void *x, const void *y) {
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : a > b;
}

strata_status strata_mesh_edge_lengths(strata_context *ctx, const strata_geo *mesh, double *mean, double *median) {
    if (mesh->kind != STRATA_MESH || mesh->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "edge lengths: needs a mesh with faces");
    const float *P = strata_geo_P(mesh);
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    double *len = strata_malloc(mesh->ncorners * sizeof *len);
    if (!len) return strata_fail(ctx, STRATA_ERR_NOMEM, "edge lengths: out of memory for %zu edges", mesh->ncorners);
    double sum = 0;
    size_t n = 0;
    for (size_t f = 0; f < mesh->nfaces; f++)
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            const float *a = P + 3 * (size_t)cp[c], *b = P + 3 * (size_t)cp[c + 1 < fs[f + 1] ? c + 1 : fs[f]];
            double dx = (double)a[0] - b[0], dy = (double)a[1] - b[1], dz = (double)a[2] - b[2];
            len[n] = sqrt(dx * dx + dy * dy + dz * dz);
            sum += len[n++];
        }
    if (mean) *mean = sum / (double)n;
    if (median) {
        qsort(len, n, sizeof *len, cmp_double);
        *median = n % 2 ? len[n / 2] : 0.5 * (len[n / 2 - 1] + len[n / 2]);
    }
    strata_free(len);
    return STRATA_OK;
}

/* ---- fuse ---- */

typedef struct cell_entry {
    int64_t c[3];
    uint32_t point;
} cell_entry;

static int cmp_cell_key(const int64_t *a, const int64_t *b) {
    for (int k = 0; k < 3; k++)
        if (a[k] != b[k]) return a[k] < b[k] ? -1 : 1;
    return 0;
}

static int cmp_entry(const void *x, const void *y) {
    const cell_entry *a = x, *b = y;
    int r = cmp_cell_key(a->c, b->c);
    if (r) return r;
    return a->point < b->point ? -1 : a->point > b->point; /* total order: qsort's instability cannot matter */
}

/* First entry of the run of cell key in e[0..n) (sorted), or n. */
static size_t find_cell(const cell_entry *e, size_t n, const int64_t *key) {
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (cmp_cell_key(e[mid].c, key) < 0) lo = mid + 1;
        else hi = mid;
    }
    return lo < n && cmp_cell_key(e[lo].c, key) == 0 ? lo : n;
}

/* Sorts e[0..n) by cmp_entry, polling the stop flag: runs of SORT_RUN
 * entries are sorted by qsort (a few ms each), then merged pairwise, a pass
 * at a time, checking for a stop every SORT_RUN entries merged. cmp_entry is
 * a total order, so the result is the one qsort of the whole array gives. */
#define SORT_RUN 32768
static strata_status sort_entries(strata_context *ctx, cell_entry *e, size_t n) {
    strata_status s;
    for (size_t b = 0; b < n; b += SORT_RUN) {
        if ((s = strata_check_stop(ctx, "fuse"))) return s;
        qsort(e + b, n - b < SORT_RUN ? n - b : SORT_RUN, sizeof *e, cmp_entry);
    }
    if (n <= SORT_RUN) return STRATA_OK;
    cell_entry *tmp = strata_malloc(n * sizeof *tmp);
    if (!tmp) return strata_fail(ctx, STRATA_ERR_NOMEM, "fuse: out of memory for %zu points", n);
    cell_entry *src = e, *dst = tmp;
    size_t since = 0;
    for (size_t width = SORT_RUN; width < n; width *= 2) {
        for (size_t lo = 0; lo < n; lo += 2 * width) {
            size_t mid = lo + width < n ? lo + width : n, hi = lo + 2 * width < n ? lo + 2 * width : n;
            size_t i = lo, j = mid, k = lo;
            while (i < mid && j < hi) dst[k++] = cmp_entry(&src[j], &src[i]) < 0 ? src[j++] : src[i++];
            while (i < mid) dst[k++] = src[i++];
            while (j < hi) dst[k++] = src[j++];
            since += hi - lo;
            if (since >= SORT_RUN) {
                since = 0;
                if ((s = strata_check_stop(ctx, "fuse"))) {
                    strata_free(tmp);
                    return s;
                }
            }
        }
        cell_entry *t = src;
        src = dst;
        dst = t;
    }
    if (src != e) memcpy(e, src, n * sizeof *e);
    strata_free(tmp);
    return STRATA_OK;
}

static uint32_t uf_find(uint32_t *parent, uint32_t i) {
    uint32_t r = i;
    while (parent[r] != r) r = parent[r];
    while (parent[i] != r) { uint32_t next = parent[i]; parent[i] = r; i = next; } /* path compression */
    return r;
}

static void uf_union(uint32_t *parent, uint32_t a, uint32_t b) {
    a = uf_find(parent, a);
    b = uf_find(parent, b);
    if (a < b) parent[b] = a;
    else if (b < a) parent[a] = b;
}

/* Cells further than this many from the lowest point would risk int64 and
 * float-to-integer overflow; far beyond any real level (1e12 cells). */
#define FUSE_MAX_CELLS 1e12

/* ---- edges, for the boundary test and the manifold check ---- */

typedef struct fuse_edge { uint32_t a, b; } fuse_edge;

/* The edges of the kept faces (each face's consecutive corner pairs, after
 * map when map is not NULL and only kept corners), as sorted (low, high)
 * pairs into e; returns how many. Edges whose two ends map to one point are
 * left out (the face drops that corner). */
static strata_status collect_edges(strata_context *ctx, const strata_geo *mesh, const uint32_t *map,
                                   const unsigned char *keep_face, const unsigned char *keep_corner, fuse_edge *e,
                                   size_t *count) {
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    size_t n = 0;
    strata_status s;
    for (size_t f = 0; f < mesh->nfaces; f++) {
        if ((f & 0x3ffff) == 0x3ffff && (s = strata_check_stop(ctx, "fuse"))) return s;
        if (keep_face && !keep_face[f]) continue;
        uint32_t first = UINT32_MAX, prev = UINT32_MAX;
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            if (keep_corner && !keep_corner[c]) continue;
            uint32_t p = map ? map[cp[c]] : cp[c];
            if (first == UINT32_MAX) first = p;
            else if (p != prev) { e[n].a = p < prev ? p : prev; e[n].b = p < prev ? prev : p; n++; }
            prev = p;
        }
        if (first != UINT32_MAX && prev != first) {
            e[n].a = first < prev ? first : prev; e[n].b = first < prev ? prev : first; n++;
        }
    }
    *count = n; /* sort_edges orders them */
    return STRATA_OK;
}

/* Sorts the edges by (a, b): an LSD radix sort of the 64-bit keys a << 32 | b,
 * 8 bits a pass, polling for a stop during every pass (a qsort of the 6 M
 * edges of a 2 M-triangle mesh takes about half a second without a chance to
 * stop). Equal keys are equal edges, so the order is qsort's. */
static strata_status sort_edges(strata_context *ctx, fuse_edge *e, size_t n) {
    if (n < 2) return STRATA_OK;
    strata_status s = strata_check_memory(ctx, "fuse: sorting the edges", (double)n * 16.0, NULL);
    if (s) return s;
    uint64_t *k = strata_malloc(n * sizeof *k), *t = strata_malloc(n * sizeof *t);
    if (!k || !t) { strata_free(k); strata_free(t); return strata_fail(ctx, STRATA_ERR_NOMEM, "fuse: out of memory for %zu edges", n); }
    for (size_t i = 0; i < n; i++) k[i] = (uint64_t)e[i].a << 32 | e[i].b;
    for (int shift = 0; shift < 64 && !s; shift += 8) {
        size_t count[257] = {0};
        if ((s = strata_check_stop(ctx, "fuse"))) break;
        for (size_t i = 0; i < n; i++) count[((k[i] >> shift) & 0xff) + 1]++;
        if (count[((k[0] >> shift) & 0xff) + 1] == n) continue; /* one digit everywhere */
        for (int b = 0; b < 256; b++) count[b + 1] += count[b];
        for (size_t i = 0; i < n; i++) {
            if ((i & 0x3ffff) == 0x3ffff && (s = strata_check_stop(ctx, "fuse"))) break;
            t[count[(k[i] >> shift) & 0xff]++] = k[i];
        }
        uint64_t *x = k; k = t; t = x;
    }
    if (!s)
        for (size_t i = 0; i < n; i++) { e[i].a = (uint32_t)(k[i] >> 32); e[i].b = (uint32_t)k[i]; }
    strata_free(k);
    strata_free(t);
    return s;
}

/* Faces and corners that survive a point map (see strata_mesh_fuse). */
static void surviving_faces(const strata_geo *mesh, const uint32_t *map, unsigned char *keep_face,
                            unsigned char *keep_corner, size_t *removed_faces, size_t *removed_corners) {
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    *removed_faces = *removed_corners = 0;
    for (size_t f = 0; f < mesh->nfaces; f++) {
        const uint32_t b = fs[f], en = fs[f + 1];
        size_t kept = 0;
        uint32_t first = 0, prev = 0;
        for (uint32_t c = b; c < en; c++) {
            uint32_t p = map[cp[c]];
            keep_corner[c] = kept == 0 || p != prev;
            if (keep_corner[c]) {
                if (kept == 0) first = p;
                prev = p;
                kept++;
            }
        }
        /* the last kept corner equal to the first closes the loop on itself */
        for (uint32_t c = en; kept > 1 && c-- > b;)
            if (keep_corner[c]) {
                if (map[cp[c]] == first) { keep_corner[c] = 0; kept--; }
                break;
            }
        size_t distinct = 0;
        if (kept >= 3) {
            /* distinct points among the kept corners (non-consecutive repeats,
             * a pinched polygon, still count once); polygons are small */
            for (uint32_t c = b; c < en; c++) {
                if (!keep_corner[c]) continue;
                int seen = 0;
                for (uint32_t q = b; q < c && !seen; q++) seen = keep_corner[q] && map[cp[q]] == map[cp[c]];
                distinct += !seen;
                if (distinct >= 3) break;
            }
        }
        keep_face[f] = distinct >= 3;
        if (keep_face[f]) *removed_corners += (en - b) - kept;
        else (*removed_faces)++;
    }
}

/* Rounds of blocking before giving up on a merge: each round blocks every
 * cluster that made an edge non-manifold, so the rounds needed are the
 * longest chain of clusters that only go wrong once a neighbour is blocked;
 * the canyon needs 2. */
#define FUSE_MAX_ROUNDS 32

strata_status strata_mesh_fuse(strata_context *ctx, const strata_geo *mesh, float distance_m, strata_geo **out,
                               strata_fuse_report *report) {
    if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "fuse: missing output");
    *out = NULL;
    if (report) memset(report, 0, sizeof *report);
    if (mesh->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "fuse: needs a mesh");
    if (!isfinite(distance_m) || distance_m < 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "fuse: distance must be finite and >= 0 (got %g)", (double)distance_m);
    if (mesh->npoints > UINT32_MAX - 1)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "fuse: %zu points exceed the 32-bit index limit", mesh->npoints);
    const float *P = strata_geo_P(mesh);
    const size_t np = mesh->npoints;
    for (size_t i = 0; i < 3 * np; i++)
        if (!isfinite(P[i])) return strata_fail(ctx, STRATA_ERR_INVALID, "fuse: point %zu is not finite", i / 3 + 1);
    if (distance_m == 0) {
        double median;
        strata_status s = strata_mesh_edge_lengths(ctx, mesh, NULL, &median);
        /* only a mesh without faces is the user's to fix; out of memory and a
         * stop keep their own message */
        if (s == STRATA_ERR_INVALID)
            return strata_fail(ctx, s, "fuse: the default distance (half the median edge length) needs faces");
        if (s) return s;
        distance_m = (float)(0.5 * median);
        if (!(distance_m > 0))
            return strata_fail(ctx, STRATA_ERR_INVALID, "fuse: the median edge length is 0; give a distance");
    }
    float mn[3], mx[3];
    strata_geo_bounds(mesh, mn, mx);
    for (int k = 0; k < 3 && np; k++)
        if (((double)mx[k] - mn[k]) / distance_m > FUSE_MAX_CELLS)
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "fuse: distance %g m is too small for a mesh %g m across (more than 1e12 cells)",
                               (double)distance_m, (double)mx[k] - mn[k]);

    strata_status s = STRATA_OK;
    const size_t nc = mesh->ncorners;
    cell_entry *e = strata_malloc((np ? np : 1) * sizeof *e);
    uint32_t *parent = strata_malloc((np ? np : 1) * sizeof *parent);
    uint32_t *map = strata_malloc((np ? np : 1) * sizeof *map);
    unsigned char *flags = strata_calloc(np ? np : 1, 1); /* 1: on an open edge; 2: blocked */
    unsigned char *keep_face = strata_malloc(mesh->nfaces ? mesh->nfaces : 1);
    unsigned char *keep_corner = strata_malloc(nc ? nc : 1);
    fuse_edge *edges = strata_malloc((nc ? nc : 1) * sizeof *edges);
    size_t *cluster_size = strata_malloc((np ? np : 1) * sizeof *cluster_size);
    if (!e || !parent || !map || !flags || !keep_face || !keep_corner || !edges || !cluster_size) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "fuse: out of memory for %zu points", np);
        goto done;
    }
    const double d = distance_m, d2 = d * d;
    /* The input's edges: a point on an edge used by one face lies on an open
     * boundary; non-manifold input edges are counted so fusing is judged only
     * by the ones it would add. */
    size_t ne = 0, input_nonmanifold = 0;
    if ((s = collect_edges(ctx, mesh, NULL, NULL, NULL, edges, &ne)) || (s = sort_edges(ctx, edges, ne))) goto done;
    for (size_t i = 0; i < ne;) {
        size_t j = i;
        while (j < ne && edges[j].a == edges[i].a && edges[j].b == edges[i].b) j++;
        if (j - i == 1) flags[edges[i].a] |= 1, flags[edges[i].b] |= 1;
        if (j - i > 2) input_nonmanifold++;
        i = j;
    }
    /* boundary points only, sorted by cell, for the weld search */
    size_t nb = 0;
    for (size_t i = 0; i < np; i++) {
        if (!(flags[i] & 1)) continue;
        for (int k = 0; k < 3; k++) e[nb].c[k] = (int64_t)floor(((double)P[3 * i + k] - mn[k]) / d);
        e[nb++].point = (uint32_t)i;
    }
    if ((s = sort_entries(ctx, e, nb))) goto done;

    size_t removed_faces = 0, removed_corners = 0, nout = 0;
    for (int round = 0;; round++) {
        for (size_t i = 0; i < np; i++) parent[i] = (uint32_t)i;
        /* 1. short edges collapse: a sliver the mesher left along a cutting line */
        for (size_t i = 0; i < ne; i++) {
            if ((i & 0xffff) == 0xffff && (s = strata_check_stop(ctx, "fuse"))) goto done;
            const uint32_t a = edges[i].a, b = edges[i].b;
            if ((flags[a] | flags[b]) & 2) continue;
            const float *pa = P + 3 * (size_t)a, *pb = P + 3 * (size_t)b;
            double ex = (double)pa[0] - pb[0], ey = (double)pa[1] - pb[1], ez = (double)pa[2] - pb[2];
            if (ex * ex + ey * ey + ez * ez <= d2) uf_union(parent, a, b);
        }
        /* 2. open boundaries weld to close-by open boundaries (split seams, a
         * triangle soup). A point inside a surface never merges with a point it
         * shares no edge with: across a thin gap that would join two surfaces
         * that must stay apart. Each point looks at the 27 cells around its
         * own; distances in double from the float positions. */
        for (size_t i = 0; i < nb; i++) {
            if ((i & 0x3fff) == 0x3fff && (s = strata_check_stop(ctx, "fuse"))) goto done;
            const uint32_t pi = e[i].point;
            if (flags[pi] & 2) continue;
            const float *a = P + 3 * (size_t)pi;
            for (int dx = -1; dx <= 1; dx++)
                for (int dy = -1; dy <= 1; dy++)
                    for (int dz = -1; dz <= 1; dz++) {
                        int64_t key[3] = {e[i].c[0] + dx, e[i].c[1] + dy, e[i].c[2] + dz};
                        for (size_t j = find_cell(e, nb, key); j < nb && cmp_cell_key(e[j].c, key) == 0; j++) {
                            const uint32_t pj = e[j].point;
                            if (pj <= pi || (flags[pj] & 2)) continue;
                            const float *b = P + 3 * (size_t)pj;
                            double ex = (double)a[0] - b[0], ey = (double)a[1] - b[1], ez = (double)a[2] - b[2];
                            if (ex * ex + ey * ey + ez * ez <= d2) uf_union(parent, pi, pj);
                        }
                    }
        }
        /* New numbering in order of the lowest index of each cluster: a root is
         * always met before the other members of its cluster. */
        nout = 0;
        for (size_t i = 0; i < np; i++) cluster_size[i] = 0;
        for (size_t i = 0; i < np; i++) {
            uint32_t r = uf_find(parent, (uint32_t)i);
            map[i] = r == i ? (uint32_t)nout++ : map[r];
            cluster_size[map[i]]++;
        }
        /* Faces: drop a corner equal to the one before it (cyclically), then
         * faces with fewer than 3 distinct points left. */
        surviving_faces(mesh, map, keep_face, keep_corner, &removed_faces, &removed_corners);
        if ((s = strata_check_stop(ctx, "fuse"))) goto done;
        /* 3. the manifold check: an edge of the fused mesh used by more than
         * two faces (where the input had none) blocks the clusters at its
         * ends, and the round runs again without them */
        size_t nfe = 0, bad = 0, blocked = 0;
        if ((s = collect_edges(ctx, mesh, map, keep_face, keep_corner, edges, &nfe)) || (s = sort_edges(ctx, edges, nfe)))
            goto done;
        for (size_t i = 0; i < nfe;) {
            size_t j = i;
            while (j < nfe && edges[j].a == edges[i].a && edges[j].b == edges[i].b) j++;
            if (j - i > 2) {
                bad++;
                for (int k = 0; k < 2; k++) {
                    uint32_t q = k ? edges[i].b : edges[i].a;
                    if (cluster_size[q] > 1) { cluster_size[q] = 0; blocked++; } /* 0: block this cluster */
                }
            }
            i = j;
        }
        if (bad <= input_nonmanifold || blocked == 0 || round + 1 >= FUSE_MAX_ROUNDS) {
            if (bad > input_nonmanifold && blocked > 0)
                strata_warn(ctx, "fuse: %zu merges still make edges non-manifold after %d rounds", blocked,
                            FUSE_MAX_ROUNDS);
            break;
        }
        for (size_t i = 0; i < np; i++)
            if (cluster_size[map[i]] == 0) flags[i] |= 2;
        /* the edge list held the fused edges: rebuild the input's */
        if ((s = collect_edges(ctx, mesh, NULL, NULL, NULL, edges, &ne)) || (s = sort_edges(ctx, edges, ne))) goto done;
    }
    s = strata_mesh_remap(ctx, mesh, map, nout, keep_face, keep_corner, out);
    if (s == STRATA_OK && report) {
        report->merged_points = np - nout;
        report->removed_faces = removed_faces;
        report->removed_corners = removed_corners;
        report->distance_m = distance_m;
    }
done:
    strata_free(e);
    strata_free(parent);
    strata_free(map);
    strata_free(flags);
    strata_free(keep_face);
    strata_free(keep_corner);
    strata_free(edges);
    strata_free(cluster_size);
    return s;
}
