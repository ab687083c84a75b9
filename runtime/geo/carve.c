/* Regional carving: the ground as a grid, its patches, and the stitch of a
 * meshed region into it (carve.h). */
#include "geo/carve.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FAIL(...) strata_fail(ctx, STRATA_ERR_INVALID, __VA_ARGS__)
#define OOM() strata_fail(ctx, STRATA_ERR_NOMEM, "carve: out of memory")

/* ------------------------------------------------------------------------
 * the ground's grid
 * ------------------------------------------------------------------------ */

static int cmp_float(const void *pa, const void *pb) {
    float a = *(const float *)pa, b = *(const float *)pb;
    return a < b ? -1 : a > b;
}

/* sorted distinct values of one coordinate of P; NULL on OOM */
static double *lines_of(const float *P, size_t np, int axis, size_t *n) {
    float *v = strata_malloc(np * sizeof *v);
    if (!v) return NULL;
    for (size_t i = 0; i < np; i++) v[i] = P[3 * i + axis];
    qsort(v, np, sizeof *v, cmp_float);
    size_t m = 0;
    for (size_t i = 0; i < np; i++)
        if (m == 0 || v[i] != v[m - 1]) v[m++] = v[i];
    double *L = strata_malloc((m ? m : 1) * sizeof *L);
    if (L)
        for (size_t i = 0; i < m; i++) L[i] = v[i];
    strata_free(v);
    *n = m;
    return L;
}

static size_t find_line(const double *L, size_t n, float v) {
    size_t lo = 0, hi = n;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (L[mid] <= v) lo = mid;
        else hi = mid;
    }
    return lo;
}

void strata_hgrid_free(strata_hgrid *g) {
    if (!g) return;
    strata_free(g->X);
    strata_free(g->Z);
    strata_free(g->point);
    strata_free(g->diag);
    memset(g, 0, sizeof *g);
}

strata_status strata_hgrid_detect(strata_context *ctx, const strata_geo *mesh, strata_hgrid *g) {
    memset(g, 0, sizeof *g);
    if (mesh->kind != STRATA_MESH || mesh->nfaces == 0 || !strata_geo_all_triangles(mesh))
        return FAIL("carve: the ground must be a triangle mesh with faces");
    size_t np = mesh->npoints, nf = mesh->nfaces;
    if (np > UINT32_MAX / 2) return FAIL("carve: the ground has too many points");
    const float *P = strata_geo_P(mesh);
    const uint32_t *cp = strata_geo_corners(mesh);
    strata_status s = strata_check_memory(ctx, "carve: the ground's grid", (double)np * 28 + (double)nf, NULL);
    if (s) return s;
    uint32_t *pi = NULL, *pk = NULL;
    unsigned char *seen = NULL;
    g->X = lines_of(P, np, 0, &g->nx);
    g->Z = lines_of(P, np, 2, &g->nz);
    if (!g->X || !g->Z) { s = OOM(); goto fail; }
    if (g->nx < 2 || g->nz < 2 || g->nx * g->nz != np) {
        s = FAIL("carve: the ground is not a grid in X and Z: %zu points lie on %zu x %zu lines", np, g->nx, g->nz);
        goto fail;
    }
    size_t cells = (g->nx - 1) * (g->nz - 1);
    g->point = strata_malloc(np * sizeof *g->point);
    g->diag = strata_malloc(cells);
    pi = strata_malloc(np * sizeof *pi);
    pk = strata_malloc(np * sizeof *pk);
    seen = strata_calloc(cells, 1);
    if (!g->point || !g->diag || !pi || !pk || !seen) { s = OOM(); goto fail; }
    for (size_t i = 0; i < np; i++) g->point[i] = UINT32_MAX;
    for (size_t p = 0; p < np; p++) {
        size_t i = find_line(g->X, g->nx, P[3 * p]), k = find_line(g->Z, g->nz, P[3 * p + 2]);
        size_t slot = i + g->nx * k;
        if (g->point[slot] != UINT32_MAX) {
            s = FAIL("carve: the ground is not a grid: points %u and %zu lie on one line crossing",
                     g->point[slot] + 1, p + 1);
            goto fail;
        }
        g->point[slot] = (uint32_t)p;
        pi[p] = (uint32_t)i;
        pk[p] = (uint32_t)k;
    }
    if (nf != 2 * cells) {
        s = FAIL("carve: the ground is not a grid: %zu faces for %zu cells (two triangles each)", nf, cells);
        goto fail;
    }
    for (size_t f = 0; f < nf; f++) {
        uint32_t c[3] = {cp[3 * f], cp[3 * f + 1], cp[3 * f + 2]};
        uint32_t i0 = pi[c[0]], k0 = pk[c[0]];
        for (int j = 1; j < 3; j++) {
            if (pi[c[j]] < i0) i0 = pi[c[j]];
            if (pk[c[j]] < k0) k0 = pk[c[j]];
        }
        int have = 0; /* bit (di + 2 dk): corner (i0 + di, k0 + dk) present */
        int bad = 0;
        for (int j = 0; j < 3; j++) {
            uint32_t di = pi[c[j]] - i0, dk = pk[c[j]] - k0;
            if (di > 1 || dk > 1) bad = 1;
            else have |= 1 << (di + 2 * dk);
        }
        int missing = 15 & ~have;
        /* one corner missing; missing (0,0) or (1,1): the diagonal is (1,0)-(0,1) */
        int d = missing == 1 || missing == 8 ? 1 : missing == 2 || missing == 4 ? 0 : -1;
        if (bad || d < 0 || i0 >= g->nx - 1 || k0 >= g->nz - 1) {
            s = FAIL("carve: the ground is not a grid: face %zu is not half of a grid cell", f + 1);
            goto fail;
        }
        size_t cell = i0 + (g->nx - 1) * (size_t)k0;
        /* a cell's two triangles: one each side of the same diagonal */
        int bit = missing == 1 || missing == 2 ? 1 : 2;
        if ((seen[cell] & bit) || (seen[cell] && g->diag[cell] != d)) {
            s = FAIL("carve: the ground is not a grid: face %zu overlaps another in its cell", f + 1);
            goto fail;
        }
        seen[cell] |= (unsigned char)bit;
        g->diag[cell] = (unsigned char)d;
    }
    strata_free(pi);
    strata_free(pk);
    strata_free(seen);
    return STRATA_OK;
fail:
    strata_free(pi);
    strata_free(pk);
    strata_free(seen);
    strata_hgrid_free(g);
    return s;
}

double strata_hgrid_line(const strata_hgrid *g, int axis, int64_t i) {
    const double *L = axis ? g->Z : g->X;
    int64_t n = (int64_t)(axis ? g->nz : g->nx);
    if (i >= 0 && i < n) return L[i];
    double v = i < 0 ? L[0] + (double)i * (L[1] - L[0]) : L[n - 1] + (double)(i - (n - 1)) * (L[n - 1] - L[n - 2]);
    return (double)(float)v;
}

static int64_t clamp64(int64_t v, int64_t lo, int64_t hi) { return v < lo ? lo : v > hi ? hi : v; }

