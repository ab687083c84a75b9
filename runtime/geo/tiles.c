/* Tiles: a mesh cut exactly along a square grid of lines in X and Z, and
 * point clouds split into the same cells (issue 13; SCALE-OUT.md).
 *
 * The mesh is cut in two passes, first along the X lines, then the result
 * along the Z lines. In a pass every point gets a code along the axis: 2k on
 * line k, 2k + 1 strictly between lines k and k + 1 (a point within the snap
 * distance of a line is moved onto it first). A triangle whose codes straddle
 * an even code 2m crosses line m; one that does not stays whole. A crossing
 * triangle's boundary is walked (corners and the cut points of its edges, in
 * winding order); the piece between lines k and k + 1 is the run of boundary
 * points with codes in [2k, 2k + 2] - the intersection of a convex polygon
 * with a slab has no other corners - so the pieces share their cut points with
 * each other and, through the edge map, with the neighbouring triangles.
 * Since the boundary of a triangle is unimodal in the code, each piece is two
 * runs found by binary search: the work is linear in the pieces made.
 *
 * A cut point is made once per edge (keyed by its two point indices) and
 * computed from the end points in the order of their position bits, so a
 * triangle soup or a seam with duplicated points gets bit-identical points as
 * well. Along a Z line the second pass cuts the edges the first pass made
 * along X lines: both sides of such an edge are pieces of one triangle and
 * share it, so tile corners match too. */
#include "geo/tiles.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define POLL 65536u
#define MAX_PIECE 8 /* a triangle cut by a slab has at most 5 corners */

double strata_tile_line(double origin, double size, int64_t k) {
    return (double)(float)(origin + (double)k * size);
}

typedef struct lines {
    double origin, size, tol;
} lines;

static double line_at(const lines *L, int64_t k) { return strata_tile_line(L->origin, L->size, k); }

/* floor(q / 2) and ceil(q / 2) for negative codes too */
static int64_t floor2(int64_t q) { return (q - (q & 1)) / 2; }
static int64_t ceil2(int64_t q) { return floor2(q + 1); }

/* The cell k with line k <= v < line k+1 (the float lines, not the exact ones). */
static int64_t cell_of(const lines *L, double v) {
    int64_t k = (int64_t)floor((v - L->origin) / L->size);
    while (v < line_at(L, k)) k--;
    while (v >= line_at(L, k + 1)) k++;
    return k;
}

/* The code of coordinate v (see the top of the file); *moved is v on its line
 * when it lies within the tolerance of one, v itself otherwise. */
static int64_t code_of(const lines *L, double v, float *moved) {
    int64_t k = cell_of(L, v);
    double lo = line_at(L, k), hi = line_at(L, k + 1);
    if (v - lo <= L->tol) { *moved = (float)lo; return 2 * k; }
    if (hi - v <= L->tol) { *moved = (float)hi; return 2 * k + 2; }
    *moved = (float)v;
    return 2 * k + 1;
}

/* ---- the edge map: (lo, hi) point indices -> the edge's cut points ---- */
typedef struct edge_entry {
    uint32_t lo, hi;
    int64_t mfirst;  /* the lowest line the edge crosses */
    uint32_t count;  /* lines crossed */
    uint32_t base;   /* index of its first cut point among the pass's new points */
} edge_entry;

typedef struct edge_map {
    uint64_t *keys; /* UINT64_MAX: empty */
    uint32_t *vals;
    unsigned bits;
    edge_entry *e;
    size_t n;
} edge_map;

static size_t slot_of(const edge_map *m, uint64_t key) {
    size_t mask = ((size_t)1 << m->bits) - 1, h = (size_t)((key * 0x9E3779B97F4A7C15ull) >> (64 - m->bits));
    while (m->keys[h] != UINT64_MAX && m->keys[h] != key) h = (h + 1) & mask;
    return h;
}

static const edge_entry *edge_find(const edge_map *m, uint32_t a, uint32_t b) {
    uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
    size_t s = slot_of(m, (uint64_t)lo << 32 | hi);
    return m->keys[s] == UINT64_MAX ? NULL : &m->e[m->vals[s]];
}

/* ---- one pass: cut every triangle of `in` along the lines of one axis ---- */
typedef struct walk_pt {
    uint32_t pt;      /* output point */
    int64_t q;        /* its code */
    uint32_t ca, cb;  /* input corners its vertex attributes come from */
    double t;         /* ... at this parameter from ca to cb (0 for a corner) */
} walk_pt;

typedef struct pass_result {
    strata_geo *geo;
    int32_t *cell; /* per output face: its cell along the axis */
    int32_t *tag;  /* per output face: the tag of its input face (NULL when none given) */
} pass_result;

