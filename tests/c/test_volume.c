/* Tests of runtime/bridge/vdb.cpp: mesh -> level set -> mesh, argument checks,
 * memory estimates, interruption, .vdb round trips and determinism across
 * thread counts. Meshes are built here so the test depends on nothing else. */
#include "testutil.h"
#include "bridge/vdb.h"
#include "geo/geo.h"
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

/* UV sphere: two poles and nlat-1 rings of nlon points; every edge is shared
 * by two triangles (the seam wraps by index), so it is closed by construction.
 * Wound so that the signed volume is positive (normals out). */
static strata_geo *uv_sphere(strata_context *ctx, double r, int nlat, int nlon) {
    static const double origin[3] = {0, 0, 0};
    return test_uv_sphere(ctx, origin, r, nlat, nlon, 0);
}

/* Axis-aligned box from 8 points as quads (normals out); faces_used < 6 leaves it open. */
static strata_geo *box_quads(strata_context *ctx, const float lo[3], const float hi[3], int faces_used) {
    strata_geo *g = strata_geo_new(STRATA_MESH, 8);
    float *P = strata_geo_P_write(g);
    for (int i = 0; i < 8; i++) {
        P[3 * i] = (i & 1) ? hi[0] : lo[0];
        P[3 * i + 1] = (i & 2) ? hi[1] : lo[1];
        P[3 * i + 2] = (i & 4) ? hi[2] : lo[2];
    }
    static const uint32_t quads[6][4] = {
        {0, 2, 3, 1}, {4, 5, 7, 6}, /* z- z+ */
        {0, 1, 5, 4}, {2, 6, 7, 3}, /* y- y+ */
        {0, 4, 6, 2}, {1, 3, 7, 5}, /* x- x+ */
    };
    uint32_t fs[7];
    for (int f = 0; f <= faces_used; f++) fs[f] = (uint32_t)(4 * f);
    strata_status s = strata_geo_set_faces(ctx, g, (size_t)faces_used, fs, &quads[0][0], (size_t)faces_used * 4);
    if (s != STRATA_OK) { strata_geo_release(g); return NULL; }
    return g;
}

/* Hexagonal prism: two hexagons and six quads (exercises the triangulation path). */
static strata_geo *hex_prism(strata_context *ctx, double r, double h) {
    strata_geo *g = strata_geo_new(STRATA_MESH, 12);
    float *P = strata_geo_P_write(g);
    for (int i = 0; i < 6; i++) {
        double a = 2 * PI * i / 6;
        for (int k = 0; k < 2; k++) {
            float *p = P + 3 * (i + 6 * k);
            p[0] = (float)(r * cos(a)); p[1] = k ? (float)h : 0.0f; p[2] = (float)(r * sin(a));
        }
    }
    uint32_t fs[9], cp[6 + 6 + 24];
    size_t n = 0;
    fs[0] = 0;
    for (int i = 0; i < 6; i++) cp[n++] = (uint32_t)i;             /* bottom */
    fs[1] = (uint32_t)n;
    for (int i = 5; i >= 0; i--) cp[n++] = (uint32_t)(6 + i);      /* top, reversed */
    fs[2] = (uint32_t)n;
    for (int i = 0; i < 6; i++) {
        int j = (i + 1) % 6;
        cp[n++] = (uint32_t)i; cp[n++] = (uint32_t)(6 + i); cp[n++] = (uint32_t)(6 + j); cp[n++] = (uint32_t)j;
        fs[3 + i] = (uint32_t)n;
    }
    if (strata_geo_set_faces(ctx, g, 8, fs, cp, n) != STRATA_OK) { strata_geo_release(g); return NULL; }
    return g;
}

static int has_nan_normals(const strata_geo *g) { return strata_geo_has_nonfinite(g, 1); }

