/* Layered, masked displacement (displace.h). The noises are pure functions of
 * position and the chunks fixed, so the result is the same for any thread
 * count; per-chunk statistics are reduced in chunk order for the same reason. */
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

static strata_status displace_range(void *user, size_t b, size_t e) {
    const displace_job *j = user;
    const strata_displace_opts *o = j->o;
    chunk_stats cs = {0, 0, 0};
    for (size_t i = b; i < e; i++) {
        float px = j->P[3 * i], py = j->P[3 * i + 1], pz = j->P[3 * i + 2];
        float m = j->mask ? j->mask[i] : 1.0f;
        float d = 0;
        float ux = 0, uy = 0, uz = 0;
        int moves = m != 0;
        if (moves) {
            if (j->use_dir) { ux = j->dir[0]; uy = j->dir[1]; uz = j->dir[2]; }
            else {
                float nx = j->N[3 * i], ny = j->N[3 * i + 1], nz = j->N[3 * i + 2];
                float len = sqrtf(nx * nx + ny * ny + nz * nz);
                if (len > 0 && isfinite(len)) { ux = nx / len; uy = ny / len; uz = nz / len; }
                else moves = 0;
            }
        }
        if (moves) {
            for (size_t l = 0; l < o->nlayers; l++) {
                const strata_displace_layer *ly = &o->layers[l];
                float v = strata_noise_eval1(ly->noise, px, py, pz);
                d += ly->amplitude * (ly->invert ? -v : v) + ly->offset;
            }
            d *= m;
        }
        if (moves) {
            float qx = px + d * ux, qy = py + d * uy, qz = pz + d * uz;
            if (qx != px || qy != py || qz != pz) cs.moved++;
            j->out[3 * i] = qx; j->out[3 * i + 1] = qy; j->out[3 * i + 2] = qz;
        } else if (j->out != j->P) {
            /* masked out (or no direction): copied bit for bit */
            memcpy(j->out + 3 * i, j->P + 3 * i, 3 * sizeof(float));
        }
        if (i == b || d < cs.min) cs.min = d;
        if (i == b || d > cs.max) cs.max = d;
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
