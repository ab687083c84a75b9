/* Noise (runtime/geo/noise.h) and displacement (runtime/geo/displace.h):
 * perlin and fBm unchanged bit for bit (golden hashes taken before the noise
 * library was added), determinism per seed and change with the seed, every
 * noise / fractal / warp within its documented range over 10^6 samples,
 * Worley F1 == 0 at feature points and F2 >= F1, per-axis frequency, bulk ==
 * single point and 1 thread == 2 threads, spec validation, and masked
 * displacement (mask 0 leaves P bit for bit, mask 1 moves by the expected
 * amount along N). Worley and cellular veins pinned by golden hashes (taken
 * with the per-sample search, before the batched vector paths), and every
 * vector path this CPU has (SSE2, AVX2, AVX-512F) bit for bit equal to the
 * per-sample search on 10^6 samples per spec. The batched perlin and simplex
 * of noise_bulk.c, every spec's block evaluation (fractal, warp, nested warp,
 * offsets) and strata_noise_fbm_bulk equal to the scalar functions bit for
 * bit on every path, 1 and 2 threads; displace with the canyon's layer stack
 * equal to the one-point-at-a-time formula. */
/* internal: the worley vector-path cap (strata_noise_worley_simd_level_) */
#define STRATA_NOISE_INTERNAL
#include "testutil.h"
#include "geo/displace.h"
#include "geo/noise.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NBIG 1000000

static float *random_points(size_t n, uint64_t seed, float half) {
    float *P = malloc(n * 3 * sizeof *P);
    for (size_t i = 0; i < 3 * n; i++) P[i] = half * (2 * strata_rng_float(seed, 0, i) - 1);
    return P;
}

/* The hashes of 200,000 perlin / fbm values computed by the noise.c of the
 * commit before the noise library (the canyon terrain depends on them). */
static void test_golden(void) {
    strata_hasher h, h2;
    strata_hash_init(&h, 0);
    strata_hash_init(&h2, 0);
    for (int i = 0; i < 200000; i++) {
        float x = (float)strata_rng_double(7, 1, (uint64_t)i) * 200.f - 100.f,
              y = (float)strata_rng_double(7, 2, (uint64_t)i) * 200.f - 100.f,
              z = (float)strata_rng_double(7, 3, (uint64_t)i) * 200.f - 100.f;
        float v = strata_noise_perlin((uint64_t)(i % 5), x, y, z);
        strata_hash_update(&h, &v, 4);
        strata_fbm_opts o = {i % 7, 2.0f, 0.5f, {0.37f, 0.11f, 0.53f}, (uint64_t)(i % 3)};
        float f = strata_noise_fbm(&o, x, y, z);
        strata_hash_update(&h2, &f, 4);
    }
    CHECK(strata_hash_final(&h) == 0x2fd2a1e75b186375ULL);
    CHECK(strata_hash_final(&h2) == 0x8ed9e70c091e075cULL);
    /* a perlin fBm spec (offset 0) is strata_noise_fbm */
    strata_noise_spec s;
    strata_noise_spec_default(&s);
    s.fractal = STRATA_FRACTAL_FBM;
    s.octaves = 5;
    s.seed = 11;
    s.frequency[0] = 0.37f; s.frequency[1] = 0.11f; s.frequency[2] = 0.53f;
    strata_fbm_opts o = {5, 2, 0.5f, {0.37f, 0.11f, 0.53f}, 11};
    int same = 1;
    for (int i = 0; i < 20000; i++) {
        float x = 0.731f * (float)i - 3000, y = 0.117f * (float)i, z = -0.377f * (float)i;
        if (strata_noise_eval1(&s, x, y, z) != strata_noise_fbm(&o, x, y, z)) same = 0;
    }
    CHECK(same);
}

typedef struct named_spec { char name[64]; strata_noise_spec s; } named_spec;

static strata_noise_spec WARP; /* the warp used by the warped cases */

/* Every base noise, and its fractal and warp combinations. */
static int all_specs(named_spec *out) {
    static const char *tn[] = {"perlin", "simplex", "worley", "veins"};
    static const char *fn[] = {"f1", "f2", "f2-f1"}, *mn[] = {"euclidean", "manhattan", "chebyshev"};
    static const char *frn[] = {"none", "fbm", "turbulence"};
    strata_noise_spec_default(&WARP);
    WARP.type = STRATA_NOISE_SIMPLEX;
    WARP.frequency[0] = WARP.frequency[1] = WARP.frequency[2] = 0.3f;
    WARP.seed = 77;
    int n = 0;
    for (int t = 0; t < 4; t++)
        for (int f = 0; f < (t == 2 ? 3 : 1); f++)
            for (int m = 0; m < (t >= 2 ? 3 : 1); m++)
                for (int vb = 0; vb < (t == 3 ? 2 : 1); vb++)
                    for (int fr = 0; fr < 3; fr++)
                        for (int w = 0; w < 2; w++) {
                            if (t == 3 && vb == 1 && m > 0) continue; /* gradient veins have no metric */
                            /* fractal and warp on every base noise, but not for every metric */
                            if ((fr || w) && m > 0 && !(t == 2 && m == 2 && f == 1)) continue;
                            if (fr && w) continue;
                            named_spec *ns = &out[n++];
                            strata_noise_spec *s = &ns->s;
                            strata_noise_spec_default(s);
                            s->type = (strata_noise_type)t;
                            s->feature = (strata_worley_feature)f;
                            s->metric = (strata_worley_metric)m;
                            s->veins_base = (strata_veins_base)vb;
                            s->veins_width = 0.3f;
                            s->fractal = (strata_fractal_mode)fr;
                            s->octaves = fr == 1 ? 3 : 2;
                            s->seed = 5;
                            s->frequency[0] = 0.9f; s->frequency[1] = 1.3f; s->frequency[2] = 0.7f;
                            if (w) {
                                s->warp = &WARP;
                                s->warp_amplitude[0] = s->warp_amplitude[1] = s->warp_amplitude[2] = 1.5f;
                            }
                            snprintf(ns->name, sizeof ns->name, "%s%s%s%s%s %s%s", tn[t], t == 2 ? " " : "", t == 2 ? fn[f] : "",
                                     t >= 2 && !(t == 3 && vb) ? " " : "", t >= 2 && !(t == 3 && vb) ? mn[m] : "",
                                     t == 3 ? (vb ? "gradient " : "cellular ") : "", w ? "warped" : frn[fr]);
                        }
    return n;
}