strata_status strata_hgrid_patch(strata_context *ctx, const strata_geo *mesh, const strata_hgrid *g, int64_t i0,
                                 int64_t i1, int64_t k0, int64_t k1, strata_geo **out) {
    *out = NULL;
    if (!(i1 > i0) || !(k1 > k0) || i1 - i0 > (1 << 20) || k1 - k0 > (1 << 20))
        return FAIL("carve: a patch needs at least one cell (lines %lld..%lld x %lld..%lld)", (long long)i0,
                    (long long)i1, (long long)k0, (long long)k1);
    size_t nxp = (size_t)(i1 - i0 + 1), nzp = (size_t)(k1 - k0 + 1), np = nxp * nzp;
    size_t nt = 2 * (nxp - 1) * (nzp - 1);
    strata_status s = strata_check_memory(ctx, "carve: a region's ground patch", (double)np * 24 + (double)nt * 24, NULL);
    if (s) return s;
    float *P = strata_malloc(np * 3 * sizeof *P);
    uint32_t *T = strata_malloc(nt * 3 * sizeof *T);
    if (!P || !T) { strata_free(P); strata_free(T); return OOM(); }
    const float *GP = strata_geo_P(mesh);
    int64_t nx = (int64_t)g->nx, nz = (int64_t)g->nz;
    for (size_t k = 0; k < nzp; k++)
        for (size_t i = 0; i < nxp; i++) {
            int64_t gi = i0 + (int64_t)i, gk = k0 + (int64_t)k;
            uint32_t p = g->point[clamp64(gi, 0, nx - 1) + nx * clamp64(gk, 0, nz - 1)];
            float *q = P + 3 * (i + nxp * k);
            q[0] = (float)strata_hgrid_line(g, 0, gi);
            q[1] = GP[3 * (size_t)p + 1];
            q[2] = (float)strata_hgrid_line(g, 1, gk);
        }
    size_t t = 0;
    for (size_t k = 0; k + 1 < nzp; k++)
        for (size_t i = 0; i + 1 < nxp; i++) {
            int64_t ci = clamp64(i0 + (int64_t)i, 0, nx - 2), ck = clamp64(k0 + (int64_t)k, 0, nz - 2);
            uint32_t a = (uint32_t)(i + nxp * k), b = a + 1, c = (uint32_t)(a + nxp), d = c + 1;
            /* a = (i, k), b = (i+1, k), c = (i, k+1), d = (i+1, k+1); both triangles face +Y */
            uint32_t *o = T + 3 * t;
            if (g->diag[ci + (nx - 1) * ck] == 0) {
                o[0] = a; o[1] = c; o[2] = d;
                o[3] = a; o[4] = d; o[5] = b;
            } else {
                o[0] = a; o[1] = c; o[2] = b;
                o[3] = b; o[4] = c; o[5] = d;
            }
            t += 2;
        }
    s = strata_mesh_from_triangles(ctx, P, np, T, nt, out);
    strata_free(P);
    strata_free(T);
    return s;
}

/* ------------------------------------------------------------------------
 * the stitch
 * ------------------------------------------------------------------------ */

typedef struct fvec { float *v; size_t n, cap; } fvec;     /* points, 3 floats each */
typedef struct uvec { uint32_t *v; size_t n, cap; } uvec;

static int fvec_push(fvec *a, const float p[3]) {
    if (a->n == a->cap) {
        size_t c = a->cap ? 2 * a->cap : 1024;
        float *v = strata_realloc(a->v, c * 3 * sizeof *v);
        if (!v) return -1;
        a->v = v;
        a->cap = c;
    }
    memcpy(a->v + 3 * a->n++, p, 3 * sizeof *p);
    return 0;
}

static int uvec_push(uvec *a, uint32_t x) {
    if (a->n == a->cap) {
        size_t c = a->cap ? 2 * a->cap : 1024;
        uint32_t *v = strata_realloc(a->v, c * sizeof *v);
        if (!v) return -1;
        a->v = v;
        a->cap = c;
    }
    a->v[a->n++] = x;
    return 0;
}

static int same_pos(const float *a, const float *b) { return memcmp(a, b, 3 * sizeof *a) == 0; }

/* points made by the clip, welded by their position bits */
typedef struct weld {
    uint32_t *slot; /* point index + 1; 0 empty */
    unsigned bits;
    size_t n;
} weld;

static uint64_t pos_hash(const float *p) {
    uint32_t b[3];
    memcpy(b, p, sizeof b);
    uint64_t h = ((uint64_t)b[0] * 0x9E3779B97F4A7C15ull) ^ ((uint64_t)b[1] * 0xC2B2AE3D27D4EB4Full) ^
                 ((uint64_t)b[2] * 0x165667B19E3779F9ull);
    return h ^ (h >> 29);
}

/* the index of point p in pts (appending it when new; `own`, when not
 * UINT32_MAX, is p's index already in pts, recorded instead); UINT32_MAX on OOM */
static uint32_t weld_add(weld *w, fvec *pts, const float p[3], uint32_t own) {
    if (2 * (w->n + 1) > ((size_t)1 << w->bits)) {
        unsigned nb = w->bits ? w->bits + 1 : 10;
        uint32_t *ns = strata_calloc((size_t)1 << nb, sizeof *ns);
        if (!ns) return UINT32_MAX;
        size_t mask = ((size_t)1 << nb) - 1;
        if (w->slot)
            for (size_t i = 0; i < ((size_t)1 << w->bits); i++)
                if (w->slot[i]) {
                    size_t h = (size_t)(pos_hash(pts->v + 3 * (size_t)(w->slot[i] - 1)) & mask);
                    while (ns[h]) h = (h + 1) & mask;
                    ns[h] = w->slot[i];
                }
        strata_free(w->slot);
        w->slot = ns;
        w->bits = nb;
    }
    size_t mask = ((size_t)1 << w->bits) - 1, h = (size_t)(pos_hash(p) & mask);
    while (w->slot[h]) {
        if (same_pos(pts->v + 3 * (size_t)(w->slot[h] - 1), p)) return w->slot[h] - 1;
        h = (h + 1) & mask;
    }
    if (own == UINT32_MAX) {
        if (fvec_push(pts, p)) return UINT32_MAX;
        own = (uint32_t)(pts->n - 1);
    }
    w->slot[h] = own + 1;
    w->n++;
    return own;
}

static uint32_t weld_point(weld *w, fvec *pts, const float p[3]) { return weld_add(w, pts, p, UINT32_MAX); }

/* the rectangle's sides: side s holds axis AX(s) at rect value; its points run along OT(s) */
#define AX(s) ((s) < 2 ? 0 : 2)
#define OT(s) ((s) < 2 ? 2 : 0)
static float side_value(const float r[4], int s) { return s == 0 ? r[0] : s == 1 ? r[2] : s == 2 ? r[1] : r[3]; }
static float side_lo(const float r[4], int s) { return s < 2 ? r[1] : r[0]; }
static float side_hi(const float r[4], int s) { return s < 2 ? r[3] : r[2]; }

/* Clips polygon in[0..n) (point indices into pts) to the half-plane
 * sign * (p[axis] - c) >= 0; new points are welded. Returns the new count, or
 * -1 on OOM. */
