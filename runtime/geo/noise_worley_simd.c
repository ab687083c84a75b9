/* Batched cellular noise: Worley F1 / F2 / F2 - F1 and cellular veins over a
 * range of points, W samples at a time in structure-of-arrays form (W = 4 with
 * SSE2, 8 with AVX2, 16 with AVX-512F), the widest path the CPU has chosen at
 * run time.
 *
 * Why batches: the per-sample search of noise_worley.c evaluates the 2x2x2
 * block of nearest cells four at a time, then tests the 19 farther cells one
 * by one with branches that random points mispredict. Here every lane is one
 * sample, so the 8 block cells are 8 straight-line vector steps, and each
 * farther cell is one vector step done only when some lane needs it. For F1
 * the lanes that may need a farther cell (about a third) are queued and
 * searched a full vector at a time; F2 needs them in most lanes, in place.
 *
 * Bit-identical to noise_worley.c's search() (tests/c/test_noise.c checks all
 * paths against each other and against golden hashes):
 *  - per cell the same integer hash and the same IEEE single-precision
 *    operations in the same order (no FMA: the build has -ffp-contract=off and
 *    the code calls no fused intrinsic); element-wise IEEE operations round the
 *    same in any vector width;
 *  - F1 / F2 of the 2x2x2 block are the smallest two of its 8 distances, which
 *    do not depend on the order they are folded in;
 *  - the farther cells are visited in search()'s order, and a lane folds a
 *    cell exactly when search() would test it: the same group test against F1
 *    (F2) after the block, and the same bound test against the running F1
 *    (F2). The bound need not be a lower bound of the rounded distance in
 *    every case, so replicating the decisions (not just "the minimum over all
 *    cells") is what keeps the bits.
 * Distances are non-negative and never NaN, so vector min / max pick the same
 * values as search()'s comparisons.
 *
 * The file includes itself once per instruction set (WK_PASS 1, 2, 3): the
 * kernel below is written once over a small macro layer. */
#ifndef WK_PASS

#define STRATA_NOISE_INTERNAL
#include "geo/noise.h"
#include <math.h>
#include <string.h>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

/* must match noise_worley.c (the per-axis hash multipliers and lowbias32) */
#define WK_HX 0x8DA6B343u
#define WK_HY 0xD8163841u
#define WK_HZ 0xCB1AB31Fu
#define WK_LB1 0x7FEB352Du
#define WK_LB2 0x846CA68Bu
#define WK_QMAX 1073741824.0f

#define WK_CAT2(a, b) a##_##b
#define WK_CAT(a, b) WK_CAT2(a, b)

/* SSE2's 32-bit lane multiply (pmulld is SSE4.1) */
static inline __m128i wk_mullo_sse2(__m128i a, __m128i b) {
    __m128i even = _mm_mul_epu32(a, b);
    __m128i odd = _mm_mul_epu32(_mm_srli_epi64(a, 32), _mm_srli_epi64(b, 32));
    return _mm_unpacklo_epi32(_mm_shuffle_epi32(even, _MM_SHUFFLE(0, 0, 2, 0)), _mm_shuffle_epi32(odd, _MM_SHUFFLE(0, 0, 2, 0)));
}

#define WK_PASS 1
#include "noise_worley_simd.c"
#undef WK_PASS
#define WK_PASS 2
#include "noise_worley_simd.c"
#undef WK_PASS
#define WK_PASS 3
#include "noise_worley_simd.c"
#undef WK_PASS

/* the widest path allowed (tests lower it to compare the paths); 3 = all */
static int wk_cap = 3;

static int wk_level(void) {
    int l = 1; /* SSE2 is part of x86-64 */
    if (__builtin_cpu_supports("avx2")) l = 2;
    if (__builtin_cpu_supports("avx512f")) l = 3;
    return l < wk_cap ? l : wk_cap;
}

int strata_noise_worley_simd_level_(int cap) {
    if (cap >= 0) wk_cap = cap;
    return wk_level();
}

int strata_noise_worley_batch_(const strata_worley_batch_ *a, const float *P, size_t b, size_t e, float *out) {
    switch (wk_level()) {
    case 3: WK_CAT(wk_run, avx512)(a, P, b, e, out); return 1;
    case 2: WK_CAT(wk_run, avx2)(a, P, b, e, out); return 1;
    case 1: WK_CAT(wk_run, sse2)(a, P, b, e, out); return 1;
    default: return 0;
    }
}

