/* Reduction to a triangle budget (see reduce.h).
 *
 * Why not OpenMesh's DecimaterT: issue 11 measured it at 26.1 s for the
 * canyon's 845 k triangles -> 50 k (40.7 s with ModNormalFlippingT), against
 * 0.61 s for meshoptimizer; bench/README-reduce.md has the profile. Its loop
 * pays for a heap of half-edge handles updated after every collapse, property
 * lookups and circulators over a pointer-linked structure. Here the mesh is
 * flat arrays and the collapses run in passes, the scheme meshoptimizer's
 * simplifier uses (Kapoulkine, meshoptimizer, src/simplifier.cpp):
 *
 *   1. a vertex -> triangle table (counting sort) from the live triangles;
 *   2. each vertex classified: interior, on a border it may slide along
 *      (exactly two border edges), or locked;
 *   3. every edge's cheaper legal half-edge collapse and its cost, in
 *      parallel (each candidate writes only its own slot);
 *   4. the candidates sorted by cost (a stable radix sort of the float bits,
 *      so ties keep candidate order and the result is the same on any thread
 *      count), and taken cheapest first, up to the pass's share of the goal;
 *      both ends of a collapse are locked for the rest of the pass, so every
 *      check reads triangle lists that are still complete;
 *   5. the triangles compacted, and again until the budget is met.
 *
 * Cost: the quadric error (Garland & Heckbert 1997) of the removed point's
 * and the kept point's summed area-weighted plane quadrics, at the kept
 * point, divided by their summed area (so it is a mean squared distance in
 * square metres), times the larger importance weight of the two. Border
 * edges add a plane through the edge perpendicular to its face (Garland &
 * Heckbert section 6.2) so a border keeps its shape as it slides.
 * Legality: the link condition (the two ends share exactly the neighbours
 * opposite the edge; Dey, Edelsbrunner, Guha, Nekhayev, "Topology preserving
 * edge contraction", 1999) so the surface stays manifold with the same
 * topology, and no triangle around the removed point turns by more than 90
 * degrees or collapses to zero area. */
#include "geo/reduce.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { KIND_INTERIOR = 0, KIND_BOUNDARY = 1, KIND_BORDER = 2, KIND_LOCKED = 3, KIND_NONMANIFOLD = 4 };

/* Weight of a border's perpendicular plane relative to the faces' planes
 * (area-like: the squared edge length times this). */
#define BORDER_WEIGHT 10.0

/* How far ahead the collapse loop fetches (candidates; see the loop) */
#define PREFETCH_FAR 24
#define PREFETCH_NEAR 12
#define PREFETCH_LIST 6
#if defined(__GNUC__) || defined(__clang__)
#define PREFETCH(p) __builtin_prefetch(p)
#else
#define PREFETCH(p) ((void)(p))
#endif

typedef struct quadric { double q[10]; double area; } quadric; /* xx xy xz xw yy yz yw zz zw ww */

static void quadric_add_plane(quadric *Q, const double n[3], double d, double w) {
    double *q = Q->q;
    q[0] += w * n[0] * n[0]; q[1] += w * n[0] * n[1]; q[2] += w * n[0] * n[2]; q[3] += w * n[0] * d;
    q[4] += w * n[1] * n[1]; q[5] += w * n[1] * n[2]; q[6] += w * n[1] * d;
    q[7] += w * n[2] * n[2]; q[8] += w * n[2] * d;
    q[9] += w * d * d;
}

/* (Qa + Qb)(p) / (area_a + area_b): a mean squared distance */
static double quadric_error2(const quadric *A, const quadric *B, const float *pf) {
    double q[10];
    for (int k = 0; k < 10; k++) q[k] = A->q[k] + B->q[k];
    const double x = pf[0], y = pf[1], z = pf[2];
    double e = q[0] * x * x + 2 * q[1] * x * y + 2 * q[2] * x * z + 2 * q[3] * x + q[4] * y * y + 2 * q[5] * y * z +
               2 * q[6] * y + q[7] * z * z + 2 * q[8] * z + q[9];
    double a = A->area + B->area;
    e = a > 0 ? e / a : 0;
    return e > 0 ? e : 0; /* rounding can make a zero error slightly negative */
}

static void sub3(const float *a, const float *b, double out[3]) {
    out[0] = (double)a[0] - b[0]; out[1] = (double)a[1] - b[1]; out[2] = (double)a[2] - b[2];
}
static void cross3(const double a[3], const double b[3], double out[3]) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}
static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void tri_normal(const float *a, const float *b, const float *c, double n[3]) {
    double u[3], v[3];
    sub3(b, a, u);
    sub3(c, a, v);
    cross3(u, v, n);
}

typedef struct reducer {
    strata_context *ctx;
    const strata_reduce_opts *o;
    size_t np, nt;                /* points; live triangles */
    const float *P;
    uint32_t *tri;                /* 3 * nt corners */
    uint32_t *tri_face;           /* input face of each live triangle */
    uint64_t *face_class;         /* per input face: source / group key (keep_groups) */
    unsigned char *seam;          /* per input face: bit k set when its edge k (corners k, k+1) is a uv seam */
    float *tri_uv;                /* with a vertex uv: 6 per live triangle, its corners' uv now */
    uint32_t *adj_start, *adj;    /* vertex -> live triangles */
    unsigned char *kind, *locked;
    uint32_t *remap;              /* point -> the point it was collapsed onto (itself when alive) */
    quadric *Q;
    /* candidates of the pass */
    uint32_t *cand_v, *cand_w;    /* edge ends (v < w) in, collapse v -> w out */
    float *cand_cost;             /* weighted cost; INFINITY when no collapse is legal */
    float *cand_err;              /* the unweighted mean squared distance */
    uint32_t *order, *order_tmp;
    uint32_t *cand_start;         /* per point: first candidate */
    uint32_t *nm_other;           /* per point: the other end of a non-manifold edge, when kind says so */
} reducer;

/* The triangles of v, as indices into r->adj[adj_start[v] .. adj_start[v+1]). */
static int tri_has(const uint32_t *t, uint32_t p) { return t[0] == p || t[1] == p || t[2] == p; }

