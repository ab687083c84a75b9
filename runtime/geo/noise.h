/*
 * strata noise: 3D seedable noise evaluated in bulk over point arrays.
 *
 *   noise.c          gradient noise (Perlin) and the original fBm helpers
 *   noise_simplex.c  3D simplex noise
 *   noise_worley.c   cellular (Worley) noise and cellular veins
 *   noise_spec.c     the spec (type, frequency, fractal, warp), range, bulk eval
 *                    (blocks of points, octave by octave)
 *   noise_bulk.c     perlin and simplex in vector batches (SSE2 / AVX2 / AVX-512)
 *   noise_worley_simd.c  worley in vector batches
 *
 * Every noise is a pure function of (seed, world position): lattice / cell
 * coordinates are hashed with the seed (no permutation tables, so no period and
 * no global state), so tiles agree on their halo and the result does not depend
 * on the thread count. Output ranges are documented below and in docs/noise.md;
 * values are clamped where float rounding could step outside them.
 */
#ifndef STRATA_NOISE_H
#define STRATA_NOISE_H

#include "core/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Improved gradient noise (Perlin, "Improving Noise", SIGGRAPH 2002); the
 * gradient of a lattice corner is picked by hashing the corner with the seed.
 * Output in [-1, 1]; 0 at lattice points. */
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

/* 3D simplex noise (Perlin 2001; the skewed-lattice formulation of S. Gustavson,
 * "Simplex noise demystified", 2005), kernel radius^2 0.5 so it is continuous.
 * Output in [-1, 1]; 0 at lattice points. */
float strata_noise_simplex(uint64_t seed, float x, float y, float z);

/* ---- cellular noise (S. Worley, "A Cellular Texture Basis Function", SIGGRAPH 1996) ---- */
typedef enum strata_worley_feature {
    STRATA_WORLEY_F1 = 0,    /* distance to the nearest feature point */
    STRATA_WORLEY_F2 = 1,    /* distance to the second nearest */
    STRATA_WORLEY_F2_F1 = 2  /* F2 - F1: 0 on the cell borders, the classic crack pattern */
} strata_worley_feature;

typedef enum strata_worley_metric {
    STRATA_METRIC_EUCLIDEAN = 0,
    STRATA_METRIC_MANHATTAN = 1,  /* |dx| + |dy| + |dz|: diamond cells */
    STRATA_METRIC_CHEBYSHEV = 2   /* max(|dx|, |dy|, |dz|): boxy cells */
} strata_worley_metric;

/* One feature point per unit cell of noise space, at cell + 0.5 + jitter * (u - 0.5)
 * with u in [0, 1)^3 from a hash of (seed, cell) (11, 11, 10 bits). Distances are in cell units and
 * the nearest two points are searched in the 3x3x3 block around the sample.
 * Ranges (any jitter in 0..1; the bounds come from the sample's own cell and
 * the neighbour cell across the nearer face, both always searched):
 *   F1:              euclidean [0, sqrt 3], manhattan [0, 3],   chebyshev [0, 1]
 *   F2 and F2 - F1:  euclidean [0, sqrt 4.25], manhattan [0, 3.5], chebyshev [0, 1.5]
 * Typical values are much smaller (F1 mostly below 1): see docs/noise.md. */
float strata_noise_worley(uint64_t seed, float jitter, strata_worley_feature feature,
                          strata_worley_metric metric, float x, float y, float z);
/* The feature point of cell (cx, cy, cz) in noise space (where the cell spans
 * [c, c + 1) per axis), as used by strata_noise_worley with the same seed and
 * jitter: F1 there is exactly 0. */
void strata_noise_worley_point(uint64_t seed, float jitter, int32_t cx, int32_t cy, int32_t cz, float out[3]);
/* Upper bound of strata_noise_worley for a feature and metric (the table above). */
float strata_noise_worley_max(strata_worley_feature feature, strata_worley_metric metric);

/* ---- veins: ridged noise for cracks. 1 on the crack line, falling smoothly
 * (smoothstep) to 0 at `width` from it, 0 beyond. Output in [0, 1]. ---- */
typedef enum strata_veins_base {
    STRATA_VEINS_CELLULAR = 0, /* cracks along Worley cell borders: d = F2 - F1 (cell units) */
    STRATA_VEINS_GRADIENT = 1  /* cracks along the zero set of Perlin noise: d = |perlin| */
} strata_veins_base;
float strata_noise_veins(uint64_t seed, strata_veins_base base, float width, float jitter,
                         strata_worley_metric metric, float x, float y, float z);

