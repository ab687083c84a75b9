/* The thread pool behind strata_parallel_for and the OpenVDB bridge: the same
 * results for any thread count, never more threads than the context allows
 * (in a loop and in a volume call), stops skip the chunks not yet started,
 * the lowest failing chunk is reported, and STRATA_MAX_THREADS is refused. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "core/core.h"
#include "bridge/vdb.h"
#include <dirent.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* ---- the same numbers and the same chunks for every thread count ---- */

enum { N = 100000, GRAIN = 777, NCHUNKS = (N + GRAIN - 1) / GRAIN };

typedef struct work {
    double *out;
    size_t begin[NCHUNKS], end[NCHUNKS]; /* the range each chunk was given */
} work;

static strata_status compute(void *u, size_t b, size_t e) {
    work *w = u;
    size_t c = b / GRAIN;
    w->begin[c] = b;
    w->end[c] = e;
    double acc = 0; /* a running sum inside the chunk: depends on where it starts */
    for (size_t i = b; i < e; i++) {
        acc += strata_rng_double(11, 3, i) * 0.25;
        w->out[i] = acc * (double)(i % 97) + 1.0 / (double)(i + 1);
    }
    return STRATA_OK;
}

static void test_same_results(strata_context *ctx) {
    static const int threads[] = {7, 1, 2};
    double *ref = NULL;
    work *first = NULL;
    for (int t = 0; t < 3; t++) {
        work *w = calloc(1, sizeof *w);
        double *out = calloc(N, sizeof *out);
        CHECK(w && out);
        if (!w || !out) { free(w); free(out); break; }
        w->out = out;
        CHECK_OK(ctx, strata_context_set_threads(ctx, threads[t]));
        CHECK_OK(ctx, strata_parallel_for(ctx, N, GRAIN, compute, w));
        if (!ref) {
            ref = out;
            first = w;
            continue;
        }
        CHECK(memcmp(ref, out, N * sizeof *out) == 0);
        CHECK(memcmp(first->begin, w->begin, sizeof w->begin) == 0);
        CHECK(memcmp(first->end, w->end, sizeof w->end) == 0);
        free(out);
        free(w);
    }
    free(ref);
    free(first);
}

/* ---- how many threads run a loop's chunks ---- */

typedef struct seen {
    pthread_mutex_t lock;
    pthread_t ids[STRATA_MAX_THREADS + 8];
    int nids;
    int inside, peak; /* chunks running now, the most at once (atomics) */
} seen;

static void nap_ms(int ms) {
    struct timespec ts = {0, ms * 1000000L};
    nanosleep(&ts, NULL);
}

/* Sleeps instead of computing, so every thread the pool lets in gets chunks
 * even on a busy machine with fewer cores than threads. */
static strata_status record_thread(void *u, size_t b, size_t e) {
    seen *s = u;
    int now = __atomic_add_fetch(&s->inside, 1, __ATOMIC_SEQ_CST);
    int peak = __atomic_load_n(&s->peak, __ATOMIC_SEQ_CST);
    while (now > peak && !__atomic_compare_exchange_n(&s->peak, &peak, now, 0, __ATOMIC_SEQ_CST, __ATOMIC_SEQ_CST)) {}
    pthread_t self = pthread_self();
    pthread_mutex_lock(&s->lock);
    int known = 0;
    for (int i = 0; i < s->nids; i++) known |= pthread_equal(s->ids[i], self);
    if (!known && s->nids < (int)(sizeof s->ids / sizeof s->ids[0])) s->ids[s->nids++] = self;
    pthread_mutex_unlock(&s->lock);
    nap_ms(1);
    __atomic_sub_fetch(&s->inside, 1, __ATOMIC_SEQ_CST);
    return STRATA_OK;
}

