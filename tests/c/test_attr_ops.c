/* Attribute maths over the mesh (runtime/geo/attr_ops.h): smoothing keeps a
 * constant and a linear field inside a regular grid, stays within the input's
 * range, leaves isolated points alone and may run in place; the curvature of
 * a UV sphere is +1/r (-1/r with the normals flipped); both give the same
 * bits for 1 and 4 threads; bad input, out of memory and stop requests. */
#include "testutil.h"
#include "geo/attr_ops.h"
#include <stdlib.h>
#include <string.h>

/* A triangulated grid of (cells + 1)^2 points over [0, 1]^2 in XZ, plus one
 * point that no face uses (the last). */
static strata_geo *grid_plus_isolated(strata_context *ctx, int cells) {
    strata_grid_opts o = {{1, 1}, {cells, cells}, {0.5f, 0, 0.5f}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &o, &g));
    if (!g) return NULL;
    size_t n = g->npoints;
    float *P = malloc((n + 1) * 12);
    memcpy(P, strata_geo_P(g), n * 12);
    P[3 * n] = 5; P[3 * n + 1] = 5; P[3 * n + 2] = 5;
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    size_t nt = 0;
    uint32_t *T = malloc(g->ncorners * 2 * sizeof *T);
    for (size_t f = 0; f < g->nfaces; f++) /* fan: the grid may be quads or triangles */
        for (uint32_t k = fs[f] + 1; k + 1 < fs[f + 1]; k++) {
            T[3 * nt] = cp[fs[f]]; T[3 * nt + 1] = cp[k]; T[3 * nt + 2] = cp[k + 1];
            nt++;
        }
    strata_geo *out = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, n + 1, T, nt, &out));
    strata_geo_release(g);
    free(P);
    free(T);
    return out;
}

static void test_smooth(strata_context *ctx) {
    const int cells = 20;
    strata_geo *g = grid_plus_isolated(ctx, cells);
    if (!g) return;
    const size_t n = g->npoints;
    const float *P = strata_geo_P(g);
    float *v = malloc(n * 2 * sizeof *v), *out = malloc(n * 2 * sizeof *out);
    /* component 1: 3 everywhere; component 2: the linear field 2x - z + 1 */
    for (size_t i = 0; i < n; i++) { v[2 * i] = 3; v[2 * i + 1] = 2 * P[3 * i] - P[3 * i + 2] + 1; }
    strata_smooth_opts o = {25, 0.5f};
    CHECK_OK(ctx, strata_smooth_point_values(ctx, g, v, 2, &o, out));
    int constant = 1, linear = 1;
    double lo = 1e30, hi = -1e30;
    for (size_t i = 0; i + 1 < n; i++) {
        constant &= out[2 * i] == 3.0f;
        lo = out[2 * i + 1] < lo ? out[2 * i + 1] : lo;
        hi = out[2 * i + 1] > hi ? out[2 * i + 1] : hi;
    }
    CHECK(constant);
    CHECK(lo >= -1e-5 && hi <= 3 + 1e-5); /* the field's range on the grid is [0, 3]: smoothing stays inside */
    CHECK(out[2 * (n - 1) + 1] == v[2 * (n - 1) + 1]); /* the isolated point keeps its value */
    CHECK(out[2 * (n - 1)] == 3.0f);

    /* one sweep: a regular grid's interior neighbourhoods are symmetric, so
     * the mean of a linear field's neighbours is the centre's value */
    o.iterations = 1;
    CHECK_OK(ctx, strata_smooth_point_values(ctx, g, v, 2, &o, out));
    size_t interior = 0, mid = 0;
    double best = 1e30;
    for (size_t i = 0; i + 1 < n; i++) {
        double x = P[3 * i], z = P[3 * i + 2];
        if (x > 1e-4 && x < 1 - 1e-4 && z > 1e-4 && z < 1 - 1e-4) {
            interior++;
            if (fabsf(out[2 * i + 1] - v[2 * i + 1]) > 1e-5f) linear = 0;
        }
        double d = (x - 0.5) * (x - 0.5) + (z - 0.5) * (z - 0.5);
        if (d < best) { best = d; mid = i; }
    }
    CHECK(interior == (size_t)(cells - 1) * (cells - 1));
    CHECK(linear);

    /* a spike: spreads to its neighbours only, and in place gives the same */
    float *s = calloc(n, sizeof *s), *t = malloc(n * sizeof *t);
    s[mid] = 1;
    o.iterations = 1;
    CHECK_OK(ctx, strata_smooth_point_values(ctx, g, s, 1, &o, t));
    CHECK_NEAR(t[mid], 0.5, 1e-6);
    int changed = 0;
    for (size_t i = 0; i < n; i++) changed += t[i] != 0;
    CHECK(changed >= 5 && changed <= 9); /* the point and its 4..8 edge neighbours */
    CHECK_OK(ctx, strata_smooth_point_values(ctx, g, s, 1, &o, s));
    CHECK(memcmp(s, t, n * sizeof *s) == 0);
    o.iterations = 0;
    CHECK_OK(ctx, strata_smooth_point_values(ctx, g, v, 2, &o, out));
    CHECK(memcmp(v, out, n * 2 * sizeof *v) == 0);

    /* bad input */
    o.iterations = 1;
    CHECK(strata_smooth_point_values(ctx, g, v, 5, &o, out) == STRATA_ERR_INVALID);
    o.strength = 2;
    CHECK(strata_smooth_point_values(ctx, g, v, 1, &o, out) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "mesh:smooth_attr") != NULL);
    strata_geo *pts = strata_geo_new(STRATA_POINTS, 3);
    o.strength = 0.5f;
    CHECK(strata_smooth_point_values(ctx, pts, v, 1, &o, out) == STRATA_ERR_INVALID);
    float h[3];
    CHECK(strata_mean_curvature(ctx, pts, 0, h, NULL) == STRATA_ERR_INVALID);
    strata_geo_release(pts);
    free(s); free(t); free(v); free(out);
    strata_geo_release(g);
}

