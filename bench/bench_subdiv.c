/* Subdivision benchmark (runtime/bridge/subdiv.h), on meshes built here:
 *   loop_grid      a 130 x 135 cell terrain grid (35,100 triangles, point uv
 *                  and N), height field displaced, Loop 2 levels (561,600 out)
 *   loop_sphere    the quad sphere below, triangulated (69,312 triangles), Loop 2 levels
 *   catmark_sphere a quad sphere of 76 segments (34,656 quads, corner uv, N),
 *                  Catmull-Clark 2 levels (554,496 quads out)
 *   catmark_box    a 60 x 60 x 60 division box (21,600 quads), Catmull-Clark 3 levels
 * Each case runs REPEATS times; the medians are printed as one JSON object:
 * total seconds, OpenSubdiv refinement vs output build (interpolation and the
 * output mesh), and output faces per second.
 *   bench_subdiv [--threads N] */
#include "bridge/subdiv.h"
#include "geo/geo.h"
#include "geo/primitives.h"
#include "bench_util.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define REPEATS 5

typedef struct bench_case {
    const char *name;
    strata_geo *mesh;
    strata_subdiv_opts opts;
} bench_case;

static int run_case(strata_context *ctx, const bench_case *c, int last) {
    double total[REPEATS], refine[REPEATS], build[REPEATS];
    size_t faces = 0, points = 0;
    uint64_t hash = 0;
    int same = 1;
    for (int r = 0; r < REPEATS; r++) {
        strata_geo *out = NULL;
        strata_subdiv_report rep;
        double t0 = strata_now();
        if (strata_subdivide(ctx, c->mesh, &c->opts, &out, &rep) != STRATA_OK) {
            fprintf(stderr, "bench_subdiv: %s: %s\n", c->name, strata_last_error(ctx));
            return 1;
        }
        total[r] = strata_now() - t0;
        refine[r] = rep.refine_s;
        build[r] = rep.build_s;
        faces = out->nfaces;
        points = out->npoints;
        uint64_t h;
        if (strata_geo_hash(ctx, out, &h)) {
            strata_geo_release(out);
            fprintf(stderr, "bench_subdiv: %s: %s\n", c->name, strata_last_error(ctx));
            return 1;
        }
        if (r > 0 && h != hash) same = 0;
        hash = h;
        strata_geo_release(out);
    }
    double t = bench_median(total, REPEATS);
    printf("  \"%s\": {\"scheme\": \"%s\", \"levels\": %d, \"input_faces\": %zu, \"output_faces\": %zu, "
           "\"output_points\": %zu, \"seconds\": %.4f, \"refine_s\": %.4f, \"build_s\": %.4f, "
           "\"faces_per_s\": %.0f, \"deterministic\": %s}%s\n",
           c->name, strata_subdiv_scheme_name(c->opts.scheme), c->opts.levels, c->mesh->nfaces, faces, points, t,
           bench_median(refine, REPEATS), bench_median(build, REPEATS), (double)faces / t, same ? "true" : "false",
           last ? "" : ",");
    return 0;
}

int main(int argc, char **argv) {
    strata_context *ctx = strata_context_new();
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--threads") == 0 && i + 1 < argc) strata_context_set_threads(ctx, atoi(argv[++i]));
        else { fprintf(stderr, "usage: bench_subdiv [--threads N]\n"); return 2; }
    }
    strata_grid_opts go = {{200, 200}, {130, 135}, {0, 0, 0}};
    strata_geo *grid = NULL, *sphere = NULL, *sphere_tri = NULL, *box = NULL;
    if (strata_grid(ctx, &go, &grid)) return 1;
    float *P = strata_geo_P_write(grid);
    for (size_t i = 0; i < grid->npoints; i++)
        P[3 * i + 1] = (float)(3.0 * sin(P[3 * i] / 8.0) * cos(P[3 * i + 2] / 11.0));
    strata_sphere_opts so = {10, {0, 0, 0}, 76};
    strata_box_opts bo = {{4, 4, 4}, {0, 0, 0}, {60, 60, 60}};
    if (strata_sphere(ctx, &so, &sphere) || strata_geo_triangulate(ctx, sphere, &sphere_tri) ||
        strata_box(ctx, &bo, &box)) {
        fprintf(stderr, "bench_subdiv: %s\n", strata_last_error(ctx));
        return 1;
    }
    bench_case cases[] = {
        {"loop_grid", grid, {2, STRATA_SUBDIV_LOOP, 0, 0}},
        {"loop_sphere", sphere_tri, {2, STRATA_SUBDIV_LOOP, 0, 0}},
        {"catmark_sphere", sphere, {2, STRATA_SUBDIV_CATMARK, 0, 0}},
        {"catmark_box", box, {3, STRATA_SUBDIV_CATMARK, 0, 0}},
    };
    const int n = (int)(sizeof cases / sizeof cases[0]);
    printf("{\n  \"threads\": %d,\n  \"repeats\": %d,\n", strata_context_threads(ctx), REPEATS);
    int rc = 0;
    for (int i = 0; i < n && !rc; i++) rc = run_case(ctx, &cases[i], i == n - 1);
    printf("}\n");
    strata_geo_release(grid);
    strata_geo_release(sphere);
    strata_geo_release(sphere_tri);
    strata_geo_release(box);
    strata_context_release(ctx);
    return rc;
}