static void check_closed_mesh(strata_context *ctx, const strata_geo *m, double expect_volume, double rel_tol) {
    strata_edge_report r;
    CHECK_OK(ctx, strata_geo_edge_report(ctx, m, &r));
    CHECK(m->nfaces > 0);
    CHECK(r.open_edges == 0);
    CHECK(r.misoriented_edges == 0);
    CHECK(!has_nan_normals(m));
    CHECK(strata_geo_find(m, STRATA_POINT, "N") != NULL);
    double vol = strata_geo_signed_volume(m);
    CHECK(vol > 0);
    CHECK_NEAR(vol / expect_volume, 1.0, rel_tol);
}

static void test_sphere_round_trip(strata_context *ctx) {
    strata_geo *sphere = uv_sphere(ctx, 1.0, 48, 96);
    CHECK(sphere != NULL);
    double mesh_vol = strata_geo_signed_volume(sphere);
    CHECK_NEAR(mesh_vol, 4.0 / 3.0 * PI, 0.02);

    strata_volume_opts o = {0.04, 0, 0, STRATA_FILL_CLOSED, 0};
    double est_voxels = 0, est_bytes = 0;
    CHECK_OK(ctx, strata_volume_estimate(ctx, sphere, &o, &est_voxels, &est_bytes));
    strata_volume *v = NULL;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, sphere, &o, &v));
    CHECK(v != NULL);
    if (!v) { strata_geo_release(sphere); return; }
    uint64_t n = strata_volume_voxel_count(v);
    CHECK(n > 0);
    /* The estimate is an upper bound, but an honest one (not wildly high). */
    CHECK(est_voxels >= (double)n);
    CHECK(est_voxels < 3.0 * (double)n);
    CHECK(est_bytes >= (double)strata_volume_memory_bytes(v));
    CHECK_NEAR(strata_volume_voxel_size(v), 0.04, 1e-12);
    CHECK_NEAR(strata_volume_band(v), 3.0, 1e-12);
    CHECK(strata_volume_memory_bytes(v) > n * 4);

    /* Active voxels reach band * voxel beyond the surface (plus half a voxel of cell). */
    double mn[3], mx[3];
    strata_volume_bounds(v, mn, mx);
    for (int j = 0; j < 3; j++) {
        CHECK_NEAR(mn[j], -1.0 - 3 * 0.04, 0.04 * 1.5);
        CHECK_NEAR(mx[j], 1.0 + 3 * 0.04, 0.04 * 1.5);
    }

    strata_geo *m = NULL;
    strata_to_mesh_opts mo = {0, 0, 0, NULL, 0, 0};
    CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, &mo, &m));
    if (m) {
        check_closed_mesh(ctx, m, mesh_vol, 0.03);
        float bmin[3], bmax[3];
        strata_geo_bounds(m, bmin, bmax);
        for (int j = 0; j < 3; j++) { CHECK_NEAR(bmin[j], -1.0, 0.04); CHECK_NEAR(bmax[j], 1.0, 0.04); }
    }
    strata_geo_release(m);

    /* Adaptive meshing keeps it closed, consistently wound and smaller.
     * OpenVDB 10.0.1 merges about as far as it can for any adaptivity > 0 on
     * this sphere (348 faces; the volume shrinks ~6%), hence the loose bound. */
    strata_geo *ma = NULL;
    strata_to_mesh_opts mao = {0, 0.25, 0, NULL, 0, 0};
    CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, &mao, &ma));
    if (ma) {
        strata_edge_report r;
        CHECK_OK(ctx, strata_geo_edge_report(ctx, ma, &r));
        CHECK(r.open_edges == 0);
        CHECK(r.misoriented_edges == 0);
        CHECK(ma->nfaces < 23340);
        CHECK(strata_geo_signed_volume(ma) > 0);
        CHECK_NEAR(strata_geo_signed_volume(ma) / mesh_vol, 1.0, 0.10);
    }
    strata_geo_release(ma);

    /* A positive isovalue is a dilation: the volume grows. */
    strata_geo *md = NULL;
    strata_to_mesh_opts mdo = {0.05, 0, 0, NULL, 0, 0};
    CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, &mdo, &md));
    if (md) CHECK_NEAR(strata_geo_signed_volume(md), 4.0 / 3.0 * PI * pow(1.05, 3), 0.15);
    strata_geo_release(md);
    strata_to_mesh_opts bad_iso = {NAN, 0, 0, NULL, 0, 0}, bad_adapt = {0, 2, 0, NULL, 0, 0};
    CHECK(strata_volume_to_mesh(ctx, v, &bad_iso, &md) == STRATA_ERR_INVALID);
    CHECK(strata_volume_to_mesh(ctx, v, &bad_adapt, &md) == STRATA_ERR_INVALID);
    CHECK(md == NULL);

    /* retain / release */
    CHECK(strata_volume_retain(v) == v);
    strata_volume_release(v);
    strata_volume_release(NULL);
    strata_volume_release(v);
    strata_geo_release(sphere);
}

