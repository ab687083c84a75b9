/* Heightmaps: a 16-bit grey PNG becomes a grid with one point per pixel, with
 * 16-bit precision kept and row 0 at -Z. */
#include "testutil.h"
#include "io/io.h"
#include <png.h>
#include <stdlib.h>
#include <string.h>

static void write_grey16(const char *path, int w, int h, const unsigned short *v) {
    FILE *f = fopen(path, "wb");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    unsigned char *row = malloc((size_t)w * 2);
    for (int y = 0; y < h; y++) {
        for (int x = 0; x < w; x++) { /* PNG stores 16-bit samples big endian */
            row[2 * x] = (unsigned char)(v[y * w + x] >> 8);
            row[2 * x + 1] = (unsigned char)(v[y * w + x] & 0xff);
        }
        png_write_row(png, row);
    }
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(row);
    fclose(f);
}

/* A 2 x 2 palette PNG with a tRNS chunk (index 0 fully transparent): read
 * as a heightmap, transparency is ignored and every pixel's height comes from
 * its colour (docs/formats.md: palette images are accepted). */
static void test_palette_alpha(strata_context *ctx) {
    const char *path = test_path("pal-trns.png");
    FILE *f = fopen(path, "wb");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    png_init_io(png, f);
    png_set_IHDR(png, info, 2, 2, 8, PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_color pal[2] = {{0, 0, 0}, {255, 255, 255}};
    png_byte alpha[2] = {0, 255};
    png_set_PLTE(png, info, pal, 2);
    png_set_tRNS(png, info, alpha, 2, NULL);
    png_write_info(png, info);
    png_byte rows[2][2] = {{0, 1}, {1, 0}};
    png_write_row(png, rows[0]);
    png_write_row(png, rows[1]);
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    fclose(f);
    strata_heightmap_opts o = {{1, 1}, {0, 2}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_heightmap_png(ctx, path, &o, &g));
    CHECK(g && g->npoints == 4);
    if (g) {
        const float *P = strata_geo_P(g);
        CHECK_NEAR(P[1], 0, 1e-6);  /* transparent black: low */
        CHECK_NEAR(P[4], 2, 1e-6);  /* opaque white: high */
        CHECK_NEAR(P[7], 2, 1e-6);
        CHECK_NEAR(P[10], 0, 1e-6);
    }
    strata_geo_release(g);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    const unsigned short v[6] = {0, 1, 65535, 30000, 30001, 32768};
    const char *path = test_path("hm.png");
    write_grey16(path, 3, 2, v);
    strata_heightmap_opts o = {{20, 10}, {-5, 5}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_heightmap_png(ctx, path, &o, &g));
    CHECK(g && g->npoints == 6 && g->nfaces == 4);
    if (g) {
        const float *P = strata_geo_P(g);
        CHECK_NEAR(P[0], -10, 1e-6);            /* column 0 at -X */
        CHECK_NEAR(P[2], -5, 1e-6);             /* row 0 at -Z */
        CHECK_NEAR(P[1], -5, 1e-6);             /* black = low */
        CHECK_NEAR(P[3 * 2 + 1], 5, 1e-6);      /* white = high */
        CHECK_NEAR(P[3 * 2 + 0], 10, 1e-6);
        /* one 16-bit step (10 m / 65535) survives */
        CHECK(P[3 * 1 + 1] > P[1] && P[3 * 4 + 1] > P[3 * 3 + 1]);
        CHECK_NEAR(P[3 * 4 + 1] - P[3 * 3 + 1], 10.0 / 65535.0, 2e-6);
        CHECK_NEAR(P[3 * 5 + 2], 5, 1e-6);      /* row 1 at +Z */
        CHECK(strata_geo_find(g, STRATA_POINT, "N") != NULL);
        strata_geo_release(g);
    }
    /* bad input names the file */
    const char junk[] = "not a png";
    const char *jp = test_write("junk.png", junk, sizeof junk);
    CHECK(strata_heightmap_png(ctx, jp, &o, &g) != STRATA_OK);
    CHECK(strstr(strata_last_error(ctx), "junk.png") != NULL);
    const unsigned short one = 7;
    const char *tiny = test_path("tiny.png");
    write_grey16(tiny, 1, 1, &one);
    CHECK(strata_heightmap_png(ctx, tiny, &o, &g) == STRATA_ERR_INVALID);
    strata_heightmap_opts bad = {{0, 10}, {0, 1}, {0, 0, 0}};
    CHECK(strata_heightmap_png(ctx, path, &bad, &g) == STRATA_ERR_INVALID);
    test_palette_alpha(ctx);
    strata_context_release(ctx);
    return test_finish();
}