static void test_sphere(strata_context *ctx) {
    const double c[3] = {1, -2, 3}, r = 3;
    strata_geo *g = test_uv_sphere(ctx, c, r, 48, 96, 0);
    if (!g) return;
    const size_t n = g->npoints;
    float *H = malloc(n * sizeof *H);
    strata_curvature_report rep;
    CHECK_OK(ctx, strata_mean_curvature(ctx, g, 0, H, &rep));
    CHECK_NEAR(rep.mean, 1 / r, 0.01 / r);
    size_t close = 0;
    for (size_t i = 0; i < n; i++) close += fabs(H[i] - 1 / r) < 0.05 / r;
    CHECK(close >= n - 2); /* the poles' fans may stray */
    CHECK(rep.boundary_points == 0);
    /* flipped normals: the same magnitude, negative */
    strata_geo *f = strata_geo_clone(g);
    CHECK_OK(ctx, strata_geo_compute_normals(ctx, f));
    float *N = strata_geo_write(f, STRATA_POINT, "N");
    for (size_t i = 0; i < 3 * n; i++) N[i] = -N[i];
    float *Hf = malloc(n * sizeof *Hf);
    CHECK_OK(ctx, strata_mean_curvature(ctx, f, 0, Hf, &rep));
    int mirrored = 1;
    for (size_t i = 0; i < n; i++) mirrored &= fabsf(Hf[i] + H[i]) < 1e-6f;
    CHECK(mirrored);
    CHECK_NEAR(rep.mean, -1 / r, 0.01 / r);
    /* slope: 0 at the north pole, 180 at the south, 90 on the equator */
    float *sl = malloc(n * sizeof *sl);
    CHECK_OK(ctx, strata_slope_deg(ctx, g, sl));
    CHECK_NEAR(sl[0], 0, 1e-3);
    CHECK_NEAR(sl[n - 1], 180, 1e-3);
    CHECK_NEAR(sl[1 + 23 * 96], 90, 1e-3); /* ring 24 of 48 is the equator */
    /* height over the bounds: 1 at the top, 0 at the bottom */
    CHECK_OK(ctx, strata_height01(ctx, g, c[1] - r, c[1] + r, sl));
    CHECK_NEAR(sl[0], 1, 1e-5);
    CHECK_NEAR(sl[n - 1], 0, 1e-5);
    CHECK(strata_height01(ctx, g, 1, 0, sl) == STRATA_ERR_INVALID);
    free(sl); free(Hf); free(H);
    strata_geo_release(f);
    strata_geo_release(g);
}

