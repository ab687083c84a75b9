/* Fast generalised winding numbers: see winding.h for the method and sources. */
#include "geo/winding.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define LEAF_SIZE 8
#define BETA 2.0            /* Barill et al. 2018: beta = 2 with the order-2 term */
#define MAX_DEPTH 64
#define FOUR_PI 12.566370614359172954 /* 4 pi: the solid angle of a full turn */

typedef struct wnode {
    double c[3];      /* area-weighted centroid: the expansion point */
    double n[3];      /* sum of area vectors (half cross products): the dipole */
    double t[9];      /* order-2 moment: t[3k + j] = sum of (centroid - c)_k * area vector_j */
    double r;         /* radius around c that holds every vertex of the cluster */
    uint32_t first, count;  /* triangles [first, first + count) of tri[] when a leaf */
    uint32_t left, right;   /* children; left == 0 for a leaf (node 0 is the root) */
} wnode;

struct strata_winding {
    wnode *nodes;
    size_t nnodes;
    double *tri;      /* 9 doubles per triangle, in hierarchy order */
    size_t ntris;
};

typedef struct sort_item {
    double key[3];    /* centroid */
    uint32_t index;
} sort_item;

/* qsort is not stable; ties are broken by the triangle index so the order, and
 * so the hierarchy, is the same on every platform and run. One comparator per
 * axis: no shared state, so builds on several threads cannot interfere. */
static inline int cmp_on(const sort_item *a, const sort_item *b, int axis) {
    double x = a->key[axis], y = b->key[axis];
    if (x < y) return -1;
    if (x > y) return 1;
    return a->index < b->index ? -1 : (a->index > b->index);
}
static int cmp_x(const void *a, const void *b) { return cmp_on(a, b, 0); }
static int cmp_y(const void *a, const void *b) { return cmp_on(a, b, 1); }
static int cmp_z(const void *a, const void *b) { return cmp_on(a, b, 2); }

static inline void area_vector(const double *p, double x[3]) {
    double e1[3] = {p[3] - p[0], p[4] - p[1], p[5] - p[2]};
    double e2[3] = {p[6] - p[0], p[7] - p[1], p[8] - p[2]};
    x[0] = 0.5 * (e1[1] * e2[2] - e1[2] * e2[1]);
    x[1] = 0.5 * (e1[2] * e2[0] - e1[0] * e2[2]);
    x[2] = 0.5 * (e1[0] * e2[1] - e1[1] * e2[0]);
}

static void fill_node(wnode *nd, const double *tri, uint32_t first, uint32_t count) {
    double area = 0, c[3] = {0, 0, 0}, mean[3] = {0, 0, 0};
    memset(nd->n, 0, sizeof nd->n);
    for (uint32_t t = first; t < first + count; t++) {
        const double *p = tri + 9 * (size_t)t;
        double x[3];
        area_vector(p, x);
        double a = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        for (int k = 0; k < 3; k++) {
            double g = (p[k] + p[3 + k] + p[6 + k]) / 3.0;
            nd->n[k] += x[k];
            c[k] += a * g;
            mean[k] += g;
        }
        area += a;
    }
    for (int k = 0; k < 3; k++) nd->c[k] = area > 0 ? c[k] / area : mean[k] / count;
    /* the triangle's centroid stands for its points in the first moment:
     * exact, since the integral of (p - c) over a triangle is area * (centroid - c) */
    memset(nd->t, 0, sizeof nd->t);
    for (uint32_t t = first; t < first + count; t++) {
        const double *p = tri + 9 * (size_t)t;
        double x[3];
        area_vector(p, x);
        for (int k = 0; k < 3; k++) {
            double g = (p[k] + p[3 + k] + p[6 + k]) / 3.0 - nd->c[k];
            for (int j = 0; j < 3; j++) nd->t[3 * k + j] += g * x[j];
        }
    }
    double r2 = 0;
    for (uint32_t t = first; t < first + count; t++)
        for (int v = 0; v < 3; v++) {
            const double *p = tri + 9 * (size_t)t + 3 * v;
            double d[3] = {p[0] - nd->c[0], p[1] - nd->c[1], p[2] - nd->c[2]};
            double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if (dd > r2) r2 = dd;
        }
    nd->r = sqrt(r2);
    nd->first = first;
    nd->count = count;
    nd->left = nd->right = 0;
}

