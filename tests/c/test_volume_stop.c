/* Stops inside volume operations: a second thread asks for a stop (as the
 * signal handler does) after ~50 ms of a big from_mesh, CSG, filter, noise or
 * to_mesh, and the call must return STRATA_ERR_INTERRUPTED, naming the
 * operation, within a second of the request. Degenerate meshes are refused
 * with a message instead of giving an empty volume.
 *
 * STRATA_STOP_PROBE=1 in the environment also sweeps the stop time over each
 * operation's whole run and prints the worst latency (a diagnostic; the
 * normal run only stops each operation once). */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "bridge/vdb.h"
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* The bound on the latency. Under AddressSanitizer (build-asan: -O1, checked
 * memory, OpenVDB's asserts on) the fast sweeping a smooth CSG or noise makes
 * between two polls runs 5-10x longer; the sanitizer run is for memory and
 * UB findings, so it gets a bound to match. */
#if defined(__SANITIZE_ADDRESS__)
#define STOP_BOUND_S 10.0
#else
#define STOP_BOUND_S 1.0
#endif

typedef struct stopper {
    pthread_t thread;
    double delay;
    double sent; /* strata_now() when the stop was requested */
} stopper;

static void *stop_later(void *user) {
    stopper *s = user;
    struct timespec ts = {(time_t)s->delay, (long)((s->delay - (double)(time_t)s->delay) * 1e9)};
    nanosleep(&ts, NULL);
    s->sent = strata_now();
    strata_request_stop(STRATA_STOP_SIGNAL);
    return NULL;
}

typedef strata_status (*op_fn)(strata_context *ctx, void *user);

/* Runs op with a stop requested after `delay` s. Returns the latency (s from
 * the request to op's return; negative when op returned before the request)
 * and op's status in *status. Clears the stop afterwards. */
static double stopped_run(strata_context *ctx, op_fn op, void *user, double delay, strata_status *status) {
    stopper s = {0};
    s.delay = delay;
    strata_clear_stop();
    if (pthread_create(&s.thread, NULL, stop_later, &s) != 0) {
        *status = STRATA_ERR_INTERNAL;
        return 1e9;
    }
    *status = op(ctx, user);
    double done = strata_now();
    pthread_join(s.thread, NULL);
    strata_clear_stop();
    return done - s.sent;
}

/* One stop after 50 ms: interrupted, within a second, with a message naming
 * `name`. With STRATA_STOP_PROBE set, also the worst latency over stops
 * spread across the operation's uninterrupted run time. */
static void check_stops_at(strata_context *ctx, const char *name, op_fn op, void *user, double delay) {
    strata_status st;
    double lat = stopped_run(ctx, op, user, delay, &st);
    if (st != STRATA_ERR_INTERRUPTED || !(lat >= 0 && lat < STOP_BOUND_S) || getenv("STRATA_STOP_PROBE"))
        fprintf(stderr, "%s: status %s (%s), latency %.3f s\n", name, strata_status_name(st), strata_last_error(ctx),
                lat);
    CHECK(st == STRATA_ERR_INTERRUPTED);
    CHECK(lat >= 0 && lat < STOP_BOUND_S);
    CHECK(strstr(strata_last_error(ctx), name) != NULL);
    CHECK(strstr(strata_last_error(ctx), "stopped by a signal") != NULL);
    if (!getenv("STRATA_STOP_PROBE")) return;
    double t0 = strata_now();
    strata_status full = op(ctx, user);
    double T = strata_now() - t0, worst = 0, worst_at = 0;
    for (int i = 1; i <= 20; i++) {
        double at = T * i / 21.0;
        lat = stopped_run(ctx, op, user, at, &st);
        if (st == STRATA_ERR_INTERRUPTED && lat > worst) { worst = lat; worst_at = at; }
    }
    printf("probe %-24s run %.3f s (%s), worst stop latency %.3f s (stop at %.3f s)\n", name, T,
           strata_status_name(full), worst, worst_at);
}

static void check_stops(strata_context *ctx, const char *name, op_fn op, void *user) {
    check_stops_at(ctx, name, op, user, 0.05);
}

/* ---- the operations ---- */

typedef struct vol_job {
    const strata_geo *mesh;
    strata_volume_opts o;
    const strata_volume *a, *b;
    double radius;
    strata_csg_op op;
} vol_job;

static strata_status op_from_mesh(strata_context *ctx, void *user) {
    vol_job *j = user;
    strata_volume *v = NULL;
    strata_status s = strata_volume_from_mesh(ctx, j->mesh, &j->o, &v);
    strata_volume_release(v);
    return s;
}
static strata_status op_csg(strata_context *ctx, void *user) {
    vol_job *j = user;
    strata_volume *v = NULL;
    strata_status s = strata_volume_csg(ctx, j->a, j->b, j->op, j->radius, &v);
    strata_volume_release(v);
    return s;
}
static strata_status op_offset(strata_context *ctx, void *user) {
    vol_job *j = user;
    strata_volume *v = NULL;
    strata_status s = strata_volume_offset(ctx, j->a, 1.0, &v);
    strata_volume_release(v);
    return s;
}
static strata_status op_smooth(strata_context *ctx, void *user) {
    vol_job *j = user;
    strata_volume *v = NULL;
    strata_volume_smooth_opts so = {STRATA_VOLUME_SMOOTH_MEAN_CURVATURE, 20, 1};
    strata_status s = strata_volume_smooth(ctx, j->a, &so, &v);
    strata_volume_release(v);
    return s;
}
static strata_status op_noise(strata_context *ctx, void *user) {
    vol_job *j = user;
    strata_volume *v = NULL;
    strata_volume_noise_opts no = {0.1, {0.5, 0.5, 0.5}, 6, 0, 0, 7};
    strata_status s = strata_volume_noise(ctx, j->a, &no, &v);
    strata_volume_release(v);
    return s;
}
static strata_status op_to_mesh(strata_context *ctx, void *user) {
    vol_job *j = user;
    strata_geo *m = NULL;
    strata_to_mesh_opts mo = {0, 0, j->radius};
    strata_status s = strata_volume_to_mesh(ctx, j->a, &mo, &m);
    strata_geo_release(m);
    return s;
}

/* A bumpy closed sphere of radius r (about 2 nlat^2 triangles). */
static strata_geo *sphere(strata_context *ctx, double x, double r, int nlat) {
    const double c[3] = {x, 0, 0};
    return test_uv_sphere(ctx, c, r, nlat, 2 * nlat, 0.04);
}

static void test_stops(strata_context *ctx) {
    strata_geo *big = sphere(ctx, 0, 12, 300), *other = sphere(ctx, 10, 9, 200);
    if (!big || !other) return;
    vol_job j = {0};
    j.mesh = big;
    j.o.voxel_size = 0.05;
    check_stops(ctx, "volume.from_mesh", op_from_mesh, &j);
    j.o.fill = STRATA_FILL_WINDING;
    j.o.voxel_size = 0.08;
    check_stops(ctx, "volume.from_mesh", op_from_mesh, &j);
    j.o.fill = STRATA_FILL_SHELL;
    j.o.voxel_size = 0.05;
    check_stops(ctx, "volume.from_mesh", op_from_mesh, &j);

    /* volumes for the operations (not stopped) */
    strata_volume *a = NULL, *b = NULL;
    strata_volume_opts o = {0.08, 0, 0, STRATA_FILL_CLOSED, 0};
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, big, &o, &a));
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, other, &o, &b));
    if (a && b) {
        j.a = a;
        j.b = b;
        j.op = STRATA_CSG_UNION;
        j.radius = 0;
        /* the exact boolean is one OpenVDB call of a few tens of ms here:
         * stopped early, it is refused as soon as it returns */
        check_stops_at(ctx, "volume.union", op_csg, &j, 0.005);
        check_stops(ctx, "volume.offset", op_offset, &j);
        check_stops(ctx, "volume.smooth", op_smooth, &j);
        j.radius = 2; /* to_mesh at twice the density: the rebuild, then the meshing */
        check_stops(ctx, "volume.to_mesh", op_to_mesh, &j);
        j.radius = 0;
        if (getenv("STRATA_STOP_PROBE")) check_stops(ctx, "volume.to_mesh", op_to_mesh, &j);
    }
    strata_volume_release(a);
    strata_volume_release(b);

    /* Smooth CSG and noise widen the band first with OpenVDB's fast sweeping
     * (dilateSdf), and re-normalise with it (sdfToSdf): neither takes an
     * interrupter, so a stop is seen right before and after each call. Their
     * time grows with the band's voxels; at a coarser voxel (about 0.6M band
     * voxels, one layer added) each call is a fraction of a second. */
    strata_volume *c = NULL, *d = NULL;
    strata_volume_opts oc = {0.15, 0, 0, STRATA_FILL_CLOSED, 0};
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, big, &oc, &c));
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, other, &oc, &d));
    if (c && d) {
        j.a = c;
        j.b = d;
        j.op = STRATA_CSG_SUBTRACT;
        j.radius = 0.1; /* a band of 3 + 1.25 * 0.1 / 0.15, rounded up: 4 voxels */
        check_stops(ctx, "volume.subtract", op_csg, &j);
        check_stops(ctx, "volume.noise", op_noise, &j);
    }
    strata_volume_release(c);
    strata_volume_release(d);
    strata_geo_release(big);
    strata_geo_release(other);
    /* no stop is left behind: the next call runs normally */
    CHECK(strata_stop_requested() == 0);
}