static void test_loop_threads(strata_context *ctx) {
    static const int threads[] = {7, 1, 2};
    for (int t = 0; t < 3; t++) {
        seen s;
        memset(&s, 0, sizeof s);
        pthread_mutex_init(&s.lock, NULL);
        CHECK_OK(ctx, strata_context_set_threads(ctx, threads[t]));
        CHECK_OK(ctx, strata_parallel_for(ctx, 300, 1, record_thread, &s));
        if (s.nids > threads[t] || s.peak > threads[t])
            fprintf(stderr, "threads %d: %d distinct threads, %d at once\n", threads[t], s.nids, s.peak);
        CHECK(s.nids <= threads[t]);
        CHECK(s.peak <= threads[t]);
        if (threads[t] == 1) {
            /* one thread runs inline, on the caller */
            CHECK(s.nids == 1 && pthread_equal(s.ids[0], pthread_self()));
        } else {
            /* the pool really runs chunks in parallel; 7 threads also on a
             * machine with fewer cores (pool.cpp raises TBB's worker limit) */
            if (s.nids < 2) fprintf(stderr, "threads %d: only %d thread ran chunks\n", threads[t], s.nids);
            CHECK(s.nids >= 2);
            if (threads[t] == 7) CHECK(s.nids > 2);
        }
        pthread_mutex_destroy(&s.lock);
    }
}

/* ---- how many threads do the work of a volume call ----
 * OpenVDB's workers cannot be hooked from C, so the threads that did the work
 * are read from the kernel: the CPU time of every thread of this process
 * (/proc/self/task/TID/stat) before and after the call. */

enum { MAX_TASKS = 1024 };
typedef struct task_times { int n; long tid[MAX_TASKS]; unsigned long ticks[MAX_TASKS]; } task_times;

static void read_task_times(task_times *tt) {
    tt->n = 0;
    DIR *d = opendir("/proc/self/task");
    if (!d) return;
    struct dirent *de;
    while ((de = readdir(d)) && tt->n < MAX_TASKS) {
        if (de->d_name[0] == '.') continue;
        char path[300], buf[1024];
        snprintf(path, sizeof path, "/proc/self/task/%s/stat", de->d_name);
        FILE *f = fopen(path, "r");
        if (!f) continue;
        size_t len = fread(buf, 1, sizeof buf - 1, f);
        fclose(f);
        buf[len] = 0;
        const char *p = strrchr(buf, ')'); /* the command name may hold spaces */
        unsigned long ut = 0, st = 0;
        if (!p || sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &ut, &st) != 2) continue;
        tt->tid[tt->n] = atol(de->d_name);
        tt->ticks[tt->n] = ut + st;
        tt->n++;
    }
    closedir(d);
}

/* Threads that used at least 5% of the CPU time spent between the two
 * readings (and 3 clock ticks): a worker that only woke up is not counted. */
static int busy_threads(const task_times *before, const task_times *after) {
    unsigned long delta[MAX_TASKS], total = 0;
    for (int i = 0; i < after->n; i++) {
        unsigned long was = 0;
        for (int j = 0; j < before->n; j++)
            if (before->tid[j] == after->tid[i]) was = before->ticks[j];
        delta[i] = after->ticks[i] > was ? after->ticks[i] - was : 0;
        total += delta[i];
    }
    int busy = 0;
    for (int i = 0; i < after->n; i++)
        if (delta[i] >= 3 && delta[i] * 20 >= total) busy++;
    return busy;
}

/* Threads busy during one volume from a fine sphere (about a second of CPU). */
static int volume_threads(strata_context *ctx, const strata_geo *sphere) {
    strata_volume_opts o = {0.006, 0, 0, STRATA_FILL_CLOSED, 0};
    strata_volume *v = NULL;
    task_times *before = calloc(1, sizeof *before), *after = calloc(1, sizeof *after);
    if (!before || !after) { free(before); free(after); return -1; }
    read_task_times(before);
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, sphere, &o, &v));
    read_task_times(after);
    CHECK(v && strata_volume_voxel_count(v) > 1000000);
    strata_volume_release(v);
    int busy = busy_threads(before, after);
    free(before);
    free(after);
    return busy;
}

static void test_volume_threads(strata_context *ctx) {
    const double c[3] = {0, 0, 0};
    strata_geo *sphere = test_uv_sphere(ctx, c, 1.0, 96, 192, 0.05);
    CHECK(sphere != NULL);
    if (!sphere) return;
    task_times probe;
    read_task_times(&probe);
    CHECK(probe.n >= 1); /* /proc is readable */
    CHECK_OK(ctx, strata_context_set_threads(ctx, 2));
    int two = volume_threads(ctx, sphere);
    /* the control: at 7 the same measurement sees more than 2 threads, which
     * only the pool's 7-thread arena can give on a machine with 2 cores */
    CHECK_OK(ctx, strata_context_set_threads(ctx, 7));
    int seven = volume_threads(ctx, sphere);
    fprintf(stderr, "volume call: %d busy threads at --threads 2, %d at --threads 7\n", two, seven);
    CHECK(two >= 1 && two <= 2);
    CHECK(seven > 2 && seven <= 7);
    strata_geo_release(sphere);
}