static int clip_plane(const uint32_t *in, int n, uint32_t *out, int axis, float c, int sign, fvec *pts, weld *w) {
    int m = 0;
    for (int i = 0; i < n; i++) {
        uint32_t u = in[i], v = in[(i + 1) % n];
        float pu = pts->v[3 * (size_t)u + axis], pv = pts->v[3 * (size_t)v + axis];
        int iu = sign * (pu - c) >= 0, iv = sign * (pv - c) >= 0;
        if (iu) out[m++] = u;
        if (iu != iv && pu != c && pv != c) {
            /* the crossing, from the edge's ends in the order of their bits */
            float A[3], B[3], q[3];
            memcpy(A, pts->v + 3 * (size_t)u, sizeof A);
            memcpy(B, pts->v + 3 * (size_t)v, sizeof B);
            if (strata_pos_bits_less(B, A)) { float x[3]; memcpy(x, A, sizeof x); memcpy(A, B, sizeof A); memcpy(B, x, sizeof B); }
            double t = ((double)c - A[axis]) / ((double)B[axis] - A[axis]);
            for (int k = 0; k < 3; k++) q[k] = (float)((double)A[k] + t * ((double)B[k] - A[k]));
            q[axis] = c;
            uint32_t id = weld_point(w, pts, q);
            if (id == UINT32_MAX) return -1;
            out[m++] = id;
        }
    }
    return m;
}

/* a seam edge: face f's edge from corner k to k+1, on side s */
typedef struct seam_edge { uint32_t lo, hi, face; int k, side; } seam_edge;

static int cmp_seam(const void *pa, const void *pb) {
    const seam_edge *a = pa, *b = pb;
    if (a->lo != b->lo) return a->lo < b->lo ? -1 : 1;
    if (a->hi != b->hi) return a->hi < b->hi ? -1 : 1;
    if (a->face != b->face) return a->face < b->face ? -1 : 1;
    return a->k - b->k;
}

/* an insertion: point pt on face f's edge k at parameter t along the side */
typedef struct insert_rec { uint32_t face; int k; double t; uint32_t pt; } insert_rec;

static int cmp_insert(const void *pa, const void *pb) {
    const insert_rec *a = pa, *b = pb;
    if (a->face != b->face) return a->face < b->face ? -1 : 1;
    if (a->k != b->k) return a->k - b->k;
    return a->t < b->t ? -1 : a->t > b->t;
}

/* a seam point: t along the side, s the arclength along the ground's seam
 * line in the side's plane (t, y) */
typedef struct seam_pt { double t, s; float y; uint32_t pt; } seam_pt;

static int cmp_seam_pt(const void *pa, const void *pb) {
    const seam_pt *a = pa, *b = pb;
    if (a->t != b->t) return a->t < b->t ? -1 : 1;
    return a->pt < b->pt ? -1 : a->pt > b->pt;
}

/* The open edges of faces tri[0..nt) (3 indices each, into P) lying on the
 * stitched sides within the rectangle. */
static int seam_edges(const uint32_t *tri, size_t nt, const float *P, const strata_stitch_opts *o, seam_edge **out,
                      size_t *nout) {
    seam_edge *e = NULL;
    size_t n = 0, cap = 0;
    for (size_t f = 0; f < nt; f++)
        for (int k = 0; k < 3; k++) {
            uint32_t a = tri[3 * f + k], b = tri[3 * f + (k + 1) % 3];
            if (a == b) continue; /* a triangle the side weld collapsed (dropped at the end) */
            const float *pa = P + 3 * (size_t)a, *pb = P + 3 * (size_t)b;
            for (int s = 0; s < 4; s++) {
                float c = side_value(o->rect, s), lo = side_lo(o->rect, s), hi = side_hi(o->rect, s);
                int ax = AX(s), ot = OT(s);
                if (pa[ax] != c || pb[ax] != c || pa[ot] < lo || pa[ot] > hi || pb[ot] < lo || pb[ot] > hi) continue;
                if (n == cap) {
                    cap = cap ? 2 * cap : 256;
                    seam_edge *ne = strata_realloc(e, cap * sizeof *ne);
                    if (!ne) { strata_free(e); return -1; }
                    e = ne;
                }
                e[n++] = (seam_edge){a < b ? a : b, a < b ? b : a, (uint32_t)f, k, s};
                break;
            }
        }
    /* open: used by one face only */
    if (n) qsort(e, n, sizeof *e, cmp_seam);
    size_t m = 0;
    for (size_t i = 0; i < n;) {
        size_t j = i + 1;
        while (j < n && e[j].lo == e[i].lo && e[j].hi == e[i].hi) j++;
        if (j - i == 1) e[m++] = e[i];
        i = j;
    }
    *out = e;
    *nout = m;
    return 0;
}

/* The ground's seam points of side s: the ends of its open edges on it,
 * sorted by t, each once, with their arclength s. Checks that they chain from
 * lo to hi (one edge between each consecutive pair). Returns the count, 0 when
 * the side has none, -1 when they do not form one line, -2 on OOM. */
static long side_points(const seam_edge *e, size_t ne, int s, const float *P, const strata_stitch_opts *o,
                        seam_pt **out) {
    size_t n = 0;
    for (size_t i = 0; i < ne; i++) n += e[i].side == s;
    *out = NULL;
    if (n == 0) return 0;
    seam_pt *p = strata_malloc(2 * n * sizeof *p);
    if (!p) return -2;
    size_t m = 0;
    int ot = OT(s);
    for (size_t i = 0; i < ne; i++) {
        if (e[i].side != s) continue;
        uint32_t ab[2] = {e[i].lo, e[i].hi};
        for (int j = 0; j < 2; j++) {
            const float *q = P + 3 * (size_t)ab[j];
            p[m++] = (seam_pt){q[ot], 0, q[1], ab[j]};
        }
    }
    qsort(p, m, sizeof *p, cmp_seam_pt);
    size_t u = 0;
    for (size_t i = 0; i < m; i++) {
        if (u && p[i].t == p[u - 1].t) {
            if (p[i].pt != p[u - 1].pt) { strata_free(p); return -1; } /* two points at one place */
            continue;
        }
        p[u++] = p[i];
    }
    /* a single line from corner to corner: n edges join n + 1 points, first at lo, last at hi */
    if (u != n + 1 || p[0].t != side_lo(o->rect, s) || p[u - 1].t != side_hi(o->rect, s)) { strata_free(p); return -1; }
    for (size_t i = 1; i < u; i++) p[i].s = p[i - 1].s + hypot(p[i].t - p[i - 1].t, (double)p[i].y - p[i - 1].y);
    *out = p;
    return (long)u;
}

typedef struct end_rec { uint32_t pt, edge; } end_rec;
static int cmp_end(const void *pa, const void *pb) {
    const end_rec *a = pa, *b = pb;
    if (a->pt != b->pt) return a->pt < b->pt ? -1 : 1;
    return a->edge < b->edge ? -1 : a->edge > b->edge;
}

/* The region's seam on side s as the walk along its open edges from the
 * corner at lo to the corner at hi (where a steep slope meets the side, the
 * mesher's line may step back and forth in t: the walk, not t, orders it).
 * Returns the count, -1 when the edges are not one line from corner to
 * corner, -2 on OOM. */