static void test_boxes(strata_context *ctx) {
    float lo[3] = {-1, -0.5f, 0}, hi[3] = {1, 0.5f, 3};
    strata_geo *box = box_quads(ctx, lo, hi, 6);
    CHECK(box != NULL);
    CHECK_NEAR(strata_geo_signed_volume(box), 6.0, 1e-9);
    strata_volume_opts o = {0.05, 2, 0, STRATA_FILL_CLOSED, 0};
    strata_volume *v = NULL;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, box, &o, &v));
    if (v) {
        CHECK_NEAR(strata_volume_band(v), 2.0, 1e-12);
        double mn[3], mx[3];
        strata_volume_bounds(v, mn, mx);
        for (int j = 0; j < 3; j++) {
            CHECK_NEAR(mn[j], lo[j] - 2 * 0.05, 0.05 * 1.5);
            CHECK_NEAR(mx[j], hi[j] + 2 * 0.05, 0.05 * 1.5);
        }
        strata_geo *m = NULL;
        CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, NULL, &m));
        if (m) check_closed_mesh(ctx, m, 6.0, 0.03);
        strata_geo_release(m);
    }
    strata_volume_release(v);

    /* Same box as 12 triangles: the same level set. */
    strata_geo *tris = NULL;
    CHECK_OK(ctx, strata_geo_triangulate(ctx, box, &tris));
    strata_volume *vt = NULL;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, tris, &o, &vt));
    if (vt) {
        strata_geo *m = NULL;
        CHECK_OK(ctx, strata_volume_to_mesh(ctx, vt, NULL, &m));
        if (m) check_closed_mesh(ctx, m, 6.0, 0.03);
        strata_geo_release(m);
    }
    strata_volume_release(vt);
    strata_geo_release(tris);

    /* Hexagons (6-gons) go through strata_geo_triangulate. */
    strata_geo *hex = hex_prism(ctx, 1.0, 2.0);
    CHECK(hex != NULL);
    double hex_vol = strata_geo_signed_volume(hex);
    CHECK_NEAR(hex_vol, 1.5 * sqrt(3.0) * 2.0, 1e-5);
    strata_volume *vh = NULL;
    strata_volume_opts oh = {0.05, 0, 0, STRATA_FILL_CLOSED, 0};
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, hex, &oh, &vh));
    if (vh) {
        strata_geo *m = NULL;
        CHECK_OK(ctx, strata_volume_to_mesh(ctx, vh, NULL, &m));
        if (m) check_closed_mesh(ctx, m, hex_vol, 0.03);
        strata_geo_release(m);
    }
    strata_volume_release(vh);
    strata_geo_release(hex);

    /* Open box: refused, naming an open edge. */
    strata_geo *open = box_quads(ctx, lo, hi, 5);
    strata_volume *vo = NULL;
    CHECK(strata_volume_from_mesh(ctx, open, &o, &vo) == STRATA_ERR_INVALID);
    CHECK(vo == NULL);
    CHECK(strstr(strata_last_error(ctx), "open edges") != NULL);
    CHECK(strstr(strata_last_error(ctx), "4 open edges") != NULL);
    strata_geo_release(open);
    strata_geo_release(box);
}

