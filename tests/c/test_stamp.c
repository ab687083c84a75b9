/* Layout rays: stamping (exact heights inside targets, monotone blend, nearest
 * of overlapping targets, modes, far targets), curve projection onto a noise
 * terrain, distance masks, the closest-point routine, and determinism across
 * thread counts. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "ray/stamp.h"
#include "ray/scene.h"
#include "ray/keep_sourced.h"
#include "geo/fuse.h"
#include "geo/noise.h"
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* A grid of size x size metres centred at (cx, cz) with `cells` cells a side,
 * its height set to a + bx * x + bz * z. */
static strata_geo *plane(strata_context *ctx, float size, int cells, float cx, float cz, float a, float bx, float bz) {
    strata_grid_opts o = {{size, size}, {cells, cells}, {cx, 0, cz}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &o, &g));
    if (!g) return NULL;
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < g->npoints; i++) P[3 * i + 1] = a + bx * P[3 * i] + bz * P[3 * i + 2];
    return g;
}

static int warnings;
static char last_warning[1024];
static void count_warning(void *user, const char *message) {
    (void)user;
    warnings++;
    snprintf(last_warning, sizeof last_warning, "%s", message);
}

/* Horizontal distance from (x, z) to the square [-h, h]^2 (0 inside). */
static double square_distance(double x, double z, double h) {
    double dx = fabs(x) - h, dz = fabs(z) - h;
    dx = dx > 0 ? dx : 0;
    dz = dz > 0 ? dz : 0;
    return sqrt(dx * dx + dz * dz);
}

static void test_stamp_tilted(strata_context *ctx) {
    strata_geo *terrain = plane(ctx, 40, 80, 0, 0, 0, 0, 0);      /* 0.5 m spacing, y = 0 */
    strata_geo *target = plane(ctx, 20, 10, 0, 0, 2, 0.1f, 0);    /* y = 2 + 0.1 x over [-10, 10]^2 */
    if (!terrain || !target) return;
    const strata_geo *targets[1] = {target};
    strata_stamp_opts o = {5.0f, STRATA_STAMP_BOTH};
    strata_geo *out = NULL;
    strata_stamp_report rep;
    CHECK_OK(ctx, strata_stamp(ctx, terrain, targets, 1, &o, &out, &rep));
    if (!out) return;
    const float *P0 = strata_geo_P(terrain), *P = strata_geo_P(out);
    size_t inside = 0, beyond = 0, bad_inside = 0, bad_beyond = 0;
    for (size_t i = 0; i < out->npoints; i++) {
        double x = P0[3 * i], z = P0[3 * i + 2], d = square_distance(x, z, 10);
        if (fabs(x) < 10 - 1e-3 && fabs(z) < 10 - 1e-3) {
            inside++;
            if (fabs(P[3 * i + 1] - (2 + 0.1 * x)) > 1e-4) bad_inside++;
        } else if (d > 5 + 1e-3) {
            beyond++;
            if (P[3 * i + 1] != P0[3 * i + 1]) bad_beyond++;
        }
        CHECK(P[3 * i] == P0[3 * i] && P[3 * i + 2] == P0[3 * i + 2]);
    }
    CHECK(inside > 1000 && bad_inside == 0);
    CHECK(beyond > 1000 && bad_beyond == 0);
    /* Lines of points leaving the edge along +X (edge height 3) and +Z (edge
     * height 2 + 0.1 x at x = 2.5): the lift falls monotonically to 0. */
    for (int line = 0; line < 2; line++) {
        double prev = 1e9;
        int steps = 0, monotone = 1;
        for (size_t i = 0; i < out->npoints; i++) {
            double x = P0[3 * i], z = P0[3 * i + 2];
            double along = line == 0 ? x : z, across = line == 0 ? z : x - 2.5;
            if (fabs(across) > 1e-3 || along < 10 - 1e-3 || along > 15.5) continue;
            double lift = P[3 * i + 1] - P0[3 * i + 1];   /* grid order runs along +X / +Z */
            if (!(lift <= prev)) monotone = 0;
            if (along > 10 + 1e-3 && along < 15 - 1e-3 && !(lift < prev && lift > 0)) monotone = 0;
            prev = lift;
            steps++;
        }
        CHECK(steps >= 10 && monotone);
        CHECK(prev == 0.0);
    }
    CHECK(rep.moved >= inside && rep.blended > 0 && rep.overlapping == 0 && rep.missed_targets == 0);
    /* attributes: uv shared untouched, N recomputed and tilted on the plateau */
    const strata_attr *uv0 = strata_geo_find(terrain, STRATA_POINT, "uv"), *uv = strata_geo_find(out, STRATA_POINT, "uv");
    CHECK(uv0 && uv && uv0->data == uv->data);
    const strata_attr *N = strata_geo_find(out, STRATA_POINT, "N");
    CHECK(N != NULL);
    CHECK(!strata_geo_has_nonfinite(out, 1));
    /* the inputs are unchanged */
    CHECK(strata_geo_P(terrain)[1] == 0.0f);
    strata_geo_release(out);

    /* no blend: only footprint points move */
    o.blend_m = 0;
    CHECK_OK(ctx, strata_stamp(ctx, terrain, targets, 1, &o, &out, &rep));
    CHECK(rep.blended == 0 && rep.moved >= inside);
    strata_geo_release(out);
    strata_geo_release(terrain);
    strata_geo_release(target);
}

