/* Hausdorff distance between two meshes on sample points (see hausdorff.h).
 *
 * Samples of a mesh, in a fixed order: first every point a face uses (in
 * point order), then the surface samples, triangle by triangle. Triangle t
 * gets offset[t + 1] - offset[t] of them, where offset[t] = floor(samples *
 * C_t / A + u), C_t the area of the triangles before t, A the total and u one
 * random offset: systematic sampling, so every triangle gets its share of
 * the samples to within one and the total is exactly `samples`. The k-th
 * sample of triangle t has barycentric coordinates from Philox keyed by (seed,
 * stream + k, t): it depends on that triangle alone, not on the others.
 *
 * Each sample is measured to the other mesh with an Embree closest-point
 * query (runtime/ray/scene.h). The query radius starts at about twice the
 * other mesh's typical edge (its bounding box diagonal over the square root
 * of its triangle count) and grows 8 times until a triangle is in reach; the
 * closest point within a radius is the closest point overall when one is
 * found, so the radius changes the speed, never the answer. Samples are
 * measured in parallel chunks of HAUSDORFF_GRAIN; each chunk keeps its
 * largest distance and its sum, and the chunks are combined in chunk order,
 * so the report is the same for any thread count. */
#define _POSIX_C_SOURCE 200809L
#include "ray/hausdorff.h"
#include "ray/scene.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#define HAUSDORFF_GRAIN 1024
#define HAUSDORFF_POLL 65536
#define HAUSDORFF_SEED 0x48617573646f7266ULL /* "Hausdorf" */

/* One mesh's samples (see the top of the file). */
typedef struct sample_set {
    strata_geo *tri;         /* the triangulated mesh (a retained reference when it was all triangles) */
    const float *P;
    const uint32_t *corners; /* 3 per triangle */
    size_t ntri;
    uint32_t *used;          /* the points faces use, ascending */
    size_t nused;
    size_t *offset;          /* ntri + 1: surface samples before triangle t */
    size_t nsamples;         /* offset[ntri] */
    uint64_t stream;
} sample_set;

typedef struct measure_job {
    const sample_set *from;
    const strata_ray_scene *to;
    float radius0, radius_max;
    float *chunk_max;        /* per chunk */
    double *chunk_sum;
    int *chunk_missed;       /* per chunk: 1 when a sample found nothing within radius_max */
} measure_job;

static void release_set(sample_set *s) {
    strata_geo_release(s->tri);
    strata_free(s->used);
    strata_free(s->offset);
    memset(s, 0, sizeof *s);
}

static double tri_area(const float *P, const uint32_t *t) {
    const float *a = P + 3 * (size_t)t[0], *b = P + 3 * (size_t)t[1], *c = P + 3 * (size_t)t[2];
    double u[3], v[3];
    for (int k = 0; k < 3; k++) { u[k] = (double)b[k] - a[k]; v[k] = (double)c[k] - a[k]; }
    double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
    return 0.5 * sqrt(x * x + y * y + z * z);
}

/* Bytes one mesh's sampling needs besides the ray scene: the triangulated
 * copy when it has polygons, the used-point list, the offsets and the
 * per-chunk results. */
static double set_estimate(const strata_geo *g, size_t samples) {
    double ntri = (double)g->ncorners - 2.0 * (double)g->nfaces;
    double bytes = 4.0 * (double)g->npoints + 8.0 * (ntri + 1.0);
    if (!strata_geo_all_triangles(g)) bytes += 12.0 * ntri + 4.0 * ntri;
    double chunks = ((double)g->npoints + (double)samples) / HAUSDORFF_GRAIN + 1.0;
    return bytes + chunks * (sizeof(float) + sizeof(double) + sizeof(int));
}