static void test_bad_voxels(strata_context *ctx) {
    float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    strata_geo *box = box_quads(ctx, lo, hi, 6);
    double bad[] = {NAN, 0.0, -1.0, 1.5, INFINITY};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        strata_volume_opts o = {bad[i], 0, 0, STRATA_FILL_CLOSED, 0};
        strata_volume *v = NULL;
        strata_clear_error(ctx);
        CHECK(strata_volume_from_mesh(ctx, box, &o, &v) == STRATA_ERR_INVALID);
        CHECK(v == NULL);
        CHECK(strstr(strata_last_error(ctx), "voxel") != NULL);
        double vox;
        CHECK(strata_volume_estimate(ctx, box, &o, &vox, NULL) == STRATA_ERR_INVALID);
    }
    strata_volume_opts bad_band = {0.1, 0.5, 0, STRATA_FILL_CLOSED, 0}, nan_band = {0.1, NAN, 0, STRATA_FILL_CLOSED, 0};
    strata_volume *v = NULL;
    CHECK(strata_volume_from_mesh(ctx, box, &bad_band, &v) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "band") != NULL);
    CHECK(strata_volume_from_mesh(ctx, box, &nan_band, &v) == STRATA_ERR_INVALID);
    CHECK(strata_volume_from_mesh(ctx, box, NULL, &v) == STRATA_ERR_INVALID);
    CHECK(strata_volume_from_mesh(ctx, NULL, &bad_band, &v) == STRATA_ERR_INVALID);

    /* Points only, NaN positions. */
    strata_geo *pts = strata_geo_new(STRATA_POINTS, 3);
    strata_volume_opts ok = {0.1, 0, 0, STRATA_FILL_CLOSED, 0};
    CHECK(strata_volume_from_mesh(ctx, pts, &ok, &v) == STRATA_ERR_INVALID);
    strata_geo_release(pts);
    strata_geo *nanbox = strata_geo_clone(box);
    strata_geo_P_write(nanbox)[4] = NAN;
    CHECK(strata_volume_from_mesh(ctx, nanbox, &ok, &v) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "NaN") != NULL);
    strata_geo_release(nanbox);
    strata_geo_release(box);
}

static void test_memory_cap(strata_context *ctx) {
    float lo[3] = {-500, -500, -500}, hi[3] = {500, 500, 500};
    strata_geo *big = box_quads(ctx, lo, hi, 6);
    uint64_t old_cap = strata_context_memory_cap(ctx);
    /* the cap counts what the process holds already: leave 64 MiB of room */
    const double room = (double)((uint64_t)64 << 20), slack = (double)((uint64_t)1 << 20);
    strata_context_set_memory_cap(ctx, strata_memory_in_use() + ((uint64_t)64 << 20));
    strata_volume_opts o = {0.01, 0, 0, STRATA_FILL_CLOSED, 0};
    strata_volume *v = NULL;
    double t0 = strata_now();
    CHECK(strata_volume_from_mesh(ctx, big, &o, &v) == STRATA_ERR_LIMIT);
    CHECK(strata_now() - t0 < 0.5);
    CHECK(v == NULL);
    const char *msg = strata_last_error(ctx);
    CHECK(strstr(msg, "memory cap") != NULL);
    CHECK(strstr(msg, "in use") != NULL);
    CHECK(strstr(msg, "voxels") != NULL);
    CHECK(strstr(msg, "smallest voxel size that fits is") != NULL);
    /* The suggested size really fits in the room left (and a smaller one does not). */
    const char *p = strstr(msg, "fits is ");
    double fit = p ? atof(p + 8) : 0;
    CHECK(fit > 0.01);
    double bytes = 0;
    strata_volume_opts of = {fit * 1.001, 0, 0, STRATA_FILL_CLOSED, 0};
    CHECK_OK(ctx, strata_volume_estimate(ctx, big, &of, NULL, &bytes));
    CHECK(bytes <= room + slack);
    of.voxel_size = fit * 0.95;
    CHECK_OK(ctx, strata_volume_estimate(ctx, big, &of, NULL, &bytes));
    CHECK(bytes > room + slack);
    strata_context_set_memory_cap(ctx, old_cap);
    strata_geo_release(big);
}

