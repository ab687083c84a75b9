/* Atomic output files, whole-file reads with a size cap, and locale-independent
 * number formatting and parsing. */
#define _GNU_SOURCE
#include "io/io.h"
#include <errno.h>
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
    if (!f->fp) {
        int e = errno;
        strata_outfile_abort(f);
        return strata_fail(ctx, STRATA_ERR_IO, "%s: cannot write: %s", path, strerror(e));
    }
    return STRATA_OK;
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
     * real cause (an earlier fwrite error leaves only ferror set: EIO) */
    int e = 0;
    if (ferror(f->fp)) e = EIO;
    if (fflush(f->fp) != 0 && !e) e = errno;
    if (!e && fsync(fileno(f->fp)) != 0 && errno != EINVAL) e = errno;
    if (fclose(f->fp) != 0 && !e) e = errno;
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
    if (len && fwrite(data, 1, len, f.fp) != len) {
        int e = errno;
        strata_outfile_abort(&f);
        return strata_fail(ctx, STRATA_ERR_IO, "%s: write failed: %s", path, strerror(e));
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
    unsigned char *buf = strata_malloc(n + 1);
    if (!buf) {
        fclose(fp);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory reading %zu bytes", path, n);
    }
    size_t got = fread(buf, 1, n, fp);
    fclose(fp);
    if (got != n) {
        strata_free(buf);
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
    locale_t old = uselocale(c_locale());
    /* Short where that is exact (grid coordinates, 0.5, 1), otherwise 9
     * significant digits, which always read back as the same float (IEEE 754
     * binary32 needs at most 9). Two tries instead of a search keeps text
     * writers fast. */
    int n = snprintf(buf, 32, "%.7g", (double)v);
    if (strtof_l(buf, NULL, c_locale()) != v) n = snprintf(buf, 32, "%.9g", (double)v);
    uselocale(old);
    return n;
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
