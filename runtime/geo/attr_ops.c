/* Attribute maths over the mesh's connectivity (see attr_ops.h).
 *
 * Smoothing: Jacobi sweeps of the uniform umbrella Laplacian (Taubin, "A
 * Signal Processing Approach to Fair Surface Design", SIGGRAPH 1995).
 * Curvature: the cotangent Laplace-Beltrami operator and the mixed Voronoi
 * area of Meyer, Desbrun, Schroeder and Barr, "Discrete Differential-Geometry
 * Operators for Triangulated 2-Manifolds" (VisMath 2002, Springer 2003),
 * section 3.3 (eq. 8, the mean curvature normal) and 3.4 (fig. 4, A_mixed).
 *
 * Determinism: every output value is computed by one point from its own
 * neighbours or triangles, visited in a fixed order (neighbours sorted,
 * triangles in face order), so chunking over threads changes nothing. */
#include "geo/attr_ops.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------------------
 * point neighbourhoods: a CSR table of each point's edge neighbours (sorted,
 * each once), and whether the point lies on an open edge (an edge that only
 * one face uses)
 * ------------------------------------------------------------------------- */
typedef struct neighbours {
    uint32_t *start;    /* npoints + 1 */
    uint32_t *point;    /* start[npoints] entries */
    uint8_t *boundary;  /* npoints */
} neighbours;

static void neighbours_free(neighbours *nb) {
    strata_free(nb->start);
    strata_free(nb->point);
    strata_free(nb->boundary);
    memset(nb, 0, sizeof *nb);
}

static int cmp_u32(const void *a, const void *b) {
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

static void sort_u32(uint32_t *v, size_t n) {
    if (n > 24) { qsort(v, n, sizeof *v, cmp_u32); return; }
    for (size_t i = 1; i < n; i++) { /* valences are small: insertion sort */
        uint32_t x = v[i];
        size_t j = i;
        while (j > 0 && v[j - 1] > x) { v[j] = v[j - 1]; j--; }
        v[j] = x;
    }
}

static strata_status neighbours_build(strata_context *ctx, const strata_geo *mesh, const char *who, neighbours *nb) {
    memset(nb, 0, sizeof *nb);
    const size_t n = mesh->npoints, nc = mesh->ncorners;
    /* every side of a face is listed from both ends: 2 entries per corner */
    if (nc > (size_t)UINT32_MAX / 2) return strata_fail(ctx, STRATA_ERR_LIMIT, "%s: more than 2^31 face corners", who);
    strata_status s = strata_check_memory(ctx, who, (double)(n + 1) * 5 + (double)nc * 8, NULL);
    if (s) return s;
    nb->start = strata_calloc(n + 1, sizeof *nb->start);
    nb->point = strata_malloc((nc ? 2 * nc : 1) * sizeof *nb->point);
    nb->boundary = strata_calloc(n ? n : 1, 1);
    uint32_t *fill = strata_calloc(n ? n : 1, sizeof *fill);
    if (!nb->start || !nb->point || !nb->boundary || !fill) {
        strata_free(fill);
        neighbours_free(nb);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for the point neighbours", who);
    }
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    for (size_t f = 0; f < mesh->nfaces; f++)
        for (uint32_t k = fs[f], e = fs[f + 1]; k < e; k++) {
            uint32_t a = cp[k], b = cp[k + 1 < e ? k + 1 : fs[f]];
            if (a == b) continue; /* a repeated corner is no edge */
            nb->start[a + 1]++;
            nb->start[b + 1]++;
        }
    for (size_t i = 0; i < n; i++) nb->start[i + 1] += nb->start[i];
    for (size_t f = 0; f < mesh->nfaces; f++)
        for (uint32_t k = fs[f], e = fs[f + 1]; k < e; k++) {
            uint32_t a = cp[k], b = cp[k + 1 < e ? k + 1 : fs[f]];
            if (a == b) continue;
            nb->point[nb->start[a] + fill[a]++] = b;
            nb->point[nb->start[b] + fill[b]++] = a;
        }
    strata_free(fill);
    /* sort each list, keep each neighbour once, and flag open edges: an edge
     * two faces share appears twice in both lists, an open one once */
    uint32_t w = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t b = nb->start[i], e = nb->start[i + 1];
        sort_u32(nb->point + b, e - b);
        nb->start[i] = w;
        for (uint32_t k = b; k < e;) {
            uint32_t j = nb->point[k], m = k;
            while (m < e && nb->point[m] == j) m++;
            if (m - k == 1) nb->boundary[i] = 1;
            nb->point[w++] = j; /* w <= k: compacting in place is safe */
            k = m;
        }
    }
    nb->start[n] = w;
    return STRATA_OK;
}

