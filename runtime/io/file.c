/* Atomic output files, whole-file reads with a size cap, and locale-independent
 * number formatting and parsing. */
#define _GNU_SOURCE
#include "io/io.h"
#include "io/fmt.h"
#include <errno.h>
#include <stdarg.h>
#include <locale.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <math.h>

static char *dup_str(const char *s) {
    size_t n = strlen(s) + 1;
    char *p = strata_malloc(n);
    if (p) memcpy(p, s, n);
    return p;
}

static const char *test_device; /* strata_outfile_test_device */

strata_status strata_outfile_open(strata_context *ctx, strata_outfile *f, const char *path) {
    static long counter;
    memset(f, 0, sizeof *f);
    const char *slash = strrchr(path, '/');
    size_t dirlen = slash ? (size_t)(slash - path + 1) : 0;
    size_t n = strlen(path) + 64;
    f->path = dup_str(path);
    f->tmp_path = strata_malloc(n);
    if (!f->path || !f->tmp_path) {
        strata_outfile_abort(f);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", path);
    }
    long k = __atomic_add_fetch(&counter, 1, __ATOMIC_RELAXED);
    snprintf(f->tmp_path, n, "%.*s.%s.tmp.%ld.%ld", (int)dirlen, path, path + dirlen, (long)getpid(), k);
    f->fp = fopen(f->tmp_path, "wb");
    const char *device = __atomic_load_n(&test_device, __ATOMIC_ACQUIRE);
    if (f->fp && device) {
        /* the temporary stays (empty) so commit and abort still remove it */
        fclose(f->fp);
        f->fp = fopen(device, "wb");
    }
    if (!f->fp) {
        int e = errno;
        strata_outfile_abort(f);
        return strata_fail(ctx, STRATA_ERR_IO, "%s: cannot write: %s", path, strerror(e));
    }
    return STRATA_OK;
}

void strata_outfile_test_device(const char *device) { __atomic_store_n(&test_device, device, __ATOMIC_RELEASE); }

/* errno is cleared first so a failure that leaves it alone is not blamed on
 * an older error; such a failure is reported as EIO. */
static int record_failure(strata_outfile *f) {
    if (!f->error) f->error = errno ? errno : EIO;
    return -1;
}

int strata_outfile_write(strata_outfile *f, const void *data, size_t len) {
    if (f->error) return -1;
    if (!len) return 0;
    errno = 0;
    if (fwrite(data, 1, len, f->fp) != len) return record_failure(f);
    return 0;
}

int strata_outfile_puts(strata_outfile *f, const char *s) { return strata_outfile_write(f, s, strlen(s)); }

int strata_outfile_printf(strata_outfile *f, const char *fmt, ...) {
    if (f->error) return -1;
    va_list ap;
    va_start(ap, fmt);
    errno = 0;
    int n = vfprintf(f->fp, fmt, ap);
    va_end(ap);
    return n < 0 ? record_failure(f) : 0;
}

void strata_outfile_abort(strata_outfile *f) {
    if (f->fp) fclose(f->fp);
    if (f->tmp_path) remove(f->tmp_path);
    strata_free(f->path);
    strata_free(f->tmp_path);
    memset(f, 0, sizeof *f);
}

strata_status strata_outfile_commit(strata_context *ctx, strata_outfile *f) {
    /* errno is taken at the first call that fails, so the message names the
     * real cause: a write that failed earlier (kept by strata_outfile_write),
     * else fflush, fsync or fclose. Only a stream someone wrote to directly can
     * have ferror set with no errno kept; that one is reported as EIO. */
    int e = f->error;
    if (!e && ferror(f->fp)) e = EIO;
    errno = 0;
    if (fflush(f->fp) != 0 && !e) e = errno ? errno : EIO;
    /* EINVAL: the file cannot be synced (a pipe or a device); nothing to sync */
    errno = 0;
    if (!e && fsync(fileno(f->fp)) != 0 && errno != EINVAL) e = errno ? errno : EIO;
    errno = 0;
    if (fclose(f->fp) != 0 && !e) e = errno ? errno : EIO;
    f->fp = NULL;
    int bad = e != 0;
    if (bad || rename(f->tmp_path, f->path) != 0) {
        if (!bad) e = errno;
        strata_status s = strata_fail(ctx, STRATA_ERR_IO, "%s: write failed: %s", f->path, strerror(e));
        strata_outfile_abort(f);
        return s;
    }
    strata_free(f->tmp_path);
    f->tmp_path = NULL;
    strata_outfile_abort(f);
    return STRATA_OK;
}

