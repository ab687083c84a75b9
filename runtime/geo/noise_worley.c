/* Cellular noise (S. Worley, "A Cellular Texture Basis Function", SIGGRAPH 1996)
 * and the veins built on it.
 *
 * Worley scatters a Poisson-distributed number of points per cell; here each
 * unit cell of noise space holds exactly one feature point (as in most
 * production implementations since). The nearest two points are searched in
 * the 3x3x3 block of cells around the sample, which holds them in all but rare
 * configurations (a point two cells away can only be nearer when the block's
 * points all sit far off); the result is a pure function of position either way.
 *
 * Speed (the issue asks for >= 15 M samples / s / core; a first version that
 * tested every cell with a branch ran at 3 M/s, dominated by mispredictions):
 *  - the 2x2x2 block of the own cell and the neighbours across the nearer faces
 *    holds the nearest points almost always: its 8 cells are evaluated without
 *    branches, four at a time in SSE2 (hash included);
 *  - every other cell lies across a farther face on some axis, so it is at least
 *    that far: one test skips all 19 when the farther faces are beyond the
 *    current F1 (F2), otherwise each is tested against its distance;
 *  - the point of a cell comes from one 32-bit integer hash (lowbias32 over
 *    X*HX ^ Y*HY ^ Z*HZ ^ seed; the per-axis products once per sample), with
 *    11, 11 and 10 bits per coordinate; float math, no allocation, squared
 *    distances until the end.
 * Feature coordinates are kept absolute (cell + local), and the difference to
 * the sample taken last, so that F1 is exactly 0 at a feature point.
 *
 * Bulk evaluation (strata_noise_eval of a worley or cellular veins spec with
 * no fractal and no warp) does not use search() below on x86-64: the batched
 * search of noise_worley_simd.c takes 4, 8 or 16 samples per step (SSE2,
 * AVX2, AVX-512F, chosen at run time) and gives the same bits, because it
 * replicates search()'s per-cell arithmetic and its decisions exactly. Any
 * change to the hash, the feature point or the pruning here must be made there
 * too (tests/c/test_noise.c compares the paths and holds golden hashes). */
#define STRATA_NOISE_INTERNAL
#include "geo/noise.h"
#include <math.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

/* per-axis odd multipliers (the cell coordinates are mixed as X*HX ^ Y*HY ^ Z*HZ ^ seed) */
#define HX 0x8DA6B343u
#define HY 0xD8163841u
#define HZ 0xCB1AB31Fu
#define LB1 0x7FEB352Du
#define LB2 0x846CA68Bu

/* murmur3's 64-bit finaliser (A. Appleby, MurmurHash3), for the seed only */
static inline uint64_t fmix64(uint64_t h) {
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDULL;
    h ^= h >> 33;
    h *= 0xC4CEB9FE1A85EC53ULL;
    h ^= h >> 33;
    return h;
}

static inline uint32_t worley_seed(uint64_t seed) { return (uint32_t)(fmix64(seed ^ 0xD6E8FEB86659FD93ULL) >> 32); }

/* The cell hash: C. Wellons' "lowbias32" integer hash (two multiply /
 * xor-shift rounds, found by his hash-prospector search), 32-bit so that four
 * cells hash at once in SSE2 below. */
static inline uint32_t lowbias32(uint32_t h) {
    h ^= h >> 16;
    h *= LB1;
    h ^= h >> 15;
    h *= LB2;
    h ^= h >> 16;
    return h;
}

/* local position of a cell's feature point, each coordinate in [0, 1):
 * 0.5 + jitter * (u - 0.5) with u from 11, 11 and 10 bits of the hash (a
 * feature point sits on a 1/2048 x 1/2048 x 1/1024 grid of its cell), folded
 * into c0 + bits * k (c0 = 0.5 - 0.5 jitter) so it costs a multiply and an add */
typedef struct jit { float c0, ku, kw; } jit;
static inline jit make_jit(float jitter) {
    jit j = {0.5f - 0.5f * jitter, jitter * (1.0f / 2048.0f), jitter * (1.0f / 1024.0f)};
    return j;
}

