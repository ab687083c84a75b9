/* Core: hashing, counter RNG, parallel loop, buffers, allocation failures. */
#include "testutil.h"
#include "core/core.h"
#include "bridge/vdb.h"
#include <stdlib.h>
#include <string.h>

typedef struct sq { double *out; } sq;
static strata_status square_range(void *u, size_t b, size_t e) {
    sq *s = u;
    for (size_t i = b; i < e; i++) s->out[i] = strata_rng_double(42, 7, i) * (double)i;
    return STRATA_OK;
}
static strata_status fail_at_500(void *u, size_t b, size_t e) {
    (void)u;
    return (b <= 500 && 500 < e) || b > 900 ? STRATA_ERR_INVALID : STRATA_OK;
}

/* XXH64 known answers for lengths on both sides of every branch of the
 * algorithm (the < 32-byte tail-only path, exactly one and just over one
 * 32-byte stripe, the 8/4/1-byte tail steps) and a multi-megabyte input.
 * Byte i of the input is ((i * 2654435761) >> 24) & 0xff, computed in 64 bits
 * (Knuth's multiplicative hash: every byte value occurs, no short period).
 * The answers were computed by the reference C library (libxxhash 0.8.1,
 * through Debian's python3-xxhash: xxhash.xxh64(data, seed).intdigest(); the
 * seed-0 column agrees with `xxhsum -H1`), not by strata's own code. */
#define KAT_BIG (3u * 1024 * 1024 + 5)
#define KAT_SEED 0x0123456789abcdefULL
static const struct { size_t len; uint64_t seed0, seeded; } xxh64_kat[] = {
    {0, 0xef46db3751d8e999ULL, 0x51e24c0e9077a48cULL},
    {1, 0xe934a84adb052768ULL, 0xaffd9d6bd53cf137ULL},
    {14, 0x65ef9f2cde8f47f3ULL, 0xd2babfe820441da4ULL},
    {31, 0x4071dd1310fa5da9ULL, 0x5a6c2b69cdf25e6cULL},
    {32, 0x13ee8a64346f0691ULL, 0x80fff6f15b64e647ULL},
    {33, 0xf75619499e2e2e99ULL, 0xc440d3c3dac58e8dULL},
    {63, 0x63a89bd4f10c9d1eULL, 0x37644eed82feeb92ULL},
    {64, 0xfb24d94de825912fULL, 0x605ee40597ac02b9ULL},
    {100, 0x8a5b7a72e578e053ULL, 0xffd6b0a93daf6bd3ULL},
    {1000, 0x8420addb9882cc1bULL, 0x42957e771ee2ea52ULL},
    {KAT_BIG, 0xdbdc62873e2ed44eULL, 0xc6df2dbdd6d12b2fULL},
};

/* Feeds data to the streaming hasher in pieces of 1, 2, 3, 5, 7, 11, 13, 31,
 * 32, 33, 64, 4099 bytes, over and over: pieces that fill the 32-byte stripe
 * buffer partly, exactly, and that cross several stripes at once. */
static uint64_t hash_in_pieces(const unsigned char *data, size_t len, uint64_t seed) {
    static const size_t piece[] = {1, 2, 3, 5, 7, 11, 13, 31, 32, 33, 64, 4099};
    strata_hasher h;
    strata_hash_init(&h, seed);
    size_t at = 0;
    for (size_t k = 0; at < len; k++) {
        size_t n = piece[k % (sizeof piece / sizeof piece[0])];
        if (n > len - at) n = len - at;
        strata_hash_update(&h, data + at, n);
        at += n;
    }
    return strata_hash_final(&h);
}