static void test_stamp_overlap_and_modes(strata_context *ctx) {
    strata_geo *terrain = plane(ctx, 10, 10, 0, 0, 0, 0, 0);
    strata_geo *above = plane(ctx, 6, 3, 0, 0, 1, 0, 0);    /* y = 1 over [-3, 3]^2 */
    strata_geo *below = plane(ctx, 6, 3, 0, 0, -3, 0, 0);   /* y = -3 over the same area */
    if (!terrain || !above || !below) return;
    const float *P0 = strata_geo_P(terrain);
    size_t inside = 0;
    for (size_t i = 0; i < terrain->npoints; i++) inside += fabsf(P0[3 * i]) < 2.9f && fabsf(P0[3 * i + 2]) < 2.9f;

    const strata_geo *both[2] = {below, above};
    strata_stamp_opts o = {0.0f, STRATA_STAMP_BOTH};
    strata_geo *out = NULL;
    uint64_t ha, hb; /* geometry hashes compared below */
    strata_stamp_report rep;
    /* nearest of two overlapping targets: +1 (1 m away) beats -3 (3 m away) */
    CHECK_OK(ctx, strata_stamp(ctx, terrain, both, 2, &o, &out, &rep));
    if (out) {
        const float *P = strata_geo_P(out);
        int ok = 1;
        for (size_t i = 0; i < out->npoints; i++)
            if (fabsf(P0[3 * i]) < 2.9f && fabsf(P0[3 * i + 2]) < 2.9f && fabsf(P[3 * i + 1] - 1.0f) > 1e-4f) ok = 0;
        CHECK(ok);
        CHECK(rep.overlapping >= inside && rep.moved >= inside);
        strata_geo_release(out);
    }
    /* mode down: only the target below applies */
    o.mode = STRATA_STAMP_DOWN;
    CHECK_OK(ctx, strata_stamp(ctx, terrain, both, 2, &o, &out, &rep));
    if (out) {
        const float *P = strata_geo_P(out);
        int ok = 1, never_up = 1;
        for (size_t i = 0; i < out->npoints; i++) {
            if (fabsf(P0[3 * i]) < 2.9f && fabsf(P0[3 * i + 2]) < 2.9f && fabsf(P[3 * i + 1] + 3.0f) > 1e-4f) ok = 0;
            if (P[3 * i + 1] > P0[3 * i + 1]) never_up = 0;
        }
        CHECK(ok && never_up);
        CHECK(rep.overlapping == 0);
        strata_geo_release(out);
    }
    /* mode down with only a target above (and a blend): nothing moves */
    const strata_geo *up_only[1] = {above};
    o.blend_m = 2;
    CHECK_OK(ctx, strata_stamp(ctx, terrain, up_only, 1, &o, &out, &rep));
    if (out) {
        CHECK(strata_geo_hash(ctx, out, &ha) == STRATA_OK && strata_geo_hash(ctx, terrain, &hb) == STRATA_OK && ha == hb);
        CHECK(rep.moved == 0 && rep.blended == 0);
        strata_geo_release(out);
    }
    /* mode up: the target above applies (with its blend), never lowers */
    o.mode = STRATA_STAMP_UP;
    CHECK_OK(ctx, strata_stamp(ctx, terrain, both, 2, &o, &out, &rep));
    if (out) {
        const float *P = strata_geo_P(out);
        int ok = 1, never_down = 1;
        for (size_t i = 0; i < out->npoints; i++) {
            if (fabsf(P0[3 * i]) < 2.9f && fabsf(P0[3 * i + 2]) < 2.9f && fabsf(P[3 * i + 1] - 1.0f) > 1e-4f) ok = 0;
            if (P[3 * i + 1] < P0[3 * i + 1]) never_down = 0;
        }
        CHECK(ok && never_down && rep.blended > 0);
        strata_geo_release(out);
    }
    /* mode up with only a target below: unchanged */
    const strata_geo *down_only[1] = {below};
    CHECK_OK(ctx, strata_stamp(ctx, terrain, down_only, 1, &o, &out, &rep));
    if (out) { CHECK(strata_geo_hash(ctx, out, &ha) == STRATA_OK && strata_geo_hash(ctx, terrain, &hb) == STRATA_OK && ha == hb); strata_geo_release(out); }

    /* a target far away: a warning, counted, terrain unchanged */
    strata_geo *far = plane(ctx, 6, 3, 1000, 0, 0, 0, 0);
    const strata_geo *far_only[1] = {far};
    o.mode = STRATA_STAMP_BOTH;
    warnings = 0;
    strata_context_set_warn(ctx, count_warning, NULL);
    CHECK_OK(ctx, strata_stamp(ctx, terrain, far_only, 1, &o, &out, &rep));
    strata_context_set_warn(ctx, NULL, NULL);
    CHECK(warnings == 1 && strstr(last_warning, "does not overlap") != NULL);
    CHECK(rep.missed_targets == 1 && rep.moved == 0 && rep.blended == 0);
    if (out) { CHECK(strata_geo_hash(ctx, out, &ha) == STRATA_OK && strata_geo_hash(ctx, terrain, &hb) == STRATA_OK && ha == hb); strata_geo_release(out); }

    /* bad options */
    o.blend_m = -1;
    CHECK(strata_stamp(ctx, terrain, far_only, 1, &o, &out, &rep) == STRATA_ERR_INVALID && out == NULL);
    strata_geo_release(far);
    strata_geo_release(terrain);
    strata_geo_release(above);
    strata_geo_release(below);
}

