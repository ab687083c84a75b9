/* Hausdorff distance (runtime/ray/hausdorff.h): identical meshes give 0; a
 * plane against the same plane shifted by 0.3 gives 0.3 both ways; a plane
 * with one point lifted by h gives h one way and less the other; quads are
 * triangulated; the samples land on the surface, spread by area; swapping
 * the meshes mirrors the report; 1 and 2 threads give the same bits; bad
 * input, the memory cap, out of memory and stops. */
#include "testutil.h"
#include "ray/hausdorff.h"
#include <stdlib.h>
#include <string.h>

/* A size x size plane of cells x cells cells at height y (XZ plane). */
static strata_geo *plane(strata_context *ctx, float size, int cells, float y) {
    strata_grid_opts o = {{size, size}, {cells, cells}, {0, y, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &o, &g));
    return g;
}

static strata_hausdorff_report measure(strata_context *ctx, const strata_geo *a, const strata_geo *b, size_t samples) {
    strata_hausdorff_report r;
    memset(&r, 0xff, sizeof r);
    CHECK_OK(ctx, strata_mesh_hausdorff(ctx, a, b, samples, &r));
    return r;
}

static void test_identical(strata_context *ctx) {
    strata_geo *p = plane(ctx, 10, 10, 0);
    if (!p) return;
    strata_hausdorff_report r = measure(ctx, p, p, 5000);
    /* 0 to rounding: a sample's closest point is rebuilt from barycentric
     * terms in double, about 1e-15 m from it */
    CHECK(r.a_to_b < 1e-12 && r.b_to_a < 1e-12 && r.hausdorff == r.a_to_b && r.mean_a_to_b < 1e-12 &&
          r.mean_b_to_a < 1e-12);
    CHECK(r.samples_used == 2 * (121 + 5000));
    r = measure(ctx, p, p, 0); /* the points alone: exactly 0 */
    CHECK(r.hausdorff == 0 && r.mean_a_to_b == 0 && r.mean_b_to_a == 0 && r.samples_used == 2 * 121);
    strata_geo_release(p);

    /* a curved closed mesh: the samples are rounded to float, so a few
     * micrometres at most on a unit sphere */
    const double c[3] = {0, 0, 0};
    strata_geo *s = test_uv_sphere(ctx, c, 1.0, 24, 48, 0.05);
    if (s) {
        r = measure(ctx, s, s, 20000);
        CHECK(r.hausdorff < 1e-6 && r.mean_a_to_b < 1e-7 && r.mean_b_to_a < 1e-7);
    }
    strata_geo_release(s);
}

static void test_shifted(strata_context *ctx) {
    strata_geo *a = plane(ctx, 10, 10, 0), *b = plane(ctx, 10, 10, 0.3f);
    if (a && b) {
        strata_hausdorff_report r = measure(ctx, a, b, 3000);
        CHECK_NEAR(r.a_to_b, 0.3, 1e-6);
        CHECK_NEAR(r.b_to_a, 0.3, 1e-6);
        CHECK_NEAR(r.hausdorff, 0.3, 1e-6);
        CHECK_NEAR(r.mean_a_to_b, 0.3, 1e-6);
        CHECK_NEAR(r.mean_b_to_a, 0.3, 1e-6);
        /* swapping the meshes mirrors the report exactly */
        strata_hausdorff_report s = measure(ctx, b, a, 3000);
        CHECK(s.a_to_b == r.b_to_a && s.b_to_a == r.a_to_b && s.mean_a_to_b == r.mean_b_to_a &&
              s.mean_b_to_a == r.mean_a_to_b && s.hausdorff == r.hausdorff);
    }
    strata_geo_release(a);
    strata_geo_release(b);
}

/* One interior point of a 1 m grid lifted by h: a's samples reach h above b
 * (at the point itself); b's samples are at most h cos(atan(h)) from the
 * tent (the point straight below the peak is nearest to its slopes). */