#else /* no vector path: noise_worley.c's per-sample search does it all */
int strata_noise_worley_simd_level_(int cap) { (void)cap; return 0; }
int strata_noise_worley_batch_(const strata_worley_batch_ *a, const float *P, size_t b, size_t e, float *out) {
    (void)a; (void)P; (void)b; (void)e; (void)out;
    return 0;
}
#endif

#else /* WK_PASS: the kernel, once per instruction set */

#if WK_PASS == 1 /* SSE2, 4 lanes; masks are all-ones / zero lanes */
#define WK_SFX sse2
#define WK_TARGET
#define W 4
#define VF __m128
#define VI __m128i
#define VM __m128
#define F_SET1 _mm_set1_ps
#define F_LOAD _mm_load_ps
#define F_LOADU _mm_loadu_ps
#define F_STORE _mm_storeu_ps
#define F_ADD _mm_add_ps
#define F_SUB _mm_sub_ps
#define F_MUL _mm_mul_ps
#define F_DIV _mm_div_ps
#define F_MIN _mm_min_ps
#define F_MAX _mm_max_ps
#define F_SQRT _mm_sqrt_ps
#define F_ABS(v) _mm_andnot_ps(_mm_set1_ps(-0.0f), (v))
#define I_SET1 _mm_set1_epi32
#define I_AND _mm_and_si128
#define I_XOR _mm_xor_si128
#define I_ADD _mm_add_epi32
#define I_SUB _mm_sub_epi32
#define I_SRL _mm_srli_epi32
#define I_MUL wk_mullo_sse2
#define CVT_IF _mm_cvtepi32_ps
#define CVTT_FI _mm_cvttps_epi32
#define M_LT _mm_cmplt_ps
#define M_LE _mm_cmple_ps
#define M_AND _mm_and_ps
#define M_OR _mm_or_ps
#define M_ANY(m) (_mm_movemask_ps(m) != 0)
#define M_BITS(m) ((unsigned)_mm_movemask_ps(m))
#define F_SEL(m, a, b) _mm_or_ps(_mm_and_ps((m), (a)), _mm_andnot_ps((m), (b)))
#define I_SEL(m, a, b) _mm_castps_si128(F_SEL((m), _mm_castsi128_ps(a), _mm_castsi128_ps(b)))

#elif WK_PASS == 2 /* AVX2, 8 lanes */
#define WK_SFX avx2
#define WK_TARGET __attribute__((target("avx2")))
#define W 8
#define VF __m256
#define VI __m256i
#define VM __m256
#define F_SET1 _mm256_set1_ps
#define F_LOAD _mm256_load_ps
#define F_LOADU _mm256_loadu_ps
#define F_STORE _mm256_storeu_ps
#define F_ADD _mm256_add_ps
#define F_SUB _mm256_sub_ps
#define F_MUL _mm256_mul_ps
#define F_DIV _mm256_div_ps
#define F_MIN _mm256_min_ps
#define F_MAX _mm256_max_ps
#define F_SQRT _mm256_sqrt_ps
#define F_ABS(v) _mm256_andnot_ps(_mm256_set1_ps(-0.0f), (v))
#define I_SET1 _mm256_set1_epi32
#define I_AND _mm256_and_si256
#define I_XOR _mm256_xor_si256
#define I_ADD _mm256_add_epi32
#define I_SUB _mm256_sub_epi32
#define I_SRL _mm256_srli_epi32
#define I_MUL _mm256_mullo_epi32
#define CVT_IF _mm256_cvtepi32_ps
#define CVTT_FI _mm256_cvttps_epi32
#define M_LT(a, b) _mm256_cmp_ps((a), (b), _CMP_LT_OQ)
#define M_LE(a, b) _mm256_cmp_ps((a), (b), _CMP_LE_OQ)
#define M_AND _mm256_and_ps
#define M_OR _mm256_or_ps
#define M_ANY(m) (_mm256_movemask_ps(m) != 0)
#define M_BITS(m) ((unsigned)_mm256_movemask_ps(m))
#define F_SEL(m, a, b) _mm256_blendv_ps((b), (a), (m))
#define I_SEL(m, a, b) _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(b), _mm256_castsi256_ps(a), (m)))