/* Edge (v, x) seen from v's triangle list: how many live triangles hold it
 * and whether two of them differ in class. */
static void edge_faces(const reducer *r, uint32_t v, uint32_t x, int *count, int *class_differs) {
    int n = 0;
    uint64_t first = 0;
    *class_differs = 0;
    for (uint32_t k = r->adj_start[v]; k < r->adj_start[v + 1]; k++) {
        const uint32_t *t = r->tri + 3 * (size_t)r->adj[k];
        if (!tri_has(t, x)) continue;
        const uint32_t face = r->tri_face[r->adj[k]];
        uint64_t c = r->face_class ? r->face_class[face] : 0;
        if (n == 0) first = c;
        else if (c != first) *class_differs = 1;
        if (r->seam && r->seam[face]) {
            /* the edge's index in the triangle: corners (k, k + 1) */
            int i = t[0] == v ? 0 : t[1] == v ? 1 : 2, j = t[0] == x ? 0 : t[1] == x ? 1 : 2;
            int e = j == (i + 1) % 3 ? i : j;
            if (r->seam[face] & (1u << e)) *class_differs = 1;
        }
        n++;
    }
    *count = n;
}

/* Distinct neighbours of v into nb (up to max); returns the count (or max + 1 when there are more). */
#define MAX_NEIGHBOURS 64
static int neighbours(const reducer *r, uint32_t v, uint32_t *nb) {
    int n = 0;
    for (uint32_t k = r->adj_start[v]; k < r->adj_start[v + 1]; k++) {
        const uint32_t *t = r->tri + 3 * (size_t)r->adj[k];
        for (int c = 0; c < 3; c++) {
            uint32_t x = t[c];
            if (x == v) continue;
            int seen = 0;
            for (int i = 0; i < n && !seen; i++) seen = nb[i] == x;
            if (seen) continue;
            if (n == MAX_NEIGHBOURS) return MAX_NEIGHBOURS + 1;
            nb[n++] = x;
        }
    }
    return n;
}

typedef struct range_job { reducer *r; } range_job;

/* cos 45 degrees: a border turning more than this at a point is a corner */
#define CORNER_COS 0.7071067811865476

/* Step 2: kinds, candidate counts per point (neighbours above it). */
static strata_status classify_range(void *user, size_t begin, size_t end) {
    reducer *r = ((range_job *)user)->r;
    uint32_t nb[MAX_NEIGHBOURS];
    for (size_t vi = begin; vi < end; vi++) {
        const uint32_t v = (uint32_t)vi;
        r->cand_start[v] = 0;
        if (r->adj_start[v] == r->adj_start[v + 1]) { r->kind[v] = KIND_LOCKED; continue; }
        int n = neighbours(r, v, nb);
        if (n > MAX_NEIGHBOURS) { r->kind[v] = KIND_LOCKED; continue; } /* a huge fan: leave it be */
        int nboundary = 0, nborder = 0, above = 0, nonmanifold = 0, nends = 0;
        uint32_t ends[2] = {0, 0};
        for (int i = 0; i < n; i++) {
            int count, differs;
            edge_faces(r, v, nb[i], &count, &differs);
            if (count > 2 && !nonmanifold) {
                nonmanifold = 1;
                r->nm_other[v] = nb[i];
            }
            if (count == 1) nboundary++;
            else if (differs) nborder++;
            if ((count == 1 || differs) && nends < 2) ends[nends++] = nb[i];
            above += nb[i] > v;
        }
        r->cand_start[v] = (uint32_t)above;
        unsigned char k;
        if (nboundary == 0 && nborder == 0) k = KIND_INTERIOR;
        else if (nboundary && r->o->keep_boundary) k = KIND_LOCKED;
        else if (nboundary == 2 && nborder == 0) k = KIND_BOUNDARY;
        else if (nborder == 2 && nboundary == 0) k = KIND_BORDER;
        else k = KIND_LOCKED; /* where a border meets the boundary, or three groups meet */
        if ((k == KIND_BOUNDARY || k == KIND_BORDER) && nends == 2) {
            /* a border that turns by more than 45 degrees here (a level's
             * corner, a tunnel mouth's) keeps its corner */
            double a[3], b[3];
            sub3(r->P + 3 * (size_t)v, r->P + 3 * (size_t)ends[0], a);
            sub3(r->P + 3 * (size_t)ends[1], r->P + 3 * (size_t)v, b);
            double la = dot3(a, a), lb = dot3(b, b), ab = dot3(a, b);
            if (!(la > 0 && lb > 0) || ab < CORNER_COS * sqrt(la * lb)) k = KIND_LOCKED;
        }
        r->kind[v] = nonmanifold ? KIND_NONMANIFOLD : k;
    }
    return STRATA_OK;
}

static void fill_candidates(reducer *r, uint32_t v);
static strata_status fill_range(void *user, size_t begin, size_t end) {
    reducer *r = ((range_job *)user)->r;
    for (size_t v = begin; v < end; v++) fill_candidates(r, (uint32_t)v);
    return STRATA_OK;
}

static void fill_candidates(reducer *r, uint32_t v) {
    uint32_t nb[MAX_NEIGHBOURS];
    if (r->adj_start[v] == r->adj_start[v + 1]) return;
    int n = neighbours(r, v, nb);
    if (n > MAX_NEIGHBOURS) return;
    uint32_t at = r->cand_start[v];
    for (int i = 0; i < n; i++)
        if (nb[i] > v) { r->cand_v[at] = v; r->cand_w[at] = nb[i]; at++; }
}

/* Whether v may be removed onto w along the edge (v, w), judged on kinds. */
static int direction_ok(const reducer *r, uint32_t v, uint32_t w, int count, int differs) {
    switch (r->kind[v]) {
    case KIND_INTERIOR: return 1;
    case KIND_BOUNDARY: return count == 1 && (r->kind[w] != KIND_INTERIOR);
    case KIND_BORDER: return count == 2 && differs && (r->kind[w] != KIND_INTERIOR);
    default: return 0;
    }
}