static void test_xxh64_reference(void) {
    unsigned char *buf = malloc(KAT_BIG);
    CHECK(buf != NULL);
    if (!buf) return;
    for (size_t i = 0; i < KAT_BIG; i++) buf[i] = (unsigned char)((((uint64_t)i * 2654435761u) >> 24) & 0xff);
    for (size_t k = 0; k < sizeof xxh64_kat / sizeof xxh64_kat[0]; k++) {
        size_t n = xxh64_kat[k].len;
        uint64_t one0 = strata_hash_bytes(buf, n, 0), one1 = strata_hash_bytes(buf, n, KAT_SEED);
        uint64_t str0 = hash_in_pieces(buf, n, 0), str1 = hash_in_pieces(buf, n, KAT_SEED);
        if (one0 != xxh64_kat[k].seed0 || str0 != xxh64_kat[k].seed0 || one1 != xxh64_kat[k].seeded ||
            str1 != xxh64_kat[k].seeded)
            fprintf(stderr, "XXH64 of %zu bytes: one-shot %016llx/%016llx, streamed %016llx/%016llx\n", n,
                    (unsigned long long)one0, (unsigned long long)one1, (unsigned long long)str0,
                    (unsigned long long)str1);
        CHECK(one0 == xxh64_kat[k].seed0);
        CHECK(str0 == xxh64_kat[k].seed0);
        CHECK(one1 == xxh64_kat[k].seeded);
        CHECK(str1 == xxh64_kat[k].seeded);
    }
    /* the finaliser reads a snapshot: hashing on after a final changes nothing before it */
    strata_hasher h;
    strata_hash_init(&h, KAT_SEED);
    strata_hash_update(&h, buf, 33);
    uint64_t at33 = strata_hash_final(&h);
    strata_hash_update(&h, buf + 33, 67);
    CHECK(at33 == xxh64_kat[5].seeded && strata_hash_final(&h) == xxh64_kat[8].seeded);
    free(buf);
}

/* A hash that cannot be computed is a status with a message, never a
 * made-up value such as 0 (which a cache key could not tell from a real one). */