strata_status strata_winding_build(strata_context *ctx, const float *P, size_t npoints, const uint32_t *tris,
                                   size_t ntris, strata_winding **out) {
    *out = NULL;
    if (ntris == 0) return strata_fail(ctx, STRATA_ERR_INVALID, "winding: the mesh has no triangles");
    if (ntris > UINT32_MAX / 4) return strata_fail(ctx, STRATA_ERR_LIMIT, "winding: %zu triangles is too many", ntris);
    strata_winding *w = strata_calloc(1, sizeof *w);
    sort_item *items = strata_malloc(ntris * sizeof *items);
    double *tri = strata_malloc(ntris * 9 * sizeof *tri);
    /* a binary tree with leaves of >= LEAF_SIZE / 2 triangles has < 2 ntris / (LEAF_SIZE / 2) nodes */
    size_t cap = 2 * (ntris / (LEAF_SIZE / 2) + 1);
    wnode *nodes = strata_malloc(cap * sizeof *nodes);
    if (!w || !items || !tri || !nodes) {
        strata_free(w); strata_free(items); strata_free(tri); strata_free(nodes);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "winding: out of memory for %zu triangles", ntris);
    }
    for (size_t t = 0; t < ntris; t++) {
        for (int v = 0; v < 3; v++)
            if (tris[3 * t + v] >= npoints) {
                strata_free(w); strata_free(items); strata_free(tri); strata_free(nodes);
                return strata_fail(ctx, STRATA_ERR_INVALID, "winding: triangle %zu names point %u of %zu", t + 1,
                                   tris[3 * t + v] + 1, npoints);
            }
        for (int k = 0; k < 3; k++) {
            const float *a = P + 3 * (size_t)tris[3 * t], *b = P + 3 * (size_t)tris[3 * t + 1],
                        *c = P + 3 * (size_t)tris[3 * t + 2];
            items[t].key[k] = ((double)a[k] + b[k] + c[k]) / 3.0;
        }
        items[t].index = (uint32_t)t;
    }

    /* Top-down median split on the longest axis of the centroids' bounds. The
     * triangles of a node stay contiguous in items[], so a node is a range. */
    struct { uint32_t node, first, count; } stack[MAX_DEPTH * 2];
    size_t sp = 0, nn = 1;
    stack[sp].node = 0; stack[sp].first = 0; stack[sp].count = (uint32_t)ntris; sp++;
    /* the coordinates are copied in the final order after the split, so the
     * nodes' sums are computed from a temporary order-independent pass below.
     * Every node sorts its range; the stop flag is polled every 64K triangles
     * sorted (a level of the hierarchy over a million triangles is ~20 polls). */
    size_t work = 0;
    while (sp > 0) {
        sp--;
        uint32_t node = stack[sp].node, first = stack[sp].first, count = stack[sp].count;
        work += count;
        if (work >= (1u << 16)) {
            work = 0;
            strata_status st = strata_check_stop(ctx, "winding");
            if (st) {
                strata_free(w); strata_free(items); strata_free(tri); strata_free(nodes);
                return st;
            }
        }
        nodes[node].first = first;
        nodes[node].count = count;
        nodes[node].left = nodes[node].right = 0;
        if (count <= LEAF_SIZE || sp + 2 > sizeof stack / sizeof stack[0]) continue;
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (uint32_t i = first; i < first + count; i++)
            for (int k = 0; k < 3; k++) {
                if (items[i].key[k] < lo[k]) lo[k] = items[i].key[k];
                if (items[i].key[k] > hi[k]) hi[k] = items[i].key[k];
            }
        int axis = 0;
        for (int k = 1; k < 3; k++)
            if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
        qsort(items + first, count, sizeof *items, axis == 0 ? cmp_x : axis == 1 ? cmp_y : cmp_z);
        uint32_t half = count / 2;
        uint32_t l = (uint32_t)nn++, r = (uint32_t)nn++;
        nodes[node].left = l;
        nodes[node].right = r;
        stack[sp].node = l; stack[sp].first = first; stack[sp].count = half; sp++;
        stack[sp].node = r; stack[sp].first = first + half; stack[sp].count = count - half; sp++;
    }
    for (size_t i = 0; i < ntris; i++) {
        const uint32_t *t = tris + 3 * (size_t)items[i].index;
        for (int v = 0; v < 3; v++)
            for (int k = 0; k < 3; k++) tri[9 * i + 3 * v + k] = P[3 * (size_t)t[v] + k];
    }
    for (size_t i = 0; i < nn; i++) {
        uint32_t l = nodes[i].left, r = nodes[i].right;
        work += nodes[i].count;
        if (work >= (1u << 18)) {
            work = 0;
            strata_status st = strata_check_stop(ctx, "winding");
            if (st) {
                strata_free(w); strata_free(items); strata_free(tri); strata_free(nodes);
                return st;
            }
        }
        fill_node(&nodes[i], tri, nodes[i].first, nodes[i].count);
        nodes[i].left = l;
        nodes[i].right = r;
    }
    strata_free(items);
    w->nodes = nodes;
    w->nnodes = nn;
    w->tri = tri;
    w->ntris = ntris;
    *out = w;
    return STRATA_OK;
}