/* ---------------------------------------------------------------------------
 * smoothing
 * ------------------------------------------------------------------------- */
typedef struct smooth_job {
    const neighbours *nb;
    const float *src;
    float *dst;
    int comps;
    double strength;
} smooth_job;

static strata_status smooth_range(void *user, size_t begin, size_t end) {
    const smooth_job *j = user;
    const int c = j->comps;
    for (size_t i = begin; i < end; i++) {
        uint32_t b = j->nb->start[i], e = j->nb->start[i + 1];
        const float *v = j->src + i * (size_t)c;
        float *d = j->dst + i * (size_t)c;
        if (b == e) { memcpy(d, v, (size_t)c * sizeof *d); continue; }
        double sum[4] = {0, 0, 0, 0};
        for (uint32_t k = b; k < e; k++) {
            const float *u = j->src + (size_t)j->nb->point[k] * (size_t)c;
            for (int q = 0; q < c; q++) sum[q] += u[q];
        }
        const double inv = 1.0 / (double)(e - b);
        for (int q = 0; q < c; q++) d[q] = (float)(v[q] + j->strength * (sum[q] * inv - v[q]));
    }
    return STRATA_OK;
}

/* The sweeps over a built table; out may be in. */
static strata_status smooth_with(strata_context *ctx, const neighbours *nb, size_t n, const float *in, int comps,
                                 int iterations, double strength, const char *who, float *out) {
    const size_t count = n * (size_t)comps;
    if (iterations <= 0 || n == 0) {
        if (out != in && count) memmove(out, in, count * sizeof *out);
        return STRATA_OK;
    }
    strata_status s = strata_check_memory(ctx, who, (double)count * sizeof(float), NULL);
    if (s) return s;
    float *tmp = strata_malloc(count * sizeof *tmp);
    if (!tmp) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for the smoothing buffer", who);
    memcpy(tmp, in, count * sizeof *tmp); /* from here on `in` is not read: out may alias it */
    /* ping-pong tmp -> out -> tmp ...: an odd count ends in out */
    float *a = tmp, *b = out;
    for (int it = 0; it < iterations; it++) {
        smooth_job j = {nb, a, b, comps, strength};
        s = strata_parallel_for(ctx, n, 4096, smooth_range, &j);
        if (s) {
            if (s == STRATA_ERR_INTERRUPTED) s = strata_check_stop(ctx, who);
            else s = strata_fail(ctx, s, "%s: smoothing failed", who);
            break;
        }
        float *t = a; a = b; b = t;
    }
    if (!s && a != out) memcpy(out, a, count * sizeof *out);
    strata_free(tmp);
    return s;
}