static void test_hash_failures(strata_context *ctx) {
    strata_geo *g = test_cube(ctx);
    CHECK(g != NULL);
    if (!g) return;
    uint64_t ok = 0, got = 1;
    CHECK_OK(ctx, strata_geo_hash(ctx, g, &ok));
    /* the attribute sort's scratch array is the hash's one allocation */
    strata_clear_error(ctx);
    strata_alloc_fail_from(1);
    strata_status s = strata_geo_hash(ctx, g, &got);
    strata_alloc_fail_after(0);
    CHECK(s == STRATA_ERR_NOMEM && strata_last_status(ctx) == STRATA_ERR_NOMEM);
    CHECK(strstr(strata_last_error(ctx), "geo.hash") != NULL);
    CHECK(got == 0);
    uint64_t again = 0;
    CHECK_OK(ctx, strata_geo_hash(ctx, g, &again));
    CHECK(again == ok);
    strata_clear_error(ctx);
    CHECK(strata_geo_hash(ctx, NULL, &got) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "geo.hash"));
    CHECK(strata_geo_hash(ctx, g, NULL) == STRATA_ERR_INVALID);
    strata_geo_release(g);
    /* a volume's hash only reads its tree, so the one failure to reach
     * is a missing volume (OpenVDB's exceptions are caught the same way) */
    strata_clear_error(ctx);
    got = 1;
    CHECK(strata_volume_hash(ctx, NULL, &got) == STRATA_ERR_INVALID && got == 0);
    CHECK(strstr(strata_last_error(ctx), "volume.hash") != NULL);
    strata_clear_error(ctx);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    CHECK(ctx != NULL);

    /* XXH64 reference values from the xxHash specification's test vectors */
    CHECK(strata_hash_bytes("", 0, 0) == 0xEF46DB3751D8E999ULL);
    CHECK(strata_hash_bytes("a", 1, 0) == 0xD24EC4F1A98C6E5BULL);
    CHECK(strata_hash_bytes("abc", 3, 0) == 0x44BC2CF5AD770999ULL);
    /* streaming in pieces equals one call */
    char big[1000];
    for (int i = 0; i < 1000; i++) big[i] = (char)(i * 7 + 3);
    strata_hasher h;
    strata_hash_init(&h, 5);
    strata_hash_update(&h, big, 1);
    strata_hash_update(&h, big + 1, 40);
    strata_hash_update(&h, big + 41, 959);
    CHECK(strata_hash_final(&h) == strata_hash_bytes(big, 1000, 5));
    CHECK(strata_hash_bytes(big, 1000, 5) != strata_hash_bytes(big, 1000, 6));
    test_xxh64_reference();
    test_hash_failures(ctx);

    /* Philox4x32-10 known-answer vectors (Random123's kat_vectors) */
    strata_rng_out z = strata_philox(0, 0, 0);
    CHECK(z.v[0] == 0x6627e8d5u && z.v[1] == 0xe169c58du && z.v[2] == 0xbc57ac4cu && z.v[3] == 0x9b00dbd8u);
    strata_rng_out f = strata_philox(~0ULL, ~0ULL, ~0ULL);
    CHECK(f.v[0] == 0x408f276du && f.v[1] == 0x41c83b0eu && f.v[2] == 0xa20bc7c6u && f.v[3] == 0x6d5451fdu);
    /* same key -> same number regardless of order; different seed/stream -> different */
    float a = strata_rng_float(1, 2, 3);
    (void)strata_rng_float(9, 9, 9);
    CHECK(a == strata_rng_float(1, 2, 3));
    CHECK(a != strata_rng_float(2, 2, 3));
    CHECK(strata_rng_stream("trees") != strata_rng_stream("grass"));
    /* uniformity: mean of 1e5 samples near 0.5, all in [0,1) */
    double mean = 0;
    int in_range = 1;
    for (int i = 0; i < 100000; i++) {
        double v = strata_rng_double(3, 4, (uint64_t)i);
        in_range &= v >= 0 && v < 1;
        mean += v;
    }
    CHECK(in_range);
    CHECK_NEAR(mean / 100000, 0.5, 0.005);

    /* the parallel loop gives the same results for 1 and 2 threads */
    double r1[10000], r2[10000];
    sq s1 = {r1}, s2 = {r2};
    strata_context_set_threads(ctx, 1);
    CHECK_OK(ctx, strata_parallel_for(ctx, 10000, 333, square_range, &s1));
    strata_context_set_threads(ctx, 2);
    CHECK_OK(ctx, strata_parallel_for(ctx, 10000, 333, square_range, &s2));
    CHECK(memcmp(r1, r2, sizeof r1) == 0);
    /* the reported failure is the lowest chunk's, whatever the thread count */
    CHECK(strata_parallel_for(ctx, 1000, 100, fail_at_500, NULL) == STRATA_ERR_INVALID);

    /* buffers: copy on write */
    strata_buffer *b = strata_buffer_new(16);
    CHECK(b && b->refcount == 1);
    ((char *)b->data)[0] = 1;
    strata_buffer *c = strata_buffer_retain(b);
    CHECK(strata_buffer_make_unique(&c) == 0);
    CHECK(c != b && ((char *)c->data)[0] == 1 && b->refcount == 1);
    strata_buffer_release(b);
    strata_buffer_release(c);
    strata_buffer_release(NULL);

    /* allocation failure injection */
    strata_alloc_fail_after(1);
    CHECK(strata_buffer_new(10) == NULL);
    strata_buffer *after = strata_buffer_new(10); /* the switch fires once */
    CHECK(after != NULL);
    strata_buffer_release(after);
    strata_alloc_fail_after(0);
    size_t out;
    CHECK(strata_mul_overflow((size_t)1 << 40, (size_t)1 << 40, &out) == -1);

    /* errors */
    CHECK(strata_fail(ctx, STRATA_ERR_PARSE, "x.obj:%d: bad", 3) == STRATA_ERR_PARSE);
    CHECK(strcmp(strata_last_error(ctx), "x.obj:3: bad") == 0);
    strata_context_release(ctx);
    return test_finish();
}