static strata_geo *noise_terrain(strata_context *ctx, float size, int cells) {
    strata_geo *g = plane(ctx, size, cells, 0, 0, 0, 0, 0);
    if (!g) return NULL;
    strata_fbm_opts fo = {4, 2, 0.5f, {0.02f, 0.02f, 0.02f}, 11};
    float *h = malloc(g->npoints * sizeof *h), *P = strata_geo_P_write(g);
    CHECK_OK(ctx, strata_noise_fbm_bulk(ctx, &fo, P, g->npoints, h));
    for (size_t i = 0; i < g->npoints; i++) P[3 * i + 1] = 15.0f * h[i];
    free(h);
    return g;
}

static void test_project(strata_context *ctx) {
    strata_geo *terrain = noise_terrain(ctx, 100, 50); /* 2 m spacing over [-50, 50]^2 */
    if (!terrain) return;
    const float *T = strata_geo_P(terrain);
    /* Curve points on grid vertices (exact heights) and at midpoints of grid
     * edges along X (the mean of the two ends), 30 m above, plus 5 outside. */
    size_t n = 0, ninside = 0;
    float *P = malloc(200 * 3 * sizeof *P), *expect = malloc(200 * sizeof *expect);
    for (int k = 0; k < 40; k++) {
        size_t row = (size_t)(3 + k), col = (size_t)(5 + k);
        size_t a = row * 51 + col, b = a + 1;
        P[3 * n] = T[3 * a]; P[3 * n + 1] = 30; P[3 * n + 2] = T[3 * a + 2]; expect[n++] = T[3 * a + 1];
        P[3 * n] = 0.5f * (T[3 * a] + T[3 * b]); P[3 * n + 1] = 30; P[3 * n + 2] = T[3 * a + 2];
        expect[n++] = 0.5f * (T[3 * a + 1] + T[3 * b + 1]);
    }
    ninside = n;
    for (int k = 0; k < 5; k++) { P[3 * n] = 60.0f + (float)k; P[3 * n + 1] = 7; P[3 * n + 2] = 0; expect[n++] = 7; }
    strata_geo *curve = strata_geo_new(STRATA_CURVE, n);
    memcpy(strata_geo_P_write(curve), P, n * 3 * sizeof *P);
    strata_geo *out = NULL;
    size_t missed = 99;
    CHECK_OK(ctx, strata_curve_project(ctx, curve, terrain, -2.0f, &out, &missed));
    CHECK(missed == 5);
    if (out) {
        const float *Q = strata_geo_P(out);
        size_t bad = 0;
        for (size_t i = 0; i < n; i++) {
            double want = i < ninside ? expect[i] - 2.0 : expect[i];
            if (fabs(Q[3 * i + 1] - want) > 1e-3 || Q[3 * i] != P[3 * i] || Q[3 * i + 2] != P[3 * i + 2]) bad++;
        }
        CHECK(bad == 0);
        CHECK(out->kind == STRATA_CURVE);
        strata_geo_release(out);
    }
    /* a curve below the terrain drapes up onto it just the same */
    float *W = strata_geo_P_write(curve);
    for (size_t i = 0; i < ninside; i++) W[3 * i + 1] = -40;
    CHECK_OK(ctx, strata_curve_project(ctx, curve, terrain, 0.0f, &out, &missed));
    if (out) {
        const float *Q = strata_geo_P(out);
        size_t bad = 0;
        for (size_t i = 0; i < ninside; i++) bad += fabs(Q[3 * i + 1] - expect[i]) > 1e-3;
        CHECK(bad == 0 && missed == 5);
        strata_geo_release(out);
    }
    free(P);
    free(expect);
    strata_geo_release(curve);
    strata_geo_release(terrain);
}

