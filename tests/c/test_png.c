/* PNG writing and reading: round trip, 16-bit precision, every colour type,
 * hostile files, size limits, atomic failure (no temp files left). */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/io.h"
#include <dirent.h>
#include <png.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <zlib.h>

/* Set around a write_png_any call: a tRNS chunk (palette alphas) and tEXt /
 * zTXt chunks. */
static const png_byte *trns_alpha;
static int trns_count, with_text;

/* Writes a PNG with libpng directly (any colour type / bit depth), for
 * inputs the strata writer does not produce. samples: big-endian as in PNG. */
static const char *write_png_any(const char *name, int w, int h, int bit_depth, int colour_type,
                                 const unsigned char *samples, size_t rowbytes, const png_color *palette,
                                 int npalette, int interlace) {
    const char *path = test_path(name);
    FILE *fp = fopen(path, "wb");
    if (!fp) { perror(path); exit(2); }
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    if (setjmp(png_jmpbuf(png))) { fprintf(stderr, "test PNG writer failed\n"); exit(2); }
    png_init_io(png, fp);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, bit_depth, colour_type,
                 interlace ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    if (palette) png_set_PLTE(png, info, palette, npalette);
    if (trns_alpha) png_set_tRNS(png, info, trns_alpha, trns_count, NULL);
    if (with_text) {
        png_text t[2];
        memset(t, 0, sizeof t);
        t[0].compression = PNG_TEXT_COMPRESSION_NONE;
        t[0].key = (char *)"Comment";
        t[0].text = (char *)"a heightmap with ancillary chunks";
        t[1].compression = PNG_TEXT_COMPRESSION_zTXt;
        t[1].key = (char *)"Software";
        t[1].text = (char *)"test_png";
        png_set_text(png, info, t, 2);
    }
    png_write_info(png, info);
    png_bytep *rows = malloc((size_t)h * sizeof *rows);
    for (int y = 0; y < h; y++) rows[y] = (png_bytep)samples + (size_t)y * rowbytes;
    png_write_image(png, rows); /* handles the Adam7 passes */
    png_write_end(png, NULL);
    free(rows);
    png_destroy_write_struct(&png, &info);
    fclose(fp);
    return path;
}

static const char *write_raw_png(const char *name, int w, int h, int bit_depth, int colour_type,
                                 const unsigned char *samples, size_t rowbytes, const png_color *palette,
                                 int npalette) {
    return write_png_any(name, w, h, bit_depth, colour_type, samples, rowbytes, palette, npalette, 0);
}


static int mentions(const strata_context *ctx, const char *path) {
    return strstr(strata_last_error(ctx), path) != NULL;
}

static void test_round_trip(strata_context *ctx) {
    enum { W = 37, H = 23 };
    unsigned char rgb[W * H * 3];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            unsigned char *p = rgb + 3 * (y * W + x);
            if (x < 5) { p[0] = p[1] = p[2] = (unsigned char)(y * 11); continue; } /* pure greys */
            p[0] = (unsigned char)(x * 7);
            p[1] = (unsigned char)(y * 11);
            p[2] = (unsigned char)((x * y) & 255);
        }
    const char *path = test_path("round.png");
    CHECK_OK(ctx, strata_png_write_rgb8(ctx, path, W, H, rgb));
    CHECK(test_temp_files_beside(path) == 0);
    int w = 0, h = 0;
    float *grey = NULL;
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    CHECK(w == W && h == H);
    if (grey && w == W && h == H) {
        double worst = 0, worst_grey = 0;
        for (int i = 0; i < W * H; i++) {
            const unsigned char *p = rgb + 3 * i;
            double want = (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) / 255.0;
            if (p[0] == p[1] && p[1] == p[2]) {
                double d = fabs(grey[i] - p[0] / 255.0);
                if (d > worst_grey) worst_grey = d;
            }
            double d = fabs(grey[i] - want);
            if (d > worst) worst = d;
        }
        CHECK(worst < 1e-5);
        CHECK(worst_grey < 1e-7); /* greys come back as exactly v / 255 */
        CHECK_NEAR(grey[0], 0.0, 0);
        CHECK_NEAR(grey[(H - 1) * W], (H - 1) * 11 / 255.0, 1e-7);
    }
    strata_free(grey);

    /* Same pixels, same bytes: no timestamps, fixed compression. */
    const char *again = test_path("round-again.png");
    CHECK_OK(ctx, strata_png_write_rgb8(ctx, again, W, H, rgb));
    size_t n1 = 0, n2 = 0;
    unsigned char *a = test_slurp(path, &n1), *b = test_slurp(again, &n2);
    CHECK(a && b && n1 == n2 && n1 > 0 && memcmp(a, b, n1) == 0);
    if (a && n1 > 8) CHECK(memcmp(a, "\x89PNG\r\n\x1a\n", 8) == 0);
    free(a);
    free(b);
}

