/* Fuse (runtime/geo/fuse.h): a cube's triangle soup fuses to the closed
 * 8-point cube, points farther apart than the distance stay, transitive
 * chains merge, degenerate faces and repeated corners go, attributes are
 * averaged (float) / taken from the lowest index (int) / kept per face and
 * corner, the default distance, bad input, out of memory, determinism. */
#include "testutil.h"
#include "geo/fuse.h"
#include <stdlib.h>
#include <string.h>

/* The unit cube as 12 triangles that share no points (36 points), with a
 * point float "w" = point index and int "id" = 100 + point index, and a face
 * int "fid" = face index. */
static strata_geo *cube_soup(strata_context *ctx) {
    strata_geo *cube = test_cube(ctx), *tri = NULL;
    if (!cube) return NULL;
    CHECK_OK(ctx, strata_geo_triangulate(ctx, cube, &tri));
    strata_geo_release(cube);
    if (!tri) return NULL;
    const float *P = strata_geo_P(tri);
    const uint32_t *cp = strata_geo_corners(tri);
    float soupP[36 * 3];
    uint32_t idx[36];
    for (uint32_t c = 0; c < 36; c++) {
        memcpy(soupP + 3 * c, P + 3 * cp[c], 3 * sizeof(float));
        idx[c] = c;
    }
    strata_geo_release(tri);
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, soupP, 36, idx, 12, &g));
    if (!g) return NULL;
    float *w = strata_geo_add(ctx, g, STRATA_POINT, "w", STRATA_FLOAT, 1);
    int32_t *id = strata_geo_add(ctx, g, STRATA_POINT, "id", STRATA_INT, 1);
    int32_t *fid = strata_geo_add(ctx, g, STRATA_FACE, "fid", STRATA_INT, 1);
    CHECK(w && id && fid);
    if (!w || !id || !fid) { strata_geo_release(g); return NULL; }
    for (int i = 0; i < 36; i++) { w[i] = (float)i; id[i] = 100 + i; }
    for (int f = 0; f < 12; f++) fid[f] = f;
    return g;
}

static void test_soup(strata_context *ctx) {
    strata_geo *g = cube_soup(ctx), *out = NULL;
    if (!g) return;
    strata_fuse_report r;
    CHECK_OK(ctx, strata_mesh_fuse(ctx, g, 0.1f, &out, &r));
    if (!out) { strata_geo_release(g); return; }
    CHECK(out->npoints == 8 && out->nfaces == 12);
    CHECK(r.merged_points == 28 && r.removed_faces == 0 && r.removed_corners == 0);
    strata_edge_report e;
    CHECK_OK(ctx, strata_geo_edge_report(ctx, out, &e));
    CHECK(e.edges == 18 && e.open_edges == 0 && e.nonmanifold_edges == 0 && e.misoriented_edges == 0);
    CHECK_NEAR(strata_geo_signed_volume(out), 1.0, 1e-6);
    /* each cube corner is shared by several soup points: its "w" is their mean
     * index, its "id" that of the lowest */
    const float *P0 = strata_geo_P(g), *P = strata_geo_P(out);
    const float *w = strata_geo_find(out, STRATA_POINT, "w")->data->data;
    const int32_t *id = strata_geo_find(out, STRATA_POINT, "id")->data->data;
    int attrs_ok = 1;
    for (size_t q = 0; q < out->npoints; q++) {
        double sum = 0;
        int n = 0, lowest = -1;
        for (int i = 0; i < 36; i++)
            if (P0[3 * i] == P[3 * q] && P0[3 * i + 1] == P[3 * q + 1] && P0[3 * i + 2] == P[3 * q + 2]) {
                sum += i;
                n++;
                if (lowest < 0) lowest = i;
            }
        if (n < 3 || fabs(w[q] - sum / n) > 1e-5 || id[q] != 100 + lowest) attrs_ok = 0;
    }
    CHECK(attrs_ok);
    /* output points are numbered by their lowest input point: increasing ids */
    int order_ok = 1;
    for (size_t q = 1; q < out->npoints; q++) order_ok &= id[q] > id[q - 1];
    CHECK(order_ok);
    const strata_attr *fid = strata_geo_find(out, STRATA_FACE, "fid");
    CHECK(fid && ((const int32_t *)fid->data->data)[11] == 11);
    /* the input is unchanged (values, not mutation) */
    CHECK(g->npoints == 36);
    /* deterministic: the same input gives the same bits, whatever the threads */
    strata_geo *again = NULL;
    strata_context_set_threads(ctx, 1);
    CHECK_OK(ctx, strata_mesh_fuse(ctx, g, 0.1f, &again, NULL));
    strata_context_set_threads(ctx, 0);
    uint64_t ha, hb;
    CHECK(again && strata_geo_hash(ctx, again, &ha) == STRATA_OK && strata_geo_hash(ctx, out, &hb) == STRATA_OK && ha == hb);
    strata_geo_release(again);
    /* the default distance is half the median edge (1 m edges: 0.5 m) */
    double mean = 0, median = 0;
    CHECK_OK(ctx, strata_mesh_edge_lengths(ctx, g, &mean, &median));
    CHECK_NEAR(median, 1.0, 1e-9);
    CHECK_NEAR(mean, (24.0 + 12.0 * sqrt(2.0)) / 36.0, 1e-6);
    strata_geo *def = NULL;
    CHECK_OK(ctx, strata_mesh_fuse(ctx, g, 0.0f, &def, &r));
    CHECK(def && def->npoints == 8 && r.distance_m == 0.5f);
    strata_geo_release(def);
    strata_geo_release(out);
    strata_geo_release(g);
}