static int stop_at_30(void *user, const char *what, double f) {
    int *calls = user;
    ++*calls;
    return f >= 0.3;
}

static void test_interrupt(strata_context *ctx) {
    strata_geo *sphere = uv_sphere(ctx, 1.0, 24, 48);
    int calls = 0;
    strata_context_set_progress(ctx, stop_at_30, &calls);
    strata_volume_opts o = {0.05, 0, 0, STRATA_FILL_CLOSED, 0};
    strata_volume *v = NULL;
    CHECK(strata_volume_from_mesh(ctx, sphere, &o, &v) == STRATA_ERR_INTERRUPTED);
    CHECK(v == NULL);
    CHECK(calls >= 2); /* interrupted inside OpenVDB, not at the 0% report */
    CHECK(strstr(strata_last_error(ctx), "volume.from_mesh") != NULL);
    strata_context_set_progress(ctx, NULL, NULL);
    strata_geo_release(sphere);
}

static int files_equal(const char *a, const char *b) {
    FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
    int same = fa && fb;
    while (same) {
        int ca = fgetc(fa), cb = fgetc(fb);
        if (ca != cb) same = 0;
        if (ca == EOF || cb == EOF) break;
    }
    if (fa) fclose(fa);
    if (fb) fclose(fb);
    return same;
}

static void test_files(strata_context *ctx) {
    strata_geo *sphere = uv_sphere(ctx, 1.0, 24, 48);
    strata_volume_opts o = {0.05, 2.5, 0, STRATA_FILL_CLOSED, 0};
    strata_volume *v = NULL;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, sphere, &o, &v));
    const char *path = test_path("sphere.vdb");
    const char *path2 = test_path("sphere2.vdb");
    CHECK_OK(ctx, strata_volume_save(ctx, v, path));
    CHECK_OK(ctx, strata_volume_save(ctx, v, path2));
    CHECK(files_equal(path, path2)); /* deterministic bytes (UUID from content) */
    CHECK_OK(ctx, strata_volume_save(ctx, v, path)); /* overwrite in place */
    strata_volume *w = NULL;
    CHECK_OK(ctx, strata_volume_load(ctx, path, &w));
    if (w && v) {
        CHECK(strata_volume_voxel_count(w) == strata_volume_voxel_count(v));
        uint64_t ha, hb;
        CHECK(strata_volume_hash(ctx, w, &ha) == STRATA_OK && strata_volume_hash(ctx, v, &hb) == STRATA_OK && ha == hb);
        CHECK_NEAR(strata_volume_voxel_size(w), 0.05, 1e-12);
        CHECK_NEAR(strata_volume_band(w), 2.5, 1e-12);
        strata_geo *a = NULL, *b = NULL;
        CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, NULL, &a));
        CHECK_OK(ctx, strata_volume_to_mesh(ctx, w, NULL, &b));
        if (a && b) CHECK(strata_geo_hash(ctx, a, &ha) == STRATA_OK && strata_geo_hash(ctx, b, &hb) == STRATA_OK && ha == hb);
        strata_geo_release(a);
        strata_geo_release(b);
    }
    strata_volume_release(w);

    /* Hostile files: missing, garbage, truncated; each error names the file. */
    w = NULL;
    CHECK(strata_volume_load(ctx, test_path("missing.vdb"), &w) == STRATA_ERR_IO);
    CHECK(strstr(strata_last_error(ctx), "missing.vdb") != NULL);
    const char garbage[] = "this is not a volume, just text\n";
    const char *gp = test_write("garbage.vdb", garbage, sizeof garbage);
    CHECK(strata_volume_load(ctx, gp, &w) == STRATA_ERR_PARSE);
    CHECK(strstr(strata_last_error(ctx), "garbage.vdb") != NULL);
    CHECK(w == NULL);
    FILE *f = fopen(path, "rb");
    unsigned char head[200];
    size_t got = f ? fread(head, 1, sizeof head, f) : 0;
    if (f) fclose(f);
    const size_t cuts[] = {10, 40, got};
    for (size_t i = 0; i < 3; i++) {
        const char *tp = test_write("truncated.vdb", head, cuts[i]);
        strata_status s = strata_volume_load(ctx, tp, &w);
        CHECK(s != STRATA_OK);
        CHECK(strstr(strata_last_error(ctx), "truncated.vdb") != NULL);
        CHECK(w == NULL);
    }
    /* Cut anywhere, a file must be refused (OpenVDB alone would trust the
     * sizes it reads and copy gigabytes before failing). */
    size_t whole_len = 0;
    unsigned char *whole = test_slurp(path, &whole_len);
    CHECK(whole != NULL && whole_len > 1000);
    for (int k = 1; whole && k < 8; k++) {
        const char *tp = test_write("cut.vdb", whole, whole_len * (size_t)k / 8);
        CHECK(strata_volume_load(ctx, tp, &w) != STRATA_OK);
        CHECK(strstr(strata_last_error(ctx), "cut.vdb") != NULL);
        CHECK(w == NULL);
    }
    free(whole);
    /* Saving into a missing directory fails cleanly. */
    CHECK(strata_volume_save(ctx, v, "/nonexistent-dir/x.vdb") != STRATA_OK);
    strata_volume_release(v);
    strata_geo_release(sphere);
}

