/* Layered, masked displacement (displace.h). The noises are pure functions of
 * position and the chunks fixed, so the result is the same for any thread
 * count; per-chunk statistics are reduced in chunk order for the same reason. */
#define STRATA_NOISE_INTERNAL /* strata_noise_eval_serial_ */
#include "geo/displace.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#define GRAIN 4096

typedef struct chunk_stats { float min, max; size_t moved; } chunk_stats;

typedef struct displace_job {
    const float *P, *N, *mask;
    size_t n;
    const strata_displace_opts *o;
    float dir[3];
    int use_dir;
    float *out;
    chunk_stats *stats;
} displace_job;

/* Points are taken SUB at a time: first each point's direction (and whether
 * it moves), then every layer over the moving points of the sub-block at once
 * (strata_noise_eval_serial_: octaves and warps in vector batches), then the
 * outputs and statistics in point order. Per point the same operations in the
 * same order as one point at a time, so the same bits. */
#define SUB 256

static strata_status displace_range(void *user, size_t b, size_t e) {
    const displace_job *j = user;
    const strata_displace_opts *o = j->o;
    chunk_stats cs = {0, 0, 0};
    float U[3 * SUB], Pm[3 * SUB], D[SUB], V[SUB];
    uint8_t moves[SUB];
    for (size_t s0 = b; s0 < e; s0 += SUB) {
        const size_t ns = e - s0 < SUB ? e - s0 : SUB;
        size_t nm = 0; /* moving points, gathered into Pm */
        for (size_t t = 0; t < ns; t++) {
            const size_t i = s0 + t;
            float m = j->mask ? j->mask[i] : 1.0f;
            float ux = 0, uy = 0, uz = 0;
            int mv = m != 0;
            if (mv) {
                if (j->use_dir) { ux = j->dir[0]; uy = j->dir[1]; uz = j->dir[2]; }
                else {
                    float nx = j->N[3 * i], ny = j->N[3 * i + 1], nz = j->N[3 * i + 2];
                    float len = sqrtf(nx * nx + ny * ny + nz * nz);
                    if (len > 0 && isfinite(len)) { ux = nx / len; uy = ny / len; uz = nz / len; }
                    else mv = 0;
                }
            }
            moves[t] = (uint8_t)mv;
            if (mv) {
                U[3 * t] = ux; U[3 * t + 1] = uy; U[3 * t + 2] = uz;
                memcpy(Pm + 3 * nm, j->P + 3 * i, 3 * sizeof(float));
                D[nm++] = 0;
            }
        }
        for (size_t l = 0; l < o->nlayers && nm; l++) {
            const strata_displace_layer *ly = &o->layers[l];
            strata_noise_eval_serial_(ly->noise, Pm, nm, V);
            for (size_t k = 0; k < nm; k++) D[k] += ly->amplitude * (ly->invert ? -V[k] : V[k]) + ly->offset;
        }
        size_t k = 0;
        for (size_t t = 0; t < ns; t++) {
            const size_t i = s0 + t;
            float d = 0;
            if (moves[t]) {
                float m = j->mask ? j->mask[i] : 1.0f;
                d = D[k] * m;
                const float px = Pm[3 * k], py = Pm[3 * k + 1], pz = Pm[3 * k + 2];
                k++;
                float qx = px + d * U[3 * t], qy = py + d * U[3 * t + 1], qz = pz + d * U[3 * t + 2];
                if (qx != px || qy != py || qz != pz) cs.moved++;
                j->out[3 * i] = qx; j->out[3 * i + 1] = qy; j->out[3 * i + 2] = qz;
            } else if (j->out != j->P) {
                /* masked out (or no direction): copied bit for bit */
                memcpy(j->out + 3 * i, j->P + 3 * i, 3 * sizeof(float));
            }
            if (i == b || d < cs.min) cs.min = d;
            if (i == b || d > cs.max) cs.max = d;
        }
    }
    j->stats[b / GRAIN] = cs;
    return STRATA_OK;
}