#else /* AVX-512F, 16 lanes; masks are k registers */
#define WK_SFX avx512
#define WK_TARGET __attribute__((target("avx512f")))
#define W 16
#define VF __m512
#define VI __m512i
#define VM __mmask16
#define F_SET1 _mm512_set1_ps
#define F_LOAD _mm512_load_ps
#define F_LOADU _mm512_loadu_ps
#define F_STORE _mm512_storeu_ps
#define F_ADD _mm512_add_ps
#define F_SUB _mm512_sub_ps
#define F_MUL _mm512_mul_ps
#define F_DIV _mm512_div_ps
#define F_MIN _mm512_min_ps
#define F_MAX _mm512_max_ps
#define F_SQRT _mm512_sqrt_ps
#define F_ABS(v) _mm512_castsi512_ps(_mm512_and_epi32(_mm512_castps_si512(v), _mm512_set1_epi32(0x7FFFFFFF)))
#define I_SET1 _mm512_set1_epi32
#define I_AND _mm512_and_epi32
#define I_XOR _mm512_xor_epi32
#define I_ADD _mm512_add_epi32
#define I_SUB _mm512_sub_epi32
#define I_SRL _mm512_srli_epi32
#define I_MUL _mm512_mullo_epi32
#define CVT_IF _mm512_cvtepi32_ps
#define CVTT_FI _mm512_cvttps_epi32
#define M_LT(a, b) _mm512_cmp_ps_mask((a), (b), _CMP_LT_OQ)
#define M_LE(a, b) _mm512_cmp_ps_mask((a), (b), _CMP_LE_OQ)
#define M_AND(a, b) ((VM)((a) & (b)))
#define M_OR(a, b) ((VM)((a) | (b)))
#define M_ANY(m) ((m) != 0)
#define M_BITS(m) ((unsigned)(m))
#define F_SEL(m, a, b) _mm512_mask_blend_ps((m), (b), (a))
#define I_SEL(m, a, b) _mm512_mask_blend_epi32((m), (b), (a))
#endif

#define WK(name) WK_CAT(name, WK_SFX)
#define WK_INLINE WK_TARGET __attribute__((always_inline))

/* From W points x, y, z, x, y, z, ... to one vector per coordinate, with
 * q = P * frequency + offset taken on the interleaved vectors (the multiplier
 * and offset vectors repeat frequency / offset in x, y, z order): the same
 * element-wise multiply and add as the scalar path, then only permutes. */
typedef struct WK(wk_tr) {
    VF mul[3], add[3];
#if WK_PASS == 3
    VI i1[3], i2[3]; /* two-source permutes: (v0, v1), then (that, v2) */
#elif WK_PASS == 2
    VF m1[3], m2[3]; /* blend masks: lanes from v1, then from v2 */
    VI perm[3];      /* then one lane permute */
#endif
} WK(wk_tr);

static inline WK_INLINE void WK(wk_tr_init)(WK(wk_tr) *t, const float f[3], const float o[3]) {
    _Alignas(64) float mf[W], af[W];
    for (int r = 0; r < 3; r++) {
        for (int e = 0; e < W; e++) { mf[e] = f[(r * W + e) % 3]; af[e] = o[(r * W + e) % 3]; }
        t->mul[r] = F_LOAD(mf);
        t->add[r] = F_LOAD(af);
    }
#if WK_PASS == 3
    for (int c = 0; c < 3; c++) {
        _Alignas(64) int32_t i1[W], i2[W];
        for (int l = 0; l < W; l++) {
            int e = 3 * l + c; /* element of lane l in the 3W interleaved floats */
            i1[l] = e < 2 * W ? e : 0;
            i2[l] = e < 2 * W ? l : W + (e - 2 * W);
        }
        t->i1[c] = _mm512_load_si512(i1);
        t->i2[c] = _mm512_load_si512(i2);
    }
#elif WK_PASS == 2
    for (int c = 0; c < 3; c++) {
        _Alignas(32) int32_t m1[W], m2[W], perm[W];
        for (int l = 0; l < W; l++) {
            int r = 0;
            while ((r * W + l) % 3 != c) r++; /* the one input vector whose lane l is coordinate c */
            m1[l] = r == 1 ? -1 : 0;
            m2[l] = r == 2 ? -1 : 0;
            perm[(r * W + l - c) / 3] = l;
        }
        t->m1[c] = _mm256_castsi256_ps(_mm256_load_si256((const __m256i *)m1));
        t->m2[c] = _mm256_castsi256_ps(_mm256_load_si256((const __m256i *)m2));
        t->perm[c] = _mm256_load_si256((const __m256i *)perm);
    }
#endif
}