static void test_lifted(strata_context *ctx) {
    const float h = 0.25f;
    strata_geo *a = plane(ctx, 10, 10, 0), *b = plane(ctx, 10, 10, 0);
    if (a && b) {
        float *P = strata_geo_P_write(a);
        size_t peak = 5 * 11 + 5; /* the centre point */
        CHECK(P[3 * peak] == 0 && P[3 * peak + 2] == 0);
        P[3 * peak + 1] = h;
        strata_hausdorff_report r = measure(ctx, a, b, 10000);
        CHECK_NEAR(r.a_to_b, h, 1e-6);
        CHECK_NEAR(r.hausdorff, h, 1e-6);
        CHECK(r.b_to_a > 0 && r.b_to_a < h);
        CHECK(r.b_to_a <= h / sqrt(1.0 + h * h) + 1e-6);
        /* the lift touches 6 of the 200 triangles: the means are far below h */
        CHECK(r.mean_a_to_b > 0 && r.mean_a_to_b < 0.05 * h);
        CHECK(r.mean_b_to_a > 0 && r.mean_b_to_a < 0.05 * h);
        /* without surface samples the vertex alone still finds it */
        strata_hausdorff_report v = measure(ctx, a, b, 0);
        CHECK_NEAR(v.a_to_b, h, 1e-6);
    }
    strata_geo_release(a);
    strata_geo_release(b);
}

/* Surface samples matter: a coarse plane (2 triangles) against a fine one
 * with a bump between its points only the samples can see. The points of
 * the coarse plane are its corners, 0 from the fine one. */
static void test_samples_find_faces(strata_context *ctx) {
    strata_geo *coarse = plane(ctx, 10, 1, 0), *fine = plane(ctx, 10, 40, 0);
    if (coarse && fine) {
        float *P = strata_geo_P_write(fine);
        for (size_t i = 0; i < fine->npoints; i++) {
            double x = P[3 * i], z = P[3 * i + 2];
            double d = sqrt(x * x + z * z);
            P[3 * i + 1] = d < 2 ? (float)(0.5 * (1 - d / 2)) : 0.0f; /* a cone 0.5 high, 2 m radius */
        }
        strata_hausdorff_report r0 = measure(ctx, coarse, fine, 0);
        CHECK(r0.a_to_b == 0);
        strata_hausdorff_report r = measure(ctx, coarse, fine, 20000);
        /* the cone's tip is 0.5 over the coarse plane, and its slope is
         * 0.25: the nearest point of the cone to a point under the tip is
         * 0.5 cos(atan(0.25)) = 0.485 away; samples get close to that */
        CHECK(r.a_to_b > 0.45 && r.a_to_b <= 0.4851);
        CHECK_NEAR(r.b_to_a, 0.5, 1e-6);
    }
    strata_geo_release(coarse);
    strata_geo_release(fine);
}

/* Quads are triangulated: the unit cube against itself scaled by 2 about
 * its centre (every face 0.5 away, the corners sqrt(0.75) away). */
static void test_quads(strata_context *ctx) {
    strata_geo *a = test_cube(ctx), *b = test_cube(ctx);
    if (a && b) {
        float *P = strata_geo_P_write(b);
        for (size_t i = 0; i < 3 * b->npoints; i++) P[i] = 2.0f * (P[i] - 0.5f) + 0.5f;
        strata_hausdorff_report r = measure(ctx, a, b, 6000);
        CHECK_NEAR(r.a_to_b, 0.5, 1e-6); /* every point of a's faces is 0.5 inside b... */
        /* ...and b's corners are sqrt(0.75) from a's corners */
        CHECK_NEAR(r.b_to_a, sqrt(0.75), 1e-6);
        CHECK(r.samples_used == 2 * (8 + 6000));
    }
    strata_geo_release(a);
    strata_geo_release(b);
}

/* The same bits for 1 and 2 threads (and 7), on curved meshes big enough
 * for many chunks. */