static void test_ranges(strata_context *ctx) {
    named_spec *specs = malloc(64 * sizeof *specs);
    int n = all_specs(specs);
    CHECK(n >= 30);
    /* samples spread over a 100 m cube, plus lattice points and their
     * neighbourhoods, where the extremes of gradient noise sit */
    float *P = random_points(NBIG, 3, 50);
    for (size_t i = 0; i < NBIG / 10; i++)
        for (int k = 0; k < 3; k++) P[3 * i + k] = floorf(P[3 * i + k]) + (float)(i % 3) * 0.25f;
    float *out = malloc(NBIG * sizeof *out);
    for (int c = 0; c < n; c++) {
        const strata_noise_spec *s = &specs[c].s;
        float lo, hi;
        strata_noise_range(s, &lo, &hi);
        CHECK_OK(ctx, strata_noise_eval(ctx, s, P, NBIG, out));
        float mn = INFINITY, mx = -INFINITY;
        size_t bad = 0;
        for (size_t i = 0; i < NBIG; i++) {
            if (!(out[i] >= lo && out[i] <= hi)) bad++;
            if (out[i] < mn) mn = out[i];
            if (out[i] > mx) mx = out[i];
        }
        if (bad) fprintf(stderr, "%s: %zu of %d outside [%g, %g]\n", specs[c].name, bad, NBIG, lo, hi);
        CHECK(bad == 0);
        /* not degenerate: the values use a good part of the range */
        CHECK(mx - mn > 0.2f * (hi - lo));
        printf("  %-36s range [%g, %g] seen [%.4f, %.4f]\n", specs[c].name, lo, hi, mn, mx);
    }
    free(out);
    free(P);
    free(specs);
}

static void test_determinism(strata_context *ctx) {
    named_spec *specs = malloc(64 * sizeof *specs);
    int n = all_specs(specs);
    const size_t m = 30011; /* not a multiple of the chunk size */
    float *P = random_points(m, 9, 30);
    float *a = malloc(m * sizeof *a), *b = malloc(m * sizeof *b), *c = malloc(m * sizeof *c);
    int deterministic = 1, threads_same = 1, single_same = 1, seed_changes = 1;
    for (int k = 0; k < n; k++) {
        strata_noise_spec s = specs[k].s;
        strata_context_set_threads(ctx, 1);
        CHECK_OK(ctx, strata_noise_eval(ctx, &s, P, m, a));
        CHECK_OK(ctx, strata_noise_eval(ctx, &s, P, m, c));
        if (memcmp(a, c, m * sizeof *a)) deterministic = 0;
        strata_context_set_threads(ctx, 2);
        CHECK_OK(ctx, strata_noise_eval(ctx, &s, P, m, b));
        if (memcmp(a, b, m * sizeof *a)) { threads_same = 0; fprintf(stderr, "%s: 1 and 2 threads differ\n", specs[k].name); }
        for (size_t i = 0; i < m; i += 7) {
            float v = strata_noise_eval1(&s, P[3 * i], P[3 * i + 1], P[3 * i + 2]);
            if (memcmp(&v, &a[i], sizeof v)) single_same = 0;
        }
        s.seed += 1;
        CHECK_OK(ctx, strata_noise_eval(ctx, &s, P, m, b));
        size_t diff = 0;
        for (size_t i = 0; i < m; i++) diff += a[i] != b[i];
        /* veins are 0 away from the cracks for both seeds: compare where either is not */
        size_t live = 0;
        for (size_t i = 0; i < m; i++) live += a[i] != 0 || b[i] != 0;
        if (diff < live / 2) { seed_changes = 0; fprintf(stderr, "%s: seed + 1 changes only %zu of %zu\n", specs[k].name, diff, live); }
    }
    strata_context_set_threads(ctx, 0);
    CHECK(deterministic);
    CHECK(threads_same);
    CHECK(single_same);
    CHECK(seed_changes);
    free(a); free(b); free(c); free(P); free(specs);
}