static inline void local_point(uint32_t h, jit j, float *lx, float *ly, float *lz) {
    *lx = j.c0 + (float)(int32_t)(h & 0x7FF) * j.ku;
    *ly = j.c0 + (float)(int32_t)((h >> 11) & 0x7FF) * j.ku;
    *lz = j.c0 + (float)(int32_t)(h >> 22) * j.kw;
}

static inline uint32_t cell_hash(uint32_t s, int32_t X, int32_t Y, int32_t Z) {
    return lowbias32(((uint32_t)X * HX) ^ ((uint32_t)Y * HY) ^ ((uint32_t)Z * HZ) ^ s);
}

void strata_noise_worley_point(uint64_t seed, float jitter, int32_t cx, int32_t cy, int32_t cz, float out[3]) {
    float lx, ly, lz;
    local_point(cell_hash(worley_seed(seed), cx, cy, cz), make_jit(jitter), &lx, &ly, &lz);
    out[0] = (float)cx + lx;
    out[1] = (float)cy + ly;
    out[2] = (float)cz + lz;
}

#if defined(__SSE2__)
/* 32-bit multiply of four lanes with SSE2 only (pmulld is SSE4.1) */
static inline __m128i mullo32(__m128i a, __m128i b) {
    __m128i even = _mm_mul_epu32(a, b);
    __m128i odd = _mm_mul_epu32(_mm_srli_epi64(a, 32), _mm_srli_epi64(b, 32));
    return _mm_unpacklo_epi32(_mm_shuffle_epi32(even, _MM_SHUFFLE(0, 0, 2, 0)), _mm_shuffle_epi32(odd, _MM_SHUFFLE(0, 0, 2, 0)));
}
static inline __m128i lowbias32x4(__m128i h) {
    h = _mm_xor_si128(h, _mm_srli_epi32(h, 16));
    h = mullo32(h, _mm_set1_epi32((int)LB1));
    h = _mm_xor_si128(h, _mm_srli_epi32(h, 15));
    h = mullo32(h, _mm_set1_epi32((int)LB2));
    return _mm_xor_si128(h, _mm_srli_epi32(h, 16));
}
#endif

static inline int32_t ifloor(float x) {
    /* floorf is a libm call without SSE4.1; |x| <= 2^30 here (see QMAX) */
    int32_t i = (int32_t)x;
    return i - (x < (float)i);
}

#define QMAX 1073741824.0f

/* One axis of the 3x3x3 block, indexed 0 = the sample's own cell, 1 = the
 * neighbour across the nearer face, 2 = the one across the farther face. */
typedef struct axis3 {
    float base[3];   /* cell corner coordinate */
    uint32_t h[3];   /* the axis' hash term */
    float b[3];      /* distance from the sample to that cell along the axis (squared for euclidean) */
} axis3;

static inline void setup_axis(float x, uint32_t K, int euclid, axis3 *a) {
    int32_t X = ifloor(x);
    float cx = (float)X, f = x - cx, g = 1 - f;
    int lo = f < 0.5f;
    int32_t sn = lo ? -1 : 1;
    a->base[0] = cx; a->base[1] = cx + (float)sn; a->base[2] = cx - (float)sn;
    a->h[0] = (uint32_t)X * K;
    a->h[1] = (uint32_t)(X + sn) * K;
    a->h[2] = (uint32_t)(X - sn) * K;
    float dn = lo ? f : g, df = lo ? g : f;
    a->b[0] = 0;
    a->b[1] = euclid ? dn * dn : dn;
    a->b[2] = euclid ? df * df : df;
}

static inline __attribute__((always_inline)) float cell_dist(const axis3 *ax, const axis3 *ay, const axis3 *az,
                                                             uint32_t s, jit jitter, strata_worley_metric metric,
                                                             int i, int j, int k, float x, float y, float z) {
    float lx, ly, lz;
    local_point(lowbias32(ax->h[i] ^ ay->h[j] ^ az->h[k] ^ s), jitter, &lx, &ly, &lz);
    float dx = (ax->base[i] + lx) - x, dy = (ay->base[j] + ly) - y, dz = (az->base[k] + lz) - z;
    if (metric == STRATA_METRIC_EUCLIDEAN) return dx * dx + dy * dy + dz * dz;
    dx = fabsf(dx); dy = fabsf(dy); dz = fabsf(dz);
    if (metric == STRATA_METRIC_MANHATTAN) return dx + dy + dz;
    float m = dx > dy ? dx : dy;
    return m > dz ? m : dz;
}

