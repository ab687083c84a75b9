/* Rotation-minimising frames along a polyline by the double reflection method:
 * Wang, Juettler, Zheng, Liu, "Computation of rotation minimizing frames",
 * ACM Transactions on Graphics 27(1), 2008, algorithm 1. Each step reflects
 * the frame in the plane bisecting the chord x[i] -> x[i+1], then in the plane
 * that takes the reflected tangent onto the next tangent. Two reflections make
 * a rotation, so frames never flip, and the error is fourth order in the step
 * (far better than projecting the previous normal, which drifts and flips at
 * inflections), which is why sweeps use it rather than Frenet frames (those
 * are undefined on straight parts and flip at every inflection). */
#include "geo/curve.h"
#include <math.h>

static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void cross(const double a[3], const double b[3], double o[3]) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
static double normalise(double v[3]) {
    double l = sqrt(dot(v, v));
    if (l > 0) for (int q = 0; q < 3; q++) v[q] /= l;
    return l;
}
/* v reflected in the plane through the origin with normal d (|d|^2 = dd) */
static void reflect(const double v[3], const double d[3], double dd, double o[3]) {
    double f = 2.0 * dot(d, v) / dd;
    for (int q = 0; q < 3; q++) o[q] = v[q] - f * d[q];
}
/* v rotated by angle a about unit axis k (Rodrigues); v is perpendicular to k here */
static void rotate(const double v[3], const double k[3], double a, double o[3]) {
    double kv[3], c = cos(a), s = sin(a), kd = dot(k, v);
    cross(k, v, kv);
    for (int q = 0; q < 3; q++) o[q] = v[q] * c + kv[q] * s + k[q] * kd * (1 - c);
}

static void chord(const float *P, size_t a, size_t b, double d[3]) {
    for (int q = 0; q < 3; q++) d[q] = (double)P[3 * b + q] - P[3 * a + q];
}

/* One double-reflection step: frame (t0, r0) at x0 to the frame at x1 with tangent t1. */
static void step(const double v1[3], const double t0[3], const double r0[3], const double t1[3], double r1[3]) {
    double c1 = dot(v1, v1), rL[3], tL[3], v2[3];
    reflect(r0, v1, c1, rL);
    reflect(t0, v1, c1, tL);
    for (int q = 0; q < 3; q++) v2[q] = t1[q] - tL[q];
    double c2 = dot(v2, v2);
    /* c2 == 0: the first reflection already maps the tangent onto t1 */
    if (c2 > 1e-30) reflect(rL, v2, c2, r1);
    else for (int q = 0; q < 3; q++) r1[q] = rL[q];
    /* re-orthogonalise against rounding: keeps |r| = 1 and r . t = 0 over
     * hundreds of thousands of steps */
    double d = dot(r1, t1);
    for (int q = 0; q < 3; q++) r1[q] -= d * t1[q];
    normalise(r1);
}

strata_status strata_curve_frames(strata_context *ctx, const strata_geo *c, double *frames) {
    strata_status s = strata_curve_check(ctx, c, "frames");
    if (s) return s;
    const float *P = strata_geo_P(c);
    size_t n = c->npoints;
    int closed = c->closed;
    /* tangents: the bisector of the two unit segment directions at a point, so
     * a corner's cross-section is symmetric; the segment direction at open ends */
    for (size_t i = 0; i < n; i++) {
        double a[3] = {0, 0, 0}, b[3] = {0, 0, 0}, *t = frames + 9 * i;
        int has_prev = closed || i > 0, has_next = closed || i + 1 < n;
        if (has_prev) { chord(P, (i + n - 1) % n, i, a); normalise(a); }
        if (has_next) { chord(P, i, (i + 1) % n, b); normalise(b); }
        for (int q = 0; q < 3; q++) t[q] = a[q] + b[q];
        if (normalise(t) < 1e-6)
            return strata_fail(ctx, STRATA_ERR_INVALID, "frames: the curve turns back on itself at point %d", (int)i + 1);
    }
    /* first up: world +Y without its tangential part, so a flat profile lies flat */
    double *t0 = frames, *u0 = frames + 3;
    double up[3] = {0, 1, 0};
    if (fabs(t0[1]) > 0.999) { up[0] = 1; up[1] = 0; }
    double d = dot(up, t0);
    for (int q = 0; q < 3; q++) u0[q] = up[q] - d * t0[q];
    normalise(u0);
    for (size_t i = 0; i + 1 < n; i++) {
        double v1[3];
        chord(P, i, i + 1, v1);
        step(v1, frames + 9 * i, frames + 9 * i + 3, frames + 9 * (i + 1), frames + 9 * (i + 1) + 3);
    }
    if (closed) {
        /* carry the last frame across the closing segment and measure how far it
         * has turned from the first about the first tangent; take that back
         * gradually by arc length so the seam meets without a jump */
        double v1[3], r_end[3], x[3];
        chord(P, n - 1, 0, v1);
        step(v1, frames + 9 * (n - 1), frames + 9 * (n - 1) + 3, t0, r_end);
        cross(u0, r_end, x);
        double twist = atan2(dot(x, t0), dot(u0, r_end));
        double L = 0, *acc = strata_malloc(n * sizeof *acc);
        if (!acc) return strata_fail(ctx, STRATA_ERR_NOMEM, "frames: out of memory");
        for (size_t i = 0; i < n; i++) {
            acc[i] = L;
            chord(P, i, (i + 1) % n, v1);
            L += sqrt(dot(v1, v1));
        }
        for (size_t i = 1; i < n; i++) {
            double r[3], *f = frames + 9 * i;
            rotate(f + 3, f, -twist * acc[i] / L, r);
            for (int q = 0; q < 3; q++) f[3 + q] = r[q];
        }
        strata_free(acc);
    }
    for (size_t i = 0; i < n; i++) {
        double *f = frames + 9 * i;
        cross(f, f + 3, f + 6); /* right = tangent x up */
    }
    return STRATA_OK;
}