static strata_status check_mesh(strata_context *ctx, const strata_geo *g, const char *name) {
    if (!g) return strata_fail(ctx, STRATA_ERR_INVALID, "hausdorff: mesh %s is missing", name);
    if (g->kind != STRATA_MESH || g->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "hausdorff: %s must be a mesh with faces", name);
    if (g->npoints > UINT32_MAX)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "hausdorff: mesh %s has too many points (%zu)", name, g->npoints);
    const float *P = strata_geo_P(g);
    if (!P) return strata_fail(ctx, STRATA_ERR_INVALID, "hausdorff: mesh %s has no P", name);
    for (size_t i = 0; i < 3 * g->npoints; i++)
        if (!isfinite(P[i]))
            return strata_fail(ctx, STRATA_ERR_INVALID, "hausdorff: mesh %s: point %zu is not finite", name, i / 3 + 1);
    return STRATA_OK;
}

static strata_status make_set(strata_context *ctx, const strata_geo *g, size_t samples, const char *name,
                              sample_set *s) {
    memset(s, 0, sizeof *s);
    strata_status st;
    if (strata_geo_all_triangles(g)) s->tri = strata_geo_retain((strata_geo *)g);
    else if ((st = strata_geo_triangulate(ctx, g, &s->tri))) return st;
    s->P = strata_geo_P(s->tri);
    s->corners = strata_geo_corners(s->tri);
    s->ntri = s->tri->nfaces;
    /* one stream for both meshes: measuring (b, a) gives the report of (a, b) mirrored */
    s->stream = strata_rng_stream("hausdorff");
    const size_t np = s->tri->npoints;
    s->used = strata_malloc((np ? np : 1) * sizeof *s->used);
    s->offset = strata_malloc((s->ntri + 1) * sizeof *s->offset);
    if (!s->used || !s->offset) return strata_fail(ctx, STRATA_ERR_NOMEM, "hausdorff: out of memory for mesh %s", name);

    /* the points faces use, in point order (used[] doubles as the marks) */
    memset(s->used, 0, np * sizeof *s->used);
    for (size_t c = 0; c < 3 * s->ntri; c++) s->used[s->corners[c]] = 1;
    for (size_t i = 0; i < np; i++) {
        if (s->used[i]) s->used[s->nused++] = (uint32_t)i;
        if ((i + 1) % HAUSDORFF_POLL == 0 && (st = strata_check_stop(ctx, "hausdorff"))) return st;
    }

    /* systematic area sampling: the total area first, then the offsets from
     * the running sum, both in triangle order */
    double total = 0.0;
    for (size_t t = 0; t < s->ntri; t++) {
        total += tri_area(s->P, s->corners + 3 * t);
        if ((t + 1) % HAUSDORFF_POLL == 0 && (st = strata_check_stop(ctx, "hausdorff"))) return st;
    }
    if (!(total > 0.0) || samples == 0) { /* no area (every triangle degenerate): the points only */
        memset(s->offset, 0, (s->ntri + 1) * sizeof *s->offset);
        return STRATA_OK;
    }
    const double u = strata_rng_double(HAUSDORFF_SEED, s->stream, UINT64_MAX);
    const double n = (double)samples;
    double run = 0.0;
    for (size_t t = 0; t <= s->ntri; t++) {
        double k = floor(n * (run / total) + u);
        s->offset[t] = k < n ? (size_t)k : samples; /* monotone: run only grows */
        if (t < s->ntri) run += tri_area(s->P, s->corners + 3 * t);
        if ((t + 1) % HAUSDORFF_POLL == 0 && (st = strata_check_stop(ctx, "hausdorff"))) return st;
    }
    s->offset[s->ntri] = samples; /* run == total there; keep the count exact whatever the rounding */
    s->nsamples = samples;
    return STRATA_OK;
}

