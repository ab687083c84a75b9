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
 * (0 = the per-sample search, 1 SSE2, 2 AVX2, 3 AVX-512F; up to the widest the CPU has).
 * "gradient_paths" does the same for perlin, simplex, 5-octave perlin fBm and
 * warped worley through the batches of runtime/geo/noise_bulk.c and
 * noise_spec.c's blocks (0 = the scalar functions inside the blocks), on N / 4
 * points; "per_point" times strata_noise_eval1 called point by point (how
 * displace evaluated its layers before the blocks), on N / 8 points.
 * "displace_canyon": the canyon's detail layer stack (recipes/canyon.lua: warped
 * worley F1 fBm 3 octaves, perlin bands, inverted cellular veins, rock 1.8 m)
 * on a 1 km grid of 1,000,000 points with a mask that is 0 on a tenth of them:
 * wall and CPU seconds on 1 and 2 threads (median of 3), and the same formula
 * one point at a time with strata_noise_eval1 on 1 thread (the old way). */
#define _POSIX_C_SOURCE 200809L /* bench_util.h's CPU clock */
/* internal: the vector-path cap, to time each path */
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

    /* perlin, simplex, fBm and warped worley per vector path (0 = scalar) */
    {
        const int widest = strata_noise_worley_simd_level_(-1);
        const size_t m = n / 4;
        static const int pc[4] = {0, 1, 5, 6};
        strata_context_set_threads(ctx, 1);
        printf(",\"gradient_paths\":{\"widest\":%d,\"points\":%zu", widest, m);
        for (int c = 0; c < 4; c++) {
            printf(",\"%s_1t\":[", cases[pc[c]].name);
            for (int l = 0; l <= widest; l++) {
                strata_noise_worley_simd_level_(l);
                printf("%s%.0f", l ? "," : "", (double)m / time_eval(ctx, &cases[pc[c]].spec, P, m, out));
                fflush(stdout);
            }
            printf("]");
        }
        strata_noise_worley_simd_level_(3);
        printf("}");
        /* one point at a time (the path displace took before the blocks) */
        const size_t q = n / 8;
        printf(",\"per_point\":{\"points\":%zu", q);
        for (int c = 0; c < 4; c++) {
            double t0 = strata_now();
            for (size_t i = 0; i < q; i++) out[i] = strata_noise_eval1(&cases[pc[c]].spec, P[3 * i], P[3 * i + 1], P[3 * i + 2]);
            printf(",\"%s_1t\":%.0f", cases[pc[c]].name, (double)q / (strata_now() - t0));
        }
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
    printf("}");
    strata_geo_release(grid);

    /* the canyon's detail layers on a 1 M-point, 1 km mesh */
    {
        strata_grid_opts cg = {{1000.0f, 1000.0f}, {999, 999}, {0, 0, 0}};
        strata_geo *cgrid = NULL;
        if (strata_grid(ctx, &cg, &cgrid) != STRATA_OK) { fprintf(stderr, "bench_noise: %s\n", strata_last_error(ctx)); return 1; }
        const size_t cn = cgrid->npoints;
        const float *CP = strata_geo_P(cgrid);
        const strata_attr *cna = strata_geo_find(cgrid, STRATA_POINT, "N");
        const float *CN = cna ? cna->data->data : NULL;
        float *cmask = malloc(cn * sizeof *cmask), *cout = malloc(cn * 3 * sizeof *cout);
        if (!cmask || !cout || !CN) return 1;
        /* 0 on a 100 m band (a path), easing to 1 over 20 m either side, 0.3 to 1 elsewhere */
        for (size_t i = 0; i < cn; i++) {
            float dz = fabsf(CP[3 * i + 2] - 0.3f * CP[3 * i]), t = dz < 50 ? 0 : (dz < 70 ? (dz - 50) / 20 : 1);
            cmask[i] = t * (0.3f + 0.7f * strata_rng_float(5, 0, i));
        }
        const float rock = 1.8f;
        strata_noise_spec cwarp, lumps, bands, veins;
        strata_noise_spec_default(&cwarp);
        cwarp.type = STRATA_NOISE_SIMPLEX;
        for (int k = 0; k < 3; k++) cwarp.frequency[k] = 0.1f;
        cwarp.seed = 2;
        strata_noise_spec_default(&lumps);
        lumps.type = STRATA_NOISE_WORLEY;
        for (int k = 0; k < 3; k++) lumps.frequency[k] = 0.25f;
        lumps.seed = 1;
        lumps.fractal = STRATA_FRACTAL_FBM;
        lumps.octaves = 3;
        lumps.warp = &cwarp;
        for (int k = 0; k < 3; k++) lumps.warp_amplitude[k] = 1.5f;
        strata_noise_spec_default(&bands);
        bands.frequency[0] = 0.08f; bands.frequency[1] = 0.9f; bands.frequency[2] = 0.08f;
        bands.seed = 3;
        strata_noise_spec_default(&veins);
        veins.type = STRATA_NOISE_VEINS;
        for (int k = 0; k < 3; k++) veins.frequency[k] = 0.15f;
        veins.veins_width = 0.06f;
        veins.seed = 4;
        strata_displace_layer cl[3] = {{&lumps, rock, 0, -0.5f * rock}, {&bands, 0.3f * rock, 0, 0}, {&veins, 0.4f * rock, 1, 0}};
        strata_displace_opts co = {cl, 3, cmask, NULL};
        size_t masked = 0;
        for (size_t i = 0; i < cn; i++) masked += cmask[i] == 0;
        printf(",\"displace_canyon\":{\"points\":%zu,\"masked_out\":%zu,\"layers\":3", cn, masked);
        for (int th = 1; th <= 2; th++) {
            strata_context_set_threads(ctx, th);
            double tw[3], tc[3];
            for (int r = 0; r < 3; r++) {
                double w0 = bench_wall_now(), c0 = bench_cpu_now();
                if (strata_displace(ctx, CP, CN, cn, &co, cout, NULL) != STRATA_OK) {
                    fprintf(stderr, "bench_noise: %s\n", strata_last_error(ctx));
                    return 1;
                }
                tw[r] = bench_wall_now() - w0;
                tc[r] = bench_cpu_now() - c0;
            }
            double w = bench_median(tw, 3), c = bench_median(tc, 3);
            printf(",\"wall_s_%dt\":%.4f,\"cpu_s_%dt\":%.4f,\"points_per_s_%dt\":%.0f", th, w, th, c, th, (double)cn / w);
            fflush(stdout);
        }
        /* the old way: every layer point by point with strata_noise_eval1 */
        double w0 = bench_wall_now(), c0 = bench_cpu_now();
        for (size_t i = 0; i < cn; i++) {
            const float *p = CP + 3 * i;
            float d = 0;
            if (cmask[i] != 0) {
                for (int l = 0; l < 3; l++) {
                    float v = strata_noise_eval1(cl[l].noise, p[0], p[1], p[2]);
                    d += cl[l].amplitude * (cl[l].invert ? -v : v) + cl[l].offset;
                }
                d *= cmask[i];
            }
            cout[3 * i] = p[0]; cout[3 * i + 1] = p[1] + d; cout[3 * i + 2] = p[2];
        }
        printf(",\"per_point_wall_s_1t\":%.4f,\"per_point_cpu_s_1t\":%.4f}", bench_wall_now() - w0, bench_cpu_now() - c0);
        strata_geo_release(cgrid);
        free(cmask); free(cout);
    }
    printf("}\n");
    free(mask); free(Pout); free(P); free(out);
    strata_context_release(ctx);
    return 0;
}
