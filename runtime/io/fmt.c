/*
 * Shortest round-trip float32 formatting, and integer formatting, for the
 * text writers (runtime/io/fmt.h gives the text format).
 *
 * The method is Ulf Adams, "Ryu: fast float-to-string conversion", PLDI 2018,
 * section 3. A float v = m * 2^e has a rounding interval: the reals halfway to
 * its two neighbours, bounds included when m is even (a correctly rounding
 * reader breaks ties to even). Every decimal inside reads back as v. Scale v
 * and the two bounds by one power of ten so that they become integers (their
 * floors, remembering whether each was exact), then drop decimal digits from
 * all three while the bounds still differ after the drop, noting whether the
 * dropped digits of v were all zero; what is left has the fewest digits the
 * interval allows, and v's last dropped digit rounds it to the nearest of them.
 *
 * Where this differs from the paper: Ryu computes the three scaled floors
 * with 64-bit approximations of 5^q and 2^k / 5^q, and its section 3.3 proves
 * that the approximations give exact floors. float32 has only 254 exponents,
 * so here the floors are computed exactly with integers instead, which needs
 * no table beyond the powers of five and no precision argument:
 *   - |v| from about 4e-19 up to 2^32: m * 5^K fits in 128 bits and the scaled
 *     value is that product shifted by a power of two (exact when the
 *     shifted-out bits are zero);
 *   - smaller |v|: the same product in 192 bits;
 *   - larger |v| (v is an integer there): a 128-bit division by 5^e10.
 * The scale is also one decimal digit finer than the paper's: the interval is
 * 30 to 400 units wide, so the loop always drops at least one digit and the
 * final rounding always sees a real digit of v.
 *
 * Checked in tests/c/test_fmt.c against strtof and a brute-force search of
 * "%.{1..9}g"; a run over all 2^32 bit patterns was also made once while
 * writing it (every finite float read back to itself, and none had a shorter
 * round-trip string one digit shorter).
 */
#include "io/fmt.h"
#include <string.h>

#if !defined(__SIZEOF_INT128__)
#error "runtime/io/fmt.c needs unsigned __int128 (GCC or Clang on a 64-bit target)"
#endif
__extension__ typedef unsigned __int128 u128;

/* 5^0 .. 5^27, the powers of five below 2^64 */
static const uint64_t POW5[28] = {
    1u, 5u, 25u, 125u, 625u, 3125u, 15625u, 78125u, 390625u, 1953125u, 9765625u, 48828125u, 244140625u,
    1220703125u, 6103515625u, 30517578125u, 152587890625u, 762939453125u, 3814697265625u,
    19073486328125u, 95367431640625u, 476837158203125u, 2384185791015625u, 11920928955078125u,
    59604644775390625u, 298023223876953125u, 1490116119384765625u, 7450580596923828125u};