/* F1 and F2 (in the metric's own units: squared for euclidean) at (x, y, z).
 * metric and need_f2 are constants at each call site below, so the compiler
 * specialises the code. The nearest points are almost always in the 2x2x2
 * block of the own cell and the neighbours across the nearer faces: those 8
 * cells are evaluated unconditionally (straight-line code, no unpredictable
 * branches). Every other cell lies across a farther face on some axis, so it
 * is at least that far away: one test skips all 19 when each farther face is
 * beyond the current F1 (F2); otherwise each of them is tested on its own. */
static inline __attribute__((always_inline)) void search(uint32_t s, float jitter, strata_worley_metric metric,
                                                         int need_f2, float x, float y, float z, float *F1,
                                                         float *F2) {
    axis3 ax, ay, az;
    int euclid = metric == STRATA_METRIC_EUCLIDEAN;
    setup_axis(x, HX, euclid, &ax);
    setup_axis(y, HY, euclid, &ay);
    setup_axis(z, HZ, euclid, &az);
    float f1 = INFINITY, f2 = INFINITY;
    jit jt = make_jit(jitter);
#define FOLD(d)                                                                                                        \
    do {                                                                                                               \
        float d_ = (d);                                                                                                \
        if (need_f2) { float hi_ = d_ > f1 ? d_ : f1; f2 = hi_ < f2 ? hi_ : f2; }                                     \
        f1 = d_ < f1 ? d_ : f1;                                                                                        \
    } while (0)
#define CELL(i, j, k) FOLD(cell_dist(&ax, &ay, &az, s, jt, metric, i, j, k, x, y, z))
    /* the 2x2x2 block: lane L is cell (L & 1, (L >> 1) & 1, L >> 2), four cells
     * at a time. Both paths do the same integer and IEEE float operations in the
     * same order per cell (no FMA), so they give the same bits. */
#if defined(__SSE2__)
    {
        const __m128i HXv = _mm_setr_epi32((int)ax.h[0], (int)ax.h[1], (int)ax.h[0], (int)ax.h[1]);
        const __m128i HYv = _mm_setr_epi32((int)ay.h[0], (int)ay.h[0], (int)ay.h[1], (int)ay.h[1]);
        const __m128i HXY = _mm_xor_si128(HXv, HYv), m11 = _mm_set1_epi32(0x7FF);
        const __m128 c0 = _mm_set1_ps(jt.c0), ku = _mm_set1_ps(jt.ku), kw = _mm_set1_ps(jt.kw);
        const __m128 X4 = _mm_set1_ps(x), Y4 = _mm_set1_ps(y), Z4 = _mm_set1_ps(z);
        const __m128 BX = _mm_setr_ps(ax.base[0], ax.base[1], ax.base[0], ax.base[1]);
        const __m128 BY = _mm_setr_ps(ay.base[0], ay.base[0], ay.base[1], ay.base[1]);
        const __m128 sign = _mm_set1_ps(-0.0f);
        __m128 m1 = _mm_set1_ps(INFINITY), m2 = m1;
        for (int half = 0; half < 2; half++) {
            /* (the xor order differs from cell_hash's, the value does not) */
            __m128i h = lowbias32x4(_mm_xor_si128(HXY, _mm_set1_epi32((int)(az.h[half] ^ s))));
            __m128 lx = _mm_add_ps(c0, _mm_mul_ps(_mm_cvtepi32_ps(_mm_and_si128(h, m11)), ku));
            __m128 ly = _mm_add_ps(c0, _mm_mul_ps(_mm_cvtepi32_ps(_mm_and_si128(_mm_srli_epi32(h, 11), m11)), ku));
            __m128 lz = _mm_add_ps(c0, _mm_mul_ps(_mm_cvtepi32_ps(_mm_srli_epi32(h, 22)), kw));
            __m128 dx = _mm_sub_ps(_mm_add_ps(BX, lx), X4);
            __m128 dy = _mm_sub_ps(_mm_add_ps(BY, ly), Y4);
            __m128 dz = _mm_sub_ps(_mm_add_ps(_mm_set1_ps(az.base[half]), lz), Z4);
            __m128 d;
            if (metric == STRATA_METRIC_EUCLIDEAN)
                d = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
            else {
                dx = _mm_andnot_ps(sign, dx); dy = _mm_andnot_ps(sign, dy); dz = _mm_andnot_ps(sign, dz);
                if (metric == STRATA_METRIC_MANHATTAN) d = _mm_add_ps(_mm_add_ps(dx, dy), dz);
                else d = _mm_max_ps(_mm_max_ps(dx, dy), dz);
            }
            if (need_f2) m2 = _mm_min_ps(m2, _mm_max_ps(m1, d));
            m1 = _mm_min_ps(m1, d);
        }
        if (!need_f2) { /* F1 only: a horizontal min */
            m1 = _mm_min_ps(m1, _mm_shuffle_ps(m1, m1, _MM_SHUFFLE(1, 0, 3, 2)));
            m1 = _mm_min_ps(m1, _mm_shuffle_ps(m1, m1, _MM_SHUFFLE(2, 3, 0, 1)));
            f1 = _mm_cvtss_f32(m1);
        } else {
            float a1[4], a2[4];
            _mm_storeu_ps(a1, m1);
            _mm_storeu_ps(a2, m2);
            for (int L = 0; L < 4; L++) FOLD(a1[L]);
            for (int L = 0; L < 4; L++) f2 = a2[L] < f2 ? a2[L] : f2;
        }
    }
#else
    CELL(0, 0, 0); CELL(1, 0, 0); CELL(0, 1, 0); CELL(1, 1, 0);
    CELL(0, 0, 1); CELL(1, 0, 1); CELL(0, 1, 1); CELL(1, 1, 1);
#endif
    float lim = need_f2 ? f2 : f1;
    float nearest_far = ax.b[2] < ay.b[2] ? ax.b[2] : ay.b[2];
    nearest_far = nearest_far < az.b[2] ? nearest_far : az.b[2];
    if (nearest_far < lim) { /* one (rarely taken for F1) branch instead of three */
#define BOUND(i, j, k)                                                                                                 \
    (metric == STRATA_METRIC_CHEBYSHEV                                                                                 \
         ? (ax.b[i] > ay.b[j] ? (ax.b[i] > az.b[k] ? ax.b[i] : az.b[k]) : (ay.b[j] > az.b[k] ? ay.b[j] : az.b[k])) \
         : ax.b[i] + ay.b[j] + az.b[k])
#define TRY(i, j, k)                                                                                                   \
    do {                                                                                                               \
        if (__builtin_expect(BOUND(i, j, k) < (need_f2 ? f2 : f1), 0)) CELL(i, j, k);                                                     \
    } while (0)
        /* grouped by the farther faces they lie across: a group is skipped when one of
         * its faces is already beyond the current F1 (F2) */
        int fx = ax.b[2] < lim, fy = ay.b[2] < lim, fz = az.b[2] < lim;
        if (fx) { TRY(2, 0, 0); TRY(2, 1, 0); TRY(2, 0, 1); TRY(2, 1, 1); }
        if (fy) { TRY(0, 2, 0); TRY(1, 2, 0); TRY(0, 2, 1); TRY(1, 2, 1); }
        if (fz) { TRY(0, 0, 2); TRY(1, 0, 2); TRY(0, 1, 2); TRY(1, 1, 2); }
        if (fx && fy) { TRY(2, 2, 0); TRY(2, 2, 1); }
        if (fx && fz) { TRY(2, 0, 2); TRY(2, 1, 2); }
        if (fy && fz) { TRY(0, 2, 2); TRY(1, 2, 2); }
        if (fx && fy && fz) TRY(2, 2, 2);
#undef TRY
#undef BOUND
    }
#undef CELL
#undef FOLD
    if (euclid) { f1 = sqrtf(f1); f2 = sqrtf(f2); }
    *F1 = f1;
    *F2 = f2;
}

