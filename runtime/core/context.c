/* The context: last error, warnings, thread count, memory cap, progress. */
#define _POSIX_C_SOURCE 200809L
#include "core/core.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <signal.h>

struct strata_context {
    strata_status status;
    char message[2048];
    int threads;
    uint64_t memory_cap;
    strata_progress_fn progress;
    void *progress_user;
    strata_warn_fn warn;
    void *warn_user;
    strata_warn_fn note;
    void *note_user;
};

const char *strata_status_name(strata_status s) {
    switch (s) {
    case STRATA_OK: return "ok";
    case STRATA_ERR_INVALID: return "invalid argument";
    case STRATA_ERR_IO: return "i/o error";
    case STRATA_ERR_PARSE: return "parse error";
    case STRATA_ERR_NOMEM: return "out of memory";
    case STRATA_ERR_LIMIT: return "limit exceeded";
    case STRATA_ERR_INTERRUPTED: return "interrupted";
    case STRATA_ERR_INTERNAL: return "internal error";
    }
    return "unknown status";
}

/* All cores, but at most STRATA_MAX_THREADS: the default must always be a
 * count the pool accepts, also on a machine with more cores than that. */
static int online_cores(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : n > STRATA_MAX_THREADS ? STRATA_MAX_THREADS : (int)n;
}

static uint64_t physical_memory(void) {
    long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || size <= 0) return (uint64_t)8 << 30;
    return (uint64_t)pages * (uint64_t)size;
}

strata_context *strata_context_new(void) {
    strata_context *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->threads = online_cores();
    c->memory_cap = physical_memory() / 4 * 3;
    return c;
}

void strata_context_release(strata_context *ctx) { free(ctx); }

strata_status strata_context_set_threads(strata_context *ctx, int n) {
    if (n > STRATA_MAX_THREADS)
        return strata_fail(ctx, STRATA_ERR_INVALID, "threads: %d is more than the limit of %d", n,
                           STRATA_MAX_THREADS);
    ctx->threads = n < 1 ? online_cores() : n;
    return STRATA_OK;
}
int strata_context_threads(const strata_context *ctx) { return ctx ? ctx->threads : 1; }
void strata_context_set_memory_cap(strata_context *ctx, uint64_t bytes) { ctx->memory_cap = bytes; }
uint64_t strata_context_memory_cap(const strata_context *ctx) { return ctx->memory_cap; }

void strata_context_set_progress(strata_context *ctx, strata_progress_fn fn, void *user) {
    ctx->progress = fn;
    ctx->progress_user = user;
}

strata_status strata_progress(strata_context *ctx, const char *what, double fraction) {
    strata_status s = strata_check_stop(ctx, what);
    if (s != STRATA_OK) return s;
    if (ctx && ctx->progress && ctx->progress(ctx->progress_user, what, fraction))
        return strata_fail(ctx, STRATA_ERR_INTERRUPTED, "%s: interrupted", what);
    return STRATA_OK;
}

/* ---- stop requests ---- */
static volatile sig_atomic_t stop_reason; /* written by signal handlers */

void strata_request_stop(int reason) {
    if (stop_reason == STRATA_STOP_NONE) stop_reason = reason;
}
void strata_clear_stop(void) { stop_reason = STRATA_STOP_NONE; }
int strata_stop_requested(void) { return (int)stop_reason; }

strata_status strata_check_stop(strata_context *ctx, const char *what) {
    switch (stop_reason) {
    case STRATA_STOP_NONE: return STRATA_OK;
    case STRATA_STOP_TIMEOUT:
        return strata_fail(ctx, STRATA_ERR_INTERRUPTED, "%s: stopped: the run's --timeout passed", what);
    case STRATA_STOP_MEMORY:
        return strata_fail(ctx, STRATA_ERR_INTERRUPTED, "%s: stopped: the recipe's Lua data passed the memory cap", what);
    default:
        return strata_fail(ctx, STRATA_ERR_INTERRUPTED, "%s: stopped by a signal", what);
    }
}

/* ---- memory ---- */
uint64_t strata_memory_in_use(void) {
    /* /proc/self/statm: size resident shared text lib data dt, in pages */
    FILE *f = fopen("/proc/self/statm", "r");
    if (!f) return 0;
    unsigned long long size = 0, resident = 0;
    int n = fscanf(f, "%llu %llu", &size, &resident);
    fclose(f);
    long page = sysconf(_SC_PAGE_SIZE);
    if (n != 2 || page <= 0) return 0;
    return (uint64_t)resident * (uint64_t)page;
}

