/* Curves: validation, smoothing, resampling, rotation-minimising frames,
 * profiles and sweeps, checked by properties (watertight, analytic volumes,
 * no frame flips, no NaN) over several shapes. */
#include "testutil.h"
#include "geo/curve.h"
#include <string.h>

static const double PI = 3.14159265358979323846;

static strata_geo *curve_of(const double *xyz, size_t n, int closed) {
    strata_geo *g = strata_geo_new(STRATA_CURVE, n);
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < 3 * n; i++) P[i] = (float)xyz[i];
    g->closed = closed;
    return g;
}

static strata_geo *helix(size_t n, double radius, double pitch, double turns) {
    strata_geo *g = strata_geo_new(STRATA_CURVE, n);
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < n; i++) {
        double a = 2 * PI * turns * (double)i / (double)(n - 1);
        P[3 * i] = (float)(radius * cos(a));
        P[3 * i + 1] = (float)(pitch * a / (2 * PI));
        P[3 * i + 2] = (float)(radius * sin(a));
    }
    return g;
}

/* a circle of radius r in the XZ plane, n points, closed */
static strata_geo *ring(size_t n, double r) {
    strata_geo *g = strata_geo_new(STRATA_CURVE, n);
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < n; i++) {
        double a = 2 * PI * (double)i / (double)n;
        P[3 * i] = (float)(r * cos(a));
        P[3 * i + 2] = (float)(r * sin(a));
    }
    g->closed = 1;
    return g;
}

static double angle(const double *a, const double *b) {
    double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    if (d > 1) d = 1;
    if (d < -1) d = -1;
    return acos(d);
}

/* frames never turn the up vector by more than the tangent turns (+ eps) */
static int frames_smooth(strata_context *ctx, const strata_geo *c, double eps) {
    size_t n = c->npoints;
    double *f = strata_malloc(9 * n * sizeof *f);
    int ok = strata_curve_frames(ctx, c, f) == STRATA_OK;
    size_t steps = c->closed ? n : n - 1;
    for (size_t i = 0; ok && i < steps; i++) {
        const double *a = f + 9 * i, *b = f + 9 * ((i + 1) % n);
        double turn = angle(a, b), up = angle(a + 3, b + 3);
        if (!(up <= turn + eps)) {
            fprintf(stderr, "frame %d -> %d: up turns %g, tangent %g\n", (int)i, (int)((i + 1) % n), up, turn);
            ok = 0;
        }
        double tu = a[0] * a[3] + a[1] * a[4] + a[2] * a[5];
        if (!(fabs(tu) < 1e-9)) ok = 0;
    }
    strata_free(f);
    return ok;
}

static int watertight(strata_context *ctx, const strata_geo *m) {
    strata_edge_report r;
    if (strata_geo_edge_report(ctx, m, &r)) return 0;
    if (r.open_edges || r.misoriented_edges || r.nonmanifold_edges)
        fprintf(stderr, "edges: %d open, %d misoriented, %d nonmanifold\n", (int)r.open_edges,
                (int)r.misoriented_edges, (int)r.nonmanifold_edges);
    return r.open_edges == 0 && r.misoriented_edges == 0 && r.nonmanifold_edges == 0;
}

static double polygon_area(double r, int n) { return 0.5 * n * r * r * sin(2 * PI / n); }

static int has_error(strata_context *ctx, const char *text) {
    const char *e = strata_last_error(ctx);
    int ok = e && strstr(e, text) != NULL;
    if (!ok) fprintf(stderr, "expected an error containing '%s', got '%s'\n", text, e ? e : "(none)");
    return ok;
}