/* Worley and cellular veins specs whose output is pinned by golden hashes:
 * every feature and metric at jitter 1 and 0.6, and cellular veins per metric.
 * Frequencies and offsets are powers of two and halves so that the lattice
 * points below stay on cell corners, faces and centres. */
static int worley_golden_specs(strata_noise_spec *out) {
    static const float jit[2] = {1.0f, 0.6f};
    int n = 0;
    for (int f = 0; f < 3; f++)
        for (int m = 0; m < 3; m++)
            for (int j = 0; j < 2; j++) {
                strata_noise_spec *s = &out[n++];
                strata_noise_spec_default(s);
                s->type = STRATA_NOISE_WORLEY;
                s->feature = (strata_worley_feature)f;
                s->metric = (strata_worley_metric)m;
                s->jitter = jit[j];
                s->seed = 40 + (uint64_t)n;
                s->frequency[0] = 1; s->frequency[1] = 2; s->frequency[2] = 0.5f;
                s->offset[1] = 0.5f; s->offset[2] = -3;
            }
    for (int m = 0; m < 3; m++) {
        strata_noise_spec *s = &out[n++];
        strata_noise_spec_default(s);
        s->type = STRATA_NOISE_VEINS;
        s->veins_base = STRATA_VEINS_CELLULAR;
        s->veins_width = 0.25f;
        s->metric = (strata_worley_metric)m;
        s->seed = 70 + (uint64_t)m;
        s->frequency[0] = 1; s->frequency[1] = 2; s->frequency[2] = 0.5f;
    }
    return n;
}

/* 10^6 points in a 120 m cube; the first 5% on lattice corners, faces and
 * centres (where the nearer / farther face choice and the bounds tie), and a
 * few with no cell (NaN, infinite, past 2^30) */
static float *worley_golden_points(void) {
    float *P = malloc(NBIG * 3 * sizeof *P);
    for (size_t i = 0; i < 3 * (size_t)NBIG; i++) P[i] = 60 * (2 * strata_rng_float(21, 0, i) - 1);
    for (size_t i = 0; i < NBIG / 20; i++)
        for (int k = 0; k < 3; k++) P[3 * i + k] = floorf(P[3 * i + k]) + 0.25f * (float)((i + (size_t)k) % 3);
    P[3 * 7] = NAN;
    P[3 * 8 + 1] = INFINITY;
    P[3 * 9 + 2] = 3e9f;
    return P;
}

static void test_worley_golden(strata_context *ctx) {
    /* strata_noise_eval's output before the batched paths (the per-sample search) */
    static const uint64_t golden[21] = {
        0x6715c50b6b556f0aULL, 0x7dfd3f7884c4e94eULL, 0x1b0cb2b0931ffd6fULL,
        0x0de8c2825ed1c935ULL, 0x84f3c8efd7780b3eULL, 0xaf9476c35668ed6fULL,
        0x0cc6f056fe26c267ULL, 0x3ad36ea9258df61bULL, 0x6f91610d53f2b388ULL,
        0x6618c4add35b8231ULL, 0xce6ba9aa4df0a57bULL, 0x95fea7ec052a9a51ULL,
        0x10403de76945ebffULL, 0x282a16b6d838f710ULL, 0x9971ffaa7804bbf5ULL,
        0x6ba5fdeb8ce2ed2dULL, 0xe8625b4603be1a2bULL, 0x6f09fefb4d7ad23dULL,
        0x20f06831da45e54fULL, 0x6010608d29c1022cULL, 0xbc572d6fec34a2b3ULL};
    strata_noise_spec specs[32];
    int n = worley_golden_specs(specs);
    CHECK(n == 21);
    float *P = worley_golden_points(), *ref = malloc(NBIG * sizeof *ref), *out = malloc(NBIG * sizeof *out);
    const int widest = strata_noise_worley_simd_level_(-1);
    int golden_ok = 1, paths_same = 1;
    for (int c = 0; c < n; c++) {
        /* level 0: the per-sample search of noise_worley.c */
        CHECK(strata_noise_worley_simd_level_(0) == 0);
        CHECK_OK(ctx, strata_noise_eval(ctx, &specs[c], P, NBIG, ref));
        strata_hasher h;
        strata_hash_init(&h, 0);
        strata_hash_update(&h, ref, NBIG * sizeof *ref);
        uint64_t got = strata_hash_final(&h);
        if (got != golden[c]) { golden_ok = 0; fprintf(stderr, "worley golden %d: 0x%016llx\n", c, (unsigned long long)got); }
        for (int l = 1; l <= widest; l++) {
            CHECK(strata_noise_worley_simd_level_(l) == l);
            CHECK_OK(ctx, strata_noise_eval(ctx, &specs[c], P, NBIG, out));
            if (memcmp(ref, out, NBIG * sizeof *out)) { paths_same = 0; fprintf(stderr, "worley spec %d: path %d differs\n", c, l); }
            /* an odd count from an odd start: partial batches, unaligned loads */
            CHECK_OK(ctx, strata_noise_eval(ctx, &specs[c], P + 3 * 5, 10007, out));
            if (memcmp(ref + 5, out, 10007 * sizeof *out)) { paths_same = 0; fprintf(stderr, "worley spec %d: path %d differs (tail)\n", c, l); }
        }
    }
    strata_noise_worley_simd_level_(3);
    CHECK(strata_noise_worley_simd_level_(-1) == widest);
    CHECK(golden_ok);
    CHECK(paths_same);
    printf("  worley golden: %d specs, vector paths 1..%d equal to the per-sample search\n", n, widest);
    free(P); free(ref); free(out);
}