/* ---- stops and failures ---- */

typedef struct stopper { int ran; int stop_after; } stopper;

static strata_status stop_midway(void *u, size_t b, size_t e) {
    stopper *s = u;
    /* as the signal handler does, from inside the loop */
    if (__atomic_add_fetch(&s->ran, 1, __ATOMIC_SEQ_CST) == s->stop_after) strata_request_stop(STRATA_STOP_SIGNAL);
    nap_ms(1);
    return STRATA_OK;
}

static strata_status long_loop(strata_context *ctx, void *user) {
    stopper *s = user;
    return strata_parallel_for(ctx, 4000, 1, stop_midway, s);
}

static strata_status fail_two(void *u, size_t b, size_t e) {
    if (b <= 5000 && 5000 < e) return STRATA_ERR_INVALID;
    if (b <= 90000 && 90000 < e) return STRATA_ERR_PARSE;
    return STRATA_OK;
}

static void test_stop_and_failures(strata_context *ctx) {
    static const int threads[] = {1, 2, 7};
    for (int t = 0; t < 3; t++) {
        CHECK_OK(ctx, strata_context_set_threads(ctx, threads[t]));
        stopper s = {0, 10};
        strata_clear_stop();
        strata_status st = strata_parallel_for(ctx, 1000, 1, stop_midway, &s);
        int stopped = strata_stop_requested() != 0;
        strata_clear_stop();
        CHECK(stopped);
        CHECK(st == STRATA_ERR_INTERRUPTED);
        CHECK(strstr(strata_last_error(ctx), "parallel work") != NULL);
        CHECK(strstr(strata_last_error(ctx), "stopped by a signal") != NULL);
        /* chunks already running when the stop came may finish; no new one starts */
        if (s.ran > 10 + 2 * threads[t])
            fprintf(stderr, "threads %d: %d chunks ran after a stop at the 10th\n", threads[t], s.ran);
        CHECK(s.ran >= 10 && s.ran <= 10 + 2 * threads[t]);
        if (threads[t] == 1) CHECK(s.ran == 10);

        /* a stop from another thread lands within a second (4 s of chunks) */
        stopper never = {0, -1};
        test_check_stop(ctx, "parallel work", long_loop, &never);
        CHECK(never.ran < 4000);

        /* the lowest failing chunk's status, whatever the thread count */
        CHECK(strata_parallel_for(ctx, 100000, 100, fail_two, NULL) == STRATA_ERR_INVALID);
        CHECK(strstr(strata_last_error(ctx), "parallel work failed: invalid argument") != NULL);
    }
}

/* ---- the limit ---- */

static void test_limit(void) {
    strata_context *ctx = strata_context_new();
    CHECK(ctx != NULL);
    if (!ctx) return;
    int dflt = strata_context_threads(ctx);
    CHECK(dflt >= 1 && dflt <= STRATA_MAX_THREADS);
    CHECK_OK(ctx, strata_context_set_threads(ctx, 3));
    CHECK(strata_context_set_threads(ctx, STRATA_MAX_THREADS + 1) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "257") != NULL && strstr(strata_last_error(ctx), "256") != NULL);
    CHECK(strata_context_threads(ctx) == 3); /* left as it was */
    CHECK(strata_context_set_threads(ctx, 1 << 30) == STRATA_ERR_INVALID);
    CHECK_OK(ctx, strata_context_set_threads(ctx, STRATA_MAX_THREADS));
    CHECK(strata_context_threads(ctx) == STRATA_MAX_THREADS);
    CHECK_OK(ctx, strata_context_set_threads(ctx, 0)); /* all cores, within the limit */
    CHECK(strata_context_threads(ctx) == dflt);
    strata_context_release(ctx);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    CHECK(ctx != NULL);
    if (!ctx) return test_finish();
    test_same_results(ctx);
    test_loop_threads(ctx);
    test_volume_threads(ctx);
    test_stop_and_failures(ctx);
    test_limit();
    strata_context_release(ctx);
    return test_finish();
}