/* Interpolates element ia -> ib of attribute a at t into dst (one element). */
static void lerp_elem(const strata_attr *a, unsigned char *dst, size_t ia, size_t ib, double t, int renormalise) {
    size_t es = (size_t)a->components * 4;
    const unsigned char *src = a->data->data;
    if (ia == ib || t == 0) { memcpy(dst, src + ia * es, es); return; }
    if (a->type == STRATA_INT) { memcpy(dst, src + (t <= 0.5 ? ia : ib) * es, es); return; }
    const float *x = (const float *)(src + ia * es), *y = (const float *)(src + ib * es);
    double v[4], len = 0;
    for (int c = 0; c < a->components; c++) {
        v[c] = (double)x[c] + t * ((double)y[c] - x[c]);
        len += v[c] * v[c];
    }
    /* a normal between two normals is shorter than 1: glTF wants unit normals */
    if (renormalise && len > 0) {
        len = sqrt(len);
        for (int c = 0; c < a->components; c++) v[c] /= len;
    }
    float *d = (float *)dst;
    for (int c = 0; c < a->components; c++) d[c] = (float)v[c];
}

static int is_normal(const strata_attr *a) {
    return a->type == STRATA_FLOAT && a->components == 3 && strcmp(a->name, "N") == 0;
}

static size_t attr_bytes_per(const strata_geo *g, strata_attr_class cls) {
    size_t b = 0;
    for (size_t i = 0; i < g->nattrs; i++)
        if (g->attrs[i].cls == cls) b += (size_t)g->attrs[i].components * 4;
    return b;
}

/* First index in [lo, hi) of a non-decreasing (dir 1) or non-increasing
 * (dir -1) run of codes where the code passes `bound` (q >= bound for dir 1
 * with strict 0, q > bound with strict 1; mirrored for dir -1). */
static size_t search(const walk_pt *w, size_t lo, size_t hi, int dir, int64_t bound, int strict) {
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        int64_t q = w[mid].q;
        int past = dir > 0 ? (strict ? q > bound : q >= bound) : (strict ? q < bound : q <= bound);
        if (past) hi = mid; else lo = mid + 1;
    }
    return lo;
}