#if WK_PASS >= 2
static inline WK_INLINE void WK(wk_load3)(const WK(wk_tr) *t, const float *p, VF *x, VF *y, VF *z) {
    VF v[3], q[3];
    for (int r = 0; r < 3; r++) v[r] = F_ADD(F_MUL(F_LOADU(p + r * W), t->mul[r]), t->add[r]);
    for (int c = 0; c < 3; c++)
#if WK_PASS == 3
        q[c] = _mm512_permutex2var_ps(_mm512_permutex2var_ps(v[0], t->i1[c], v[1]), t->i2[c], v[2]);
#else
        q[c] = _mm256_permutevar8x32_ps(_mm256_blendv_ps(_mm256_blendv_ps(v[0], v[1], t->m1[c]), v[2], t->m2[c]), t->perm[c]);
#endif
    *x = q[0]; *y = q[1]; *z = q[2];
}
#endif

/* One axis of the 3x3x3 block for W samples, as noise_worley.c's axis3:
 * index 0 = own cell, 1 = across the nearer face, 2 = across the farther face. */
typedef struct WK(wk_axis) {
    VF base[3]; /* cell corner coordinate */
    VI h[3];    /* the axis' hash term */
    VF b[3];    /* distance to that cell along the axis (squared for euclidean) */
} WK(wk_axis);

static inline WK_INLINE void WK(wk_setup_axis)(VF x, uint32_t K, int euclid, WK(wk_axis) *a) {
    /* ifloor: truncate, then one down where that rounded up */
    VI X = CVTT_FI(x);
    X = I_SEL(M_LT(x, CVT_IF(X)), I_SUB(X, I_SET1(1)), X);
    VF cx = CVT_IF(X), f = F_SUB(x, cx), g = F_SUB(F_SET1(1.0f), f);
    VM lo = M_LT(f, F_SET1(0.5f));
    VI sn = I_SEL(lo, I_SET1(-1), I_SET1(1));
    VF snf = F_SEL(lo, F_SET1(-1.0f), F_SET1(1.0f));
    a->base[0] = cx;
    a->base[1] = F_ADD(cx, snf);
    a->base[2] = F_SUB(cx, snf);
    VI k = I_SET1((int)K);
    a->h[0] = I_MUL(X, k);
    a->h[1] = I_MUL(I_ADD(X, sn), k);
    a->h[2] = I_MUL(I_SUB(X, sn), k);
    VF dn = F_SEL(lo, f, g), df = F_SEL(lo, g, f);
    a->b[0] = F_SET1(0.0f);
    a->b[1] = euclid ? F_MUL(dn, dn) : dn;
    a->b[2] = euclid ? F_MUL(df, df) : df;
}

typedef struct WK(wk_consts) { VI s, m11; VF c0, ku, kw; } WK(wk_consts);

/* distance (squared for euclidean) from the samples to the feature points of
 * cell (i, j, k): noise_worley.c's cell_dist, lane by lane */