static strata_status check_mesh(strata_context *ctx, const strata_geo *mesh, const char *who) {
    if (!mesh || mesh->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: needs a mesh", who);
    return STRATA_OK;
}

strata_status strata_smooth_point_values(strata_context *ctx, const strata_geo *mesh, const float *in,
                                         int components, const strata_smooth_opts *o, float *out) {
    const char *who = "mesh:smooth_attr";
    strata_status s = check_mesh(ctx, mesh, who);
    if (s) return s;
    if (components < 1 || components > 4)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: values need 1 to 4 components, got %d", who, components);
    if (o->iterations < 0 || !(o->strength >= 0 && o->strength <= 1))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: iterations >= 0 and strength in [0, 1]", who);
    if (o->iterations == 0 || mesh->nfaces == 0)
        return smooth_with(ctx, NULL, mesh->npoints, in, components, 0, 0, who, out);
    neighbours nb;
    if ((s = neighbours_build(ctx, mesh, who, &nb))) return s;
    s = smooth_with(ctx, &nb, mesh->npoints, in, components, o->iterations, o->strength, who, out);
    neighbours_free(&nb);
    return s;
}

/* ---------------------------------------------------------------------------
 * curvature
 * ------------------------------------------------------------------------- */

/* |cot| above this is an angle under 1 degree (or over 179): clamped, so a
 * sliver's near-infinite weight cannot swamp its neighbours (a common
 * safeguard for the cotangent Laplacian; it changes nothing on any triangle
 * with all angles in [1, 179] degrees, so linear precision holds there). */
#define COT_CLAMP 57.28996163075943
/* A triangle whose doubled area is below this times its longest edge squared
 * (sine of its largest-edge angle below 1e-12) is degenerate: skipped. */
#define DEGENERATE 1e-12

typedef struct curv_job {
    const float *P, *N;
    const uint32_t *tri;          /* 3 per triangle */
    const uint32_t *inc_start;    /* point -> incident triangles (CSR) */
    const uint32_t *inc;
    const uint8_t *boundary;
    float *out;
} curv_job;

static double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

static strata_status curv_range(void *user, size_t begin, size_t end) {
    const curv_job *j = user;
    for (size_t i = begin; i < end; i++) {
        const double xi[3] = {j->P[3 * i], j->P[3 * i + 1], j->P[3 * i + 2]};
        double K[3] = {0, 0, 0}, area = 0;
        for (uint32_t q = j->inc_start[i]; q < j->inc_start[i + 1]; q++) {
            const uint32_t *t = j->tri + 3 * (size_t)j->inc[q];
            /* rotate the triangle so that i comes first: (i, a, b) keeps its winding */
            uint32_t a, b;
            if (t[0] == i) { a = t[1]; b = t[2]; }
            else if (t[1] == i) { a = t[2]; b = t[0]; }
            else { a = t[0]; b = t[1]; }
            if (a == i || b == i || a == b) continue; /* repeated corners: no area */
            double u[3], v[3], w[3]; /* u = xa - xi, v = xb - xi, w = xb - xa */
            for (int k = 0; k < 3; k++) {
                u[k] = j->P[3 * (size_t)a + k] - xi[k];
                v[k] = j->P[3 * (size_t)b + k] - xi[k];
                w[k] = v[k] - u[k];
            }
            double cr[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
            double twice_area = sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
            double uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2], vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            double ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
            double longest = uu > vv ? (uu > ww ? uu : ww) : (vv > ww ? vv : ww);
            if (!(twice_area > DEGENERATE * longest)) continue;
            /* the dot products at the three corners; cot = dot / |cross| */
            double dot_i = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
            double dot_a = -(u[0] * w[0] + u[1] * w[1] + u[2] * w[2]); /* (xi - xa) . (xb - xa) */
            double dot_b = v[0] * w[0] + v[1] * w[1] + v[2] * w[2];    /* (xi - xb) . (xa - xb) */
            double cot_a = dot_a / twice_area, cot_b = dot_b / twice_area;
            /* Meyer et al. eq. 8: edge (i, a) is weighted by the cotangent of
             * the angle opposite it (at b), edge (i, b) by the one at a */
            double wa = clampd(cot_b, -COT_CLAMP, COT_CLAMP), wb = clampd(cot_a, -COT_CLAMP, COT_CLAMP);
            for (int k = 0; k < 3; k++) K[k] -= wa * u[k] + wb * v[k]; /* sum w (xi - xj) */
            /* A_mixed (fig. 4): the Voronoi area of a non-obtuse triangle,
             * else half its area when the angle at i is obtuse, a quarter
             * when another one is */
            if (dot_i >= 0 && dot_a >= 0 && dot_b >= 0) area += (uu * cot_b + vv * cot_a) / 8.0;
            else if (dot_i < 0) area += twice_area / 4.0;
            else area += twice_area / 8.0;
        }
        double H = 0;
        if (area > 0) {
            for (int k = 0; k < 3; k++) K[k] /= 2.0 * area;
            const float *nf = j->N + 3 * i;
            double n[3] = {nf[0], nf[1], nf[2]}, nl = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (nl > 0) {
                double kn = (K[0] * n[0] + K[1] * n[1] + K[2] * n[2]) / nl;
                if (j->boundary[i]) H = 0.5 * kn; /* one-sided: the normal part only */
                else {
                    double kl = sqrt(K[0] * K[0] + K[1] * K[1] + K[2] * K[2]);
                    H = kn > 0 ? 0.5 * kl : (kn < 0 ? -0.5 * kl : 0.0);
                }
            }
        }
        j->out[i] = isfinite(H) && fabs(H) < 3e38 ? (float)H : 0.0f;
    }
    return STRATA_OK;
}

strata_status strata_mean_curvature(strata_context *ctx, const strata_geo *mesh, int smooth_iterations,
                                    float *out, strata_curvature_report *rep) {
    const char *who = "mesh:curvature";
    if (rep) memset(rep, 0, sizeof *rep);
    strata_status s = check_mesh(ctx, mesh, who);
    if (s) return s;
    if (smooth_iterations < 0) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: smooth must be >= 0", who);
    const size_t n = mesh->npoints;
    if (n == 0) return STRATA_OK;
    if (mesh->nfaces == 0) { memset(out, 0, n * sizeof *out); return STRATA_OK; }

    strata_geo *tris = NULL, *with_normals = NULL;
    neighbours nb = {0};
    uint32_t *inc_start = NULL, *inc = NULL, *fill = NULL;
    const strata_geo *t = mesh;
    if (!strata_geo_all_triangles(mesh)) {
        if ((s = strata_geo_triangulate(ctx, mesh, &tris))) return s;
        t = tris;
    }
    const float *N = NULL;
    /* the triangulated copy keeps the mesh's own N when it has one */
    if ((s = strata_geo_point_normals(ctx, t, &with_normals, &N))) goto done;
    /* neighbours of the mesh as given: open edges for the boundary, and the
     * polygons' sides (not the fan's diagonals) for the smoothing */
    if ((s = neighbours_build(ctx, mesh, who, &nb))) goto done;

    const size_t ntris = t->nfaces;
    const uint32_t *tri = strata_geo_corners(t);
    if ((s = strata_check_memory(ctx, who, (double)(n + 1) * 8 + (double)ntris * 12, NULL))) goto done;
    inc_start = strata_calloc(n + 1, sizeof *inc_start);
    inc = strata_malloc((ntris ? 3 * ntris : 1) * sizeof *inc);
    fill = strata_calloc(n, sizeof *fill);
    if (!inc_start || !inc || !fill) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", who); goto done; }
    for (size_t c = 0; c < 3 * ntris; c++) inc_start[tri[c] + 1]++;
    for (size_t i = 0; i < n; i++) inc_start[i + 1] += inc_start[i];
    for (size_t f = 0; f < ntris; f++) /* in face order: each point visits its triangles in a fixed order */
        for (int k = 0; k < 3; k++) {
            uint32_t p = tri[3 * f + (size_t)k];
            if (k > 0 && tri[3 * f + (size_t)k - 1] == p) continue;
            if (k == 2 && tri[3 * f] == p) continue; /* a point twice in one triangle: once */
            inc[inc_start[p] + fill[p]++] = (uint32_t)f;
        }
    /* (the skipped duplicates leave the tail of a point's slot unused: shrink the ranges) */
    {
        uint32_t w = 0;
        for (size_t i = 0; i < n; i++) {
            uint32_t b = inc_start[i];
            inc_start[i] = w;
            for (uint32_t k = 0; k < fill[i]; k++) inc[w++] = inc[b + k];
        }
        inc_start[n] = w;
    }
    curv_job j = {strata_geo_P(t), N, tri, inc_start, inc, nb.boundary, out};
    s = strata_parallel_for(ctx, n, 2048, curv_range, &j);
    if (s) {
        s = s == STRATA_ERR_INTERRUPTED ? strata_check_stop(ctx, who) : strata_fail(ctx, s, "%s: failed", who);
        goto done;
    }
    if (smooth_iterations > 0 && (s = smooth_with(ctx, &nb, n, out, 1, smooth_iterations, 0.5, who, out))) goto done;
    if (rep) {
        double lo = out[0], hi = out[0], sum = 0;
        for (size_t i = 0; i < n; i++) {
            lo = out[i] < lo ? out[i] : lo;
            hi = out[i] > hi ? out[i] : hi;
            sum += out[i];
        }
        for (size_t i = 0; i < n; i++) rep->boundary_points += nb.boundary[i];
        rep->min = lo;
        rep->max = hi;
        rep->mean = sum / (double)n;
    }
done:
    strata_free(inc_start);
    strata_free(inc);
    strata_free(fill);
    neighbours_free(&nb);
    strata_geo_release(with_normals);
    strata_geo_release(tris);
    return s;
}

/* ---------------------------------------------------------------------------
 * slope and height
 * ------------------------------------------------------------------------- */
strata_status strata_slope_deg(strata_context *ctx, const strata_geo *mesh, float *out) {
    const char *who = "mesh:slope";
    strata_status s = check_mesh(ctx, mesh, who);
    if (s) return s;
    strata_geo *tmp = NULL;
    const float *N;
    if ((s = strata_geo_point_normals(ctx, mesh, &tmp, &N))) return s;
    for (size_t i = 0; i < mesh->npoints; i++) {
        const float *n = N + 3 * i;
        double l = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
        out[i] = l > 0 && isfinite(l) ? (float)(acos(clampd(n[1] / l, -1, 1)) * (180.0 / 3.14159265358979323846)) : 0.0f;
    }
    strata_geo_release(tmp);
    return STRATA_OK;
}

strata_status strata_height01(strata_context *ctx, const strata_geo *mesh, double min_y, double max_y, float *out) {
    if (!isfinite(min_y) || !isfinite(max_y) || max_y < min_y)
        return strata_fail(ctx, STRATA_ERR_INVALID, "mesh:height: max (%g) must be at least min (%g)", max_y, min_y);
    const float *P = strata_geo_P(mesh);
    const double range = max_y - min_y;
    for (size_t i = 0; i < mesh->npoints; i++)
        out[i] = range > 0 ? (float)clampd((P[3 * i + 1] - min_y) / range, 0, 1) : 0.0f;
    return STRATA_OK;
}