static long region_chain(const seam_edge *e, size_t ne, int s, const float *P, const strata_stitch_opts *o,
                         seam_pt **out) {
    *out = NULL;
    size_t n = 0;
    for (size_t i = 0; i < ne; i++) n += e[i].side == s;
    if (n == 0) return -1;
    uint32_t *ea = strata_malloc(2 * n * sizeof *ea);
    end_rec *en = strata_malloc(2 * n * sizeof *en);
    seam_pt *p = strata_malloc((n + 1) * sizeof *p);
    long r = -1;
    if (!ea || !en || !p) { r = -2; goto fail; }
    size_t m = 0;
    for (size_t i = 0; i < ne; i++) {
        if (e[i].side != s) continue;
        ea[2 * m] = e[i].lo;
        ea[2 * m + 1] = e[i].hi;
        en[2 * m] = (end_rec){e[i].lo, (uint32_t)m};
        en[2 * m + 1] = (end_rec){e[i].hi, (uint32_t)m};
        m++;
    }
    qsort(en, 2 * n, sizeof *en, cmp_end);
    int ot = OT(s);
    float lo = side_lo(o->rect, s), hi = side_hi(o->rect, s);
    /* the start: the one end point at t = lo, used by one edge */
    long start = -1;
    for (size_t i = 0; i < 2 * n;) {
        size_t j = i + 1;
        while (j < 2 * n && en[j].pt == en[i].pt) j++;
        if (j - i > 2) goto fail; /* a point where the line branches */
        if (j - i == 1 && P[3 * (size_t)en[i].pt + ot] == lo) {
            if (start >= 0) goto fail;
            start = (long)i;
        }
        i = j;
    }
    if (start < 0) goto fail;
    uint32_t cur = en[start].pt, edge = en[start].edge;
    size_t k = 0;
    for (;;) {
        const float *q = P + 3 * (size_t)cur;
        p[k++] = (seam_pt){q[ot], 0, q[1], cur};
        if (k > n) break;
        uint32_t next = ea[2 * edge] == cur ? ea[2 * edge + 1] : ea[2 * edge];
        /* next's other edge */
        size_t a = 0, b = 2 * n;
        while (a < b) {
            size_t mid = (a + b) / 2;
            if (en[mid].pt < next) a = mid + 1;
            else b = mid;
        }
        uint32_t other = UINT32_MAX;
        for (size_t i = a; i < 2 * n && en[i].pt == next; i++)
            if (en[i].edge != edge) other = en[i].edge;
        cur = next;
        if (other == UINT32_MAX) {
            q = P + 3 * (size_t)cur;
            p[k++] = (seam_pt){q[ot], 0, q[1], cur};
            break;
        }
        edge = other;
    }
    if (k != n + 1 || p[k - 1].t != hi) goto fail; /* a loop beside the line, or it ends short of the corner */
    strata_free(ea);
    strata_free(en);
    *out = p;
    return (long)k;
fail:
    strata_free(ea);
    strata_free(en);
    strata_free(p);
    return r;
}

/* The closest point to (t, y) on the ground's seam line g (in the side's
 * plane): its arclength, and the segment and the parameter on it. */
static double chain_project(const seam_pt *g, long ng, double t, double y, long *seg, double *u) {
    double best = INFINITY, bs = 0;
    for (long j = 0; j + 1 < ng; j++) {
        double dt = g[j + 1].t - g[j].t, dy = (double)g[j + 1].y - g[j].y, L2 = dt * dt + dy * dy;
        double v = L2 > 0 ? ((t - g[j].t) * dt + (y - g[j].y) * dy) / L2 : 0;
        if (v < 0) v = 0;
        if (v > 1) v = 1;
        double ct = g[j].t + v * dt, cy = g[j].y + v * dy, d = (ct - t) * (ct - t) + (cy - y) * (cy - y);
        if (d < best) {
            best = d;
            bs = g[j].s + v * (g[j + 1].s - g[j].s);
            *seg = j;
            *u = v;
        }
    }
    return bs;
}

/* a ground seam point's arclength on side sd, found by its t (ground seam points are unique in t) */
static double ground_s(const seam_pt *g, long ng, double t) {
    long a = 0, b = ng - 1;
    while (a < b) {
        long mid = (a + b) / 2;
        if (g[mid].t < t) a = mid + 1;
        else b = mid;
    }
    return g[a].s;
}

/* a triangle with points inserted on its edges, split by fans (carve.h) */
typedef struct tri_out { uvec *tri; uvec *origin; uint32_t from; } tri_out;

static int emit(tri_out *T, uint32_t a, uint32_t b, uint32_t c, const uint32_t *La, size_t na, const uint32_t *Lb,
                size_t nb, const uint32_t *Lc, size_t nc) {
    if (na) {
        /* fan from c over a -> La... -> b: the first piece keeps edge c->a, the last edge b->c */
        if (emit(T, a, La[0], c, NULL, 0, NULL, 0, Lc, nc)) return -1;
        for (size_t i = 0; i + 1 < na; i++)
            if (emit(T, La[i], La[i + 1], c, NULL, 0, NULL, 0, NULL, 0)) return -1;
        return emit(T, La[na - 1], b, c, NULL, 0, Lb, nb, NULL, 0);
    }
    if (nb) return emit(T, b, c, a, Lb, nb, Lc, nc, NULL, 0);
    if (nc) return emit(T, c, a, b, Lc, nc, NULL, 0, NULL, 0);
    if (a == b || b == c || c == a) return 0; /* a seam edge merged to one point */
    if (uvec_push(T->tri, a) || uvec_push(T->tri, b) || uvec_push(T->tri, c) || uvec_push(T->origin, T->from)) return -1;
    return 0;
}

/* one face attribute of the output: its name, type, components and where it comes from */
typedef struct out_attr {
    char name[STRATA_ATTR_NAME_MAX];
    strata_attr_type type;
    int components;
    const strata_attr *g, *r; /* ground's, region's (NULL: absent there) */
    int g_const;              /* the ground has none but gets 1 (its synthetic source / terrain group) */
} out_attr;

static int add_out_attr(out_attr *A, int *n, const strata_attr *a, int from_region) {
    for (int i = 0; i < *n; i++)
        if (!strcmp(A[i].name, a->name)) {
            if (A[i].type != a->type || A[i].components != a->components) return -1;
            if (from_region) A[i].r = a;
            else A[i].g = a;
            return 0;
        }
    if (*n >= 256) return -2;
    out_attr *o = &A[(*n)++];
    memset(o, 0, sizeof *o);
    snprintf(o->name, sizeof o->name, "%s", a->name);
    o->type = a->type;
    o->components = a->components;
    if (from_region) o->r = a;
    else o->g = a;
    return 0;
}