/* ---- degenerate meshes: refused, naming the operation and the reason ---- */

static strata_geo *flat_mesh(strata_context *ctx, int collinear) {
    /* a closed "tetrahedron" whose points all lie in one plane (zero volume,
     * faces of nonzero area) or on one line (every face of zero area) */
    float P[12] = {0, 0, 0, 2, 0, 0, 0, 2, 0, 1, 1, 0};
    if (collinear) {
        float L[12] = {0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3};
        memcpy(P, L, sizeof P);
    }
    const uint32_t tris[12] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 4, tris, 4, &g));
    return g;
}

static void test_degenerate(strata_context *ctx) {
    strata_geo *line = flat_mesh(ctx, 1);
    if (!line) return;
    const strata_volume_fill fills[3] = {STRATA_FILL_CLOSED, STRATA_FILL_WINDING, STRATA_FILL_SHELL};
    for (int i = 0; i < 3; i++) {
        strata_volume_opts o = {0.1, 0, 0, fills[i], 0};
        strata_volume *v = NULL;
        strata_status s = strata_volume_from_mesh(ctx, line, &o, &v);
        CHECK(s == STRATA_ERR_INVALID);
        CHECK(v == NULL);
        const char *msg = strata_last_error(ctx);
        if (s != STRATA_ERR_INVALID) fprintf(stderr, "fill %d on a line: %s (%s)\n", i, strata_status_name(s), msg);
        CHECK(strstr(msg, "volume.from_mesh") != NULL);
        CHECK(strstr(msg, "zero area") != NULL);
        strata_volume_release(v);
    }
    strata_geo_release(line);

    /* all points in one plane: faces with area but no inside. The closed and
     * winding fills have no solid to make; each says so instead of an empty volume */
    strata_geo *flat = flat_mesh(ctx, 0);
    if (!flat) return;
    for (int i = 0; i < 2; i++) {
        strata_volume_opts o = {0.1, 0, 0, fills[i], 0};
        strata_volume *v = NULL;
        strata_status s = strata_volume_from_mesh(ctx, flat, &o, &v);
        const char *msg = strata_last_error(ctx);
        if (s == STRATA_OK) {
            /* a result is only fine when it holds a surface */
            CHECK(v && strata_volume_voxel_count(v) > 0);
        } else {
            CHECK(s == STRATA_ERR_INVALID);
            CHECK(strstr(msg, "volume.from_mesh") != NULL);
            CHECK(strstr(msg, "empty") != NULL || strstr(msg, "no inside") != NULL);
        }
        strata_volume_release(v);
    }
    /* the shell of a flat sheet is a real solid */
    strata_volume_opts so = {0.1, 0, 0, STRATA_FILL_SHELL, 0};
    strata_volume *v = NULL;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, flat, &so, &v));
    CHECK(v && strata_volume_voxel_count(v) > 0);
    strata_volume_release(v);
    strata_geo_release(flat);

    /* no faces at all */
    strata_geo *points = strata_geo_new(STRATA_MESH, 3);
    if (points) {
        float *P = strata_geo_P_write(points);
        for (int k = 0; k < 9; k++) P[k] = (float)k;
        for (int i = 0; i < 3; i++) {
            strata_volume_opts o = {0.1, 0, 0, fills[i], 0};
            strata_volume *w = NULL;
            CHECK(strata_volume_from_mesh(ctx, points, &o, &w) == STRATA_ERR_INVALID);
            CHECK(strstr(strata_last_error(ctx), "volume.from_mesh: mesh has no faces") != NULL);
            double voxels = 0, bytes = 0;
            CHECK(strata_volume_estimate(ctx, points, &o, &voxels, &bytes) == STRATA_ERR_INVALID);
        }
        strata_geo_release(points);
    }
}

int main(void) {
    strata_context *ctx = strata_context_new();
    if (!ctx) return 1;
    strata_context_set_threads(ctx, 2);
    test_degenerate(ctx);
    test_stops(ctx);
    strata_context_release(ctx);
    return test_finish();
}
