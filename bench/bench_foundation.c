/* Foundation benchmark: the three heavy stages every level goes through,
 * on a fixed scene built here (no files, no randomness):
 *   mesh_to_volume  closed terrain solid -> narrow-band level set (OpenVDB)
 *   volume_to_mesh  level set -> triangle mesh
 *   glb_write       that mesh -> .glb
 * Each stage runs REPEATS times; the median is reported as one JSON object:
 *   bench_foundation [--threads N] [--voxel V]
 * The scene: a 200 m x 200 m sinusoidal height field, 140 x 140 cells,
 * extruded 20 m below its lowest point into a closed solid (79,520 triangles). */
#include "bridge/vdb.h"
#include "geo/geo.h"
#include "io/io.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define REPEATS 3
#define CELLS 140
#define SIZE_M 200.0
#define DEPTH_M 20.0

static const double PI = 3.14159265358979323846;

static double height_m(double x, double z) {
    return 3.0 * sin(2 * PI * x / 50.0) * cos(2 * PI * z / 70.0) + 1.5 * sin(2 * PI * (x + z) / 23.0);
}

/* Top and bottom grids of (CELLS+1)^2 points each, joined by walls along the
 * border. Triangles are wound so that normals point out of the solid. */
static strata_geo *terrain_solid(strata_context *ctx) {
    const int n = CELLS, side = CELLS + 1;
    size_t np = 2 * (size_t)side * side;
    size_t nt = 4 * (size_t)n * n + 8 * (size_t)n;
    float *P = malloc(np * 3 * sizeof *P);
    uint32_t *T = malloc(nt * 3 * sizeof *T);
    if (!P || !T) { free(P); free(T); return NULL; }
    double lowest = 1e30;
    for (int i = 0; i < side; i++)
        for (int j = 0; j < side; j++) {
            double x = -SIZE_M / 2 + SIZE_M * i / n, z = -SIZE_M / 2 + SIZE_M * j / n, y = height_m(x, z);
            if (y < lowest) lowest = y;
            float *top = P + 3 * ((size_t)i * side + j);
            top[0] = (float)x; top[1] = (float)y; top[2] = (float)z;
        }
    for (size_t k = 0; k < (size_t)side * side; k++) {
        float *bottom = P + 3 * ((size_t)side * side + k);
        bottom[0] = P[3 * k]; bottom[1] = (float)(lowest - DEPTH_M); bottom[2] = P[3 * k + 2];
    }
#define TOP(i, j) (uint32_t)((size_t)(i) * side + (j))
#define BOT(i, j) (uint32_t)((size_t)side * side + (size_t)(i) * side + (j))
    size_t t = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            /* (a, c, b) faces +Y on the top, (a, b, c) faces -Y on the bottom */
            uint32_t *q = T + 3 * t;
            q[0] = TOP(i, j); q[1] = TOP(i + 1, j + 1); q[2] = TOP(i + 1, j);
            q[3] = TOP(i, j); q[4] = TOP(i, j + 1); q[5] = TOP(i + 1, j + 1);
            q[6] = BOT(i, j); q[7] = BOT(i + 1, j); q[8] = BOT(i + 1, j + 1);
            q[9] = BOT(i, j); q[10] = BOT(i + 1, j + 1); q[11] = BOT(i, j + 1);
            t += 4;
        }
    /* Walls: for each border edge (p, q) of the top, the quad p q q' p' wound
     * so that its normal points away from the centre (checked, not assumed). */
    for (int side_index = 0; side_index < 4; side_index++)
        for (int k = 0; k < n; k++) {
            int i0, j0, i1, j1;
            switch (side_index) {
            case 0: i0 = k; j0 = 0; i1 = k + 1; j1 = 0; break;
            case 1: i0 = n; j0 = k; i1 = n; j1 = k + 1; break;
            case 2: i0 = k; j0 = n; i1 = k + 1; j1 = n; break;
            default: i0 = 0; j0 = k; i1 = 0; j1 = k + 1; break;
            }
            uint32_t p = TOP(i0, j0), q = TOP(i1, j1), qb = BOT(i1, j1), pb = BOT(i0, j0);
            const float *a = P + 3 * p, *b = P + 3 * q, *c = P + 3 * qb;
            double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
            double nx = u[1] * v[2] - u[2] * v[1], nz = u[0] * v[1] - u[1] * v[0];
            double outward = nx * (a[0] + b[0]) + nz * (a[2] + b[2]); /* centre is the origin */
            uint32_t *w = T + 3 * t;
            if (outward > 0) {
                w[0] = p; w[1] = q; w[2] = qb; w[3] = p; w[4] = qb; w[5] = pb;
            } else {
                w[0] = p; w[1] = qb; w[2] = q; w[3] = p; w[4] = pb; w[5] = qb;
            }
            t += 2;
        }