/* ---- the noise spec: one struct drives every noise, fractal and warp ---- */
typedef enum strata_noise_type {
    STRATA_NOISE_PERLIN = 0,
    STRATA_NOISE_SIMPLEX = 1,
    STRATA_NOISE_WORLEY = 2,
    STRATA_NOISE_VEINS = 3
} strata_noise_type;

typedef enum strata_fractal_mode {
    STRATA_FRACTAL_NONE = 0,
    STRATA_FRACTAL_FBM = 1,        /* sum of octaves amp_i * n_i / sum amp_i: range of the base noise */
    STRATA_FRACTAL_TURBULENCE = 2  /* octaves folded about the middle of the base range,
                                    * |n - mid| / half (|n| for perlin / simplex, Perlin 1985): [0, 1] */
} strata_fractal_mode;

#define STRATA_NOISE_MAX_OCTAVES 16
#define STRATA_NOISE_MAX_WARP_DEPTH 4

typedef struct strata_noise_spec {
    strata_noise_type type;
    float frequency[3];  /* cells (cycles) per metre per axis, > 0; e.g. {0.2, 0.6, 0.2} for layers in Y */
    float offset[3];     /* noise-space shift: q = P * frequency + offset */
    uint64_t seed;
    /* worley (and cellular veins) */
    strata_worley_feature feature;
    strata_worley_metric metric;
    float jitter;        /* 0..1: 0 = a regular grid of points, 1 = anywhere in the cell */
    /* veins */
    strata_veins_base veins_base;
    float veins_width;   /* (0, 1]: half width of a crack, in the base's units (cells or perlin value) */
    /* fractal */
    strata_fractal_mode fractal;
    int octaves;         /* 1..16 (used when fractal != NONE) */
    float lacunarity;    /* > 0: frequency factor from one octave to the next */
    float gain;          /* > 0: amplitude factor from one octave to the next */
    /* domain perturbation: P' = P + warp_amplitude * w(P), w's three components
     * being the warp noise (seeds seed, seed + 1, seed + 2 of the warp spec)
     * remapped from its range to [-1, 1]. So P moves by at most warp_amplitude
     * metres per axis. NULL = none. Nesting up to STRATA_NOISE_MAX_WARP_DEPTH. */
    const struct strata_noise_spec *warp;
    float warp_amplitude[3]; /* metres per axis, >= 0 */
} strata_noise_spec;

/* Defaults: perlin, frequency 1, offset 0, seed 0, F1 euclidean jitter 1,
 * cellular veins width 0.1, no fractal (octaves 5, lacunarity 2, gain 0.5 when
 * one is set), no warp. */
void strata_noise_spec_default(strata_noise_spec *s);
/* Validates every field (and the warp chain); STRATA_ERR_INVALID naming the field. */
strata_status strata_noise_spec_check(strata_context *ctx, const strata_noise_spec *s);
/* The documented output range of the spec (base range, then fractal; warp keeps it). */
void strata_noise_range(const strata_noise_spec *s, float *lo, float *hi);
/* One point (the spec must pass strata_noise_spec_check). Non-finite or huge
 * (|q| > 2^30) noise-space coordinates give the low end of the range. */
float strata_noise_eval1(const strata_noise_spec *s, float x, float y, float z);
/* Bulk: out[i] = eval1(P[3i..3i+2]) for n points, checked first, parallel over
 * fixed chunks: the same output for any thread count, equal to eval1 bit for bit. */
strata_status strata_noise_eval(strata_context *ctx, const strata_noise_spec *s, const float *P,
                                size_t n, float *out);

#ifdef STRATA_NOISE_INTERNAL
/* Shared by runtime/geo/noise*.c only. */

/* The lattice hash of noise.c: a murmur3-style finaliser over the coordinates
 * mixed into the seed. Perlin's output depends on it bit for bit: keep it. */
static inline uint32_t strata_noise_corner_hash(uint64_t seed, int32_t x, int32_t y, int32_t z) {
    uint64_t h = seed ^ 0x9E3779B97F4A7C15ULL;
    h ^= (uint64_t)(uint32_t)x * 0xFF51AFD7ED558CCDULL;
    h = (h ^ (h >> 29)) * 0xC4CEB9FE1A85EC53ULL;
    h ^= (uint64_t)(uint32_t)y * 0x9E3779B185EBCA87ULL;
    h = (h ^ (h >> 32)) * 0xFF51AFD7ED558CCDULL;
    h ^= (uint64_t)(uint32_t)z * 0xC2B2AE3D27D4EB4FULL;
    h = (h ^ (h >> 29)) * 0xC4CEB9FE1A85EC53ULL;
    return (uint32_t)(h >> 32);
}

