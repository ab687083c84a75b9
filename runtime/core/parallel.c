/* A parallel loop over fixed chunks. The chunking depends only on n and grain,
 * never on the thread count, and each chunk writes only its own range, so the
 * results are the same for --threads 1 and --threads N. */
#include "core/core.h"
#include <pthread.h>

typedef struct job {
    size_t n, grain, nchunks;
    size_t next;            /* next chunk to take (atomic) */
    strata_range_fn fn;
    void *user;
    strata_status *chunk_status;
} job;

static void *worker(void *arg) {
    job *j = arg;
    for (;;) {
        size_t c = __atomic_fetch_add(&j->next, 1, __ATOMIC_RELAXED);
        if (c >= j->nchunks) break;
        size_t b = c * j->grain, e = b + j->grain < j->n ? b + j->grain : j->n;
        /* a stop request skips the chunks not yet started (a chunk is short) */
        j->chunk_status[c] = strata_stop_requested() ? STRATA_ERR_INTERRUPTED : j->fn(j->user, b, e);
    }
    return NULL;
}

strata_status strata_parallel_for(strata_context *ctx, size_t n, size_t grain,
                                  strata_range_fn fn, void *user) {
    if (n == 0) return STRATA_OK;
    if (grain == 0) grain = 1024;
    size_t nchunks = (n + grain - 1) / grain;
    int threads = strata_context_threads(ctx);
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
    job j = {n, grain, nchunks, 0, fn, user, st};
    if ((size_t)threads > nchunks) threads = (int)nchunks;
    pthread_t tid[64];
    if (threads > 64) threads = 64;
    int started = 0;
    for (int t = 1; t < threads; t++)
        if (pthread_create(&tid[started], NULL, worker, &j) == 0) started++;
    worker(&j);
    for (int t = 0; t < started; t++) pthread_join(tid[t], NULL);
    strata_status result = STRATA_OK;
    for (size_t c = 0; c < nchunks; c++)
        if (st[c] != STRATA_OK) { result = st[c]; break; }
    strata_free(st);
    if (result == STRATA_ERR_INTERRUPTED && strata_stop_requested()) return strata_check_stop(ctx, "parallel work");
    if (result != STRATA_OK)
        return strata_fail(ctx, result, "parallel work failed: %s", strata_status_name(result));
    return result;
}
