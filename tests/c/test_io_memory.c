/* Readers count what the process already holds against the memory cap
 * (strata_check_memory): an input whose estimate fits under the cap alone but
 * not on top of the resident set is refused with a message that names the
 * estimate, what is in use and the cap. The old checks compared the estimate
 * with the cap alone and accepted these inputs. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/io.h"
#include "io/json.h"
#include <stdlib.h>
#include <string.h>

static void expect_limit(strata_context *ctx, const char *label, strata_status s, const char *path) {
    const char *msg = strata_last_error(ctx);
    int ok = s == STRATA_ERR_LIMIT && strstr(msg, path) && strstr(msg, "in use") && strstr(msg, "memory cap");
    if (!ok) fprintf(stderr, "%s: %s: %s\n", label, strata_status_name(s), msg);
    CHECK(ok);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, NULL, NULL);
    /* 48 MiB of touched ballast, so the inputs below (a few MiB) fit under
     * the cap alone by far but not on top of what the process holds */
    size_t ballast_bytes = (size_t)48 << 20;
    unsigned char *ballast = malloc(ballast_bytes);
    memset(ballast, 1, ballast_bytes);
    uint64_t in_use = strata_memory_in_use();
    if (in_use < ballast_bytes) {
        printf("skip: the resident set (%llu bytes) is not readable\n", (unsigned long long)in_use);
        free(ballast);
        strata_context_release(ctx);
        return test_finish();
    }
    in_use = 16u << 20; /* the inputs' target size: about 16 MiB of estimate */
    uint64_t old_cap = strata_context_memory_cap(ctx);

    /* mesh files of a few MiB, under a cap half a MiB above the resident set */
    int n = 2;
    strata_geo *g = NULL;
    for (;; n *= 2) {
        strata_grid_opts o = {{10, 10}, {n, n}, {0, 0, 0}};
        strata_geo_release(g);
        g = NULL;
        CHECK_OK(ctx, strata_grid(ctx, &o, &g));
        if (!g || (uint64_t)g->npoints * 60 > in_use / 2) break;
    }
    const char *exts[] = {"obj", "ply", "glb"};
    for (int i = 0; g && i < 3; i++) {
        char name[32];
        snprintf(name, sizeof name, "half.%s", exts[i]);
        const char *path = test_path(name);
        CHECK_OK(ctx, strata_save(ctx, g, path, NULL));
        size_t len = 0;
        unsigned char *bytes = test_slurp(path, &len);
        free(bytes);
        uint64_t now = strata_memory_in_use();
        CHECK(len > (1u << 20) && (uint64_t)len < now);
        strata_context_set_memory_cap(ctx, now + (1u << 20) / 2);
        strata_geo *r = NULL;
        strata_status s = strata_load(ctx, path, &r);
        strata_context_set_memory_cap(ctx, old_cap);
        expect_limit(ctx, name, s, path);
        CHECK(r == NULL);
        strata_geo_release(r);
    }
    strata_geo_release(g);

    /* an RGB PNG whose decoded size (7 bytes a pixel: RGB rows and the float
     * grey) is some 7 MiB */
    int side = 512;
    while ((uint64_t)side * side * 6 * 4 < in_use) side *= 2;
    if ((uint64_t)side * side * 6 > in_use) side /= 2;
    const char *path = test_path("grey16.png");
    {
        unsigned char *rgb = calloc((size_t)side * side, 3);
        CHECK_OK(ctx, strata_png_write_rgb8(ctx, path, side, side, rgb));
        free(rgb);
    }
    uint64_t now = strata_memory_in_use();
    strata_context_set_memory_cap(ctx, now + (1u << 20) / 2);
    int w = 0, h = 0;
    float *grey = NULL;
    strata_status s = strata_png_read_grey(ctx, path, &w, &h, &grey);
    strata_context_set_memory_cap(ctx, old_cap);
    expect_limit(ctx, "png", s, path);
    CHECK(grey == NULL);
    strata_free(grey);

    /* a JSON array of 300k tiny values: some 20 MiB of nodes from 600 KB */
    strata_strbuf b;
    strata_strbuf_init(&b);
    strata_strbuf_puts(&b, "[0");
    for (int i = 1; i < 300000; i++) strata_strbuf_puts(&b, ",0");
    strata_strbuf_puts(&b, "]");
    strata_json *v = NULL;
    now = strata_memory_in_use();
    strata_context_set_memory_cap(ctx, now + (2u << 20));
    s = strata_json_parse(ctx, "tiny-values.json", b.data, b.len, 0, &v);
    strata_context_set_memory_cap(ctx, old_cap);
    expect_limit(ctx, "json", s, "tiny-values.json");
    CHECK(v == NULL && strstr(strata_last_error(ctx), "JSON document too large"));
    strata_json_free(v);
    CHECK_OK(ctx, strata_json_parse(ctx, "tiny-values.json", b.data, b.len, 0, &v));
    strata_json_free(v);
    strata_strbuf_free(&b);
    CHECK(ballast[ballast_bytes / 2] == 1);
    free(ballast);
    strata_context_release(ctx);
    return test_finish();
}
