/* The noise spec: one description (type, per-axis frequency, offset, seed,
 * cellular options, fractal sum, domain warp) evaluated at one point or in
 * bulk. Everything here is a pure function of the spec and the position.
 *
 * Fractal sums follow F. K. Musgrave's formulation (Ebert et al., "Texturing and
 * Modeling: A Procedural Approach", ch. "Procedural fractal terrains"): octave i
 * has frequency frequency * lacunarity^i and weight gain^i; fBm divides by the
 * sum of the weights so it keeps the base noise's range, and turbulence
 * (Perlin, "An Image Synthesizer", SIGGRAPH 1985) sums |noise| instead.
 * Domain warping (distortion of the input by another noise) is Perlin's and
 * Musgrave's "perturbed" noise; the three warp components come from the warp
 * spec with seeds seed, seed + 1 and seed + 2. */
#define STRATA_NOISE_INTERNAL
#include "geo/noise.h"
#include <math.h>
#include <string.h>

void strata_noise_spec_default(strata_noise_spec *s) {
    memset(s, 0, sizeof *s);
    s->type = STRATA_NOISE_PERLIN;
    s->frequency[0] = s->frequency[1] = s->frequency[2] = 1;
    s->feature = STRATA_WORLEY_F1;
    s->metric = STRATA_METRIC_EUCLIDEAN;
    s->jitter = 1;
    s->veins_base = STRATA_VEINS_CELLULAR;
    s->veins_width = 0.1f;
    s->fractal = STRATA_FRACTAL_NONE;
    s->octaves = 5;
    s->lacunarity = 2;
    s->gain = 0.5f;
}

static const char *const AXIS[3] = {"x", "y", "z"};

static strata_status check_one(strata_context *ctx, const strata_noise_spec *s, int depth) {
    if ((unsigned)s->type > STRATA_NOISE_VEINS) return strata_fail(ctx, STRATA_ERR_INVALID, "noise: unknown type %d", (int)s->type);
    for (int k = 0; k < 3; k++) {
        /* 0 is allowed: the noise is then constant along that axis (layers in Y) */
        if (!(s->frequency[k] >= 0) || !isfinite(s->frequency[k]))
            return strata_fail(ctx, STRATA_ERR_INVALID, "noise: frequency %s must be finite and >= 0 (got %g)", AXIS[k],
                               (double)s->frequency[k]);
        if (!isfinite(s->offset[k]))
            return strata_fail(ctx, STRATA_ERR_INVALID, "noise: offset %s must be finite (got %g)", AXIS[k], (double)s->offset[k]);
    }
    if ((unsigned)s->feature > STRATA_WORLEY_F2_F1)
        return strata_fail(ctx, STRATA_ERR_INVALID, "noise: unknown worley feature %d", (int)s->feature);
    if ((unsigned)s->metric > STRATA_METRIC_CHEBYSHEV)
        return strata_fail(ctx, STRATA_ERR_INVALID, "noise: unknown worley metric %d", (int)s->metric);
    if (!(s->jitter >= 0 && s->jitter <= 1))
        return strata_fail(ctx, STRATA_ERR_INVALID, "noise: jitter must be 0 to 1 (got %g)", (double)s->jitter);
    if ((unsigned)s->veins_base > STRATA_VEINS_GRADIENT)
        return strata_fail(ctx, STRATA_ERR_INVALID, "noise: unknown veins base %d", (int)s->veins_base);
    if (!(s->veins_width > 0 && s->veins_width <= 1))
        return strata_fail(ctx, STRATA_ERR_INVALID, "noise: width must be > 0 and <= 1 (got %g)", (double)s->veins_width);
    if ((unsigned)s->fractal > STRATA_FRACTAL_TURBULENCE)
        return strata_fail(ctx, STRATA_ERR_INVALID, "noise: unknown fractal mode %d", (int)s->fractal);
    if (s->fractal != STRATA_FRACTAL_NONE) {
        if (s->octaves < 1 || s->octaves > STRATA_NOISE_MAX_OCTAVES)
            return strata_fail(ctx, STRATA_ERR_INVALID, "noise: octaves must be 1 to %d (got %d)", STRATA_NOISE_MAX_OCTAVES, s->octaves);
        if (!(s->lacunarity > 0 && s->lacunarity <= 16))
            return strata_fail(ctx, STRATA_ERR_INVALID, "noise: lacunarity must be > 0 and <= 16 (got %g)", (double)s->lacunarity);
        if (!(s->gain > 0 && s->gain <= 16))
            return strata_fail(ctx, STRATA_ERR_INVALID, "noise: gain must be > 0 and <= 16 (got %g)", (double)s->gain);
    }
    if (s->warp) {
        if (depth >= STRATA_NOISE_MAX_WARP_DEPTH)
            return strata_fail(ctx, STRATA_ERR_INVALID, "noise: warps nest more than %d deep (or form a loop)", STRATA_NOISE_MAX_WARP_DEPTH);
        for (int k = 0; k < 3; k++)
            if (!(s->warp_amplitude[k] >= 0) || !isfinite(s->warp_amplitude[k]))
                return strata_fail(ctx, STRATA_ERR_INVALID, "noise: warp amplitude %s must be finite and >= 0 (got %g)", AXIS[k],
                                   (double)s->warp_amplitude[k]);
        return check_one(ctx, s->warp, depth + 1);
    }
    return STRATA_OK;
}