/* 1 and 4 threads: the same bits (more points than a few chunks) */
static void test_threads(strata_context *ctx) {
    const double c[3] = {0, 0, 0};
    strata_geo *g = test_uv_sphere(ctx, c, 2, 120, 240, 0.05);
    if (!g) return;
    const size_t n = g->npoints;
    float *a[2], *b[2];
    const int threads[2] = {1, 4};
    for (int t = 0; t < 2; t++) {
        CHECK_OK(ctx, strata_context_set_threads(ctx, threads[t]));
        a[t] = malloc(n * sizeof(float));
        b[t] = malloc(n * 3 * sizeof(float));
        CHECK_OK(ctx, strata_mean_curvature(ctx, g, 3, a[t], NULL));
        strata_smooth_opts o = {7, 0.7f};
        CHECK_OK(ctx, strata_smooth_point_values(ctx, g, strata_geo_P(g), 3, &o, b[t]));
    }
    CHECK(memcmp(a[0], a[1], n * sizeof(float)) == 0);
    CHECK(memcmp(b[0], b[1], n * 3 * sizeof(float)) == 0);
    /* smoothing the curvature lowers its spread on the bumpy sphere */
    float *raw = malloc(n * sizeof *raw);
    CHECK_OK(ctx, strata_mean_curvature(ctx, g, 0, raw, NULL));
    double s0 = 0, s1 = 0, m0 = 0, m1 = 0;
    for (size_t i = 0; i < n; i++) { m0 += raw[i]; m1 += a[0][i]; }
    m0 /= (double)n; m1 /= (double)n;
    for (size_t i = 0; i < n; i++) { s0 += (raw[i] - m0) * (raw[i] - m0); s1 += (a[0][i] - m1) * (a[0][i] - m1); }
    CHECK(s1 < s0);
    int finite = 1;
    for (size_t i = 0; i < n; i++) finite &= isfinite(a[0][i]) && isfinite(raw[i]);
    CHECK(finite);
    free(raw);
    for (int t = 0; t < 2; t++) { free(a[t]); free(b[t]); }
    strata_context_set_threads(ctx, 0);
    strata_geo_release(g);
}

/* degenerate triangles (a repeated point, a zero-area sliver) add nothing and give no NaN */
static void test_degenerate(strata_context *ctx) {
    const float P[] = {0, 0, 0, 1, 0, 0, 0, 0, 1, 2, 0, 0, 1, 0, 1};
    const uint32_t T[] = {0, 1, 2, 0, 1, 3, 1, 1, 4, 2, 1, 4};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 5, T, 4, &g));
    if (!g) return;
    float H[5];
    strata_curvature_report rep;
    CHECK_OK(ctx, strata_mean_curvature(ctx, g, 2, H, &rep));
    int ok = 1;
    for (int i = 0; i < 5; i++) ok &= isfinite(H[i]) && fabsf(H[i]) < 1e-5f;
    CHECK(ok);
    strata_geo_release(g);
}

typedef struct oom_job { const strata_geo *g; int iterations; } oom_job;
static strata_status oom_curvature(strata_context *ctx, void *user) {
    const oom_job *j = user;
    float *H = malloc(j->g->npoints * sizeof *H);
    strata_status s = strata_mean_curvature(ctx, j->g, j->iterations, H, NULL);
    free(H);
    return s;
}
static strata_status op_smooth(strata_context *ctx, void *user) {
    const oom_job *j = user;
    float *v = malloc(j->g->npoints * 3 * sizeof *v);
    strata_smooth_opts o = {j->iterations, 0.5f};
    strata_status s = strata_smooth_point_values(ctx, j->g, strata_geo_P(j->g), 3, &o, v);
    free(v);
    return s;
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_smooth(ctx);
    test_sphere(ctx);
    test_threads(ctx);
    test_degenerate(ctx);
    strata_geo *cube = test_cube(ctx);
    if (cube) {
        oom_job j = {cube, 2};
        CHECK(test_survives_oom(ctx, 200, oom_curvature, &j));
        CHECK(test_survives_oom(ctx, 200, op_smooth, &j));
        strata_geo_release(cube);
    }
    /* a stop lands within a second: 100k sweeps over 200 k points take far longer */
    const double c[3] = {0, 0, 0};
    strata_geo *big = test_uv_sphere(ctx, c, 1, 400, 500, 0);
    if (big) {
        oom_job j = {big, 100000};
        test_check_stop(ctx, "mesh:smooth_attr", op_smooth, &j);
        strata_geo_release(big);
    }
    strata_context_release(ctx);
    return test_finish();
}
