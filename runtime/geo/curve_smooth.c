/* Curve smoothing into a dense polyline (see curve.h).
 *
 * Catmull-Rom: centripetal parameterisation (knot interval = distance^0.5),
 * Yuksel, Schaefer, Keyser, "Parameterization and applications of Catmull-Rom
 * curves", Computer-Aided Design 43(7), 2011: the only alpha for which a span
 * has no cusp or self-intersection. Each span is evaluated as a cubic Hermite
 * segment whose tangents are the non-uniform Catmull-Rom tangents (the
 * Barry-Goldman pyramid written in closed form):
 *   m1 = (P1-P0)/d0 - (P2-P0)/(d0+d1) + (P2-P1)/d1, scaled by d1 to [0, 1].
 *
 * Bezier: the points are a control polygon of a uniform cubic B-spline; each
 * span is converted to its cubic Bezier control points (Boehm):
 *   B0 = (P0 + 4 P1 + P2)/6, B1 = (2 P1 + P2)/3, B2 = (P1 + 2 P2)/3, B3 = (P1 + 4 P2 + P3)/6
 * and evaluated in Bernstein form.
 *
 * Open ends use a phantom point reflected through the end point
 * (P[-1] = 2 P[0] - P[1]): both methods then start and end exactly at the
 * curve's end points, and the end tangent points along the first segment. */
#include "geo/curve.h"
#include <math.h>

#define MAX_SEGMENTS 1024
#define MAX_OUTPUT ((size_t)1 << 26)

/* Control point i of the curve, with phantom points past the ends of open curves. */
static void control(const float *P, size_t n, int closed, long i, double out[3]) {
    if (closed) {
        long m = (long)n;
        long k = ((i % m) + m) % m;
        for (int q = 0; q < 3; q++) out[q] = P[3 * k + q];
        return;
    }
    if (i < 0) {
        for (int q = 0; q < 3; q++) out[q] = 2.0 * P[q] - P[3 + q];
    } else if ((size_t)i >= n) {
        for (int q = 0; q < 3; q++) out[q] = 2.0 * P[3 * (n - 1) + q] - P[3 * (n - 2) + q];
    } else {
        for (int q = 0; q < 3; q++) out[q] = P[3 * i + q];
    }
}

static double dist(const double a[3], const double b[3]) {
    double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

static void catmull_rom(const double p[4][3], double t, double out[3]) {
    double d0 = sqrt(dist(p[0], p[1])), d1 = sqrt(dist(p[1], p[2])), d2 = sqrt(dist(p[2], p[3]));
    /* validated curves have no zero-length segment, so d0, d1, d2 > 0 */
    double h00 = 2 * t * t * t - 3 * t * t + 1, h10 = t * t * t - 2 * t * t + t;
    double h01 = -2 * t * t * t + 3 * t * t, h11 = t * t * t - t * t;
    for (int q = 0; q < 3; q++) {
        double m1 = (p[1][q] - p[0][q]) / d0 - (p[2][q] - p[0][q]) / (d0 + d1) + (p[2][q] - p[1][q]) / d1;
        double m2 = (p[2][q] - p[1][q]) / d1 - (p[3][q] - p[1][q]) / (d1 + d2) + (p[3][q] - p[2][q]) / d2;
        out[q] = h00 * p[1][q] + h10 * m1 * d1 + h01 * p[2][q] + h11 * m2 * d1;
    }
}

static void bspline_bezier(const double p[4][3], double t, double out[3]) {
    double s = 1 - t;
    double w0 = s * s * s, w1 = 3 * s * s * t, w2 = 3 * s * t * t, w3 = t * t * t;
    for (int q = 0; q < 3; q++) {
        double b0 = (p[0][q] + 4 * p[1][q] + p[2][q]) / 6, b1 = (2 * p[1][q] + p[2][q]) / 3;
        double b2 = (p[1][q] + 2 * p[2][q]) / 3, b3 = (p[1][q] + 4 * p[2][q] + p[3][q]) / 6;
        out[q] = w0 * b0 + w1 * b1 + w2 * b2 + w3 * b3;
    }
}

strata_status strata_curve_smooth(strata_context *ctx, const strata_geo *c, const strata_smooth_opts *o,
                                  strata_geo **out) {
    *out = NULL;
    int segs = o->segments ? o->segments : 8;
    if (segs < 1 || segs > MAX_SEGMENTS)
        return strata_fail(ctx, STRATA_ERR_INVALID, "smooth: segments must be 1 to %d (got %d)", MAX_SEGMENTS, segs);
    if (o->method != STRATA_SMOOTH_CATMULL_ROM && o->method != STRATA_SMOOTH_BEZIER)
        return strata_fail(ctx, STRATA_ERR_INVALID, "smooth: unknown method %d", (int)o->method);
    strata_status s = strata_curve_check(ctx, c, "smooth");
    if (s) return s;
    size_t n = c->npoints, spans = c->closed ? n : n - 1;
    if ((double)spans * segs + 1 > (double)MAX_OUTPUT)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "smooth: %d spans x %d segments is more than %d points",
                           (int)spans, segs, (int)MAX_OUTPUT);
    size_t m = spans * (size_t)segs + (c->closed ? 0 : 1);
    strata_geo *g = strata_geo_new(STRATA_CURVE, m);
    uint32_t *seg = strata_malloc(m * sizeof *seg);
    float *tt = strata_malloc(m * sizeof *tt);
    if (!g || !seg || !tt) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "smooth: out of memory"); goto done; }
    g->closed = c->closed;
    const float *P = strata_geo_P(c);
    float *Q = strata_geo_P_write(g);
    size_t k = 0;
    for (size_t i = 0; i < spans; i++) {
        double p[4][3];
        for (int j = 0; j < 4; j++) control(P, n, c->closed, (long)i - 1 + j, p[j]);
        int last = !c->closed && i + 1 == spans;
        for (int j = 0; j < segs + (last ? 1 : 0); j++, k++) {
            double t = (double)j / segs, r[3];
            if (o->method == STRATA_SMOOTH_CATMULL_ROM) catmull_rom(p, t, r);
            else bspline_bezier(p, t, r);
            for (int q = 0; q < 3; q++) Q[3 * k + q] = (float)r[q];
            seg[k] = (uint32_t)i;
            tt[k] = (float)t;
        }
    }
    /* the control points themselves, exactly (no rounding drift from the
     * polynomial), where the curve passes through them */
    if (o->method == STRATA_SMOOTH_CATMULL_ROM)
        for (size_t i = 0; i < n; i++) {
            size_t at = i * (size_t)segs;
            if (at < m) for (int q = 0; q < 3; q++) Q[3 * at + q] = P[3 * i + q];
        }
    else if (!c->closed)
        for (int q = 0; q < 3; q++) { Q[q] = P[q]; Q[3 * (m - 1) + q] = P[3 * (n - 1) + q]; }
    s = strata_curve_copy_attrs(ctx, c, g, seg, tt);
done:
    strata_free(seg);
    strata_free(tt);
    if (s) strata_geo_release(g);
    else *out = g;
    return s;
}