static void test_worley_points(void) {
    int zero = 1, order = 1, zero_spec = 1;
    static const float jitters[] = {1, 0.5f, 0};
    for (int m = 0; m < 3; m++)
        for (int jt = 0; jt < 3; jt++)
            for (int cz = -3; cz <= 3; cz++)
                for (int cy = -3; cy <= 3; cy++)
                    for (int cx = -40; cx <= 40; cx += 3) {
                        float p[3];
                        uint64_t seed = (uint64_t)(cx * 7 + cz + 100);
                        strata_noise_worley_point(seed, jitters[jt], cx, cy, cz, p);
                        float f1 = strata_noise_worley(seed, jitters[jt], STRATA_WORLEY_F1, (strata_worley_metric)m, p[0], p[1], p[2]);
                        if (f1 != 0) { zero = 0; fprintf(stderr, "F1 = %g at the point of cell %d %d %d\n", f1, cx, cy, cz); }
                        /* through the spec too (frequency 1 and offset 0 keep the coordinates exact) */
                        strata_noise_spec s;
                        strata_noise_spec_default(&s);
                        s.type = STRATA_NOISE_WORLEY;
                        s.seed = seed;
                        s.jitter = jitters[jt];
                        s.metric = (strata_worley_metric)m;
                        if (strata_noise_eval1(&s, p[0], p[1], p[2]) != 0) zero_spec = 0;
                    }
    CHECK(zero);
    CHECK(zero_spec);
    /* F2 >= F1 everywhere, and F2 - F1 is their difference */
    for (int m = 0; m < 3; m++)
        for (int i = 0; i < 100000; i++) {
            float x = 80 * strata_rng_float(4, 1, (uint64_t)i) - 40, y = 80 * strata_rng_float(4, 2, (uint64_t)i) - 40,
                  z = 80 * strata_rng_float(4, 3, (uint64_t)i) - 40;
            float f1 = strata_noise_worley(2, 1, STRATA_WORLEY_F1, (strata_worley_metric)m, x, y, z);
            float f2 = strata_noise_worley(2, 1, STRATA_WORLEY_F2, (strata_worley_metric)m, x, y, z);
            float d = strata_noise_worley(2, 1, STRATA_WORLEY_F2_F1, (strata_worley_metric)m, x, y, z);
            if (!(f2 >= f1) || d != f2 - f1) order = 0;
        }
    CHECK(order);
    /* jitter 0: a regular lattice, F1 at a cell corner is the half diagonal */
    CHECK_NEAR(strata_noise_worley(1, 0, STRATA_WORLEY_F1, STRATA_METRIC_EUCLIDEAN, 3, 4, 5), sqrt(0.75), 1e-6);
    CHECK_NEAR(strata_noise_worley(1, 0, STRATA_WORLEY_F1, STRATA_METRIC_MANHATTAN, 3, 4, 5), 1.5, 1e-6);
    CHECK_NEAR(strata_noise_worley(1, 0, STRATA_WORLEY_F1, STRATA_METRIC_CHEBYSHEV, 3, 4, 5), 0.5, 1e-6);
}

static void test_axis_frequency(void) {
    strata_noise_spec s;
    strata_noise_spec_default(&s);
    s.frequency[0] = 0; s.frequency[1] = 1.7f; s.frequency[2] = 0;
    s.seed = 4;
    /* frequency 0 in X and Z: layers that vary in Y only */
    int layered = 1;
    for (int i = 0; i < 1000; i++) {
        float y = 0.013f * (float)i;
        float v = strata_noise_eval1(&s, 0, y, 0);
        if (strata_noise_eval1(&s, 37.5f, y, -12.25f) != v || strata_noise_eval1(&s, -3.0f, y, 99.0f) != v) layered = 0;
    }
    CHECK(layered);
    /* per-axis frequency is the noise of the scaled position, exactly */
    for (int t = 0; t < 4; t++) {
        strata_noise_spec a, b;
        strata_noise_spec_default(&a);
        a.type = (strata_noise_type)t;
        b = a;
        a.frequency[0] = 0.25f; a.frequency[1] = 3.0f; a.frequency[2] = 0.5f;
        int same = 1;
        for (int i = 0; i < 5000; i++) {
            float x = 0.37f * (float)i - 900, y = 0.011f * (float)i, z = 0.23f * (float)i;
            if (strata_noise_eval1(&a, x, y, z) != strata_noise_eval1(&b, x * 0.25f, y * 3.0f, z * 0.5f)) same = 0;
        }
        CHECK(same);
    }
    /* a higher frequency in Y: more sign changes along Y than along X over the same length */
    strata_noise_spec_default(&s);
    s.frequency[0] = 0.2f; s.frequency[1] = 2.0f; s.frequency[2] = 0.2f;
    int cx = 0, cy = 0;
    float px = strata_noise_eval1(&s, 0.1f, 0.3f, 0.2f), py = px;
    for (int i = 1; i < 4000; i++) {
        float t = 0.025f * (float)i;
        float vx = strata_noise_eval1(&s, 0.1f + t, 0.3f, 0.2f), vy = strata_noise_eval1(&s, 0.1f, 0.3f + t, 0.2f);
        cx += (vx > 0) != (px > 0);
        cy += (vy > 0) != (py > 0);
        px = vx; py = vy;
    }
    CHECK(cy > 5 * cx);
}