static void test_16bit_grey(strata_context *ctx) {
    enum { W = 300, H = 2 };
    /* Values no 8-bit image could hold: steps of 219 (not a multiple of 257). */
    unsigned char samples[W * H * 2];
    unsigned values[W * H];
    for (int i = 0; i < W * H; i++) {
        values[i] = (unsigned)(i * 219) % 65536u;
        samples[2 * i] = (unsigned char)(values[i] >> 8);
        samples[2 * i + 1] = (unsigned char)(values[i] & 255);
    }
    values[0] = 65535; samples[0] = samples[1] = 255;
    values[1] = 1; samples[2] = 0; samples[3] = 1;
    const char *path = write_raw_png("grey16.png", W, H, 16, PNG_COLOR_TYPE_GRAY, samples, W * 2, NULL, 0);
    int w = 0, h = 0;
    float *grey = NULL;
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    CHECK(w == W && h == H);
    if (grey && w == W && h == H) {
        double worst = 0;
        for (int i = 0; i < W * H; i++) {
            double d = fabs(grey[i] - values[i] / 65535.0);
            if (d > worst) worst = d;
        }
        /* Half an 8-bit step is 2e-3; 16-bit precision means ~1e-7. */
        CHECK(worst < 2e-7);
        CHECK_NEAR(grey[0], 1.0, 0);
        CHECK_NEAR(grey[1], 1.0 / 65535.0, 1e-9);
    }
    strata_free(grey);
    grey = NULL;

    /* The same pixels interlaced (Adam7), on an odd size. */
    path = write_png_any("grey16-adam7.png", 29, 7, 16, PNG_COLOR_TYPE_GRAY, samples, 58, NULL, 0, 1);
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    CHECK(w == 29 && h == 7);
    if (grey && w == 29 && h == 7) {
        int exact = 1;
        for (int y = 0; y < 7; y++)
            for (int x = 0; x < 29; x++)
                if (fabs(grey[y * 29 + x] - values[y * 29 + x] / 65535.0) > 2e-7) exact = 0;
        CHECK(exact);
    }
    strata_free(grey);

    /* 16-bit RGBA: alpha ignored, luma of the 16-bit channels. */
    unsigned char rgba[2 * 8] = {0x12, 0x34, 0x12, 0x34, 0x12, 0x34, 0x00, 0x00,
                                 0xff, 0xff, 0x00, 0x00, 0x00, 0x00, 0x80, 0x00};
    path = write_raw_png("rgba16.png", 2, 1, 16, PNG_COLOR_TYPE_RGB_ALPHA, rgba, 16, NULL, 0);
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    if (grey && w == 2 && h == 1) {
        CHECK_NEAR(grey[0], 0x1234 / 65535.0, 1e-7);
        CHECK_NEAR(grey[1], 0.2126, 1e-6);
    }
    strata_free(grey);
}

