/* Minimal test harness: CHECK records failures and goes on; the final line
 * is "N passed, N failed" so CI reads the counts. */
#ifndef STRATA_TESTUTIL_H
#define STRATA_TESTUTIL_H
#include <stdio.h>
#include <math.h>
#include "core/core.h"
#include "geo/geo.h"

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
/* Reads a whole file into a NUL-terminated buffer (the NUL is not counted in
 * *len). NULL if the file cannot be read. The caller frees it with free(). */
unsigned char *test_slurp(const char *path, size_t *len);
/* The unit cube 0..1 as a mesh of 8 points and 6 outward quads (counter-clockwise
 * seen from outside), no other attributes. NULL (with a message) on failure. */
strata_geo *test_cube(strata_context *ctx);
/* Out-of-memory sweep: for k = 1..max_steps, makes the k-th allocation fail and
 * runs op. Returns 1 when every failed run returned STRATA_ERR_NOMEM and a run
 * succeeded (the sweep stops there); otherwise prints why and returns 0.
 * op must release whatever it made, whether it fails or succeeds. */
int test_survives_oom(strata_context *ctx, long max_steps,
                      strata_status (*op)(strata_context *ctx, void *user), void *user);
/* A closed UV sphere of radius r around c (nlat x nlon, normals out); noise > 0
 * displaces points radially by r * noise * sin(7 theta) sin(9 phi). */
strata_geo *test_uv_sphere(strata_context *ctx, const double c[3], double r, int nlat, int nlon, double noise);
/* Number of "*.tmp.*" names (a writer's temporary files) in the folder holding path. */
int test_temp_files_beside(const char *path);
/* Whether path can be opened for reading. */
int test_exists(const char *path);
/* Runs op while a second thread asks for a stop (as the signal handler does)
 * 50 ms in; checks that op returns STRATA_ERR_INTERRUPTED within a second of
 * the request, with a message naming `name` and "stopped by a signal", and
 * that the flag is cleared afterwards. */
void test_check_stop(strata_context *ctx, const char *name, strata_status (*op)(strata_context *, void *), void *user);
/* Prints the summary line and returns the exit code. */
int test_finish(void);

#endif
