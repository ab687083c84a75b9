/* XXH64, after the published xxHash specification (Yann Collet,
 * https://github.com/Cyan4973/xxHash/blob/dev/doc/xxhash_spec.md).
 * Little-endian byte order is assumed for the input words, as on every
 * platform strata targets; the result is therefore the same everywhere.
 * tests/c/test_core.c compares it with answers of the reference library for
 * inputs of 0 bytes to 3 MiB, two seeds, one call and streamed in pieces. */
#include "core/core.h"
#include <string.h>

#define P1 0x9E3779B185EBCA87ULL
#define P2 0xC2B2AE3D27D4EB4FULL
#define P3 0x165667B19E3779F9ULL
#define P4 0x85EBCA77C2B2AE63ULL
#define P5 0x27D4EB2F165667C5ULL

static inline uint64_t rotl(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
static inline uint64_t rd64(const unsigned char *p) { uint64_t v; memcpy(&v, p, 8); return v; }
static inline uint32_t rd32(const unsigned char *p) { uint32_t v; memcpy(&v, p, 4); return v; }
static inline uint64_t round1(uint64_t acc, uint64_t in) { acc += in * P2; acc = rotl(acc, 31); return acc * P1; }
static inline uint64_t merge(uint64_t acc, uint64_t v) { acc ^= round1(0, v); return acc * P1 + P4; }

void strata_hash_init(strata_hasher *h, uint64_t seed) {
    memset(h, 0, sizeof *h);
    h->seed = seed;
    h->v[0] = seed + P1 + P2;
    h->v[1] = seed + P2;
    h->v[2] = seed;
    h->v[3] = seed - P1;
}

void strata_hash_update(strata_hasher *h, const void *data, size_t len) {
    const unsigned char *p = data;
    h->total += len;
    if (h->tail_len + len < 32) {
        memcpy(h->tail + h->tail_len, p, len);
        h->tail_len += (unsigned)len;
        return;
    }
    if (h->tail_len) {
        size_t fill = 32 - h->tail_len;
        memcpy(h->tail + h->tail_len, p, fill);
        for (int i = 0; i < 4; i++) h->v[i] = round1(h->v[i], rd64(h->tail + 8 * i));
        p += fill;
        len -= fill;
        h->tail_len = 0;
    }
    while (len >= 32) {
        for (int i = 0; i < 4; i++) h->v[i] = round1(h->v[i], rd64(p + 8 * i));
        p += 32;
        len -= 32;
    }
    memcpy(h->tail, p, len);
    h->tail_len = (unsigned)len;
}

void strata_hash_u64(strata_hasher *h, uint64_t v) { strata_hash_update(h, &v, 8); }

void strata_hash_str(strata_hasher *h, const char *s) {
    size_t n = strlen(s);
    strata_hash_u64(h, n);
    strata_hash_update(h, s, n);
}

uint64_t strata_hash_final(const strata_hasher *h) {
    uint64_t acc;
    if (h->total >= 32) {
        acc = rotl(h->v[0], 1) + rotl(h->v[1], 7) + rotl(h->v[2], 12) + rotl(h->v[3], 18);
        for (int i = 0; i < 4; i++) acc = merge(acc, h->v[i]);
    } else {
        acc = h->seed + P5;
    }
    acc += h->total;
    const unsigned char *p = h->tail;
    size_t len = h->tail_len;
    while (len >= 8) { acc ^= round1(0, rd64(p)); acc = rotl(acc, 27) * P1 + P4; p += 8; len -= 8; }
    if (len >= 4) { acc ^= (uint64_t)rd32(p) * P1; acc = rotl(acc, 23) * P2 + P3; p += 4; len -= 4; }
    while (len) { acc ^= (*p) * P5; acc = rotl(acc, 11) * P1; p++; len--; }
    acc ^= acc >> 33; acc *= P2; acc ^= acc >> 29; acc *= P3; acc ^= acc >> 32;
    return acc;
}

uint64_t strata_hash_bytes(const void *data, size_t len, uint64_t seed) {
    strata_hasher h;
    strata_hash_init(&h, seed);
    strata_hash_update(&h, data, len);
    return strata_hash_final(&h);
}