static void test_check(strata_context *ctx) {
    strata_noise_spec s;
    strata_noise_spec_default(&s);
    CHECK_OK(ctx, strata_noise_spec_check(ctx, &s));
    s.fractal = STRATA_FRACTAL_FBM;
    s.octaves = 40;
    CHECK(strata_noise_spec_check(ctx, &s) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "octaves"));
    strata_noise_spec_default(&s);
    s.jitter = 2;
    CHECK(strata_noise_spec_check(ctx, &s) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "jitter"));
    strata_noise_spec_default(&s);
    s.frequency[1] = NAN;
    CHECK(strata_noise_spec_check(ctx, &s) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "frequency y"));
    strata_noise_spec_default(&s);
    s.warp = &s; /* a loop */
    CHECK(strata_noise_spec_check(ctx, &s) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "nest"));
    float P[3] = {0, 0, 0}, out[1];
    CHECK(strata_noise_eval(ctx, &s, P, 1, out) == STRATA_ERR_INVALID);
    /* non-finite positions give the low end of the range, not garbage */
    strata_noise_spec_default(&s);
    s.type = STRATA_NOISE_WORLEY;
    CHECK(strata_noise_eval1(&s, NAN, 0, 0) == 0);
    CHECK(strata_noise_eval1(&s, 1e30f, 0, 0) == 0);
    s.type = STRATA_NOISE_SIMPLEX;
    CHECK(strata_noise_eval1(&s, INFINITY, 0, 0) == -1);
}

static void test_displace(strata_context *ctx) {
    strata_grid_opts go = {{40, 40}, {120, 120}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &g));
    if (!g) return;
    size_t n = g->npoints;
    const float *P = strata_geo_P(g);
    const float *N = strata_geo_find(g, STRATA_POINT, "N")->data->data;
    float *mask = malloc(n * sizeof *mask), *out = malloc(3 * n * sizeof *out), *out2 = malloc(3 * n * sizeof *out2);
    for (size_t i = 0; i < n; i++) mask[i] = P[3 * i] < 0 ? 0.0f : 1.0f;
    strata_noise_spec a, b;
    strata_noise_spec_default(&a);
    a.frequency[0] = a.frequency[1] = a.frequency[2] = 0.3f;
    strata_noise_spec_default(&b);
    b.type = STRATA_NOISE_WORLEY;
    b.feature = STRATA_WORLEY_F2_F1;
    /* a huge second layer: masked points must still not move at all */
    strata_displace_layer layers[2] = {{&a, 2.0f, 0, 0}, {&b, 1e6f, 1, 0.5f}};
    strata_displace_opts o = {layers, 1, mask, NULL};
    strata_displace_stats st;
    CHECK_OK(ctx, strata_displace(ctx, P, N, n, &o, out, &st));
    int kept = 1, moved = 1;
    float mn = INFINITY, mx = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        if (mask[i] == 0) {
            if (memcmp(out + 3 * i, P + 3 * i, 3 * sizeof(float))) kept = 0;
        } else {
            float v = strata_noise_eval1(&a, P[3 * i], P[3 * i + 1], P[3 * i + 2]);
            float d = 2.0f * v;
            if (out[3 * i] != P[3 * i] || out[3 * i + 2] != P[3 * i + 2] || out[3 * i + 1] != P[3 * i + 1] + d) moved = 0;
            if (d < mn) mn = d;
            if (d > mx) mx = d;
        }
    }
    CHECK(kept);
    CHECK(moved);
    CHECK(st.min <= mn && st.max >= mx && st.min <= 0 && st.max >= 0);
    o.nlayers = 2;
    CHECK_OK(ctx, strata_displace(ctx, P, N, n, &o, out, &st));
    kept = 1;
    for (size_t i = 0; i < n; i++)
        if (mask[i] == 0 && memcmp(out + 3 * i, P + 3 * i, 3 * sizeof(float))) kept = 0;
    CHECK(kept);
    /* 1 and 2 threads, and in place, agree bit for bit */
    strata_context_set_threads(ctx, 1);
    CHECK_OK(ctx, strata_displace(ctx, P, N, n, &o, out, NULL));
    strata_context_set_threads(ctx, 2);
    memcpy(out2, P, 3 * n * sizeof *out2);
    CHECK_OK(ctx, strata_displace(ctx, out2, N, n, &o, out2, NULL));
    CHECK(memcmp(out, out2, 3 * n * sizeof *out) == 0);
    strata_context_set_threads(ctx, 0);
    /* one direction (normalised) instead of N; a mask of 0.5 halves the move */
    float dir[3] = {0, 0, -4};
    for (size_t i = 0; i < n; i++) mask[i] = 0.5f;
    strata_displace_opts od = {layers, 1, mask, dir};
    CHECK_OK(ctx, strata_displace(ctx, P, NULL, n, &od, out, &st));
    int along = 1;
    for (size_t i = 0; i < n; i++) {
        float v = strata_noise_eval1(&a, P[3 * i], P[3 * i + 1], P[3 * i + 2]);
        float d = 2.0f * v * 0.5f;
        if (out[3 * i + 2] != P[3 * i + 2] + d * -1.0f || out[3 * i] != P[3 * i] || out[3 * i + 1] != P[3 * i + 1]) along = 0;
    }
    CHECK(along);
    /* bad input */
    mask[7] = NAN;
    CHECK(strata_displace(ctx, P, N, n, &od, out, NULL) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "mask value 8"));
    mask[7] = 1;
    layers[0].amplitude = NAN;
    CHECK(strata_displace(ctx, P, N, n, &od, out, NULL) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "amplitude"));
    layers[0].amplitude = 1e38f;
    layers[1].amplitude = 1e38f;
    od.nlayers = 2;
    CHECK(strata_displace(ctx, P, N, n, &od, out, NULL) == STRATA_ERR_INVALID);
    layers[0].amplitude = 1;
    od.nlayers = 1;
    float zero[3] = {0, 0, 0};
    od.direction = zero;
    CHECK(strata_displace(ctx, P, N, n, &od, out, NULL) == STRATA_ERR_INVALID);
    strata_displace_opts on = {layers, 1, NULL, NULL};
    CHECK(strata_displace(ctx, P, NULL, n, &on, out, NULL) == STRATA_ERR_INVALID);
    free(mask); free(out); free(out2);
    strata_geo_release(g);
}