/* Squared distance from p to triangle abc. */
static double dist2_point_triangle(const float *pf, const float *af, const float *bf, const float *cf) {
    double p[3], a[3], b[3], c[3], q[3];
    for (int k = 0; k < 3; k++) { p[k] = pf[k]; a[k] = af[k]; b[k] = bf[k]; c[k] = cf[k]; }
    strata_closest_on_triangle_d(p, a, b, c, q);
    double d[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
    return dot3(d, d);
}

/* How far the removed point v ends up from the surface after v -> w: the
 * squared distance to the nearest of the triangles that take w for v (the
 * quadric measures the kept point against the old planes; this is the other
 * way, which the Hausdorff distance also counts). */
static double removed_distance2(const reducer *r, uint32_t v, uint32_t w, double floor2) {
    const float *P = r->P, *pv = P + 3 * (size_t)v;
    /* w is a corner of every new triangle, so |v - w|^2 bounds the answer:
     * nothing to do when the quadric error is already that large */
    double vw[3];
    sub3(P + 3 * (size_t)w, pv, vw);
    if (dot3(vw, vw) <= floor2) return 0;
    double best = INFINITY;
    for (uint32_t k = r->adj_start[v]; k < r->adj_start[v + 1]; k++) {
        const uint32_t *t = r->tri + 3 * (size_t)r->adj[k];
        if (tri_has(t, w)) continue;
        const float *q[3];
        for (int c = 0; c < 3; c++) q[c] = t[c] == v ? P + 3 * (size_t)w : P + 3 * (size_t)t[c];
        double d = dist2_point_triangle(pv, q[0], q[1], q[2]);
        if (d < best) best = d;
        if (best <= floor2) return best; /* the minimum can only fall: it will not raise the cost */
    }
    return isfinite(best) ? best : 0;
}

/* Step 3: the cheaper legal direction of each candidate edge and its cost. */
static strata_status cost_range(void *user, size_t begin, size_t end) {
    reducer *r = ((range_job *)user)->r;
    const float *wt = r->o->weight;
    for (size_t i = begin; i < end; i++) {
        uint32_t a = r->cand_v[i], b = r->cand_w[i];
        int count, differs;
        edge_faces(r, a, b, &count, &differs);
        double best = INFINITY, best_err = INFINITY;
        uint32_t bv = a, bw = b;
        for (int dir = 0; dir < 2; dir++) {
            uint32_t v = dir ? b : a, w = dir ? a : b;
            if (!direction_ok(r, v, w, count, differs)) continue;
            double e = quadric_error2(&r->Q[v], &r->Q[w], r->P + 3 * (size_t)w);
            /* the unnormalised quadric (area-weighted sum of squared
             * distances) orders the collapses: a wide flat region and a small
             * sharp one are then told apart */
            double c = e;
            if (r->o->regularize > 0) {
                double d[3];
                sub3(r->P + 3 * (size_t)w, r->P + 3 * (size_t)v, d);
                c += r->o->regularize * dot3(d, d);
            }
            c *= r->Q[v].area + r->Q[w].area;
            if (wt) c *= (wt[v] > wt[w] ? wt[v] : wt[w]);
            if (c < best) { best = c; best_err = e; bv = v; bw = w; }
        }
        if (isfinite(best)) {
            /* the other way round: how far the removed point ends up from the
             * new surface (the quadric only measures the kept point against
             * the old planes); only ever raises the cost, for the chosen
             * direction (measured: Hausdorff 0.98 -> 0.35 m on 845 k -> 50 k) */
            double d2 = removed_distance2(r, bv, bw, best_err);
            if (d2 > best_err) {
                double area = r->Q[bv].area + r->Q[bw].area;
                best += (d2 - best_err) * area * (wt ? (wt[bv] > wt[bw] ? wt[bv] : wt[bw]) : 1.0);
                best_err = d2;
            }
        }
        r->cand_v[i] = bv;
        r->cand_w[i] = bw;
        r->cand_cost[i] = (float)best;
        r->cand_err[i] = (float)best_err;
    }
    return STRATA_OK;
}

/* Stable LSD radix sort of candidate indices by their non-negative float
 * cost (the bit patterns of non-negative floats sort like the values). */
static strata_status sort_candidates(reducer *r, size_t n) {
    static const int bits = 16;
    size_t *count = strata_malloc(((size_t)1 << bits) * sizeof *count);
    uint32_t *src = r->order, *dst = r->order_tmp;
    for (size_t i = 0; i < n; i++) src[i] = (uint32_t)i;
    if (!count) return strata_fail(r->ctx, STRATA_ERR_NOMEM, "mesh:reduce: out of memory sorting");
    for (int pass = 0; pass < 2; pass++) {
        const int shift = pass * bits;
        memset(count, 0, ((size_t)1 << bits) * sizeof *count);
        for (size_t i = 0; i < n; i++) {
            uint32_t key;
            memcpy(&key, &r->cand_cost[src[i]], 4);
            count[(key >> shift) & 0xffff]++;
        }
        size_t sum = 0;
        for (size_t k = 0; k < ((size_t)1 << bits); k++) { size_t c = count[k]; count[k] = sum; sum += c; }
        for (size_t i = 0; i < n; i++) {
            uint32_t key;
            memcpy(&key, &r->cand_cost[src[i]], 4);
            dst[count[(key >> shift) & 0xffff]++] = src[i];
        }
        uint32_t *t = src; src = dst; dst = t;
    }
    strata_free(count);
    /* two passes: the result is back in r->order */
    return STRATA_OK;
}

/* The point a corner stands for now: collapses in this pass point once at a
 * locked (so not removed) point. */
static inline uint32_t cur(const reducer *r, uint32_t p) { return r->remap[p]; }

/* Shape quality of a triangle, 1 for equilateral, 0 for degenerate:
 * 4 sqrt(3) area / (sum of squared edge lengths); n2 = |cross|^2 = (2 area)^2. */
#define MIN_QUALITY 0.05
static double quality(const float *a, const float *b, const float *c, double n2) {
    double e[3];
    sub3(b, a, e);
    double s = dot3(e, e);
    sub3(c, b, e);
    s += dot3(e, e);
    sub3(a, c, e);
    s += dot3(e, e);
    return s > 0 ? 2.0 * sqrt(3.0) * sqrt(n2) / s : 0;
}

/* Step 4's checks for removing v onto w, on the current state. */
static int corner_of(const uint32_t *t, uint32_t p) { return t[0] == p ? 0 : t[1] == p ? 1 : 2; }

/* With uv: the uv w takes in triangle ti (a triangle around v that stays):
 * from the removed triangle (v, w, x) on the same side of any seam at v,
 * the one whose v corner carries the same uv. 0 when there is none. */
static int uv_for_w(const reducer *r, uint32_t v, uint32_t w, uint32_t ti, const uint32_t *rem, int nrem, float out[2]) {
    const uint32_t *t0 = r->tri + 3 * (size_t)ti;
    uint32_t t[3] = {cur(r, t0[0]), cur(r, t0[1]), cur(r, t0[2])};
    const float *uv_v = r->tri_uv + 6 * (size_t)ti + 2 * corner_of(t, v);
    for (int i = 0; i < nrem; i++) {
        const uint32_t *q0 = r->tri + 3 * (size_t)rem[i];
        uint32_t q[3] = {cur(r, q0[0]), cur(r, q0[1]), cur(r, q0[2])};
        const float *a = r->tri_uv + 6 * (size_t)rem[i] + 2 * corner_of(q, v);
        if (a[0] == uv_v[0] && a[1] == uv_v[1]) {
            const float *b = r->tri_uv + 6 * (size_t)rem[i] + 2 * corner_of(q, w);
            out[0] = b[0];
            out[1] = b[1];
            return 1;
        }
    }
    return 0;
}

static int collapse_ok(const reducer *r, uint32_t v, uint32_t w, int *removed) {
    uint32_t nv[MAX_NEIGHBOURS * 2], nw[MAX_NEIGHBOURS * 2], opp[4], rem[4];
    int cv = 0, cw = 0, co = 0, nrem = 0;
    const float *P = r->P;
    for (uint32_t k = r->adj_start[v]; k < r->adj_start[v + 1]; k++) {
        const uint32_t *t0 = r->tri + 3 * (size_t)r->adj[k];
        uint32_t t[3] = {cur(r, t0[0]), cur(r, t0[1]), cur(r, t0[2])};
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
        if (tri_has(t, w)) {
            if (nrem == 4) return 0;
            rem[nrem++] = r->adj[k];
        }
    }
    for (uint32_t k = r->adj_start[v]; k < r->adj_start[v + 1]; k++) {
        const uint32_t *t0 = r->tri + 3 * (size_t)r->adj[k];
        uint32_t t[3] = {cur(r, t0[0]), cur(r, t0[1]), cur(r, t0[2])};
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue; /* gone this pass */
        if (tri_has(t, w)) {
            if (co == 4) return 0;
            for (int c = 0; c < 3; c++)
                if (t[c] != v && t[c] != w) opp[co++] = t[c];
            continue;
        }
        if (r->tri_uv) {
            /* the uv triangle must not fold or collapse either: the reduced
             * mesh then carries the dense mesh's uv without a fold */
            float wuv[2];
            if (!uv_for_w(r, v, w, r->adj[k], rem, nrem, wuv)) return 0;
            const float *u = r->tri_uv + 6 * (size_t)r->adj[k];
            const int jv = corner_of(t, v);
            double d0 = ((double)u[2] - u[0]) * ((double)u[5] - u[1]) - ((double)u[4] - u[0]) * ((double)u[3] - u[1]);
            float nu[6];
            memcpy(nu, u, sizeof nu);
            nu[2 * jv] = wuv[0];
            nu[2 * jv + 1] = wuv[1];
            double d1 = ((double)nu[2] - nu[0]) * ((double)nu[5] - nu[1]) - ((double)nu[4] - nu[0]) * ((double)nu[3] - nu[1]);
            if (!(fabs(d1) > 1e-9 * fabs(d0)) || (d0 > 0) != (d1 > 0)) return 0;
        }
        /* the triangle keeps its other corners and takes w for v: it must not
         * turn over or lose its area */
        double n0[3], n1[3];
        const float *p[3], *q[3];
        for (int c = 0; c < 3; c++) {
            p[c] = P + 3 * (size_t)t[c];
            q[c] = t[c] == v ? P + 3 * (size_t)w : p[c];
        }
        tri_normal(p[0], p[1], p[2], n0);
        tri_normal(q[0], q[1], q[2], n1);
        double l0 = dot3(n0, n0), l1 = dot3(n1, n1);
        /* a face may turn by at most about 75 degrees in one collapse (cos >
         * 0.25, the threshold meshoptimizer uses): more lets folds creep in
         * over several collapses */
        if (!(l1 > 1e-12 * l0) || dot3(n0, n1) <= 0.25 * sqrt(l0 * l1)) return 0;
        /* no new slivers: a triangle may not end up thinner than
         * MIN_QUALITY unless it already was (and then not thinner still) */
        double qa = quality(q[0], q[1], q[2], l1);
        if (qa < MIN_QUALITY && qa < quality(p[0], p[1], p[2], l0)) return 0;
        for (int c = 0; c < 3; c++) {
            if (t[c] == v) continue;
            int seen = 0;
            for (int i = 0; i < cv && !seen; i++) seen = nv[i] == t[c];
            if (!seen) {
                if (cv == 2 * MAX_NEIGHBOURS) return 0;
                nv[cv++] = t[c];
            }
        }
    }
    if (co == 0 || co > 2) return 0;
    for (uint32_t k = r->adj_start[w]; k < r->adj_start[w + 1]; k++) {
        const uint32_t *t0 = r->tri + 3 * (size_t)r->adj[k];
        uint32_t t[3] = {cur(r, t0[0]), cur(r, t0[1]), cur(r, t0[2])};
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
        for (int c = 0; c < 3; c++) {
            if (t[c] == w || t[c] == v) continue;
            int seen = 0;
            for (int i = 0; i < cw && !seen; i++) seen = nw[i] == t[c];
            if (!seen) {
                if (cw == 2 * MAX_NEIGHBOURS) return 0;
                nw[cw++] = t[c];
            }
        }
    }
    /* the link condition: the common neighbours are exactly the opposite
     * corners of the edge's triangles (nv holds v's neighbours outside those
     * triangles, so any of them that is also w's neighbour breaks it, as does
     * an opposite corner counted twice) */
    if (co == 2 && opp[0] == opp[1]) return 0;
    for (int i = 0; i < cv; i++) {
        int opposite = 0;
        for (int j = 0; j < co; j++) opposite |= nv[i] == opp[j];
        if (opposite) continue;
        for (int j = 0; j < cw; j++)
            if (nw[j] == nv[i]) return 0;
    }
    /* a triangle (v, w, x) with no partner across v-x or w-x would leave a
     * fin; with two triangles on the edge, a vertex of valence 3 would fold
     * them onto each other: both are caught above, as x is then a common
     * neighbour outside the opposite set or the opposite corners repeat */
    *removed = co;
    return 1;
}

/* After a collapse v -> w is accepted (before remap[v] is set): the
 * triangles around v that stay take w's uv on their side for their v corner. */
static void apply_uv(reducer *r, uint32_t v, uint32_t w) {
    uint32_t rem[4];
    int nrem = 0;
    for (uint32_t k = r->adj_start[v]; k < r->adj_start[v + 1]; k++) {
        const uint32_t *t0 = r->tri + 3 * (size_t)r->adj[k];
        uint32_t t[3] = {cur(r, t0[0]), cur(r, t0[1]), cur(r, t0[2])};
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
        if (tri_has(t, w) && nrem < 4) rem[nrem++] = r->adj[k];
    }
    for (uint32_t k = r->adj_start[v]; k < r->adj_start[v + 1]; k++) {
        const uint32_t *t0 = r->tri + 3 * (size_t)r->adj[k];
        uint32_t t[3] = {cur(r, t0[0]), cur(r, t0[1]), cur(r, t0[2])};
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || tri_has(t, w)) continue;
        float wuv[2];
        if (uv_for_w(r, v, w, r->adj[k], rem, nrem, wuv)) {
            float *u = r->tri_uv + 6 * (size_t)r->adj[k] + 2 * corner_of(t, v);
            u[0] = wuv[0];
            u[1] = wuv[1];
        }
    }
}

