/* PNG through libpng: 8-bit RGB writing (atomic, byte-deterministic) and a
 * hostile-input-safe reader that turns any PNG colour type into float grey
 * for heightmaps.
 *
 * libpng reports errors by calling the error function, which must not return;
 * ours records the message and longjmps back to the setjmp in the helper that
 * drives libpng. Every pointer that must survive the longjmp lives in a state
 * struct the caller owns (not in automatic variables of the function that
 * calls setjmp, whose values would be indeterminate after the jump, C11
 * 7.13.2.1), and the caller releases everything on every path.
 * libpng's own allocations go through strata_malloc so the allocation-failure
 * switch reaches them too. */
#include "io/io.h"
#include <errno.h>
#include <png.h>
#include <setjmp.h>
#include <string.h>

/* Largest side the reader accepts (the brief of io.h: heightmaps up to 32k). */
#define PNG_READ_MAX_SIDE 32768u
/* libpng's default user limit for written images (PNG_USER_WIDTH_MAX). */
#define PNG_WRITE_MAX_SIDE 1000000
/* zlib level fixed so identical pixels always give identical bytes; 6 is
 * zlib's own default, a good size/speed balance. */
#define PNG_WRITE_COMPRESSION_LEVEL 6

typedef struct png_state {
    strata_context *ctx;
    const char *path;
    char message[256];   /* libpng's last error message */
    int out_of_memory;   /* our allocator returned NULL */
    png_structp png;
    png_infop info;
    /* reader input: the file and the offset of the next byte, for messages */
    FILE *fp;
    uint64_t offset;
    char io_message[96];
    /* reader buffers, released by the caller */
    unsigned char *image;
    png_bytep *rows;
    float *grey;
} png_state;

static void on_png_error(png_structp png, png_const_charp msg) {
    png_state *st = png_get_error_ptr(png);
    snprintf(st->message, sizeof st->message, "%s", msg ? msg : "unknown libpng error");
    png_longjmp(png, 1);
}

static void on_png_warning(png_structp png, png_const_charp msg) {
    png_state *st = png_get_error_ptr(png);
    /* libpng warns before it fails on a failed allocation; the error says it. */
    if (st->out_of_memory) return;
    strata_warn(st->ctx, "%s: libpng: %s", st->path, msg ? msg : "warning");
}

static png_voidp on_png_malloc(png_structp png, png_alloc_size_t bytes) {
    void *p = strata_malloc(bytes);
    if (!p) {
        png_state *st = png_get_mem_ptr(png);
        if (st) st->out_of_memory = 1;
    }
    return p;
}

static void on_png_free(png_structp png, png_voidp p) {
    (void)png;
    strata_free(p);
}

/* ---- writing ---- */

/* Drives libpng; returns 0, or -1 after a libpng error (message in st). */
static int write_rgb_rows(png_state *st, FILE *fp, int width, int height, const unsigned char *rgb) {
    if (setjmp(png_jmpbuf(st->png))) return -1;
    png_init_io(st->png, fp);
    png_set_IHDR(st->png, st->info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    /* Fixed compression settings; no tIME or text chunks are ever added, so
     * the bytes depend on the pixels alone (for a given zlib). */
    png_set_compression_level(st->png, PNG_WRITE_COMPRESSION_LEVEL);
    png_set_filter(st->png, PNG_FILTER_TYPE_BASE, PNG_ALL_FILTERS);
    png_write_info(st->png, st->info);
    size_t stride = (size_t)width * 3;
    for (int y = 0; y < height; y++) png_write_row(st->png, rgb + (size_t)y * stride);
    png_write_end(st->png, st->info);
    return 0;
}

strata_status strata_png_write_rgb8(strata_context *ctx, const char *path, int width, int height,
                                    const unsigned char *rgb) {
    if (!path) return strata_fail(ctx, STRATA_ERR_INVALID, "PNG write: no path");
    if (!rgb) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: no pixels to write", path);
    if (width < 1 || height < 1 || width > PNG_WRITE_MAX_SIDE || height > PNG_WRITE_MAX_SIDE)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: PNG size %dx%d is outside 1..%d per side", path,
                           width, height, PNG_WRITE_MAX_SIDE);
    png_state st;
    memset(&st, 0, sizeof st);
    st.ctx = ctx;
    st.path = path;
    st.png = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, &st, on_png_error, on_png_warning, &st,
                                       on_png_malloc, on_png_free);
    if (st.png) st.info = png_create_info_struct(st.png);
    if (!st.png || !st.info) {
        png_destroy_write_struct(&st.png, &st.info);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory starting libpng", path);
    }
    strata_outfile out;
    strata_status s = strata_outfile_open(ctx, &out, path);
    if (s) {
        png_destroy_write_struct(&st.png, &st.info);
        return s;
    }
    errno = 0;
    int failed = write_rgb_rows(&st, out.fp, width, height, rgb);
    png_destroy_write_struct(&st.png, &st.info);
    if (failed) {
        int e = errno;
        strata_outfile_abort(&out);
        if (st.out_of_memory) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory writing PNG", path);
        /* libpng's "Write Error" says nothing about why; errno from the failed
         * fwrite usually does. */
        return strata_fail(ctx, STRATA_ERR_IO, "%s: PNG write failed: %s (%s)", path, st.message,
                           e ? strerror(e) : "no system error");
    }
    return strata_outfile_commit(ctx, &out);
}

