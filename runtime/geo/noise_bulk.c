/* Batched gradient noise: Perlin's improved noise (K. Perlin, "Improving
 * Noise", SIGGRAPH 2002) and 3D simplex noise (S. Gustavson, "Simplex noise
 * demystified", 2005) over blocks of points in structure-of-arrays form, W
 * samples per step (W = 4 with SSE2, 8 with AVX2, 16 with AVX-512F + DQ), the
 * widest path the CPU has, chosen at run time (the same levels and cap as
 * noise_worley_simd.c).
 *
 * Why: the scalar functions (noise.c, noise_simplex.c) spend most of their
 * time in the 64-bit lattice hash (20 multiplies per perlin sample) and in the
 * branches of the gradient switch and of simplex's tetrahedron ranking, which
 * random points mispredict. Here every lane is one sample: the hash runs on
 * 64-bit lanes, the gradient is chosen by selects and sign flips, the
 * tetrahedron by masks. Written once with GCC's vector extensions and
 * compiled per instruction set (the file includes itself, GB_PASS 1, 2, 3),
 * so the compiler lowers the same source to each.
 *
 * Bit-identical to strata_noise_perlin / strata_noise_simplex
 * (tests/c/test_noise.c checks every path against them):
 *  - the same IEEE single-precision operations in the same order, element
 *    by element (no FMA: -ffp-contract=off, no fused builtin);
 *  - floorf as truncate, one down where that rounded up, and the sign of the
 *    input put back (floorf(-0) is -0, and x - floor(x) must see it);
 *  - the gradient (noise.h's strata_noise_grad12) as a + b with a, b picked
 *    and negated by the hash's remainder mod 12: -x + y, x - y and -x - y
 *    are exactly (-x) + y, x + (-y) and (-x) + (-y) in IEEE arithmetic;
 *  - a simplex corner outside its kernel is +0, as the scalar "return 0".
 * Lanes the vector form cannot take exactly (|coordinate| > 2^29, where the
 * skewed simplex coordinate could pass 2^31, or NaN) are recomputed by the
 * scalar function afterwards, so the result is equal for every input. */
#ifndef GB_PASS
/* every function taking or returning a vector is static and always inlined
 * into its own pass, so no vector crosses an ABI boundary */
#pragma GCC diagnostic ignored "-Wpsabi"

#define STRATA_NOISE_INTERNAL
#include "geo/noise.h"
#include <math.h>
#include <string.h>

/* past this the vector floor (int32 truncation) is not exact for simplex's skewed coordinates */
#define GB_VMAX 536870912.0f

#define GB_CAT2(a, b) a##_##b
#define GB_CAT(a, b) GB_CAT2(a, b)

/* noise.h's strata_noise_corner_hash, split by stage (x, then y, then z) so
 * the corners of a cell share their x and (x, y) stages */
#define GB_K0 0x9E3779B97F4A7C15ULL
#define GB_KX 0xFF51AFD7ED558CCDULL
#define GB_M1 0xC4CEB9FE1A85EC53ULL
#define GB_KY 0x9E3779B185EBCA87ULL
#define GB_M2 0xFF51AFD7ED558CCDULL
#define GB_KZ 0xC2B2AE3D27D4EB4FULL

#if defined(__x86_64__) && defined(__GNUC__)
#define GB_PASS 1
#include "noise_bulk.c"
#undef GB_PASS
#define GB_PASS 2
#include "noise_bulk.c"
#undef GB_PASS
#define GB_PASS 3
#include "noise_bulk.c"
#undef GB_PASS

/* the worley level (its cap included), with AVX-512 only where DQ's 64-bit
 * multiply is there too */
static int gb_level(void) {
    int l = strata_noise_worley_simd_level_(-1);
    if (l >= 3 && !__builtin_cpu_supports("avx512dq")) l = 2;
    return l;
}
#define GB_HAVE_VECTOR 1
#else
#define GB_HAVE_VECTOR 0
#endif