static inline WK_INLINE VF WK(wk_cell)(const WK(wk_axis) *ax, const WK(wk_axis) *ay, const WK(wk_axis) *az,
                                       const WK(wk_consts) *c, int metric, int i, int j, int k, VF x, VF y, VF z) {
    VI h = I_XOR(I_XOR(I_XOR(ax->h[i], ay->h[j]), az->h[k]), c->s);
    /* lowbias32 */
    h = I_XOR(h, I_SRL(h, 16));
    h = I_MUL(h, I_SET1((int)WK_LB1));
    h = I_XOR(h, I_SRL(h, 15));
    h = I_MUL(h, I_SET1((int)WK_LB2));
    h = I_XOR(h, I_SRL(h, 16));
    VF lx = F_ADD(c->c0, F_MUL(CVT_IF(I_AND(h, c->m11)), c->ku));
    VF ly = F_ADD(c->c0, F_MUL(CVT_IF(I_AND(I_SRL(h, 11), c->m11)), c->ku));
    VF lz = F_ADD(c->c0, F_MUL(CVT_IF(I_SRL(h, 22)), c->kw));
    VF dx = F_SUB(F_ADD(ax->base[i], lx), x);
    VF dy = F_SUB(F_ADD(ay->base[j], ly), y);
    VF dz = F_SUB(F_ADD(az->base[k], lz), z);
    if (metric == STRATA_METRIC_EUCLIDEAN) return F_ADD(F_ADD(F_MUL(dx, dx), F_MUL(dy, dy)), F_MUL(dz, dz));
    dx = F_ABS(dx); dy = F_ABS(dy); dz = F_ABS(dz);
    if (metric == STRATA_METRIC_MANHATTAN) return F_ADD(F_ADD(dx, dy), dz);
    return F_MAX(F_MAX(dx, dy), dz);
}

static inline WK_INLINE void WK(wk_axes)(int metric, VF x, VF y, VF z, WK(wk_axis) *ax, WK(wk_axis) *ay,
                                         WK(wk_axis) *az) {
    const int euclid = metric == STRATA_METRIC_EUCLIDEAN;
    WK(wk_setup_axis)(x, WK_HX, euclid, ax);
    WK(wk_setup_axis)(y, WK_HY, euclid, ay);
    WK(wk_setup_axis)(z, WK_HZ, euclid, az);
}

/* F1 and F2 (F2 only when need_f2; squared for euclidean) of the 2x2x2 block,
 * unconditionally: its smallest two distances */
static inline WK_INLINE void WK(wk_block)(const WK(wk_consts) *c, int metric, int need_f2, const WK(wk_axis) *ax,
                                          const WK(wk_axis) *ay, const WK(wk_axis) *az, VF x, VF y, VF z, VF *F1,
                                          VF *F2) {
    VF f1 = F_SET1(INFINITY), f2 = f1;
    for (int k = 0; k < 2; k++)
        for (int j = 0; j < 2; j++)
            for (int i = 0; i < 2; i++) {
                VF d = WK(wk_cell)(ax, ay, az, c, metric, i, j, k, x, y, z);
                if (need_f2) f2 = F_MIN(f2, F_MAX(f1, d));
                f1 = F_MIN(f1, d);
            }
    *F1 = f1;
    *F2 = f2;
}

/* the lanes whose farther faces are not all beyond the block's F1 (F2): only
 * they can need a farther cell (search()'s "nearest_far < lim") */
static inline WK_INLINE VM WK(wk_need_far)(int need_f2, const WK(wk_axis) *ax, const WK(wk_axis) *ay,
                                           const WK(wk_axis) *az, VF f1, VF f2) {
    const VF lim = need_f2 ? f2 : f1;
    return M_OR(M_OR(M_LT(ax->b[2], lim), M_LT(ay->b[2], lim)), M_LT(az->b[2], lim));
}

/* the farther cells, from the block's F1 / F2 (squared): grouped and ordered
 * as in search(); group masks are taken against the block's F1 (F2), each cell
 * against the running one. A lane with F1 = F2 = 0 does nothing (padding). */
