/* Curve basics: validation, length, attribute interpolation and arc-length
 * resampling (see curve.h). */
#include "geo/curve.h"
#include <math.h>
#include <string.h>

/* Output point counts are capped so a tiny spacing cannot ask for gigabytes. */
#define MAX_CURVE_POINTS ((size_t)1 << 26)

static double seg_len(const float *P, size_t a, size_t b) {
    double d[3] = {(double)P[3 * b] - P[3 * a], (double)P[3 * b + 1] - P[3 * a + 1], (double)P[3 * b + 2] - P[3 * a + 2]};
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

strata_status strata_curve_check(strata_context *ctx, const strata_geo *c, const char *what) {
    if (!c || c->kind != STRATA_CURVE)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: expected a curve", what);
    size_t n = c->npoints, need = c->closed ? 3 : 2;
    if (n < need)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: a%s curve needs at least %d points (got %d)", what,
                           c->closed ? " closed" : "n open", (int)need, (int)n);
    const float *P = strata_geo_P(c);
    for (size_t i = 0; i < 3 * n; i++)
        if (!isfinite(P[i]))
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: point %d is not finite", what, (int)(i / 3) + 1);
    size_t nseg = c->closed ? n : n - 1;
    for (size_t i = 0; i < nseg; i++) {
        size_t j = (i + 1) % n;
        if (seg_len(P, i, j) < STRATA_CURVE_MIN_SEGMENT_M)
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: points %d and %d coincide (zero-length segment %d); remove the duplicate point",
                               what, (int)i + 1, (int)j + 1, (int)i + 1);
    }
    return STRATA_OK;
}

strata_status strata_curve_length(strata_context *ctx, const strata_geo *c, double *out_m) {
    strata_status s = strata_curve_check(ctx, c, "length");
    if (s) return s;
    const float *P = strata_geo_P(c);
    size_t n = c->npoints, nseg = c->closed ? n : n - 1;
    double L = 0;
    for (size_t i = 0; i < nseg; i++) L += seg_len(P, i, (i + 1) % n);
    *out_m = L;
    return STRATA_OK;
}

strata_status strata_curve_copy_attrs(strata_context *ctx, const strata_geo *src, strata_geo *dst,
                                      const uint32_t *seg, const float *t) {
    size_t n = src->npoints, m = dst->npoints;
    for (size_t i = 0; i < src->nattrs; i++) {
        const strata_attr *a = &src->attrs[i];
        if (a->cls == STRATA_DETAIL) {
            if (strata_geo_set_buffer(ctx, dst, STRATA_DETAIL, a->name, a->type, a->components, a->data))
                return strata_last_status(ctx);
            continue;
        }
        if (a->cls != STRATA_POINT || strcmp(a->name, "P") == 0) continue;
        void *d = strata_geo_add(ctx, dst, STRATA_POINT, a->name, a->type, a->components);
        if (!d) return strata_last_status(ctx);
        int nc = a->components;
        for (size_t k = 0; k < m; k++) {
            size_t i0 = seg[k], i1 = i0 + 1 < n ? i0 + 1 : (src->closed ? 0 : i0);
            float f = t[k];
            if (a->type == STRATA_FLOAT) {
                const float *s = a->data->data;
                float *o = d;
                for (int j = 0; j < nc; j++)
                    o[k * nc + j] = (float)((1.0 - f) * s[i0 * nc + j] + (double)f * s[i1 * nc + j]);
            } else {
                const int32_t *s = a->data->data;
                int32_t *o = d;
                size_t from = f < 0.5f ? i0 : i1;
                for (int j = 0; j < nc; j++) o[k * nc + j] = s[from * nc + j];
            }
        }
    }
    return STRATA_OK;
}

strata_status strata_curve_resample(strata_context *ctx, const strata_geo *c, double spacing_m, strata_geo **out) {
    *out = NULL;
    if (!(spacing_m > 0) || !isfinite(spacing_m))
        return strata_fail(ctx, STRATA_ERR_INVALID, "resample: spacing must be a positive number of metres (got %g)", spacing_m);
    strata_status s = strata_curve_check(ctx, c, "resample");
    if (s) return s;
    const float *P = strata_geo_P(c);
    size_t n = c->npoints, nseg = c->closed ? n : n - 1;
    /* cumulative arc length at each input point, summed in order (deterministic) */
    double *acc = strata_malloc((nseg + 1) * sizeof *acc);
    if (!acc) return strata_fail(ctx, STRATA_ERR_NOMEM, "resample: out of memory");
    acc[0] = 0;
    for (size_t i = 0; i < nseg; i++) acc[i + 1] = acc[i] + seg_len(P, i, (i + 1) % n);
    double L = acc[nseg];
    /* an even count of segments rather than exact spacing: no sliver segment at
     * the end, and the end point of an open curve is kept exactly */
    double want = floor(L / spacing_m + 0.5);
    size_t min_segs = c->closed ? 3 : 1;
    if (want < (double)min_segs) want = (double)min_segs;
    if (want > (double)MAX_CURVE_POINTS) {
        strata_free(acc);
        return strata_fail(ctx, STRATA_ERR_LIMIT, "resample: spacing %g m on a %.1f m curve gives %.0f points (at most %d)",
                           spacing_m, L, want, (int)MAX_CURVE_POINTS);
    }
    size_t segs = (size_t)want, m = c->closed ? segs : segs + 1;
    strata_geo *g = strata_geo_new(STRATA_CURVE, m);
    uint32_t *seg = strata_malloc(m * sizeof *seg);
    float *tt = strata_malloc(m * sizeof *tt);
    if (!g || !seg || !tt) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "resample: out of memory"); goto done; }
    g->closed = c->closed;
    float *Q = strata_geo_P_write(g);
    size_t j = 0;
    for (size_t k = 0; k < m; k++) {
        double target = L * (double)k / (double)segs;
        while (j + 1 < nseg && acc[j + 1] < target) j++;
        double len = acc[j + 1] - acc[j], f = (target - acc[j]) / len;
        if (f < 0) f = 0;
        if (f > 1) f = 1;
        size_t a = j, b = (j + 1) % n;
        if (!c->closed && k == m - 1) { a = n - 2; b = n - 1; f = 1; j = n - 2; }
        for (int q = 0; q < 3; q++) Q[3 * k + q] = (float)((1 - f) * P[3 * a + q] + f * P[3 * b + q]);
        seg[k] = (uint32_t)j;
        tt[k] = (float)f;
    }
    s = strata_curve_copy_attrs(ctx, c, g, seg, tt);
done:
    strata_free(acc);
    strata_free(seg);
    strata_free(tt);
    if (s) strata_geo_release(g);
    else *out = g;
    return s;
}