#if GB_HAVE_VECTOR
/* the lanes the vector form does not take: the scalar function there */
static void gb_fix(float (*fn)(uint64_t, float, float, float), uint64_t seed, const float *x, const float *y,
                   const float *z, size_t n, float *out) {
    for (size_t i = 0; i < n; i++)
        if (!(fabsf(x[i]) <= GB_VMAX && fabsf(y[i]) <= GB_VMAX && fabsf(z[i]) <= GB_VMAX))
            out[i] = fn(seed, x[i], y[i], z[i]);
}
#endif

void strata_noise_perlin_soa_(uint64_t seed, const float *x, const float *y, const float *z, size_t n, float *out) {
#if GB_HAVE_VECTOR
    switch (gb_level()) {
    case 3: GB_CAT(gb_perlin, avx512)(seed, x, y, z, n, out); gb_fix(strata_noise_perlin, seed, x, y, z, n, out); return;
    case 2: GB_CAT(gb_perlin, avx2)(seed, x, y, z, n, out); gb_fix(strata_noise_perlin, seed, x, y, z, n, out); return;
    case 1: GB_CAT(gb_perlin, sse2)(seed, x, y, z, n, out); gb_fix(strata_noise_perlin, seed, x, y, z, n, out); return;
    default: break;
    }
#endif
    for (size_t i = 0; i < n; i++) out[i] = strata_noise_perlin(seed, x[i], y[i], z[i]);
}

void strata_noise_simplex_soa_(uint64_t seed, const float *x, const float *y, const float *z, size_t n, float *out) {
#if GB_HAVE_VECTOR
    switch (gb_level()) {
    case 3: GB_CAT(gb_simplex, avx512)(seed, x, y, z, n, out); gb_fix(strata_noise_simplex, seed, x, y, z, n, out); return;
    case 2: GB_CAT(gb_simplex, avx2)(seed, x, y, z, n, out); gb_fix(strata_noise_simplex, seed, x, y, z, n, out); return;
    case 1: GB_CAT(gb_simplex, sse2)(seed, x, y, z, n, out); gb_fix(strata_noise_simplex, seed, x, y, z, n, out); return;
    default: break;
    }
#endif
    for (size_t i = 0; i < n; i++) out[i] = strata_noise_simplex(seed, x[i], y[i], z[i]);
}

#else /* GB_PASS: the kernels, once per instruction set */

#if GB_PASS == 1
#define GB_SFX sse2
#define GB_TARGET
#define W 4
#elif GB_PASS == 2
#define GB_SFX avx2
#define GB_TARGET __attribute__((target("avx2")))
#define W 8
#else
#define GB_SFX avx512
#define GB_TARGET __attribute__((target("avx512f,avx512dq")))
#define W 16
#endif

#define GB(name) GB_CAT(name, GB_SFX)
#define GB_INLINE GB_TARGET __attribute__((always_inline))
#define VF GB(gb_vf)
#define VI GB(gb_vi)
#define VU GB(gb_vu)
#define VQ GB(gb_vq)
#define VS GB(gb_vs)

typedef float VF __attribute__((vector_size(4 * W)));
typedef int32_t VI __attribute__((vector_size(4 * W)));
typedef uint32_t VU __attribute__((vector_size(4 * W)));
typedef uint64_t VQ __attribute__((vector_size(8 * W)));
typedef int64_t VS __attribute__((vector_size(8 * W)));

/* masks are all-ones / zero lanes. 64-bit lane vectors go by pointer: with
 * AVX-512 they are 128-byte aligned, and GCC notes a psABI change for every
 * such argument even of an inlined function */
static inline GB_INLINE VF GB(gb_self)(VI m, VF a, VF b) { return (VF)(((VI)a & m) | ((VI)b & ~m)); }
static inline GB_INLINE VQ GB(gb_selq)(VI m, const VQ *a, const VQ *b) {
    VQ mq = (VQ)__builtin_convertvector(m, VS); /* sign-extended: all-ones 64-bit lanes */
    return (*a & mq) | (*b & ~mq);
}
static inline GB_INLINE VQ GB(gb_widen)(VI v) { return __builtin_convertvector((VU)v, VQ); } /* (uint64_t)(uint32_t) */