/* Sample i of a set (see the top of the file). */
static void sample_point(const sample_set *s, size_t i, float p[3]) {
    if (i < s->nused) {
        memcpy(p, s->P + 3 * (size_t)s->used[i], 3 * sizeof *p);
        return;
    }
    const size_t j = i - s->nused;
    /* the triangle t with offset[t] <= j < offset[t + 1] */
    size_t lo = 0, hi = s->ntri; /* offset[lo] <= j < offset[hi] */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (s->offset[mid] <= j) lo = mid;
        else hi = mid;
    }
    const size_t t = lo, k = j - s->offset[t];
    strata_rng_out r = strata_philox(HAUSDORFF_SEED, s->stream + k, t);
    const double r1 = (double)((((uint64_t)r.v[0] << 21) ^ (r.v[1] >> 11)) & ((1ULL << 53) - 1)) * (1.0 / 9007199254740992.0);
    const double r2 = (double)((((uint64_t)r.v[2] << 21) ^ (r.v[3] >> 11)) & ((1ULL << 53) - 1)) * (1.0 / 9007199254740992.0);
    /* uniform on the triangle (Osada et al. 2002, "Shape distributions", eq. 1) */
    const double q = sqrt(r1), wa = 1.0 - q, wb = q * (1.0 - r2), wc = q * r2;
    const uint32_t *c = s->corners + 3 * t;
    const float *a = s->P + 3 * (size_t)c[0], *b = s->P + 3 * (size_t)c[1], *d = s->P + 3 * (size_t)c[2];
    for (int x = 0; x < 3; x++) p[x] = (float)(wa * a[x] + wb * b[x] + wc * d[x]);
}

static strata_status measure_range(void *user, size_t begin, size_t end) {
    const measure_job *j = user;
    const size_t chunk = begin / HAUSDORFF_GRAIN;
    float best = 0.0f;
    double sum = 0.0;
    for (size_t i = begin; i < end; i++) {
        if (((i - begin) & 255) == 255 && strata_stop_requested()) return STRATA_ERR_INTERRUPTED;
        float p[3], d = 0.0f;
        sample_point(j->from, i, p);
        int found = 0;
        for (float r = j->radius0;; r *= 8.0f) {
            if (r > j->radius_max) r = j->radius_max;
            if ((found = strata_ray_scene_closest(j->to, p, r, &d, NULL)) || r >= j->radius_max) break;
        }
        if (!found) {
            j->chunk_missed[chunk] = 1;
            continue;
        }
        if (d > best) best = d;
        sum += d;
    }
    j->chunk_max[chunk] = best;
    j->chunk_sum[chunk] = sum;
    return STRATA_OK;
}

/* The largest and the mean distance from the samples of `from` to the scene `to`. */
static strata_status measure(strata_context *ctx, const sample_set *from, const strata_ray_scene *to,
                             float radius0, float radius_max, const char *what, double *max_out, double *mean_out,
                             size_t *count) {
    const size_t n = from->nused + from->nsamples, nchunks = (n + HAUSDORFF_GRAIN - 1) / HAUSDORFF_GRAIN;
    *max_out = *mean_out = 0.0;
    *count = n;
    if (n == 0) return STRATA_OK;
    measure_job job = {from, to, radius0, radius_max, strata_malloc(nchunks * sizeof(float)),
                       strata_malloc(nchunks * sizeof(double)), strata_calloc(nchunks, sizeof(int))};
    strata_status st = STRATA_OK;
    if (!job.chunk_max || !job.chunk_sum || !job.chunk_missed) {
        st = strata_fail(ctx, STRATA_ERR_NOMEM, "hausdorff: out of memory for %zu samples", n);
        goto done;
    }
    if ((st = strata_parallel_for(ctx, n, HAUSDORFF_GRAIN, measure_range, &job))) {
        if (st == STRATA_ERR_INTERRUPTED && strata_stop_requested()) st = strata_check_stop(ctx, "hausdorff");
        else st = strata_fail(ctx, st, "hausdorff: measuring %s failed (%s)", what, strata_status_name(st));
        goto done;
    }
    double best = 0.0, sum = 0.0;
    for (size_t c = 0; c < nchunks; c++) {
        if (job.chunk_missed[c]) {
            st = strata_fail(ctx, STRATA_ERR_INTERNAL,
                             "hausdorff: measuring %s: a sample found no triangle within %g m (the bounding box diagonal)",
                             what, (double)radius_max);
            goto done;
        }
        if (job.chunk_max[c] > best) best = job.chunk_max[c];
        sum += job.chunk_sum[c];
    }
    *max_out = best;
    *mean_out = sum / (double)n;
done:
    strata_free(job.chunk_max);
    strata_free(job.chunk_sum);
    strata_free(job.chunk_missed);
    return st;
}