static void test_distance(strata_context *ctx) {
    strata_geo *mesh = plane(ctx, 20, 40, 0, 0, 0, 0, 0);   /* 0.5 m spacing, y = 0 */
    strata_geo *other = plane(ctx, 10, 5, 0, 0, 0, 0, 0);   /* y = 0 over [-5, 5]^2 */
    if (!mesh || !other) return;
    const float *P = strata_geo_P(mesh);
    for (int mode = 0; mode < 2; mode++) {
        strata_distance_opts o = {4.0f, (strata_distance_mode)mode, "near_path"};
        strata_geo *out = NULL;
        CHECK_OK(ctx, strata_distance_to(ctx, mesh, other, &o, &out));
        if (!out) continue;
        const strata_attr *a = strata_geo_find(out, STRATA_POINT, "near_path");
        CHECK(a && a->type == STRATA_FLOAT && a->components == 1);
        if (!a) { strata_geo_release(out); continue; }
        const float *m = a->data->data;
        size_t bad = 0;
        for (size_t i = 0; i < out->npoints; i++) {
            double d = square_distance(P[3 * i], P[3 * i + 2], 5), want = d / 4 < 1 ? d / 4 : 1;
            if (fabs(m[i] - want) > 1e-4 || !isfinite(m[i])) bad++;
        }
        CHECK(bad == 0);
        /* monotone along +X from the edge */
        double prev = -1;
        int monotone = 1;
        for (size_t i = 0; i < out->npoints; i++)
            if (fabsf(P[3 * i + 2]) < 1e-3f && P[3 * i] > 4.99f) {
                if (!(m[i] >= prev)) monotone = 0;
                prev = m[i];
            }
        CHECK(monotone && prev == 1.0);
        strata_geo_release(out);
    }
    /* vertical mode measures |dy| above the footprint */
    strata_geo *high = plane(ctx, 30, 3, 0, 0, 1, 0, 0);
    strata_distance_opts o = {4.0f, STRATA_DISTANCE_VERTICAL, NULL};
    strata_geo *out = NULL;
    CHECK_OK(ctx, strata_distance_to(ctx, mesh, high, &o, &out));
    if (out) {
        const strata_attr *a = strata_geo_find(out, STRATA_POINT, "mask");
        CHECK(a != NULL);
        if (a) { const float *m = a->data->data; CHECK_NEAR(m[0], 0.25, 1e-4); CHECK_NEAR(m[out->npoints / 2], 0.25, 1e-4); }
        strata_geo_release(out);
    }
    o.blend_m = 0;
    CHECK(strata_distance_to(ctx, mesh, high, &o, &out) == STRATA_ERR_INVALID);
    strata_geo_release(high);
    strata_geo_release(mesh);
    strata_geo_release(other);
}