static strata_status cut_pass(strata_context *ctx, const strata_geo *in, int axis, const lines *L,
                              const int32_t *in_tag, pass_result *res, strata_tiles_report *rep) {
    memset(res, 0, sizeof *res);
    const size_t n = in->npoints, nf = in->nfaces;
    const float *P = strata_geo_P(in);
    const uint32_t *fs = strata_geo_face_start(in), *cp = strata_geo_corners(in);
    strata_status s = STRATA_OK;
    int64_t *code = NULL;
    float *Pm = NULL, *Pout = NULL;
    uint32_t *newA = NULL, *newB = NULL, *ocp = NULL, *oca = NULL, *ocb = NULL, *osrc = NULL;
    double *newT = NULL, *oct = NULL;
    int32_t *ocell = NULL, *otag = NULL;
    walk_pt *walk = NULL, *rot = NULL;
    size_t walk_cap = 0;
    edge_map em = {0};
    strata_geo *g = NULL;

    code = strata_malloc((n ? n : 1) * sizeof *code);
    Pm = strata_malloc((n ? n : 1) * 3 * sizeof *Pm);
    if (!code || !Pm) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory"); goto done; }
    memcpy(Pm, P, n * 3 * sizeof *Pm);
    for (size_t i = 0; i < n; i++) {
        float moved;
        code[i] = code_of(L, P[3 * i + axis], &moved);
        if (moved != Pm[3 * i + axis]) { Pm[3 * i + axis] = moved; rep->snapped_points++; }
    }

    /* count: cut edges into the map, an upper bound of the pieces */
    size_t split = 0, nnew = 0, nf_upper = 0;
    for (size_t f = 0; f < nf; f++) {
        const uint32_t *c = cp + fs[f];
        int64_t q0 = code[c[0]], q1 = code[c[1]], q2 = code[c[2]];
        int64_t qmin = q0 < q1 ? (q0 < q2 ? q0 : q2) : (q1 < q2 ? q1 : q2);
        int64_t qmax = q0 > q1 ? (q0 > q2 ? q0 : q2) : (q1 > q2 ? q1 : q2);
        int degenerate = c[0] == c[1] || c[1] == c[2] || c[0] == c[2];
        if (degenerate || floor2(qmin) + 1 > ceil2(qmax) - 1) { nf_upper++; continue; }
        split++;
        nf_upper += 3 * (size_t)(ceil2(qmax) - floor2(qmin));
    }
    if (split == 0) { /* nothing crosses a line: the mesh as it is (points moved onto lines) */
        g = strata_geo_clone(in);
        ocell = strata_malloc((nf ? nf : 1) * sizeof *ocell);
        if (in_tag) otag = strata_malloc((nf ? nf : 1) * sizeof *otag);
        float *wp = g ? strata_geo_P_write(g) : NULL;
        if (!g || !ocell || (in_tag && !otag) || (n && !wp)) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory"); goto done; }
        memcpy(wp, Pm, n * 3 * sizeof *wp);
        for (size_t f = 0; f < nf; f++) {
            const uint32_t *c = cp + fs[f];
            int64_t q0 = code[c[0]], q1 = code[c[1]], q2 = code[c[2]];
            int64_t qmin = q0 < q1 ? (q0 < q2 ? q0 : q2) : (q1 < q2 ? q1 : q2);
            ocell[f] = (int32_t)floor2(qmin);
            if (otag) otag[f] = in_tag[f];
        }
        goto finish;
    }
    {
        /* the map holds at most 3 edges per split triangle; half full at most */
        unsigned bits = 4;
        while (((size_t)1 << bits) < 6 * split) bits++;
        em.bits = bits;
        em.keys = strata_malloc(((size_t)1 << bits) * sizeof *em.keys);
        em.vals = strata_malloc(((size_t)1 << bits) * sizeof *em.vals);
        em.e = strata_malloc(3 * split * sizeof *em.e);
        if (!em.keys || !em.vals || !em.e) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory for the cut edges"); goto done; }
        memset(em.keys, 0xff, ((size_t)1 << bits) * sizeof *em.keys);
    }
    for (size_t f = 0; f < nf; f++) {
        if ((f & (POLL - 1)) == POLL - 1 && (s = strata_check_stop(ctx, "tiles"))) goto done;
        const uint32_t *c = cp + fs[f];
        int64_t q0 = code[c[0]], q1 = code[c[1]], q2 = code[c[2]];
        int64_t qmin = q0 < q1 ? (q0 < q2 ? q0 : q2) : (q1 < q2 ? q1 : q2);
        int64_t qmax = q0 > q1 ? (q0 > q2 ? q0 : q2) : (q1 > q2 ? q1 : q2);
        if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2] || floor2(qmin) + 1 > ceil2(qmax) - 1) continue;
        for (int j = 0; j < 3; j++) {
            uint32_t a = c[j], b = c[(j + 1) % 3];
            int64_t qa = code[a], qb = code[b];
            int64_t lo_q = qa < qb ? qa : qb, hi_q = qa < qb ? qb : qa;
            int64_t m0 = floor2(lo_q) + 1, m1 = ceil2(hi_q) - 1;
            if (m0 > m1) continue;
            uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
            uint64_t key = (uint64_t)lo << 32 | hi;
            size_t sl = slot_of(&em, key);
            if (em.keys[sl] != UINT64_MAX) continue;
            if ((uint64_t)(m1 - m0 + 1) + nnew + n > UINT32_MAX) {
                s = strata_fail(ctx, STRATA_ERR_LIMIT, "tiles: the cut makes more than 2^32 points; use larger tiles");
                goto done;
            }
            em.keys[sl] = key;
            em.vals[sl] = (uint32_t)em.n;
            em.e[em.n++] = (edge_entry){lo, hi, m0, (uint32_t)(m1 - m0 + 1), (uint32_t)nnew};
            nnew += (size_t)(m1 - m0 + 1);
        }
    }
    if ((double)nf_upper * 3 > (double)UINT32_MAX) {
        s = strata_fail(ctx, STRATA_ERR_LIMIT, "tiles: the cut makes more than 2^32 corners (about %zu triangles); use larger tiles", nf_upper);
        goto done;
    }
    {
        double bytes = (double)(n + nnew) * (double)(attr_bytes_per(in, STRATA_POINT) + 12) + (double)nnew * 16 +
                       (double)nf_upper * (3.0 * ((double)attr_bytes_per(in, STRATA_VERTEX) * 2 + 4 + 16 + 8) +
                                           (double)attr_bytes_per(in, STRATA_FACE) * 2 + 16);
        if ((s = strata_check_memory(ctx, "tiles", bytes, "use larger tiles"))) goto done;
    }
    rep->split_faces += split;
    rep->new_points += nnew;

    /* the new points, edge by edge in the order the edges were found */
    const size_t nout = n + nnew;
    newA = strata_malloc((nnew ? nnew : 1) * sizeof *newA);
    newB = strata_malloc((nnew ? nnew : 1) * sizeof *newB);
    newT = strata_malloc((nnew ? nnew : 1) * sizeof *newT);
    Pout = strata_malloc(nout * 3 * sizeof *Pout);
    /* where each output corner's vertex attributes come from: only needed
     * when there are vertex attributes (writing it costs as much as the rest) */
    const int corner_attrs = attr_bytes_per(in, STRATA_VERTEX) > 0;
    ocp = strata_malloc(nf_upper * 3 * sizeof *ocp);
    if (corner_attrs) {
        oca = strata_malloc(nf_upper * 3 * sizeof *oca);
        ocb = strata_malloc(nf_upper * 3 * sizeof *ocb);
        oct = strata_malloc(nf_upper * 3 * sizeof *oct);
    }
    osrc = strata_malloc(nf_upper * sizeof *osrc);
    ocell = strata_malloc(nf_upper * sizeof *ocell);
    if (in_tag) otag = strata_malloc(nf_upper * sizeof *otag);
    if (!newA || !newB || !newT || !Pout || !ocp || (corner_attrs && (!oca || !ocb || !oct)) || !osrc || !ocell || (in_tag && !otag)) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory for %zu points and %zu triangles", nout, nf_upper);
        goto done;
    }
    memcpy(Pout, Pm, n * 3 * sizeof *Pout);
    for (size_t e = 0; e < em.n; e++) {
        const edge_entry *x = &em.e[e];
        uint32_t A = x->lo, B = x->hi;
        if (strata_pos_bits_less(Pm + 3 * (size_t)B, Pm + 3 * (size_t)A)) { A = x->hi; B = x->lo; }
        const float *pa = Pm + 3 * (size_t)A, *pb = Pm + 3 * (size_t)B;
        for (uint32_t k = 0; k < x->count; k++) {
            double c = line_at(L, x->mfirst + k);
            double t = (c - pa[axis]) / ((double)pb[axis] - pa[axis]);
            if (!(t > 0)) t = 0; /* codes say it crosses strictly; guard rounding anyway */
            if (t > 1) t = 1;
            size_t j = x->base + k, o = n + j;
            newA[j] = A; newB[j] = B; newT[j] = t;
            for (int d = 0; d < 3; d++) Pout[3 * o + d] = (float)((double)pa[d] + t * ((double)pb[d] - pa[d]));
            Pout[3 * o + axis] = (float)c; /* exactly on the line: a straight border */
        }
    }

    /* the pieces */
    size_t of = 0;
    for (size_t f = 0; f < nf; f++) {
        if ((f & (POLL - 1)) == POLL - 1 && (s = strata_check_stop(ctx, "tiles"))) goto done;
        const uint32_t c0 = fs[f], *c = cp + c0;
        int64_t q[3] = {code[c[0]], code[c[1]], code[c[2]]};
        int64_t qmin = q[0] < q[1] ? (q[0] < q[2] ? q[0] : q[2]) : (q[1] < q[2] ? q[1] : q[2]);
        int64_t qmax = q[0] > q[1] ? (q[0] > q[2] ? q[0] : q[2]) : (q[1] > q[2] ? q[1] : q[2]);
        if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2] || floor2(qmin) + 1 > ceil2(qmax) - 1) {
            /* whole: the cell on the + side of its lowest code (half-open cells) */
            for (int j = 0; j < 3; j++) ocp[3 * of + j] = c[j];
            if (corner_attrs)
                for (int j = 0; j < 3; j++) {
                    oca[3 * of + j] = ocb[3 * of + j] = c0 + (uint32_t)j;
                    oct[3 * of + j] = 0;
                }
            osrc[of] = (uint32_t)f;
            ocell[of] = (int32_t)floor2(qmin);
            if (otag) otag[of] = in_tag[f];
            of++;
            continue;
        }
        /* the boundary walk: each corner, then its edge's cut points in order */
        size_t need = 3;
        for (int j = 0; j < 3; j++) {
            const edge_entry *x = edge_find(&em, c[j], c[(j + 1) % 3]);
            if (x) need += x->count;
        }
        if (need > walk_cap) {
            size_t cap = need * 2;
            walk_pt *w1 = strata_realloc(walk, cap * sizeof *w1);
            if (w1) walk = w1;
            walk_pt *w2 = w1 ? strata_realloc(rot, cap * sizeof *w2) : NULL;
            if (w2) rot = w2;
            if (!w1 || !w2) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory"); goto done; }
            walk_cap = cap;
        }
        size_t W = 0;
        for (int j = 0; j < 3; j++) {
            int jn = (j + 1) % 3;
            walk[W++] = (walk_pt){c[j], q[j], c0 + (uint32_t)j, c0 + (uint32_t)j, 0};
            const edge_entry *x = edge_find(&em, c[j], c[jn]);
            if (!x) continue;
            uint32_t A = newA[x->base];
            uint32_t ca = A == c[j] ? c0 + (uint32_t)j : c0 + (uint32_t)jn;
            uint32_t cb = A == c[j] ? c0 + (uint32_t)jn : c0 + (uint32_t)j;
            for (uint32_t k = 0; k < x->count; k++) {
                uint32_t kk = q[j] < q[jn] ? k : x->count - 1 - k; /* from corner j towards jn */
                size_t idx = x->base + kk;
                walk[W++] = (walk_pt){(uint32_t)(n + idx), 2 * (x->mfirst + kk), ca, cb, newT[idx]};
            }
        }
        /* rotate to the first lowest code: then codes rise to the first highest
         * (chain A) and fall back (chain B) */
        size_t imin = 0;
        for (size_t i = 1; i < W; i++) if (walk[i].q < walk[imin].q) imin = i;
        for (size_t i = 0; i < W; i++) rot[i] = walk[(imin + i) % W];
        size_t imax = 0;
        for (size_t i = 1; i < W; i++) if (rot[i].q > rot[imax].q) imax = i;
        for (int64_t k = floor2(qmin); k <= ceil2(qmax) - 1; k++) {
            size_t a0 = search(rot, 0, imax + 1, 1, 2 * k, 0), a1 = search(rot, 0, imax + 1, 1, 2 * k + 2, 1);
            size_t b0 = search(rot, imax + 1, W, -1, 2 * k + 2, 0), b1 = search(rot, imax + 1, W, -1, 2 * k, 1);
            size_t np = (a1 - a0) + (b1 - b0);
            if (np < 3) continue;
            if (np > MAX_PIECE) { s = strata_fail(ctx, STRATA_ERR_INTERNAL, "tiles: a piece of triangle %zu has %zu corners", f, np); goto done; }
            const walk_pt *poly[MAX_PIECE];
            size_t m = 0;
            for (size_t i = a0; i < a1; i++) poly[m++] = &rot[i];
            for (size_t i = b0; i < b1; i++) poly[m++] = &rot[i];
            /* the fan whose smallest triangle is largest (no needless slivers) */
            size_t apex = 0;
            double best = -1;
            for (size_t ap = 0; ap < np; ap++) {
                double worst = INFINITY;
                for (size_t i = 1; i + 1 < np; i++) {
                    double a2 = strata_tri_area2(Pout, poly[ap]->pt, poly[(ap + i) % np]->pt, poly[(ap + i + 1) % np]->pt);
                    if (a2 < worst) worst = a2;
                }
                if (worst > best) { best = worst; apex = ap; }
            }
            for (size_t i = 1; i + 1 < np; i++) {
                const walk_pt *v[3] = {poly[apex], poly[(apex + i) % np], poly[(apex + i + 1) % np]};
                for (int j = 0; j < 3; j++) ocp[3 * of + j] = v[j]->pt;
                if (corner_attrs)
                    for (int j = 0; j < 3; j++) {
                        oca[3 * of + j] = v[j]->ca;
                        ocb[3 * of + j] = v[j]->cb;
                        oct[3 * of + j] = v[j]->t;
                    }
                osrc[of] = (uint32_t)f;
                ocell[of] = (int32_t)k;
                if (otag) otag[of] = in_tag[f];
                of++;
            }
        }
    }

    /* the mesh: points (moved and new), triangles, then every attribute */
    g = strata_geo_new(STRATA_MESH, nout);
    float *gp = g ? strata_geo_P_write(g) : NULL;
    if (!gp) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory for %zu points", nout); goto done; }
    memcpy(gp, Pout, nout * 3 * sizeof *gp);
    if ((s = strata_geo_set_faces(ctx, g, of, NULL, ocp, of * 3))) goto done;
    for (size_t i = 0; i < in->nattrs; i++) {
        const strata_attr *a = &in->attrs[i];
        if (a->cls == STRATA_POINT && strcmp(a->name, "P") == 0) continue;
        if (a->cls == STRATA_DETAIL) {
            if ((s = strata_geo_set_buffer(ctx, g, STRATA_DETAIL, a->name, a->type, a->components, a->data))) goto done;
            continue;
        }
        unsigned char *dst = strata_geo_add(ctx, g, a->cls, a->name, a->type, a->components);
        if (!dst) { s = strata_last_status(ctx); goto done; }
        size_t es = (size_t)a->components * 4;
        const unsigned char *src = a->data->data;
        const int normal = is_normal(a); /* once per attribute, not per element */
        if (a->cls == STRATA_POINT) {
            memcpy(dst, src, n * es);
            for (size_t j = 0; j < nnew; j++) lerp_elem(a, dst + (n + j) * es, newA[j], newB[j], newT[j], normal);
        } else if (a->cls == STRATA_VERTEX) {
            for (size_t k = 0; k < of * 3; k++) lerp_elem(a, dst + k * es, oca[k], ocb[k], oct[k], normal);
        } else {
            for (size_t k = 0; k < of; k++) memcpy(dst + k * es, src + (size_t)osrc[k] * es, es);
        }
    }