strata_status strata_noise_spec_check(strata_context *ctx, const strata_noise_spec *s) {
    if (!s) return strata_fail(ctx, STRATA_ERR_INVALID, "noise: no spec");
    return check_one(ctx, s, 0);
}

static void base_range(const strata_noise_spec *s, float *lo, float *hi) {
    switch (s->type) {
    case STRATA_NOISE_WORLEY: *lo = 0; *hi = strata_noise_worley_max(s->feature, s->metric); break;
    case STRATA_NOISE_VEINS: *lo = 0; *hi = 1; break;
    default: *lo = -1; *hi = 1; break;
    }
}

void strata_noise_range(const strata_noise_spec *s, float *lo, float *hi) {
    base_range(s, lo, hi);
    if (s->fractal == STRATA_FRACTAL_TURBULENCE) { *lo = 0; *hi = 1; }
}

/* noise-space coordinates past 2^30 (or NaN) would overflow the int cell
 * coordinates; the noise has no detail left there anyway (float spacing >= 64) */
#define QMAX 1073741824.0f

static inline float base_eval(const strata_noise_spec *s, uint64_t seed, float lo, float x, float y, float z) {
    if (!(fabsf(x) <= QMAX && fabsf(y) <= QMAX && fabsf(z) <= QMAX)) return lo;
    switch (s->type) {
    case STRATA_NOISE_SIMPLEX: return strata_noise_simplex(seed, x, y, z);
    case STRATA_NOISE_WORLEY: return strata_noise_worley(seed, s->jitter, s->feature, s->metric, x, y, z);
    case STRATA_NOISE_VEINS: return strata_noise_veins(seed, s->veins_base, s->veins_width, s->jitter, s->metric, x, y, z);
    default: return strata_noise_perlin(seed, x, y, z);
    }
}

