/* Hostile input: thousands of seeded random mutations (bit flips, byte
 * overwrites with boundary values, truncations, duplicated spans) of valid
 * OBJ, PLY (ascii and binary) and GLB files. Every parse must either succeed
 * with finite, in-range data or fail with a message naming the file; never
 * crash, hang or allocate without bound. Run under the sanitizer build
 * (-DSTRATA_SANITIZE=ON) for the full guarantee. Deterministic: the mutations
 * come from the counter RNG. */
#include "testutil.h"
#include "io/io.h"
#include <stdlib.h>
#include <string.h>

static uint32_t rnd(uint64_t stream, uint64_t *counter) { return strata_rng_u32(2024, stream, (*counter)++); }

static size_t mutate(const unsigned char *src, size_t n, unsigned char *dst, size_t cap, uint64_t stream) {
    uint64_t c = 0;
    size_t len = n;
    memcpy(dst, src, n);
    int edits = 1 + (int)(rnd(stream, &c) % 4);
    for (int e = 0; e < edits && len > 0; e++) {
        uint32_t kind = rnd(stream, &c) % 6, at = rnd(stream, &c) % (uint32_t)len;
        static const unsigned char special[] = {0, 0xff, 0x7f, 0x80, '-', '9', '\n', ' ', '/', 'e'};
        switch (kind) {
        case 0: dst[at] ^= (unsigned char)(1u << (rnd(stream, &c) % 8)); break;
        case 1: dst[at] = special[rnd(stream, &c) % sizeof special]; break;
        case 2: len = at; break; /* truncate */
        case 3: { /* a 4-byte little-endian boundary value (counts, offsets, lengths) */
            static const uint32_t v[] = {0, 1, 0x7fffffffu, 0xffffffffu, 0x80000000u, 65535u};
            uint32_t x = v[rnd(stream, &c) % 6];
            for (int k = 0; k < 4 && at + k < len; k++) dst[at + k] = (unsigned char)(x >> (8 * k));
            break;
        }
        case 4: { /* duplicate a span */
            size_t span = 1 + rnd(stream, &c) % 64;
            if (len + span <= cap && at + span <= len) {
                memmove(dst + at + span, dst + at, len - at);
                len += span;
            }
            break;
        }
        default: { /* digits into text */
            const char *junk[] = {"1e400", "nan", "-0", "99999999999", "4000000000", "-1"};
            const char *j = junk[rnd(stream, &c) % 6];
            size_t jl = strlen(j);
            if (at + jl <= len) memcpy(dst + at, j, jl);
        }
        }
    }
    return len;
}

static int run_corpus(strata_context *ctx, const char *name, const char *valid, int rounds, uint64_t stream0) {
    size_t n;
    unsigned char *src = test_slurp(valid, &n);
    if (!src) return 0;
    size_t cap = n + 64 * 4 + 16;
    unsigned char *buf = malloc(cap);
    int bad_message = 0, accepted = 0;
    for (int r = 0; r < rounds; r++) {
        size_t len = mutate(src, n, buf, cap, stream0 + (uint64_t)r);
        const char *p = test_write(name, buf, len);
        strata_geo *g = NULL;
        strata_status s = strata_load(ctx, p, &g);
        if (s == STRATA_OK) {
            accepted++;
            /* what a reader accepts must be usable: finite and in range */
            if (strata_geo_has_nonfinite(g, 1)) bad_message++;
            const uint32_t *cp = strata_geo_corners(g);
            for (size_t k = 0; k < g->ncorners; k++)
                if (cp[k] >= g->npoints) { bad_message++; break; }
            strata_geo_release(g);
        } else if (!strstr(strata_last_error(ctx), name)) {
            if (bad_message < 5) fprintf(stderr, "%s round %d: message lacks the file name: %s\n", name, r, strata_last_error(ctx));
            bad_message++;
        }
    }
    fprintf(stderr, "%s: %d mutations, %d still parsed\n", name, rounds, accepted);
    free(src);
    free(buf);
    return bad_message;
}

static void quiet(void *user, const char *msg) { (void)user; (void)msg; }

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, quiet, NULL); /* thousands of "ignored statement" warnings */
    strata_grid_opts go = {{4, 4}, {3, 2}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &g));
    float *Cd = strata_geo_add(ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    for (size_t i = 0; i < g->npoints * 3; i++) Cd[i] = (float)(i % 7) / 7.0f;
    /* test_path reuses its buffers: keep our own copies of the four paths */
    char obj[1024], ply[1024], aply[1024], glb[1024];
    snprintf(obj, sizeof obj, "%s", test_path("valid.obj"));
    snprintf(ply, sizeof ply, "%s", test_path("valid.ply"));
    snprintf(aply, sizeof aply, "%s", test_path("valid_ascii.ply"));
    snprintf(glb, sizeof glb, "%s", test_path("valid.glb"));
    strata_save_opts ascii = {1};
    CHECK_OK(ctx, strata_save(ctx, g, obj, NULL));
    CHECK_OK(ctx, strata_save(ctx, g, ply, NULL));
    CHECK_OK(ctx, strata_save(ctx, g, aply, &ascii));
    CHECK_OK(ctx, strata_save(ctx, g, glb, NULL));
    CHECK(run_corpus(ctx, "m.obj", obj, 3000, 1000000) == 0);
    CHECK(run_corpus(ctx, "m.ply", ply, 3000, 2000000) == 0);
    CHECK(run_corpus(ctx, "a.ply", aply, 3000, 3000000) == 0);
    CHECK(run_corpus(ctx, "m.glb", glb, 3000, 4000000) == 0);
    strata_geo_release(g);
    strata_context_release(ctx);
    return test_finish();
}
