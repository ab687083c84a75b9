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

#include "../tests/c/csg_solids.h"

static strata_fbm_opts g_fbm = {4, 2, 0.5f, {1.0f / 40, 1.0f / 40, 1.0f / 40}, 7};

/* a hill in the middle, fbm ripples everywhere, near 0 at the corners */
static double ground(double x, double z) {
    return 25 * exp(-(x * x + z * z) / (2 * 90.0 * 90.0)) + 3 * strata_noise_fbm(&g_fbm, (float)x, 0, (float)z);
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
