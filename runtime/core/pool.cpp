/*
 * The thread pool: one tbb::task_arena per thread count, shared by
 * strata_parallel_for (runtime/core/parallel.c) and the C++ bridges (OpenVDB
 * through strata_pool::run). An arena bounds how many threads run its work at
 * once, and TBB work started inside an arena stays in it, so a context's
 * thread count bounds every loop without a process-wide setting (a
 * tbb::global_control holds one value for the whole process: two contexts
 * with different counts would overwrite each other's). Arenas are made
 * lazily, one per distinct count, and kept for the process instead of being
 * made and torn down around every call.
 *
 * C++ only because TBB is; nothing here throws across the C ABI.
 */
#include "core/pool.hpp"
#include "core/core.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <atomic>
#include <memory>
#include <mutex>
#include <new>

namespace {

/* Index = thread count. Never freed: they are meant to live until exit, and
 * destroying them from a static destructor would depend on the order in which
 * TBB and this file are torn down. They stay reachable from here, so leak
 * checkers do not report them. */
std::atomic<tbb::task_arena *> g_arenas[STRATA_MAX_THREADS + 1];
std::mutex g_create;
/* An allowance, not a cap: by default TBB keeps one worker fewer than the
 * cores (and prints "TBB Warning: The number of workers is currently limited"
 * when an arena asks for more), so --threads above the core count would get
 * no more threads than the cores. When an arena larger than that is made,
 * max_allowed_parallelism is raised to its size first; it is never set below
 * TBB's default, so it limits nobody (each arena bounds its own work). Under
 * g_create, raised only, never freed (see g_arenas). */
tbb::global_control *g_allowance;
int g_allowed;

} // namespace

/* The arena for `threads`, made if needed; g_create is held. */
static tbb::task_arena &arena_locked(int threads) {
    tbb::task_arena *a = g_arenas[threads].load(std::memory_order_relaxed);
    if (a) return *a;
    std::unique_ptr<tbb::task_arena> made(new tbb::task_arena(threads));
    /* initialised before it is published, so no two threads race to do it */
    made->initialize();
    a = made.release();
    g_arenas[threads].store(a, std::memory_order_release);
    return *a;
}

tbb::task_arena &strata_pool::arena(int threads) {
    if (threads < 1) threads = 1;
    if (threads > STRATA_MAX_THREADS) threads = STRATA_MAX_THREADS;
    tbb::task_arena *a = g_arenas[threads].load(std::memory_order_acquire);
    if (a) return *a;
    std::lock_guard<std::mutex> lock(g_create);
    if (threads > g_allowed && threads > tbb::info::default_concurrency()) {
        /* the new allowance exists before the old one goes, so the limit
         * never dips in between */
        tbb::global_control *more =
            new tbb::global_control(tbb::global_control::max_allowed_parallelism, (size_t)threads);
        delete g_allowance;
        g_allowance = more;
        g_allowed = threads;
    }
    /* Another library may hold the process below `threads` for a while
     * (Embree sets max_allowed_parallelism to at most the core count while a
     * device lives, and the lowest setting wins). An arena made now would get
     * no more threads than that anyway, and TBB would print its warning; so
     * until the limit is lifted the work runs on an arena of the allowed size
     * (never more threads than asked for), and this one is made on a later
     * call. */
    int allowed = (int)tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
    if (allowed >= 1 && allowed < threads && !g_arenas[threads].load(std::memory_order_relaxed))
        return arena_locked(allowed);
    return arena_locked(threads);
}

extern "C" strata_status strata_pool_run(int threads, size_t nchunks, strata_chunk_fn fn, void *user) {
    try {
        strata_pool::run(threads, [&] {
            /* one task per chunk index (grain 1, never merged): which thread
             * runs a chunk may vary, the chunks themselves never do */
            tbb::parallel_for(
                tbb::blocked_range<size_t>(0, nchunks, 1),
                [&](const tbb::blocked_range<size_t> &r) {
                    for (size_t c = r.begin(); c != r.end(); ++c) fn(user, c);
                },
                tbb::simple_partitioner());
        });
        return STRATA_OK;
    } catch (const std::bad_alloc &) {
        return STRATA_ERR_NOMEM;
    } catch (...) {
        return STRATA_ERR_INTERNAL;
    }
}