/* floorf, exactly, for |x| < 2^31: truncate, one down where that rounded up,
 * and x's sign on a zero result (floorf(-0) = -0) */
static inline GB_INLINE void GB(gb_floor)(VF x, VI *ix, VF *fx) {
    VI t = __builtin_convertvector(x, VI);
    t += (VI)(x < __builtin_convertvector(t, VF)); /* -1 where true */
    *ix = t;
    *fx = (VF)((VI)__builtin_convertvector(t, VF) | ((VI)x & ((VI){0} + INT32_MIN)));
}

/* the hash's stages (strata_noise_corner_hash) */
static inline GB_INLINE VQ GB(gb_hx)(const VQ *h0, const VQ *px) {
    VQ h = *h0 ^ *px;
    return (h ^ (h >> 29)) * GB_M1;
}
static inline GB_INLINE VQ GB(gb_hy)(const VQ *hp, const VQ *py) {
    VQ h = *hp ^ *py;
    return (h ^ (h >> 32)) * GB_M2;
}
static inline GB_INLINE VU GB(gb_hz)(const VQ *hp, const VQ *pz) {
    VQ h = *hp ^ *pz;
    h = (h ^ (h >> 29)) * GB_M1;
    return __builtin_convertvector(h >> 32, VU);
}

/* strata_noise_grad12 without the switch: cases 0-3 pick (x, y), 4-7 (x, z),
 * 8-11 (y, z); bit 0 of the case negates the first, bit 1 the second */
static inline GB_INLINE VF GB(gb_grad)(VU h, VF x, VF y, VF z) {
    VU r = h % 12u;
    VF a = GB(gb_self)((VI)(r < 8u), x, y);
    VF b = GB(gb_self)((VI)(r < 4u), y, z);
    a = (VF)((VI)a ^ (VI)((r & 1u) << 31));
    b = (VF)((VI)b ^ (VI)((r & 2u) << 30));
    return a + b;
}

static inline GB_INLINE VF GB(gb_fade)(VF t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }
static inline GB_INLINE VF GB(gb_lerp)(VF t, VF a, VF b) { return a + t * (b - a); }

/* strata_noise_perlin for W samples */
static inline GB_INLINE VF GB(gb_perlin1)(uint64_t seed0, VF x, VF y, VF z) {
    const VQ h0 = (VQ){0} + seed0;
    VI X, Y, Z;
    VF fx, fy, fz;
    GB(gb_floor)(x, &X, &fx);
    GB(gb_floor)(y, &Y, &fy);
    GB(gb_floor)(z, &Z, &fz);
    x -= fx; y -= fy; z -= fz;
    VF u = GB(gb_fade)(x), v = GB(gb_fade)(y), w = GB(gb_fade)(z);
    VQ px0 = GB(gb_widen)(X) * GB_KX, px1 = GB(gb_widen)(X + 1) * GB_KX;
    VQ py0 = GB(gb_widen)(Y) * GB_KY, py1 = GB(gb_widen)(Y + 1) * GB_KY;
    VQ pz0 = GB(gb_widen)(Z) * GB_KZ, pz1 = GB(gb_widen)(Z + 1) * GB_KZ;
    VQ hx0 = GB(gb_hx)(&h0, &px0), hx1 = GB(gb_hx)(&h0, &px1);
    VQ h00 = GB(gb_hy)(&hx0, &py0), h10 = GB(gb_hy)(&hx1, &py0), h01 = GB(gb_hy)(&hx0, &py1), h11 = GB(gb_hy)(&hx1, &py1);
    VF x1 = x - 1.0f, y1 = y - 1.0f, z1 = z - 1.0f;
    VF n000 = GB(gb_grad)(GB(gb_hz)(&h00, &pz0), x, y, z);
    VF n100 = GB(gb_grad)(GB(gb_hz)(&h10, &pz0), x1, y, z);
    VF n010 = GB(gb_grad)(GB(gb_hz)(&h01, &pz0), x, y1, z);
    VF n110 = GB(gb_grad)(GB(gb_hz)(&h11, &pz0), x1, y1, z);
    VF n001 = GB(gb_grad)(GB(gb_hz)(&h00, &pz1), x, y, z1);
    VF n101 = GB(gb_grad)(GB(gb_hz)(&h10, &pz1), x1, y, z1);
    VF n011 = GB(gb_grad)(GB(gb_hz)(&h01, &pz1), x, y1, z1);
    VF n111 = GB(gb_grad)(GB(gb_hz)(&h11, &pz1), x1, y1, z1);
    VF r = GB(gb_lerp)(w, GB(gb_lerp)(v, GB(gb_lerp)(u, n000, n100), GB(gb_lerp)(u, n010, n110)),
                       GB(gb_lerp)(v, GB(gb_lerp)(u, n001, n101), GB(gb_lerp)(u, n011, n111)));
    const VF one = (VF){0} + 1.0f;
    r = GB(gb_self)((VI)(r > one), one, r);
    return GB(gb_self)((VI)(r < -one), -one, r);
}

