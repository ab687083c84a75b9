/* Tests of runtime/bridge/vdb_heightfield.cpp through the C ABI: the same
 * grid for 1 and 2 threads, stops, the memory cap, refusals. The comparison
 * with from_mesh lives in tests/lua/test_heightfield.lua. */
#include "testutil.h"
#include "bridge/vdb.h"
#include "geo/geo.h"
#include <math.h>
#include <string.h>

/* An S.grid-like terrain: size x size m, cells x cells, sines for heights. */
static strata_geo *terrain(strata_context *ctx, float size, int cells) {
    strata_grid_opts g = {{size, size}, {cells, cells}, {0, 0, 0}};
    strata_geo *m = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &g, &m));
    if (!m) return NULL;
    float *P = strata_geo_P_write(m);
    for (size_t i = 0; i < m->npoints; i++) {
        double x = P[3 * i], z = P[3 * i + 2];
        P[3 * i + 1] = (float)(3 * sin(x * 0.13) * cos(z * 0.11) + 0.05 * x);
    }
    return m;
}

static void test_threads(void) {
    strata_context *c1 = strata_context_new(), *c2 = strata_context_new();
    strata_context_set_threads(c1, 1);
    strata_context_set_threads(c2, 2);
    strata_geo *m = terrain(c1, 60, 60);
    strata_heightfield_opts o = {0};
    o.voxel_size = 0.25;
    o.depth = 8;
    uint64_t hashes[2][2] = {{0}};
    for (int rect = 0; rect < 2; rect++) {
        o.has_min = o.has_max = rect;
        o.min[0] = -17.3; o.min[1] = -11.1; o.max[0] = 21.4; o.max[1] = 13.9;
        strata_volume *v1 = NULL, *v2 = NULL;
        CHECK_OK(c1, strata_volume_from_heightfield(c1, m, &o, &v1));
        CHECK_OK(c2, strata_volume_from_heightfield(c2, m, &o, &v2));
        if (v1 && v2) {
            CHECK(strata_volume_voxel_count(v1) > 100000);
            CHECK(strata_volume_voxel_count(v1) == strata_volume_voxel_count(v2));
            CHECK_OK(c1, strata_volume_hash(c1, v1, &hashes[rect][0]));
            CHECK_OK(c2, strata_volume_hash(c2, v2, &hashes[rect][1]));
            CHECK(hashes[rect][0] == hashes[rect][1]);
            CHECK(strata_volume_band(v1) == 3 && strata_volume_voxel_size(v1) == 0.25);
        }
        strata_volume_release(v1);
        strata_volume_release(v2);
    }
    CHECK(hashes[0][0] != hashes[1][0]);
    strata_geo_release(m);
    strata_context_release(c1);
    strata_context_release(c2);
}

typedef struct {
    strata_geo *ground;
    double voxel;
} build_job;

static strata_status build(strata_context *ctx, void *user) {
    build_job *j = user;
    strata_heightfield_opts o = {0};
    o.voxel_size = j->voxel;
    strata_volume *v = NULL;
    strata_status s = strata_volume_from_heightfield(ctx, j->ground, &o, &v);
    strata_volume_release(v);
    return s;
}

/* a stop lands within a second, with from_heightfield's name in the message */
static void test_stop(strata_context *ctx) {
    build_job j = {terrain(ctx, 300, 300), 0.1};
    if (!j.ground) return;
    test_check_stop(ctx, "volume.from_heightfield", build, &j);
    strata_geo_release(j.ground);
}

static void test_memory_cap(strata_context *ctx) {
    strata_geo *m = terrain(ctx, 100, 50);
    /* 32 MiB to spare: the plan's estimate refuses 0.2 m (about 16 k leaves) */
    strata_context_set_memory_cap(ctx, strata_memory_in_use() + ((uint64_t)32 << 20));
    strata_heightfield_opts o = {0};
    o.voxel_size = 0.2;
    strata_volume *v = NULL;
    CHECK(strata_volume_from_heightfield(ctx, m, &o, &v) == STRATA_ERR_LIMIT && v == NULL);
    const char *e = strata_last_error(ctx);
    CHECK(strstr(e, "volume.from_heightfield: voxel size 0.2 m (an estimated") != NULL);
    CHECK(strstr(e, "memory cap") != NULL && strstr(e, "a voxel size of about") != NULL);
    /* absurdly small: refused at once by the cheap bound, not after a plan */
    o.voxel_size = 1e-6;
    double t0 = strata_now();
    CHECK(strata_volume_from_heightfield(ctx, m, &o, &v) == STRATA_ERR_LIMIT);
    CHECK(strata_now() - t0 < 0.5);
    CHECK(strstr(strata_last_error(ctx), "(at least") != NULL);
    /* a voxel size that fits */
    o.voxel_size = 0.5;
    CHECK_OK(ctx, strata_volume_from_heightfield(ctx, m, &o, &v));
    strata_volume_release(v);
    strata_context_set_memory_cap(ctx, 0);
    strata_geo_release(m);
}