static float eval_seeded(const strata_noise_spec *s, uint64_t seed, float x, float y, float z) {
    if (s->warp) {
        const strata_noise_spec *w = s->warp;
        float wlo, whi;
        strata_noise_range(w, &wlo, &whi);
        float mid = 0.5f * (wlo + whi), inv = 2 / (whi - wlo);
        float d[3];
        for (int k = 0; k < 3; k++) {
            /* an axis with no amplitude needs no sample (and moves by exactly 0) */
            if (s->warp_amplitude[k] == 0) { d[k] = 0; continue; }
            float v = (eval_seeded(w, w->seed + (uint64_t)k, x, y, z) - mid) * inv;
            d[k] = s->warp_amplitude[k] * strata_noise_clampf(v, -1, 1);
        }
        x += d[0]; y += d[1]; z += d[2];
    }
    float lo, hi;
    base_range(s, &lo, &hi);
    float fx = s->frequency[0], fy = s->frequency[1], fz = s->frequency[2];
    const float ox = s->offset[0], oy = s->offset[1], oz = s->offset[2];
    if (s->fractal == STRATA_FRACTAL_NONE) return base_eval(s, seed, lo, x * fx + ox, y * fy + oy, z * fz + oz);
    int turb = s->fractal == STRATA_FRACTAL_TURBULENCE;
    float mid = 0.5f * (lo + hi), inv_half = 2 / (hi - lo);
    /* the same accumulation order as strata_noise_fbm, so a perlin fBm spec with
     * offset 0 equals it */
    float amp = 1, sum = 0, norm = 0;
    for (int i = 0; i < s->octaves; i++) {
        float n = base_eval(s, strata_noise_octave_seed(seed, i), lo, x * fx + ox, y * fy + oy, z * fz + oz);
        if (turb) n = fabsf(n - mid) * inv_half;
        sum += amp * n;
        norm += amp;
        amp *= s->gain;
        fx *= s->lacunarity; fy *= s->lacunarity; fz *= s->lacunarity;
    }
    float v = sum / norm;
    return turb ? strata_noise_clampf(v, 0, 1) : strata_noise_clampf(v, lo, hi);
}

float strata_noise_eval1(const strata_noise_spec *s, float x, float y, float z) { return eval_seeded(s, s->seed, x, y, z); }

/* ---- blocks: the same arithmetic as eval_seeded, a block of points at a time ----
 * Each octave (and each warp component) is evaluated over the whole block
 * before the next, so the base noises run in their vector batches
 * (noise_bulk.c, noise_worley_simd.c); per point the operations and their
 * order are eval_seeded's, so the bits are the same. */
#define BLOCK 256

/* base_eval over a block: q = P * freq + offset, lo where q is out of range */
static void base_block(const strata_noise_spec *s, uint64_t seed, float lo, const float freq[3], const float *P, size_t n,
                       float *out) {
    if (s->type == STRATA_NOISE_WORLEY || (s->type == STRATA_NOISE_VEINS && s->veins_base == STRATA_VEINS_CELLULAR)) {
        strata_noise_cellular_block_(s, seed, freq, P, n, out); /* its own q and range test (lo is 0) */
        return;
    }
    float qx[BLOCK], qy[BLOCK], qz[BLOCK];
    const float fx = freq[0], fy = freq[1], fz = freq[2], ox = s->offset[0], oy = s->offset[1], oz = s->offset[2];
    for (size_t i = 0; i < n; i++) {
        qx[i] = P[3 * i] * fx + ox;
        qy[i] = P[3 * i + 1] * fy + oy;
        qz[i] = P[3 * i + 2] * fz + oz;
    }
    if (s->type == STRATA_NOISE_SIMPLEX) strata_noise_simplex_soa_(seed, qx, qy, qz, n, out);
    else strata_noise_perlin_soa_(seed, qx, qy, qz, n, out);
    if (s->type == STRATA_NOISE_VEINS) /* gradient veins: ridge(|perlin|) */
        for (size_t i = 0; i < n; i++) out[i] = strata_noise_ridge_(fabsf(out[i]), s->veins_width);
    for (size_t i = 0; i < n; i++)
        if (!(fabsf(qx[i]) <= QMAX && fabsf(qy[i]) <= QMAX && fabsf(qz[i]) <= QMAX)) out[i] = lo;
}