/* Points where batched and scalar paths could part: random in a 60 m cube
 * (both signs), far from the origin (~1e5), on lattice corners, faces and
 * halves (where floor, the fade and the simplex ranking tie), signed zeros,
 * and a few the vector form hands to the scalar function (past 2^29, past
 * 2^30, infinite, NaN). */
static float *bulk_points(size_t n) {
    float *P = malloc(n * 3 * sizeof *P);
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            float u = 2 * strata_rng_float(33, (uint64_t)k, i) - 1;
            float v;
            switch (i % 6) {
            case 0: case 1: v = 30 * u; break;
            case 2: v = 1e5f * u; break;
            case 3: v = floorf(40 * u); break;                    /* lattice corners */
            case 4: v = floorf(40 * u) + 0.5f * (float)(k & 1); break; /* faces and halves */
            default: v = (float)(((int)(i / 6) % 5) - 2) / 3.0f; break; /* near the origin, simplex's skewed ties */
            }
            P[3 * i + k] = v;
        }
    P[0] = -0.0f; P[1] = 0.0f; P[2] = -0.0f;
    P[3] = 0.0f; P[4] = -0.0f; P[5] = -0.0f;
    P[3 * 10] = 6e8f; P[3 * 11 + 1] = -1.5e9f; P[3 * 12 + 2] = 3e9f;
    P[3 * 13] = INFINITY; P[3 * 14 + 1] = NAN; P[3 * 15 + 2] = -INFINITY;
    P[3 * 16] = -1e-30f; P[3 * 16 + 1] = 1e-30f;
    return P;
}

/* Every batched path equal bit for bit to the scalar one: the perlin and
 * simplex batches per vector path (and the scalar fallback, level 0) against
 * strata_noise_perlin / strata_noise_simplex; strata_noise_eval of every spec
 * (fractal and warp options included) against strata_noise_eval1 at every
 * point, per path and on 1 and 2 threads; strata_noise_fbm_bulk against
 * strata_noise_fbm. */