finish:
    res->geo = g;
    res->cell = ocell;
    res->tag = otag;
    g = NULL;
    ocell = otag = NULL;
done:
    strata_geo_release(g);
    strata_free(ocell);
    strata_free(otag);
    strata_free(code);
    strata_free(Pm);
    strata_free(Pout);
    strata_free(newA);
    strata_free(newB);
    strata_free(newT);
    strata_free(ocp);
    strata_free(oca);
    strata_free(ocb);
    strata_free(oct);
    strata_free(osrc);
    strata_free(walk);
    strata_free(rot);
    strata_free(em.keys);
    strata_free(em.vals);
    strata_free(em.e);
    return s;
}

/* ---- splitting by cell ---- */
typedef struct cell_key {
    int32_t iz, ix;
    uint32_t i;
} cell_key;

static int cmp_key(const void *pa, const void *pb) {
    const cell_key *a = pa, *b = pb;
    if (a->iz != b->iz) return a->iz < b->iz ? -1 : 1;
    if (a->ix != b->ix) return a->ix < b->ix ? -1 : 1;
    return a->i < b->i ? -1 : a->i > b->i;
}

static int cmp_u32(const void *pa, const void *pb) {
    uint32_t a = *(const uint32_t *)pa, b = *(const uint32_t *)pb;
    return a < b ? -1 : a > b;
}

