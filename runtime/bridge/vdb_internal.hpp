/*
 * Private to runtime/bridge: what vdb.cpp (from_mesh, to_mesh, files) and
 * vdb_ops.cpp (CSG, filters, resampling) share. Split in two translation units
 * because each OpenVDB-heavy file takes minutes to compile; two build in
 * parallel. Not part of the C ABI: C code sees only vdb.h.
 */
#ifndef STRATA_VDB_INTERNAL_HPP
#define STRATA_VDB_INTERNAL_HPP

#include "bridge/vdb.h"

#include <openvdb/openvdb.h>
#include <openvdb/util/NullInterrupter.h>
#include "core/pool.hpp"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <new>
#include <thread>
#include <utility>

/* The volume handle. Volumes are values: the grid is never modified after
 * creation, so the cached numbers below stay valid and the handle can be
 * shared between threads. */
struct strata_volume {
    std::atomic<long> refcount{1};
    openvdb::FloatGrid::Ptr grid;
    double voxel_size = 0;
    double band = 0;              /* half-width in voxels */
    uint64_t voxels = 0;          /* cached activeVoxelCount() */
    openvdb::CoordBBox bbox;      /* cached active voxel bounds (index space) */
    uint64_t memory = 0;          /* cached memUsage() */
    std::once_flag hash_once;
    uint64_t hash = 0;            /* computed on first request */
};

namespace strata_vdb {

using openvdb::FloatGrid;

constexpr double kGiB = 1024.0 * 1024.0 * 1024.0;
/* Measured peak bytes per active voxel while building a level set (see the
 * estimate in vdb.cpp); the ops in vdb_ops.cpp charge the same figure. */
constexpr double kBytesPerVoxel = 48.0;

inline void ensure_initialized() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

/* Runs f and converts every escaping exception into a status. The message
 * names the operation so a user knows which call failed. */
template <class F> strata_status guarded(strata_context *ctx, const char *what, F &&f) {
    try {
        ensure_initialized();
        return f();
    } catch (const std::bad_alloc &) {
        return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", what);
    } catch (const openvdb::IoError &e) {
        return strata_fail(ctx, STRATA_ERR_IO, "%s: %s", what, e.what());
    } catch (const std::exception &e) {
        return strata_fail(ctx, STRATA_ERR_INTERNAL, "%s: %s", what, e.what());
    } catch (...) {
        return strata_fail(ctx, STRATA_ERR_INTERNAL, "%s: unknown C++ exception", what);
    }
}

/* Runs f inside the thread pool's arena for the context's thread count, the
 * one strata_parallel_for uses (core/pool.hpp): OpenVDB's TBB loops started in
 * f stay in it, so they never use more threads than the context allows, and
 * concurrent calls with different counts do not share one process-wide
 * setting. Exceptions thrown inside f are rethrown here (guarded() catches
 * them). f usually runs on the calling thread, but not always (see
 * strata_pool::run): ProgressInterrupter then skips the progress callback and
 * still sees stops. */
template <class F> auto in_arena(int threads, F &&f) -> decltype(f()) {
    return strata_pool::run(threads, std::forward<F>(f));
}



/* Interrupter: OpenVDB calls wasInterrupted() from every worker thread, often
 * without a percentage. Every thread polls the process-wide stop flag (one
 * volatile load, strata_stop_requested), so a signal or --timeout is seen
 * wherever the work is. The user's progress callback is only ever called from
 * the thread that made the strata call (callbacks are not required to be
 * thread-safe). Calls without a percentage are throttled to one callback per
 * 50 ms. The caller reports a stop with strata_check_stop once the OpenVDB
 * call has returned (see finish_volume). */
struct ProgressInterrupter final : openvdb::util::NullInterrupter {
    ProgressInterrupter(strata_context *c, const char *w) : ctx(c), what(w), owner(std::this_thread::get_id()) {}
    bool wasInterrupted(int percent = -1) override {
        if (stop.load(std::memory_order_relaxed)) return true;
        if (strata_stop_requested()) {
            stop.store(true, std::memory_order_relaxed);
            return true;
        }
        if (std::this_thread::get_id() != owner) return false;
        if (percent >= 0) {
            fraction = std::max(fraction, std::min(1.0, percent / 100.0));
        } else {
            if ((++calls & 255u) != 0) return false;
            double t = strata_now();
            if (t - last_report < 0.05) return false;
            last_report = t;
        }
        if (strata_progress(ctx, what, fraction) != STRATA_OK) {
            stop.store(true, std::memory_order_relaxed);
            return true;
        }
        return false;
    }
    strata_context *ctx;
    const char *what;
    std::thread::id owner;
    std::atomic<bool> stop{false};
    double fraction = 0;
    unsigned calls = 0;
    double last_report = 0;
};

/* Wraps a finished grid in a handle (refcount 1) with its cached numbers;
 * call inside the caller's arena (the counts run TBB reductions). */
strata_volume *new_volume(FloatGrid::Ptr grid, double band);

/* The level set of grid's zero crossing, rebuilt at voxel size `voxel` with
 * a half-width of `band` voxels (levelSetRebuild: mesh the surface, then
 * voxelise it again). Defined in vdb_ops.cpp. Runs in the current arena. */
FloatGrid::Ptr rebuild_level_set(const FloatGrid &grid, double voxel, double band,
                                 ProgressInterrupter *interrupter);

/* The status of an operation its interrupter stopped: a stop request
 * ("<what>: stopped by a signal", set here), or the progress callback's
 * "<what>: interrupted" (already recorded by strata_progress). */
inline strata_status stopped_status(strata_context *ctx, const char *what) {
    return strata_stop_requested() ? strata_check_stop(ctx, what) : STRATA_ERR_INTERRUPTED;
}

/* The common end of every operation that makes a volume: an interrupted or
 * empty result is released and reported, then the final progress call (which
 * may itself interrupt) decides whether the caller gets it. */
inline strata_status finish_volume(strata_context *ctx, const char *what, bool stopped, strata_volume *v,
                                   strata_volume **out) {
    if (stopped || !v) {
        strata_volume_release(v);
        /* a stop request: "<what>: stopped by a signal"; else strata_progress
         * already recorded "<what>: interrupted" */
        if (stopped) return stopped_status(ctx, what);
        return strata_fail(ctx, STRATA_ERR_INTERNAL, "%s: OpenVDB returned no grid", what);
    }
    strata_status s = strata_progress(ctx, what, 1.0);
    if (s != STRATA_OK) {
        strata_volume_release(v);
        return s;
    }
    *out = v;
    return STRATA_OK;
}

/* `g` (active voxels: approximately a signed distance) re-normalised to a
 * true signed distance level set of its zero crossing with a half-width of
 * `band` voxels (fast sweeping; vdb_ops.cpp). */
FloatGrid::Ptr renormalise_level_set(FloatGrid::Ptr g, double band, bool lipschitz,
                                     ProgressInterrupter *interrupter);
/* Cuts a signed distance grid's band to `band` voxels (vdb_ops.cpp trim_band). */
void trim_level_set(FloatGrid &g, double band);

} // namespace strata_vdb

#endif
