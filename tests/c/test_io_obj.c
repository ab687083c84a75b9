/* OBJ reader/writer: round trips, determinism, locale, hostile input, atomic output,
 * and strata_load / strata_save dispatch. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/io.h"
#include <dirent.h>
#include <locale.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* The unit cube with point colours, point uvs and a face group. */
static strata_geo *cube(strata_context *ctx) {
    strata_geo *g = test_cube(ctx);
    if (!g) return NULL;
    const float *P = strata_geo_P(g);
    float *cd = strata_geo_add(ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    float *uv = strata_geo_add(ctx, g, STRATA_POINT, "uv", STRATA_FLOAT, 2);
    for (int i = 0; i < 8; i++) {
        cd[3 * i] = i / 7.0f; cd[3 * i + 1] = 0.25f; cd[3 * i + 2] = 1.0f - i / 9.0f;
        uv[2 * i] = P[3 * i] * 0.5f + 0.1f; uv[2 * i + 1] = P[3 * i + 1] * 0.3f + P[3 * i + 2] * 0.01f;
    }
    int32_t *top = strata_geo_add(ctx, g, STRATA_FACE, "group:top", STRATA_INT, 1);
    top[3] = 1;
    return g;
}

static int same_floats(const strata_attr *a, const strata_attr *b) {
    if (!a || !b || a->data->bytes != b->data->bytes || a->components != b->components) return 0;
    return memcmp(a->data->data, b->data->data, a->data->bytes) == 0;
}

static int count_tmp_files(const char *dir) {
    DIR *d = opendir(dir);
    if (!d) return 0;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strstr(e->d_name, ".tmp.")) n++;
    closedir(d);
    return n;
}

static void test_round_trip(strata_context *ctx) {
    strata_geo *g = cube(ctx), *r = NULL;
    CHECK(g != NULL);
    const char *path = test_path("cube.obj");
    CHECK_OK(ctx, strata_obj_write(ctx, g, path));
    CHECK_OK(ctx, strata_obj_read(ctx, path, &r));
    if (!r) { strata_geo_release(g); return; }
    CHECK(r->kind == STRATA_MESH);
    CHECK(r->npoints == 8 && r->nfaces == 6 && r->ncorners == 24);
    CHECK(same_floats(strata_geo_find(g, STRATA_POINT, "P"), strata_geo_find(r, STRATA_POINT, "P")));
    CHECK(same_floats(strata_geo_find(g, STRATA_POINT, "Cd"), strata_geo_find(r, STRATA_POINT, "Cd")));
    CHECK(same_floats(strata_geo_find(g, STRATA_POINT, "uv"), strata_geo_find(r, STRATA_POINT, "uv")));
    CHECK(memcmp(strata_geo_corners(g), strata_geo_corners(r), 24 * 4) == 0);
    const strata_attr *top = strata_geo_find(r, STRATA_FACE, "group:top");
    CHECK(top && ((const int32_t *)top->data->data)[3] == 1 && ((const int32_t *)top->data->data)[2] == 0);
    strata_geo_release(r);

    /* byte-identical output for two writes */
    const char *path2 = test_path("cube2.obj");
    CHECK_OK(ctx, strata_obj_write(ctx, g, path2));
    size_t n1, n2;
    unsigned char *a = test_slurp(path, &n1), *b = test_slurp(path2, &n2);
    CHECK(a && b && n1 == n2 && memcmp(a, b, n1) == 0);
    free(a);
    free(b);

    /* per-corner uvs and normals stay per corner */
    strata_geo *v = strata_geo_clone(g);
    strata_geo_remove(v, STRATA_POINT, "uv");
    float *uv = strata_geo_add(ctx, v, STRATA_VERTEX, "uv", STRATA_FLOAT, 2);
    float *N = strata_geo_add(ctx, v, STRATA_VERTEX, "N", STRATA_FLOAT, 3);
    for (int c = 0; c < 24; c++) {
        uv[2 * c] = (float)(c % 4) * 0.25f; uv[2 * c + 1] = (float)(c / 4) / 6.0f;
        N[3 * c] = 0; N[3 * c + 1] = (float)(c / 4) - 2.5f; N[3 * c + 2] = 1;
    }
    const char *pv = test_path("vertex.obj");
    CHECK_OK(ctx, strata_obj_write(ctx, v, pv));
    CHECK_OK(ctx, strata_obj_read(ctx, pv, &r));
    if (r) {
        CHECK(same_floats(strata_geo_find(v, STRATA_VERTEX, "uv"), strata_geo_find(r, STRATA_VERTEX, "uv")));
        CHECK(same_floats(strata_geo_find(v, STRATA_VERTEX, "N"), strata_geo_find(r, STRATA_VERTEX, "N")));
        CHECK(strata_geo_find(r, STRATA_POINT, "uv") == NULL);
        strata_geo_release(r);
    }
    strata_geo_release(v);

    /* locale: a decimal comma locale must not leak into the file */
    if (setlocale(LC_NUMERIC, "de_DE.UTF-8")) {
        const char *pl = test_path("locale.obj");
        CHECK_OK(ctx, strata_obj_write(ctx, g, pl));
        setlocale(LC_NUMERIC, "C");
        size_t n;
        unsigned char *t = test_slurp(pl, &n);
        CHECK(t && strchr((char *)t, ',') == NULL && strstr((char *)t, "0.25") != NULL);
        free(t);
    } else {
        printf("skip: de_DE.UTF-8 locale not installed\n");
    }
    strata_geo_release(g);
}

