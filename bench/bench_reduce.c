/* Mesh reduction benchmark: strata_mesh_reduce (runtime/geo/reduce.h) against
 * meshoptimizer's meshopt_simplify (and meshopt_simplifySloppy) in the same
 * process, on the canyon detail meshes of bench/reduce_inputs.lua.
 *
 * For every INPUT TARGET pair and every method: the median wall time and
 * process CPU time (CLOCK_PROCESS_CPUTIME_ID: all threads) of REPEATS runs,
 * the triangles reached, and the Hausdorff distance of the result to the
 * input (runtime/ray/hausdorff.h, on every point plus --samples area samples
 * per mesh), absolute and as a fraction of the input's bounding box
 * diagonal. One JSON object per line.
 *
 * Methods:
 *   strata_reduce    strata_mesh_reduce, default options (keep_boundary 1,
 *                    keep_groups 0, no weight), target = TARGET triangles
 *   meshopt          meshopt_simplify, target_index_count = 3 TARGET,
 *                    target_error 1.0 (relative: never the limit),
 *                    meshopt_SimplifyLockBorder (as keep_boundary)
 *   meshopt_free     the same without LockBorder
 *   meshopt_sloppy   meshopt_simplifySloppy (vertex clustering, no topology kept)
 * meshoptimizer's times are the call alone (indices in, indices out, on one
 * thread); strata's include building the output mesh with its attributes.
 *
 *   ./build/strata run bench/reduce_inputs.lua --out out/reduce_inputs --quiet
 *   ./build/bench/bench_reduce [--threads N] [--repeats 3] [--samples 1000000] [--only METHOD]
 *       out/reduce_inputs/reduce_845k.ply 50000 out/reduce_inputs/reduce_1500k.ply 35000
 */
#define _POSIX_C_SOURCE 200809L
#include "geo/reduce.h"
#include "io/io.h"
#include "ray/hausdorff.h"
#include "bench_util.h"
#include <meshoptimizer.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_REPEATS 15

typedef enum method { M_STRATA, M_MESHOPT, M_MESHOPT_FREE, M_SLOPPY, M_COUNT } method;
static const char *method_name[M_COUNT] = {"strata_reduce", "meshopt", "meshopt_free", "meshopt_sloppy"};


/* A triangle mesh of the points an index buffer uses (in first-use order). */
static strata_status mesh_from_indices(strata_context *ctx, const float *P, size_t npoints, const unsigned *idx,
                                       size_t nidx, strata_geo **out) {
    uint32_t *map = malloc(npoints * sizeof *map), *tris = malloc((nidx ? nidx : 1) * sizeof *tris);
    float *Q = malloc((nidx ? nidx : 1) * 3 * sizeof *Q);
    if (!map || !tris || !Q) {
        free(map); free(tris); free(Q);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "bench_reduce: out of memory");
    }
    memset(map, 0xff, npoints * sizeof *map);
    size_t n = 0;
    for (size_t i = 0; i < nidx; i++) {
        if (map[idx[i]] == UINT32_MAX) {
            memcpy(Q + 3 * n, P + 3 * (size_t)idx[i], 3 * sizeof *Q);
            map[idx[i]] = (uint32_t)n++;
        }
        tris[i] = map[idx[i]];
    }
    strata_status st = strata_mesh_from_triangles(ctx, Q, n, tris, nidx / 3, out);
    free(map); free(tris); free(Q);
    return st;
}

typedef struct input {
    const char *path;
    strata_geo *mesh;
    const float *P;
    const unsigned *indices;
    size_t nidx;
    double diag;
} input;

/* One run of a method; *out is the reduced mesh. */
static strata_status run_method(strata_context *ctx, const input *in, method m, size_t target, unsigned *scratch,
                                strata_geo **out, double *wall, double *cpu, float *result_error) {
    *out = NULL;
    *result_error = 0;
    double w0 = bench_wall_now(), c0 = bench_cpu_now();
    size_t n = 0;
    if (m == M_STRATA) {
        strata_reduce_opts o;
        memset(&o, 0, sizeof o);
        o.target = target;
        o.keep_boundary = 1;
        strata_reduce_report rep;
        strata_status st = strata_mesh_reduce(ctx, in->mesh, &o, out, &rep);
        *wall = bench_wall_now() - w0;
        *cpu = bench_cpu_now() - c0;
        if (!st) *result_error = (float)rep.max_error;
        return st;
    }
    if (m == M_SLOPPY)
        n = meshopt_simplifySloppy(scratch, in->indices, in->nidx, in->P, in->mesh->npoints, 3 * sizeof(float),
                                   3 * target, 1.0f, result_error);
    else
        n = meshopt_simplify(scratch, in->indices, in->nidx, in->P, in->mesh->npoints, 3 * sizeof(float), 3 * target,
                             1.0f, m == M_MESHOPT ? meshopt_SimplifyLockBorder : 0, result_error);
    *wall = bench_wall_now() - w0;
    *cpu = bench_cpu_now() - c0;
    return mesh_from_indices(ctx, in->P, in->mesh->npoints, scratch, n, out);
}