strata_status strata_displace(strata_context *ctx, const float *P, const float *N, size_t n,
                              const strata_displace_opts *o, float *out, strata_displace_stats *stats) {
    if (stats) memset(stats, 0, sizeof *stats);
    if (!o || !o->layers || o->nlayers == 0) return strata_fail(ctx, STRATA_ERR_INVALID, "displace: no layers");
    if (n && (!P || !out)) return strata_fail(ctx, STRATA_ERR_INVALID, "displace: no points or no output");
    /* the largest |displacement| the layers can give: must stay a finite float */
    double bound = 0;
    for (size_t l = 0; l < o->nlayers; l++) {
        const strata_displace_layer *ly = &o->layers[l];
        if (!ly->noise) return strata_fail(ctx, STRATA_ERR_INVALID, "displace: layer %zu has no noise", l + 1);
        strata_status s = strata_noise_spec_check(ctx, ly->noise);
        if (s) {
            char msg[256]; /* copied: the message is formatted into the context's own buffer */
            snprintf(msg, sizeof msg, "%s", strata_last_error(ctx));
            return strata_fail(ctx, s, "displace: layer %zu: %s", l + 1, msg);
        }
        if (!isfinite(ly->amplitude)) return strata_fail(ctx, STRATA_ERR_INVALID, "displace: layer %zu: amplitude must be finite (got %g)", l + 1, (double)ly->amplitude);
        if (!isfinite(ly->offset)) return strata_fail(ctx, STRATA_ERR_INVALID, "displace: layer %zu: offset must be finite (got %g)", l + 1, (double)ly->offset);
        float lo, hi;
        strata_noise_range(ly->noise, &lo, &hi);
        double big = fabs((double)lo) > fabs((double)hi) ? fabs((double)lo) : fabs((double)hi);
        bound += fabs((double)ly->amplitude) * big + fabs((double)ly->offset);
    }
    double mmax = 1;
    if (o->mask) {
        mmax = 0;
        for (size_t i = 0; i < n; i++) {
            if (!isfinite(o->mask[i]))
                return strata_fail(ctx, STRATA_ERR_INVALID, "displace: mask value %zu is not finite (%g)", i + 1, (double)o->mask[i]);
            if (fabs((double)o->mask[i]) > mmax) mmax = fabs((double)o->mask[i]);
        }
    }
    if (!(bound * mmax < 1e30))
        return strata_fail(ctx, STRATA_ERR_INVALID, "displace: the layers could move points by %g m: too far for float positions", bound * mmax);
    displace_job j = {P, N, o->mask, n, o, {0, 0, 0}, o->direction != NULL, out, NULL};
    if (o->direction) {
        double dx = o->direction[0], dy = o->direction[1], dz = o->direction[2];
        double len = sqrt(dx * dx + dy * dy + dz * dz);
        if (!(len > 0) || !isfinite(len))
            return strata_fail(ctx, STRATA_ERR_INVALID, "displace: direction must be a finite, non-zero vector");
        j.dir[0] = (float)(dx / len); j.dir[1] = (float)(dy / len); j.dir[2] = (float)(dz / len);
    } else if (n && !N) {
        return strata_fail(ctx, STRATA_ERR_INVALID, "displace: no normals (N) and no direction");
    }
    if (n == 0) return STRATA_OK;
    size_t nchunks = (n + GRAIN - 1) / GRAIN;
    j.stats = strata_calloc(nchunks, sizeof *j.stats);
    if (!j.stats) return strata_fail(ctx, STRATA_ERR_NOMEM, "displace: out of memory");
    strata_status s = strata_parallel_for(ctx, n, GRAIN, displace_range, &j);
    if (s == STRATA_ERR_INTERRUPTED && strata_stop_requested()) s = strata_check_stop(ctx, "displace");
    if (s == STRATA_OK && stats) {
        stats->min = j.stats[0].min;
        stats->max = j.stats[0].max;
        for (size_t c = 0; c < nchunks; c++) {
            if (j.stats[c].min < stats->min) stats->min = j.stats[c].min;
            if (j.stats[c].max > stats->max) stats->max = j.stats[c].max;
            stats->moved += j.stats[c].moved;
        }
    }
    strata_free(j.stats);
    return s;
}
