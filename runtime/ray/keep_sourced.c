/* keep_sourced (see keep_sourced.h): the report's colour transfer from the
 * input meshes, done as a nearest-surface test with Embree closest-point
 * queries (runtime/ray/scene.h), followed by deleting unsourced faces and
 * compacting the points (strata_mesh_remap, runtime/geo/fuse.h).
 *
 * One scene per source rather than one scene for all: scene.h only promises
 * the closest distance (which triangle wins an exact tie may depend on the
 * BVH, hence on the thread count), so the source of a face is decided by
 * comparing per-source distances, in source order. */
#define _POSIX_C_SOURCE 200809L
#include "ray/keep_sourced.h"
#include "ray/scene.h"
#include "geo/fuse.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#define GROUP_PREFIX "group:"
/* Faces per parallel chunk: fixed, so chunking never depends on the thread count. */
#define KEEP_SOURCED_GRAIN 1024

typedef struct classify_job {
    const strata_geo *mesh;
    const float *P;
    const uint32_t *fs, *cp;
    strata_ray_scene *const *scenes;
    size_t nsources;
    float tolerance;
    int32_t *source; /* per face: 1-based source or 0 */
} classify_job;

static strata_status classify_range(void *user, size_t begin, size_t end) {
    const classify_job *j = user;
    for (size_t f = begin; f < end; f++) {
        double c[3] = {0, 0, 0};
        const uint32_t b = j->fs[f], e = j->fs[f + 1];
        for (uint32_t k = b; k < e; k++)
            for (int a = 0; a < 3; a++) c[a] += j->P[3 * (size_t)j->cp[k] + (size_t)a];
        const float p[3] = {(float)(c[0] / (e - b)), (float)(c[1] / (e - b)), (float)(c[2] / (e - b))};
        int32_t best = 0;
        float best_d = j->tolerance;
        for (size_t s = 0; s < j->nsources; s++) {
            float d;
            /* radius = the best so far: a later source must be strictly
             * nearer to win, so an exact tie stays with the lower index */
            if (!strata_ray_scene_closest(j->scenes[s], p, best_d, &d, NULL)) continue;
            if (best == 0 ? d <= best_d : d < best_d) {
                best = (int32_t)s + 1;
                best_d = d;
            }
        }
        j->source[f] = best;
    }
    return STRATA_OK;
}

static strata_status check_sources(strata_context *ctx, const strata_source *sources, size_t nsources) {
    if (nsources == 0 || !sources) return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: no sources given");
    if (nsources > INT32_MAX) return strata_fail(ctx, STRATA_ERR_LIMIT, "keep_sourced: too many sources");
    for (size_t s = 0; s < nsources; s++) {
        const char *n = sources[s].name;
        if (!n || !*n) return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: source %zu has no name", s + 1);
        if (strlen(n) + sizeof GROUP_PREFIX > STRATA_ATTR_NAME_MAX)
            return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: source name '%s' is too long (at most %d characters)",
                               n, (int)(STRATA_ATTR_NAME_MAX - sizeof GROUP_PREFIX));
        for (size_t t = 0; t < s; t++)
            if (strcmp(sources[t].name, n) == 0)
                return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: source name '%s' is given twice", n);
        if (sources[s].nmeshes > 0 && !sources[s].meshes)
            return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: source '%s' has no mesh array", n);
        for (size_t m = 0; m < sources[s].nmeshes; m++)
            if (!sources[s].meshes[m])
                return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: source '%s': mesh %zu is NULL", n, m + 1);
    }
    return STRATA_OK;
}