/* one simplex corner: (r0^2 - d^2)^4 (g . d), +0 outside the kernel */
static inline GB_INLINE VF GB(gb_corner)(VU h, VF x, VF y, VF z) {
    VF t = 0.5f - x * x - y * y - z * z;
    VF t2 = t * t;
    VF c = t2 * t2 * GB(gb_grad)(h, x, y, z);
    return (VF)((VI)c & (VI)(t > 0.0f));
}

/* strata_noise_simplex for W samples */
static inline GB_INLINE VF GB(gb_simplex1)(uint64_t seed0, VF x, VF y, VF z) {
    const VQ h0 = (VQ){0} + seed0;
    const float F3 = 1.0f / 3.0f, G3 = 1.0f / 6.0f;
    VF s = (x + y + z) * F3;
    VF xs = x + s, ys = y + s, zs = z + s;
    VI i, j, k;
    VF fi, fj, fk;
    GB(gb_floor)(xs, &i, &fi);
    GB(gb_floor)(ys, &j, &fj);
    GB(gb_floor)(zs, &k, &fk);
    VF a = xs - fi, b = ys - fj, c = zs - fk;
    VF t = (a + b + c) * G3;
    VF x0 = a - t, y0 = b - t, z0 = c - t;
    /* noise_simplex.c's ranking as masks: the six orders of (x0, y0, z0) */
    VI xy = (VI)(x0 >= y0), yz = (VI)(y0 >= z0), xz = (VI)(x0 >= z0);
    VI i1 = xy & (yz | xz), j1 = ~xy & yz, k1 = ~(i1 | j1);
    VI i2 = xy | (yz & xz), j2 = ~xy | yz, k2 = ~(i2 & j2);
    const VI one = (VI)((VF){0} + 1.0f);
    VF x1 = x0 - (VF)(i1 & one) + G3, y1 = y0 - (VF)(j1 & one) + G3, z1 = z0 - (VF)(k1 & one) + G3;
    VF x2 = x0 - (VF)(i2 & one) + 2 * G3, y2 = y0 - (VF)(j2 & one) + 2 * G3, z2 = z0 - (VF)(k2 & one) + 2 * G3;
    VF x3 = x0 - 1.0f + 3 * G3, y3 = y0 - 1.0f + 3 * G3, z3 = z0 - 1.0f + 3 * G3;
    /* the corners' hashes: (i, j, k), (i + i1, ...), (i + i2, ...), (i + 1, j + 1, k + 1);
     * the masks are -1 where the step is 1 */
    VQ px0 = GB(gb_widen)(i) * GB_KX, px1 = GB(gb_widen)(i + 1) * GB_KX;
    VQ py0 = GB(gb_widen)(j) * GB_KY, py1 = GB(gb_widen)(j + 1) * GB_KY;
    VQ pz0 = GB(gb_widen)(k) * GB_KZ, pz1 = GB(gb_widen)(k + 1) * GB_KZ;
    VQ hx0 = GB(gb_hx)(&h0, &px0), hx1 = GB(gb_hx)(&h0, &px1);
    VQ h = GB(gb_hy)(&hx0, &py0);
    VU c0 = GB(gb_hz)(&h, &pz0);
    VQ sx = GB(gb_selq)(i1, &hx1, &hx0), sy = GB(gb_selq)(j1, &py1, &py0), sz = GB(gb_selq)(k1, &pz1, &pz0);
    h = GB(gb_hy)(&sx, &sy);
    VU c1 = GB(gb_hz)(&h, &sz);
    sx = GB(gb_selq)(i2, &hx1, &hx0); sy = GB(gb_selq)(j2, &py1, &py0); sz = GB(gb_selq)(k2, &pz1, &pz0);
    h = GB(gb_hy)(&sx, &sy);
    VU c2 = GB(gb_hz)(&h, &sz);
    h = GB(gb_hy)(&hx1, &py1);
    VU c3 = GB(gb_hz)(&h, &pz1);
    VF n = GB(gb_corner)(c0, x0, y0, z0) + GB(gb_corner)(c1, x1, y1, z1) + GB(gb_corner)(c2, x2, y2, z2) +
           GB(gb_corner)(c3, x3, y3, z3);
    VF v = 76.0f * n; /* noise_simplex.c's SIMPLEX_SCALE */
    VF onef = (VF)one;
    v = GB(gb_self)((VI)(v < -onef), -onef, v);
    return GB(gb_self)((VI)(v > onef), onef, v);
}

