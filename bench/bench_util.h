/* Helpers shared by the benchmarks (header only: each bench is one program). */
#ifndef STRATA_BENCH_UTIL_H
#define STRATA_BENCH_UTIL_H
#include <stdlib.h>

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