static void test_threads(void) {
    strata_context *c1 = strata_context_new(), *c2 = strata_context_new();
    strata_context_set_threads(c1, 1);
    strata_context_set_threads(c2, 2);
    strata_geo *sphere = uv_sphere(c1, 1.0, 48, 96);
    float lo[3] = {0.3f, -1.4f, -0.2f}, hi[3] = {1.7f, 1.2f, 0.6f};
    strata_geo *box = box_quads(c1, lo, hi, 6);
    strata_geo *shapes[2] = {sphere, box};
    for (int k = 0; k < 2; k++) {
        strata_volume_opts o = {0.025, 0, 0, STRATA_FILL_CLOSED, 0};
        strata_volume *v1 = NULL, *v2 = NULL;
        CHECK_OK(c1, strata_volume_from_mesh(c1, shapes[k], &o, &v1));
        CHECK_OK(c2, strata_volume_from_mesh(c2, shapes[k], &o, &v2));
        if (!v1 || !v2) { strata_volume_release(v1); strata_volume_release(v2); continue; }
        CHECK(strata_volume_voxel_count(v1) == strata_volume_voxel_count(v2));
        uint64_t ha, hb;
        CHECK(strata_volume_hash(c2, v1, &ha) == STRATA_OK && strata_volume_hash(c2, v2, &hb) == STRATA_OK && ha == hb);
        for (int a = 0; a < 2; a++) {
            strata_to_mesh_opts mo = {0, a ? 0.4 : 0, 0, NULL, 0, 0};
            strata_geo *m1 = NULL, *m2 = NULL;
            CHECK_OK(c1, strata_volume_to_mesh(c1, v1, &mo, &m1));
            CHECK_OK(c2, strata_volume_to_mesh(c2, v1, &mo, &m2));
            if (m1 && m2) {
                CHECK(m1->nfaces == m2->nfaces);
                CHECK(strata_geo_hash(c2, m1, &ha) == STRATA_OK && strata_geo_hash(c2, m2, &hb) == STRATA_OK && ha == hb);
            }
            strata_geo_release(m1);
            strata_geo_release(m2);
        }
        strata_volume_release(v1);
        strata_volume_release(v2);
    }
    strata_geo_release(sphere);
    strata_geo_release(box);
    strata_context_release(c1);
    strata_context_release(c2);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_sphere_round_trip(ctx);
    test_boxes(ctx);
    test_bad_voxels(ctx);
    test_memory_cap(ctx);
    test_interrupt(ctx);
    test_files(ctx);
    test_threads();
    strata_context_release(ctx);
    return test_finish();
}
