/* Number formatting (runtime/io/fmt.h): every float32 formatted by
 * strata_fmt_f32 reads back with strtof to the same bits, is never longer
 * than "%.9g", has the fewest significant digits any round-trip string has,
 * and follows the documented notation; strata_fmt_u64 matches "%llu". */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/fmt.h"
#include <float.h>
#include <locale.h>
#include <stdlib.h>
#include <string.h>

static uint32_t bits_of(float v) {
    uint32_t b;
    memcpy(&b, &v, 4);
    return b;
}

static float float_of(uint32_t b) {
    float v;
    memcpy(&v, &b, 4);
    return v;
}

static int reads_back(const char *s, uint32_t bits) {
    char *end;
    float r = strtof(s, &end);
    return *end == 0 && bits_of(r) == bits;
}

/* Significant digits of a decimal string: the mantissa without sign, point,
 * leading or trailing zeros ("0.0250" and "2.5e-02" have 2). Also gives the
 * digits as an integer and the decimal exponent of the last one. */
static int significant_digits(const char *s, unsigned long long *digits, int *last_exponent) {
    unsigned long long d = 0;
    int frac = 0, in_frac = 0, exp10 = 0;
    if (*s == '-') s++;
    for (; *s && *s != 'e'; s++) {
        if (*s == '.') { in_frac = 1; continue; }
        d = d * 10 + (unsigned long long)(*s - '0');
        if (in_frac) frac++;
    }
    if (*s == 'e') exp10 = atoi(s + 1);
    int e = exp10 - frac, n = 0;
    while (d && d % 10 == 0) { d /= 10; e++; }
    for (unsigned long long t = d; t; t /= 10) n++;
    if (digits) *digits = d;
    if (last_exponent) *last_exponent = e;
    return n ? n : 1;
}

/* Whether some decimal with one significant digit fewer than s reads back to
 * bits: the rounding interval is one range holding s's value, so if any such
 * decimal is in it, one of the two around s's value is. */
static int one_digit_shorter_exists(const char *s, uint32_t bits) {
    unsigned long long d;
    int e, n = significant_digits(s, &d, &e);
    if (n < 2) return 0;
    char c[64];
    const char *sign = *s == '-' ? "-" : "";
    snprintf(c, sizeof c, "%s%llue%d", sign, d / 10, e + 1);
    if (reads_back(c, bits)) return 1;
    snprintf(c, sizeof c, "%s%llue%d", sign, d / 10 + 1, e + 1);
    return reads_back(c, bits);
}

/* The documented notation: plain while the leading digit's exponent is
 * -4..8, else d[.ddd]e<sign>dd; no trailing zeros after a point. */
static int notation_ok(const char *s) {
    const char *m = *s == '-' ? s + 1 : s, *e = strchr(m, 'e'), *dot = strchr(m, '.');
    size_t mlen = e ? (size_t)(e - m) : strlen(m);
    if (dot && (size_t)(dot - m) < mlen && (m[mlen - 1] == '0' || m[mlen - 1] == '.')) return 0;
    unsigned long long d;
    int last, n = significant_digits(s, &d, &last);
    if (d == 0) return strcmp(m, "0") == 0;
    int x = last + n - 1;
    if (x < -4 || x > 8) {
        if (!e || (e[1] != '-' && e[1] != '+') || strlen(e + 2) != 2) return 0;
        return dot ? dot == m + 1 : mlen == 1;
    }
    return e == NULL;
}

static int check_count, check_failures;

/* Level 0: reads back; 1: and no shorter string does; 2: and no longer than
 * "%.9g", in the documented notation. */
static void check_value(uint32_t bits, int level) {
    if (((bits >> 23) & 0xff) == 0xff) return; /* NaN, Inf */
    float v = float_of(bits);
    char buf[STRATA_FMT_F32_MAX + 8];
    memset(buf, 'x', sizeof buf);
    size_t n = strata_fmt_f32(buf, v);
    int ok = n < STRATA_FMT_F32_MAX && buf[n] == 0 && strlen(buf) == n && reads_back(buf, bits);
    if (ok && level >= 1) ok = !one_digit_shorter_exists(buf, bits);
    if (ok && level >= 2) {
        char g[32];
        snprintf(g, sizeof g, "%.9g", (double)v);
        ok = n <= strlen(g) && notation_ok(buf);
    }
    check_count++;
    if (!ok && check_failures++ < 10)
        fprintf(stderr, "fmt_f32(%08x = %.9g) = '%s' (length %zu): wrong\n", (unsigned)bits, (double)v, buf, n);
}

