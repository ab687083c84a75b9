/* PNG through libpng: 8-bit RGB writing (atomic, byte-deterministic) and a
 * hostile-input-safe reader that turns any PNG colour type into one float
 * channel: grey (Rec. 709 luma) for heightmaps, or red, green, blue or alpha
 * for painted masks.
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
/* Largest single allocation libpng may make for us. Its own buffers (rows,
 * zlib state) stay far below this for 32768-pixel rows; only a chunk claiming
 * a huge length asks for more. libpng 1.6 merely warns when a chunk passes
 * png_set_chunk_malloc_max ("chunk data is too large", a benign error) and
 * then allocates the claimed length anyway, so the allocator refuses too. */
#define PNG_LIBPNG_ALLOC_MAX ((size_t)8 << 20)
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
    size_t refused;      /* an allocation over PNG_LIBPNG_ALLOC_MAX that was refused */
    strata_outfile *out; /* writer output */
    png_uint_32 side_limit; /* reader: png_set_user_limits for both sides */
    png_structp png;
    png_infop info;
    /* reader input: the file and the offset of the next byte, for messages */
    FILE *fp;
    uint64_t offset;
    char io_message[96];
    strata_png_channel channel; /* reader: what to extract */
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
    if (st->out_of_memory || st->refused) return;
    strata_warn(st->ctx, "%s: libpng: %s", st->path, msg ? msg : "warning");
}

static png_voidp on_png_malloc(png_structp png, png_alloc_size_t bytes) {
    png_state *st = png_get_mem_ptr(png);
    if (bytes > PNG_LIBPNG_ALLOC_MAX) {
        if (st) st->refused = bytes;
        return NULL;
    }
    void *p = strata_malloc(bytes);
    if (!p && st) st->out_of_memory = 1;
    return p;
}

static void on_png_free(png_structp png, png_voidp p) {
    (void)png;
    strata_free(p);
}

/* ---- writing ---- */

/* libpng's writes go through the outfile, which keeps the errno of the first
 * failure (ENOSPC...) for the message; libpng's own stdio writer would leave
 * only "Write Error". */
static void write_to_outfile(png_structp png, png_bytep data, size_t length) {
    png_state *st = png_get_io_ptr(png);
    if (strata_outfile_write(st->out, data, length)) {
        snprintf(st->io_message, sizeof st->io_message, "%s", strerror(st->out->error));
        png_error(png, st->io_message);
    }
}

/* The commit flushes and syncs; libpng's flushes need not. */
static void flush_outfile(png_structp png) { (void)png; }

/* Drives libpng; returns 0, -1 after a libpng error (message in st), or -2
 * when a stop was requested (the error set in the context). */