static void test_far_points_stay(strata_context *ctx) {
    strata_geo *cube = test_cube(ctx), *out = NULL;
    if (!cube) return;
    strata_fuse_report r;
    /* edges are 1 m: nothing is within 0.99 m */
    CHECK_OK(ctx, strata_mesh_fuse(ctx, cube, 0.99f, &out, &r));
    CHECK(out && out->npoints == 8 && out->nfaces == 6 && r.merged_points == 0 && r.removed_faces == 0);
    uint64_t ha, hb;
    CHECK(out && strata_geo_hash(ctx, out, &ha) == STRATA_OK && strata_geo_hash(ctx, cube, &hb) == STRATA_OK && ha == hb);
    strata_geo_release(out);
    /* 1.01 m joins every corner through the edges: one point, no faces left */
    CHECK_OK(ctx, strata_mesh_fuse(ctx, cube, 1.01f, &out, &r));
    CHECK(out && out->npoints == 1 && out->nfaces == 0 && r.merged_points == 7 && r.removed_faces == 6);
    if (out) {
        const float *P = strata_geo_P(out);
        CHECK_NEAR(P[0], 0.5, 1e-6); CHECK_NEAR(P[1], 0.5, 1e-6); CHECK_NEAR(P[2], 0.5, 1e-6);
    }
    strata_geo_release(out);
    strata_geo_release(cube);
}

/* A chain of open-boundary points 0 - 0.6 - 1.2 (steps under the distance
 * 0.7, ends 1.2 apart; one triangle each) is one cluster at the mean; a
 * triangle's point 2.0 further on stays. */
static void test_chain(strata_context *ctx) {
    float P[4 * 3 * 3];
    uint32_t tris[12];
    const float x[4] = {0, 0.6f, 1.2f, 3.2f};
    for (int k = 0; k < 4; k++) {
        const float t[9] = {x[k], 0, 0, x[k], 2.0f + 2.0f * (float)k, 0, x[k], 2.0f + 2.0f * (float)k, 1};
        memcpy(P + 9 * k, t, sizeof t);
        for (int c = 0; c < 3; c++) tris[3 * k + c] = (uint32_t)(3 * k + c);
    }
    strata_geo *g = NULL, *out = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 12, tris, 4, &g));
    if (!g) return;
    strata_fuse_report r;
    CHECK_OK(ctx, strata_mesh_fuse(ctx, g, 0.7f, &out, &r));
    CHECK(out && out->npoints == 10 && out->nfaces == 4 && r.merged_points == 2);
    if (out) {
        const float *Q = strata_geo_P(out);
        CHECK_NEAR(Q[0], 0.6, 1e-6);
        const uint32_t *cp = strata_geo_corners(out);
        CHECK(cp[0] == 0 && cp[3] == 0 && cp[6] == 0 && Q[3 * cp[9]] == 3.2f);
    }
    strata_geo_release(out);
    strata_geo_release(g);
}