static void test_examples(void) {
    struct { float v; const char *text; } cases[] = {
        {0.0f, "0"}, {-0.0f, "-0"}, {1.0f, "1"}, {100.0f, "100"}, {0.25f, "0.25"}, {-12.5f, "-12.5"},
        {0.1f, "0.1"}, {1e-7f, "1e-07"}, {3.4028235e38f, "3.4028235e+38"}, {-3.4028235e38f, "-3.4028235e+38"},
        {FLT_MIN, "1.1754944e-38"}, {1.4e-45f, "1e-45"}, {1e9f, "1e+09"}, {123456792.0f, "123456790"},
        {0.0001f, "0.0001"}, {0.00001f, "1e-05"}, {16777216.0f, "16777216"}, {2.0f / 3.0f, "0.6666667"},
        {1e10f, "1e+10"}, {33554432.0f, "33554432"}, {1.5f, "1.5"}, {0.3f, "0.3"}, {1024.125f, "1024.125"},
        {-0.000123f, "-0.000123"}, {5e-5f, "5e-05"}, {12345678.0f, "12345678"}, {1.17549421e-38f, "1.1754942e-38"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char buf[STRATA_FMT_F32_MAX];
        size_t n = strata_fmt_f32(buf, cases[i].v);
        int ok = strcmp(buf, cases[i].text) == 0 && n == strlen(cases[i].text);
        if (!ok) fprintf(stderr, "fmt_f32(%.9g) = '%s', expected '%s'\n", (double)cases[i].v, buf, cases[i].text);
        CHECK(ok);
        check_value(bits_of(cases[i].v), 2);
    }
    /* not numbers in any strata file: never "nan" or "inf" */
    char buf[STRATA_FMT_F32_MAX];
    strata_fmt_f32(buf, NAN);
    CHECK(strcmp(buf, "0") == 0);
    strata_fmt_f32(buf, INFINITY);
    CHECK(strcmp(buf, "0") == 0);
}

/* Powers of two (the asymmetric intervals), the subnormals near both ends
 * and a stride through the rest, the neighbours of powers of ten (where the
 * notation switches), and the largest floats. */
static void test_special_ranges(void) {
    for (uint32_t e = 0; e < 255; e++)
        for (uint32_t sign = 0; sign < 2; sign++) {
            uint32_t b = sign << 31 | e << 23;
            if (b & 0x7fffffff) check_value(b, 2);
            check_value(b + 1, 2);
            if (e) check_value(b - 1, 2);
        }
    for (uint32_t m = 1; m < (1u << 23); m += m < 70000 ? 1 : m > (1u << 23) - 70000 ? 1 : 97) check_value(m, 1);
    for (int k = -45; k <= 38; k++) {
        char s[32];
        snprintf(s, sizeof s, "1e%d", k);
        float p = strtof(s, NULL);
        uint32_t b = bits_of(p);
        for (int d = -3; d <= 3; d++) check_value(b + (uint32_t)d, 2);
    }
    for (uint32_t b = 0x7f7fffff - 5000; b <= 0x7f7fffff; b++) check_value(b, 1);
}

/* Random bit patterns from the counter-based generator (NaN and Inf skipped),
 * and, for a sample, a brute-force search for the fewest digits "%.Ng" needs. */
static void test_random(void) {
    const uint64_t n = 3000000; /* about 2.99 million finite */
    int brute_failures = 0;
    for (uint64_t i = 0; i < n; i++) {
        uint32_t b = strata_rng_u32(13, 1, i);
        if (((b >> 23) & 0xff) == 0xff) continue;
        check_value(b, i % 16 == 0 ? 2 : i % 4 == 0);
        if (i % 300 == 0) {
            float v = float_of(b);
            int brute = 9;
            for (int p = 1; p <= 9; p++) {
                char g[40];
                snprintf(g, sizeof g, "%.*g", p, (double)v);
                if (reads_back(g, b)) { brute = p; break; }
            }
            char buf[STRATA_FMT_F32_MAX];
            strata_fmt_f32(buf, v);
            if (significant_digits(buf, NULL, NULL) > brute && brute_failures++ < 10)
                fprintf(stderr, "fmt_f32(%.9g) = '%s': %%.%dg is shorter\n", (double)v, buf, brute);
        }
    }
    CHECK(brute_failures == 0);
    /* float values typical of meshes: coordinates on a grid and noisy ones */
    for (int i = 0; i < 200000; i++) {
        float grid = (float)(i - 100000) * 0.01f, noisy = strata_rng_float(5, 2, (uint64_t)i) * 2000.0f - 1000.0f;
        check_value(bits_of(grid), i % 8 == 0 ? 2 : 1);
        check_value(bits_of(noisy), i % 8 == 0 ? 2 : 1);
    }
}

static void test_locale(void) {
    if (!setlocale(LC_NUMERIC, "de_DE.UTF-8")) {
        printf("skip: de_DE.UTF-8 locale not installed\n");
        return;
    }
    char buf[STRATA_FMT_F32_MAX];
    strata_fmt_f32(buf, -12.5f);
    setlocale(LC_NUMERIC, "C");
    CHECK(strcmp(buf, "-12.5") == 0);
}

static void test_u64(void) {
    int failures = 0;
    uint64_t p = 1;
    for (int k = 0; k <= 20; k++) {
        uint64_t vals[3] = {p - 1, p, p + 1};
        for (int j = 0; j < 3; j++) {
            char a[STRATA_FMT_U64_MAX], b[32];
            size_t n = strata_fmt_u64(a, vals[j]);
            snprintf(b, sizeof b, "%llu", (unsigned long long)vals[j]);
            if ((strcmp(a, b) != 0 || n != strlen(b)) && failures++ < 10) fprintf(stderr, "fmt_u64: '%s' != '%s'\n", a, b);
        }
        if (k < 19) p *= 10;
        else p = UINT64_MAX - 1;
    }
    for (uint64_t i = 0; i < 1000000; i++) {
        strata_rng_out r = strata_philox(7, 3, i);
        uint64_t v = ((uint64_t)r.v[0] << 32 | r.v[1]) >> (r.v[2] % 64);
        char a[STRATA_FMT_U64_MAX], b[32];
        size_t n = strata_fmt_u64(a, v);
        snprintf(b, sizeof b, "%llu", (unsigned long long)v);
        if ((strcmp(a, b) != 0 || n != strlen(b)) && failures++ < 10) fprintf(stderr, "fmt_u64: '%s' != '%s'\n", a, b);
    }
    CHECK(failures == 0);
}

int main(void) {
    double t0 = strata_now();
    test_examples();
    test_special_ranges();
    test_random();
    printf("%d floats checked in %.2f s\n", check_count, strata_now() - t0);
    CHECK(check_failures == 0);
    test_locale();
    test_u64();
    return test_finish();
}