static void test_features(strata_context *ctx) {
    const char *text =
        "# comment\r\n"
        "mtllib x.mtl\r\n"
        "o thing\r\n"
        "v 0 0 0 1 0 0\r\n"
        "v 1 0 0 0 1 0\n"
        "v 1 1 0 0 0 1\n"
        "v 0 1 0   1 1 1  # trailing comment\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
        "vn 0 0 1\n"
        "g a b\n"
        "usemtl m\n"
        "s off\n"
        "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
        "g b\n"
        "f -4//-1 -2//-1 -1//-1\n"
        "g\n"
        "f 1 3 4\n";
    const char *path = test_write("features.obj", text, strlen(text));
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_obj_read(ctx, path, &g));
    if (!g) return;
    CHECK(g->npoints == 4 && g->nfaces == 3 && g->ncorners == 10);
    CHECK(strata_geo_face_size(g, 0) == 4);
    const uint32_t *cp = strata_geo_corners(g);
    CHECK(cp[4] == 0 && cp[5] == 2 && cp[6] == 3);
    const strata_attr *cd = strata_geo_find(g, STRATA_POINT, "Cd");
    CHECK(cd && ((const float *)cd->data->data)[4] == 1.0f);
    /* the last faces have no uv: uv becomes a vertex attribute */
    const strata_attr *uv = strata_geo_find(g, STRATA_VERTEX, "uv");
    CHECK(uv && ((const float *)uv->data->data)[4] == 1.0f && ((const float *)uv->data->data)[5] == 1.0f);
    const strata_attr *ga = strata_geo_find(g, STRATA_FACE, "group:a"), *gb = strata_geo_find(g, STRATA_FACE, "group:b");
    CHECK(ga && gb);
    if (ga && gb) {
        const int32_t *a = ga->data->data, *b = gb->data->data;
        CHECK(a[0] == 1 && a[1] == 0 && a[2] == 0 && b[0] == 1 && b[1] == 1 && b[2] == 0);
    }
    strata_geo_release(g);

    /* points only -> a point cloud */
    const char *pts = "v 1 2 3\nv 4 5 6\n";
    CHECK_OK(ctx, strata_obj_read(ctx, test_write("points.obj", pts, strlen(pts)), &g));
    CHECK(g && g->kind == STRATA_POINTS && g->npoints == 2 && strata_geo_P(g)[5] == 6.0f);
    strata_geo_release(g);
}

static void expect_fail(strata_context *ctx, const char *name, const char *text, size_t len, const char *where) {
    strata_geo *g = (strata_geo *)1;
    const char *path = test_write(name, text, len);
    strata_status s = strata_obj_read(ctx, path, &g);
    const char *msg = strata_last_error(ctx);
    int ok = s != STRATA_OK && g == NULL && strstr(msg, path) != NULL && strstr(msg, where) != NULL;
    if (!ok) fprintf(stderr, "%s: status %s, message '%s' (expected '%s')\n", name, strata_status_name(s), msg, where);
    CHECK(ok);
}