/* The unit normal of triangle c into n; returns twice its area (0: degenerate, n unset). */
static double unit_normal(const float *P, const uint32_t *c, double n[3]) {
    tri_normal(P + 3 * (size_t)c[0], P + 3 * (size_t)c[1], P + 3 * (size_t)c[2], n);
    double len = sqrt(dot3(n, n));
    if (!(len > 0)) return 0;
    for (int k = 0; k < 3; k++) n[k] /= len;
    return len;
}

static void quadric_init(reducer *r) {
    const float *P = r->P;
    for (size_t t = 0; t < r->nt; t++) {
        const uint32_t *c = r->tri + 3 * t;
        double n[3], len = unit_normal(P, c, n);
        if (!(len > 0)) continue;
        const float *a = P + 3 * (size_t)c[0];
        double d = -(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]), area = 0.5 * len;
        for (int k = 0; k < 3; k++) {
            quadric_add_plane(&r->Q[c[k]], n, d, area);
            r->Q[c[k]].area += area;
        }
    }
}

/* Border planes: for every border or boundary edge of a live triangle, a plane
 * through the edge perpendicular to the triangle, on both ends. Uses the
 * first pass's vertex -> triangle table. */
static void quadric_borders(reducer *r) {
    const float *P = r->P;
    for (size_t t = 0; t < r->nt; t++) {
        const uint32_t *c = r->tri + 3 * t;
        double n[3];
        if (!(unit_normal(P, c, n) > 0)) continue;
        for (int e = 0; e < 3; e++) {
            uint32_t a = c[e], b = c[(e + 1) % 3];
            int count, differs;
            edge_faces(r, a, b, &count, &differs);
            if (count != 1 && !differs) continue;
            double ev[3], m[3];
            sub3(P + 3 * (size_t)b, P + 3 * (size_t)a, ev);
            double el2 = dot3(ev, ev);
            cross3(ev, n, m);
            double ml = sqrt(dot3(m, m));
            if (!(ml > 0)) continue;
            for (int k = 0; k < 3; k++) m[k] /= ml;
            const float *pa = P + 3 * (size_t)a;
            double d = -(m[0] * pa[0] + m[1] * pa[1] + m[2] * pa[2]);
            /* an interior border edge is met from both its triangles: half each */
            double w = BORDER_WEIGHT * el2 * (count == 1 ? 1.0 : 0.5);
            quadric_add_plane(&r->Q[a], m, d, w);
            quadric_add_plane(&r->Q[b], m, d, w);
        }
    }
}

