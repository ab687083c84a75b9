/*
 * The thread pool, C++ side (runtime/core/pool.cpp). C code sees only
 * strata_pool_run in core.h; the bridges run their TBB work through
 * strata_pool::run so that OpenVDB's loops and strata_parallel_for share one
 * tbb::task_arena per thread count, whatever the caller.
 */
#ifndef STRATA_POOL_HPP
#define STRATA_POOL_HPP

#include "core/core.h"

#include <tbb/task_arena.h>

#include <utility>

namespace strata_pool {

/* The process's arena of `threads` threads (clamped to 1..STRATA_MAX_THREADS),
 * made on first use and kept until exit; safe to call from any thread. Until
 * it exists, while another library holds TBB's limit below `threads`, a
 * smaller one of the allowed size (pool.cpp). Throws std::bad_alloc when it
 * cannot be made. */
tbb::task_arena &arena(int threads);

/* Runs f inside the arena of `threads` and returns its result; exceptions
 * thrown by f are rethrown here. Every TBB algorithm f starts stays in that
 * arena, so it uses at most `threads` threads (the calling thread included).
 * Normally f runs on the calling thread; when every slot of the arena is taken
 * by other calls, TBB hands f to a thread already in the arena and the caller
 * waits, so code inside f must not rely on thread-local state set up by the
 * caller. The isolation keeps a thread that waits inside f from picking up
 * another caller's whole operation meanwhile (which would stall this one
 * until that one finished). */
template <class F> auto run(int threads, F &&f) -> decltype(f()) {
    using R = decltype(f());
    return arena(threads).execute(
        [&]() -> R { return tbb::this_task_arena::isolate([&]() -> R { return f(); }); });
}

} // namespace strata_pool

#endif