static void test_colour_types(strata_context *ctx) {
    int w = 0, h = 0;
    float *grey = NULL;
    /* 8-bit grey + alpha */
    unsigned char ga[4] = {200, 0, 50, 255};
    const char *path = write_raw_png("ga8.png", 2, 1, 8, PNG_COLOR_TYPE_GRAY_ALPHA, ga, 4, NULL, 0);
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    if (grey && w == 2 && h == 1) {
        CHECK_NEAR(grey[0], 200 / 255.0, 1e-7);
        CHECK_NEAR(grey[1], 50 / 255.0, 1e-7);
    }
    strata_free(grey);
    grey = NULL;
    /* palette */
    png_color pal[2] = {{0, 0, 255}, {90, 90, 90}};
    unsigned char idx[3] = {1, 0, 1};
    path = write_raw_png("pal.png", 3, 1, 8, PNG_COLOR_TYPE_PALETTE, idx, 3, pal, 2);
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    if (grey && w == 3 && h == 1) {
        CHECK_NEAR(grey[0], 90 / 255.0, 1e-7);
        CHECK_NEAR(grey[1], 0.0722, 1e-6);
    }
    strata_free(grey);
    grey = NULL;
    /* 1-bit grey */
    unsigned char bits[1] = {0xA0}; /* 1 0 1 0 */
    path = write_raw_png("grey1.png", 4, 1, 1, PNG_COLOR_TYPE_GRAY, bits, 1, NULL, 0);
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    if (grey && w == 4 && h == 1) {
        CHECK_NEAR(grey[0], 1.0, 0);
        CHECK_NEAR(grey[1], 0.0, 0);
        CHECK_NEAR(grey[2], 1.0, 0);
    }
    strata_free(grey);
}

static void expect_read_error(strata_context *ctx, const char *path, strata_status want) {
    int w = 7, h = 7;
    float *grey = (float *)1;
    strata_clear_error(ctx);
    strata_status s = strata_png_read_grey(ctx, path, &w, &h, &grey);
    CHECK(s == want);
    CHECK(mentions(ctx, path));
    CHECK(grey == NULL && w == 0 && h == 0);
    if (s != want || !mentions(ctx, path))
        fprintf(stderr, "  %s: got %s: %s\n", path, strata_status_name(s), strata_last_error(ctx));
}

static void test_malformed(strata_context *ctx) {
    const char garbage[] = "this is not a PNG file at all, just some text pretending";
    expect_read_error(ctx, test_write("garbage.png", garbage, sizeof garbage), STRATA_ERR_PARSE);
    expect_read_error(ctx, test_write("empty.png", "", 0), STRATA_ERR_PARSE);
    expect_read_error(ctx, test_path("does-not-exist.png"), STRATA_ERR_IO);

    /* A real file cut at several places, and one with a flipped pixel-data byte. */
    enum { W = 64, H = 64 };
    static unsigned char rgb[W * H * 3];
    for (int i = 0; i < W * H * 3; i++) rgb[i] = (unsigned char)((i * 2654435761u) >> 24);
    const char *good = test_path("good.png");
    CHECK_OK(ctx, strata_png_write_rgb8(ctx, good, W, H, rgb));
    size_t n = 0;
    unsigned char *bytes = test_slurp(good, &n);
    CHECK(bytes && n > 100);
    if (!bytes || n <= 100) return;
    size_t cuts[] = {8, 20, 33, 40, n / 2, n - 13, n - 1};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        char name[64];
        snprintf(name, sizeof name, "cut-%zu.png", cuts[i]);
        expect_read_error(ctx, test_write(name, bytes, cuts[i]), STRATA_ERR_PARSE);
        /* Past the header the message says where the file ends. */
        if (cuts[i] >= 33) CHECK(strstr(strata_last_error(ctx), "file ends at byte") != NULL);
    }
    unsigned char *bad = malloc(n);
    memcpy(bad, bytes, n);
    bad[n / 2] ^= 0x5a; /* inside IDAT: CRC or zlib error */
    expect_read_error(ctx, test_write("flipped.png", bad, n), STRATA_ERR_PARSE);

    /* An IHDR claiming 40000 x 10: refused before libpng allocates anything. */
    memcpy(bad, bytes, n);
    bad[16] = 0; bad[17] = 0; bad[18] = 0x9c; bad[19] = 0x40;
    expect_read_error(ctx, test_write("huge.png", bad, n), STRATA_ERR_LIMIT);
    /* Zero width. */
    memset(bad + 16, 0, 4);
    expect_read_error(ctx, test_write("zero.png", bad, n), STRATA_ERR_PARSE);
    free(bad);
    free(bytes);

    /* Within the side limit but over the memory cap. */
    uint64_t old_cap = strata_context_memory_cap(ctx);
    strata_context_set_memory_cap(ctx, 1000);
    expect_read_error(ctx, good, STRATA_ERR_LIMIT);
    strata_context_set_memory_cap(ctx, old_cap);
}

