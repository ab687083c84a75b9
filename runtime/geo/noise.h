/*
 * strata noise: 3D seedable noise evaluated in bulk. This file starts with
 * gradient noise and fBm; Worley, simplex, veins, turbulence and domain warping
 * follow in runtime/geo/noise_*.c.
 */
#ifndef STRATA_NOISE_H
#define STRATA_NOISE_H

#include "core/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Improved gradient noise (Perlin, "Improving Noise", SIGGRAPH 2002) with a
 * permutation derived from seed by the counter RNG. Output in [-1, 1]. */
float strata_noise_perlin(uint64_t seed, float x, float y, float z);

typedef struct strata_fbm_opts {
    int octaves;        /* 1..16; 0 = 5 */
    float lacunarity;   /* 0 = 2 */
    float gain;         /* 0 = 0.5 */
    float frequency[3]; /* per axis, cycles per metre */
    uint64_t seed;
} strata_fbm_opts;
/* Fractal sum of perlin octaves, normalised so the output is in [-1, 1]. */
float strata_noise_fbm(const strata_fbm_opts *o, float x, float y, float z);
/* Bulk: out[i] = fbm(P[3i..3i+2]) over n points, parallel, deterministic. */
strata_status strata_noise_fbm_bulk(strata_context *ctx, const strata_fbm_opts *o, const float *P,
                                    size_t n, float *out);

#ifdef __cplusplus
}
#endif
#endif