/* ---- reading ---- */

static uint32_t read_be32(const unsigned char *p) {
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
}

/* libpng's own reader says only "Read Error"; this one says where the file ends. */
static void read_from_file(png_structp png, png_bytep data, size_t length) {
    png_state *st = png_get_io_ptr(png);
    size_t got = fread(data, 1, length, st->fp);
    if (got != length) {
        if (ferror(st->fp))
            snprintf(st->io_message, sizeof st->io_message, "read error at byte %llu: %s",
                     (unsigned long long)(st->offset + got), strerror(errno));
        else
            snprintf(st->io_message, sizeof st->io_message, "truncated: file ends at byte %llu",
                     (unsigned long long)(st->offset + got));
        png_error(png, st->io_message);
    }
    st->offset += length;
}

/* Rec. 709 luma weights (ITU-R BT.709-6, item 3.2), applied to the stored
 * values as they are: a heightmap's channels are data, not light, so no sRGB
 * linearisation. An image with r = g = b gives back exactly that grey. */
static float luma(float r, float g, float b) {
    if (r == g && g == b) return r;
    return 0.2126f * r + 0.7152f * g + 0.0722f * b;
}

/* Drives libpng after the 8 signature bytes; returns STRATA_OK or a status
 * with the error recorded in ctx. Buffers go into st for the caller to free. */