/* UV seams of the input (a vertex "uv"): an edge whose two triangles carry
 * different uv at either end. Marked on both triangles, so the mark follows
 * each triangle's own edge through later collapses; such edges then act as
 * group borders (points slide along them only), so no reduced triangle
 * straddles a seam. Uses the first pass's vertex -> triangle table, when
 * triangles are still the input's (corner j of triangle t is corner 3t + j). */
static void mark_seams(reducer *r, const float *uv) {
    for (size_t t = 0; t < r->nt; t++)
        for (int k = 0; k < 3; k++) {
            uint32_t a = r->tri[3 * t + (size_t)k], b = r->tri[3 * t + (size_t)(k + 1) % 3];
            for (uint32_t m = r->adj_start[a]; m < r->adj_start[a + 1]; m++) {
                uint32_t t2 = r->adj[m];
                if (t2 == t || !tri_has(r->tri + 3 * (size_t)t2, b)) continue;
                const uint32_t *q = r->tri + 3 * (size_t)t2;
                int ia = q[0] == a ? 0 : q[1] == a ? 1 : 2, ib = q[0] == b ? 0 : q[1] == b ? 1 : 2;
                const float *ua = uv + 2 * (3 * t + (size_t)k), *ub = uv + 2 * (3 * t + (size_t)(k + 1) % 3);
                const float *va = uv + 2 * (3 * (size_t)t2 + (size_t)ia), *vb = uv + 2 * (3 * (size_t)t2 + (size_t)ib);
                if (ua[0] != va[0] || ua[1] != va[1] || ub[0] != vb[0] || ub[1] != vb[1]) r->seam[t] |= (unsigned char)(1u << k);
            }
        }
}