static inline WK_INLINE void WK(wk_far)(const WK(wk_consts) *c, int metric, int need_f2, const WK(wk_axis) *ax,
                                        const WK(wk_axis) *ay, const WK(wk_axis) *az, VF x, VF y, VF z, VF *F1,
                                        VF *F2) {
    VF f1 = *F1, f2 = *F2;
    const VF lim = need_f2 ? f2 : f1;
    const VM gx = M_LT(ax->b[2], lim), gy = M_LT(ay->b[2], lim), gz = M_LT(az->b[2], lim);
#define TRY(g, i, j, k)                                                                                                \
    do {                                                                                                               \
        VF bnd_ = metric == STRATA_METRIC_CHEBYSHEV ? F_MAX(F_MAX(ax->b[i], ay->b[j]), az->b[k])                       \
                                                    : F_ADD(F_ADD(ax->b[i], ay->b[j]), az->b[k]);                      \
        VM act_ = M_AND((g), M_LT(bnd_, need_f2 ? f2 : f1));                                                           \
        if (M_ANY(act_)) {                                                                                             \
            VF d_ = WK(wk_cell)(ax, ay, az, c, metric, i, j, k, x, y, z);                                              \
            if (need_f2) f2 = F_SEL(act_, F_MIN(f2, F_MAX(f1, d_)), f2);                                               \
            f1 = F_SEL(act_, F_MIN(f1, d_), f1);                                                                       \
        }                                                                                                              \
    } while (0)
    if (M_ANY(gx)) { TRY(gx, 2, 0, 0); TRY(gx, 2, 1, 0); TRY(gx, 2, 0, 1); TRY(gx, 2, 1, 1); }
    if (M_ANY(gy)) { TRY(gy, 0, 2, 0); TRY(gy, 1, 2, 0); TRY(gy, 0, 2, 1); TRY(gy, 1, 2, 1); }
    if (M_ANY(gz)) { TRY(gz, 0, 0, 2); TRY(gz, 1, 0, 2); TRY(gz, 0, 1, 2); TRY(gz, 1, 1, 2); }
    const VM gxy = M_AND(gx, gy), gxz = M_AND(gx, gz), gyz = M_AND(gy, gz);
    if (M_ANY(gxy)) { TRY(gxy, 2, 2, 0); TRY(gxy, 2, 2, 1); }
    if (M_ANY(gxz)) { TRY(gxz, 2, 0, 2); TRY(gxz, 2, 1, 2); }
    if (M_ANY(gyz)) { TRY(gyz, 0, 2, 2); TRY(gyz, 1, 2, 2); }
    const VM gxyz = M_AND(gxy, gz);
    if (M_ANY(gxyz)) TRY(gxyz, 2, 2, 2);
#undef TRY
    *F1 = f1;
    *F2 = f2;
}

typedef struct WK(wk_out) { VF zero, one, hi, width; strata_worley_feature feature; } WK(wk_out);

/* the output from squared (euclidean) F1 / F2: worley_s's feature and clamp,
 * then for veins ridge(d, width) */
static inline WK_INLINE VF WK(wk_finish)(const WK(wk_out) *o, int metric, int veins, VF f1, VF f2) {
    if (metric == STRATA_METRIC_EUCLIDEAN) { f1 = F_SQRT(f1); f2 = F_SQRT(f2); }
    VF v = veins || o->feature == STRATA_WORLEY_F2_F1 ? F_SUB(f2, f1) : (o->feature == STRATA_WORLEY_F2 ? f2 : f1);
    /* strata_noise_clampf(v, 0, hi) */
    v = F_SEL(M_LT(v, o->zero), o->zero, F_SEL(M_LT(o->hi, v), o->hi, v));
    if (veins) { /* noise_worley.c's ridge(d, width) */
        VF t = F_DIV(v, o->width), s = F_SUB(o->one, t);
        VF r = F_MUL(F_MUL(s, s), F_SUB(F_SET1(3.0f), F_MUL(F_SET1(2.0f), s)));
        r = F_SEL(M_LT(r, o->zero), o->zero, F_SEL(M_LT(o->one, r), o->one, r));
        v = F_SEL(M_LT(t, o->one), r, o->zero);
    }
    return v;
}

/* The deferred farther-cell searches of F1: lanes that need one (about a
 * third) are queued and searched W at a time, so a far step works on full
 * vectors instead of on the few lanes of a batch that need it. Per lane the
 * same inputs (the sample and the block's F1 / F2) and the same decisions as
 * in place, so the same bits. */
typedef struct WK(wk_queue) {
    _Alignas(64) float x[2 * W];
    _Alignas(64) float y[2 * W];
    _Alignas(64) float z[2 * W];
    _Alignas(64) float f1[2 * W];
    _Alignas(64) float f2[2 * W];
    size_t at[2 * W]; /* output index */
    int n;
} WK(wk_queue);