static void test_closest_point(void) {
    const float a[3] = {0, 0, 0}, b[3] = {2, 0, 0}, c[3] = {0, 0, 2};
    float r[3];
    const float p1[3] = {0.5f, 3, 0.5f};     /* above the face */
    strata_closest_point_on_triangle(p1, a, b, c, r);
    CHECK_NEAR(r[0], 0.5, 1e-6); CHECK_NEAR(r[1], 0, 1e-6); CHECK_NEAR(r[2], 0.5, 1e-6);
    const float p2[3] = {-1, 1, -1};          /* vertex region A */
    strata_closest_point_on_triangle(p2, a, b, c, r);
    CHECK(r[0] == 0 && r[1] == 0 && r[2] == 0);
    const float p3[3] = {1, 0, -5};           /* edge region AB */
    strata_closest_point_on_triangle(p3, a, b, c, r);
    CHECK_NEAR(r[0], 1, 1e-6); CHECK_NEAR(r[2], 0, 1e-6);
    const float p4[3] = {2, 0, 2};            /* edge region BC */
    strata_closest_point_on_triangle(p4, a, b, c, r);
    CHECK_NEAR(r[0], 1, 1e-6); CHECK_NEAR(r[2], 1, 1e-6);
    const float p5[3] = {5, 0, -1};           /* vertex region B */
    strata_closest_point_on_triangle(p5, a, b, c, r);
    CHECK(r[0] == 2 && r[2] == 0);
    const float p6[3] = {-3, 0, 1};           /* edge region AC */
    strata_closest_point_on_triangle(p6, a, b, c, r);
    CHECK_NEAR(r[0], 0, 1e-6); CHECK_NEAR(r[2], 1, 1e-6);
}