#undef TOP
#undef BOT
    strata_geo *g = NULL;
    strata_status s = strata_mesh_from_triangles(ctx, P, np, T, t, &g);
    free(P);
    free(T);
    if (s != STRATA_OK) { fprintf(stderr, "bench: %s\n", strata_last_error(ctx)); return NULL; }
    return g;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n) {
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static int fail(strata_context *ctx, const char *stage) {
    fprintf(stderr, "bench_foundation: %s: %s\n", stage, strata_last_error(ctx));
    return 1;
}

int main(int argc, char **argv) {
    int threads = 0;
    double voxel = 0.5;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--threads") && i + 1 < argc) threads = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--voxel") && i + 1 < argc) voxel = atof(argv[++i]);
        else {
            fprintf(stderr, "usage: %s [--threads N] [--voxel metres]\n", argv[0]);
            return 2;
        }
    }
    strata_context *ctx = strata_context_new();
    if (!ctx) return 1;
    strata_context_set_threads(ctx, threads);
    threads = strata_context_threads(ctx);

    strata_geo *solid = terrain_solid(ctx);
    if (!solid) return 1;
    strata_edge_report er;
    if (strata_geo_edge_report(ctx, solid, &er) != STRATA_OK) return fail(ctx, "scene");
    if (er.open_edges || er.misoriented_edges || strata_geo_signed_volume(solid) <= 0) {
        fprintf(stderr, "bench_foundation: scene is not a closed, outward solid (%zu open, %zu misoriented)\n",
                er.open_edges, er.misoriented_edges);
        return 1;
    }

    double t_vol[REPEATS], t_mesh[REPEATS], t_glb[REPEATS];
    uint64_t voxels = 0;
    size_t triangles = 0;
    long long glb_bytes = 0;
    char glb_path[256];
    snprintf(glb_path, sizeof glb_path, "/tmp/bench_foundation.%ld.glb", (long)getpid());

    for (int r = 0; r < REPEATS; r++) {
        strata_volume_opts vo = {voxel, 0, 0};
        strata_volume *v = NULL;
        double t0 = strata_now();
        if (strata_volume_from_mesh(ctx, solid, &vo, &v) != STRATA_OK) return fail(ctx, "mesh_to_volume");
        t_vol[r] = strata_now() - t0;
        voxels = strata_volume_voxel_count(v);

        strata_geo *m = NULL;
        strata_to_mesh_opts mo = {0, 0};
        t0 = strata_now();
        if (strata_volume_to_mesh(ctx, v, &mo, &m) != STRATA_OK) return fail(ctx, "volume_to_mesh");
        t_mesh[r] = strata_now() - t0;
        triangles = m->nfaces;
        strata_volume_release(v);

        t0 = strata_now();
        if (strata_glb_write(ctx, m, glb_path) != STRATA_OK) return fail(ctx, "glb_write");
        t_glb[r] = strata_now() - t0;
        struct stat st;
        glb_bytes = stat(glb_path, &st) == 0 ? (long long)st.st_size : 0;
        remove(glb_path);
        strata_geo_release(m);
    }
    double sv = median(t_vol, REPEATS), sm = median(t_mesh, REPEATS), sg = median(t_glb, REPEATS);
    printf("{\"bench\":\"foundation\",\"threads\":%d,\"voxel\":%g,\"input_triangles\":%zu,\"stages\":["
           "{\"stage\":\"mesh_to_volume\",\"seconds\":%.4f,\"voxels\":%llu,\"voxels_per_s\":%.0f},"
           "{\"stage\":\"volume_to_mesh\",\"seconds\":%.4f,\"triangles\":%zu,\"triangles_per_s\":%.0f},"
           "{\"stage\":\"glb_write\",\"seconds\":%.4f,\"bytes\":%lld,\"mb_per_s\":%.1f}]}\n",
           threads, voxel, solid->nfaces, sv, (unsigned long long)voxels, sv > 0 ? (double)voxels / sv : 0, sm,
           triangles, sm > 0 ? (double)triangles / sm : 0, sg, glb_bytes,
           sg > 0 ? (double)glb_bytes / sg / 1e6 : 0);
    strata_geo_release(solid);
    strata_context_release(ctx);
    return 0;
}