void strata_winding_free(strata_winding *w) {
    if (!w) return;
    strata_free(w->nodes);
    strata_free(w->tri);
    strata_free(w);
}

/* Solid angle of a triangle seen from q (Van Oosterom and Strackee, "The
 * Solid Angle of a Plane Triangle", IEEE Trans. Biomed. Eng. 30(2), 1983). */
static inline double solid_angle(const double *p, const double q[3]) {
    double a[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
    double b[3] = {p[3] - q[0], p[4] - q[1], p[5] - q[2]};
    double c[3] = {p[6] - q[0], p[7] - q[1], p[8] - q[2]};
    double la = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    double lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    double lc = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                 a[2] * (b[0] * c[1] - b[1] * c[0]);
    double ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    double ac = a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
    double bc = b[0] * c[0] + b[1] * c[1] + b[2] * c[2];
    double den = la * lb * lc + ab * lc + ac * lb + bc * la;
    return 2.0 * atan2(det, den);
}

double strata_winding_exact(const strata_winding *w, const double q[3]) {
    double s = 0;
    for (size_t t = 0; t < w->ntris; t++) s += solid_angle(w->tri + 9 * t, q);
    return s / (FOUR_PI);
}

double strata_winding_at(const strata_winding *w, const double q[3]) {
    uint32_t stack[MAX_DEPTH * 2 + 2];
    size_t sp = 0;
    double sum = 0;  /* in units of solid angle (4 pi per full turn) */
    stack[sp++] = 0;
    while (sp > 0) {
        const wnode *nd = &w->nodes[stack[--sp]];
        double d[3] = {nd->c[0] - q[0], nd->c[1] - q[1], nd->c[2] - q[2]};
        double dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if (dist2 > BETA * BETA * nd->r * nd->r) {
            /* far field: the cluster acts as a dipole of moment n at c,
             * solid angle (c - q) . n / |c - q|^3 (Barill et al. eq. 9, order 1) */
            double dist = sqrt(dist2), inv3 = 1.0 / (dist2 * dist), inv5 = inv3 / dist2;
            sum += (d[0] * nd->n[0] + d[1] * nd->n[1] + d[2] * nd->n[2]) * inv3;
            /* order 2: the Jacobian of (p - q) / |p - q|^3 at p = c,
             * J = I / |d|^3 - 3 d d^T / |d|^5 (d = c - q), against the first
             * moment: sum over j, k of J[j][k] * t[k][j] */
            double o2 = 0;
            for (int j = 0; j < 3; j++)
                for (int k = 0; k < 3; k++)
                    o2 += ((j == k ? inv3 : 0.0) - 3.0 * d[j] * d[k] * inv5) * nd->t[3 * k + j];
            sum += o2;
        } else if (nd->left == 0) {
            for (uint32_t t = nd->first; t < nd->first + nd->count; t++) sum += solid_angle(w->tri + 9 * (size_t)t, q);
        } else {
            stack[sp++] = nd->right;
            stack[sp++] = nd->left;
        }
    }
    return sum / (FOUR_PI);
}