/* The first query radius on a mesh: twice its typical edge. */
static float start_radius(size_t ntri, double diag) {
    double r = 2.0 * diag / sqrt((double)(ntri ? ntri : 1));
    return r > 0.0 ? (float)r : 1e-6f;
}

strata_status strata_mesh_hausdorff(strata_context *ctx, const strata_geo *a, const strata_geo *b, size_t samples,
                                    strata_hausdorff_report *out) {
    if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "hausdorff: missing output");
    memset(out, 0, sizeof *out);
    strata_status st;
    if ((st = check_mesh(ctx, a, "a")) || (st = check_mesh(ctx, b, "b"))) return st;
    if (samples > (size_t)1 << 40)
        return strata_fail(ctx, STRATA_ERR_INVALID, "hausdorff: %zu samples is too many (at most 2^40)", samples);
    double estimate = set_estimate(a, samples) + set_estimate(b, samples);
    if ((st = strata_check_memory(ctx, "hausdorff: the samples", estimate, "use fewer samples"))) return st;

    sample_set sa, sb;
    memset(&sb, 0, sizeof sb);
    strata_ray_scene *scene_a = NULL, *scene_b = NULL;
    if ((st = make_set(ctx, a, samples, "a", &sa)) || (st = make_set(ctx, b, samples, "b", &sb)))
        goto done;
    /* the scenes over the triangulated copies, so neither triangulates again */
    const strata_geo *ga = sa.tri, *gb = sb.tri;
    if ((st = strata_ray_scene_new(ctx, &ga, 1, "hausdorff", &scene_a)) ||
        (st = strata_ray_scene_new(ctx, &gb, 1, "hausdorff", &scene_b)))
        goto done;

    /* every sample of one mesh is within the diagonal of the two meshes'
     * joint bounds of every point of the other */
    float amin[3], amax[3], bmin[3], bmax[3];
    strata_geo_bounds(a, amin, amax);
    strata_geo_bounds(b, bmin, bmax);
    double diag2 = 0.0, da2 = 0.0, db2 = 0.0;
    for (int k = 0; k < 3; k++) {
        double lo = amin[k] < bmin[k] ? amin[k] : bmin[k], hi = amax[k] > bmax[k] ? amax[k] : bmax[k];
        diag2 += (hi - lo) * (hi - lo);
        da2 += ((double)amax[k] - amin[k]) * ((double)amax[k] - amin[k]);
        db2 += ((double)bmax[k] - bmin[k]) * ((double)bmax[k] - bmin[k]);
    }
    const float radius_max = nextafterf((float)(sqrt(diag2) * (1.0 + 1e-6)), INFINITY);
    size_t na = 0, nb = 0;
    if ((st = strata_progress(ctx, "hausdorff", 0.0))) goto done;
    if ((st = measure(ctx, &sa, scene_b, start_radius(sb.ntri, sqrt(db2)), radius_max, "a against b",
                      &out->a_to_b, &out->mean_a_to_b, &na)))
        goto done;
    if ((st = strata_progress(ctx, "hausdorff", 0.5))) goto done;
    if ((st = measure(ctx, &sb, scene_a, start_radius(sa.ntri, sqrt(da2)), radius_max, "b against a",
                      &out->b_to_a, &out->mean_b_to_a, &nb)))
        goto done;
    out->hausdorff = out->a_to_b > out->b_to_a ? out->a_to_b : out->b_to_a;
    out->samples_used = na + nb;
    st = strata_progress(ctx, "hausdorff", 1.0);
done:
    if (st) memset(out, 0, sizeof *out);
    strata_ray_scene_release(scene_a);
    strata_ray_scene_release(scene_b);
    release_set(&sa);
    release_set(&sb);
    return st;
}