static void test_malformed(strata_context *ctx) {
    const char *tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    char buf[512];
    struct { const char *name, *tail, *where; } cases[] = {
        {"range.obj", "f 1 2 4\n", ":4: vertex index 4 out of range"},
        {"zero.obj", "f 0 1 2\n", ":4: index 0"},
        {"few.obj", "f 1 2\n", ":4: face has too few corners"},
        {"negative.obj", "f -1 -2 -9\n", ":4: vertex index -9 out of range"},
        {"vt.obj", "vt 0 0\nf 1/1 2/2 3/1\n", ":5: texture coordinate index 2 out of range"},
        {"mixed.obj", "vt 0 0\nf 1/1 2 3\n", ":5: face corners mix"},
        {"huge_index.obj", "f 99999999999999999999 1 2\n", ":4: face index out of range"},
        {"nan.obj", "v nan 0 0\n", ":4: NaN"},
        {"inf.obj", "v 0 inf 0\n", ":4: number is infinite"},
        {"absurd.obj", "v 0 0 1e400\n", ":4: number is infinite or out of range"},
        {"float_range.obj", "v 0 0 1e39\n", ":4: number is infinite or out of range"},
        /* just past halfway from FLT_MAX to 2^128: rounds to infinity */
        {"float_edge.obj", "v 0 0 3.4028236e38\n", ":4: number is infinite or out of range"},
        {"badnum.obj", "v 0 0 1.5x\n", ":4: bad number"},
        {"vcount.obj", "v 0 0\n", ":4: 'v' needs"},
        {"garbage_face.obj", "f 1 2 3x\n", ":4: bad face corner"},
        {"slash.obj", "f 1/ 2/ 3/\n", ":4: bad face index"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        snprintf(buf, sizeof buf, "%s%s", tri, cases[i].tail);
        expect_fail(ctx, cases[i].name, buf, strlen(buf), cases[i].where);
    }
    const char nul[] = "v 0 0 0\nv 1\0 0 0\n";
    expect_fail(ctx, "nul.obj", nul, sizeof nul - 1, ":2: NUL byte");
    strata_geo *g = NULL;
    CHECK(strata_obj_read(ctx, test_path("does-not-exist.obj"), &g) == STRATA_ERR_IO && g == NULL);
}

static void test_atomic(strata_context *ctx) {
    strata_geo *g = cube(ctx);
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", test_path("x"));
    *strrchr(dir, '/') = 0;
    char bad[1100];
    snprintf(bad, sizeof bad, "%s/no-such-dir/out.obj", dir);
    CHECK(strata_obj_write(ctx, g, bad) == STRATA_ERR_IO);
    CHECK(strstr(strata_last_error(ctx), "no-such-dir") != NULL);
    CHECK(strata_save(ctx, g, bad, NULL) == STRATA_ERR_IO);
    /* a failed write leaves the previous file intact and no temporary behind */
    const char *path = test_path("keep.obj");
    CHECK_OK(ctx, strata_save(ctx, g, path, NULL));
    size_t n1, n2;
    unsigned char *before = test_slurp(path, &n1);
    strata_geo *nan = strata_geo_clone(g);
    strata_geo_P_write(nan)[7] = NAN;
    CHECK(strata_save(ctx, nan, path, NULL) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "'P'") != NULL && strstr(strata_last_error(ctx), "element 2") != NULL);
    CHECK(strata_obj_write(ctx, nan, path) == STRATA_ERR_INVALID);
    unsigned char *after = test_slurp(path, &n2);
    CHECK(before && after && n1 == n2 && memcmp(before, after, n1) == 0);
    CHECK(count_tmp_files(dir) == 0);
    free(before);
    free(after);
    strata_geo_release(nan);
    strata_geo_release(g);
}

static void test_dispatch(strata_context *ctx) {
    strata_geo *g = cube(ctx), *r = NULL;
    const char *up = test_path("UPPER.OBJ");
    CHECK_OK(ctx, strata_save(ctx, g, up, NULL));
    CHECK_OK(ctx, strata_load(ctx, up, &r));
    CHECK(r && r->nfaces == 6);
    strata_geo_release(r);
    r = NULL;
    CHECK(strata_load(ctx, test_path("mesh.stl"), &r) == STRATA_ERR_INVALID && r == NULL);
    CHECK(strstr(strata_last_error(ctx), ".obj") && strstr(strata_last_error(ctx), ".glb") &&
          strstr(strata_last_error(ctx), "mesh.stl"));
    CHECK(strata_save(ctx, g, test_path("mesh.fbx"), NULL) == STRATA_ERR_INVALID);
    strata_geo_release(g);
}

