/* A parallel loop over fixed chunks. The chunking depends only on n and grain,
 * never on the thread count, and each chunk writes only its own range, so the
 * results are the same for --threads 1 and --threads N. The chunks run on the
 * thread pool (pool.cpp), the same TBB arena the OpenVDB bridge uses, so the
 * context's thread count bounds both. */
#include "core/core.h"

typedef struct job {
    size_t n, grain;
    strata_range_fn fn;
    void *user;
    strata_status *chunk_status;
} job;

static void run_chunk(void *arg, size_t c) {
    job *j = arg;
    size_t b = c * j->grain, e = b + j->grain < j->n ? b + j->grain : j->n;
    /* a stop request skips the chunks not yet started (a chunk is short) */
    j->chunk_status[c] = strata_stop_requested() ? STRATA_ERR_INTERRUPTED : j->fn(j->user, b, e);
}

strata_status strata_parallel_for(strata_context *ctx, size_t n, size_t grain,
                                  strata_range_fn fn, void *user) {
    if (n == 0) return STRATA_OK;
    if (grain == 0) grain = 1024;
    size_t nchunks = (n + grain - 1) / grain;
    int threads = strata_context_threads(ctx);
    /* one thread: in order on the calling thread, no pool (and the first
     * failure ends the loop: it is the lowest failing chunk) */
    if (threads <= 1 || nchunks == 1) {
        for (size_t c = 0; c < nchunks; c++) {
            size_t b = c * grain, e = b + grain < n ? b + grain : n;
            strata_status s = strata_stop_requested() ? STRATA_ERR_INTERRUPTED : fn(user, b, e);
            if (s == STRATA_ERR_INTERRUPTED && strata_stop_requested()) return strata_check_stop(ctx, "parallel work");
            if (s != STRATA_OK) return strata_fail(ctx, s, "parallel work failed: %s", strata_status_name(s));
        }
        return STRATA_OK;
    }
    strata_status *st = strata_calloc(nchunks, sizeof *st);
    if (!st) return strata_fail(ctx, STRATA_ERR_NOMEM, "parallel loop: out of memory");
    job j = {n, grain, fn, user, st};
    strata_status pool = strata_pool_run(threads, nchunks, run_chunk, &j);
    strata_status result = STRATA_OK;
    for (size_t c = 0; c < nchunks; c++)
        if (st[c] != STRATA_OK) { result = st[c]; break; }
    strata_free(st);
    if (pool != STRATA_OK)
        return strata_fail(ctx, pool, "parallel loop: the thread pool failed: %s", strata_status_name(pool));
    if (result == STRATA_ERR_INTERRUPTED && strata_stop_requested()) return strata_check_stop(ctx, "parallel work");
    if (result != STRATA_OK)
        return strata_fail(ctx, result, "parallel work failed: %s", strata_status_name(result));
    return result;
}