static void test_threads(strata_context *ctx) {
    const double c[3] = {0, 0, 0}, d[3] = {0.05, -0.02, 0.03};
    strata_geo *a = test_uv_sphere(ctx, c, 1.0, 60, 120, 0.08), *b = test_uv_sphere(ctx, d, 1.02, 40, 70, 0.0);
    if (a && b) {
        strata_hausdorff_report r[3];
        const int threads[3] = {1, 2, 7};
        for (int t = 0; t < 3; t++) {
            strata_context_set_threads(ctx, threads[t]);
            r[t] = measure(ctx, a, b, 200000);
        }
        strata_context_set_threads(ctx, 0);
        CHECK(memcmp(&r[0], &r[1], sizeof r[0]) == 0);
        CHECK(memcmp(&r[0], &r[2], sizeof r[0]) == 0);
        CHECK(r[0].hausdorff > 0.05 && r[0].hausdorff < 0.2);
        CHECK(r[0].mean_a_to_b > 0 && r[0].mean_a_to_b < r[0].a_to_b);
    }
    strata_geo_release(a);
    strata_geo_release(b);
}

static void test_bad_input(strata_context *ctx) {
    strata_geo *p = plane(ctx, 10, 4, 0), *cloud = strata_geo_new(STRATA_POINTS, 4);
    strata_hausdorff_report r;
    CHECK(strata_mesh_hausdorff(ctx, p, p, 10, NULL) == STRATA_ERR_INVALID);
    CHECK(strata_mesh_hausdorff(ctx, p, NULL, 10, &r) == STRATA_ERR_INVALID);
    CHECK(strata_mesh_hausdorff(ctx, cloud, p, 10, &r) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "hausdorff: a must be a mesh with faces") != NULL);
    CHECK(strata_mesh_hausdorff(ctx, p, cloud, 10, &r) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "hausdorff: b must be a mesh") != NULL);
    strata_geo *n = strata_geo_clone(p);
    strata_geo_P_write(n)[3 * 7 + 1] = NAN;
    CHECK(strata_mesh_hausdorff(ctx, p, n, 10, &r) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "point 8 is not finite") != NULL);
    CHECK(r.hausdorff == 0 && r.samples_used == 0);
    /* the memory cap: 2^30 samples need 16 MiB of chunk results; a cap
     * just over what is in use refuses them, naming the estimate */
    uint64_t cap = strata_context_memory_cap(ctx);
    strata_context_set_memory_cap(ctx, strata_memory_in_use() + 1024);
    CHECK(strata_mesh_hausdorff(ctx, p, p, (size_t)1 << 30, &r) == STRATA_ERR_LIMIT);
    CHECK(strstr(strata_last_error(ctx), "hausdorff: the samples: needs about") != NULL);
    strata_context_set_memory_cap(ctx, cap);
    CHECK(strata_mesh_hausdorff(ctx, p, p, ((size_t)1 << 40) + 1, &r) == STRATA_ERR_INVALID);
    strata_geo_release(n);
    strata_geo_release(cloud);
    strata_geo_release(p);
}

typedef struct pair { const strata_geo *a, *b; size_t samples; } pair;
static strata_status op_hausdorff(strata_context *ctx, void *user) {
    const pair *p = user;
    strata_hausdorff_report r;
    return strata_mesh_hausdorff(ctx, p->a, p->b, p->samples, &r);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_identical(ctx);
    test_shifted(ctx);
    test_lifted(ctx);
    test_samples_find_faces(ctx);
    test_quads(ctx);
    test_threads(ctx);
    test_bad_input(ctx);
    strata_geo *a = test_cube(ctx), *b = plane(ctx, 3, 30, 0.25f);
    if (a && b) {
        pair p = {a, b, 500};
        CHECK(test_survives_oom(ctx, 400, op_hausdorff, &p));
        /* a stop lands within a second: 50M samples take far longer */
        pair big = {a, b, 50000000};
        test_check_stop(ctx, "hausdorff", op_hausdorff, &big);
    }
    strata_geo_release(a);
    strata_geo_release(b);
    strata_context_release(ctx);
    return test_finish();
}