strata_status strata_carve_stitch(strata_context *ctx, const strata_geo *ground, const strata_geo *region,
                                  const strata_stitch_opts *o, strata_geo **out, strata_stitch_report *report) {
    *out = NULL;
    strata_stitch_report rep;
    memset(&rep, 0, sizeof rep);
    const float *R4 = o->rect;
    if (!(R4[0] < R4[2]) || !(R4[1] < R4[3])) return FAIL("carve: a region's rectangle is empty");
    if (ground->kind != STRATA_MESH || !strata_geo_all_triangles(ground) ||
        region->kind != STRATA_MESH || !strata_geo_all_triangles(region))
        return FAIL("carve: the stitch needs two triangle meshes");
    size_t gnp = ground->npoints, gnf = ground->nfaces, rnp = region->npoints, rnf = region->nfaces;
    double est = ((double)gnp + rnp) * 40 + ((double)gnf + rnf) * 64;
    strata_status s = strata_check_memory(ctx, "carve: the stitch", est, NULL);
    if (s) return s;

    const float *GP = strata_geo_P(ground);
    const uint32_t *gc = strata_geo_corners(ground), *rc = strata_geo_corners(region);
    float snap = (float)o->snap_m;

    fvec rp = {0};   /* the region's points, snapped, then the clip's new points */
    weld w = {0};
    uvec rtri = {0}, rorig = {0};   /* the clipped region: triangles and their region face */
    uvec origin = {0};              /* per output triangle: its ground face, or gnf + its region face */
    uvec gface = {0};               /* per kept ground triangle: its ground face */
    unsigned char *keep = NULL;
    seam_edge *ge = NULL, *re = NULL;
    size_t nge = 0, nre = 0;
    seam_pt *gs[4] = {0}, *rs[4] = {0};
    long ngs[4] = {0}, nrs[4] = {0};
    uint32_t *gmap = NULL, *rmap = NULL;
    insert_rec *ins = NULL;
    size_t nins = 0, capins = 0;
    float *OP = NULL;
    strata_geo *g = NULL;

    /* ---- 1. the region: snapped, then clipped to the rectangle ---- */
    for (size_t i = 0; i < rnp; i++) {
        float p[3];
        memcpy(p, strata_geo_P(region) + 3 * i, sizeof p);
        for (int sd = 0; sd < 4; sd++) {
            float c = side_value(R4, sd);
            int ax = AX(sd), ot = OT(sd);
            if (fabsf(p[ax] - c) < snap && p[ot] > side_lo(R4, sd) - snap && p[ot] < side_hi(R4, sd) + snap) p[ax] = c;
        }
        if (fvec_push(&rp, p)) { s = OOM(); goto done; }
    }
    for (size_t i = 0; i < rnp; i++)   /* the region's own points weld with clip points at the same place */
        if (weld_add(&w, &rp, rp.v + 3 * i, (uint32_t)i) == UINT32_MAX) { s = OOM(); goto done; }
    for (size_t f = 0; f < rnf; f++) {
        if ((f & 0xffff) == 0xffff && (s = strata_check_stop(ctx, "carve"))) goto done;
        uint32_t A[16], B[16];
        int n = 3;
        for (int k = 0; k < 3; k++) A[k] = rc[3 * f + k];
        float mn[2] = {INFINITY, INFINITY}, mx[2] = {-INFINITY, -INFINITY};
        for (int k = 0; k < 3; k++) {
            const float *p = rp.v + 3 * (size_t)A[k];
            for (int j = 0; j < 2; j++) {
                float v = p[2 * j];
                if (v < mn[j]) mn[j] = v;
                if (v > mx[j]) mx[j] = v;
            }
        }
        if (mx[0] < R4[0] || mn[0] > R4[2] || mx[1] < R4[1] || mn[1] > R4[3]) continue;
        int inside = mn[0] >= R4[0] && mx[0] <= R4[2] && mn[1] >= R4[1] && mx[1] <= R4[3];
        if (!inside) {
            static const int sign[4] = {1, -1, 1, -1};
            for (int sd = 0; sd < 4 && n >= 3; sd++) {
                int m = clip_plane(A, n, B, AX(sd), side_value(R4, sd), sign[sd], &rp, &w);
                if (m < 0) { s = OOM(); goto done; }
                memcpy(A, B, (size_t)m * sizeof *A);
                n = m;
            }
            /* consecutive repeats (a corner on a side) */
            int m = 0;
            for (int i = 0; i < n; i++)
                if (m == 0 || A[m - 1] != A[i]) A[m++] = A[i];
            while (m > 1 && A[m - 1] == A[0]) m--;
            n = m;
        }
        if (n < 3) continue;
        /* the fan with the largest smallest triangle */
        int best = -1;
        double best_min = 0;
        for (int r = 0; r < n; r++) {
            double mn2 = INFINITY;
            for (int i = 1; i + 1 < n; i++) {
                double a = strata_tri_area2(rp.v, A[r], A[(r + i) % n], A[(r + i + 1) % n]);
                if (a < mn2) mn2 = a;
            }
            if (mn2 > best_min) { best_min = mn2; best = r; }
        }
        if (best < 0) continue; /* zero area */
        for (int i = 1; i + 1 < n; i++) {
            if (uvec_push(&rtri, A[best]) || uvec_push(&rtri, A[(best + i) % n]) ||
                uvec_push(&rtri, A[(best + i + 1) % n]) || uvec_push(&rorig, (uint32_t)f)) { s = OOM(); goto done; }
        }
    }
    size_t rnt = rorig.n;
    rep.region_faces = rnt;
    /* points on the sides are one point per place: two triangles that meet at
     * a rectangle's corner (or a mesher's duplicate points) can make a point
     * twice from different edges, equal in x and z but a rounding apart in y;
     * the seam needs each place once. Points at one place farther apart in y
     * than the snap are a fold and stay apart (the seam then refuses it). */
    {
        weld side = {0};
        fvec flat = {0}; /* (x, 0, z) of each side point, for the weld's key */
        uint32_t *of = NULL;
        size_t nof = 0, capof = 0;
        for (size_t i = 0; i < 3 * rnt && !s; i++) {
            uint32_t id = rtri.v[i];
            const float *p = rp.v + 3 * (size_t)id;
            int on = 0;
            for (int sd = 0; sd < 4 && !on; sd++)
                on = p[AX(sd)] == side_value(R4, sd) && p[OT(sd)] >= side_lo(R4, sd) && p[OT(sd)] <= side_hi(R4, sd);
            if (!on) continue;
            float q[3] = {p[0], 0, p[2]};
            size_t before = flat.n;
            uint32_t c = weld_point(&side, &flat, q);
            if (c == UINT32_MAX) { s = OOM(); break; }
            if (flat.n > before) { /* a new place: remember its first point */
                if (nof == capof) {
                    capof = capof ? 2 * capof : 256;
                    uint32_t *n2 = strata_realloc(of, capof * sizeof *n2);
                    if (!n2) { s = OOM(); break; }
                    of = n2;
                }
                of[nof++] = id;
            } else if (fabsf(rp.v[3 * (size_t)of[c] + 1] - p[1]) <= snap) {
                rtri.v[i] = of[c];
            }
        }
        strata_free(side.slot);
        strata_free(flat.v);
        strata_free(of);
        if (s) goto done;
    }

    /* ---- 2. the ground's faces inside the rectangle go ---- */
    keep = strata_malloc(gnf ? gnf : 1);
    if (!keep) { s = OOM(); goto done; }
    double orient = 0;
    for (size_t f = 0; f < gnf; f++) {
        const float *p[3];
        for (int k = 0; k < 3; k++) p[k] = GP + 3 * (size_t)gc[3 * f + k];
        float cx = (p[0][0] + p[1][0] + p[2][0]) / 3, cz = (p[0][2] + p[1][2] + p[2][2]) / 3;
        int in = cx > R4[0] && cx < R4[2] && cz > R4[1] && cz < R4[3];
        for (int k = 0; k < 3; k++) {
            int strictly_in = p[k][0] > R4[0] && p[k][0] < R4[2] && p[k][2] > R4[1] && p[k][2] < R4[3];
            int strictly_out = p[k][0] < R4[0] || p[k][0] > R4[2] || p[k][2] < R4[1] || p[k][2] > R4[3];
            if ((in && strictly_out) || (!in && strictly_in)) {
                s = FAIL("carve: ground face %zu crosses the region's border (x %g..%g, z %g..%g): the ground must be "
                         "a grid and regions must not overlap", f + 1, R4[0], R4[2], R4[1], R4[3]);
                goto done;
            }
        }
        keep[f] = (unsigned char)!in;
        if (in) rep.removed_faces++;
        else
            orient += ((double)p[1][2] - p[0][2]) * ((double)p[2][0] - p[0][0]) -
                      ((double)p[1][0] - p[0][0]) * ((double)p[2][2] - p[0][2]);
    }
    int flip = orient < 0;

    /* the ground's kept triangles, in order, as corner lists */
    uvec gt = {0};
    for (size_t f = 0; f < gnf; f++) {
        if (!keep[f]) continue;
        uint32_t a = gc[3 * f], b = gc[3 * f + 1], c = gc[3 * f + 2];
        if (flip) { uint32_t x = b; b = c; c = x; }
        if (uvec_push(&gt, a) || uvec_push(&gt, b) || uvec_push(&gt, c) || uvec_push(&gface, (uint32_t)f)) {
            strata_free(gt.v);
            s = OOM();
            goto done;
        }
    }
    size_t gnt = gface.n;

    /* ---- 3. the seams ---- */
    if (seam_edges(gt.v, gnt, GP, o, &ge, &nge) || seam_edges(rtri.v, rnt, rp.v, o, &re, &nre)) {
        strata_free(gt.v);
        s = OOM();
        goto done;
    }
    for (int sd = 0; sd < 4; sd++) {
        if (!o->stitch[sd]) continue;
        ngs[sd] = side_points(ge, nge, sd, GP, o, &gs[sd]);
        nrs[sd] = region_chain(re, nre, sd, rp.v, o, &rs[sd]);
        if (ngs[sd] == -2 || nrs[sd] == -2) { strata_free(gt.v); s = OOM(); goto done; }
        const char *axis = sd < 2 ? "x" : "z", *along = sd < 2 ? "z" : "x";
        if (ngs[sd] <= 0) {
            s = FAIL("carve: the ground's edge along %s = %g (%s %g..%g) is not one line of open edges", axis,
                     side_value(R4, sd), along, side_lo(R4, sd), side_hi(R4, sd));
            strata_free(gt.v);
            goto done;
        }
        if (nrs[sd] <= 0) {
            s = FAIL("carve: the region's surface does not reach along %s = %g (%s %g..%g) as one line: a feature, "
                     "its blend or its noise reaches the region's border, or there is no ground under the region; "
                     "grow 'margin'", axis, side_value(R4, sd), along, side_lo(R4, sd), side_hi(R4, sd));
            strata_free(gt.v);
            goto done;
        }
    }

    /* ---- 4. region seam points onto the ground's seam line ---- */
    /* output points: the ground's used points first (in order), then the region's */
    gmap = strata_malloc((gnp ? gnp : 1) * sizeof *gmap);
    rmap = strata_malloc((rp.n ? rp.n : 1) * sizeof *rmap);
    if (!gmap || !rmap) { strata_free(gt.v); s = OOM(); goto done; }
    for (size_t i = 0; i < gnp; i++) gmap[i] = UINT32_MAX;
    for (size_t i = 0; i < gt.n; i++) gmap[gt.v[i]] = 0;
    uint32_t nout = 0;
    for (size_t i = 0; i < gnp; i++)
        if (gmap[i] == 0) gmap[i] = nout++;
    uint32_t gcount = nout;
    for (size_t i = 0; i < rp.n; i++) rmap[i] = UINT32_MAX; /* UINT32_MAX: own point (numbered below) */
    /* each region seam point goes to the closest point of the ground's seam line
     * (in the side's plane, so a steep slope is met across, not straight up):
     * onto a ground seam point within the snap (merged), or onto the ground's
     * edge there (a new shared point). Along the walk the arclengths never go
     * back: a point that would (a fold on a steep bank) joins the one before. */
    unsigned char *rseam = strata_calloc(rp.n ? rp.n : 1, 1); /* 1: on a stitched side, its own point */
    double *rsv = strata_malloc((rp.n ? rp.n : 1) * sizeof *rsv); /* its arclength */
    uint32_t *alias = strata_malloc((rp.n ? rp.n : 1) * sizeof *alias); /* a seam point that became another */
    if (!rseam || !rsv || !alias) { strata_free(rseam); strata_free(rsv); strata_free(alias); strata_free(gt.v); s = OOM(); goto done; }
    for (size_t i = 0; i < rp.n; i++) alias[i] = UINT32_MAX;
    /* the region's point -> triangle adjacency, for the link condition of a
     * seam edge that merging would collapse */
    uint32_t *adj_start = strata_calloc(rp.n + 1, sizeof *adj_start);
    uint32_t *adj = strata_malloc((rnt ? 3 * rnt : 1) * sizeof *adj);
    if (!adj_start || !adj) {
        strata_free(adj_start); strata_free(adj); strata_free(rseam); strata_free(rsv); strata_free(alias); strata_free(gt.v);
        s = OOM();
        goto done;
    }
    for (size_t i = 0; i < 3 * rnt; i++) adj_start[rtri.v[i] + 1]++;
    for (size_t i = 0; i < rp.n; i++) adj_start[i + 1] += adj_start[i];
    {
        uint32_t *fill = strata_malloc((rp.n ? rp.n : 1) * sizeof *fill);
        if (!fill) {
            strata_free(adj_start); strata_free(adj); strata_free(rseam); strata_free(rsv); strata_free(alias); strata_free(gt.v);
            s = OOM();
            goto done;
        }
        memcpy(fill, adj_start, rp.n * sizeof *fill);
        for (size_t i = 0; i < 3 * rnt; i++) adj[fill[rtri.v[i]]++] = (uint32_t)(i / 3);
        strata_free(fill);
    }
    for (int sd = 0; sd < 4 && !s; sd++) {
        if (!o->stitch[sd]) continue;
        int ot = OT(sd);
        const seam_pt *g = gs[sd];
        long ng = ngs[sd];
        double L = g[ng - 1].s, prev = -INFINITY, eps = 1e-6 * (1 + L);
        /* the point before on the walk, and what it became: its own point, or a ground point */
        uint32_t prev_rp = UINT32_MAX, prev_pt = UINT32_MAX, prev_g = UINT32_MAX, last_g = UINT32_MAX;
        for (long i = 0; i < nrs[sd]; i++) {
            uint32_t p = rs[sd][i].pt;
            float *q = rp.v + 3 * (size_t)p;
            long seg = 0;
            double u = 0, sv;
            int last = i == nrs[sd] - 1;
            if (i == 0) sv = 0;                      /* the corners are the ground's */
            else if (last) sv = L;
            else sv = chain_project(g, ng, rs[sd][i].t, q[1], &seg, &u);
            /* a walk that steps back (the mesher's line folding on a steep bank)
             * stays where it was */
            if (sv < prev) sv = prev;
            long a = 0, b = ng - 1;
            while (b - a > 1) {
                long mid = (a + b) / 2;
                if (g[mid].s <= sv) a = mid;
                else b = mid;
            }
            const seam_pt *near = fabs(sv - g[a].s) <= fabs(g[b].s - sv) ? &g[a] : &g[b];
            uint32_t before = prev_rp;
            prev_rp = p;
            if (rmap[p] != UINT32_MAX) { /* a corner, merged from the other side */
                prev = sv; prev_pt = UINT32_MAX; prev_g = near->pt; last_g = near->pt;
                continue;
            }
            /* joining the point before collapses the seam edge between them: only
             * when the two share one neighbour (the edge's triangle), else the
             * collapse would pinch the surface (a non-manifold edge) */
            int may_join = 0;
            if (before != UINT32_MAX && !last) {
                int common = 0;
                for (uint32_t x = adj_start[p]; x < adj_start[p + 1]; x++)
                    for (int c = 0; c < 3; c++) {
                        uint32_t v = rtri.v[3 * (size_t)adj[x] + c];
                        if (v == p || v == before) continue;
                        int seen_here = 0;
                        for (uint32_t y = adj_start[p]; y < x && !seen_here; y++)
                            for (int d = 0; d < 3; d++) seen_here |= rtri.v[3 * (size_t)adj[y] + d] == v;
                        for (int d = 0; d < c; d++) seen_here |= rtri.v[3 * (size_t)adj[x] + d] == v;
                        if (seen_here) continue;
                        int in_before = 0;
                        for (uint32_t y = adj_start[before]; y < adj_start[before + 1] && !in_before; y++)
                            for (int d = 0; d < 3; d++) in_before |= rtri.v[3 * (size_t)adj[y] + d] == v;
                        common += in_before;
                    }
                may_join = common == 1;
            }
            int close = sv - prev <= 0.5 * snap;
            if (may_join && close && (prev_g != UINT32_MAX || prev_pt != UINT32_MAX)) {
                if (prev_g != UINT32_MAX) { rmap[p] = gmap[prev_g]; rep.merged_points++; }
                else alias[p] = prev_pt;
                rsv[p] = prev;
                continue;
            }
            /* onto a ground seam point within the snap that no earlier point took
             * (or the one the point before took, when joining it is safe) */
            if (last || (fabs(sv - near->s) <= snap && (near->pt != last_g || (may_join && prev_g == near->pt)))) {
                double dy = fabs((double)q[1] - near->y);
                if (dy > rep.max_seam_dy) rep.max_seam_dy = dy;
                rmap[p] = gmap[near->pt];
                rsv[p] = near->s;
                rep.merged_points++;
                prev = near->s;
                prev_pt = UINT32_MAX;
                prev_g = last_g = near->pt;
                continue;
            }
            /* its own point on the ground's line, strictly after the point before
             * and off every ground point */
            if (sv <= prev + eps) sv = prev + eps;
            if (fabs(sv - near->s) <= eps) sv = near->s + (sv >= near->s ? eps : -eps);
            if (sv <= prev) sv = prev + eps;
            a = 0; b = ng - 1;
            while (b - a > 1) {
                long mid = (a + b) / 2;
                if (g[mid].s <= sv) a = mid;
                else b = mid;
            }
            seg = a;
            u = g[b].s > g[a].s ? (sv - g[a].s) / (g[b].s - g[a].s) : 0;
            const seam_pt *ga = &g[seg], *gb = &g[seg + 1];
            float y = (float)((double)ga->y + u * ((double)gb->y - ga->y));
            float t = (float)(ga->t + u * (gb->t - ga->t));
            double d = hypot((double)q[1] - y, (double)q[ot] - t);
            if (d > rep.max_seam_dy) rep.max_seam_dy = d;
            q[1] = y;
            q[ot] = t;
            rseam[p] = 1;
            rsv[p] = sv;
            prev = sv;
            prev_pt = p;
            prev_g = UINT32_MAX;
        }
    }
    strata_free(adj_start);
    strata_free(adj);
    if (s) { strata_free(rseam); strata_free(rsv); strata_free(alias); strata_free(gt.v); goto done; }
    for (size_t i = 0; i < rp.n; i++)
        if (rmap[i] == UINT32_MAX && alias[i] == UINT32_MAX) rmap[i] = nout++; /* unused ones dropped at the end */
    for (size_t i = 0; i < rp.n; i++)
        if (alias[i] != UINT32_MAX) { rmap[i] = rmap[alias[i]]; rsv[i] = rsv[alias[i]]; }

    /* ---- 5. each side's seam points into the other side's seam edges ---- */
#define PUSH_INS(F, K, T, PT)                                                                \
    do {                                                                                     \
        if (nins == capins) {                                                                \
            capins = capins ? 2 * capins : 256;                                              \
            insert_rec *ni = strata_realloc(ins, capins * sizeof *ni);                       \
            if (!ni) { strata_free(rseam); strata_free(rsv); strata_free(alias); strata_free(gt.v); s = OOM(); goto done; } \
            ins = ni;                                                                        \
        }                                                                                    \
        ins[nins++] = (insert_rec){(F), (K), (T), (PT)};                                     \
    } while (0)
    for (size_t i = 0; i < nge; i++) {
        int sd = ge[i].side;
        if (!o->stitch[sd]) continue;
        int ot = OT(sd);
        uint32_t f = ge[i].face;
        int k = ge[i].k;
        double sa = ground_s(gs[sd], ngs[sd], GP[3 * (size_t)gt.v[3 * f + k] + ot]);
        double sb = ground_s(gs[sd], ngs[sd], GP[3 * (size_t)gt.v[3 * f + (k + 1) % 3] + ot]);
        double lo = sa < sb ? sa : sb, hi = sa < sb ? sb : sa;
        for (long j = 0; j < nrs[sd]; j++) {
            uint32_t p = rs[sd][j].pt;
            if (!rseam[p] || !(rsv[p] > lo && rsv[p] < hi)) continue;
            PUSH_INS(f, k, sa < sb ? rsv[p] : -rsv[p], rmap[p]);
        }
    }
    for (size_t i = 0; i < nre; i++) {
        int sd = re[i].side;
        if (!o->stitch[sd]) continue;
        uint32_t f = re[i].face;
        int k = re[i].k;
        uint32_t pa = rtri.v[3 * f + k], pb = rtri.v[3 * f + (k + 1) % 3];
        /* a corner lies on two sides: its arclength on this one is 0 or the line's length */
        double L = gs[sd][ngs[sd] - 1].s;
        float ta = rp.v[3 * (size_t)pa + OT(sd)], tb = rp.v[3 * (size_t)pb + OT(sd)];
        double sa = ta == side_lo(R4, sd) ? 0 : ta == side_hi(R4, sd) ? L : rsv[pa];
        double sb = tb == side_lo(R4, sd) ? 0 : tb == side_hi(R4, sd) ? L : rsv[pb];
        double lo = sa < sb ? sa : sb, hi = sa < sb ? sb : sa;
        for (long j = 0; j < ngs[sd]; j++) {
            double sv = gs[sd][j].s;
            if (!(sv > lo && sv < hi)) continue;
            PUSH_INS((uint32_t)(gnt + f), k, sa < sb ? sv : -sv, gmap[gs[sd][j].pt]);
        }
    }
#undef PUSH_INS
    strata_free(rseam);
    strata_free(rsv);
    strata_free(alias);
    for (int sd = 0; sd < 4; sd++)
        if (o->stitch[sd]) rep.seam_points += (size_t)ngs[sd] + (size_t)nrs[sd];
    rep.seam_points -= rep.merged_points;
    if (nins) qsort(ins, nins, sizeof *ins, cmp_insert);

    /* ---- 6. the output's faces ---- */
    {
        uvec T = {0};
        tri_out to = {&T, &origin, 0};
        size_t at = 0;
        uint32_t L[3][512];
        size_t nl[3];
        for (size_t f = 0; f < gnt + rnt; f++) {
            if ((f & 0xffff) == 0xffff && (s = strata_check_stop(ctx, "carve"))) { strata_free(T.v); strata_free(gt.v); goto done; }
            uint32_t c[3];
            for (int k = 0; k < 3; k++) c[k] = f < gnt ? gmap[gt.v[3 * f + k]] : rmap[rtri.v[3 * (f - gnt) + k]];
            nl[0] = nl[1] = nl[2] = 0;
            int split = 0;
            while (at < nins && ins[at].face == f) {
                int k = ins[at].k;
                if (nl[k] == 512) {
                    strata_free(T.v);
                    strata_free(gt.v);
                    s = FAIL("carve: more than 512 seam points on one edge: the voxel is far smaller than the ground's cells");
                    goto done;
                }
                L[k][nl[k]++] = ins[at].pt;
                at++;
                split = 1;
            }
            rep.split_faces += (size_t)split;
            to.from = f < gnt ? gface.v[f] : (uint32_t)(gnf + rorig.v[f - gnt]);
            if (emit(&to, c[0], c[1], c[2], L[0], nl[0], L[1], nl[1], L[2], nl[2])) {
                strata_free(T.v);
                strata_free(gt.v);
                s = OOM();
                goto done;
            }
        }
        strata_free(gt.v);
        /* the output's points: the used ones, in the order numbered above */
        uint32_t *used = strata_calloc(nout ? nout : 1, sizeof *used);
        if (!used) { strata_free(T.v); s = OOM(); goto done; }
        for (size_t i = 0; i < T.n; i++) used[T.v[i]] = 1;
        uint32_t m = 0;
        for (uint32_t i = 0; i < nout; i++) used[i] = used[i] ? ++m : 0;
        OP = strata_malloc(((size_t)m ? m : 1) * 3 * sizeof *OP);
        if (!OP) { strata_free(used); strata_free(T.v); s = OOM(); goto done; }
        for (size_t i = 0; i < gnp; i++)
            if (gmap[i] != UINT32_MAX && used[gmap[i]]) memcpy(OP + 3 * (size_t)(used[gmap[i]] - 1), GP + 3 * i, 12);
        for (size_t i = 0; i < rp.n; i++)
            if (rmap[i] >= gcount && used[rmap[i]]) memcpy(OP + 3 * (size_t)(used[rmap[i]] - 1), rp.v + 3 * i, 12);
        for (size_t i = 0; i < T.n; i++) T.v[i] = used[T.v[i]] - 1;
        strata_free(used);
        size_t nt = T.n / 3;
        s = strata_mesh_from_triangles(ctx, OP, m, T.v, nt, &g);
        strata_free(T.v);
        if (s) goto done;
        /* face attributes: every one of either mesh; the ground's synthetic source when it has none */
        out_attr A[256];
        int na = 0;
        for (int pass = 0; pass < 2; pass++) {
            const strata_geo *src = pass ? region : ground;
            for (size_t i = 0; i < src->nattrs; i++) {
                const strata_attr *a = &src->attrs[i];
                if (a->cls != STRATA_FACE) continue;
                int r = add_out_attr(A, &na, a, pass);
                if (r == -1) { s = FAIL("carve: face attribute '%s' differs in type between the ground and a region", a->name); goto done; }
                if (r == -2) { s = FAIL("carve: too many face attributes"); goto done; }
            }
        }
        if (!strata_geo_find(ground, STRATA_FACE, "source") && o->terrain) {
            char gname[STRATA_ATTR_NAME_MAX];
            snprintf(gname, sizeof gname, "group:%s", o->terrain);
            const char *names[2] = {"source", gname};
            for (int j = 0; j < 2; j++) {
                int found = -1;
                for (int i = 0; i < na; i++) if (!strcmp(A[i].name, names[j])) found = i;
                if (found < 0) {
                    if (na >= 256) { s = FAIL("carve: too many face attributes"); goto done; }
                    found = na++;
                    memset(&A[found], 0, sizeof A[found]);
                    snprintf(A[found].name, sizeof A[found].name, "%s", names[j]);
                    A[found].type = STRATA_INT;
                    A[found].components = 1;
                }
                if (A[found].type != STRATA_INT || A[found].components != 1) {
                    s = FAIL("carve: face attribute '%s' must be one int", names[j]);
                    goto done;
                }
                A[found].g_const = 1;
            }
        }
        for (int i = 0; i < na; i++) {
            unsigned char *d = strata_geo_add(ctx, g, STRATA_FACE, A[i].name, A[i].type, A[i].components);
            if (!d) { s = strata_last_status(ctx); goto done; }
            size_t es = (size_t)A[i].components * 4;
            for (size_t f = 0; f < nt; f++) {
                uint32_t from = origin.v[f];
                const strata_attr *src = from < gnf ? A[i].g : A[i].r;
                size_t idx = from < gnf ? from : from - gnf;
                if (src) memcpy(d + f * es, src->data->data + idx * es, es);
                else if (from < gnf && A[i].g_const) { int one = 1; memcpy(d + f * es, &one, 4); }
            }
        }
    }
    /* normals as Volume:to_mesh gives them, over the joined surface (area-weighted) */
    if ((s = strata_geo_compute_normals(ctx, g))) goto done;
    if (report) *report = rep;
    *out = g;
    g = NULL;
done:
    strata_geo_release(g);
    strata_free(rp.v);
    strata_free(w.slot);
    strata_free(rtri.v);
    strata_free(rorig.v);
    strata_free(origin.v);
    strata_free(gface.v);
    strata_free(keep);
    strata_free(ge);
    strata_free(re);
    for (int i = 0; i < 4; i++) { strata_free(gs[i]); strata_free(rs[i]); }
    strata_free(gmap);
    strata_free(rmap);
    strata_free(ins);
    strata_free(OP);
    return s;
}