/* Dot product of one of the 12 cube-edge gradients (Perlin 2002) with (x, y, z). */
static inline float strata_noise_grad12(uint32_t h, float x, float y, float z) {
    switch (h % 12u) {
    case 0: return x + y;
    case 1: return -x + y;
    case 2: return x - y;
    case 3: return -x - y;
    case 4: return x + z;
    case 5: return -x + z;
    case 6: return x - z;
    case 7: return -x - z;
    case 8: return y + z;
    case 9: return -y + z;
    case 10: return y - z;
    default: return -y - z;
    }
}

static inline float strata_noise_clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* noise_worley.c: out[i] for i in [b, e) of a worley spec with no fractal and no warp */
void strata_noise_worley_bulk_(const strata_noise_spec *s, const float *P, size_t b, size_t e, float *out);
/* noise_worley.c: the same for a cellular veins spec with no fractal and no warp */
void strata_noise_veins_bulk_(const strata_noise_spec *s, const float *P, size_t b, size_t e, float *out);

/* noise_worley_simd.c: batched worley / cellular veins, bit-identical to the
 * per-sample search of noise_worley.c (which fills these fields) */
typedef struct strata_worley_batch_ {
    uint32_t seed;                 /* the mixed worley seed */
    float c0, ku, kw;              /* feature point = cell + c0 + hash bits * (ku, ku, kw) */
    float freq[3], offset[3];      /* q = P * freq + offset */
    strata_worley_feature feature;
    strata_worley_metric metric;
    float hi;                      /* upper clamp (strata_noise_worley_max of the feature, F2 - F1 for veins) */
    float width;                   /* > 0: veins, out = ridge(F2 - F1, width); 0: worley */
} strata_worley_batch_;
/* out[i] for i in [b, e); returns 0 (and writes nothing) when no vector path is in use */
int strata_noise_worley_batch_(const strata_worley_batch_ *a, const float *P, size_t b, size_t e, float *out);
/* The vector path in use: 0 none (per-sample search), 1 SSE2, 2 AVX2, 3 AVX-512F, the
 * widest the CPU has up to the cap; cap >= 0 sets the cap (tests compare the paths),
 * -1 only queries. The cap applies to noise_bulk.c's perlin and simplex batches too
 * (0: the scalar functions). Not thread-safe: set it while no evaluation runs. */
int strata_noise_worley_simd_level_(int cap);

/* noise_bulk.c: out[i] = strata_noise_perlin (strata_noise_simplex)(seed, x[i], y[i], z[i])
 * for i < n, bit for bit, in vector batches (the worley path level and cap
 * below apply; AVX-512 needs DQ too), noise-space coordinates in arrays. */
void strata_noise_perlin_soa_(uint64_t seed, const float *x, const float *y, const float *z, size_t n, float *out);
void strata_noise_simplex_soa_(uint64_t seed, const float *x, const float *y, const float *z, size_t n, float *out);

/* noise_worley.c: a worley or cellular veins spec's base noise (no fractal,
 * no warp) with the given seed and frequency (an fBm octave's): out[i] for
 * the n points P[3i..3i+2], batched where a vector path is in use. */
void strata_noise_cellular_block_(const strata_noise_spec *s, uint64_t seed, const float freq[3], const float *P, size_t n,
                                  float *out);

/* noise_spec.c: strata_noise_eval without the check and on the calling thread
 * (the spec must pass strata_noise_spec_check): evaluates blocks of points
 * octave by octave and warp component by warp component, equal to
 * strata_noise_eval1 bit for bit. displace.c evaluates its layers with it. */
void strata_noise_eval_serial_(const strata_noise_spec *s, const float *P, size_t n, float *out);

/* 1 at d = 0, smoothstep down to 0 at d = width (Perlin & Hoffert's
 * "Hypertexture" ridges, Musgrave's ridged multifractal use 1 - |n| the same
 * way; the smoothstep keeps the crack's shoulders free of a crease). */
static inline float strata_noise_ridge_(float d, float width) {
    float t = d / width;
    if (!(t < 1)) return 0;
    float s = 1 - t;
    return strata_noise_clampf(s * s * (3 - 2 * s), 0, 1);
}

/* Seed of octave i (the constant noise.c's fBm has always used). */
static inline uint64_t strata_noise_octave_seed(uint64_t seed, int i) {
    return seed + (uint64_t)i * 0x632BE59BD9B4E019ULL;
}
#endif

#ifdef __cplusplus
}
#endif
#endif