typedef struct sweep_args { const strata_geo *path, *profile; } sweep_args;
static strata_status sweep_op(strata_context *ctx, void *user) {
    sweep_args *a = user;
    strata_sweep_opts o = {1};
    strata_geo *m = NULL, *s = NULL;
    strata_smooth_opts so = {STRATA_SMOOTH_CATMULL_ROM, 4};
    strata_status st = strata_curve_smooth(ctx, a->path, &so, &s);
    if (!st) st = strata_curve_sweep(ctx, s, a->profile, &o, &m);
    strata_geo_release(s);
    strata_geo_release(m);
    return st;
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_sweep_opts caps = {1}, nocaps = {0};

    /* ---- frames: a helix has no flips, and a sweep along it is clean ---- */
    strata_geo *hx = helix(400, 5, 3, 4);
    CHECK(frames_smooth(ctx, hx, 1e-6));
    strata_geo *circle = NULL, *m = NULL;
    CHECK_OK(ctx, strata_profile_circle(ctx, 0.5, 12, &circle));
    CHECK_OK(ctx, strata_curve_sweep(ctx, hx, circle, &caps, &m));
    CHECK(m && !strata_geo_has_nonfinite(m, 1) && watertight(ctx, m));
    CHECK(m && strata_geo_signed_volume(m) > 0);
    strata_geo_release(m);
    strata_geo_release(hx);
    /* a vertical start (up falls back to +X) and a sharp corner stay finite */
    double vert[] = {0, 0, 0, 0, 5, 0, 3, 5, 0, 3, 5, 4};
    strata_geo *vc = curve_of(vert, 4, 0);
    CHECK(frames_smooth(ctx, vc, 1e-6));
    CHECK_OK(ctx, strata_curve_sweep(ctx, vc, circle, &caps, &m));
    CHECK(m && !strata_geo_has_nonfinite(m, 1));
    strata_geo_release(m);
    strata_geo_release(vc);
    /* a closed, non-planar loop: the seam closes (the twist is spread out) */
    strata_geo *loop = strata_geo_new(STRATA_CURVE, 300);
    {
        float *P = strata_geo_P_write(loop);
        for (int i = 0; i < 300; i++) {
            double a = 2 * PI * i / 300.0;
            P[3 * i] = (float)(10 * cos(a)); P[3 * i + 1] = (float)(4 * sin(2 * a)); P[3 * i + 2] = (float)(10 * sin(a));
        }
        loop->closed = 1;
    }
    CHECK(frames_smooth(ctx, loop, 2e-3));
    CHECK_OK(ctx, strata_curve_sweep(ctx, loop, circle, &nocaps, &m));
    CHECK(m && watertight(ctx, m) && strata_geo_signed_volume(m) > 0);
    strata_geo_release(m);
    strata_geo_release(loop);

    /* ---- volumes: straight and curved capped tubes, a torus ---- */
    {
        double line[] = {0, 0, 0, 0, 0, 4, 0, 0, 10};
        strata_geo *path = curve_of(line, 3, 0), *tube = NULL;
        CHECK_OK(ctx, strata_curve_sweep(ctx, path, circle, &caps, &tube));
        CHECK(tube && watertight(ctx, tube));
        double want = polygon_area(0.5, 12) * 10;
        CHECK(tube && fabs(strata_geo_signed_volume(tube) - want) < 0.01 * want);
        const strata_attr *gc = tube ? strata_geo_find(tube, STRATA_FACE, "group:caps") : NULL;
        const strata_attr *gs = tube ? strata_geo_find(tube, STRATA_FACE, "group:side") : NULL;
        CHECK(gc && gs && tube->nfaces == 2 * 2 * 12 + 2 * 10);
        if (gc && gs) {
            int ncaps = 0, nside = 0;
            for (size_t f = 0; f < tube->nfaces; f++) {
                ncaps += ((int *)gc->data->data)[f];
                nside += ((int *)gs->data->data)[f];
            }
            CHECK(ncaps == 20 && nside == 48);
        }
        CHECK(tube && strata_geo_find(tube, STRATA_POINT, "N") && strata_geo_find(tube, STRATA_VERTEX, "uv"));
        /* uv: v runs along the path in metres, u across 0..1 */
        if (tube) {
            const float *uv = strata_geo_find(tube, STRATA_VERTEX, "uv")->data->data;
            float vmax = 0, umax = 0, umin = 1;
            for (size_t k = 0; k < 48 * 3; k++) {
                if (uv[2 * k + 1] > vmax) vmax = uv[2 * k + 1];
                if (uv[2 * k] > umax) umax = uv[2 * k];
                if (uv[2 * k] < umin) umin = uv[2 * k];
            }
            CHECK_NEAR(vmax, 10, 1e-5);
            CHECK(umin == 0 && umax == 1);
        }
        strata_geo_release(tube);
        strata_geo_release(path);

        /* a gentle arc (radius 40, 30 m), smoothed: Pappus, volume = area x length */
        double arc[3 * 7];
        for (int i = 0; i < 7; i++) {
            double a = (30.0 / 40.0) * i / 6.0;
            arc[3 * i] = 40 * (1 - cos(a)); arc[3 * i + 1] = 0.5 * i; arc[3 * i + 2] = 40 * sin(a);
        }
        strata_geo *ctl = curve_of(arc, 7, 0), *sm = NULL;
        strata_smooth_opts so = {STRATA_SMOOTH_CATMULL_ROM, 16};
        CHECK_OK(ctx, strata_curve_smooth(ctx, ctl, &so, &sm));
        double L = 0;
        CHECK_OK(ctx, strata_curve_length(ctx, sm, &L));
        CHECK_OK(ctx, strata_curve_sweep(ctx, sm, circle, &caps, &tube));
        want = polygon_area(0.5, 12) * L;
        CHECK(tube && watertight(ctx, tube));
        CHECK(tube && fabs(strata_geo_signed_volume(tube) - want) < 0.01 * want);
        strata_geo_release(tube);
        strata_geo_release(sm);
        strata_geo_release(ctl);

        /* torus: closed path + closed profile, caps ignored */
        strata_geo *rg = ring(128, 10), *tor = NULL, *c32 = NULL;
        CHECK_OK(ctx, strata_profile_circle(ctx, 1, 32, &c32));
        CHECK_OK(ctx, strata_curve_sweep(ctx, rg, c32, &caps, &tor));
        CHECK(tor && watertight(ctx, tor) && tor->nfaces == 2 * 128 * 32);
        want = polygon_area(1, 32) * 2 * PI * 10;
        CHECK(tor && fabs(strata_geo_signed_volume(tor) - want) < 0.01 * want);
        CHECK(tor && !strata_geo_has_nonfinite(tor, 1));
        strata_geo_release(tor);
        /* a clockwise circle still gives an outward solid */
        strata_geo *cw = strata_geo_clone(c32);
        float *P = strata_geo_P_write(cw);
        for (int i = 0; i < 32; i++) P[3 * i] = -P[3 * i];
        CHECK_OK(ctx, strata_curve_sweep(ctx, rg, cw, &caps, &tor));
        CHECK(tor && watertight(ctx, tor) && fabs(strata_geo_signed_volume(tor) - want) < 0.01 * want);
        strata_geo_release(tor);
        double line2[] = {0, 0, 0, 0, 0, 10};
        path = curve_of(line2, 2, 0);
        CHECK_OK(ctx, strata_curve_sweep(ctx, path, cw, &caps, &tube));
        CHECK(tube && watertight(ctx, tube) && fabs(strata_geo_signed_volume(tube) - polygon_area(1, 32) * 10) < 0.1);
        strata_geo_release(tube);
        /* an arch (concave: the caps need ear clipping, a fan would fold) */
        strata_geo *arch = NULL;
        CHECK_OK(ctx, strata_profile_arch(ctx, 10, 6, 1, 16, &arch));
        CHECK_OK(ctx, strata_profile_check(ctx, arch));
        CHECK_OK(ctx, strata_curve_sweep(ctx, path, arch, &caps, &tube));
        CHECK(tube && watertight(ctx, tube));
        if (tube && arch) {
            const float *A = strata_geo_P(arch);
            double area2 = 0;
            for (size_t i = 0; i < arch->npoints; i++) {
                size_t j = (i + 1) % arch->npoints;
                area2 += (double)A[3 * i] * A[3 * j + 1] - (double)A[3 * j] * A[3 * i + 1];
            }
            CHECK_NEAR(strata_geo_signed_volume(tube), fabs(area2) / 2 * 10, 1e-3);
            /* and near the analytic half-ring area pi/2 (ab - (a-t)(b-t)) */
            CHECK(fabs(fabs(area2) / 2 - PI / 2 * (5 * 6 - 4 * 5)) < 0.01 * PI / 2 * 10);
        }
        strata_geo_release(tube);
        strata_geo_release(arch);
        strata_geo_release(path);
        strata_geo_release(cw);
        strata_geo_release(c32);
        strata_geo_release(rg);
    }

    /* ---- flat strip along +Z faces +Y; width widens, tilt rotates ---- */
    {
        double line[] = {0, 0, 0, 0, 0, 5, 0, 0, 10};
        strata_geo *path = curve_of(line, 3, 0), *flat = NULL, *s = NULL;
        CHECK_OK(ctx, strata_profile_flat(ctx, 4, 2, &flat));
        CHECK_OK(ctx, strata_curve_sweep(ctx, path, flat, &nocaps, &s));
        if (s) {
            const float *N = strata_geo_find(s, STRATA_POINT, "N")->data->data;
            int up = 1;
            for (size_t i = 0; i < s->npoints; i++) up &= N[3 * i + 1] > 0.999f;
            CHECK(up);
            float mn[3], mx[3];
            strata_geo_bounds(s, mn, mx);
            CHECK_NEAR(mx[0] - mn[0], 4, 1e-5);
            CHECK(s->nfaces == 2 * 2 * 2);
            /* the profile's left (-x, point 1) is the path's left: +X when going +Z with +Y up */
            CHECK_NEAR(strata_geo_P(s)[0], 2, 1e-6);
        }
        strata_geo_release(s);
        strata_geo *wp = strata_geo_clone(path);
        float *w = strata_geo_add(ctx, wp, STRATA_POINT, "width", STRATA_FLOAT, 1);
        w[0] = 1; w[1] = 2; w[2] = 1;
        CHECK_OK(ctx, strata_curve_sweep(ctx, wp, flat, &nocaps, &s));
        if (s) {
            const float *P = strata_geo_P(s);
            CHECK_NEAR(fabs(P[3 * 3] - P[3 * 5]), 8, 1e-5);  /* ring 2 (middle) is 8 m wide */
            CHECK_NEAR(fabs(P[0] - P[3 * 2]), 4, 1e-5);      /* ring 1 is 4 m */
        }
        strata_geo_release(s);
        float *tl = strata_geo_add(ctx, wp, STRATA_POINT, "tilt", STRATA_FLOAT, 1);
        tl[0] = tl[1] = tl[2] = 90;
        w = strata_geo_write(wp, STRATA_POINT, "width");
        w[0] = w[1] = w[2] = 1;
        CHECK_OK(ctx, strata_curve_sweep(ctx, wp, flat, &nocaps, &s));
        if (s) {
            float mn[3], mx[3];
            strata_geo_bounds(s, mn, mx);
            CHECK_NEAR(mx[1] - mn[1], 4, 1e-5);    /* stood on its side */
            CHECK_NEAR(mx[0] - mn[0], 0, 1e-5);
            CHECK_NEAR(strata_geo_P(s)[1], 2, 1e-5); /* positive tilt raises the left side (point 1) */
        }
        strata_geo_release(s);
        tl[0] = -INFINITY;
        CHECK(strata_curve_sweep(ctx, wp, flat, &nocaps, &s) == STRATA_ERR_INVALID && s == NULL);
        CHECK(has_error(ctx, "'tilt' at point 1"));
        tl[0] = 0;
        w = strata_geo_write(wp, STRATA_POINT, "width");
        w[1] = 0;
        CHECK(strata_curve_sweep(ctx, wp, flat, &nocaps, &s) == STRATA_ERR_INVALID);
        CHECK(has_error(ctx, "'width' at point 2"));
        strata_geo_release(wp);

        /* a ring road: closed path, open profile: open only along its two edges */
        strata_geo *rg = ring(64, 20);
        CHECK_OK(ctx, strata_curve_sweep(ctx, rg, flat, &caps, &s));
        strata_edge_report r;
        CHECK(s && strata_geo_edge_report(ctx, s, &r) == STRATA_OK && r.open_edges == 128 &&
              r.misoriented_edges == 0 && r.nonmanifold_edges == 0);
        strata_geo_release(s);
        strata_geo_release(rg);
        /* the U profile has its banks up */
        strata_geo *u = NULL;
        CHECK_OK(ctx, strata_profile_u(ctx, 6, 2, 3, &u));
        CHECK(u && u->npoints == 4 && strata_geo_P(u)[1] == 2 && strata_geo_P(u)[4] == 0 && strata_geo_P(u)[9] == 6);
        CHECK_OK(ctx, strata_curve_sweep(ctx, path, u, &nocaps, &s));
        CHECK(s && !strata_geo_has_nonfinite(s, 1));
        strata_geo_release(s);
        strata_geo_release(u);
        strata_geo_release(flat);
        strata_geo_release(path);
    }

    /* ---- smoothing ---- */
    {
        /* unevenly spaced points: passes through them, no NaN */
        double pts[] = {0, 0, 0, 1, 0, 0, 1.1, 0, 0.1, 8, 0, 6, 9, 2, 14};
        strata_geo *c = curve_of(pts, 5, 0), *s = NULL;
        float *w = strata_geo_add(ctx, c, STRATA_POINT, "width", STRATA_FLOAT, 1);
        for (int i = 0; i < 5; i++) w[i] = (float)(1 + i);
        strata_smooth_opts o = {STRATA_SMOOTH_CATMULL_ROM, 10};
        CHECK_OK(ctx, strata_curve_smooth(ctx, c, &o, &s));
        CHECK(s && s->npoints == 41 && !s->closed && !strata_geo_has_nonfinite(s, 1));
        if (s) {
            int through = 1;
            for (int i = 0; i < 5; i++)
                for (int q = 0; q < 3; q++) through &= strata_geo_P(s)[3 * (10 * i) + q] == (float)pts[3 * i + q];
            CHECK(through);
            const float *sw = strata_geo_find(s, STRATA_POINT, "width")->data->data;
            CHECK_NEAR(sw[5], 1.5, 1e-6);
            CHECK_NEAR(sw[40], 5, 1e-6);
            /* centripetal: the tight corner near points 2-3 stays inside a small box
             * (uniform Catmull-Rom overshoots here into a loop) */
            int inside = 1;
            for (int k = 10; k <= 20; k++) inside &= strata_geo_P(s)[3 * k] > 0.95f && strata_geo_P(s)[3 * k] < 1.2f;
            CHECK(inside);
        }
        strata_geo_release(s);
        o.method = STRATA_SMOOTH_BEZIER;
        CHECK_OK(ctx, strata_curve_smooth(ctx, c, &o, &s));
        CHECK(s && s->npoints == 41 && !strata_geo_has_nonfinite(s, 1));
        if (s) {
            CHECK(strata_geo_P(s)[0] == 0 && strata_geo_P(s)[3 * 40 + 2] == 14); /* end points kept */
            /* inside the control polygon's bounds */
            float mn[3], mx[3];
            strata_geo_bounds(s, mn, mx);
            CHECK(mn[0] >= -1e-6 && mx[0] <= 9 + 1e-6 && mn[2] >= -1e-6 && mx[2] <= 14 + 1e-6);
        }
        strata_geo_release(s);
        /* closed: n spans * segments points, still closed */
        strata_geo *sq = NULL;
        double sqp[] = {0, 0, 0, 10, 0, 0, 10, 0, 10, 0, 0, 10};
        sq = curve_of(sqp, 4, 1);
        o.method = STRATA_SMOOTH_CATMULL_ROM;
        o.segments = 8;
        CHECK_OK(ctx, strata_curve_smooth(ctx, sq, &o, &s));
        CHECK(s && s->npoints == 32 && s->closed && strata_geo_P(s)[3 * 8] == 10);
        strata_geo_release(s);
        o.method = STRATA_SMOOTH_BEZIER;
        CHECK_OK(ctx, strata_curve_smooth(ctx, sq, &o, &s));
        CHECK(s && s->npoints == 32 && s->closed);
        if (s) CHECK_NEAR(strata_geo_P(s)[0], 10.0 / 6, 1e-5); /* B-spline: (P3 + 4 P0 + P1) / 6 */
        strata_geo_release(s);
        o.segments = 5000;
        CHECK(strata_curve_smooth(ctx, sq, &o, &s) == STRATA_ERR_INVALID && has_error(ctx, "segments"));
        strata_geo_release(sq);
        strata_geo_release(c);
    }

    /* ---- resampling ---- */
    {
        double line[] = {0, 0, 0, 4, 0, 0, 10, 0, 0};
        strata_geo *c = curve_of(line, 3, 0), *r = NULL;
        float *w = strata_geo_add(ctx, c, STRATA_POINT, "width", STRATA_FLOAT, 1);
        w[0] = 0; w[1] = 4; w[2] = 4;
        CHECK_OK(ctx, strata_curve_resample(ctx, c, 1, &r));
        CHECK(r && r->npoints == 11);
        if (r) {
            CHECK_NEAR(strata_geo_P(r)[3 * 10], 10, 0);
            CHECK_NEAR(strata_geo_P(r)[3 * 3], 3, 1e-6);
            const float *rw = strata_geo_find(r, STRATA_POINT, "width")->data->data;
            CHECK_NEAR(rw[2], 2, 1e-6);
            CHECK_NEAR(rw[7], 4, 1e-6);
        }
        strata_geo_release(r);
        CHECK_OK(ctx, strata_curve_resample(ctx, c, 3, &r)); /* 10/3 -> 3 segments of 3.333 m */
        CHECK(r && r->npoints == 4 && strata_geo_P(r)[9] == 10);
        if (r) CHECK_NEAR(strata_geo_P(r)[3], 10.0 / 3, 1e-5);
        strata_geo_release(r);
        CHECK_OK(ctx, strata_curve_resample(ctx, c, 100, &r));
        CHECK(r && r->npoints == 2);
        strata_geo_release(r);
        double sqp[] = {0, 0, 0, 10, 0, 0, 10, 0, 10, 0, 0, 10};
        strata_geo *sq = curve_of(sqp, 4, 1);
        CHECK_OK(ctx, strata_curve_resample(ctx, sq, 2, &r));
        CHECK(r && r->npoints == 20 && r->closed);
        double L = 0;
        if (r) CHECK_OK(ctx, strata_curve_length(ctx, r, &L));
        CHECK_NEAR(L, 40, 1e-4);
        strata_geo_release(r);
        CHECK(strata_curve_resample(ctx, sq, 0, &r) == STRATA_ERR_INVALID && has_error(ctx, "spacing"));
        CHECK(strata_curve_resample(ctx, sq, 1e-9, &r) == STRATA_ERR_LIMIT && r == NULL);
        strata_geo_release(sq);
        strata_geo_release(c);
    }

    /* ---- bad input: clear errors, no result, never NaN ---- */
    {
        double one[] = {1, 2, 3};
        strata_geo *c1 = curve_of(one, 1, 0), *r = NULL;
        strata_smooth_opts o = {STRATA_SMOOTH_CATMULL_ROM, 8};
        CHECK(strata_curve_smooth(ctx, c1, &o, &r) == STRATA_ERR_INVALID && r == NULL);
        CHECK(has_error(ctx, "at least 2 points (got 1)"));
        CHECK(strata_curve_sweep(ctx, c1, circle, &caps, &r) == STRATA_ERR_INVALID && has_error(ctx, "sweep: path"));
        double two[] = {0, 0, 0, 1, 0, 0};
        strata_geo *c2 = curve_of(two, 2, 1);
        CHECK(strata_curve_resample(ctx, c2, 1, &r) == STRATA_ERR_INVALID && has_error(ctx, "closed curve needs at least 3"));
        double dup[] = {0, 0, 0, 1, 0, 0, 1, 0, 0, 2, 0, 0};
        strata_geo *cd = curve_of(dup, 4, 0);
        CHECK(strata_curve_smooth(ctx, cd, &o, &r) == STRATA_ERR_INVALID && has_error(ctx, "points 2 and 3 coincide"));
        CHECK(strata_curve_sweep(ctx, cd, circle, &caps, &r) == STRATA_ERR_INVALID && has_error(ctx, "points 2 and 3 coincide"));
        double loopdup[] = {0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 0};
        strata_geo *cl = curve_of(loopdup, 4, 1);
        CHECK(strata_curve_resample(ctx, cl, 1, &r) == STRATA_ERR_INVALID && has_error(ctx, "points 4 and 1 coincide"));
        double bow[] = {0, 0, 0, 1, 1, 0, 1, 0, 0, 0, 1, 0};
        strata_geo *bw = curve_of(bow, 4, 1);
        double line[] = {0, 0, 0, 0, 0, 10};
        strata_geo *path = curve_of(line, 2, 0);
        CHECK(strata_curve_sweep(ctx, path, bw, &caps, &r) == STRATA_ERR_INVALID && r == NULL);
        CHECK(has_error(ctx, "segments 1 (points 1-2) and 3 (points 3-4) cross"));
        double fold[] = {-1, 0, 0, 1, 0, 0, 0, 0, 0};
        strata_geo *fd = curve_of(fold, 3, 0);
        CHECK(strata_profile_check(ctx, fd) == STRATA_ERR_INVALID && has_error(ctx, "segments 1 (points 1-2) and 2"));
        double back[] = {0, 0, 0, 0, 0, 5, 0, 0, 2};
        strata_geo *bk = curve_of(back, 3, 0);
        CHECK(strata_curve_sweep(ctx, bk, circle, &caps, &r) == STRATA_ERR_INVALID);
        CHECK(has_error(ctx, "sweep: path: the curve turns back on itself at point 2"));
        double nan[] = {0, 0, 0, NAN, 0, 0};
        strata_geo *cn = curve_of(nan, 2, 0);
        CHECK(strata_curve_resample(ctx, cn, 1, &r) == STRATA_ERR_INVALID && has_error(ctx, "point 2 is not finite"));
        strata_geo *p = NULL;
        CHECK(strata_profile_arch(ctx, 10, 6, 5, 16, &p) == STRATA_ERR_INVALID && has_error(ctx, "thickness") && !p);
        CHECK(strata_profile_circle(ctx, 1, 2, &p) == STRATA_ERR_INVALID && has_error(ctx, "segments must be 3"));
        CHECK(strata_profile_flat(ctx, -1, 1, &p) == STRATA_ERR_INVALID && has_error(ctx, "width must be positive"));
        CHECK(strata_profile_u(ctx, 5, 0, 1, &p) == STRATA_ERR_INVALID);
        strata_geo *mesh = test_cube(ctx);
        CHECK(strata_curve_sweep(ctx, mesh, circle, &caps, &r) == STRATA_ERR_INVALID && has_error(ctx, "expected a curve"));
        strata_geo_release(mesh);
        /* out of memory anywhere in smooth + sweep is an error, not a crash or leak */
        sweep_args a = {cd, circle};
        double ok[] = {0, 0, 0, 3, 1, 4, 6, 0, 9};
        strata_geo *okc = curve_of(ok, 3, 0);
        a.path = okc;
        CHECK(test_survives_oom(ctx, 200, sweep_op, &a));
        strata_geo_release(okc);
        strata_geo_release(cn);
        strata_geo_release(bk);
        strata_geo_release(fd);
        strata_geo_release(path);
        strata_geo_release(bw);
        strata_geo_release(cl);
        strata_geo_release(cd);
        strata_geo_release(c2);
        strata_geo_release(c1);
    }

    /* determinism: the same input gives the same mesh */
    {
        strata_geo *h = helix(100, 3, 2, 1.5), *a = NULL, *b = NULL, *arch = NULL;
        CHECK_OK(ctx, strata_profile_arch(ctx, 4, 3, 0.5, 8, &arch));
        CHECK_OK(ctx, strata_curve_sweep(ctx, h, arch, &caps, &a));
        CHECK_OK(ctx, strata_curve_sweep(ctx, h, arch, &caps, &b));
        uint64_t ha, hb;
        CHECK(a && b && strata_geo_hash(ctx, a, &ha) == STRATA_OK && strata_geo_hash(ctx, b, &hb) == STRATA_OK && ha == hb && watertight(ctx, a));
        strata_geo_release(a);
        strata_geo_release(b);
        strata_geo_release(arch);
        strata_geo_release(h);
    }

    strata_geo_release(circle);
    strata_context_release(ctx);
    return test_finish();
}