typedef struct png_oom_job {
    const char *target;
    const unsigned char *rgb; /* 4 x 4 */
    int failures, clean;
} png_oom_job;

/* writes the 4 x 4 image; a failure must leave neither the target nor a temp file */
static strata_status write_op(strata_context *ctx, void *user) {
    png_oom_job *job = user;
    remove(job->target);
    strata_status s = strata_png_write_rgb8(ctx, job->target, 4, 4, job->rgb);
    if (s == STRATA_OK) return s;
    job->failures++;
    FILE *f = fopen(job->target, "rb");
    if (f) { job->clean = 0; fclose(f); }
    if (test_temp_files_beside(job->target) != 0) job->clean = 0;
    return s;
}

static strata_status read_op(strata_context *ctx, void *user) {
    png_oom_job *job = user;
    int w, h;
    float *grey = NULL;
    strata_status s = strata_png_read_grey(ctx, job->target, &w, &h, &grey);
    strata_free(grey);
    if (s != STRATA_OK) job->failures++;
    return s;
}

static void test_write_failures(strata_context *ctx) {
    unsigned char rgb[4 * 4 * 3] = {0};
    const char *path = test_path("no/such/dir/out.png");
    strata_clear_error(ctx);
    CHECK(strata_png_write_rgb8(ctx, path, 4, 4, rgb) == STRATA_ERR_IO);
    CHECK(mentions(ctx, path));
    FILE *fp = fopen(path, "rb");
    CHECK(fp == NULL);
    if (fp) fclose(fp);
    CHECK(strata_png_write_rgb8(ctx, test_path("bad.png"), 0, 4, rgb) == STRATA_ERR_INVALID);
    CHECK(strata_png_write_rgb8(ctx, test_path("bad.png"), 4, 4, NULL) == STRATA_ERR_INVALID);

    /* Out of memory at every allocation in turn (libpng's included): each
     * failure is an error, and neither the target nor a temp file remains. */
    png_oom_job job = {test_path("oom.png"), rgb, 0, 1};
    CHECK(test_survives_oom(ctx, 199, write_op, &job) && job.clean);
    CHECK(job.failures > 2);
    CHECK(test_temp_files_beside(job.target) == 0);

    /* And the reader under the same switch: errors, never crashes. */
    job.failures = 0;
    CHECK(test_survives_oom(ctx, 199, read_op, &job));
    CHECK(job.failures > 2);
}

static void be32(unsigned char *d, uint32_t v) {
    d[0] = (unsigned char)(v >> 24); d[1] = (unsigned char)(v >> 16); d[2] = (unsigned char)(v >> 8); d[3] = (unsigned char)v;
}

static long peak_rss_kib(void) {
    struct rusage r;
    getrusage(RUSAGE_SELF, &r);
    return r.ru_maxrss;
}

/* 45 bytes: the signature, a 1 x 1 grey IHDR (correct CRC) and an sPLT chunk
 * claiming 1.9 GB of which 4 bytes follow. libpng 1.6 only warns that the
 * chunk passes png_set_chunk_malloc_max and then allocates the claimed size;
 * that took 1.9 GB under a 0.05 GiB cap. Run first, while the process's peak
 * resident set is still small, so growth would show. */
static void test_hostile_chunk(strata_context *ctx) {
    const char *types[2] = {"sPLT", "tEXt"};
    for (int k = 0; k < 2; k++) {
        unsigned char f[45];
        memcpy(f, "\x89PNG\r\n\x1a\n", 8);
        be32(f + 8, 13);
        memcpy(f + 12, "IHDR", 4);
        be32(f + 16, 1);
        be32(f + 20, 1);
        f[24] = 8; f[25] = 0; f[26] = 0; f[27] = 0; f[28] = 0; /* 8-bit grey, no interlace */
        be32(f + 29, (uint32_t)crc32(crc32(0, NULL, 0), f + 12, 17));
        be32(f + 33, 1900000000u);
        memcpy(f + 37, types[k], 4);
        memcpy(f + 41, "ab\0\x08", 4);
        char name[32];
        snprintf(name, sizeof name, "hostile-%s.png", types[k]);
        const char *path = test_write(name, f, sizeof f);
        uint64_t old_cap = strata_context_memory_cap(ctx);
        strata_context_set_memory_cap(ctx, (uint64_t)(0.05 * 1073741824.0));
        long before = peak_rss_kib();
        int w = 0, h = 0;
        float *grey = NULL;
        strata_status s = strata_png_read_grey(ctx, path, &w, &h, &grey);
        long grew = peak_rss_kib() - before;
        strata_context_set_memory_cap(ctx, old_cap);
        CHECK(s != STRATA_OK && grey == NULL);
        CHECK(mentions(ctx, path));
        CHECK(grew < 4 * 1024);
        if (grew >= 4 * 1024 || s == STRATA_OK)
            fprintf(stderr, "  %s: peak RSS grew by %ld KiB: %s\n", name, grew, strata_last_error(ctx));
        strata_free(grey);
    }
}