/* out[i] = f(seed, x[i], y[i], z[i]) for i < n, W at a time; the tail padded with zeros */
#define GB_DRIVER(NAME, KERNEL)                                                                                        \
    static GB_TARGET void GB(NAME)(uint64_t seed, const float *x, const float *y, const float *z, size_t n,          \
                                   float *out) {                                                                       \
        const uint64_t h0 = seed ^ GB_K0;                                                                              \
        size_t i = 0;                                                                                                  \
        for (; i + W <= n; i += W) {                                                                                   \
            VF vx, vy, vz;                                                                                             \
            memcpy(&vx, x + i, sizeof vx);                                                                             \
            memcpy(&vy, y + i, sizeof vy);                                                                             \
            memcpy(&vz, z + i, sizeof vz);                                                                             \
            VF r = KERNEL(h0, vx, vy, vz);                                                                             \
            memcpy(out + i, &r, sizeof r);                                                                             \
        }                                                                                                              \
        if (i < n) {                                                                                                   \
            float tx[W] = {0}, ty[W] = {0}, tz[W] = {0}, to[W];                                                        \
            memcpy(tx, x + i, (n - i) * sizeof *x);                                                                    \
            memcpy(ty, y + i, (n - i) * sizeof *y);                                                                    \
            memcpy(tz, z + i, (n - i) * sizeof *z);                                                                    \
            VF vx, vy, vz;                                                                                             \
            memcpy(&vx, tx, sizeof vx);                                                                                \
            memcpy(&vy, ty, sizeof vy);                                                                                \
            memcpy(&vz, tz, sizeof vz);                                                                                \
            VF r = KERNEL(h0, vx, vy, vz);                                                                             \
            memcpy(to, &r, sizeof r);                                                                                  \
            memcpy(out + i, to, (n - i) * sizeof *out);                                                                \
        }                                                                                                              \
    }
GB_DRIVER(gb_perlin, GB(gb_perlin1))
GB_DRIVER(gb_simplex, GB(gb_simplex1))
#undef GB_DRIVER

#undef GB_SFX
#undef GB_TARGET
#undef W
#undef GB
#undef GB_INLINE
#undef VF
#undef VI
#undef VU
#undef VQ
#undef VS
#endif /* GB_PASS */
