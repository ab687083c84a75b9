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
    test_features(ctx);
    test_malformed(ctx);
    test_atomic(ctx);
    test_dispatch(ctx);
    test_oom(ctx);
    strata_context_release(ctx);
    return test_finish();
}