static const char DIGIT_PAIRS[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* floor(e * log10(2)) for |e| <= 1650 (78913 / 2^18 is log10(2) to 6 digits,
 * close enough that no integer falls between); never an integer for e != 0,
 * hence the -1 for negative e. Written without shifting a negative number. */
static int floor_log10_pow2(int e) {
    return e >= 0 ? (int)(((uint32_t)e * 78913u) >> 18) : -(int)(((uint32_t)-e * 78913u) >> 18) - 1;
}

/* floor(p / 2^s) for 0 < s < 128; *exact: the shifted-out bits are zero. */
static uint64_t shift_right(u128 p, int s, int *exact) {
    *exact = (p & (((u128)1 << s) - 1)) == 0;
    return (uint64_t)(p >> s);
}

/* floor(x * 5^K / 2^s) for 28 <= K <= 47, 0 < s < 128, x < 2^27, when the
 * result fits in 64 bits: x * 5^K needs up to 136 bits, so three 64-bit limbs. */
static uint64_t scale_tiny(uint64_t x, int K, int s, int *exact) {
    u128 t = (u128)x * POW5[K - 27]; /* < 2^27 * 5^20 < 2^74 */
    u128 a = (u128)(uint64_t)t * POW5[27], b = (u128)(uint64_t)(t >> 64) * POW5[27];
    uint64_t l0 = (uint64_t)a;
    u128 mid = (a >> 64) + (uint64_t)b;
    uint64_t l1 = (uint64_t)mid, l2 = (uint64_t)(b >> 64) + (uint64_t)(mid >> 64);
    if (s >= 64) {
        u128 hi = ((u128)l2 << 64) | l1;
        int r = s - 64;
        *exact = l0 == 0 && (r == 0 || (hi & (((u128)1 << r) - 1)) == 0);
        return (uint64_t)(hi >> r);
    }
    *exact = (l0 & ((UINT64_C(1) << s) - 1)) == 0;
    return (l0 >> s) | (l1 << (64 - s)); /* l2 and l1's high bits are zero: the result fits */
}

/* x * 2^e2 / 10^e10, floored, with *exact; the cases of the header comment. */
static uint64_t scale(uint64_t x, int e2, int e10, int *exact) {
    if (e10 > 0) {
        /* v >= 2^32 is an integer: x * 2^(e2 - e10) / 5^e10 (e2 > e10) */
        u128 n = (u128)x << (e2 - e10);
        u128 d = e10 <= 27 ? (u128)POW5[e10] : (u128)POW5[27] * POW5[e10 - 27];
        *exact = n % d == 0;
        return (uint64_t)(n / d);
    }
    int K = -e10, sh = e2 + K; /* x * 5^K * 2^(e2 + K) */
    if (K > 27) return scale_tiny(x, K, -sh, exact);
    u128 p = (u128)x * POW5[K];
    if (sh >= 0) {
        *exact = 1;
        return (uint64_t)(p << sh);
    }
    return shift_right(p, -sh, exact);
}

/* The shortest decimal digits * 10^exponent inside v's rounding interval
 * (ieee_mantissa, ieee_exponent: the fields of a finite, nonzero float). */
static uint32_t shortest(uint32_t ieee_mantissa, uint32_t ieee_exponent, int *exponent) {
    uint32_t m2;
    int e2;
    if (ieee_exponent == 0) {
        m2 = ieee_mantissa;
        e2 = 1 - 127 - 23 - 2;
    } else {
        m2 = ieee_mantissa | (1u << 23);
        e2 = (int)ieee_exponent - 127 - 23 - 2;
    }
    /* in units of 2^e2 (a quarter of v's spacing): v, the upper bound, and the
     * lower bound, which is only a quarter away when v is a power of two
     * above the smallest normal (the spacing below it is half) */
    int accept_bounds = (m2 & 1) == 0;
    uint64_t mv = 4 * (uint64_t)m2, mp = mv + 2;
    uint64_t mm = mv - 1 - (ieee_mantissa != 0 || ieee_exponent <= 1);
    /* 2^e2 / 10^e10 in [10, 100): a 3- or 4-unit interval is 30 or more wide */
    int e10 = floor_log10_pow2(e2) - 1;
    int vr_exact, vp_exact, vm_exact;
    uint64_t vr = scale(mv, e2, e10, &vr_exact);
    uint64_t vp = scale(mp, e2, e10, &vp_exact);
    uint64_t vm = scale(mm, e2, e10, &vm_exact);
    if (!accept_bounds && vp_exact) vp--; /* the upper bound itself is out */
    /* vm_tz: vm is exactly the lower bound and the bound is in; vr_tz: the
     * digits of v dropped below `last` (and the fraction below the scale)
     * are all zero */
    int vm_tz = accept_bounds && vm_exact, vr_tz = vr_exact;
    uint32_t last = 0;
    int removed = 0;
    /* two digits at a time while the bounds allow it, then one (paper, 3.2) */
    while (vp / 100 > vm / 100) {
        uint64_t r = vr % 100;
        vm_tz = vm_tz && vm % 100 == 0;
        vr_tz = vr_tz && last == 0 && r % 10 == 0;
        last = (uint32_t)(r / 10);
        vr /= 100; vp /= 100; vm /= 100;
        removed += 2;
    }
    while (vp / 10 > vm / 10) {
        vm_tz = vm_tz && vm % 10 == 0;
        vr_tz = vr_tz && last == 0;
        last = (uint32_t)(vr % 10);
        vr /= 10; vp /= 10; vm /= 10;
        removed++;
    }
    if (vm_tz) {
        /* the lower bound is in and ends in zeros: they may go as well */
        while (vm % 10 == 0) {
            vr_tz = vr_tz && last == 0;
            last = (uint32_t)(vr % 10);
            vr /= 10; vp /= 10; vm /= 10;
            removed++;
        }
    }
    if (vr_tz && last == 5 && vr % 2 == 0) last = 4; /* an exact tie: to even */
    uint64_t out = vr + ((vr == vm && !vm_tz) || last >= 5);
    *exponent = e10 + removed;
    return (uint32_t)out; /* < 10^9: the interval was over 30 units wide, a digit went */
}

static int count_digits(uint64_t v) {
    int n = 1;
    while (v >= 10000) { v /= 10000; n += 4; }
    if (v >= 100) { v /= 100; n += 2; }
    return n + (v >= 10);
}

/* Writes the n decimal digits of v to p[0..n), two at a time from the end. */
static void put_digits(char *p, uint64_t v, int n) {
    char *q = p + n;
    while (v >= 100) {
        uint64_t r = v % 100;
        v /= 100;
        q -= 2;
        memcpy(q, DIGIT_PAIRS + 2 * r, 2);
    }
    if (v >= 10) memcpy(q - 2, DIGIT_PAIRS + 2 * v, 2);
    else q[-1] = (char)('0' + v);
}

size_t strata_fmt_u64(char *buf, uint64_t v) {
    int n = count_digits(v);
    put_digits(buf, v, n);
    buf[n] = 0;
    return (size_t)n;
}

size_t strata_fmt_f32(char *buf, float v) {
    uint32_t bits;
    memcpy(&bits, &v, 4);
    char *p = buf;
    if (bits >> 31) *p++ = '-';
    uint32_t ieee_mantissa = bits & ((1u << 23) - 1), ieee_exponent = (bits >> 23) & 0xff;
    if (ieee_exponent == 0xff) ieee_mantissa = ieee_exponent = 0; /* NaN, Inf: refused by callers */
    if (ieee_exponent == 0 && ieee_mantissa == 0) {
        *p++ = '0';
        *p = 0;
        return (size_t)(p - buf);
    }
    int e;
    uint32_t d = shortest(ieee_mantissa, ieee_exponent, &e);
    while (d && d % 10 == 0) { d /= 10; e++; } /* a round-up can leave a zero */
    int n = count_digits(d);
    int x = e + n - 1; /* decimal exponent of the leading digit */
    if (x < -4 || x > 8) {
        /* d.ddde-XX, as "%g" */
        put_digits(p + 1, d, n);
        p[0] = p[1];
        if (n > 1) { p[1] = '.'; p += n + 1; }
        else p += 1;
        *p++ = 'e';
        *p++ = x < 0 ? '-' : '+';
        unsigned ax = (unsigned)(x < 0 ? -x : x); /* at most 45 */
        memcpy(p, DIGIT_PAIRS + 2 * ax, 2);
        p += 2;
    } else if (e >= 0) {
        /* an integer: digits and zeros (at most 9 characters) */
        put_digits(p, d, n);
        memset(p + n, '0', (size_t)e);
        p += n + e;
    } else if (x >= 0) {
        /* x + 1 digits, the point, the rest */
        put_digits(p + 1, d, n);
        memmove(p, p + 1, (size_t)x + 1);
        p[x + 1] = '.';
        p += n + 1;
    } else {
        /* 0.000ddd */
        int zeros = -x - 1;
        p[0] = '0';
        p[1] = '.';
        memset(p + 2, '0', (size_t)zeros);
        put_digits(p + 2 + zeros, d, n);
        p += 2 + zeros + n;
    }
    *p = 0;
    return (size_t)(p - buf);
}