/* out[i] = eval_seeded(s, seed, P[3i..3i+2]) for i < n <= BLOCK */
static void eval_block(const strata_noise_spec *s, uint64_t seed, const float *P, size_t n, float *out) {
    float Pw[3 * BLOCK];
    if (s->warp) {
        const strata_noise_spec *w = s->warp;
        float wlo, whi;
        strata_noise_range(w, &wlo, &whi);
        float mid = 0.5f * (wlo + whi), inv = 2 / (whi - wlo);
        float v[BLOCK];
        for (int k = 0; k < 3; k++) {
            const float a = s->warp_amplitude[k];
            /* eval_seeded adds d = 0 on such an axis: kept, as x + 0 turns -0 into +0 */
            if (a == 0) {
                for (size_t i = 0; i < n; i++) Pw[3 * i + k] = P[3 * i + k] + 0.0f;
                continue;
            }
            eval_block(w, w->seed + (uint64_t)k, P, n, v);
            for (size_t i = 0; i < n; i++) Pw[3 * i + k] = P[3 * i + k] + a * strata_noise_clampf((v[i] - mid) * inv, -1, 1);
        }
        P = Pw;
    }
    float lo, hi;
    base_range(s, &lo, &hi);
    float f[3] = {s->frequency[0], s->frequency[1], s->frequency[2]};
    if (s->fractal == STRATA_FRACTAL_NONE) {
        base_block(s, seed, lo, f, P, n, out);
        return;
    }
    const int turb = s->fractal == STRATA_FRACTAL_TURBULENCE;
    const float mid = 0.5f * (lo + hi), inv_half = 2 / (hi - lo);
    float sum[BLOCK], v[BLOCK];
    for (size_t i = 0; i < n; i++) sum[i] = 0;
    float amp = 1, norm = 0;
    for (int o = 0; o < s->octaves; o++) {
        base_block(s, strata_noise_octave_seed(seed, o), lo, f, P, n, v);
        if (turb)
            for (size_t i = 0; i < n; i++) v[i] = fabsf(v[i] - mid) * inv_half;
        for (size_t i = 0; i < n; i++) sum[i] += amp * v[i];
        norm += amp;
        amp *= s->gain;
        for (int k = 0; k < 3; k++) f[k] *= s->lacunarity;
    }
    for (size_t i = 0; i < n; i++) {
        float r = sum[i] / norm;
        out[i] = turb ? strata_noise_clampf(r, 0, 1) : strata_noise_clampf(r, lo, hi);
    }
}

void strata_noise_eval_serial_(const strata_noise_spec *s, const float *P, size_t n, float *out) {
    if (s->type == STRATA_NOISE_WORLEY && s->fractal == STRATA_FRACTAL_NONE && !s->warp) {
        strata_noise_worley_bulk_(s, P, 0, n, out); /* the hot case, specialised */
        return;
    }
    if (s->type == STRATA_NOISE_VEINS && s->veins_base == STRATA_VEINS_CELLULAR && s->fractal == STRATA_FRACTAL_NONE &&
        !s->warp) {
        strata_noise_veins_bulk_(s, P, 0, n, out); /* the same batched search */
        return;
    }
    for (size_t i = 0; i < n; i += BLOCK) eval_block(s, s->seed, P + 3 * i, n - i < BLOCK ? n - i : BLOCK, out + i);
}

typedef struct eval_job { const strata_noise_spec *s; const float *P; float *out; } eval_job;

static strata_status eval_range(void *user, size_t b, size_t e) {
    const eval_job *j = user;
    strata_noise_eval_serial_(j->s, j->P + 3 * b, e - b, j->out + b);
    return STRATA_OK;
}

strata_status strata_noise_eval(strata_context *ctx, const strata_noise_spec *s, const float *P, size_t n, float *out) {
    strata_status st = strata_noise_spec_check(ctx, s);
    if (st) return st;
    if (n && (!P || !out)) return strata_fail(ctx, STRATA_ERR_INVALID, "noise: no points or no output");
    eval_job j = {s, P, out};
    /* 4096 points a chunk: fixed, so chunks (and results) do not depend on the thread count */
    return strata_parallel_for(ctx, n, 4096, eval_range, &j);
}