/* A displaced 300 x 300 grid (90601 points, 180000 triangles: several
 * batches of the writer's chunks) with full-precision noise in P, uv, N and
 * Cd, so most values need 8 or 9 digits, some tiny, huge and negative-zero
 * values, two face groups changing every few faces, and a polygon of 20000
 * corners that spans chunks. */
static strata_geo *noisy_mesh(strata_context *ctx) {
    strata_grid_opts o = {{10, 10}, {300, 300}, {0, 0, 0}};
    strata_geo *grid = NULL;
    if (strata_grid(ctx, &o, &grid)) return NULL;
    size_t np = grid->npoints, ring = 20000, nf = grid->nfaces + 1;
    uint32_t *fs = malloc((nf + 1) * 4), *cp = malloc((grid->ncorners + ring) * 4);
    memcpy(fs, strata_geo_face_start(grid), (grid->nfaces + 1) * 4);
    memcpy(cp, strata_geo_corners(grid), grid->ncorners * 4);
    for (size_t i = 0; i < ring; i++) cp[grid->ncorners + i] = (uint32_t)(i * 4 % np);
    fs[nf] = (uint32_t)(grid->ncorners + ring);
    strata_geo *g = strata_geo_new(STRATA_MESH, np);
    float *P = strata_geo_P_write(g);
    memcpy(P, strata_geo_P(grid), np * 12);
    CHECK_OK(ctx, strata_geo_set_faces(ctx, g, nf, fs, cp, grid->ncorners + ring));
    free(fs);
    free(cp);
    strata_geo_release(grid);
    float *uv = strata_geo_add(ctx, g, STRATA_POINT, "uv", STRATA_FLOAT, 2);
    float *N = strata_geo_add(ctx, g, STRATA_POINT, "N", STRATA_FLOAT, 3);
    float *cd = strata_geo_add(ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    for (size_t i = 0; i < np; i++) {
        P[3 * i + 1] = 3.0f * strata_rng_float(1, 1, i) - 1.5f;
        P[3 * i] += 1e-3f * strata_rng_float(1, 2, i);
        for (int j = 0; j < 2; j++) uv[2 * i + j] = strata_rng_float(1, 3 + (uint64_t)j, i);
        for (int j = 0; j < 3; j++) N[3 * i + j] = 2.0f * strata_rng_float(1, 5 + (uint64_t)j, i) - 1.0f;
        for (int j = 0; j < 3; j++) cd[3 * i + j] = strata_rng_float(1, 8 + (uint64_t)j, i);
    }
    P[0] = 3.4028235e38f; P[1] = -0.0f; P[2] = 1.4e-45f;
    uv[0] = 1e-7f; N[0] = -1.17549435e-38f; cd[0] = 0.1f;
    int32_t *ga = strata_geo_add(ctx, g, STRATA_FACE, "group:rock", STRATA_INT, 1);
    int32_t *gb = strata_geo_add(ctx, g, STRATA_FACE, "group:path", STRATA_INT, 1);
    for (size_t f = 0; f < nf; f++) { ga[f] = f / 7 % 2; gb[f] = f / 5 % 3 == 0; }
    return g;
}

static void test_bit_identical(strata_context *ctx) {
    strata_geo *g = noisy_mesh(ctx), *r = NULL;
    CHECK(g != NULL);
    if (!g) return;
    int old_threads = strata_context_threads(ctx);
    const char *p1 = test_path("noisy1.obj"), *p2 = test_path("noisy2.obj");
    CHECK_OK(ctx, strata_context_set_threads(ctx, 1));
    CHECK_OK(ctx, strata_obj_write(ctx, g, p1));
    CHECK_OK(ctx, strata_context_set_threads(ctx, 2));
    CHECK_OK(ctx, strata_obj_write(ctx, g, p2));
    strata_context_set_threads(ctx, old_threads);
    size_t n1 = 0, n2 = 0;
    unsigned char *a = test_slurp(p1, &n1), *b = test_slurp(p2, &n2);
    CHECK(a && b && n1 > (10u << 20) && n1 == n2 && memcmp(a, b, n1) == 0);
    /* the 20000-gon is one line; the groups are written where they change */
    CHECK(a && strstr((char *)a, "\ng rock path\nf ") != NULL && strstr((char *)a, "\ng\nf ") != NULL);
    free(a);
    free(b);
    CHECK_OK(ctx, strata_obj_read(ctx, p1, &r));
    if (r) {
        CHECK(r->npoints == g->npoints && r->nfaces == g->nfaces && r->ncorners == g->ncorners);
        const char *names[] = {"P", "uv", "N", "Cd"};
        for (int i = 0; i < 4; i++) {
            int same = same_floats(strata_geo_find(g, STRATA_POINT, names[i]), strata_geo_find(r, STRATA_POINT, names[i]));
            if (!same) fprintf(stderr, "noisy mesh: '%s' differs after the round trip\n", names[i]);
            CHECK(same);
        }
        CHECK(memcmp(strata_geo_corners(g), strata_geo_corners(r), g->ncorners * 4) == 0);
        CHECK(memcmp(strata_geo_face_start(g), strata_geo_face_start(r), (g->nfaces + 1) * 4) == 0);
        const char *groups[] = {"group:rock", "group:path"};
        for (int i = 0; i < 2; i++) {
            const strata_attr *x = strata_geo_find(g, STRATA_FACE, groups[i]), *y = strata_geo_find(r, STRATA_FACE, groups[i]);
            CHECK(y && memcmp(x->data->data, y->data->data, x->data->bytes) == 0);
        }
        strata_geo_release(r);
    }
    strata_geo_release(g);

    /* a closed curve of 30000 points: one `l` line across chunks */
    size_t n = 30000;
    strata_geo *c = strata_geo_new(STRATA_CURVE, n);
    c->closed = 1;
    float *P = strata_geo_P_write(c);
    for (size_t i = 0; i < 3 * n; i++) P[i] = (float)i * 0.5f;
    const char *pc = test_path("curve.obj");
    CHECK_OK(ctx, strata_context_set_threads(ctx, 2));
    CHECK_OK(ctx, strata_obj_write(ctx, c, pc));
    strata_context_set_threads(ctx, old_threads);
    unsigned char *t = test_slurp(pc, &n1);
    char *l = t ? strstr((char *)t, "\nl 1 2 3 ") : NULL;
    CHECK(l != NULL);
    if (l) {
        size_t k = 2;
        int ok = 1;
        for (size_t i = 0; i < n && ok; i++) {
            char want[24];
            int len = snprintf(want, sizeof want, " %zu", i + 1);
            ok = memcmp(l + k, want, (size_t)len) == 0;
            k += (size_t)len;
        }
        CHECK(ok && strcmp(l + k, " 1\n") == 0);
    }
    free(t);
    strata_geo_release(c);
}

/* reads the OBJ at path user: a success must be the whole cube */
static strata_status read_op(strata_context *ctx, void *user) {
    strata_geo *r = NULL;
    strata_status s = strata_obj_read(ctx, user, &r);
    if (s == STRATA_OK) CHECK(r && r->nfaces == 6);
    strata_geo_release(r);
    return s;
}

typedef struct write_job { const strata_geo *g; const char *path; } write_job;

static strata_status write_op(strata_context *ctx, void *user) {
    const write_job *job = user;
    return strata_obj_write(ctx, job->g, job->path);
}

/* Running out of memory at any allocation is an error, never a crash or leak. */
static void test_oom(strata_context *ctx) {
    strata_geo *g = cube(ctx);
    const char *path = test_path("oom.obj");
    CHECK_OK(ctx, strata_obj_write(ctx, g, path));
    CHECK(test_survives_oom(ctx, 399, read_op, (void *)path));
    write_job job = {g, path};
    CHECK(test_survives_oom(ctx, 399, write_op, &job));
    strata_geo_release(g);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, NULL, NULL);
    test_round_trip(ctx);
    test_bit_identical(ctx);
    test_features(ctx);
    test_malformed(ctx);
    test_atomic(ctx);
    test_dispatch(ctx);
    test_oom(ctx);
    strata_context_release(ctx);
    return test_finish();
}