static void test_bulk_paths(strata_context *ctx) {
    const size_t n = 12007; /* odd: partial batches at the end */
    float *P = bulk_points(n);
    float *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *z = malloc(n * sizeof *z);
    float *ref = malloc(n * sizeof *ref), *out = malloc(n * sizeof *out), *out2 = malloc(n * sizeof *out2);
    /* noise-space coordinates as they are (no frequency): the lattice points stay exact */
    for (size_t i = 0; i < n; i++) { x[i] = P[3 * i]; y[i] = P[3 * i + 1]; z[i] = P[3 * i + 2]; }
    const int widest = strata_noise_worley_simd_level_(-1);
    int kernels_same = 1;
    for (int t = 0; t < 2; t++)
        for (uint64_t seed = 0; seed < 3; seed++) {
            for (size_t i = 0; i < n; i++)
                ref[i] = t ? strata_noise_simplex(seed * 977, x[i], y[i], z[i]) : strata_noise_perlin(seed * 977, x[i], y[i], z[i]);
            for (int l = 0; l <= widest; l++) {
                strata_noise_worley_simd_level_(l);
                /* from an odd start too: unaligned loads */
                for (size_t off = 0; off < 2; off++) {
                    if (t) strata_noise_simplex_soa_(seed * 977, x + off, y + off, z + off, n - off, out);
                    else strata_noise_perlin_soa_(seed * 977, x + off, y + off, z + off, n - off, out);
                    if (memcmp(ref + off, out, (n - off) * sizeof *out)) {
                        kernels_same = 0;
                        for (size_t i = 0; i < n - off; i++)
                            if (memcmp(ref + off + i, out + i, sizeof *out)) {
                                fprintf(stderr, "%s path %d: point %zu (%g, %g, %g): %a != %a\n", t ? "simplex" : "perlin", l,
                                        i + off, x[i + off], y[i + off], z[i + off], out[i], ref[i + off]);
                                break;
                            }
                    }
                }
            }
        }
    CHECK(kernels_same);

    /* every spec, and options the default set leaves out */
    named_spec *specs = malloc(80 * sizeof *specs);
    int ns = all_specs(specs);
    static strata_noise_spec warp2, inner;
    strata_noise_spec_default(&inner);
    inner.type = STRATA_NOISE_PERLIN;
    inner.frequency[0] = inner.frequency[1] = inner.frequency[2] = 0.05f;
    inner.fractal = STRATA_FRACTAL_FBM;
    inner.octaves = 2;
    strata_noise_spec_default(&warp2);
    warp2.type = STRATA_NOISE_WORLEY;
    warp2.frequency[0] = 0.2f; warp2.frequency[1] = 0.1f; warp2.frequency[2] = 0.3f;
    warp2.warp = &inner; /* nested */
    warp2.warp_amplitude[0] = warp2.warp_amplitude[2] = 2;
    for (int t = 0; t < 4; t++) {
        strata_noise_spec *s = &specs[ns].s;
        snprintf(specs[ns].name, sizeof specs[ns].name, "type %d: offset, lacunarity, gain, nested warp", t);
        ns++;
        strata_noise_spec_default(s);
        s->type = (strata_noise_type)t;
        s->veins_base = t == 3 ? STRATA_VEINS_GRADIENT : STRATA_VEINS_CELLULAR;
        s->frequency[0] = 0.31f; s->frequency[1] = 0; s->frequency[2] = 1.7f;
        s->offset[0] = -3.25f; s->offset[1] = 0.5f; s->offset[2] = 1e4f;
        s->fractal = t == 1 ? STRATA_FRACTAL_TURBULENCE : STRATA_FRACTAL_FBM;
        s->octaves = 6;
        s->lacunarity = 2.37f;
        s->gain = 0.61f;
        s->seed = 123456789ULL * (uint64_t)(t + 1);
        s->warp = &warp2;
        s->warp_amplitude[0] = 0.7f; s->warp_amplitude[1] = 0; s->warp_amplitude[2] = 3.5f; /* y: no warp sample */
    }
    /* the canyon's rock lumps: worley F1 fBm 3 octaves warped by simplex */
    static strata_noise_spec cw;
    strata_noise_spec_default(&cw);
    cw.type = STRATA_NOISE_SIMPLEX;
    cw.frequency[0] = cw.frequency[1] = cw.frequency[2] = 0.1f;
    cw.seed = 8;
    {
        strata_noise_spec *s = &specs[ns].s;
        snprintf(specs[ns].name, sizeof specs[ns].name, "canyon rock lumps");
        ns++;
        strata_noise_spec_default(s);
        s->type = STRATA_NOISE_WORLEY;
        s->frequency[0] = s->frequency[1] = s->frequency[2] = 0.25f;
        s->seed = 7;
        s->fractal = STRATA_FRACTAL_FBM;
        s->octaves = 3;
        s->warp = &cw;
        s->warp_amplitude[0] = s->warp_amplitude[1] = s->warp_amplitude[2] = 1.5f;
    }
    int specs_same = 1, threads_same = 1;
    for (int c = 0; c < ns; c++) {
        const strata_noise_spec *s = &specs[c].s;
        CHECK_OK(ctx, strata_noise_spec_check(ctx, s));
        for (size_t i = 0; i < n; i++) ref[i] = strata_noise_eval1(s, P[3 * i], P[3 * i + 1], P[3 * i + 2]);
        for (int l = 0; l <= widest; l++) {
            strata_noise_worley_simd_level_(l);
            strata_context_set_threads(ctx, 1);
            CHECK_OK(ctx, strata_noise_eval(ctx, s, P, n, out));
            if (memcmp(ref, out, n * sizeof *out)) {
                specs_same = 0;
                size_t i = 0;
                while (!memcmp(ref + i, out + i, sizeof *out)) i++;
                fprintf(stderr, "%s, path %d: point %zu (%g, %g, %g): %a != %a\n", specs[c].name, l, i, P[3 * i], P[3 * i + 1],
                        P[3 * i + 2], out[i], ref[i]);
            }
            strata_context_set_threads(ctx, 2);
            CHECK_OK(ctx, strata_noise_eval(ctx, s, P, n, out2));
            if (memcmp(out, out2, n * sizeof *out)) { threads_same = 0; fprintf(stderr, "%s: 1 and 2 threads differ\n", specs[c].name); }
        }
    }
    strata_context_set_threads(ctx, 0);
    CHECK(specs_same);
    CHECK(threads_same);

    /* the terrain's fBm (strata_noise_fbm_bulk), unguarded inputs included */
    int fbm_same = 1;
    for (int l = 0; l <= widest; l++) {
        strata_noise_worley_simd_level_(l);
        for (int oc = 0; oc <= 7; oc += 7) {
            strata_fbm_opts o = {oc, 2.1f, 0.45f, {0.012f, 0.3f, 0.012f}, 99};
            CHECK_OK(ctx, strata_noise_fbm_bulk(ctx, &o, P, n, out));
            for (size_t i = 0; i < n; i++) {
                float v = strata_noise_fbm(&o, P[3 * i], P[3 * i + 1], P[3 * i + 2]);
                if (memcmp(&v, out + i, sizeof v)) { fbm_same = 0; fprintf(stderr, "fbm_bulk path %d: point %zu\n", l, i); break; }
            }
        }
    }
    strata_noise_worley_simd_level_(3);
    CHECK(strata_noise_worley_simd_level_(-1) == widest);
    CHECK(fbm_same);
    printf("  bulk paths 0..%d: perlin, simplex, %d specs and fbm_bulk equal to the scalar functions on %zu points\n", widest,
           ns, n);
    free(specs); free(P); free(x); free(y); free(z); free(ref); free(out); free(out2);
}