strata_status strata_keep_sourced(strata_context *ctx, const strata_geo *mesh, const strata_source *sources,
                                  size_t nsources, float tolerance_m, strata_geo **out, size_t *per_source,
                                  strata_keep_sourced_report *report) {
    if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: missing output");
    *out = NULL;
    if (report) memset(report, 0, sizeof *report);
    if (mesh->kind != STRATA_MESH || mesh->nfaces == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: needs a mesh with faces");
    if (!isfinite(tolerance_m) || tolerance_m < 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: tolerance must be finite and >= 0 (got %g)",
                           (double)tolerance_m);
    strata_status st = check_sources(ctx, sources, nsources);
    if (st) return st;
    const float *P = strata_geo_P(mesh);
    for (size_t i = 0; i < 3 * mesh->npoints; i++)
        if (!isfinite(P[i]))
            return strata_fail(ctx, STRATA_ERR_INVALID, "keep_sourced: point %zu is not finite", i / 3 + 1);
    if (tolerance_m == 0) {
        double mean;
        if ((st = strata_mesh_edge_lengths(ctx, mesh, &mean, NULL))) return st;
        tolerance_m = (float)(2.0 * mean);
    }

    const size_t nf = mesh->nfaces, np = mesh->npoints;
    strata_ray_scene **scenes = strata_calloc(nsources, sizeof *scenes);
    int32_t *source = strata_malloc(nf * sizeof *source);
    unsigned char *keep = strata_malloc(nf);
    uint32_t *map = strata_malloc((np ? np : 1) * sizeof *map);
    size_t *counts = strata_calloc(nsources, sizeof *counts);
    strata_geo *g = NULL;
    if (!scenes || !source || !keep || !map || !counts) {
        st = strata_fail(ctx, STRATA_ERR_NOMEM, "keep_sourced: out of memory for %zu faces", nf);
        goto done;
    }
    for (size_t s = 0; s < nsources; s++) {
        char who[96];
        snprintf(who, sizeof who, "keep_sourced: source '%s'", sources[s].name);
        if ((st = strata_ray_scene_new(ctx, sources[s].meshes, sources[s].nmeshes, who, &scenes[s]))) goto done;
        if (strata_ray_scene_triangle_count(scenes[s]) == 0)
            strata_warn(ctx, "keep_sourced: source '%s' has no triangles; no face can come from it", sources[s].name);
    }
    if ((st = strata_progress(ctx, "keep_sourced", 0.0))) goto done;
    classify_job job = {mesh, P, strata_geo_face_start(mesh), strata_geo_corners(mesh), scenes, nsources,
                        tolerance_m, source};
    if ((st = strata_parallel_for(ctx, nf, KEEP_SOURCED_GRAIN, classify_range, &job))) {
        if (st == STRATA_ERR_INTERRUPTED && strata_stop_requested()) st = strata_check_stop(ctx, "keep_sourced");
        else st = strata_fail(ctx, st, "keep_sourced: classifying faces failed (%s)", strata_status_name(st));
        goto done;
    }
    if ((st = strata_progress(ctx, "keep_sourced", 0.9))) goto done;

    /* keep faces with a source; points renumbered in input order */
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    size_t kept = 0;
    for (size_t i = 0; i < np; i++) map[i] = UINT32_MAX;
    for (size_t f = 0; f < nf; f++) {
        keep[f] = source[f] > 0;
        if (!keep[f]) continue;
        kept++;
        counts[source[f] - 1]++;
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) map[cp[c]] = 0;
    }
    size_t nout = 0;
    for (size_t i = 0; i < np; i++)
        if (map[i] == 0) map[i] = (uint32_t)nout++;
    if ((st = strata_mesh_remap(ctx, mesh, map, nout, keep, NULL, &g))) goto done;
    int32_t *src_attr = strata_geo_add(ctx, g, STRATA_FACE, "source", STRATA_INT, 1);
    if (!src_attr) { st = strata_last_status(ctx); goto done; }
    for (size_t f = 0, k = 0; f < nf; f++)
        if (keep[f]) src_attr[k++] = source[f];
    for (size_t s = 0; s < nsources; s++) {
        char name[STRATA_ATTR_NAME_MAX];
        snprintf(name, sizeof name, GROUP_PREFIX "%s", sources[s].name);
        int32_t *grp = strata_geo_add(ctx, g, STRATA_FACE, name, STRATA_INT, 1);
        if (!grp) { st = strata_last_status(ctx); goto done; }
        /* re-read: adding an attribute may move the attribute table */
        const int32_t *sa = strata_geo_find(g, STRATA_FACE, "source")->data->data;
        for (size_t k = 0; k < kept; k++) grp[k] = sa[k] == (int32_t)s + 1;
    }
    if (per_source) memcpy(per_source, counts, nsources * sizeof *counts);
    if (report) {
        report->kept_faces = kept;
        report->deleted_faces = nf - kept;
        report->removed_points = np - nout;
        report->tolerance_m = tolerance_m;
    }
    st = strata_progress(ctx, "keep_sourced", 1.0);
done:
    if (scenes)
        for (size_t s = 0; s < nsources; s++) strata_ray_scene_release(scenes[s]);
    strata_free(scenes);
    strata_free(source);
    strata_free(keep);
    strata_free(map);
    strata_free(counts);
    if (st) { strata_geo_release(g); return st; }
    *out = g;
    return STRATA_OK;
}