float strata_noise_worley_max(strata_worley_feature feature, strata_worley_metric metric) {
    /* F1 <= the distance to the own cell's point (the cell's diagonal); F2 <= the
     * larger of that and the distance to the point across the nearer x face,
     * whose offset is at most 1.5 in x and 1 in y and z. */
    static const float f1max[3] = {1.7320508f /* sqrt 3 */, 3.0f, 1.0f};
    static const float f2max[3] = {2.0615528f /* sqrt 4.25 */, 3.5f, 1.5f};
    return feature == STRATA_WORLEY_F1 ? f1max[metric] : f2max[metric];
}

static inline float worley_s(uint32_t s, float jitter, strata_worley_feature feature, strata_worley_metric metric,
                             float x, float y, float z) {
    float f1, f2;
    int need_f2 = feature != STRATA_WORLEY_F1;
    /* one call per (metric, need_f2) so each loop is specialised */
    switch (metric) {
    case STRATA_METRIC_MANHATTAN:
        if (need_f2) search(s, jitter, STRATA_METRIC_MANHATTAN, 1, x, y, z, &f1, &f2);
        else search(s, jitter, STRATA_METRIC_MANHATTAN, 0, x, y, z, &f1, &f2);
        break;
    case STRATA_METRIC_CHEBYSHEV:
        if (need_f2) search(s, jitter, STRATA_METRIC_CHEBYSHEV, 1, x, y, z, &f1, &f2);
        else search(s, jitter, STRATA_METRIC_CHEBYSHEV, 0, x, y, z, &f1, &f2);
        break;
    default:
        if (need_f2) search(s, jitter, STRATA_METRIC_EUCLIDEAN, 1, x, y, z, &f1, &f2);
        else search(s, jitter, STRATA_METRIC_EUCLIDEAN, 0, x, y, z, &f1, &f2);
        break;
    }
    float v = feature == STRATA_WORLEY_F1 ? f1 : (feature == STRATA_WORLEY_F2 ? f2 : f2 - f1);
    return strata_noise_clampf(v, 0, strata_noise_worley_max(feature, metric));
}

