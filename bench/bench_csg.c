/* Smooth CSG where the blend acts on a small part of a large volume: the
 * "1 km" tunnel of bench/canyon_scene.lua in miniature. A 400 m x 300 m
 * extruded noise terrain (a hill plus fbm ripples) at 0.5 m voxels minus a
 * 500 m diagonal tube of radius 5 m, corner to corner, smooth radius 1 m: the
 * tube is underground in the middle and breaks the ground near both corners,
 * so the blend acts only at the two mouths, while the tube's bounding box
 * covers the whole terrain (the box-shaped local path cannot help).
 *
 * Runs each smooth path in one process (strata_volume_csg's internal
 * STRATA_SMOOTH_CSG_PATH switch): "full" (widen, blend and re-normalise the
 * whole grid: the path this case took before the sparse mask) and "sparse"
 * (blend_mask in runtime/bridge/vdb_ops.cpp), then the path
 * strata_volume_csg picks itself. Prints wall and CPU seconds (CPU: every
 * thread of the process, as Lua's os.clock), result voxels per wall second,
 * and the load average, as JSON.
 *
 * Usage: bench_csg [threads] [voxel_m]   (defaults 2, 0.5)
 */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE
#include "bench_util.h"
#include "bridge/vdb.h"
#include "core/core.h"
#include "geo/geo.h"
#include "geo/noise.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

/* A mesh from points and polygons (fs: face starts); when its signed volume
 * comes out negative (faces inward) it is rebuilt with every face reversed,
 * so the builders below need not get each winding right. */
static strata_geo *polys(strata_context *ctx, const float *P, size_t np, const uint32_t *fs, const uint32_t *cs,
                         size_t nf) {
    for (int flip = 0; flip < 2; flip++) {
        strata_geo *g = strata_geo_new(STRATA_MESH, np);
        memcpy(strata_geo_P_write(g), P, 3 * np * sizeof *P);
        uint32_t *c = malloc(fs[nf] * sizeof *c);
        for (size_t f = 0; f < nf; f++)
            for (uint32_t k = fs[f]; k < fs[f + 1]; k++) c[k] = flip ? cs[fs[f + 1] - 1 - (k - fs[f])] : cs[k];
        strata_status s = strata_geo_set_faces(ctx, g, nf, fs, c, fs[nf]);
        free(c);
        if (s != STRATA_OK) { strata_geo_release(g); return NULL; }
        if (strata_geo_signed_volume(g) > 0) return g;
        strata_geo_release(g);
    }
    return NULL;
}

/* Quads-only builder state. */
typedef struct { float *P; size_t np; uint32_t *fs, *cs; size_t nf, nc; } builder;
static uint32_t add_point(builder *b, double x, double y, double z) {
    b->P[3 * b->np] = (float)x; b->P[3 * b->np + 1] = (float)y; b->P[3 * b->np + 2] = (float)z;
    return (uint32_t)b->np++;
}
static void add_face(builder *b, int n, const uint32_t *v) {
    b->fs[b->nf] = (uint32_t)b->nc;
    for (int i = 0; i < n; i++) b->cs[b->nc++] = v[i];
    b->fs[++b->nf] = (uint32_t)b->nc;
}
static builder builder_new(size_t points, size_t faces) {
    builder b = {malloc(3 * points * sizeof(float)), 0, malloc((faces + 1) * sizeof(uint32_t)),
                 malloc(4 * faces * sizeof(uint32_t)), 0, 0};
    b.fs[0] = 0;
    return b;
}
static strata_geo *builder_mesh(strata_context *ctx, builder *b) {
    strata_geo *g = polys(ctx, b->P, b->np, b->fs, b->cs, b->nf);
    free(b->P); free(b->fs); free(b->cs);
    return g;
}

static strata_fbm_opts g_fbm = {4, 2, 0.5f, {1.0f / 40, 1.0f / 40, 1.0f / 40}, 7};