/* displace with the canyon's layer stack (warped worley fBm, layered perlin,
 * inverted veins with an offset) equal bit for bit to the one-point-at-a-time
 * formula of displace.h, mask zeros and bad normals included, on 1 and 2 threads */
static void test_displace_layers(strata_context *ctx) {
    const size_t n = 30011;
    float *P = random_points(n, 41, 60), *N = random_points(n, 42, 1), *mask = malloc(n * sizeof *mask);
    float *ref = malloc(3 * n * sizeof *ref), *out = malloc(3 * n * sizeof *out), *out2 = malloc(3 * n * sizeof *out2);
    for (size_t i = 0; i < n; i++) mask[i] = i % 3 == 0 ? 0.0f : strata_rng_float(43, 0, i);
    N[3 * 5] = N[3 * 5 + 1] = N[3 * 5 + 2] = 0; /* no direction: stays */
    strata_noise_spec warp, lumps, bands, veins;
    strata_noise_spec_default(&warp);
    warp.type = STRATA_NOISE_SIMPLEX;
    warp.frequency[0] = warp.frequency[1] = warp.frequency[2] = 0.1f;
    warp.seed = 2;
    strata_noise_spec_default(&lumps);
    lumps.type = STRATA_NOISE_WORLEY;
    lumps.frequency[0] = lumps.frequency[1] = lumps.frequency[2] = 0.25f;
    lumps.seed = 1;
    lumps.fractal = STRATA_FRACTAL_FBM;
    lumps.octaves = 3;
    lumps.warp = &warp;
    lumps.warp_amplitude[0] = lumps.warp_amplitude[1] = lumps.warp_amplitude[2] = 1.5f;
    strata_noise_spec_default(&bands);
    bands.frequency[0] = 0.08f; bands.frequency[1] = 0.9f; bands.frequency[2] = 0.08f;
    bands.seed = 3;
    strata_noise_spec_default(&veins);
    veins.type = STRATA_NOISE_VEINS;
    veins.frequency[0] = veins.frequency[1] = veins.frequency[2] = 0.15f;
    veins.veins_width = 0.06f;
    veins.seed = 4;
    strata_displace_layer layers[3] = {{&lumps, 1.8f, 0, -0.9f}, {&bands, 0.54f, 0, 0}, {&veins, 0.72f, 1, 0}};
    strata_displace_opts o = {layers, 3, mask, NULL};
    float dmin = 0, dmax = 0;
    size_t moved = 0;
    for (size_t i = 0; i < n; i++) {
        const float *p = P + 3 * i, *nn = N + 3 * i;
        float len = sqrtf(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
        float d = 0;
        if (mask[i] != 0 && len > 0) {
            for (int l = 0; l < 3; l++) {
                float v = strata_noise_eval1(layers[l].noise, p[0], p[1], p[2]);
                d += layers[l].amplitude * (layers[l].invert ? -v : v) + layers[l].offset;
            }
            d *= mask[i];
            for (int k = 0; k < 3; k++) ref[3 * i + k] = p[k] + d * (nn[k] / len);
            moved += ref[3 * i] != p[0] || ref[3 * i + 1] != p[1] || ref[3 * i + 2] != p[2];
        } else {
            memcpy(ref + 3 * i, p, 3 * sizeof *p);
        }
        if (i == 0 || d < dmin) dmin = d;
        if (i == 0 || d > dmax) dmax = d;
    }
    strata_displace_stats st;
    strata_context_set_threads(ctx, 1);
    CHECK_OK(ctx, strata_displace(ctx, P, N, n, &o, out, &st));
    CHECK(memcmp(ref, out, 3 * n * sizeof *out) == 0);
    CHECK(st.min == dmin && st.max == dmax && st.moved == moved);
    strata_context_set_threads(ctx, 2);
    memcpy(out2, P, 3 * n * sizeof *out2);
    CHECK_OK(ctx, strata_displace(ctx, out2, N, n, &o, out2, &st)); /* in place */
    CHECK(memcmp(ref, out2, 3 * n * sizeof *out2) == 0);
    CHECK(st.min == dmin && st.max == dmax && st.moved == moved);
    strata_context_set_threads(ctx, 0);
    free(P); free(N); free(mask); free(ref); free(out); free(out2);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_golden();
    test_worley_points();
    test_worley_golden(ctx);
    test_axis_frequency();
    test_check(ctx);
    test_determinism(ctx);
    test_displace(ctx);
    test_bulk_paths(ctx);
    test_displace_layers(ctx);
    test_ranges(ctx);
    strata_context_release(ctx);
    return test_finish();
}
