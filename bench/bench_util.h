/* Helpers shared by the benchmarks (header only: each bench is one program). */
#ifndef STRATA_BENCH_UTIL_H
#define STRATA_BENCH_UTIL_H
#include <stdlib.h>
#include <time.h>

/* Seconds of wall-clock time and of CPU time (every thread of the process),
 * for benches that define _POSIX_C_SOURCE 200809L before any header. */
#if defined(_POSIX_C_SOURCE) && _POSIX_C_SOURCE >= 199309L
static inline double bench_wall_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static inline double bench_cpu_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
#endif

static int bench_cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Median of n timings (sorts v in place): robust to one slow repeat. */
static inline double bench_median(double *v, int n) {
    qsort(v, (size_t)n, sizeof *v, bench_cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
#endif