float strata_noise_worley(uint64_t seed, float jitter, strata_worley_feature feature, strata_worley_metric metric,
                          float x, float y, float z) {
    if (!(fabsf(x) <= QMAX && fabsf(y) <= QMAX && fabsf(z) <= QMAX)) return 0; /* no cell there: the low end */
    return worley_s(worley_seed(seed), jitter, feature, metric, x, y, z);
}

#define ridge strata_noise_ridge_ /* noise.h */

float strata_noise_veins(uint64_t seed, strata_veins_base base, float width, float jitter,
                         strata_worley_metric metric, float x, float y, float z) {
    float d = base == STRATA_VEINS_GRADIENT ? fabsf(strata_noise_perlin(seed, x, y, z))
                                            : worley_s(worley_seed(seed), jitter, STRATA_WORLEY_F2_F1, metric, x, y, z);
    return ridge(d, width);
}

/* Bulk Worley without fractal or warp (noise_spec.c's fast path): the seed is
 * mixed once and the metric / feature dispatch hoisted out of the loop. The
 * same operations as strata_noise_eval1, so the same bits. This per-sample
 * loop runs only where noise_worley_simd.c has no vector path (or a test
 * caps it to none); otherwise the batches do it. */
#define BULK_LOOP(METRIC, NEED_F2)                                                                                     \
    for (size_t i = b; i < e; i++) {                                                                                   \
        float x = P[3 * i] * fx + ox, y = P[3 * i + 1] * fy + oy, z = P[3 * i + 2] * fz + oz;                          \
        if (!(fabsf(x) <= QMAX && fabsf(y) <= QMAX && fabsf(z) <= QMAX)) { out[i] = 0; continue; }                    \
        float f1, f2;                                                                                                  \
        search(sd, jitter, METRIC, NEED_F2, x, y, z, &f1, &f2);                                                        \
        float v = feature == STRATA_WORLEY_F1 ? f1 : (feature == STRATA_WORLEY_F2 ? f2 : f2 - f1);                     \
        out[i] = strata_noise_clampf(v, 0, hi);                                                                        \
    }

static void batch_args(const strata_noise_spec *s, strata_worley_feature feature, float width, strata_worley_batch_ *a) {
    jit j = make_jit(s->jitter);
    a->seed = worley_seed(s->seed);
    a->c0 = j.c0; a->ku = j.ku; a->kw = j.kw;
    for (int k = 0; k < 3; k++) { a->freq[k] = s->frequency[k]; a->offset[k] = s->offset[k]; }
    a->feature = feature;
    a->metric = s->metric;
    a->hi = strata_noise_worley_max(feature, s->metric);
    a->width = width;
}