/* Copies elements idx[0..n) of attribute a into a new attribute of g. */
static strata_status gather(strata_context *ctx, strata_geo *g, const strata_attr *a, const uint32_t *idx, size_t n) {
    if (a->cls == STRATA_DETAIL) return strata_geo_set_buffer(ctx, g, STRATA_DETAIL, a->name, a->type, a->components, a->data);
    unsigned char *dst = strata_geo_add(ctx, g, a->cls, a->name, a->type, a->components);
    if (!dst) return strata_last_status(ctx);
    size_t es = (size_t)a->components * 4;
    const unsigned char *src = a->data->data;
    for (size_t i = 0; i < n; i++) memcpy(dst + i * es, src + (size_t)idx[i] * es, es);
    return STRATA_OK;
}

static void set_rect(strata_tile *t, const lines *X, const lines *Z) {
    t->min[0] = line_at(X, t->ix);
    t->max[0] = line_at(X, t->ix + 1);
    t->min[1] = line_at(Z, t->iz);
    t->max[1] = line_at(Z, t->iz + 1);
}

void strata_tiles_free(strata_tile *tiles, size_t ntiles) {
    if (!tiles) return;
    for (size_t i = 0; i < ntiles; i++) strata_geo_release(tiles[i].geo);
    strata_free(tiles);
}

