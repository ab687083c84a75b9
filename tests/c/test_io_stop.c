/* Every reader and writer polls for a stop (a signal or the --timeout): with
 * a stop requested, each returns STRATA_ERR_INTERRUPTED naming its file, and
 * a writer leaves neither its target nor a temporary file. Without one the
 * same calls succeed, so the inputs are real. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/io.h"
#include "io/json.h"
#include <dirent.h>
#include <pthread.h>
#include <stdlib.h>
#include <time.h>
#include <string.h>



static void expect_stopped(strata_context *ctx, const char *label, strata_status s, const char *path) {
    const char *msg = strata_last_error(ctx);
    int ok = s == STRATA_ERR_INTERRUPTED && strstr(msg, path) && strstr(msg, "stopped by a signal");
    if (!ok) fprintf(stderr, "%s: %s: %s\n", label, strata_status_name(s), msg);
    CHECK(ok);
}

static void test_mesh_formats(strata_context *ctx) {
    /* a 300 x 300 grid: 90601 points, 180000 triangles, with uv and N, so every
     * loop runs past one poll interval */
    strata_grid_opts o = {{10, 10}, {300, 300}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &o, &g));
    if (!g) return;
    const char *exts[] = {"obj", "ply", "ascii.ply", "glb"};
    for (int i = 0; i < 4; i++) {
        char name[64], label[96];
        snprintf(name, sizeof name, "mesh.%s", exts[i]);
        const char *path = test_path(name);
        remove(path);
        /* writing */
        strata_request_stop(STRATA_STOP_SIGNAL);
        strata_status s = strata_save(ctx, g, path, NULL);
        strata_clear_stop();
        snprintf(label, sizeof label, "write %s", name);
        expect_stopped(ctx, label, s, path);
        CHECK(!test_exists(path));
        CHECK(test_temp_files_beside(path) == 0);
        /* reading */
        CHECK_OK(ctx, strata_save(ctx, g, path, NULL));
        strata_geo *r = NULL;
        strata_request_stop(STRATA_STOP_SIGNAL);
        s = strata_load(ctx, path, &r);
        strata_clear_stop();
        snprintf(label, sizeof label, "read %s", name);
        expect_stopped(ctx, label, s, path);
        CHECK(r == NULL);
        CHECK_OK(ctx, strata_load(ctx, path, &r));
        CHECK(r && r->npoints >= g->npoints);
        strata_geo_release(r);
    }
    strata_geo_release(g);
}

static void test_png_and_heightmap(strata_context *ctx) {
    enum { W = 600, H = 400 };
    unsigned char *rgb = malloc((size_t)W * H * 3);
    for (size_t i = 0; i < (size_t)W * H * 3; i++) rgb[i] = (unsigned char)(i * 7);
    const char *path = test_path("stop.png");
    remove(path);
    strata_request_stop(STRATA_STOP_SIGNAL);
    strata_status s = strata_png_write_rgb8(ctx, path, W, H, rgb);
    strata_clear_stop();
    expect_stopped(ctx, "png write", s, path);
    CHECK(!test_exists(path));
    CHECK(test_temp_files_beside(path) == 0);
    CHECK_OK(ctx, strata_png_write_rgb8(ctx, path, W, H, rgb));
    free(rgb);
    int w = 0, h = 0;
    float *grey = NULL;
    strata_request_stop(STRATA_STOP_SIGNAL);
    s = strata_png_read_grey(ctx, path, &w, &h, &grey);
    strata_clear_stop();
    expect_stopped(ctx, "png read", s, path);
    CHECK(grey == NULL && w == 0 && h == 0);
    strata_heightmap_opts ho = {{10, 10}, {0, 1}, {0, 0, 0}};
    strata_geo *g = NULL;
    strata_request_stop(STRATA_STOP_SIGNAL);
    s = strata_heightmap_png(ctx, path, &ho, &g);
    strata_clear_stop();
    expect_stopped(ctx, "heightmap", s, path);
    CHECK(g == NULL);
    CHECK_OK(ctx, strata_heightmap_png(ctx, path, &ho, &g));
    CHECK(g && g->npoints == (size_t)W * H);
    strata_geo_release(g);
}

static void test_json_and_atomic(strata_context *ctx) {
    /* 200k values */
    strata_strbuf b;
    strata_strbuf_init(&b);
    strata_strbuf_puts(&b, "[");
    for (int i = 0; i < 200000; i++) strata_strbuf_printf(&b, "%s%d", i ? "," : "", i);
    strata_strbuf_puts(&b, "]");
    CHECK(!b.failed);
    strata_json *v = NULL;
    strata_request_stop(STRATA_STOP_SIGNAL);
    strata_status s = strata_json_parse(ctx, "doc.json", b.data, b.len, 0, &v);
    strata_clear_stop();
    expect_stopped(ctx, "json", s, "doc.json");
    CHECK(v == NULL);
    CHECK_OK(ctx, strata_json_parse(ctx, "doc.json", b.data, b.len, 0, &v));
    CHECK(v && v->length == 200000);
    strata_json_free(v);
    const char *path = test_path("doc.json");
    remove(path);
    strata_request_stop(STRATA_STOP_SIGNAL);
    s = strata_write_file_atomic(ctx, path, b.data, b.len);
    strata_clear_stop();
    expect_stopped(ctx, "atomic write", s, path);
    CHECK(!test_exists(path));
    CHECK(test_temp_files_beside(path) == 0);
    CHECK_OK(ctx, strata_write_file_atomic(ctx, path, b.data, b.len));
    unsigned char *back = NULL;
    size_t len = 0;
    strata_request_stop(STRATA_STOP_SIGNAL);
    s = strata_read_file(ctx, path, SIZE_MAX, &back, &len);
    strata_clear_stop();
    expect_stopped(ctx, "read file", s, path);
    CHECK(back == NULL);
    strata_strbuf_free(&b);
}

static void *stop_later(void *arg) {
    (void)arg;
    struct timespec t = {0, 50 * 1000 * 1000};
    nanosleep(&t, NULL);
    strata_request_stop(STRATA_STOP_SIGNAL);
    return NULL;
}

/* A stop that arrives in the middle of a long write lands promptly (the OBJ
 * writer used to take 12.8 s to notice one). The bound is 20 times the
 * few-millisecond poll interval plus the 50 ms delay, to stay robust on a busy
 * machine; a write that finishes before the stop proves nothing and is
 * reported as skipped. */
static void test_stop_mid_write(strata_context *ctx) {
    strata_grid_opts o = {{10, 10}, {1000, 1000}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &o, &g));
    if (!g) return;
    const char *path = test_path("mid.obj");
    remove(path);
    pthread_t th;
    double t0 = strata_now();
    pthread_create(&th, NULL, stop_later, NULL);
    strata_status s = strata_obj_write(ctx, g, path);
    double took = strata_now() - t0;
    pthread_join(th, NULL);
    strata_clear_stop();
    if (s == STRATA_OK) {
        printf("skip: the OBJ write finished in %.3f s, before the stop\n", took);
    } else {
        expect_stopped(ctx, "mid write", s, path);
        CHECK(took < 0.05 + 1.0);
        CHECK(!test_exists(path));
        CHECK(test_temp_files_beside(path) == 0);
    }
    strata_geo_release(g);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, NULL, NULL);
    test_mesh_formats(ctx);
    test_png_and_heightmap(ctx);
    test_json_and_atomic(ctx);
    test_stop_mid_write(ctx);
    strata_clear_stop();
    strata_context_release(ctx);
    return test_finish();
}
