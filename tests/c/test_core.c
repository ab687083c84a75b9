/* Core: hashing, counter RNG, parallel loop, buffers, allocation failures. */
#include "testutil.h"
#include "core/core.h"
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