/* docs/formats.md accepts palette images; one with a tRNS chunk was refused
 * ("4 channels after conversion"). Alpha is not height: it is ignored, so the
 * grey is the colour's luma whatever its transparency. */
static void test_palette_trns(strata_context *ctx) {
    png_color pal[3] = {{0, 0, 255}, {90, 90, 90}, {255, 255, 255}};
    static const png_byte alpha[3] = {0, 128, 255};
    unsigned char idx[4] = {1, 0, 2, 1};
    trns_alpha = alpha;
    trns_count = 3;
    const char *path = write_raw_png("pal-trns.png", 4, 1, 8, PNG_COLOR_TYPE_PALETTE, idx, 4, pal, 3);
    trns_alpha = NULL;
    trns_count = 0;
    int w = 0, h = 0;
    float *grey = NULL;
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    CHECK(w == 4 && h == 1);
    if (grey && w == 4 && h == 1) {
        CHECK_NEAR(grey[0], 90 / 255.0, 1e-7);
        CHECK_NEAR(grey[1], 0.0722, 1e-6);  /* fully transparent blue: still its luma */
        CHECK_NEAR(grey[2], 1.0, 0);
        CHECK_NEAR(grey[3], 90 / 255.0, 1e-7);
    }
    strata_free(grey);
    grey = NULL;
    /* 4-bit palette with tRNS shorter than the palette (the rest opaque) */
    png_color pal16[16];
    for (int i = 0; i < 16; i++) pal16[i].red = pal16[i].green = pal16[i].blue = (png_byte)(i * 17);
    static const png_byte a1[1] = {0};
    unsigned char nib[2] = {0x0F, 0x58}; /* indices 0 15 5 8 */
    trns_alpha = a1;
    trns_count = 1;
    path = write_raw_png("pal4-trns.png", 4, 1, 4, PNG_COLOR_TYPE_PALETTE, nib, 2, pal16, 16);
    trns_alpha = NULL;
    trns_count = 0;
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    if (grey && w == 4 && h == 1) {
        CHECK_NEAR(grey[0], 0.0, 0);
        CHECK_NEAR(grey[1], 1.0, 0);
        CHECK_NEAR(grey[2], 85 / 255.0, 1e-7);
        CHECK_NEAR(grey[3], 136 / 255.0, 1e-7);
    }
    strata_free(grey);
    grey = NULL;
    /* grey with tEXt and zTXt chunks */
    static const png_byte g8[3] = {10, 20, 30};
    with_text = 1; /* and tEXt / zTXt chunks, skipped unread */
    path = write_raw_png("grey-text.png", 3, 1, 8, PNG_COLOR_TYPE_GRAY, g8, 3, NULL, 0);
    with_text = 0;
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    if (grey && w == 3 && h == 1) CHECK_NEAR(grey[2], 30 / 255.0, 1e-7);
    strata_free(grey);
}


/* One channel of RGBA, grey + alpha, 16-bit RGB and palette + tRNS images
 * (painted masks, issue 12). */
