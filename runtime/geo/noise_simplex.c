/* 3D simplex noise.
 * K. Perlin's simplex noise (SIGGRAPH 2001 course "Noise hardware"), in the
 * formulation of S. Gustavson, "Simplex noise demystified" (2005): skew the
 * input onto a lattice of cubes (F3 = 1/3), pick the tetrahedron of the cube
 * that holds the point by ranking the local coordinates, and sum one radial
 * kernel (r0^2 - d^2)^4 * (g . d) per corner (unskew G3 = 1/6).
 * Differences from the notes, and why:
 *  - the corner gradient is one of Perlin's 12 cube-edge gradients chosen by
 *    hashing the corner with the seed (noise.c's hash), not a permutation
 *    table: no 256-cell period, a pure function of (seed, position);
 *  - r0^2 = 0.5 instead of 0.6: with 0.6 a kernel reaches past the opposite face
 *    of neighbouring simplices and the noise has small jumps; 0.5 is the largest
 *    radius for which every kernel is zero outside the corners' simplices;
 *  - local coordinates are taken in the skewed frame first (xs - floor(xs) is
 *    exact), which keeps precision far from the origin.
 * The scale brings the extremes to about +-1 (measured by a dense search, see
 * tests/c/test_noise.c); the result is clamped so [-1, 1] holds exactly.
 * Bulk evaluation runs the batched copy in noise_bulk.c (the same bits, the
 * ranking as masks): change both together. */
#define STRATA_NOISE_INTERNAL
#include "geo/noise.h"
#include <math.h>

#define F3 (1.0f / 3.0f)
#define G3 (1.0f / 6.0f)
#define R0SQ 0.5f
/* the un-scaled sum peaks at about 0.01301 (1 / 76.9, found by hill climbing from
 * 3 million random starts): 76 maps that to 0.989, and the clamp covers the rest */
#define SIMPLEX_SCALE 76.0f

static inline float corner(uint64_t seed, int32_t i, int32_t j, int32_t k, float x, float y, float z) {
    float t = R0SQ - x * x - y * y - z * z;
    if (t <= 0) return 0;
    t *= t;
    return t * t * strata_noise_grad12(strata_noise_corner_hash(seed, i, j, k), x, y, z);
}

float strata_noise_simplex(uint64_t seed, float x, float y, float z) {
    float s = (x + y + z) * F3;
    float xs = x + s, ys = y + s, zs = z + s;
    float fi = floorf(xs), fj = floorf(ys), fk = floorf(zs);
    int32_t i = (int32_t)fi, j = (int32_t)fj, k = (int32_t)fk;
    float a = xs - fi, b = ys - fj, c = zs - fk; /* local, skewed */
    float t = (a + b + c) * G3;
    float x0 = a - t, y0 = b - t, z0 = c - t;    /* local, unskewed: offset from corner 0 */
    /* the tetrahedron: walk from corner 0 along the axes in decreasing order of the
     * local coordinate (Gustavson's ranking) */
    int i1, j1, k1, i2, j2, k2;
    if (x0 >= y0) {
        if (y0 >= z0) { i1 = 1; j1 = 0; k1 = 0; i2 = 1; j2 = 1; k2 = 0; }
        else if (x0 >= z0) { i1 = 1; j1 = 0; k1 = 0; i2 = 1; j2 = 0; k2 = 1; }
        else { i1 = 0; j1 = 0; k1 = 1; i2 = 1; j2 = 0; k2 = 1; }
    } else {
        if (y0 < z0) { i1 = 0; j1 = 0; k1 = 1; i2 = 0; j2 = 1; k2 = 1; }
        else if (x0 < z0) { i1 = 0; j1 = 1; k1 = 0; i2 = 0; j2 = 1; k2 = 1; }
        else { i1 = 0; j1 = 1; k1 = 0; i2 = 1; j2 = 1; k2 = 0; }
    }
    float x1 = x0 - (float)i1 + G3, y1 = y0 - (float)j1 + G3, z1 = z0 - (float)k1 + G3;
    float x2 = x0 - (float)i2 + 2 * G3, y2 = y0 - (float)j2 + 2 * G3, z2 = z0 - (float)k2 + 2 * G3;
    float x3 = x0 - 1 + 3 * G3, y3 = y0 - 1 + 3 * G3, z3 = z0 - 1 + 3 * G3;
    float n = corner(seed, i, j, k, x0, y0, z0) + corner(seed, i + i1, j + j1, k + k1, x1, y1, z1) +
              corner(seed, i + i2, j + j2, k + k2, x2, y2, z2) + corner(seed, i + 1, j + 1, k + 1, x3, y3, z3);
    return strata_noise_clampf(SIMPLEX_SCALE * n, -1, 1);
}