/* Same results, byte for byte, for 1, 2 and 7 threads. */
static void test_determinism(strata_context *ctx) {
    strata_geo *terrain = noise_terrain(ctx, 120, 120);
    /* a rotated, tilted, wavy target strip so the boundary edges run at angles */
    strata_geo *target = plane(ctx, 60, 40, 5, -3, 1, 0.05f, -0.1f);
    if (!terrain || !target) return;
    float *Pt = strata_geo_P_write(target);
    for (size_t i = 0; i < target->npoints; i++) {
        float x = Pt[3 * i], z = Pt[3 * i + 2];
        Pt[3 * i] = 0.8f * x - 0.6f * z;
        Pt[3 * i + 2] = 0.6f * x + 0.8f * z;
        Pt[3 * i + 1] += 2.0f * sinf(0.2f * x);
    }
    strata_geo *curve = strata_geo_new(STRATA_CURVE, 500);
    float *Pc = strata_geo_P_write(curve);
    for (int i = 0; i < 500; i++) { Pc[3 * i] = -70.0f + 0.28f * (float)i; Pc[3 * i + 1] = 50; Pc[3 * i + 2] = 30.0f * sinf(0.02f * (float)i); }
    const strata_geo *targets[1] = {target};
    uint64_t h[3][3];
    const int threads[3] = {1, 2, 7};
    for (int t = 0; t < 3; t++) {
        strata_context_set_threads(ctx, threads[t]);
        strata_stamp_opts so = {6.0f, STRATA_STAMP_BOTH};
        strata_distance_opts dopt = {5.0f, STRATA_DISTANCE_3D, NULL};
        strata_geo *a = NULL, *b = NULL, *c = NULL;
        size_t missed;
        CHECK_OK(ctx, strata_stamp(ctx, terrain, targets, 1, &so, &a, NULL));
        CHECK_OK(ctx, strata_distance_to(ctx, terrain, target, &dopt, &b));
        CHECK_OK(ctx, strata_curve_project(ctx, curve, terrain, 1.5f, &c, &missed));
        h[t][0] = h[t][1] = h[t][2] = 0;
        if (a) CHECK_OK(ctx, strata_geo_hash(ctx, a, &h[t][0]));
        if (b) CHECK_OK(ctx, strata_geo_hash(ctx, b, &h[t][1]));
        if (c) CHECK_OK(ctx, strata_geo_hash(ctx, c, &h[t][2]));
        strata_geo_release(a);
        strata_geo_release(b);
        strata_geo_release(c);
    }
    for (int k = 0; k < 3; k++) CHECK(h[0][k] != 0 && h[0][k] == h[1][k] && h[0][k] == h[2][k]);
    strata_context_set_threads(ctx, 0);
    strata_geo_release(curve);
    strata_geo_release(target);
    strata_geo_release(terrain);
}

/* ---- stops: test_check_stop (testutil.c) asks for a stop from a second
 * thread 50 ms into a big operation ---- */

typedef struct big_job {
    const strata_geo *terrain, *target;
} big_job;

static strata_status op_stamp(strata_context *ctx, void *user) {
    big_job *j = user;
    const strata_geo *targets[1] = {j->target};
    strata_stamp_opts o = {4.0f, STRATA_STAMP_BOTH};
    strata_geo *out = NULL;
    strata_status s = strata_stamp(ctx, j->terrain, targets, 1, &o, &out, NULL);
    strata_geo_release(out);
    return s;
}

static strata_status op_fuse(strata_context *ctx, void *user) {
    big_job *j = user;
    strata_geo *out = NULL;
    strata_status s = strata_mesh_fuse(ctx, j->terrain, 0.01f, &out, NULL);
    strata_geo_release(out);
    return s;
}

static strata_status op_keep_sourced(strata_context *ctx, void *user) {
    big_job *j = user;
    const strata_geo *meshes[1] = {j->terrain};
    strata_source src = {"terrain", meshes, 1};
    strata_geo *out = NULL;
    strata_status s = strata_keep_sourced(ctx, j->terrain, &src, 1, 0.5f, &out, NULL, NULL);
    strata_geo_release(out);
    return s;
}

/* Stamping, fusing and keep_sourced on a 1000 x 1000 cell terrain (1M
 * points, 2M triangles): each stops within a second of a request. */
static void test_stops(strata_context *ctx) {
    strata_geo *terrain = plane(ctx, 500, 1000, 0, 0, 0, 0.01f, 0.02f);
    strata_geo *target = plane(ctx, 300, 300, 0, 0, 3, 0, 0);
    if (!terrain || !target) return;
    big_job j = {terrain, target};
    test_check_stop(ctx, "stamp", op_stamp, &j);
    test_check_stop(ctx, "fuse", op_fuse, &j);
    test_check_stop(ctx, "keep_sourced", op_keep_sourced, &j);
    strata_geo_release(terrain);
    strata_geo_release(target);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_closest_point();
    test_stamp_tilted(ctx);
    test_stamp_overlap_and_modes(ctx);
    test_project(ctx);
    test_distance(ctx);
    test_determinism(ctx);
    test_stops(ctx);
    strata_context_release(ctx);
    return test_finish();
}