static void expect_invalid(strata_context *ctx, const strata_geo *m, const strata_heightfield_opts *o,
                           const char *text) {
    strata_volume *v = NULL;
    strata_status s = strata_volume_from_heightfield(ctx, m, o, &v);
    if (s != STRATA_ERR_INVALID || !strstr(strata_last_error(ctx), text))
        fprintf(stderr, "expected '%s', got %s: %s\n", text, strata_status_name(s), strata_last_error(ctx));
    CHECK(s == STRATA_ERR_INVALID && v == NULL);
    CHECK(strstr(strata_last_error(ctx), text) != NULL);
}

static void test_refusals(strata_context *ctx) {
    strata_geo *m = terrain(ctx, 20, 10);
    strata_heightfield_opts o = {0};
    o.voxel_size = 0.5;
    expect_invalid(ctx, NULL, &o, "ground is NULL");
    expect_invalid(ctx, m, NULL, "options are NULL");
    strata_geo *cube = test_cube(ctx);
    expect_invalid(ctx, cube, &o, "the ground is not a regular XZ grid (");
    strata_geo_release(cube);
    /* a grid point moved sideways */
    strata_geo *bent = strata_geo_clone(m);
    if (bent) {
        strata_geo_P_write(bent)[3 * 17] += 0.3f;
        expect_invalid(ctx, bent, &o, "not a regular XZ grid (point 18 at x =");
        strata_geo_release(bent);
    }
    /* two cells whose first is covered twice over one half: a, b, c and a, b, d */
    {
        const float P[] = {0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 0, 1, 1, 0, 1, 2, 0, 1};
        const uint32_t T[] = {0, 3, 1, 0, 4, 1, 1, 4, 2, 2, 4, 5};
        strata_geo *twice = NULL;
        CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 6, T, 4, &twice));
        if (twice) expect_invalid(ctx, twice, &o, "cell (0, 0) at x = 0, z = 0 is not split into two triangles");
        strata_geo_release(twice);
    }
    strata_heightfield_opts bad = o;
    bad.voxel_size = 0;
    expect_invalid(ctx, m, &bad, "voxel size must be");
    bad = o;
    bad.has_bottom = 1;
    bad.bottom = -20;
    bad.depth = 3;
    expect_invalid(ctx, m, &bad, "not both");
    bad.depth = 0;
    bad.bottom = 100;
    expect_invalid(ctx, m, &bad, "is not below the lowest ground");
    bad = o;
    bad.has_min = bad.has_max = 1;
    bad.min[0] = 3; bad.min[1] = 0; bad.max[0] = 1; bad.max[1] = 2;
    expect_invalid(ctx, m, &bad, "the rectangle is empty");
    bad.min[0] = 30; bad.min[1] = 30; bad.max[0] = 40; bad.max[1] = 40;
    expect_invalid(ctx, m, &bad, "does not overlap the grid");
    bad = o;
    bad.band = 0.5;
    expect_invalid(ctx, m, &bad, "band must be");
    bad = o;
    bad.voxel_size = 50;
    expect_invalid(ctx, m, &bad, "is larger than the solid's largest extent");
    strata_geo_release(m);
}

/* the solid's inside is negative below the band: a CSG with a ball under the
 * ground removes it, and the result stays a valid level set */
static void test_inside(strata_context *ctx) {
    strata_geo *m = terrain(ctx, 40, 40);
    strata_heightfield_opts o = {0};
    o.voxel_size = 0.25;
    o.depth = 20;
    strata_volume *v = NULL, *ball = NULL, *cut = NULL;
    CHECK_OK(ctx, strata_volume_from_heightfield(ctx, m, &o, &v));
    double c[3] = {0, -10, 0};
    strata_geo *sphere = test_uv_sphere(ctx, c, 3, 24, 48, 0);
    strata_volume_opts so = {0.25, 0, 0, STRATA_FILL_CLOSED, 0};
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, sphere, &so, &ball));
    if (v && ball) {
        CHECK_OK(ctx, strata_volume_csg(ctx, v, ball, STRATA_CSG_SUBTRACT, 0, &cut));
        if (cut) CHECK(strata_volume_voxel_count(cut) > strata_volume_voxel_count(v));
        strata_to_mesh_opts mo = {0, 0, 0, NULL, 0, 0};
        strata_geo *a = NULL, *b = NULL;
        CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, &mo, &a));
        if (cut) CHECK_OK(ctx, strata_volume_to_mesh(ctx, cut, &mo, &b));
        if (a && b) CHECK(b->nfaces > a->nfaces); /* the cavity's surface */
        strata_geo_release(a);
        strata_geo_release(b);
    }
    strata_volume_release(cut);
    strata_volume_release(ball);
    strata_volume_release(v);
    strata_geo_release(sphere);
    strata_geo_release(m);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_threads();
    test_refusals(ctx);
    test_memory_cap(ctx);
    test_inside(ctx);
    test_stop(ctx);
    strata_context_release(ctx);
    return test_finish();
}