/* a hill in the middle, fbm ripples everywhere, near 0 at the corners */
static double ground(double x, double z) {
    return 25 * exp(-(x * x + z * z) / (2 * 90.0 * 90.0)) + 3 * strata_noise_fbm(&g_fbm, (float)x, 0, (float)z);
}

/* The solid under ground() over [-w/2, w/2] x [-d/2, d/2] down to y = bottom. */
static strata_geo *terrain(strata_context *ctx, double w, double d, int n, int m, double bottom) {
    builder b = builder_new(2 * (size_t)(n + 1) * (m + 1), 2 * (size_t)n * m + 2 * (size_t)(n + m));
    for (int layer = 0; layer < 2; layer++)
        for (int k = 0; k <= m; k++)
            for (int i = 0; i <= n; i++) {
                double x = -w / 2 + w * i / n, z = -d / 2 + d * k / m;
                add_point(&b, x, layer ? bottom : ground(x, z), z);
            }
#define TOP(i, k) ((uint32_t)((k) * (n + 1) + (i)))
#define BOT(i, k) ((uint32_t)((n + 1) * (m + 1) + (k) * (n + 1) + (i)))
    for (int k = 0; k < m; k++)
        for (int i = 0; i < n; i++) {
            uint32_t t[4] = {TOP(i, k), TOP(i, k + 1), TOP(i + 1, k + 1), TOP(i + 1, k)};
            uint32_t u[4] = {BOT(i, k), BOT(i + 1, k), BOT(i + 1, k + 1), BOT(i, k + 1)};
            add_face(&b, 4, t);
            add_face(&b, 4, u);
        }
    for (int i = 0; i < n; i++) {
        uint32_t s[4] = {TOP(i + 1, 0), BOT(i + 1, 0), BOT(i, 0), TOP(i, 0)};
        uint32_t e[4] = {TOP(i, m), BOT(i, m), BOT(i + 1, m), TOP(i + 1, m)};
        add_face(&b, 4, s);
        add_face(&b, 4, e);
    }
    for (int k = 0; k < m; k++) {
        uint32_t s[4] = {TOP(0, k), BOT(0, k), BOT(0, k + 1), TOP(0, k + 1)};
        uint32_t e[4] = {TOP(n, k + 1), BOT(n, k + 1), BOT(n, k), TOP(n, k)};
        add_face(&b, 4, s);
        add_face(&b, 4, e);
    }
#undef TOP
#undef BOT
    return builder_mesh(ctx, &b);
}

/* A closed cylinder of radius r from p to q: `around` sides, flat caps. */
static strata_geo *tube(strata_context *ctx, const double p[3], const double q[3], double r, int around) {
    double a[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
    double len = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    for (int j = 0; j < 3; j++) a[j] /= len;
    /* u, v: an orthonormal pair across the axis */
    double t[3] = {fabs(a[1]) < 0.9 ? 0 : 1, fabs(a[1]) < 0.9 ? 1 : 0, 0};
    double u[3] = {a[1] * t[2] - a[2] * t[1], a[2] * t[0] - a[0] * t[2], a[0] * t[1] - a[1] * t[0]};
    double ul = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int j = 0; j < 3; j++) u[j] /= ul;
    double v[3] = {a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2], a[0] * u[1] - a[1] * u[0]};
    builder b = builder_new(2 * (size_t)around + 2, 3 * (size_t)around);
    for (int end = 0; end < 2; end++)
        for (int i = 0; i < around; i++) {
            double c = cos(2 * PI * i / around), s = sin(2 * PI * i / around);
            const double *o = end ? q : p;
            add_point(&b, o[0] + r * (c * u[0] + s * v[0]), o[1] + r * (c * u[1] + s * v[1]),
                      o[2] + r * (c * u[2] + s * v[2]));
        }
    uint32_t cp = add_point(&b, p[0], p[1], p[2]), cq = add_point(&b, q[0], q[1], q[2]);
    for (int i = 0; i < around; i++) {
        uint32_t i1 = (uint32_t)((i + 1) % around), i0 = (uint32_t)i, n = (uint32_t)around;
        uint32_t side[4] = {i0, i1, n + i1, n + i0}, capp[3] = {cp, i1, i0}, capq[3] = {cq, n + i0, n + i1};
        add_face(&b, 4, side);
        add_face(&b, 3, capp);
        add_face(&b, 3, capq);
    }
    return builder_mesh(ctx, &b);
}