static int bench_input(strata_context *ctx, const char *path, size_t target, int repeats, size_t samples,
                       int only) {
    input in;
    memset(&in, 0, sizeof in);
    in.path = path;
    double t0 = bench_wall_now();
    if (strata_load(ctx, path, &in.mesh)) {
        fprintf(stderr, "bench_reduce: %s\n", strata_last_error(ctx));
        return 1;
    }
    double load_s = bench_wall_now() - t0;
    if (!strata_geo_all_triangles(in.mesh)) {
        fprintf(stderr, "bench_reduce: %s: not a triangle mesh\n", path);
        strata_geo_release(in.mesh);
        return 1;
    }
    in.P = strata_geo_P(in.mesh);
    in.nidx = in.mesh->ncorners;
    in.indices = strata_geo_corners(in.mesh); /* uint32 corner points: meshoptimizer's index buffer */
    float lo[3], hi[3];
    strata_geo_bounds(in.mesh, lo, hi);
    in.diag = sqrt(((double)hi[0] - lo[0]) * ((double)hi[0] - lo[0]) + ((double)hi[1] - lo[1]) * ((double)hi[1] - lo[1]) +
                   ((double)hi[2] - lo[2]) * ((double)hi[2] - lo[2]));
    unsigned *scratch = malloc(in.nidx * sizeof *scratch);
    if (!scratch) { strata_geo_release(in.mesh); return 1; }
    const char *base = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
    int rc = 0;
    for (int m = 0; m < M_COUNT && !rc; m++) {
        if (only >= 0 && m != only) continue;
        double wall[MAX_REPEATS], cpu[MAX_REPEATS];
        strata_geo *last = NULL;
        uint64_t hash = 0;
        int same = 1;
        float result_error = 0;
        for (int r = 0; r < repeats; r++) {
            strata_geo *out = NULL;
            if (run_method(ctx, &in, (method)m, target, scratch, &out, &wall[r], &cpu[r], &result_error)) {
                fprintf(stderr, "bench_reduce: %s: %s: %s\n", base, method_name[m], strata_last_error(ctx));
                rc = 1;
                break;
            }
            uint64_t h = 0;
            if (strata_geo_hash(ctx, out, &h)) { rc = 1; strata_geo_release(out); break; }
            if (r > 0 && h != hash) same = 0;
            hash = h;
            strata_geo_release(last);
            last = out;
        }
        if (rc) { strata_geo_release(last); break; }
        double hw0 = bench_wall_now();
        strata_hausdorff_report hr;
        if (strata_mesh_hausdorff(ctx, in.mesh, last, samples, &hr)) {
            fprintf(stderr, "bench_reduce: %s: %s: %s\n", base, method_name[m], strata_last_error(ctx));
            strata_geo_release(last);
            rc = 1;
            break;
        }
        double hausdorff_s = bench_wall_now() - hw0;
        strata_edge_report er;
        memset(&er, 0, sizeof er);
        strata_geo_edge_report(ctx, last, &er);
        printf("{\"input\": \"%s\", \"input_triangles\": %zu, \"input_points\": %zu, \"target\": %zu, "
               "\"method\": \"%s\", \"threads\": %d, \"runs\": %d, \"wall_s\": %.4f, \"cpu_s\": %.4f, "
               "\"triangles\": %zu, \"points\": %zu, \"open_edges\": %zu, \"nonmanifold_edges\": %zu, "
               "\"deterministic\": %s, \"result_error\": %.6g, "
               "\"hausdorff\": %.6g, \"hausdorff_rel\": %.6g, \"in_to_out\": %.6g, \"out_to_in\": %.6g, "
               "\"mean_in_to_out\": %.6g, \"mean_out_to_in\": %.6g, \"bbox_diagonal\": %.6g, \"samples\": %zu, "
               "\"hausdorff_s\": %.3f, \"load_s\": %.3f}\n",
               base, in.mesh->nfaces, in.mesh->npoints, target, method_name[m], strata_context_threads(ctx), repeats,
               bench_median(wall, repeats), bench_median(cpu, repeats), last->nfaces, last->npoints, er.open_edges,
               er.nonmanifold_edges, same ? "true" : "false", (double)result_error, hr.hausdorff,
               hr.hausdorff / in.diag, hr.a_to_b, hr.b_to_a, hr.mean_a_to_b, hr.mean_b_to_a, in.diag, hr.samples_used,
               hausdorff_s, load_s);
        fflush(stdout);
        strata_geo_release(last);
    }
    free(scratch);
    strata_geo_release(in.mesh);
    return rc;
}

static void usage(void) {
    fprintf(stderr, "usage: bench_reduce [--threads N] [--repeats R] [--samples S] [--only METHOD] INPUT.ply TARGET "
                    "[INPUT.ply TARGET ...]\n");
}

int main(int argc, char **argv) {
    int threads = 0, repeats = 3, only = -1;
    size_t samples = 1000000;
    int first = 1;
    for (; first < argc && strncmp(argv[first], "--", 2) == 0; first += 2) {
        if (first + 1 >= argc) { usage(); return 2; }
        const char *v = argv[first + 1];
        if (!strcmp(argv[first], "--threads")) threads = atoi(v);
        else if (!strcmp(argv[first], "--repeats")) repeats = atoi(v);
        else if (!strcmp(argv[first], "--samples")) samples = (size_t)strtoull(v, NULL, 10);
        else if (!strcmp(argv[first], "--only")) {
            for (int m = 0; m < M_COUNT; m++)
                if (!strcmp(v, method_name[m])) only = m;
            if (only < 0) { fprintf(stderr, "bench_reduce: unknown method '%s'\n", v); return 2; }
        } else { usage(); return 2; }
    }
    if (repeats < 1 || repeats > MAX_REPEATS || first >= argc || (argc - first) % 2) { usage(); return 2; }
    strata_context *ctx = strata_context_new();
    if (!ctx || strata_context_set_threads(ctx, threads)) return 1;
    int rc = 0;
    for (int i = first; i + 1 < argc && !rc; i += 2) {
        long t = atol(argv[i + 1]);
        if (t <= 0) { usage(); rc = 2; break; }
        rc = bench_input(ctx, argv[i], (size_t)t, repeats, samples, only);
    }
    strata_context_release(ctx);
    return rc;
}
