/* A failing disk is reported with the real errno: every writer, pointed at
 * /dev/full (strata_outfile_test_device), fails with "No space left on
 * device" naming the target, whether the error shows at a write (large
 * outputs) or only at the flush in the commit (small ones), and leaves
 * neither the target nor its temporary file. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/io.h"
#include <dirent.h>
#include <stdlib.h>
#include <string.h>



/* The status, message and leftovers of one failed write. */
static void expect_full(strata_context *ctx, const char *label, strata_status s, const char *path) {
    const char *msg = strata_last_error(ctx);
    int ok = s == STRATA_ERR_IO && strstr(msg, path) && strstr(msg, "No space left on device") &&
             !strstr(msg, "Input/output error");
    if (!ok) fprintf(stderr, "%s: %s: %s\n", label, strata_status_name(s), msg);
    CHECK(ok);
    CHECK(!test_exists(path));
    CHECK(test_temp_files_beside(path) == 0);
}

/* A grid big enough that its OBJ, PLY and GLB pass stdio's buffer (the error
 * shows at a write), and a triangle small enough that it does not (the error
 * shows at the commit's fflush). */
static strata_geo *grid(strata_context *ctx, int n) {
    strata_grid_opts o = {{10, 10}, {n, n}, {0, 0, 0}};
    strata_geo *g = NULL;
    if (strata_grid(ctx, &o, &g)) return NULL;
    return g;
}

static void test_writers(strata_context *ctx, strata_geo *g, const char *tag) {
    char name[64];
    const char *exts[] = {"obj", "ply", "ascii.ply", "glb"};
    for (int i = 0; i < 4; i++) {
        snprintf(name, sizeof name, "%s.%s", tag, exts[i]);
        const char *path = test_path(name);
        remove(path);
        strata_outfile_test_device("/dev/full");
        strata_status s = strata_save(ctx, g, path, NULL);
        strata_outfile_test_device(NULL);
        expect_full(ctx, name, s, path);
    }
}

static void test_outfile(strata_context *ctx) {
    const char *path = test_path("atomic.bin");
    size_t n = 3 << 20;
    unsigned char *data = calloc(n, 1);
    strata_outfile_test_device("/dev/full");
    expect_full(ctx, "atomic big", strata_write_file_atomic(ctx, path, data, n), path);
    expect_full(ctx, "atomic small", strata_write_file_atomic(ctx, path, "x", 1), path);
    /* a failed write stops the ones after it and the commit names its errno */
    strata_outfile f;
    CHECK_OK(ctx, strata_outfile_open(ctx, &f, path));
    CHECK(strata_outfile_write(&f, data, n) == -1 && f.error != 0);
    CHECK(strata_outfile_puts(&f, "more") == -1 && strata_outfile_printf(&f, "%d", 1) == -1);
    expect_full(ctx, "outfile", strata_outfile_commit(ctx, &f), path);
    strata_outfile_test_device(NULL);
    free(data);
    /* and a normal write still works */
    CHECK_OK(ctx, strata_write_file_atomic(ctx, path, "ok", 2));
    size_t len = 0;
    unsigned char *back = test_slurp(path, &len);
    CHECK(back && len == 2 && memcmp(back, "ok", 2) == 0);
    free(back);
}

static void test_png(strata_context *ctx) {
    int sizes[2] = {512, 4};
    for (int k = 0; k < 2; k++) {
        int w = sizes[k];
        unsigned char *rgb = malloc((size_t)w * w * 3);
        for (size_t i = 0; i < (size_t)w * w * 3; i++) rgb[i] = (unsigned char)((i * 2654435761u) >> 24);
        const char *path = test_path(k ? "small.png" : "big.png");
        strata_outfile_test_device("/dev/full");
        strata_status s = strata_png_write_rgb8(ctx, path, w, w, rgb);
        strata_outfile_test_device(NULL);
        expect_full(ctx, path, s, path);
        free(rgb);
    }
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, NULL, NULL);
    FILE *full = fopen("/dev/full", "wb");
    if (!full) {
        printf("skip: no /dev/full\n");
        strata_context_release(ctx);
        return test_finish();
    }
    fclose(full);
    test_outfile(ctx);
    strata_geo *big = grid(ctx, 200), *small = grid(ctx, 1);
    CHECK(big && small);
    if (big) test_writers(ctx, big, "big");
    if (small) test_writers(ctx, small, "small");
    strata_geo_release(big);
    strata_geo_release(small);
    test_png(ctx);
    strata_context_release(ctx);
    return test_finish();
}