/* Checks the options against the geometry's extent and sets up the lines. A
 * float has 24 bits: tiles smaller than about 2^-17 of the coordinates would
 * have lines a few float steps apart (or the same line twice). */
static strata_status setup(strata_context *ctx, const strata_geo *g, const strata_tiles_opts *o, lines *X, lines *Z) {
    if (!(o->size_m > 0) || !isfinite(o->size_m))
        return strata_fail(ctx, STRATA_ERR_INVALID, "tiles: size must be a finite number > 0 (got %g)", o->size_m);
    if (!isfinite(o->origin[0]) || !isfinite(o->origin[1]))
        return strata_fail(ctx, STRATA_ERR_INVALID, "tiles: origin must be finite");
    if (!(o->snap_m >= 0) || !(o->snap_m < o->size_m / 4))
        return strata_fail(ctx, STRATA_ERR_INVALID, "tiles: snap (%g m) must be at least 0 and less than a quarter of the tile size (%g m)",
                           o->snap_m, o->size_m);
    const float *P = strata_geo_P(g);
    double big = fabs(o->origin[0]) > fabs(o->origin[1]) ? fabs(o->origin[0]) : fabs(o->origin[1]);
    for (size_t i = 0; i < g->npoints; i++) {
        for (int c = 0; c < 3; c++)
            if (!isfinite(P[3 * i + c])) return strata_fail(ctx, STRATA_ERR_INVALID, "tiles: point %zu is not finite", i + 1);
        double ax = fabs(P[3 * i]), az = fabs(P[3 * i + 2]);
        if (ax > big) big = ax;
        if (az > big) big = az;
    }
    big += o->size_m;
    if (o->size_m < ldexp(big, -17))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "tiles: size %g m is too small for float coordinates up to %g m (at least %g m: float lines would be a few steps apart)",
                           o->size_m, big, ldexp(big, -17));
    double tol = ldexp(big, -22); /* a few float steps at these coordinates */
    if (o->snap_m > tol) tol = o->snap_m;
    *X = (lines){o->origin[0], o->size_m, tol};
    *Z = (lines){o->origin[1], o->size_m, tol};
    return STRATA_OK;
}

