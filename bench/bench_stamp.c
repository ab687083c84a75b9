/* Stamp benchmark: a 1 km x 1 km terrain grid at 1 m (1001 x 1001 points,
 * strata_grid) stamped onto a ~10 km winding path surface (an 8 m wide
 * triangle strip along a serpentine: 10 straight runs joined by half circles,
 * rising and falling gently), blend 8 m. Reports, as one JSON line, the
 * median over REPEATS runs of
 *   build_seconds   the acceleration structures alone (Embree scene + the
 *                   XZ boundary grid the blend uses)
 *   stamp_seconds   the whole strata_stamp call (build included)
 * and terrain points per second for the whole call.
 *   bench_stamp [--threads N] */
#include "geo/geo.h"
#include "ray/stamp.h"
#include "ray/scene.h"
#include "ray/boundary.h"
#include <math.h>
#include "bench_util.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define REPEATS 3
#define PATH_WIDTH_M 8.0
#define BLEND_M 8.0f
#define STEP_M 1.0

static const double PI = 3.14159265358979323846;


/* Centre line point at arc length s of the serpentine: runs along X at
 * z = -450 + 100 k, x in [-430, 430], joined by half circles of radius 50
 * alternately at +X and -X. Writes the point and the unit tangent. */
#define RUNS 10
#define RUN_M 860.0
#define TURN_R 50.0
static double serpentine_length(void) { return RUNS * RUN_M + (RUNS - 1) * PI * TURN_R; }
static void serpentine(double s, double p[3], double t[2]) {
    double piece = RUN_M + PI * TURN_R;
    int k = (int)(s / piece);
    if (k > RUNS - 1) k = RUNS - 1;
    double u = s - k * piece, dir = k % 2 ? -1.0 : 1.0, z0 = -450.0 + 100.0 * k;
    if (u <= RUN_M || k == RUNS - 1) {
        p[0] = dir * (-RUN_M / 2 + u);
        p[2] = z0;
        t[0] = dir;
        t[1] = 0;
    } else {
        double a = (u - RUN_M) / TURN_R; /* 0 .. pi around the turn's centre */
        double cx = dir * RUN_M / 2, cz = z0 + TURN_R;
        p[0] = cx + dir * TURN_R * sin(a);
        p[2] = cz - TURN_R * cos(a);
        t[0] = dir * cos(a);
        t[1] = sin(a);
    }
    p[1] = 4.0 * sin(s / 180.0) + 1.5 * sin(s / 37.0);
}

static strata_geo *path_strip(strata_context *ctx, double *length_out) {
    double length = serpentine_length();
    size_t n = (size_t)(length / STEP_M) + 1;
    float *P = malloc(n * 2 * 3 * sizeof *P);
    uint32_t *T = malloc((n - 1) * 6 * sizeof *T);
    if (!P || !T) { free(P); free(T); return NULL; }
    for (size_t i = 0; i < n; i++) {
        double s = (double)i * length / (double)(n - 1), c[3], t[2];
        serpentine(s, c, t);
        double nx = -t[1], nz = t[0], h = PATH_WIDTH_M / 2;
        float *l = P + 6 * i, *r = l + 3;
        l[0] = (float)(c[0] + nx * h); l[1] = (float)c[1]; l[2] = (float)(c[2] + nz * h);
        r[0] = (float)(c[0] - nx * h); r[1] = (float)c[1]; r[2] = (float)(c[2] - nz * h);
    }
    for (size_t i = 0; i + 1 < n; i++) {
        uint32_t a = (uint32_t)(2 * i), b = a + 1, c = a + 2, d = a + 3;
        uint32_t *q = T + 6 * i;
        q[0] = a; q[1] = c; q[2] = b;
        q[3] = b; q[4] = c; q[5] = d;
    }
    strata_geo *g = NULL;
    strata_status s = strata_mesh_from_triangles(ctx, P, 2 * n, T, 2 * (n - 1), &g);
    free(P);
    free(T);
    if (s) return NULL;
    *length_out = length;
    return g;
}

static int fail(strata_context *ctx, const char *what) {
    fprintf(stderr, "bench_stamp: %s: %s\n", what, strata_last_error(ctx));
    return 1;
}

int main(int argc, char **argv) {
    int threads = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--threads") == 0 && i + 1 < argc) threads = atoi(argv[++i]);
        else { fprintf(stderr, "usage: bench_stamp [--threads N]\n"); return 2; }
    }
    strata_context *ctx = strata_context_new();
    if (!ctx) return 1;
    strata_context_set_threads(ctx, threads);
    strata_grid_opts go = {{1000.0f, 1000.0f}, {1000, 1000}, {0, 0, 0}};
    strata_geo *terrain = NULL;
    if (strata_grid(ctx, &go, &terrain)) return fail(ctx, "grid");
    double length = 0;
    strata_geo *path = path_strip(ctx, &length);
    if (!path) return fail(ctx, "path");
    const strata_geo *targets[1] = {path};

    double build[REPEATS], total[REPEATS];
    strata_stamp_report rep;
    memset(&rep, 0, sizeof rep);
    uint64_t hash = 0;
    for (int r = 0; r < REPEATS; r++) {
        double t0 = strata_now();
        strata_ray_scene *scene = NULL;
        strata_xz_boundary *boundary = NULL;
        if (strata_ray_scene_new(ctx, targets, 1, "bench", &scene)) return fail(ctx, "scene");
        if (strata_xz_boundary_new(ctx, targets, 1, BLEND_M, "bench", &boundary)) return fail(ctx, "boundary");
        build[r] = strata_now() - t0;
        strata_xz_boundary_release(boundary);
        strata_ray_scene_release(scene);

        strata_stamp_opts so = {BLEND_M, STRATA_STAMP_BOTH};
        strata_geo *out = NULL;
        t0 = strata_now();
        if (strata_stamp(ctx, terrain, targets, 1, &so, &out, &rep)) return fail(ctx, "stamp");
        total[r] = strata_now() - t0;
        strata_status hs = strata_geo_hash(ctx, out, &hash);
        strata_geo_release(out);
        if (hs) return fail(ctx, "hash");
    }
    double b = bench_median(build, REPEATS), t = bench_median(total, REPEATS);
    printf("{\"bench\":\"stamp\",\"threads\":%d,\"terrain_points\":%zu,\"path_triangles\":%zu,\"path_length_m\":%.0f,"
           "\"blend_m\":%.1f,\"build_seconds\":%.4f,\"stamp_seconds\":%.4f,\"points_per_second\":%.0f,"
           "\"moved\":%zu,\"blended\":%zu,\"overlapping\":%zu,\"hash\":\"%016llx\"}\n",
           strata_context_threads(ctx), terrain->npoints, path->nfaces, length, (double)BLEND_M, b, t,
           (double)terrain->npoints / t, rep.moved, rep.blended, rep.overlapping, (unsigned long long)hash);
    strata_geo_release(path);
    strata_geo_release(terrain);
    strata_context_release(ctx);
    return 0;
}