static int fail(strata_context *ctx, const char *what) {
    fprintf(stderr, "bench_csg: %s: %s\n", what, strata_last_error(ctx));
    return 1;
}

static strata_volume *volume_of(strata_context *ctx, strata_geo *g, double voxel) {
    strata_volume_opts o = {voxel, 0, 0, STRATA_FILL_CLOSED, 0};
    strata_volume *v = NULL;
    if (!g || strata_volume_from_mesh(ctx, g, &o, &v) != STRATA_OK) v = NULL;
    strata_geo_release(g);
    return v;
}

int main(int argc, char **argv) {
    int threads = argc > 1 ? atoi(argv[1]) : 2;
    double voxel = argc > 2 ? atof(argv[2]) : 0.5;
    strata_context *ctx = strata_context_new();
    strata_context_set_threads(ctx, threads);
    strata_volume *land = volume_of(ctx, terrain(ctx, 400, 300, 200, 150, -20), voxel);
    if (!land) return fail(ctx, "terrain");
    const double p[3] = {-200, 2, -150}, q[3] = {200, 2, 150};
    strata_volume *bore = volume_of(ctx, tube(ctx, p, q, 5.0, 64), voxel);
    if (!bore) return fail(ctx, "tube");
    const char *paths[] = {"full", "sparse", NULL};
    uint64_t hashes[3] = {0};
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) < 0) load[0] = load[1] = load[2] = -1;
    printf("{\"bench\":\"csg\",\"threads\":%d,\"voxel\":%g,\"terrain_voxels\":%llu,\"tube_voxels\":%llu,"
           "\"load_average\":[%.2f,%.2f,%.2f],\"paths\":[",
           threads, voxel, (unsigned long long)strata_volume_voxel_count(land),
           (unsigned long long)strata_volume_voxel_count(bore), load[0], load[1], load[2]);
    for (int k = 0; k < 3; k++) {
        if (paths[k]) setenv("STRATA_SMOOTH_CSG_PATH", paths[k], 1);
        else unsetenv("STRATA_SMOOTH_CSG_PATH");
        strata_volume *out = NULL;
        double w0 = bench_wall_now(), c0 = bench_cpu_now();
        if (strata_volume_csg(ctx, land, bore, STRATA_CSG_SUBTRACT, 1.0, &out) != STRATA_OK) return fail(ctx, "csg");
        double wall = bench_wall_now() - w0, cpu = bench_cpu_now() - c0;
        if (strata_volume_hash(ctx, out, &hashes[k]) != STRATA_OK) return fail(ctx, "hash");
        double n = (double)strata_volume_voxel_count(out);
        printf("%s{\"path\":\"%s\",\"wall_s\":%.3f,\"cpu_s\":%.3f,\"voxels\":%.0f,\"voxels_per_s\":%.0f}", k ? "," : "",
               paths[k] ? paths[k] : "chosen", wall, cpu, n, wall > 0 ? n / wall : 0);
        fflush(stdout);
        strata_volume_release(out);
    }
    unsetenv("STRATA_SMOOTH_CSG_PATH");
    printf("],\"chosen_is_sparse\":%s}\n", hashes[2] == hashes[1] ? "true" : "false");
    strata_volume_release(land);
    strata_volume_release(bore);
    strata_context_release(ctx);
    return 0;
}