static strata_status build_adjacency(reducer *r) {
    memset(r->adj_start, 0, (r->np + 1) * sizeof *r->adj_start);
    for (size_t k = 0; k < 3 * r->nt; k++) r->adj_start[r->tri[k] + 1]++;
    for (size_t v = 0; v < r->np; v++) r->adj_start[v + 1] += r->adj_start[v];
    /* fill with a moving cursor kept in cand_start (free at this point) */
    for (size_t v = 0; v < r->np; v++) r->cand_start[v] = r->adj_start[v];
    for (size_t t = 0; t < r->nt; t++)
        for (int c = 0; c < 3; c++) r->adj[r->cand_start[r->tri[3 * t + c]]++] = (uint32_t)t;
    return STRATA_OK;
}

/* A key of the face's "source" and "group:*" int attributes (FNV-1a over the values). */
static strata_status face_classes(strata_context *ctx, const strata_geo *m, uint64_t **out) {
    *out = NULL;
    const strata_attr *use[64];
    int n = 0;
    for (size_t i = 0; i < m->nattrs && n < 64; i++) {
        const strata_attr *a = &m->attrs[i];
        if (a->cls != STRATA_FACE || a->type != STRATA_INT) continue;
        if (strcmp(a->name, "source") == 0 || strncmp(a->name, "group:", 6) == 0) use[n++] = a;
    }
    if (n == 0) return STRATA_OK;
    uint64_t *c = strata_malloc(m->nfaces * sizeof *c);
    if (!c) return strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:reduce: out of memory for %zu face classes", m->nfaces);
    for (size_t f = 0; f < m->nfaces; f++) {
        uint64_t h = 1469598103934665603ull;
        for (int i = 0; i < n; i++) {
            const int32_t *d = (const int32_t *)use[i]->data->data + (size_t)use[i]->components * f;
            for (int k = 0; k < use[i]->components; k++) {
                h ^= (uint32_t)d[k];
                h *= 1099511628211ull;
            }
        }
        c[f] = h;
    }
    *out = c;
    return STRATA_OK;
}

