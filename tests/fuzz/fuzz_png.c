/* Fuzz target: the PNG reader (strata_png_read_grey) and the heightmap import
 * built on it (strata_heightmap_png). See docs/fuzzing.md.
 *
 * libpng refuses a chunk whose CRC does not match, so nearly every mutation
 * would end at the first CRC check. Before reading, the target recomputes the
 * CRC of every complete chunk (a copy of the input; the corpus keeps the
 * mutated bytes), so mutations reach IHDR, PLTE, IDAT and the decoder.
 * Truncated trailing chunks are left as they are. */
#include "fuzz_common.h"
#include "io/io.h"

#define T "fuzz_png"

/* CRC-32 as PNG uses it (ISO 3309 polynomial, reflected; PNG spec annex D). */
static uint32_t crc_table[256];

static void crc_init(void) {
    for (uint32_t n = 0; n < 256; n++) {
        uint32_t c = n;
        for (int k = 0; k < 8; k++) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        crc_table[n] = c;
    }
}

static uint32_t crc32_of(const uint8_t *p, size_t n) {
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) c = crc_table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

static uint32_t be32(const uint8_t *p) {
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
}

static void fix_crcs(uint8_t *d, size_t n) {
    size_t pos = 8; /* after the signature */
    while (pos <= n && n - pos >= 12) {
        uint32_t len = be32(d + pos);
        if (len > n - pos - 12) break;
        uint32_t c = crc32_of(d + pos + 4, 4 + (size_t)len);
        uint8_t *q = d + pos + 8 + len;
        q[0] = (uint8_t)(c >> 24); q[1] = (uint8_t)(c >> 16); q[2] = (uint8_t)(c >> 8); q[3] = (uint8_t)c;
        pos += 12 + (size_t)len;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static int ready;
    if (!ready) { crc_init(); ready = 1; }
    strata_context *ctx = fuzz_context();
    uint8_t *copy = malloc(size ? size : 1);
    if (!copy) abort();
    memcpy(copy, data, size);
    if (size > 8) fix_crcs(copy, size);
    const char *path = fuzz_input_path(copy, size);
    free(copy);

    int w = -1, h = -1;
    float *grey = NULL;
    strata_status s = strata_png_read_grey(ctx, path, &w, &h, &grey);
    if (s != STRATA_OK) {
        if (grey) fuzz_fail(T, "a refusal left pixels in *out");
        fuzz_check_refusal(T, ctx, path);
        return 0;
    }
    if (!grey || w < 1 || h < 1) fuzz_fail(T, "STRATA_OK without pixels");
    for (size_t i = 0; i < (size_t)w * (size_t)h; i++)
        if (!(grey[i] >= 0.0f && grey[i] <= 1.0f)) fuzz_fail(T, "a grey value outside 0..1");
    strata_free(grey);

    strata_heightmap_opts o = {{100, 50}, {-2, 10}, {0, 0, 0}};
    strata_geo *g = NULL;
    s = strata_heightmap_png(ctx, path, &o, &g);
    if (s == STRATA_OK) {
        fuzz_check_geo(T, g);
        if (g->npoints != (size_t)w * (size_t)h) fuzz_fail(T, "heightmap point count is not width x height");
    } else if (g) {
        fuzz_fail(T, "a refusal left a geometry in *out");
    } else if (w >= 2 && h >= 2 && s != STRATA_ERR_LIMIT) {
        /* the grid may legitimately not fit the memory cap; anything else is a bug */
        fprintf(stderr, "%s: %s\n", T, strata_last_error(ctx));
        fuzz_fail(T, "heightmap refused a PNG that strata_png_read_grey accepted");
    }
    strata_geo_release(g);
    return 0;
}