static inline WK_INLINE void WK(wk_flush)(WK(wk_queue) *q, const WK(wk_consts) *c, const WK(wk_out) *o, int metric,
                                          int need_f2, int veins, float *out) {
    int n = q->n < W ? q->n : W;
    for (int l = n; l < W; l++) q->x[l] = q->y[l] = q->z[l] = q->f1[l] = q->f2[l] = 0; /* padding: no far work */
    VF x = F_LOAD(q->x), y = F_LOAD(q->y), z = F_LOAD(q->z), f1 = F_LOAD(q->f1), f2 = F_LOAD(q->f2);
    WK(wk_axis) ax, ay, az;
    WK(wk_axes)(metric, x, y, z, &ax, &ay, &az);
    WK(wk_far)(c, metric, need_f2, &ax, &ay, &az, x, y, z, &f1, &f2);
    _Alignas(64) float v[W];
    F_STORE(v, WK(wk_finish)(o, metric, veins, f1, f2));
    for (int l = 0; l < n; l++) out[q->at[l]] = v[l];
    /* the rest (fewer than W) to the front */
    int rest = q->n - n;
    memmove(q->x, q->x + n, (size_t)rest * sizeof(float));
    memmove(q->y, q->y + n, (size_t)rest * sizeof(float));
    memmove(q->z, q->z + n, (size_t)rest * sizeof(float));
    memmove(q->f1, q->f1 + n, (size_t)rest * sizeof(float));
    memmove(q->f2, q->f2 + n, (size_t)rest * sizeof(float));
    memmove(q->at, q->at + n, (size_t)rest * sizeof(size_t));
    q->n = rest;
}

/* out[i] for i in [b, e): metric, need_f2 and veins are constants at each call */
static inline WK_INLINE void WK(wk_range)(const strata_worley_batch_ *a, const float *P, size_t b, size_t e, float *out,
                                          int metric, int need_f2, int veins) {
    WK(wk_consts) c;
    c.s = I_SET1((int)a->seed);
    c.m11 = I_SET1(0x7FF);
    c.c0 = F_SET1(a->c0);
    c.ku = F_SET1(a->ku);
    c.kw = F_SET1(a->kw);
    WK(wk_out) o;
    o.zero = F_SET1(0.0f);
    o.one = F_SET1(1.0f);
    o.hi = F_SET1(a->hi);
    o.width = F_SET1(veins ? a->width : 1.0f);
    o.feature = a->feature;
    const float fx = a->freq[0], fy = a->freq[1], fz = a->freq[2], ox = a->offset[0], oy = a->offset[1], oz = a->offset[2];
    const VF zero = o.zero, qmax = F_SET1(WK_QMAX);
    _Alignas(64) float xs[W], ys[W], zs[W], os[W], f1s[W], f2s[W];
    WK(wk_tr) tr;
    WK(wk_tr_init)(&tr, a->freq, a->offset);
    WK(wk_queue) q;
    q.n = 0;
    for (size_t i = b; i < e; i += W) {
        size_t n = e - i < W ? e - i : W;
        VF x, y, z;
#if WK_PASS >= 2
        if (n == W) WK(wk_load3)(&tr, P + 3 * i, &x, &y, &z);
        else
#endif
        {
            /* to structure of arrays, with the scalar path's q = P * frequency + offset */
            for (size_t l = 0; l < n; l++) {
                xs[l] = P[3 * (i + l)] * fx + ox;
                ys[l] = P[3 * (i + l) + 1] * fy + oy;
                zs[l] = P[3 * (i + l) + 2] * fz + oz;
            }
            for (size_t l = n; l < W; l++) xs[l] = ys[l] = zs[l] = 0;
            x = F_LOAD(xs); y = F_LOAD(ys); z = F_LOAD(zs);
        }
        /* no cell past 2^30 (or at NaN): those lanes give 0, the low end, and
         * are searched at the origin meanwhile */
        VM ok = M_AND(M_AND(M_LE(F_ABS(x), qmax), M_LE(F_ABS(y), qmax)), M_LE(F_ABS(z), qmax));
        x = F_SEL(ok, x, zero); y = F_SEL(ok, y, zero); z = F_SEL(ok, z, zero);
        WK(wk_axis) ax, ay, az;
        WK(wk_axes)(metric, x, y, z, &ax, &ay, &az);
        VF f1, f2;
        WK(wk_block)(&c, metric, need_f2, &ax, &ay, &az, x, y, z, &f1, &f2);
        VM far_m = WK(wk_need_far)(need_f2, &ax, &ay, &az, f1, f2);
        /* F2 needs farther cells in about 70% of the lanes: searched in place
         * (queueing costs more than it saves there) */
        if (need_f2 && M_ANY(far_m)) WK(wk_far)(&c, metric, need_f2, &ax, &ay, &az, x, y, z, &f1, &f2);
        /* for F1, every lane's value as if no farther cell were nearer; the
         * lanes that may have one are overwritten when their queue entry is
         * searched */
        VF v = F_SEL(ok, WK(wk_finish)(&o, metric, veins, f1, f2), zero);
        if (n == W) F_STORE(out + i, v);
        else {
            F_STORE(os, v);
            memcpy(out + i, os, n * sizeof *os);
        }
        unsigned far = need_f2 ? 0 : M_BITS(M_AND(ok, far_m));
        if (far) {
            F_STORE(xs, x); F_STORE(ys, y); F_STORE(zs, z); F_STORE(f1s, f1); F_STORE(f2s, f2);
            for (; far; far &= far - 1) { /* padding lanes (l >= n) have x = y = z = 0 and are ok: skip them */
                int l = __builtin_ctz(far);
                if ((size_t)l >= n) break;
                int k = q.n++;
                q.x[k] = xs[l]; q.y[k] = ys[l]; q.z[k] = zs[l]; q.f1[k] = f1s[l]; q.f2[k] = f2s[l];
                q.at[k] = i + (size_t)l;
            }
            if (q.n >= W) WK(wk_flush)(&q, &c, &o, metric, need_f2, veins, out);
        }
    }
    while (q.n > 0) WK(wk_flush)(&q, &c, &o, metric, need_f2, veins, out);
}

