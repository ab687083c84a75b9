/* Noise benchmark: samples per second of each noise of runtime/geo/noise.h
 * (strata_noise_eval over a fixed point array), on 1 thread and on 2, and
 * masked layered displacement (runtime/geo/displace.h) of a dense grid.
 *   bench_noise [--points N] [--grid CELLS]
 * Points: N (default 2,000,000) uniform in a 100 m cube (Philox, seed 1),
 * frequency 0.37 per metre (so about 37 cells across). Displacement: a
 * Worley F1 is also timed over points in mesh order (a 1000 x 1000 grid).
 * CELLS x CELLS grid (default 706: 499,849 points) with point normals, 3 layers
 * (blobby worley F1 pushed out, inverted cellular veins, perlin fBm 4 octaves)
 * and a mask that is 0 on a third of the points. Each stage runs REPEATS times,
 * the median is reported; one JSON object on stdout. "worley_paths" times
 * worley F1 and F2 - F1 on 1 thread per vector path of runtime/geo/noise_worley_simd.c
 * (0 = the per-sample search, 1 SSE2, 2 AVX2, 3 AVX-512F; up to the widest the CPU has). */
/* internal: the worley vector-path cap, to time each path */
#define STRATA_NOISE_INTERNAL
#include "geo/displace.h"
#include "geo/geo.h"
#include "geo/noise.h"
#include "bench_util.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define REPEATS 5

typedef struct bench_case { const char *name; strata_noise_spec spec; } bench_case;

static double time_eval(strata_context *ctx, const strata_noise_spec *s, const float *P, size_t n, float *out) {
    double t[REPEATS];
    for (int r = 0; r < REPEATS; r++) {
        double t0 = strata_now();
        if (strata_noise_eval(ctx, s, P, n, out) != STRATA_OK) {
            fprintf(stderr, "bench_noise: %s\n", strata_last_error(ctx));
            exit(1);
        }
        t[r] = strata_now() - t0;
    }
    return bench_median(t, REPEATS);
}