void strata_noise_worley_bulk_(const strata_noise_spec *s, const float *P, size_t b, size_t e, float *out) {
    strata_worley_batch_ a;
    batch_args(s, s->feature, 0, &a);
    if (strata_noise_worley_batch_(&a, P, b, e, out)) return;
    const uint32_t sd = worley_seed(s->seed);
    const float jitter = s->jitter, fx = s->frequency[0], fy = s->frequency[1], fz = s->frequency[2];
    const float ox = s->offset[0], oy = s->offset[1], oz = s->offset[2];
    const strata_worley_feature feature = s->feature;
    const float hi = strata_noise_worley_max(feature, s->metric);
    const int need_f2 = feature != STRATA_WORLEY_F1;
    switch (s->metric) {
    case STRATA_METRIC_MANHATTAN:
        if (need_f2) { BULK_LOOP(STRATA_METRIC_MANHATTAN, 1) } else { BULK_LOOP(STRATA_METRIC_MANHATTAN, 0) }
        break;
    case STRATA_METRIC_CHEBYSHEV:
        if (need_f2) { BULK_LOOP(STRATA_METRIC_CHEBYSHEV, 1) } else { BULK_LOOP(STRATA_METRIC_CHEBYSHEV, 0) }
        break;
    default:
        if (need_f2) { BULK_LOOP(STRATA_METRIC_EUCLIDEAN, 1) } else { BULK_LOOP(STRATA_METRIC_EUCLIDEAN, 0) }
        break;
    }
}
#undef BULK_LOOP

/* Bulk cellular veins without fractal or warp: ridge(F2 - F1) in batches,
 * else strata_noise_eval1's per-sample path (0 where there is no cell). */
void strata_noise_veins_bulk_(const strata_noise_spec *s, const float *P, size_t b, size_t e, float *out) {
    strata_worley_batch_ a;
    batch_args(s, STRATA_WORLEY_F2_F1, s->veins_width, &a);
    if (strata_noise_worley_batch_(&a, P, b, e, out)) return;
    const float fx = s->frequency[0], fy = s->frequency[1], fz = s->frequency[2];
    const float ox = s->offset[0], oy = s->offset[1], oz = s->offset[2];
    for (size_t i = b; i < e; i++) {
        float x = P[3 * i] * fx + ox, y = P[3 * i + 1] * fy + oy, z = P[3 * i + 2] * fz + oz;
        if (!(fabsf(x) <= QMAX && fabsf(y) <= QMAX && fabsf(z) <= QMAX)) { out[i] = 0; continue; }
        out[i] = strata_noise_veins(s->seed, STRATA_VEINS_CELLULAR, s->veins_width, s->jitter, s->metric, x, y, z);
    }
}

/* One fBm octave (or a warp component) of a worley / cellular veins spec over
 * a block: the batched search with the octave's seed and frequency, else the
 * per-sample functions, as noise_spec.c's base_eval (0 where there is no cell). */
void strata_noise_cellular_block_(const strata_noise_spec *s, uint64_t seed, const float freq[3], const float *P, size_t n,
                                  float *out) {
    const int veins = s->type == STRATA_NOISE_VEINS;
    strata_worley_batch_ a;
    batch_args(s, veins ? STRATA_WORLEY_F2_F1 : s->feature, veins ? s->veins_width : 0, &a);
    a.seed = worley_seed(seed);
    for (int k = 0; k < 3; k++) a.freq[k] = freq[k];
    if (strata_noise_worley_batch_(&a, P, 0, n, out)) return;
    const float fx = freq[0], fy = freq[1], fz = freq[2];
    const float ox = s->offset[0], oy = s->offset[1], oz = s->offset[2];
    for (size_t i = 0; i < n; i++) {
        float x = P[3 * i] * fx + ox, y = P[3 * i + 1] * fy + oy, z = P[3 * i + 2] * fz + oz;
        if (!(fabsf(x) <= QMAX && fabsf(y) <= QMAX && fabsf(z) <= QMAX)) { out[i] = 0; continue; }
        out[i] = veins ? strata_noise_veins(seed, STRATA_VEINS_CELLULAR, s->veins_width, s->jitter, s->metric, x, y, z)
                       : strata_noise_worley(seed, s->jitter, s->feature, s->metric, x, y, z);
    }
}
