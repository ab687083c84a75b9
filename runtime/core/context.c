/* The context: last error, warnings, thread count, memory cap, progress. */
#define _POSIX_C_SOURCE 200809L
#include "core/core.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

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

static int online_cores(void) {
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (int)n;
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

void strata_context_set_threads(strata_context *ctx, int n) { ctx->threads = n < 1 ? online_cores() : n; }
int strata_context_threads(const strata_context *ctx) { return ctx ? ctx->threads : 1; }
void strata_context_set_memory_cap(strata_context *ctx, uint64_t bytes) { ctx->memory_cap = bytes; }
uint64_t strata_context_memory_cap(const strata_context *ctx) { return ctx->memory_cap; }

void strata_context_set_progress(strata_context *ctx, strata_progress_fn fn, void *user) {
    ctx->progress = fn;
    ctx->progress_user = user;
}

strata_status strata_progress(strata_context *ctx, const char *what, double fraction) {
    if (ctx && ctx->progress && ctx->progress(ctx->progress_user, what, fraction))
        return strata_fail(ctx, STRATA_ERR_INTERRUPTED, "%s: interrupted", what);
    return STRATA_OK;
}

strata_status strata_failv(strata_context *ctx, strata_status status, const char *fmt, va_list ap) {
    if (!ctx) return status;
    ctx->status = status;
    vsnprintf(ctx->message, sizeof ctx->message, fmt, ap);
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