/* Two parallel grids 0.2 m apart (a thin gap in a surface): fusing at 0.25 m
 * merges nothing across the gap, since no edge joins the two sides and
 * neither side's inner points lie on an open edge (issue 11: a distance weld
 * joined such surfaces and made non-manifold edges). */
static void test_thin_gap(strata_context *ctx) {
    enum { N = 5 };
    float P[2 * N * N * 3];
    uint32_t tris[2 * 2 * (N - 1) * (N - 1) * 3];
    size_t nt = 0;
    for (int s = 0; s < 2; s++) {
        for (int i = 0; i < N; i++)
            for (int j = 0; j < N; j++) {
                float *p = P + 3 * (s * N * N + i * N + j);
                p[0] = (float)i; p[1] = s ? 0.2f : 0.0f; p[2] = (float)j;
            }
        for (int i = 0; i + 1 < N; i++)
            for (int j = 0; j + 1 < N; j++) {
                uint32_t a = (uint32_t)(s * N * N + i * N + j), b = a + N, c = b + 1, d = a + 1;
                const uint32_t q[6] = {a, b, c, a, c, d};
                memcpy(tris + 3 * nt, q, sizeof q);
                nt += 2;
            }
    }
    strata_geo *g = NULL, *out = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 2 * N * N, tris, nt, &g));
    if (!g) return;
    strata_fuse_report r;
    CHECK_OK(ctx, strata_mesh_fuse(ctx, g, 0.25f, &out, &r));
    /* only the two grids' border points (open edges) may weld, 16 pairs;
     * the two corner triangles that would then coincide (their diagonal used
     * by four faces) keep their 4 points apart, so 12 merge */
    CHECK(out && r.merged_points == 4 * (N - 1) - 4);
    strata_edge_report e;
    if (out) {
        CHECK_OK(ctx, strata_geo_edge_report(ctx, out, &e));
        CHECK(e.nonmanifold_edges == 0);
        CHECK(out->npoints == 2 * N * N - r.merged_points);
    }
    strata_geo_release(out);
    strata_geo_release(g);
}

/* Three separate triangles whose edges lie on the same segment (a book of
 * three pages): welding them would make that edge non-manifold, so the weld
 * is undone and every point stays. */
static void test_no_nonmanifold_weld(strata_context *ctx) {
    const float P[] = {0, 0, 0, 1, 0, 0, 0.5f, 1, 0,
                       0, 0, 0, 1, 0, 0, 0.5f, -1, 0,
                       0, 0, 0, 1, 0, 0, 0.5f, 0, 1};
    const uint32_t tris[] = {0, 1, 2, 4, 3, 5, 6, 7, 8};
    strata_geo *g = NULL, *out = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 9, tris, 3, &g));
    if (!g) return;
    strata_fuse_report r;
    CHECK_OK(ctx, strata_mesh_fuse(ctx, g, 0.01f, &out, &r));
    CHECK(out && out->npoints == 9 && r.merged_points == 0 && out->nfaces == 3);
    strata_geo_release(out);
    /* two pages weld into a manifold fold */
    strata_geo *two = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 9, tris, 2, &two));
    if (two) {
        CHECK_OK(ctx, strata_mesh_fuse(ctx, two, 0.01f, &out, &r));
        CHECK(out && r.merged_points == 2);
        strata_geo_release(out);
        strata_geo_release(two);
    }
    strata_geo_release(g);
}

/* A quad strip with a short edge: the quad whose two corners merge becomes a
 * triangle (the repeated corner dropped, its vertex attribute kept for the
 * others), a triangle with the short edge disappears. */