strata_status strata_mesh_tiles(strata_context *ctx, const strata_geo *mesh, const strata_tiles_opts *o,
                                strata_tile **out, size_t *ntiles, strata_tiles_report *report) {
    *out = NULL;
    *ntiles = 0;
    strata_tiles_report rep = {0};
    if (report) *report = rep;
    if (mesh->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "tiles: needs a mesh");
    lines X, Z;
    strata_status s = setup(ctx, mesh, o, &X, &Z);
    if (s) return s;
    rep.snap_m = X.tol;
    if (mesh->nfaces == 0) { if (report) *report = rep; return STRATA_OK; }
    strata_geo *tri = NULL;
    pass_result px = {0}, pz = {0};
    cell_key *keys = NULL;
    uint32_t *stamp = NULL, *map = NULL, *pts = NULL, *faces = NULL, *corners = NULL, *tcp = NULL;
    strata_tile *tiles = NULL;
    size_t nt = 0;
    if ((s = strata_geo_triangulate(ctx, mesh, &tri))) goto done;
    if ((s = cut_pass(ctx, tri, 0, &X, NULL, &px, &rep))) goto done;
    strata_geo_release(tri);
    tri = NULL;
    if ((s = cut_pass(ctx, px.geo, 2, &Z, px.cell, &pz, &rep))) goto done;
    strata_geo_release(px.geo);
    px.geo = NULL;

    const strata_geo *g = pz.geo;
    const size_t nf = g->nfaces, np = g->npoints;
    {
        double bytes = (double)nf * (sizeof *keys + 3 * 4 * 2 + 4 + (double)attr_bytes_per(g, STRATA_VERTEX) * 3 +
                                     (double)attr_bytes_per(g, STRATA_FACE)) +
                       (double)np * (12 + (double)attr_bytes_per(g, STRATA_POINT));
        if ((s = strata_check_memory(ctx, "tiles: the tiles", bytes, "use larger tiles"))) goto done;
    }
    const size_t nf1 = nf ? nf : 1;
    keys = strata_malloc(nf1 * sizeof *keys);
    stamp = strata_calloc(np ? np : 1, sizeof *stamp);
    map = strata_malloc((np ? np : 1) * sizeof *map);
    pts = strata_malloc((np ? np : 1) * sizeof *pts);
    faces = strata_malloc(nf1 * sizeof *faces);
    corners = strata_malloc(nf1 * 3 * sizeof *corners);
    tcp = strata_malloc(nf1 * 3 * sizeof *tcp);
    if (!keys || !stamp || !map || !pts || !faces || !corners || !tcp) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory"); goto done; }
    for (size_t f = 0; f < nf; f++) keys[f] = (cell_key){pz.cell[f], pz.tag[f], (uint32_t)f};
    qsort(keys, nf, sizeof *keys, cmp_key);
    size_t ncells = 0;
    for (size_t f = 0; f < nf; f++)
        if (f == 0 || keys[f].iz != keys[f - 1].iz || keys[f].ix != keys[f - 1].ix) ncells++;
    /* each tile is a geometry of its own (buffers, attribute headers) and, in
     * Lua, a userdata and a table: about 2 KiB before its triangles, which
     * the estimate above does not count; millions of tiny tiles add up */
    if ((s = strata_check_memory(ctx, "tiles: one geometry per tile", (double)ncells * 2048.0,
                                 "use larger tiles"))) goto done;
    tiles = strata_calloc(ncells ? ncells : 1, sizeof *tiles);
    if (!tiles) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory"); goto done; }
    const uint32_t *cp = strata_geo_corners(g);
    for (size_t b = 0; b < nf;) {
        if ((s = strata_check_stop(ctx, "tiles"))) goto done;
        size_t e = b;
        while (e < nf && keys[e].iz == keys[b].iz && keys[e].ix == keys[b].ix) e++;
        size_t tf = e - b, tp = 0;
        uint32_t mark = (uint32_t)nt + 1;
        for (size_t i = 0; i < tf; i++) {
            uint32_t f = keys[b + i].i;
            faces[i] = f;
            for (int j = 0; j < 3; j++) {
                uint32_t p = cp[3 * (size_t)f + (size_t)j];
                corners[3 * i + (size_t)j] = 3 * f + (uint32_t)j;
                if (stamp[p] != mark) { stamp[p] = mark; pts[tp++] = p; }
            }
        }
        qsort(pts, tp, sizeof *pts, cmp_u32); /* the tile keeps the points' order */
        for (size_t i = 0; i < tp; i++) map[pts[i]] = (uint32_t)i;
        for (size_t k = 0; k < 3 * tf; k++) tcp[k] = map[cp[corners[k]]];
        strata_tile *t = &tiles[nt];
        t->ix = keys[b].ix;
        t->iz = keys[b].iz;
        set_rect(t, &X, &Z);
        t->geo = strata_geo_new(STRATA_MESH, tp);
        if (!t->geo) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory"); goto done; }
        nt++;
        if ((s = strata_geo_set_faces(ctx, t->geo, tf, NULL, tcp, 3 * tf))) goto done;
        for (size_t i = 0; i < g->nattrs; i++) {
            const strata_attr *a = &g->attrs[i];
            const uint32_t *idx = a->cls == STRATA_POINT ? pts : a->cls == STRATA_VERTEX ? corners : faces;
            size_t cnt = a->cls == STRATA_POINT ? tp : a->cls == STRATA_VERTEX ? 3 * tf : tf;
            if ((s = gather(ctx, t->geo, a, idx, cnt))) goto done;
        }
        b = e;
    }
    *out = tiles;
    *ntiles = nt;
    tiles = NULL;
    if (report) *report = rep;
done:
    strata_tiles_free(tiles, nt);
    strata_geo_release(tri);
    strata_geo_release(px.geo);
    strata_free(px.cell);
    strata_free(px.tag);
    strata_geo_release(pz.geo);
    strata_free(pz.cell);
    strata_free(pz.tag);
    strata_free(keys);
    strata_free(stamp);
    strata_free(map);
    strata_free(pts);
    strata_free(faces);
    strata_free(corners);
    strata_free(tcp);
    return s;
}

