/*
 * Layered, masked displacement of points along their normals or one direction
 * (runtime/geo/displace.c). Each layer is a noise (runtime/geo/noise.h) with an
 * amplitude in metres:
 *     d(P) = mask(P) * sum over layers of (amplitude * (invert ? -n(P) : n(P)) + offset)
 *     P'   = P + d(P) * unit(N(P))       (or unit(direction))
 * Every layer samples the input position (not the partly displaced one), so
 * layer order does not matter. A point whose mask is exactly 0 is copied bit
 * for bit, its noises not even evaluated. Bulk, parallel over fixed chunks:
 * the same result for any thread count.
 */
#ifndef STRATA_DISPLACE_H
#define STRATA_DISPLACE_H

#include "geo/noise.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_displace_layer {
    const strata_noise_spec *noise;
    float amplitude;  /* metres (finite; negative flips the layer like invert) */
    int invert;       /* non-zero: use -n, e.g. ridged rock pushed in, cracks cut in */
    float offset;     /* metres added to this layer's displacement */
} strata_displace_layer;

typedef struct strata_displace_opts {
    const strata_displace_layer *layers;
    size_t nlayers;          /* >= 1 */
    const float *mask;       /* one finite float per point, or NULL = 1 everywhere */
    const float *direction;  /* 3 floats, one direction for every point (normalised here);
                              * NULL = each point's N (normalised; a zero or non-finite N
                              * leaves the point in place) */
} strata_displace_opts;

typedef struct strata_displace_stats {
    float min, max;   /* signed displacement in metres over all points (0 for masked-out ones) */
    size_t moved;     /* points whose position changed */
} strata_displace_stats;

/* out[3i..3i+2] = displaced P (out may be P). N: 3 floats per point, needed
 * when o->direction is NULL. stats may be NULL. STRATA_ERR_INVALID (naming the
 * problem) for a bad layer, a non-finite mask value or amplitude, or a
 * displacement that could overflow a float. */
strata_status strata_displace(strata_context *ctx, const float *P, const float *N, size_t n,
                              const strata_displace_opts *o, float *out, strata_displace_stats *stats);

#ifdef __cplusplus
}
#endif
#endif