static void test_degenerate(strata_context *ctx) {
    /* points: 0 (0,0) 1 (1,0) 2 (1,1) 3 (0,1) 4 (1.01,1) 5 (2,1) */
    const float P[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 1.01f, 1, 0, 2, 1, 0};
    const uint32_t fs[] = {0, 4, 7, 10};
    const uint32_t cp[] = {0, 1, 4, 2, /* quad with the short edge 4-2 */ 2, 4, 3, /* sliver */ 1, 5, 4};
    strata_geo *g = strata_geo_new(STRATA_MESH, 6), *out = NULL;
    if (!g) { CHECK(0); return; }
    memcpy(strata_geo_P_write(g), P, sizeof P);
    CHECK_OK(ctx, strata_geo_set_faces(ctx, g, 3, fs, cp, 10));
    float *uv = strata_geo_add(ctx, g, STRATA_VERTEX, "uv", STRATA_FLOAT, 2);
    int32_t *tag = strata_geo_add(ctx, g, STRATA_FACE, "tag", STRATA_INT, 1);
    if (!uv || !tag) { CHECK(0); strata_geo_release(g); return; }
    for (int c = 0; c < 10; c++) { uv[2 * c] = (float)c; uv[2 * c + 1] = -(float)c; }
    tag[0] = 7; tag[1] = 8; tag[2] = 9;
    strata_fuse_report r;
    CHECK_OK(ctx, strata_mesh_fuse(ctx, g, 0.05f, &out, &r));
    if (!out) { strata_geo_release(g); return; }
    CHECK(out->npoints == 5 && r.merged_points == 1);
    CHECK(out->nfaces == 2 && r.removed_faces == 1 && r.removed_corners == 1);
    CHECK(out->ncorners == 6 && strata_geo_face_size(out, 0) == 3 && strata_geo_face_size(out, 1) == 3);
    const int32_t *t = strata_geo_find(out, STRATA_FACE, "tag")->data->data;
    CHECK(t[0] == 7 && t[1] == 9);
    const float *u = strata_geo_find(out, STRATA_VERTEX, "uv")->data->data;
    /* quad corners 0, 1, 2 kept (corner 3 repeated corner 2's point), then corners 7, 8, 9 */
    CHECK(u[0] == 0 && u[2] == 1 && u[4] == 2 && u[6] == 7 && u[8] == 8 && u[10] == 9 && u[11] == -9);
    /* the merged point is the mean of (1,1) and (1.01,1) */
    const float *Q = strata_geo_P(out);
    CHECK_NEAR(Q[3 * 2], 1.005, 1e-6);
    strata_geo_release(out);
    strata_geo_release(g);
}

static void test_bad_input(strata_context *ctx) {
    strata_geo *cube = test_cube(ctx), *out = NULL;
    if (!cube) return;
    CHECK(strata_mesh_fuse(ctx, cube, NAN, &out, NULL) == STRATA_ERR_INVALID && !out);
    CHECK(strata_mesh_fuse(ctx, cube, -1.0f, &out, NULL) == STRATA_ERR_INVALID && !out);
    CHECK(strata_mesh_fuse(ctx, cube, INFINITY, &out, NULL) == STRATA_ERR_INVALID && !out);
    CHECK(strata_mesh_fuse(ctx, cube, 1e-30f, &out, NULL) == STRATA_ERR_INVALID &&
          strstr(strata_last_error(ctx), "too small") != NULL);
    strata_geo *pts = strata_geo_new(STRATA_POINTS, 3);
    CHECK(pts && strata_mesh_fuse(ctx, pts, 0.1f, &out, NULL) == STRATA_ERR_INVALID);
    strata_geo_release(pts);
    float *P = strata_geo_P_write(cube);
    P[4] = NAN;
    CHECK(strata_mesh_fuse(ctx, cube, 0.1f, &out, NULL) == STRATA_ERR_INVALID &&
          strstr(strata_last_error(ctx), "not finite") != NULL);
    strata_geo_release(cube);
}

typedef struct oom_job { strata_geo *g; } oom_job;
static strata_status oom_fuse(strata_context *ctx, void *user) {
    oom_job *j = user;
    strata_geo *out = NULL;
    strata_status s = strata_mesh_fuse(ctx, j->g, 0.1f, &out, NULL);
    strata_geo_release(out);
    return s;
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_soup(ctx);
    test_far_points_stay(ctx);
    test_chain(ctx);
    test_thin_gap(ctx);
    test_no_nonmanifold_weld(ctx);
    test_degenerate(ctx);
    test_bad_input(ctx);
    oom_job j = {cube_soup(ctx)};
    if (j.g) CHECK(test_survives_oom(ctx, 200, oom_fuse, &j));
    strata_geo_release(j.g);
    strata_context_release(ctx);
    return test_finish();
}
