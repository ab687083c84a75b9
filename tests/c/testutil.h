/* Minimal test harness: CHECK records failures and goes on; the final line
 * is "N passed, N failed" so CI reads the counts. */
#ifndef STRATA_TESTUTIL_H
#define STRATA_TESTUTIL_H
#include <stdio.h>
#include <math.h>
#include "core/core.h"

extern int strata_test_passed, strata_test_failed;

#define CHECK(cond) do { if (cond) strata_test_passed++; else { strata_test_failed++; \
    fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); } } while (0)
#define CHECK_OK(ctx, expr) do { strata_status s_ = (expr); if (s_ == STRATA_OK) strata_test_passed++; \
    else { strata_test_failed++; fprintf(stderr, "%s:%d: %s -> %s: %s\n", __FILE__, __LINE__, #expr, \
    strata_status_name(s_), strata_last_error(ctx)); } } while (0)
#define CHECK_NEAR(a, b, tol) do { double a_ = (a), b_ = (b); if (fabs(a_ - b_) <= (tol)) strata_test_passed++; \
    else { strata_test_failed++; fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.9g, %s = %.9g\n", \
    __FILE__, __LINE__, #a, a_, #b, b_); } } while (0)

/* Scratch directory for this test binary (created). Returns a path inside it. */
const char *test_path(const char *name);
/* Writes bytes to a scratch file and returns its path. */
const char *test_write(const char *name, const void *data, size_t len);
/* Prints the summary line and returns the exit code. */
int test_finish(void);

#endif
