/*
 * strata core: status codes, the context (errors, threads, progress, limits),
 * reference-counted buffers, content hashing, counter-based RNG streams and a
 * deterministic parallel loop.
 *
 * Conventions (see docs/internals.md): every public name starts with strata_;
 * fallible calls return strata_status and write results through out-parameters;
 * the context keeps the last error message; releasing NULL is a no-op.
 */
#ifndef STRATA_CORE_H
#define STRATA_CORE_H

#include <stddef.h>
#include <stdint.h>
#include <stdarg.h>

#ifdef __cplusplus
extern "C" {
#endif

#define STRATA_VERSION "0.1.0"

typedef enum strata_status {
    STRATA_OK = 0,
    STRATA_ERR_INVALID,     /* bad argument or parameter */
    STRATA_ERR_IO,          /* file could not be opened / written / renamed */
    STRATA_ERR_PARSE,       /* malformed input file */
    STRATA_ERR_NOMEM,       /* an allocation failed */
    STRATA_ERR_LIMIT,       /* an estimate exceeded a configured cap */
    STRATA_ERR_INTERRUPTED, /* the progress callback asked to stop */
    STRATA_ERR_INTERNAL     /* a dependency failed unexpectedly (exception caught) */
} strata_status;

const char *strata_status_name(strata_status s);

/* Progress callback: fraction in [0,1]; return non-zero to interrupt. */
typedef int (*strata_progress_fn)(void *user, const char *what, double fraction);

typedef struct strata_context strata_context;

/* A new context: threads = number of online cores, memory cap = 3/4 of RAM.
 * Returns NULL only when out of memory. */
strata_context *strata_context_new(void);
void strata_context_release(strata_context *ctx);

/* The most threads a context may use. The thread pool keeps one TBB arena per
 * count in use (runtime/core/pool.cpp) in a table of this size, and TBB's own
 * worker limit is never below 256 on any machine; a larger count is taken as
 * a mistake rather than silently cut. */
#define STRATA_MAX_THREADS 256

/* Thread count used by every parallel loop, TBB (OpenVDB) and Embree. n < 1 =
 * all cores (at most STRATA_MAX_THREADS). n > STRATA_MAX_THREADS is refused
 * with STRATA_ERR_INVALID and a message; the count is then left as it was. */
strata_status strata_context_set_threads(strata_context *ctx, int n);
int strata_context_threads(const strata_context *ctx);

/* The memory cap in bytes: what the whole process may hold (its resident set).
 * Every step that allocates a lot estimates its size first and calls
 * strata_check_memory; the host also counts Lua's own heap against it. */
void strata_context_set_memory_cap(strata_context *ctx, uint64_t bytes);
uint64_t strata_context_memory_cap(const strata_context *ctx);
/* Bytes the process holds now (resident set from /proc/self/statm); 0 if unknown. */
uint64_t strata_memory_in_use(void);
/* STRATA_OK when `bytes` more than what the process holds now stays within the
 * cap; else STRATA_ERR_LIMIT with a message naming what, the estimate, what is
 * in use and the cap: "what: needs about 1.2 GiB more, with 40 MiB in use; the
 * memory cap is 512 MiB (--memory-cap)", then "; " and hint when hint is not
 * NULL ("use a larger voxel size"). A NaN or negative estimate is refused as an
 * internal error. Call it before the allocation, with the estimate. */
strata_status strata_check_memory(strata_context *ctx, const char *what, double bytes, const char *hint);
/* Whether bytes more than what is in use now fit under the cap (no message). */
int strata_memory_fits(const strata_context *ctx, double bytes);
/* Writes a size for messages ("812 KiB", "40.0 MiB", "1.25 GiB") into buf. */
const char *strata_format_bytes(double bytes, char buf[32]);

/* ---- stop requests. A signal (SIGINT, SIGTERM, SIGHUP) or the --timeout asks
 * the run to stop; the flag is process-wide (signals are) and set
 * async-signal-safely. Every long loop polls it at a bounded interval (a few
 * milliseconds of work at most) with strata_check_stop, so a stop lands within
 * a second anywhere. strata_progress polls it too. ---- */
typedef enum strata_stop_reason {
    STRATA_STOP_NONE = 0,
    STRATA_STOP_SIGNAL = 1,   /* SIGINT, SIGTERM or SIGHUP */
    STRATA_STOP_TIMEOUT = 2,  /* the run's --timeout passed */
    STRATA_STOP_MEMORY = 3    /* Lua's heap passed the memory cap */
} strata_stop_reason;
/* Async-signal-safe; the first reason wins until strata_clear_stop. */
void strata_request_stop(int reason);
void strata_clear_stop(void);
/* The reason (STRATA_STOP_*), 0 when no stop was requested. One relaxed atomic load. */
int strata_stop_requested(void);
/* STRATA_OK, or STRATA_ERR_INTERRUPTED with "what: stopped by a signal" (or
 * "...: stopped: the --timeout passed") as the context's error. Cheap: call it
 * every few thousand elements of work inside long loops. */
strata_status strata_check_stop(strata_context *ctx, const char *what);

void strata_context_set_progress(strata_context *ctx, strata_progress_fn fn, void *user);
/* Reports progress; returns STRATA_ERR_INTERRUPTED (and sets the error) when asked to stop. */
strata_status strata_progress(strata_context *ctx, const char *what, double fraction);

/* Records a printf-style message as the last error and returns status.
 * Typical use: return strata_fail(ctx, STRATA_ERR_PARSE, "%s:%d: bad face", path, line); */
strata_status strata_fail(strata_context *ctx, strata_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
strata_status strata_failv(strata_context *ctx, strata_status status, const char *fmt, va_list ap);
const char *strata_last_error(const strata_context *ctx);
/* Spells NaN "NaN" in a message (printf writes "nan" or "-nan"), in place;
 * strata_fail and strata_warn apply it to every message. */
void strata_spell_nan(char *msg);
strata_status strata_last_status(const strata_context *ctx);
void strata_clear_error(strata_context *ctx);

/* Warnings are collected (not fatal); the host prints them. */
void strata_warn(strata_context *ctx, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
typedef void (*strata_warn_fn)(void *user, const char *message);
void strata_context_set_warn(strata_context *ctx, strata_warn_fn fn, void *user);
/* Notes: what an operation did on its own that the user may want to know but
 * need not act on (a band widened automatically, say). The host prints them
 * unless --quiet; without a note function they are dropped. */
void strata_note(strata_context *ctx, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void strata_context_set_note(strata_context *ctx, strata_warn_fn fn, void *user);

/* ---- allocation: all runtime allocations go through these so tests can
 * inject failures (strata_alloc_fail_after). ---- */
void *strata_malloc(size_t bytes);
void *strata_calloc(size_t n, size_t size);
void *strata_realloc(void *p, size_t bytes);
void strata_free(void *p);
/* Testing: the n-th allocation from now fails (n >= 1); 0 disables. */
void strata_alloc_fail_after(long n);
/* Testing: the n-th allocation from now and every one after it fail, until
 * strata_alloc_fail_after(0) (code that retries once, as Lua's allocator
 * does after a full collection, cannot hide the failure). */
void strata_alloc_fail_from(long n);
/* n * size with overflow check; returns 0 and sets *out on success, -1 on overflow. */
int strata_mul_overflow(size_t a, size_t b, size_t *out);

/* ---- reference-counted byte buffers (copy-on-write storage for attributes) ---- */
typedef struct strata_buffer {
    long refcount;
    size_t bytes;
    void *data;
} strata_buffer;

strata_buffer *strata_buffer_new(size_t bytes);          /* zero-filled; NULL on OOM */
strata_buffer *strata_buffer_retain(strata_buffer *b);
void strata_buffer_release(strata_buffer *b);
/* Makes *b exclusively owned (copies if shared). Returns 0, or -1 on OOM. */
int strata_buffer_make_unique(strata_buffer **b);
int strata_buffer_resize(strata_buffer **b, size_t bytes); /* unique + realloc */

/* ---- hashing: XXH64 (Yann Collet's xxHash, 64-bit variant, reimplemented) ---- */
typedef struct strata_hasher {
    uint64_t v[4];
    uint64_t total;
    unsigned char tail[32];
    unsigned tail_len;
    uint64_t seed;
} strata_hasher;

void strata_hash_init(strata_hasher *h, uint64_t seed);
void strata_hash_update(strata_hasher *h, const void *data, size_t len);
void strata_hash_u64(strata_hasher *h, uint64_t v);
void strata_hash_str(strata_hasher *h, const char *s); /* includes length */
uint64_t strata_hash_final(const strata_hasher *h);
uint64_t strata_hash_bytes(const void *data, size_t len, uint64_t seed);

/* ---- counter-based RNG: Philox4x32-10 (Salmon, Moraes, Dror, Shaw:
 * "Parallel random numbers: as easy as 1, 2, 3", SC'11).
 * The same (seed, stream, index) always gives the same numbers, whatever the
 * call order or thread count. ---- */
typedef struct strata_rng_out { uint32_t v[4]; } strata_rng_out;

strata_rng_out strata_philox(uint64_t seed, uint64_t stream, uint64_t index);
/* Uniform in [0,1) with 24 bits (float) / 53 bits (double). */
float strata_rng_float(uint64_t seed, uint64_t stream, uint64_t index);
double strata_rng_double(uint64_t seed, uint64_t stream, uint64_t index);
uint32_t strata_rng_u32(uint64_t seed, uint64_t stream, uint64_t index);
/* A stream id from a name (e.g. a stage or rule name): hash of the string. */
uint64_t strata_rng_stream(const char *name);

/* ---- parallel loop: [0, n) cut into fixed chunks of `grain` (independent of the
 * thread count), run on up to ctx threads. fn must only write to its own range
 * and must not call strata_fail (chunks run concurrently on one context): it
 * returns a status, and the caller words the message. Returns the status of the
 * lowest failing chunk, so the result is deterministic. A stop request skips
 * the chunks not yet started (STRATA_ERR_INTERRUPTED, "parallel work: stopped
 * by a signal"). With 1 thread the chunks run in order on the calling thread;
 * otherwise on the thread pool's arena for ctx's count (strata_pool_run). ---- */
typedef strata_status (*strata_range_fn)(void *user, size_t begin, size_t end);
strata_status strata_parallel_for(strata_context *ctx, size_t n, size_t grain,
                                  strata_range_fn fn, void *user);

/* The thread pool (runtime/core/pool.cpp): calls fn(user, c) once for every c
 * in [0, nchunks), concurrently on at most `threads` threads (clamped to
 * 1..STRATA_MAX_THREADS; usually the calling thread is one of them) of the
 * process's arena for that count, made on first use and kept. The C++ bridges run their
 * TBB work in the same arenas (core/pool.hpp). Returns STRATA_OK once every
 * call has returned, or STRATA_ERR_NOMEM / STRATA_ERR_INTERNAL (no message)
 * when the pool failed, in which case some chunks may not have run. */
typedef void (*strata_chunk_fn)(void *user, size_t chunk);
strata_status strata_pool_run(int threads, size_t nchunks, strata_chunk_fn fn, void *user);

/* Monotonic seconds, for benchmarks and timing reports. */
double strata_now(void);

#ifdef __cplusplus
}
#endif
#endif
