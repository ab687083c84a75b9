/* Sweep profiles: the built-in cross-sections and the profile check (see
 * curve.h). Profiles live in their own plane: x across (right), y up. */
#include "geo/curve.h"
#include <math.h>

/* Orientation of c relative to the line a -> b: twice the signed triangle area. */
static double orient(const double a[2], const double b[2], const double c[2]) {
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

static int on_segment(const double a[2], const double b[2], const double p[2]) {
    return fmin(a[0], b[0]) <= p[0] && p[0] <= fmax(a[0], b[0]) && fmin(a[1], b[1]) <= p[1] && p[1] <= fmax(a[1], b[1]);
}

/* 1 when closed segments ab and cd share a point (the classic orientation test,
 * collinear overlaps included) */
static int segments_meet(const double a[2], const double b[2], const double c[2], const double d[2]) {
    double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
    if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return 1;
    if (o1 == 0 && on_segment(a, b, c)) return 1;
    if (o2 == 0 && on_segment(a, b, d)) return 1;
    if (o3 == 0 && on_segment(c, d, a)) return 1;
    if (o4 == 0 && on_segment(c, d, b)) return 1;
    return 0;
}

strata_status strata_profile_check(strata_context *ctx, const strata_geo *profile) {
    strata_status s = strata_curve_check(ctx, profile, "profile");
    if (s) return s;
    const float *P = strata_geo_P(profile);
    size_t n = profile->npoints, nseg = profile->closed ? n : n - 1;
    /* z is ignored, so two points may coincide in the profile plane even though
     * the 3D check passed */
    for (size_t i = 0; i < nseg; i++) {
        size_t j = (i + 1) % n;
        if (hypot((double)P[3 * j] - P[3 * i], (double)P[3 * j + 1] - P[3 * i + 1]) < STRATA_CURVE_MIN_SEGMENT_M)
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "profile: points %d and %d coincide in the profile's x, y plane (segment %d has zero length)",
                               (int)i + 1, (int)j + 1, (int)i + 1);
    }
    for (size_t i = 0; i < nseg; i++) {
        double a[2] = {P[3 * i], P[3 * i + 1]}, b[2] = {P[3 * ((i + 1) % n)], P[3 * ((i + 1) % n) + 1]};
        for (size_t j = i + 1; j < nseg; j++) {
            double c[2] = {P[3 * j], P[3 * j + 1]}, d[2] = {P[3 * ((j + 1) % n)], P[3 * ((j + 1) % n) + 1]};
            int adjacent = j == i + 1 || (profile->closed && i == 0 && j == nseg - 1);
            int crossing;
            if (adjacent) {
                /* neighbours share a point; they only overlap when they fold back
                 * along the same line */
                const double *shared = j == i + 1 ? b : a, *far1 = j == i + 1 ? a : b, *far2 = j == i + 1 ? d : c;
                double v1[2] = {far1[0] - shared[0], far1[1] - shared[1]}, v2[2] = {far2[0] - shared[0], far2[1] - shared[1]};
                double cr = v1[0] * v2[1] - v1[1] * v2[0], dt = v1[0] * v2[0] + v1[1] * v2[1];
                crossing = fabs(cr) <= 1e-12 * (v1[0] * v1[0] + v1[1] * v1[1] + v2[0] * v2[0] + v2[1] * v2[1]) && dt > 0;
            } else crossing = segments_meet(a, b, c, d);
            if (crossing)
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "profile: segments %d (points %d-%d) and %d (points %d-%d) cross; a profile must not intersect itself",
                                   (int)i + 1, (int)i + 1, (int)((i + 1) % n) + 1, (int)j + 1, (int)j + 1, (int)((j + 1) % n) + 1);
        }
    }
    if (profile->closed) {
        double area = 0;
        for (size_t i = 0; i < n; i++) {
            size_t j = (i + 1) % n;
            area += (double)P[3 * i] * P[3 * j + 1] - (double)P[3 * j] * P[3 * i + 1];
        }
        if (fabs(area) < 1e-12) return strata_fail(ctx, STRATA_ERR_INVALID, "profile: a closed profile encloses no area");
    }
    return STRATA_OK;
}

static strata_status new_profile(strata_context *ctx, size_t n, int closed, strata_geo **out, float **P) {
    strata_geo *g = strata_geo_new(STRATA_CURVE, n);
    if (!g || !(*P = strata_geo_P_write(g))) {
        strata_geo_release(g);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "profile: out of memory");
    }
    g->closed = closed;
    *out = g;
    return STRATA_OK;
}

