/* Philox4x32-10, the counter-based generator of Salmon, Moraes, Dror and Shaw,
 * "Parallel random numbers: as easy as 1, 2, 3" (SC'11). The counter is
 * (index, stream) and the key is the seed, so every (seed, stream, index)
 * names one fixed block of 128 random bits: no state, no call order. */
#include "core/core.h"

#define PHILOX_M0 0xD2511F53u
#define PHILOX_M1 0xCD9E8D57u
#define PHILOX_W0 0x9E3779B9u
#define PHILOX_W1 0xBB67AE85u

strata_rng_out strata_philox(uint64_t seed, uint64_t stream, uint64_t index) {
    uint32_t c0 = (uint32_t)index, c1 = (uint32_t)(index >> 32);
    uint32_t c2 = (uint32_t)stream, c3 = (uint32_t)(stream >> 32);
    uint32_t k0 = (uint32_t)seed, k1 = (uint32_t)(seed >> 32);
    for (int r = 0; r < 10; r++) {
        uint64_t p0 = (uint64_t)PHILOX_M0 * c0, p1 = (uint64_t)PHILOX_M1 * c2;
        uint32_t n0 = (uint32_t)(p1 >> 32) ^ c1 ^ k0;
        uint32_t n1 = (uint32_t)p1;
        uint32_t n2 = (uint32_t)(p0 >> 32) ^ c3 ^ k1;
        uint32_t n3 = (uint32_t)p0;
        c0 = n0; c1 = n1; c2 = n2; c3 = n3;
        k0 += PHILOX_W0;
        k1 += PHILOX_W1;
    }
    strata_rng_out o = {{c0, c1, c2, c3}};
    return o;
}

uint32_t strata_rng_u32(uint64_t seed, uint64_t stream, uint64_t index) {
    return strata_philox(seed, stream, index).v[0];
}

float strata_rng_float(uint64_t seed, uint64_t stream, uint64_t index) {
    return (float)(strata_rng_u32(seed, stream, index) >> 8) * (1.0f / 16777216.0f);
}

double strata_rng_double(uint64_t seed, uint64_t stream, uint64_t index) {
    strata_rng_out o = strata_philox(seed, stream, index);
    uint64_t bits = ((uint64_t)o.v[0] << 21) ^ (uint64_t)(o.v[1] >> 11);
    return (double)(bits & ((1ULL << 53) - 1)) * (1.0 / 9007199254740992.0);
}

uint64_t strata_rng_stream(const char *name) {
    strata_hasher h;
    strata_hash_init(&h, 0x5354524154414cULL);
    strata_hash_str(&h, name);
    return strata_hash_final(&h);
}