static strata_status read_grey_pixels(png_state *st, int *width, int *height) {
    if (setjmp(png_jmpbuf(st->png))) {
        if (st->out_of_memory)
            return strata_fail(st->ctx, STRATA_ERR_NOMEM, "%s: out of memory reading PNG", st->path);
        return strata_fail(st->ctx, STRATA_ERR_PARSE, "%s: invalid PNG: %s", st->path, st->message);
    }
    png_set_read_fn(st->png, st, read_from_file);
    png_set_sig_bytes(st->png, 8);
    /* Belt and braces with the IHDR check done before libpng runs. */
    png_set_user_limits(st->png, PNG_READ_MAX_SIDE, PNG_READ_MAX_SIDE);
    png_read_info(st->png, st->info);

    png_uint_32 w = 0, h = 0;
    int bit_depth = 0, colour_type = 0, interlace = 0;
    png_get_IHDR(st->png, st->info, &w, &h, &bit_depth, &colour_type, &interlace, NULL, NULL);
    /* Bring every colour type to 8 or 16 bit grey or RGB without alpha;
     * 16-bit samples are kept as they are (precision for heightmaps). */
    if (colour_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(st->png);
    if (colour_type == PNG_COLOR_TYPE_GRAY && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(st->png);
    if (colour_type & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(st->png);
    png_set_interlace_handling(st->png);
    png_read_update_info(st->png, st->info);

    size_t channels = png_get_channels(st->png, st->info);
    size_t sample_bytes = png_get_bit_depth(st->png, st->info) == 16 ? 2 : 1;
    size_t rowbytes = png_get_rowbytes(st->png, st->info);
    if (channels != 1 && channels != 3)
        return strata_fail(st->ctx, STRATA_ERR_PARSE, "%s: unsupported PNG layout (%zu channels after conversion)",
                           st->path, channels);
    size_t row_needed, pixels, image_bytes, grey_bytes;
    if (strata_mul_overflow((size_t)w, channels * sample_bytes, &row_needed) || row_needed != rowbytes ||
        strata_mul_overflow((size_t)w, (size_t)h, &pixels) ||
        strata_mul_overflow(rowbytes, (size_t)h, &image_bytes) ||
        strata_mul_overflow(pixels, sizeof(float), &grey_bytes) || image_bytes + grey_bytes < image_bytes)
        return strata_fail(st->ctx, STRATA_ERR_LIMIT, "%s: %ux%u PNG is too large to address", st->path,
                           (unsigned)w, (unsigned)h);
    uint64_t cap = strata_context_memory_cap(st->ctx);
    if ((uint64_t)image_bytes + (uint64_t)grey_bytes > cap)
        return strata_fail(st->ctx, STRATA_ERR_LIMIT,
                           "%s: %ux%u PNG needs %zu bytes to decode, over the %llu byte memory cap", st->path,
                           (unsigned)w, (unsigned)h, image_bytes + grey_bytes, (unsigned long long)cap);

    st->image = strata_malloc(image_bytes);
    st->rows = strata_malloc((size_t)h * sizeof *st->rows);
    st->grey = strata_malloc(grey_bytes);
    if (!st->image || !st->rows || !st->grey)
        return strata_fail(st->ctx, STRATA_ERR_NOMEM, "%s: out of memory for a %ux%u image", st->path,
                           (unsigned)w, (unsigned)h);
    for (png_uint_32 y = 0; y < h; y++) st->rows[y] = st->image + (size_t)y * rowbytes;
    png_read_image(st->png, st->rows);
    /* Reading to IEND makes a file truncated after its pixel data an error too. */
    png_read_end(st->png, NULL);

    for (png_uint_32 y = 0; y < h; y++) {
        const unsigned char *row = st->rows[y];
        float *dst = st->grey + (size_t)y * w;
        for (png_uint_32 x = 0; x < w; x++) {
            float c[3];
            for (size_t k = 0; k < channels; k++) {
                const unsigned char *p = row + (x * channels + k) * sample_bytes;
                /* PNG samples are big-endian (PNG spec, section 7.1). */
                c[k] = sample_bytes == 2 ? (float)((unsigned)p[0] << 8 | p[1]) / 65535.0f : (float)p[0] / 255.0f;
            }
            dst[x] = channels == 1 ? c[0] : luma(c[0], c[1], c[2]);
        }
    }
    *width = (int)w;
    *height = (int)h;
    return STRATA_OK;
}

strata_status strata_png_read_grey(strata_context *ctx, const char *path, int *width, int *height,
                                   float **out) {
    if (!path || !width || !height || !out)
        return strata_fail(ctx, STRATA_ERR_INVALID, "PNG read: missing path or output");
    *out = NULL;
    *width = *height = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp) return strata_fail(ctx, STRATA_ERR_IO, "%s: cannot open: %s", path, strerror(errno));

    /* Check the signature and the IHDR size ourselves before libpng allocates
     * anything: bytes 0-7 signature, 8-11 chunk length, 12-15 "IHDR", 16-19
     * width, 20-23 height (PNG spec, sections 5.2 and 11.2.2). */
    unsigned char head[24];
    size_t got = fread(head, 1, sizeof head, fp);
    if (got < 8 || png_sig_cmp(head, 0, 8) != 0) {
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_PARSE, "%s: not a PNG file (bad signature)", path);
    }
    if (got < sizeof head) {
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_PARSE, "%s: truncated PNG (%zu bytes, no complete IHDR)", path, got);
    }
    if (memcmp(head + 12, "IHDR", 4) != 0) {
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_PARSE, "%s: invalid PNG: first chunk is not IHDR", path);
    }
    uint32_t w = read_be32(head + 16), h = read_be32(head + 20);
    if (w == 0 || h == 0) {
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_PARSE, "%s: invalid PNG: size %ux%u", path, (unsigned)w, (unsigned)h);
    }
    if (w > PNG_READ_MAX_SIDE || h > PNG_READ_MAX_SIDE) {
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_LIMIT, "%s: %ux%u PNG is larger than the %ux%u limit", path,
                           (unsigned)w, (unsigned)h, PNG_READ_MAX_SIDE, PNG_READ_MAX_SIDE);
    }
    if (fseek(fp, 8, SEEK_SET) != 0) {
        int e = errno;
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_IO, "%s: cannot seek: %s", path, strerror(e));
    }

    png_state st;
    memset(&st, 0, sizeof st);
    st.ctx = ctx;
    st.path = path;
    st.fp = fp;
    st.offset = 8;
    st.png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, &st, on_png_error, on_png_warning, &st,
                                      on_png_malloc, on_png_free);
    if (st.png) st.info = png_create_info_struct(st.png);
    strata_status s;
    if (!st.png || !st.info)
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory starting libpng", path);
    else
        s = read_grey_pixels(&st, width, height);
    png_destroy_read_struct(&st.png, &st.info, NULL);
    fclose(fp);
    strata_free(st.image);
    strata_free(st.rows);
    if (s) {
        strata_free(st.grey);
        *width = *height = 0;
        return s;
    }
    *out = st.grey;
    return STRATA_OK;
}