strata_status strata_write_file_atomic(strata_context *ctx, const char *path, const void *data, size_t len) {
    strata_outfile f;
    strata_status s = strata_outfile_open(ctx, &f, path);
    if (s) return s;
    /* in chunks, polling for a stop between them; a failed write is
     * reported by the commit with its errno */
    const unsigned char *p = data;
    for (size_t done = 0; done < len;) {
        if ((s = strata_check_stop(ctx, path))) {
            strata_outfile_abort(&f);
            return s;
        }
        size_t n = len - done < STRATA_IO_CHUNK ? len - done : STRATA_IO_CHUNK;
        if (strata_outfile_write(&f, p + done, n)) break;
        done += n;
    }
    return strata_outfile_commit(ctx, &f);
}

strata_status strata_read_file(strata_context *ctx, const char *path, size_t max_bytes,
                               unsigned char **out, size_t *len) {
    FILE *fp = fopen(path, "rb");
    if (!fp) return strata_fail(ctx, STRATA_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_IO, "%s: not a regular file", path);
    }
    if ((uint64_t)st.st_size > max_bytes) {
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_LIMIT, "%s: %lld bytes is larger than the %zu byte limit", path,
                           (long long)st.st_size, max_bytes);
    }
    size_t n = (size_t)st.st_size;
    strata_status s = strata_check_memory(ctx, path, (double)n + 1, NULL);
    if (s) {
        fclose(fp);
        return s;
    }
    unsigned char *buf = strata_malloc(n + 1);
    if (!buf) {
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory reading %zu bytes", path, n);
    }
    size_t got = 0;
    while (got < n) {
        if ((s = strata_check_stop(ctx, path))) {
            fclose(fp);
            strata_free(buf);
            return s;
        }
        size_t want = n - got < STRATA_IO_CHUNK ? n - got : STRATA_IO_CHUNK;
        size_t k = fread(buf + got, 1, want, fp);
        got += k;
        if (k != want) break;
    }
    int e = ferror(fp) ? errno : 0;
    fclose(fp);
    if (got != n) {
        strata_free(buf);
        if (e) return strata_fail(ctx, STRATA_ERR_IO, "%s: read failed after %zu of %zu bytes: %s", path, got, n, strerror(e));
        return strata_fail(ctx, STRATA_ERR_IO, "%s: short read (%zu of %zu bytes)", path, got, n);
    }
    buf[n] = 0;
    *out = buf;
    *len = n;
    return STRATA_OK;
}

/* The "C" locale, created once; formatting runs under it via uselocale so the
 * process locale (which a recipe may change with os.setlocale) never turns
 * '.' into ','. */
static locale_t c_locale(void) {
    static locale_t loc;
    locale_t l = __atomic_load_n(&loc, __ATOMIC_ACQUIRE);
    if (!l) {
        l = newlocale(LC_ALL_MASK, "C", (locale_t)0);
        locale_t expected = 0;
        if (!__atomic_compare_exchange_n(&loc, &expected, l, 0, __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE)) {
            freelocale(l);
            l = expected;
        }
    }
    return l;
}

int strata_format_float(char *buf, float v) {
    if (!isfinite(v)) v = 0; /* callers check first; never write nan/inf */
    /* the shortest text that reads back to v (io/fmt.h: Ryu's interval
     * method, no locale, no snprintf): every text writer's floats */
    return (int)strata_fmt_f32(buf, v);
}

int strata_format_double(char *buf, double v) {
    if (!isfinite(v)) v = 0;
    locale_t old = uselocale(c_locale());
    int n = 0;
    for (int prec = 15; prec <= 17; prec++) {
        n = snprintf(buf, 32, "%.*g", prec, v);
        if (strtod_l(buf, NULL, c_locale()) == v) break;
    }
    uselocale(old);
    return n;
}

int strata_parse_double(const char *s, const char **end, double *out) {
    char *e;
    errno = 0;
    double v = strtod_l(s, &e, c_locale());
    if (e == s) return -1;
    if (end) *end = e;
    *out = v;
    return 0;
}