static WK_TARGET void WK(wk_run)(const strata_worley_batch_ *a, const float *P, size_t b, size_t e, float *out) {
    const int veins = a->width > 0, need_f2 = veins || a->feature != STRATA_WORLEY_F1;
    switch (a->metric) {
    case STRATA_METRIC_MANHATTAN:
        if (veins) WK(wk_range)(a, P, b, e, out, STRATA_METRIC_MANHATTAN, 1, 1);
        else if (need_f2) WK(wk_range)(a, P, b, e, out, STRATA_METRIC_MANHATTAN, 1, 0);
        else WK(wk_range)(a, P, b, e, out, STRATA_METRIC_MANHATTAN, 0, 0);
        break;
    case STRATA_METRIC_CHEBYSHEV:
        if (veins) WK(wk_range)(a, P, b, e, out, STRATA_METRIC_CHEBYSHEV, 1, 1);
        else if (need_f2) WK(wk_range)(a, P, b, e, out, STRATA_METRIC_CHEBYSHEV, 1, 0);
        else WK(wk_range)(a, P, b, e, out, STRATA_METRIC_CHEBYSHEV, 0, 0);
        break;
    default:
        if (veins) WK(wk_range)(a, P, b, e, out, STRATA_METRIC_EUCLIDEAN, 1, 1);
        else if (need_f2) WK(wk_range)(a, P, b, e, out, STRATA_METRIC_EUCLIDEAN, 1, 0);
        else WK(wk_range)(a, P, b, e, out, STRATA_METRIC_EUCLIDEAN, 0, 0);
        break;
    }
}

#undef WK_SFX
#undef WK_TARGET
#undef W
#undef VF
#undef VI
#undef VM
#undef F_SET1
#undef F_LOAD
#undef F_LOADU
#undef F_STORE
#undef F_ADD
#undef F_SUB
#undef F_MUL
#undef F_DIV
#undef F_MIN
#undef F_MAX
#undef F_SQRT
#undef F_ABS
#undef I_SET1
#undef I_AND
#undef I_XOR
#undef I_ADD
#undef I_SUB
#undef I_SRL
#undef I_MUL
#undef CVT_IF
#undef CVTT_FI
#undef M_LT
#undef M_LE
#undef M_AND
#undef M_OR
#undef M_ANY
#undef M_BITS
#undef F_SEL
#undef I_SEL
#undef WK
#undef WK_INLINE
#endif /* WK_PASS */
