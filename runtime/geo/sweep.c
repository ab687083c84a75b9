/* Sweeping a profile along a path (report 3.1: "target geometry is created by
 * sweeping curves"). One ring of profile points per path point, placed in the
 * path's rotation-minimising frame (curve_frames.c: Wang et al. 2008), scaled
 * across by the path's "width" and turned about the tangent by its "tilt".
 * Rings are joined by quads split into two triangles; closed profiles on open
 * paths may be capped by ear clipping the profile polygon (Meisters, "Polygons
 * have ears", Amer. Math. Monthly 82, 1975: every simple polygon with more
 * than 3 corners has two non-overlapping ears, so clipping always finishes).
 * Points are shared across both seams and UVs are per corner, so a closed
 * result is watertight by topology while its UVs still run 0..1 and 0..L. */
#include "geo/curve.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#define MAX_SWEEP_POINTS ((size_t)1 << 28)

static double orient2(const double *a, const double *b, const double *c) {
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* Ear clipping of the simple polygon xy (m points, counter-clockwise) into
 * m - 2 counter-clockwise triangles (indices into xy). idx is scratch of m
 * entries. Returns the triangle count. */
static size_t ear_clip(const double *xy, size_t m, uint32_t *idx, uint32_t *tris) {
    size_t left = m, nt = 0, i = 0, misses = 0;
    for (size_t k = 0; k < m; k++) idx[k] = (uint32_t)k;
    while (left > 3) {
        size_t ip = (i + left - 1) % left, in = (i + 1) % left;
        const double *p = xy + 2 * idx[ip], *c = xy + 2 * idx[i], *q = xy + 2 * idx[in];
        int ear = orient2(p, c, q) > 0;
        for (size_t k = 0; ear && k < left; k++) {
            if (k == ip || k == i || k == in) continue;
            const double *r = xy + 2 * idx[k];
            /* a reflex corner on the diagonal also blocks it: boundary counts as inside */
            if (orient2(p, c, r) >= 0 && orient2(c, q, r) >= 0 && orient2(q, p, r) >= 0) ear = 0;
        }
        /* after a full round without an ear only degenerate (collinear) corners
         * are left; clip one anyway so the cap stays closed */
        if (ear || misses > left) {
            tris[3 * nt] = idx[ip]; tris[3 * nt + 1] = idx[i]; tris[3 * nt + 2] = idx[in];
            nt++;
            memmove(idx + i, idx + i + 1, (left - i - 1) * sizeof *idx);
            left--;
            if (i >= left) i = 0;
            misses = 0;
        } else {
            i = (i + 1) % left;
            misses++;
        }
    }
    tris[3 * nt] = idx[0]; tris[3 * nt + 1] = idx[1]; tris[3 * nt + 2] = idx[2];
    return nt + 1;
}

/* A float, 1-component point attribute of the path, or NULL; errors on a
 * different shape or a bad value. */
static strata_status path_attr(strata_context *ctx, const strata_geo *path, const char *name, int need_positive,
                               const float **out) {
    *out = NULL;
    const strata_attr *a = strata_geo_find(path, STRATA_POINT, name);
    if (!a) return STRATA_OK;
    if (a->type != STRATA_FLOAT || a->components != 1)
        return strata_fail(ctx, STRATA_ERR_INVALID, "sweep: the path's '%s' must be one float per point (got %d %s)",
                           name, a->components, a->type == STRATA_INT ? "ints" : "floats");
    const float *v = a->data->data;
    for (size_t i = 0; i < path->npoints; i++)
        if (!isfinite(v[i]) || (need_positive && !(v[i] > 0)))
            return strata_fail(ctx, STRATA_ERR_INVALID, "sweep: the path's '%s' at point %d is %g (must be %s)", name,
                               (int)i + 1, (double)v[i], need_positive ? "positive" : "finite");
    *out = v;
    return STRATA_OK;
}

strata_status strata_curve_sweep(strata_context *ctx, const strata_geo *path, const strata_geo *profile,
                                 const strata_sweep_opts *o, strata_geo **out) {
    *out = NULL;
    strata_status s = strata_curve_check(ctx, path, "sweep: path");
    if (s) return s;
    if ((s = strata_profile_check(ctx, profile))) return s;
    const float *width, *tilt;
    if ((s = path_attr(ctx, path, "width", 1, &width))) return s;
    if ((s = path_attr(ctx, path, "tilt", 0, &tilt))) return s;
    size_t n = path->npoints, m = profile->npoints;
    int pclosed = path->closed, fclosed = profile->closed;
    if ((double)n * (double)m > (double)MAX_SWEEP_POINTS)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "sweep: %d path points x %d profile points is more than %d points",
                           (int)n, (int)m, (int)MAX_SWEEP_POINTS);
    size_t ns = pclosed ? n : n - 1, ms = fclosed ? m : m - 1;
    int caps = o && o->caps && fclosed && !pclosed;
    size_t nside = 2 * ns * ms, ncap = caps ? 2 * (m - 2) : 0, nt = nside + ncap;

    double *frames = strata_malloc(9 * n * sizeof *frames);
    double *xy = strata_malloc(2 * m * sizeof *xy);
    double *u = strata_malloc((m + 1) * sizeof *u);
    double *v = strata_malloc((n + 1) * sizeof *v);
    uint32_t *tris = strata_malloc(3 * nt * sizeof *tris);
    uint32_t *scratch = strata_malloc(m * sizeof *scratch);
    uint32_t *cap = strata_malloc(3 * m * sizeof *cap);
    double *rev = strata_malloc(2 * m * sizeof *rev);
    strata_geo *g = strata_geo_new(STRATA_MESH, n * m);
    if (!frames || !xy || !u || !v || !tris || !scratch || !cap || !rev || !g) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "sweep: out of memory");
        goto done;
    }
    if ((s = strata_curve_frames(ctx, path, frames))) {
        /* name the operation in the message ("frames: ..." alone would be vague);
         * copied first because strata_fail overwrites the message it formats */
        char msg[512];
        const char *e = strata_last_error(ctx);
        snprintf(msg, sizeof msg, "%s", strncmp(e, "frames: ", 8) ? e : e + 8);
        s = strata_fail(ctx, s, "sweep: path: %s", msg);
        goto done;
    }
    const float *PP = strata_geo_P(profile), *QP = strata_geo_P(path);
    double area2 = 0;
    for (size_t j = 0; j < m; j++) { xy[2 * j] = PP[3 * j]; xy[2 * j + 1] = PP[3 * j + 1]; }
    if (fclosed)
        for (size_t j = 0; j < m; j++) {
            size_t k = (j + 1) % m;
            area2 += xy[2 * j] * xy[2 * k + 1] - xy[2 * k] * xy[2 * j + 1];
        }
    /* faces face the left of the profile's direction; for a counter-clockwise
     * closed profile that is inward, so turn them round */
    int flip = fclosed && area2 > 0;
    /* u: profile arc length 0..1 (m + 1 entries: the closing seam gets 1) */
    u[0] = 0;
    for (size_t j = 0; j < ms; j++) {
        size_t k = (j + 1) % m;
        u[j + 1] = u[j] + hypot(xy[2 * k] - xy[2 * j], xy[2 * k + 1] - xy[2 * j + 1]);
    }
    for (size_t j = 1; j <= ms; j++) u[j] /= u[ms];
    /* v: path arc length in metres */
    v[0] = 0;
    for (size_t i = 0; i < ns; i++) {
        size_t k = (i + 1) % n;
        double d[3] = {(double)QP[3 * k] - QP[3 * i], (double)QP[3 * k + 1] - QP[3 * i + 1], (double)QP[3 * k + 2] - QP[3 * i + 2]};
        v[i + 1] = v[i] + sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }

    float *P = strata_geo_P_write(g);
    const double deg = 3.14159265358979323846 / 180.0;
    /* the loops over path points poll the stop flag every 256 rings (at most
     * MAX_SWEEP_POINTS points in all, so a ring is short) */
    for (size_t i = 0; i < n; i++) {
        if ((i & 255) == 255 && (s = strata_check_stop(ctx, "sweep"))) goto done;
        const double *U = frames + 9 * i + 3, *R = frames + 9 * i + 6;
        double w = width ? width[i] : 1.0, th = tilt ? tilt[i] * deg : 0.0, c = cos(th), sn = sin(th);
        /* rotation about the tangent by the right-hand rule: T x R = -U, T x U = R */
        double R2[3], U2[3];
        for (int q = 0; q < 3; q++) { R2[q] = R[q] * c - U[q] * sn; U2[q] = U[q] * c + R[q] * sn; }
        for (size_t j = 0; j < m; j++) {
            double x = xy[2 * j] * w, y = xy[2 * j + 1];
            for (int q = 0; q < 3; q++) P[3 * (i * m + j) + q] = (float)(QP[3 * i + q] + x * R2[q] + y * U2[q]);
        }
    }
    size_t t = 0;
    if ((s = strata_check_stop(ctx, "sweep"))) goto done;
    for (size_t i = 0; i < ns; i++)
        for (size_t j = 0; j < ms; j++) {
            if (j == 0 && (i & 255) == 255 && (s = strata_check_stop(ctx, "sweep"))) goto done;
            uint32_t a = (uint32_t)(i * m + j), b = (uint32_t)(i * m + (j + 1) % m);
            uint32_t d = (uint32_t)(((i + 1) % n) * m + j), c = (uint32_t)(((i + 1) % n) * m + (j + 1) % m);
            uint32_t q[6] = {a, b, c, a, c, d};
            if (flip) { q[1] = c; q[2] = b; q[4] = d; q[5] = c; }
            memcpy(tris + 3 * t, q, sizeof q);
            t += 2;
        }
    size_t ncap_tris = 0;
    if (caps) {
        /* clip the profile polygon once, counter-clockwise in the profile plane;
         * width scaling and tilt are affine per ring, so the same triangles fit
         * every ring. A counter-clockwise triangle there faces -T (R x U = -T):
         * right for the start cap, reversed for the end cap. */
        double *ccw = xy;
        if (!flip) { /* clockwise profile: clip the reversed polygon */
            ccw = rev;
            for (size_t j = 0; j < m; j++) { rev[2 * j] = xy[2 * (m - 1 - j)]; rev[2 * j + 1] = xy[2 * (m - 1 - j) + 1]; }
        }
        ncap_tris = ear_clip(ccw, m, scratch, cap);
        /* back to the profile's own numbering (renaming keeps the winding) */
        if (!flip)
            for (size_t k = 0; k < 3 * ncap_tris; k++) cap[k] = (uint32_t)(m - 1 - cap[k]);
        uint32_t last = (uint32_t)((n - 1) * m);
        for (size_t k = 0; k < ncap_tris; k++, t++) {
            tris[3 * t] = cap[3 * k]; tris[3 * t + 1] = cap[3 * k + 1]; tris[3 * t + 2] = cap[3 * k + 2];
        }
        for (size_t k = 0; k < ncap_tris; k++, t++) {
            tris[3 * t] = last + cap[3 * k]; tris[3 * t + 1] = last + cap[3 * k + 2]; tris[3 * t + 2] = last + cap[3 * k + 1];
        }
    }
    nt = t;
    if ((s = strata_geo_set_faces(ctx, g, nt, NULL, tris, 3 * nt))) goto done;
    float *uv = strata_geo_add(ctx, g, STRATA_VERTEX, "uv", STRATA_FLOAT, 2);
    int *gside = strata_geo_add(ctx, g, STRATA_FACE, "group:side", STRATA_INT, 1);
    int *gcaps = strata_geo_add(ctx, g, STRATA_FACE, "group:caps", STRATA_INT, 1);
    if (!uv || !gside || !gcaps) { s = strata_last_status(ctx); goto done; }
    t = 0;
    if ((s = strata_check_stop(ctx, "sweep"))) goto done;
    for (size_t i = 0; i < ns; i++)
        for (size_t j = 0; j < ms; j++) {
            if (j == 0 && (i & 255) == 255 && (s = strata_check_stop(ctx, "sweep"))) goto done;
            /* corners a, b, c, d of the quad as (u, v) */
            double qa[2] = {u[j], v[i]}, qb[2] = {u[j + 1], v[i]}, qc[2] = {u[j + 1], v[i + 1]}, qd[2] = {u[j], v[i + 1]};
            const double *k6[6] = {qa, qb, qc, qa, qc, qd};
            if (flip) { k6[1] = qc; k6[2] = qb; k6[4] = qd; k6[5] = qc; }
            for (int k = 0; k < 6; k++) { uv[2 * (3 * t + k)] = (float)k6[k][0]; uv[2 * (3 * t + k) + 1] = (float)k6[k][1]; }
            gside[t] = gside[t + 1] = 1;
            t += 2;
        }
    for (size_t k = 0; k < 2 * ncap_tris; k++, t++) {
        for (int c = 0; c < 3; c++) {
            uint32_t p = tris[3 * t + c];
            size_t ring = p / m, j = p % m;
            double w = width ? width[ring] : 1.0;
            uv[2 * (3 * t + c)] = (float)(xy[2 * j] * w);
            uv[2 * (3 * t + c) + 1] = (float)xy[2 * j + 1];
        }
        gcaps[t] = 1;
    }
    if (!(s = strata_check_stop(ctx, "sweep"))) s = strata_geo_compute_normals(ctx, g);
done:
    strata_free(frames);
    strata_free(xy);
    strata_free(u);
    strata_free(v);
    strata_free(tris);
    strata_free(scratch);
    strata_free(cap);
    strata_free(rev);
    if (s) strata_geo_release(g);
    else *out = g;
    return s;
}