strata_status strata_mesh_reduce(strata_context *ctx, const strata_geo *mesh_in, const strata_reduce_opts *o,
                                 strata_geo **out, strata_reduce_report *report) {
    if (!out || !o) return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:reduce: missing output or options");
    *out = NULL;
    if (report) memset(report, 0, sizeof *report);
    if (mesh_in->kind != STRATA_MESH || mesh_in->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:reduce: needs a mesh with faces");
    if (mesh_in->npoints > UINT32_MAX - 1)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "mesh:reduce: %zu points exceed the 32-bit index limit",
                           mesh_in->npoints);
    if (!(o->max_error >= 0) || !isfinite(o->max_error))
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:reduce: max_error must be finite and >= 0");
    if (!(o->regularize >= 0) || !isfinite(o->regularize))
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:reduce: regularize must be finite and >= 0");
    strata_status s = STRATA_OK;
    strata_geo *tri_mesh = NULL;
    const strata_geo *mesh = mesh_in;
    if (!strata_geo_all_triangles(mesh_in)) {
        if ((s = strata_geo_triangulate(ctx, mesh_in, &tri_mesh))) return s;
        mesh = tri_mesh;
    }
    const size_t np = mesh->npoints, nt0 = mesh->nfaces;
    size_t target = o->target;
    if (target == 0) {
        if (!(o->ratio > 0 && o->ratio <= 1)) {
            strata_geo_release(tri_mesh);
            return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:reduce: give target (triangles) or ratio in (0, 1]");
        }
        target = (size_t)llround(o->ratio * (double)nt0);
        if (target < 1) target = 1;
    }
    if (o->weight)
        for (size_t i = 0; i < np; i++)
            if (!(o->weight[i] >= 0) || !isfinite(o->weight[i])) {
                strata_geo_release(tri_mesh);
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "mesh:reduce: weight of point %zu is %g; weights must be finite and >= 0", i + 1,
                                   (double)o->weight[i]);
            }
    /* memory: corners, face map, adjacency, quadrics, candidates (about 3 per point) */
    double bytes = (double)nt0 * (12 + 4 + 8 + 12) + (double)np * (4 * 3 + 2 + sizeof(quadric) + 3 * 4 * 6);
    if ((s = strata_check_memory(ctx, "mesh:reduce", bytes, NULL))) {
        strata_geo_release(tri_mesh);
        return s;
    }
    reducer r;
    memset(&r, 0, sizeof r);
    r.ctx = ctx;
    r.o = o;
    r.np = np;
    r.nt = nt0;
    r.P = strata_geo_P(mesh);
    const size_t maxc = 3 * np + 16; /* edges of a triangle mesh: at most 3 per point */
    r.tri = strata_malloc(3 * nt0 * sizeof *r.tri);
    r.tri_face = strata_malloc(nt0 * sizeof *r.tri_face);
    r.adj_start = strata_malloc((np + 1) * sizeof *r.adj_start);
    r.adj = strata_malloc(3 * nt0 * sizeof *r.adj);
    r.kind = strata_malloc(np);
    r.nm_other = strata_malloc(np * sizeof *r.nm_other);
    r.locked = strata_malloc(np);
    r.remap = strata_malloc(np * sizeof *r.remap);
    r.Q = strata_calloc(np, sizeof *r.Q);
    r.cand_start = strata_malloc((np + 1) * sizeof *r.cand_start);
    r.cand_v = strata_malloc(maxc * sizeof *r.cand_v);
    r.cand_w = strata_malloc(maxc * sizeof *r.cand_w);
    r.cand_cost = strata_malloc(maxc * sizeof *r.cand_cost);
    r.cand_err = strata_malloc(maxc * sizeof *r.cand_err);
    r.order = strata_malloc(maxc * sizeof *r.order);
    r.order_tmp = strata_malloc(maxc * sizeof *r.order_tmp);
    uint32_t *point_map = NULL;
    unsigned char *keep = NULL;
    strata_geo *g = NULL;
    if (!r.tri || !r.tri_face || !r.adj_start || !r.adj || !r.kind || !r.nm_other || !r.locked || !r.remap || !r.Q ||
        !r.cand_start || !r.cand_v || !r.cand_w || !r.cand_cost || !r.cand_err || !r.order || !r.order_tmp) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:reduce: out of memory for %zu triangles", nt0);
        goto done;
    }
    if (o->keep_groups && (s = face_classes(ctx, mesh, &r.face_class))) goto done;
    {
        const strata_attr *uv = strata_geo_find(mesh, STRATA_VERTEX, "uv");
        if (o->keep_groups && uv && uv->type == STRATA_FLOAT && uv->components == 2) {
            r.seam = strata_calloc(nt0, 1);
            r.tri_uv = strata_malloc(6 * nt0 * sizeof *r.tri_uv);
            if (!r.seam || !r.tri_uv) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:reduce: out of memory"); goto done; }
            memcpy(r.tri_uv, uv->data->data, 6 * nt0 * sizeof *r.tri_uv);
        }
    }
    memcpy(r.tri, strata_geo_corners(mesh), 3 * nt0 * sizeof *r.tri);
    for (size_t t = 0; t < nt0; t++) r.tri_face[t] = (uint32_t)t;
    for (size_t i = 0; i < np; i++) r.remap[i] = (uint32_t)i;
    quadric_init(&r);

    range_job job = {&r};
    double max_err2 = 0;
    const double limit2 = o->max_error > 0 ? o->max_error * o->max_error : INFINITY;
    int passes = 0, stopped_by_error = 0;
    while (r.nt > target) {
        if ((s = strata_check_stop(ctx, "mesh:reduce"))) goto done;
        build_adjacency(&r);
        if ((s = strata_parallel_for(ctx, np, 4096, classify_range, &job))) goto done;
        for (size_t v = 0; v < np; v++) {
            if (r.kind[v] != KIND_NONMANIFOLD) continue;
            const uint32_t b_ = r.nm_other[v];
            const float *a = r.P + 3 * v, *b = r.P + 3 * (size_t)b_;
            s = strata_fail(ctx, STRATA_ERR_INVALID,
                            "mesh:reduce: the edge from point %zu (%g, %g, %g) to point %u (%g, %g, %g) is shared by "
                            "more than two faces (non-manifold); fix the mesh first (mesh:edges() counts them)",
                            v + 1, (double)a[0], (double)a[1], (double)a[2], b_ + 1, (double)b[0], (double)b[1],
                            (double)b[2]);
            goto done;
        }
        if (passes == 0) {
            if (r.seam) mark_seams(&r, (const float *)strata_geo_find(mesh, STRATA_VERTEX, "uv")->data->data);
            quadric_borders(&r);
        }
        /* candidates: a prefix sum of the per-point counts */
        size_t nc = 0;
        for (size_t v = 0; v < np; v++) { uint32_t c = r.cand_start[v]; r.cand_start[v] = (uint32_t)nc; nc += c; }
        r.cand_start[np] = (uint32_t)nc;
        if ((s = strata_parallel_for(ctx, np, 4096, fill_range, &job))) goto done;
        if ((s = strata_parallel_for(ctx, nc, 8192, cost_range, &job))) goto done;
        if (nc == 0) break;
        if ((s = sort_candidates(&r, nc))) goto done;
        /* the pass's share: the cheapest `goal` candidates at most, so a
         * costly collapse waits for a pass where cheaper ones are free */
        size_t goal = (r.nt - target + 1) / 2;
        if (goal < 1) goal = 1;
        float pass_limit = r.cand_cost[r.order[(goal < nc ? goal : nc) - 1]];
        memset(r.locked, 0, np);
        size_t removed = 0, done_collapses = 0;
        /* a pass whose cheapest share is all blocked (locks, flips, the link
         * condition) tries every candidate before giving up */
        for (int attempt = 0; attempt < 2 && done_collapses == 0; attempt++) {
            if (attempt) pass_limit = INFINITY;
            for (size_t i = 0; i < nc && r.nt - removed > target; i++) {
                if ((i & 0xffff) == 0xffff && (s = strata_check_stop(ctx, "mesh:reduce"))) goto done;
                /* The candidates come in cost order, so every one touches
                 * memory far from the last: the loop waits on cache misses
                 * (perf: the quadric sums and the triangle lists). Fetch
                 * ahead in steps: the candidate's slots PREFETCH_FAR
                 * ahead, its points' data PREFETCH_NEAR ahead and their
                 * triangle lists PREFETCH_LIST ahead; only timing changes. */
                if (i + PREFETCH_FAR < nc) {
                    const uint32_t cf = r.order[i + PREFETCH_FAR];
                    PREFETCH(&r.cand_v[cf]);
                    PREFETCH(&r.cand_w[cf]);
                    PREFETCH(&r.cand_cost[cf]);
                    PREFETCH(&r.cand_err[cf]);
                }
                if (i + PREFETCH_NEAR < nc) {
                    const uint32_t cn = r.order[i + PREFETCH_NEAR];
                    const uint32_t pv = r.cand_v[cn], pw = r.cand_w[cn];
                    PREFETCH(&r.locked[pv]);
                    PREFETCH(&r.locked[pw]);
                    PREFETCH(&r.adj_start[pv]);
                    PREFETCH(&r.adj_start[pw]);
                    PREFETCH(&r.Q[pv]);
                    PREFETCH(&r.Q[pw]);
                    PREFETCH((const char *)&r.Q[pw] + 64);
                }
                if (i + PREFETCH_LIST < nc) {
                    const uint32_t cl = r.order[i + PREFETCH_LIST];
                    const uint32_t lv = r.cand_v[cl], lw = r.cand_w[cl];
                    PREFETCH(&r.adj[r.adj_start[lv]]);
                    PREFETCH(&r.adj[r.adj_start[lw]]);
                }
                const uint32_t c = r.order[i];
                const float cost = r.cand_cost[c];
                if (!(cost <= pass_limit) || !isfinite(cost)) break;
                if (r.cand_err[c] > limit2) { stopped_by_error = 1; continue; }
                const uint32_t v = r.cand_v[c], w = r.cand_w[c];
                if (r.locked[v] || r.locked[w]) continue;
                int k;
                if (!collapse_ok(&r, v, w, &k)) continue;
                if (r.tri_uv) apply_uv(&r, v, w);
                r.remap[v] = w;
                for (int q = 0; q < 10; q++) r.Q[w].q[q] += r.Q[v].q[q];
                r.Q[w].area += r.Q[v].area;
                r.locked[v] = r.locked[w] = 1;
                removed += (size_t)k;
                done_collapses++;
                if (r.cand_err[c] > max_err2) max_err2 = r.cand_err[c];
            }
        }
        passes++;
        if (done_collapses == 0) break;
        /* step 5: corners follow the collapses (one step: collapses of a pass
         * point at locked points, and earlier passes were applied), and
         * triangles that lost a corner go */
        size_t kt = 0;
        for (size_t t = 0; t < r.nt; t++) {
            uint32_t a = r.remap[r.tri[3 * t]], b = r.remap[r.tri[3 * t + 1]], c = r.remap[r.tri[3 * t + 2]];
            if (a == b || b == c || a == c) continue;
            r.tri[3 * kt] = a; r.tri[3 * kt + 1] = b; r.tri[3 * kt + 2] = c;
            if (r.tri_uv) memmove(r.tri_uv + 6 * kt, r.tri_uv + 6 * t, 6 * sizeof *r.tri_uv);
            r.tri_face[kt++] = r.tri_face[t];
        }
        r.nt = kt;
    }

    /* output: the surviving points in input order, bit for bit */
    point_map = strata_malloc(np * sizeof *point_map);
    keep = strata_calloc(np, 1);
    if (!point_map || !keep) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:reduce: out of memory"); goto done; }
    for (size_t k = 0; k < 3 * r.nt; k++) keep[r.tri[k]] = 1;
    size_t nout = 0;
    for (size_t i = 0; i < np; i++) point_map[i] = keep[i] ? (uint32_t)nout++ : UINT32_MAX;
    g = strata_geo_new(STRATA_MESH, nout);
    if (!g) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "mesh:reduce: out of memory"); goto done; }
    for (size_t i = 0; i < mesh->nattrs; i++) {
        const strata_attr *a = &mesh->attrs[i];
        if (a->cls != STRATA_POINT) continue;
        unsigned char *d = strata_geo_add(ctx, g, STRATA_POINT, a->name, a->type, a->components);
        if (!d) { s = strata_last_status(ctx); goto done; }
        const size_t es = (size_t)a->components * 4;
        const unsigned char *src = a->data->data;
        for (size_t p = 0; p < np; p++)
            if (point_map[p] != UINT32_MAX) memcpy(d + point_map[p] * es, src + p * es, es);
    }
    for (size_t k = 0; k < 3 * r.nt; k++) r.tri[k] = point_map[r.tri[k]];
    if ((s = strata_geo_set_faces(ctx, g, r.nt, NULL, r.tri, 3 * r.nt))) goto done;
    int dropped_vertex_attrs = 0;
    for (size_t i = 0; i < mesh->nattrs; i++) {
        const strata_attr *a = &mesh->attrs[i];
        if (a->cls == STRATA_VERTEX) {
            if (r.tri_uv && strcmp(a->name, "uv") == 0) {
                /* the uv each surviving corner carries after the collapses:
                 * every corner's value is one the input had at that point,
                 * on the same side of any seam */
                float *d = strata_geo_add(ctx, g, STRATA_VERTEX, "uv", STRATA_FLOAT, 2);
                if (!d) { s = strata_last_status(ctx); goto done; }
                memcpy(d, r.tri_uv, 6 * r.nt * sizeof *d);
                continue;
            }
            dropped_vertex_attrs++;
            continue;
        }
        if (a->cls == STRATA_DETAIL) {
            if ((s = strata_geo_set_buffer(ctx, g, STRATA_DETAIL, a->name, a->type, a->components, a->data)))
                goto done;
            continue;
        }
        if (a->cls != STRATA_FACE) continue;
        unsigned char *d = strata_geo_add(ctx, g, STRATA_FACE, a->name, a->type, a->components);
        if (!d) { s = strata_last_status(ctx); goto done; }
        const size_t es = (size_t)a->components * 4;
        const unsigned char *src = a->data->data;
        for (size_t t = 0; t < r.nt; t++) memcpy(d + t * es, src + (size_t)r.tri_face[t] * es, es);
    }
    if (dropped_vertex_attrs)
        strata_warn(ctx, "mesh:reduce: %d vertex (corner) attribute%s dropped: corners change with every collapse; "
                    "carry UVs with lo:transfer_uvs(hi)", dropped_vertex_attrs, dropped_vertex_attrs > 1 ? "s" : "");
    if (report) {
        report->faces_before = nt0;
        report->faces_after = r.nt;
        report->points_before = np;
        report->points_after = nout;
        report->max_error = sqrt(max_err2);
        report->passes = passes;
        report->stopped_by_error = r.nt > target && stopped_by_error;
        report->target_met = r.nt <= target;
    }
    if (r.nt > target && !(stopped_by_error))
        strata_warn(ctx, "mesh:reduce: stopped at %zu triangles, above the target %zu: no legal collapse is left "
                    "(kept borders, corners and groups; try keep_boundary = false)", r.nt, target);
done:
    /* a stop inside a parallel loop says "parallel work": name the operation */
    if (s == STRATA_ERR_INTERRUPTED && strata_stop_requested()) s = strata_check_stop(ctx, "mesh:reduce");
    strata_free(r.tri);
    strata_free(r.tri_face);
    strata_free(r.face_class);
    strata_free(r.seam);
    strata_free(r.tri_uv);
    strata_free(r.adj_start);
    strata_free(r.adj);
    strata_free(r.kind);
    strata_free(r.nm_other);
    strata_free(r.locked);
    strata_free(r.remap);
    strata_free(r.Q);
    strata_free(r.cand_start);
    strata_free(r.cand_v);
    strata_free(r.cand_w);
    strata_free(r.cand_cost);
    strata_free(r.cand_err);
    strata_free(r.order);
    strata_free(r.order_tmp);
    strata_free(point_map);
    strata_free(keep);
    strata_geo_release(tri_mesh);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}
