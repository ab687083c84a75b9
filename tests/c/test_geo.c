/* Geometry data model: attributes, copy-on-write clones, faces, derived data,
 * grid, extrude, noise, and out-of-memory behaviour. */
#include "testutil.h"
#include "geo/geo.h"
#include "geo/noise.h"
#include <string.h>

/* strata_grid with the options in user; releases what it made */
static strata_status grid_op(strata_context *ctx, void *user) {
    strata_geo *x = NULL;
    strata_status s = strata_grid(ctx, user, &x);
    strata_geo_release(x);
    return s;
}

int main(void) {
    strata_context *ctx = strata_context_new();

    strata_geo *g = test_cube(ctx);
    CHECK(g != NULL);
    if (!g) { strata_context_release(ctx); return test_finish(); }
    CHECK(g->nfaces == 6 && g->ncorners == 24 && !strata_geo_all_triangles(g));
    strata_edge_report r;
    CHECK_OK(ctx, strata_geo_edge_report(ctx, g, &r));
    CHECK(r.edges == 12 && r.open_edges == 0 && r.nonmanifold_edges == 0 && r.misoriented_edges == 0);
    CHECK_NEAR(strata_geo_signed_volume(g), 1.0, 1e-9);

    /* face attributes survive triangulation, one copy per triangle */
    int *side = strata_geo_add(ctx, g, STRATA_FACE, "side", STRATA_INT, 1);
    for (int i = 0; i < 6; i++) side[i] = i + 10;
    strata_geo *t = NULL;
    CHECK_OK(ctx, strata_geo_triangulate(ctx, g, &t));
    CHECK(t->nfaces == 12 && strata_geo_all_triangles(t));
    const strata_attr *ts = strata_geo_find(t, STRATA_FACE, "side");
    CHECK(ts && ((int *)ts->data->data)[0] == 10 && ((int *)ts->data->data)[11] == 15);
    CHECK_NEAR(strata_geo_signed_volume(t), 1.0, 1e-9);

    /* clones share buffers until written */
    strata_geo *c = strata_geo_clone(t);
    CHECK(strata_geo_find(c, STRATA_POINT, "P")->data == strata_geo_find(t, STRATA_POINT, "P")->data);
    float *cp = strata_geo_P_write(c);
    cp[0] = 5;
    CHECK(strata_geo_P(t)[0] == 0 && strata_geo_P(c)[0] == 5);
    uint64_t ha, hb;
    CHECK(strata_geo_hash(ctx, c, &ha) == STRATA_OK && strata_geo_hash(ctx, t, &hb) == STRATA_OK && ha != hb);
    strata_geo *c2 = strata_geo_clone(t);
    CHECK(strata_geo_hash(ctx, c2, &ha) == STRATA_OK && strata_geo_hash(ctx, t, &hb) == STRATA_OK && ha == hb);

    /* bad input */
    uint32_t bad[] = {0, 1, 9};
    CHECK(strata_geo_set_faces(ctx, c2, 1, NULL, bad, 3) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "point 9") != NULL);
    CHECK(strata_geo_add(ctx, c2, STRATA_POINT, "", STRATA_FLOAT, 1) == NULL);
    CHECK(strata_geo_add(ctx, c2, STRATA_POINT, "x", STRATA_FLOAT, 5) == NULL);
    CHECK(strata_geo_remove(c2, STRATA_POINT, "P") == -1);

    /* normals of the cube's corner point the way of the corner */
    CHECK_OK(ctx, strata_geo_compute_normals(ctx, t));
    const float *N = (const float *)strata_geo_find(t, STRATA_POINT, "N")->data->data;
    CHECK(N[18] > 0.3f && N[19] > 0.3f && N[20] > 0.3f); /* point 6 = (1,1,1) */

    /* grid and extrude: a closed, outward solid with tagged faces */
    strata_grid_opts go = {{10, 20}, {5, 8}, {0, 0, 0}};
    strata_geo *grid = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &grid));
    CHECK(grid->npoints == 6 * 9 && grid->nfaces == 5 * 8 * 2);
    float mn[3], mx[3];
    strata_geo_bounds(grid, mn, mx);
    CHECK_NEAR(mn[0], -5, 1e-6);
    CHECK_NEAR(mx[2], 10, 1e-6);
    strata_extrude_opts eo = {3};
    strata_geo *solid = NULL;
    CHECK_OK(ctx, strata_extrude(ctx, grid, &eo, &solid));
    CHECK_OK(ctx, strata_geo_edge_report(ctx, solid, &r));
    CHECK(r.open_edges == 0 && r.misoriented_edges == 0 && r.nonmanifold_edges == 0);
    CHECK_NEAR(strata_geo_signed_volume(solid), 10.0 * 20.0 * 3.0, 1e-3);
    CHECK(strata_geo_find(solid, STRATA_FACE, "group:walls") != NULL);
    strata_extrude_opts bad_depth = {-1};
    strata_geo *none = NULL;
    CHECK(strata_extrude(ctx, grid, &bad_depth, &none) == STRATA_ERR_INVALID);
    strata_grid_opts bad_grid = {{10, 10}, {0, 3}, {0, 0, 0}};
    CHECK(strata_grid(ctx, &bad_grid, &none) == STRATA_ERR_INVALID);

    /* an allocation failure anywhere in grid() is an error, never a crash or leak */
    CHECK(test_survives_oom(ctx, 100, grid_op, &go)); /* grid makes 13 allocations */

    /* noise: deterministic, seed-dependent, in range */
    CHECK(strata_noise_perlin(1, 0.3f, 0.7f, 0.1f) == strata_noise_perlin(1, 0.3f, 0.7f, 0.1f));
    CHECK(strata_noise_perlin(1, 0.3f, 0.7f, 0.1f) != strata_noise_perlin(2, 0.3f, 0.7f, 0.1f));
    CHECK(strata_noise_perlin(5, 3, 4, 5) == 0.0f); /* zero at lattice points */
    float lo = 1, hi = -1;
    strata_fbm_opts fo = {5, 2, 0.5f, {0.37f, 0.37f, 0.37f}, 11};
    for (int i = 0; i < 200000; i++) {
        float v = strata_noise_fbm(&fo, (float)(i % 97) * 0.91f, (float)(i / 97) * 0.13f, (float)i * 0.001f);
        if (v < lo) lo = v;
        if (v > hi) hi = v;
    }
    CHECK(lo >= -1 && hi <= 1 && hi - lo > 0.8f);

    strata_geo_release(g);
    strata_geo_release(t);
    strata_geo_release(c);
    strata_geo_release(c2);
    strata_geo_release(grid);
    strata_geo_release(solid);
    strata_context_release(ctx);
    return test_finish();
}