static int positive(double v) { return v > 0 && isfinite(v); }

strata_status strata_profile_flat(strata_context *ctx, double width, int segments, strata_geo **out) {
    *out = NULL;
    if (segments == 0) segments = 1;
    if (!positive(width)) return strata_fail(ctx, STRATA_ERR_INVALID, "profile_flat: width must be positive (got %g)", width);
    if (segments < 1 || segments > 4096)
        return strata_fail(ctx, STRATA_ERR_INVALID, "profile_flat: segments must be 1 to 4096 (got %d)", segments);
    float *P;
    strata_status s = new_profile(ctx, (size_t)segments + 1, 0, out, &P);
    if (s) return s;
    for (int i = 0; i <= segments; i++) P[3 * i] = (float)(width * ((double)i / segments - 0.5));
    return STRATA_OK;
}

strata_status strata_profile_u(strata_context *ctx, double width, double bank_height, double bank_width, strata_geo **out) {
    *out = NULL;
    if (!positive(width) || !positive(bank_height) || !positive(bank_width))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "profile_u: width, bank_height and bank_width must be positive (got %g, %g, %g)",
                           width, bank_height, bank_width);
    float *P;
    strata_status s = new_profile(ctx, 4, 0, out, &P);
    if (s) return s;
    double h = width / 2;
    const double xy[4][2] = {{-h - bank_width, bank_height}, {-h, 0}, {h, 0}, {h + bank_width, bank_height}};
    for (int i = 0; i < 4; i++) { P[3 * i] = (float)xy[i][0]; P[3 * i + 1] = (float)xy[i][1]; }
    return STRATA_OK;
}

strata_status strata_profile_circle(strata_context *ctx, double radius, int segments, strata_geo **out) {
    *out = NULL;
    if (!positive(radius)) return strata_fail(ctx, STRATA_ERR_INVALID, "profile_circle: radius must be positive (got %g)", radius);
    if (segments < 3 || segments > 4096)
        return strata_fail(ctx, STRATA_ERR_INVALID, "profile_circle: segments must be 3 to 4096 (got %d)", segments);
    float *P;
    strata_status s = new_profile(ctx, (size_t)segments, 1, out, &P);
    if (s) return s;
    const double pi = 3.14159265358979323846;
    for (int i = 0; i < segments; i++) {
        double a = -pi / 2 + 2 * pi * i / segments;
        P[3 * i] = (float)(radius * cos(a));
        P[3 * i + 1] = (float)(radius * sin(a));
    }
    return STRATA_OK;
}

strata_status strata_profile_arch(strata_context *ctx, double width, double height, double thickness, int segments,
                                  strata_geo **out) {
    *out = NULL;
    if (!positive(width) || !positive(height) || !positive(thickness))
        return strata_fail(ctx, STRATA_ERR_INVALID, "profile_arch: width, height and thickness must be positive (got %g, %g, %g)",
                           width, height, thickness);
    double a = width / 2, b = height;
    if (!(thickness < a && thickness < b))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "profile_arch: thickness %g must be less than half the width (%g) and the height (%g)",
                           thickness, a, b);
    if (segments < 2 || segments > 4096)
        return strata_fail(ctx, STRATA_ERR_INVALID, "profile_arch: segments must be 2 to 4096 (got %d)", segments);
    float *P;
    size_t m = (size_t)segments + 1;
    strata_status s = new_profile(ctx, 2 * m, 1, out, &P);
    if (s) return s;
    const double pi = 3.14159265358979323846;
    /* outer arc from the right foot over the top to the left foot, then the
     * inner arc back: counter-clockwise, the feet joined by flat bottom edges */
    for (size_t i = 0; i < m; i++) {
        double th = pi * (double)i / segments;
        P[3 * i] = (float)(a * cos(th));
        P[3 * i + 1] = (float)(b * sin(th));
        double ti = pi - th;
        P[3 * (m + i)] = (float)((a - thickness) * cos(ti));
        P[3 * (m + i) + 1] = (float)((b - thickness) * sin(ti));
    }
    /* exact feet on y = 0 (sin(pi) is not exactly 0) */
    P[3 * (m - 1) + 1] = 0;
    P[3 * m + 1] = 0;
    return STRATA_OK;
}