int main(int argc, char **argv) {
    size_t n = 2000000;
    int cells = 706;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--points") && i + 1 < argc) n = (size_t)atol(argv[++i]);
        else if (!strcmp(argv[i], "--grid") && i + 1 < argc) cells = atoi(argv[++i]);
        else {
            fprintf(stderr, "usage: %s [--points N] [--grid CELLS]\n", argv[0]);
            return 2;
        }
    }
    strata_context *ctx = strata_context_new();
    float *P = malloc(n * 3 * sizeof *P), *out = malloc(n * sizeof *out);
    if (!ctx || !P || !out) return 1;
    for (size_t i = 0; i < 3 * n; i++) P[i] = 100.0f * strata_rng_float(1, 0, i) - 50.0f;

    static strata_noise_spec warp;
    strata_noise_spec_default(&warp);
    warp.type = STRATA_NOISE_PERLIN;
    for (int k = 0; k < 3; k++) warp.frequency[k] = 0.1f;
    warp.seed = 9;

    bench_case cases[8];
    int nc = 0;
    const char *names[] = {"perlin", "simplex", "worley_f1", "worley_f2_f1", "veins", "fbm5_perlin", "warped_worley"};
    for (int c = 0; c < 7; c++) {
        strata_noise_spec *s = &cases[nc].spec;
        cases[nc++].name = names[c];
        strata_noise_spec_default(s);
        for (int k = 0; k < 3; k++) s->frequency[k] = 0.37f;
        s->seed = 3;
        switch (c) {
        case 1: s->type = STRATA_NOISE_SIMPLEX; break;
        case 2: s->type = STRATA_NOISE_WORLEY; s->feature = STRATA_WORLEY_F1; break;
        case 3: s->type = STRATA_NOISE_WORLEY; s->feature = STRATA_WORLEY_F2_F1; break;
        case 4: s->type = STRATA_NOISE_VEINS; break;
        case 5: s->fractal = STRATA_FRACTAL_FBM; s->octaves = 5; break;
        case 6: s->type = STRATA_NOISE_WORLEY; s->warp = &warp; s->warp_amplitude[0] = s->warp_amplitude[1] = s->warp_amplitude[2] = 2; break;
        default: break;
        }
    }
    printf("{\"bench\":\"noise\",\"points\":%zu,\"repeats\":%d,\"noise\":[", n, REPEATS);
    for (int c = 0; c < nc; c++) {
        strata_context_set_threads(ctx, 1);
        double t1 = time_eval(ctx, &cases[c].spec, P, n, out);
        strata_context_set_threads(ctx, 2);
        double t2 = time_eval(ctx, &cases[c].spec, P, n, out);
        printf("%s{\"noise\":\"%s\",\"samples_per_s_1t\":%.0f,\"samples_per_s_2t\":%.0f}", c ? "," : "", cases[c].name,
               (double)n / t1, (double)n / t2);
        fflush(stdout);
    }
    /* the same Worley F1 over points in mesh order (a dense grid, 1 cm apart in
     * noise space): neighbouring samples fall in the same cells, as when a
     * recipe samples a mesh, so branches predict better than for random points */
    {
        size_t side = 1000, m = side * side < n ? side * side : n;
        float *G = malloc(m * 3 * sizeof *G);
        if (!G) return 1;
        for (size_t i = 0; i < m; i++) {
            G[3 * i] = 0.027f * (float)(i % side);
            G[3 * i + 1] = 0.5f * (float)(i / side) * 0.027f;
            G[3 * i + 2] = 0.027f * (float)(i / side);
        }
        strata_noise_spec s = cases[2].spec;
        strata_context_set_threads(ctx, 1);
        double t1 = time_eval(ctx, &s, G, m, out);
        strata_context_set_threads(ctx, 2);
        double t2 = time_eval(ctx, &s, G, m, out);
        printf(",{\"noise\":\"worley_f1_mesh_order\",\"samples_per_s_1t\":%.0f,\"samples_per_s_2t\":%.0f}", (double)m / t1,
               (double)m / t2);
        free(G);
    }
    printf("]");

    /* each worley vector path on its own (they give the same bits) */
    {
        const int widest = strata_noise_worley_simd_level_(-1);
        strata_context_set_threads(ctx, 1);
        printf(",\"worley_paths\":{\"widest\":%d", widest);
        for (int c = 2; c <= 3; c++) {
            printf(",\"%s_1t\":[", cases[c].name);
            for (int l = 0; l <= widest; l++) {
                strata_noise_worley_simd_level_(l);
                printf("%s%.0f", l ? "," : "", (double)n / time_eval(ctx, &cases[c].spec, P, n, out));
            }
            printf("]");
        }
        strata_noise_worley_simd_level_(3);
        printf("}");
    }

    /* displacement of a dense grid */
    strata_grid_opts go = {{200.0f, 200.0f}, {cells, cells}, {0, 0, 0}};
    strata_geo *grid = NULL;
    if (strata_grid(ctx, &go, &grid) != STRATA_OK) { fprintf(stderr, "bench_noise: %s\n", strata_last_error(ctx)); return 1; }
    size_t np = grid->npoints;
    const float *GP = strata_geo_P(grid);
    const strata_attr *na = strata_geo_find(grid, STRATA_POINT, "N");
    const float *GN = na ? na->data->data : NULL;
    float *mask = malloc(np * sizeof *mask), *Pout = malloc(np * 3 * sizeof *Pout);
    if (!mask || !Pout || !GN) return 1;
    for (size_t i = 0; i < np; i++) {
        float x = GP[3 * i];
        mask[i] = x < -33.0f ? 0.0f : (x > 33.0f ? 1.0f : (x + 33.0f) / 66.0f);
    }
    strata_noise_spec ls[3];
    for (int l = 0; l < 3; l++) strata_noise_spec_default(&ls[l]);
    ls[0].type = STRATA_NOISE_WORLEY; ls[0].feature = STRATA_WORLEY_F1;
    for (int k = 0; k < 3; k++) ls[0].frequency[k] = 0.2f;
    ls[1].type = STRATA_NOISE_VEINS;
    for (int k = 0; k < 3; k++) ls[1].frequency[k] = 0.1f;
    ls[2].fractal = STRATA_FRACTAL_FBM; ls[2].octaves = 4;
    for (int k = 0; k < 3; k++) ls[2].frequency[k] = 0.05f;
    strata_displace_layer layers[3] = {{&ls[0], 1.5f, 0, 0}, {&ls[1], 0.4f, 1, 0}, {&ls[2], 3.0f, 0, 0}};
    strata_displace_opts o = {layers, 3, mask, NULL};
    printf(",\"displace\":{\"points\":%zu,\"layers\":3", np);
    for (int th = 1; th <= 2; th++) {
        strata_context_set_threads(ctx, th);
        double t[REPEATS];
        for (int r = 0; r < REPEATS; r++) {
            double t0 = strata_now();
            strata_displace_stats st;
            if (strata_displace(ctx, GP, GN, np, &o, Pout, &st) != STRATA_OK) {
                fprintf(stderr, "bench_noise: %s\n", strata_last_error(ctx));
                return 1;
            }
            t[r] = strata_now() - t0;
        }
        printf(",\"points_per_s_%dt\":%.0f", th, (double)np / bench_median(t, REPEATS));
    }
    printf("}}\n");
    strata_geo_release(grid);
    free(mask); free(Pout); free(P); free(out);
    strata_context_release(ctx);
    return 0;
}