static void test_channels(strata_context *ctx) {
    /* 2x2 RGBA: red, green / blue, white at half alpha */
    static const unsigned char rgba[16] = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128};
    const char *path = write_raw_png("rgba.png", 2, 2, 8, PNG_COLOR_TYPE_RGB_ALPHA, rgba, 8, NULL, 0);
    static const strata_png_channel ch[5] = {STRATA_PNG_RED, STRATA_PNG_GREEN, STRATA_PNG_BLUE, STRATA_PNG_ALPHA, STRATA_PNG_LUMA};
    for (int c = 0; c < 5; c++) {
        int w = 0, h = 0;
        float *v = NULL;
        CHECK_OK(ctx, strata_png_read_channel(ctx, path, ch[c], &w, &h, &v));
        if (!v || w != 2 || h != 2) { CHECK(0); strata_free(v); continue; }
        for (int i = 0; i < 4; i++) {
            const unsigned char *p = rgba + 4 * i;
            double want = c < 4 ? p[c] / 255.0 : (p[0] == p[1] && p[1] == p[2] ? p[0] / 255.0
                                                 : 0.2126 * p[0] / 255.0 + 0.7152 * p[1] / 255.0 + 0.0722 * p[2] / 255.0);
            CHECK_NEAR(v[i], want, 1e-6);
        }
        strata_free(v);
    }
    /* grey + alpha, 16 bit: grey in r, g and b, alpha from its channel */
    static const unsigned char ga16[8] = {0x12, 0x34, 0xFF, 0xFF, 0x80, 0x00, 0x00, 0x01};
    path = write_raw_png("ga16.png", 2, 1, 16, PNG_COLOR_TYPE_GRAY_ALPHA, ga16, 8, NULL, 0);
    int w = 0, h = 0;
    float *v = NULL;
    CHECK_OK(ctx, strata_png_read_channel(ctx, path, STRATA_PNG_BLUE, &w, &h, &v));
    if (v) { CHECK(v[0] == 0x1234 / 65535.0f && v[1] == 0x8000 / 65535.0f); strata_free(v); v = NULL; }
    CHECK_OK(ctx, strata_png_read_channel(ctx, path, STRATA_PNG_ALPHA, &w, &h, &v));
    if (v) { CHECK(v[0] == 1.0f && v[1] == 1 / 65535.0f); strata_free(v); v = NULL; }
    /* no alpha at all: opaque */
    static const unsigned char rgb[3] = {10, 20, 30};
    path = write_raw_png("rgb1.png", 1, 1, 8, PNG_COLOR_TYPE_RGB, rgb, 3, NULL, 0);
    CHECK_OK(ctx, strata_png_read_channel(ctx, path, STRATA_PNG_ALPHA, &w, &h, &v));
    if (v) { CHECK(v[0] == 1.0f); strata_free(v); v = NULL; }
    CHECK_OK(ctx, strata_png_read_channel(ctx, path, STRATA_PNG_GREEN, &w, &h, &v));
    if (v) { CHECK(v[0] == 20 / 255.0f); strata_free(v); v = NULL; }
    /* palette + tRNS: the palette entry's alpha */
    png_color pal[2] = {{0, 0, 255}, {200, 100, 50}};
    static const png_byte alpha[1] = {51};
    unsigned char idx[2] = {0, 1};
    trns_alpha = alpha;
    trns_count = 1;
    path = write_raw_png("pal-alpha.png", 2, 1, 8, PNG_COLOR_TYPE_PALETTE, idx, 2, pal, 2);
    trns_alpha = NULL;
    trns_count = 0;
    CHECK_OK(ctx, strata_png_read_channel(ctx, path, STRATA_PNG_ALPHA, &w, &h, &v));
    if (v) { CHECK(v[0] == 51 / 255.0f && v[1] == 1.0f); strata_free(v); v = NULL; }
    CHECK_OK(ctx, strata_png_read_channel(ctx, path, STRATA_PNG_RED, &w, &h, &v));
    if (v) { CHECK(v[0] == 0.0f && v[1] == 200 / 255.0f); strata_free(v); v = NULL; }
    /* errors name the file */
    CHECK(strata_png_read_channel(ctx, test_path("missing.png"), STRATA_PNG_RED, &w, &h, &v) == STRATA_ERR_IO &&
          mentions(ctx, "missing.png") && v == NULL);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_hostile_chunk(ctx);
    test_round_trip(ctx);
    test_palette_trns(ctx);
    test_channels(ctx);
    test_16bit_grey(ctx);
    test_colour_types(ctx);
    test_malformed(ctx);
    test_write_failures(ctx);
    strata_context_release(ctx);
    return test_finish();
}
