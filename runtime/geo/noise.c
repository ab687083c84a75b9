/* Gradient noise and fBm.
 * Perlin's improved noise (K. Perlin, "Improving Noise", SIGGRAPH 2002): quintic
 * fade 6t^5-15t^4+10t^3 and the 12 cube-edge gradients. Instead of a 256-entry
 * permutation table, the gradient of a lattice corner is chosen by hashing its
 * integer coordinates with the seed, so the noise has no 256-cell period and is a
 * pure function of world position and seed (tiles agree on their halo).
 * Bulk evaluation (strata_noise_eval, strata_noise_fbm_bulk) runs the batched
 * copy of strata_noise_perlin in noise_bulk.c, which gives the same bits: any
 * change to the hash, the fade or the gradients here must be made there too
 * (tests/c/test_noise.c compares them on every vector path). */
#define STRATA_NOISE_INTERNAL
#include "geo/noise.h"
#include <math.h>

/* corner_hash and grad are shared with the other noise files (noise.h,
 * STRATA_NOISE_INTERNAL); the canyon terrain depends on them bit for bit. */
#define corner_hash strata_noise_corner_hash
#define grad strata_noise_grad12

static inline float fade(float t) { return t * t * t * (t * (t * 6 - 15) + 10); }
static inline float lerp(float t, float a, float b) { return a + t * (b - a); }

float strata_noise_perlin(uint64_t seed, float x, float y, float z) {
    float fx = floorf(x), fy = floorf(y), fz = floorf(z);
    int32_t X = (int32_t)fx, Y = (int32_t)fy, Z = (int32_t)fz;
    x -= fx; y -= fy; z -= fz;
    float u = fade(x), v = fade(y), w = fade(z);
    float n000 = grad(corner_hash(seed, X, Y, Z), x, y, z);
    float n100 = grad(corner_hash(seed, X + 1, Y, Z), x - 1, y, z);
    float n010 = grad(corner_hash(seed, X, Y + 1, Z), x, y - 1, z);
    float n110 = grad(corner_hash(seed, X + 1, Y + 1, Z), x - 1, y - 1, z);
    float n001 = grad(corner_hash(seed, X, Y, Z + 1), x, y, z - 1);
    float n101 = grad(corner_hash(seed, X + 1, Y, Z + 1), x - 1, y, z - 1);
    float n011 = grad(corner_hash(seed, X, Y + 1, Z + 1), x, y - 1, z - 1);
    float n111 = grad(corner_hash(seed, X + 1, Y + 1, Z + 1), x - 1, y - 1, z - 1);
    float r = lerp(w, lerp(v, lerp(u, n000, n100), lerp(u, n010, n110)),
                   lerp(v, lerp(u, n001, n101), lerp(u, n011, n111)));
    /* The improved noise peaks a little above 1 in rare corners; clamp so the
     * documented range [-1, 1] holds exactly. */
    return r > 1 ? 1 : (r < -1 ? -1 : r);
}

float strata_noise_fbm(const strata_fbm_opts *o, float x, float y, float z) {
    int oct = o->octaves > 0 ? (o->octaves > 16 ? 16 : o->octaves) : 5;
    float lac = o->lacunarity > 0 ? o->lacunarity : 2.0f, gain = o->gain > 0 ? o->gain : 0.5f;
    float fx = o->frequency[0], fy = o->frequency[1], fz = o->frequency[2];
    float amp = 1, sum = 0, norm = 0;
    for (int i = 0; i < oct; i++) {
        /* each octave has its own seed so octaves do not line up at the origin */
        sum += amp * strata_noise_perlin(strata_noise_octave_seed(o->seed, i), x * fx, y * fy, z * fz);
        norm += amp;
        amp *= gain;
        fx *= lac; fy *= lac; fz *= lac;
    }
    return sum / norm;
}

typedef struct fbm_job { const strata_fbm_opts *o; const float *P; float *out; } fbm_job;

/* strata_noise_fbm over blocks of points, octave by octave, so each octave is
 * one batched perlin call (noise_bulk.c); per point the same operations in
 * the same order, so the same bits. */
#define FBM_BLOCK 256
static strata_status fbm_range(void *user, size_t b, size_t e) {
    fbm_job *j = user;
    const strata_fbm_opts *o = j->o;
    int oct = o->octaves > 0 ? (o->octaves > 16 ? 16 : o->octaves) : 5;
    float lac = o->lacunarity > 0 ? o->lacunarity : 2.0f, gain = o->gain > 0 ? o->gain : 0.5f;
    float qx[FBM_BLOCK], qy[FBM_BLOCK], qz[FBM_BLOCK], v[FBM_BLOCK], sum[FBM_BLOCK];
    for (size_t i0 = b; i0 < e; i0 += FBM_BLOCK) {
        const size_t n = e - i0 < FBM_BLOCK ? e - i0 : FBM_BLOCK;
        const float *P = j->P + 3 * i0;
        float fx = o->frequency[0], fy = o->frequency[1], fz = o->frequency[2];
        float amp = 1, norm = 0;
        for (size_t i = 0; i < n; i++) sum[i] = 0;
        for (int k = 0; k < oct; k++) {
            for (size_t i = 0; i < n; i++) {
                qx[i] = P[3 * i] * fx;
                qy[i] = P[3 * i + 1] * fy;
                qz[i] = P[3 * i + 2] * fz;
            }
            strata_noise_perlin_soa_(strata_noise_octave_seed(o->seed, k), qx, qy, qz, n, v);
            for (size_t i = 0; i < n; i++) sum[i] += amp * v[i];
            norm += amp;
            amp *= gain;
            fx *= lac; fy *= lac; fz *= lac;
        }
        for (size_t i = 0; i < n; i++) j->out[i0 + i] = sum[i] / norm;
    }
    return STRATA_OK;
}

strata_status strata_noise_fbm_bulk(strata_context *ctx, const strata_fbm_opts *o, const float *P, size_t n,
                                    float *out) {
    fbm_job j = {o, P, out};
    return strata_parallel_for(ctx, n, 4096, fbm_range, &j);
}