const char *strata_format_bytes(double bytes, char buf[32]) {
    if (!(bytes >= 0)) snprintf(buf, 32, "an unknown amount");
    else if (bytes < 1024.0 * 1024) snprintf(buf, 32, "%.0f KiB", bytes / 1024.0);
    else if (bytes < 1024.0 * 1024 * 1024) snprintf(buf, 32, "%.1f MiB", bytes / (1024.0 * 1024));
    else snprintf(buf, 32, "%.2f GiB", bytes / (1024.0 * 1024 * 1024));
    return buf;
}

int strata_memory_fits(const strata_context *ctx, double bytes) {
    if (!(bytes >= 0)) return 0;
    uint64_t cap = ctx ? ctx->memory_cap : 0;
    return !cap || (double)strata_memory_in_use() + bytes <= (double)cap;
}

strata_status strata_check_memory(strata_context *ctx, const char *what, double bytes, const char *hint) {
    if (!(bytes >= 0)) /* NaN or negative: an estimate that overflowed somewhere */
        return strata_fail(ctx, STRATA_ERR_INTERNAL, "%s: the size estimate is not a valid number of bytes", what);
    if (strata_memory_fits(ctx, bytes)) return STRATA_OK;
    double used = (double)strata_memory_in_use();
    char need[32], have[32], limit[32];
    return strata_fail(ctx, STRATA_ERR_LIMIT, "%s: needs about %s more, with %s in use; the memory cap is %s (--memory-cap)%s%s",
                       what, strata_format_bytes(bytes, need), strata_format_bytes(used, have),
                       strata_format_bytes((double)ctx->memory_cap, limit), hint ? "; " : "", hint ? hint : "");
}

/* printf writes NaN as "nan" or "-nan" (the sign bit of 0/0 on x86): a
 * message says "NaN", whatever the sign. Rewrites in place, only a number
 * standing alone (after a space or an opening bracket, before a space, a
 * closing bracket, a comma or the end), so a file named nan.obj keeps its name. */
static int nan_before(char c) { return c == ' ' || c == '(' || c == '[' || c == '{' || c == '=' || c == ','; }
static int nan_after(char c) { return !c || c == ' ' || c == ')' || c == ']' || c == '}' || c == ',' || c == ';' || c == '\n'; }

void strata_spell_nan(char *msg) {
    char *w = msg;
    for (const char *r = msg; *r;) {
        const char *q = r;
        if (r == msg || nan_before(r[-1])) {
            if (*q == '-' || *q == '+') q++;
            if (!strncmp(q, "nan", 3) && nan_after(q[3])) {
                memcpy(w, "NaN", 3);
                w += 3;
                r = q + 3;
                continue;
            }
        }
        *w++ = *r++;
    }
    *w = 0;
}

strata_status strata_failv(strata_context *ctx, strata_status status, const char *fmt, va_list ap) {
    if (!ctx) return status;
    ctx->status = status;
    vsnprintf(ctx->message, sizeof ctx->message, fmt, ap);
    strata_spell_nan(ctx->message);
    return status;
}

strata_status strata_fail(strata_context *ctx, strata_status status, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    strata_failv(ctx, status, fmt, ap);
    va_end(ap);
    return status;
}

const char *strata_last_error(const strata_context *ctx) { return ctx ? ctx->message : ""; }
strata_status strata_last_status(const strata_context *ctx) { return ctx ? ctx->status : STRATA_OK; }
void strata_clear_error(strata_context *ctx) { ctx->status = STRATA_OK; ctx->message[0] = 0; }

void strata_context_set_warn(strata_context *ctx, strata_warn_fn fn, void *user) {
    ctx->warn = fn;
    ctx->warn_user = user;
}

void strata_warn(strata_context *ctx, const char *fmt, ...) {
    char buf[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    strata_spell_nan(buf);
    if (ctx && ctx->warn) ctx->warn(ctx->warn_user, buf);
    else fprintf(stderr, "strata: warning: %s\n", buf);
}

void strata_context_set_note(strata_context *ctx, strata_warn_fn fn, void *user) {
    ctx->note = fn;
    ctx->note_user = user;
}

void strata_note(strata_context *ctx, const char *fmt, ...) {
    if (!ctx || !ctx->note) return;
    char buf[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    ctx->note(ctx->note_user, buf);
}

double strata_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}