static int write_rgb_rows(png_state *st, int width, int height, const unsigned char *rgb) {
    if (setjmp(png_jmpbuf(st->png))) return -1;
    png_set_write_fn(st->png, st, write_to_outfile, flush_outfile);
    png_set_IHDR(st->png, st->info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    /* Fixed compression settings; no tIME or text chunks are ever added, so
     * the bytes depend on the pixels alone (for a given zlib). */
    png_set_compression_level(st->png, PNG_WRITE_COMPRESSION_LEVEL);
    png_set_filter(st->png, PNG_FILTER_TYPE_BASE, PNG_ALL_FILTERS);
    png_write_info(st->png, st->info);
    size_t stride = (size_t)width * 3;
    for (int y = 0; y < height; y++) {
        /* a row is at most 3 MB of pixels: poll once per row */
        if (strata_check_stop(st->ctx, st->path)) return -2;
        png_write_row(st->png, rgb + (size_t)y * stride);
    }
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
    st.out = &out;
    int failed = write_rgb_rows(&st, width, height, rgb);
    png_destroy_write_struct(&st.png, &st.info);
    if (failed) {
        int e = out.error;
        strata_outfile_abort(&out);
        if (failed == -2) return strata_last_status(ctx);
        if (st.out_of_memory || st.refused) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory writing PNG", path);
        if (e) return strata_fail(ctx, STRATA_ERR_IO, "%s: write failed: %s", path, strerror(e));
        return strata_fail(ctx, STRATA_ERR_IO, "%s: PNG write failed: %s", path, st.message);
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
        if (st->refused) {
            char b[32];
            return strata_fail(st->ctx, STRATA_ERR_LIMIT, "%s: invalid PNG: libpng was asked for %s at once (%s)",
                               st->path, strata_format_bytes((double)st->refused, b), st->message);
        }
        if (st->out_of_memory)
            return strata_fail(st->ctx, STRATA_ERR_NOMEM, "%s: out of memory reading PNG", st->path);
        return strata_fail(st->ctx, STRATA_ERR_PARSE, "%s: invalid PNG: %s", st->path, st->message);
    }
    png_set_read_fn(st->png, st, read_from_file);
    png_set_sig_bytes(st->png, 8);
    /* Sides: belt and braces with the IHDR check done before libpng runs,
     * and no more pixels than the memory cap leaves room for. */
    png_set_user_limits(st->png, st->side_limit, st->side_limit);
    /* Chunks libpng would keep for us but a heightmap never uses (text,
     * sPLT, iCCP, eXIf, unknown ones...) are skipped unread instead of
     * being allocated at the length they claim; only IHDR, PLTE, tRNS, IDAT
     * and IEND are handled (libpng's rule for a negative count). */
    png_set_keep_unknown_chunks(st->png, PNG_HANDLE_CHUNK_NEVER, NULL, -1);
    png_set_chunk_malloc_max(st->png, PNG_LIBPNG_ALLOC_MAX);
    png_read_info(st->png, st->info);

    png_uint_32 w = 0, h = 0;
    int bit_depth = 0, colour_type = 0, interlace = 0;
    png_get_IHDR(st->png, st->info, &w, &h, &bit_depth, &colour_type, &interlace, NULL, NULL);
    /* Bring every colour type to 8 or 16 bit grey or RGB without alpha;
     * 16-bit samples are kept as they are (precision for heightmaps). */
    if (colour_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(st->png);
    if (colour_type == PNG_COLOR_TYPE_GRAY && bit_depth < 8) png_set_expand_gray_1_2_4_to_8(st->png);
    /* Alpha is not height, nor red, green or blue: unless it is the channel
     * asked for, it is dropped whether it is a channel or a tRNS chunk (which
     * png_set_palette_to_rgb turns into a fourth channel), so a palette image
     * with transparency reads like the same image without. Asked for, a tRNS
     * chunk becomes an alpha channel (PNG spec 11.3.2.1: the listed colour or
     * palette entries get its alpha; every other pixel is opaque). */
    int want_alpha = st->channel == STRATA_PNG_ALPHA;
    if (want_alpha) {
        if (png_get_valid(st->png, st->info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(st->png);
    } else if ((colour_type & PNG_COLOR_MASK_ALPHA) || png_get_valid(st->png, st->info, PNG_INFO_tRNS)) {
        png_set_strip_alpha(st->png);
    }
    int passes = png_set_interlace_handling(st->png);
    png_read_update_info(st->png, st->info);

    size_t channels = png_get_channels(st->png, st->info);
    size_t sample_bytes = png_get_bit_depth(st->png, st->info) == 16 ? 2 : 1;
    size_t rowbytes = png_get_rowbytes(st->png, st->info);
    if (channels < 1 || channels > 4 || (!want_alpha && channels != 1 && channels != 3))
        return strata_fail(st->ctx, STRATA_ERR_PARSE, "%s: unsupported PNG layout (%zu channels after conversion)",
                           st->path, channels);
    size_t row_needed, pixels, image_bytes, grey_bytes;
    if (strata_mul_overflow((size_t)w, channels * sample_bytes, &row_needed) || row_needed != rowbytes ||
        strata_mul_overflow((size_t)w, (size_t)h, &pixels) ||
        strata_mul_overflow(rowbytes, (size_t)h, &image_bytes) ||
        strata_mul_overflow(pixels, sizeof(float), &grey_bytes) || image_bytes + grey_bytes < image_bytes)
        return strata_fail(st->ctx, STRATA_ERR_LIMIT, "%s: %ux%u PNG is too large to address", st->path,
                           (unsigned)w, (unsigned)h);
    char what[300];
    snprintf(what, sizeof what, "%s: decoding a %ux%u PNG", st->path, (unsigned)w, (unsigned)h);
    strata_status s = strata_check_memory(st->ctx, what, (double)image_bytes + (double)grey_bytes + (double)h * sizeof *st->rows, NULL);
    if (s) return s;

    st->image = strata_malloc(image_bytes);
    st->rows = strata_malloc((size_t)h * sizeof *st->rows);
    st->grey = strata_malloc(grey_bytes);
    if (!st->image || !st->rows || !st->grey)
        return strata_fail(st->ctx, STRATA_ERR_NOMEM, "%s: out of memory for a %ux%u image", st->path,
                           (unsigned)w, (unsigned)h);
    for (png_uint_32 y = 0; y < h; y++) st->rows[y] = st->image + (size_t)y * rowbytes;
    /* what png_read_image does, with a stop poll per row (a row is at most
     * 32768 pixels) */
    for (int pass = 0; pass < passes; pass++)
        for (png_uint_32 y = 0; y < h; y++) {
            if ((s = strata_check_stop(st->ctx, st->path))) return s;
            png_read_row(st->png, st->rows[y], NULL);
        }
    /* Reading to IEND makes a file truncated after its pixel data an error too. */
    png_read_end(st->png, NULL);

    for (png_uint_32 y = 0; y < h; y++) {
        if ((s = strata_check_stop(st->ctx, st->path))) return s;
        const unsigned char *row = st->rows[y];
        float *dst = st->grey + (size_t)y * w;
        for (png_uint_32 x = 0; x < w; x++) {
            float c[4];
            for (size_t k = 0; k < channels; k++) {
                const unsigned char *p = row + (x * channels + k) * sample_bytes;
                /* PNG samples are big-endian (PNG spec, section 7.1). */
                c[k] = sample_bytes == 2 ? (float)((unsigned)p[0] << 8 | p[1]) / 65535.0f : (float)p[0] / 255.0f;
            }
            /* grey (1), grey + alpha (2), RGB (3), RGBA (4): a grey pixel is
             * its value in red, green and blue; no alpha is opaque */
            int colour = channels >= 3;
            switch (st->channel) {
            case STRATA_PNG_RED: dst[x] = c[0]; break;
            case STRATA_PNG_GREEN: dst[x] = colour ? c[1] : c[0]; break;
            case STRATA_PNG_BLUE: dst[x] = colour ? c[2] : c[0]; break;
            case STRATA_PNG_ALPHA: dst[x] = channels == 2 ? c[1] : channels == 4 ? c[3] : 1.0f; break;
            default: dst[x] = colour ? luma(c[0], c[1], c[2]) : c[0]; break;
            }
        }
    }
    *width = (int)w;
    *height = (int)h;
    return STRATA_OK;
}

strata_status strata_png_read_grey(strata_context *ctx, const char *path, int *width, int *height,
                                   float **out) {
    return strata_png_read_channel(ctx, path, STRATA_PNG_LUMA, width, height, out);
}

strata_status strata_png_read_channel(strata_context *ctx, const char *path, strata_png_channel channel, int *width,
                                      int *height, float **out) {
    if (!path || !width || !height || !out)
        return strata_fail(ctx, STRATA_ERR_INVALID, "PNG read: missing path or output");
    *out = NULL;
    *width = *height = 0;
    FILE *fp = fopen(path, "rb");
    if (!fp) return strata_fail(ctx, STRATA_ERR_IO, "%s: cannot open: %s", path, strerror(errno));

    /* Check the signature and the IHDR size ourselves before libpng allocates
     * anything: bytes 0-7 signature, 8-11 chunk length, 12-15 "IHDR", 16-19
     * width, 20-23 height, 24 bit depth, 25 colour type (PNG spec, sections
     * 5.2 and 11.2.2). */
    unsigned char head[26];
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
    /* The decoded size, known from IHDR alone: rows of 1 (grey) or 3 (any
     * colour; alpha is dropped unless it is asked for, then one more) samples of 1 or 2 bytes, the float grey
     * result and the row pointers. Checked against the memory cap before
     * libpng allocates anything; libpng's own side limit then allows just
     * the sides an image of this layout could have under the cap. */
    int channels = ((head[25] & PNG_COLOR_MASK_COLOR) ? 3 : 1) + (channel == STRATA_PNG_ALPHA ? 1 : 0);
    int sample = head[24] == 16 ? 2 : 1;
    double pixel_bytes = (double)(channels * sample) + sizeof(float);
    double decode_bytes = (double)w * h * pixel_bytes + (double)h * sizeof(png_bytep);
    char what[300];
    snprintf(what, sizeof what, "%s: decoding a %ux%u PNG", path, (unsigned)w, (unsigned)h);
    strata_status s = strata_check_memory(ctx, what, decode_bytes, NULL);
    if (s) {
        fclose(fp);
        return s;
    }
    /* the longest row (1 pixel high) that fits: a binary search over the
     * side, 15 steps at most */
    png_uint_32 side_limit = PNG_READ_MAX_SIDE;
    if (!strata_memory_fits(ctx, (double)side_limit * (pixel_bytes + sizeof(png_bytep)))) {
        png_uint_32 lo = 1, hi = side_limit;
        while (lo < hi) {
            png_uint_32 mid = lo + (hi - lo + 1) / 2;
            if (strata_memory_fits(ctx, (double)mid * (pixel_bytes + sizeof(png_bytep)))) lo = mid;
            else hi = mid - 1;
        }
        side_limit = lo;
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
    st.side_limit = side_limit;
    st.channel = channel;
    st.png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, &st, on_png_error, on_png_warning, &st,
                                      on_png_malloc, on_png_free);
    if (st.png) st.info = png_create_info_struct(st.png);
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