strata_status strata_points_tiles(strata_context *ctx, const strata_geo *points, const strata_tiles_opts *o,
                                  strata_tile **out, size_t *ntiles) {
    *out = NULL;
    *ntiles = 0;
    lines X, Z;
    strata_status s = setup(ctx, points, o, &X, &Z);
    if (s) return s;
    const size_t n = points->npoints;
    if (n == 0) return STRATA_OK;
    if (n > UINT32_MAX) return strata_fail(ctx, STRATA_ERR_LIMIT, "tiles: more than 2^32 points");
    const float *P = strata_geo_P(points);
    if ((s = strata_check_memory(ctx, "tiles", (double)n * (sizeof(cell_key) + 4 + (double)attr_bytes_per(points, STRATA_POINT)), NULL)))
        return s;
    cell_key *keys = strata_malloc(n * sizeof *keys);
    uint32_t *idx = strata_malloc(n * sizeof *idx);
    strata_tile *tiles = NULL;
    size_t nt = 0;
    if (!keys || !idx) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory"); goto done; }
    for (size_t i = 0; i < n; i++)
        keys[i] = (cell_key){(int32_t)cell_of(&Z, P[3 * i + 2]), (int32_t)cell_of(&X, P[3 * i]), (uint32_t)i};
    qsort(keys, n, sizeof *keys, cmp_key);
    size_t ncells = 0;
    for (size_t i = 0; i < n; i++)
        if (i == 0 || keys[i].iz != keys[i - 1].iz || keys[i].ix != keys[i - 1].ix) ncells++;
    tiles = strata_calloc(ncells, sizeof *tiles);
    if (!tiles) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory"); goto done; }
    for (size_t b = 0; b < n;) {
        size_t e = b;
        while (e < n && keys[e].iz == keys[b].iz && keys[e].ix == keys[b].ix) { idx[e - b] = keys[e].i; e++; }
        strata_tile *t = &tiles[nt];
        t->ix = keys[b].ix;
        t->iz = keys[b].iz;
        set_rect(t, &X, &Z);
        t->geo = strata_geo_new(points->kind == STRATA_MESH ? STRATA_POINTS : points->kind, e - b);
        if (!t->geo) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "tiles: out of memory"); goto done; }
        nt++;
        for (size_t i = 0; i < points->nattrs; i++) {
            const strata_attr *a = &points->attrs[i];
            if (a->cls != STRATA_POINT && a->cls != STRATA_DETAIL) continue;
            if ((s = gather(ctx, t->geo, a, idx, e - b))) goto done;
        }
        b = e;
    }
    *out = tiles;
    *ntiles = nt;
    tiles = NULL;
done:
    strata_tiles_free(tiles, nt);
    strata_free(keys);
    strata_free(idx);
    return s;
}
