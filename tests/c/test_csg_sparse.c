/* Smooth CSG on the sparse blend mask (runtime/bridge/vdb_ops.cpp,
 * blend_mask / sparse_smooth_csg) against the whole-grid path it replaces
 * where the blend acts on a small part of the volume: a hilly extruded
 * terrain minus a long diagonal tube that leaves the ground at both ends (a
 * tunnel whose bounding box covers most of the terrain, so the box-shaped
 * local path cannot help), plus an arch (a torus half buried in the hill).
 * The internal STRATA_SMOOTH_CSG_PATH switch forces each path.
 *
 * Held to (measured: 0.026, 0.077 and 0.026 voxel): the two results'
 * surfaces within 0.1 voxel of each other, both ways, over the terrain's top
 * (every mesh point measured exactly against the other mesh's triangles).
 * Not 0.01 voxel: the full path also re-normalises (fast sweeping) the
 * surface the blend never touches, which moves the terrain's from_mesh
 * surface by up to ~0.1 voxel; the worst gaps lie there, metres from any
 * blend, where the sparse result is the exact boolean voxel for voxel. Also:
 * active voxels within 1% of the exact boolean's (of the full path's for
 * the intersection, whose blend removes whole slivers), the smooth op visibly
 * applied, the same grid for 1 and 2 threads, and a blend that touches
 * nothing giving the exact boolean itself. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "bridge/vdb.h"
#include "geo/geo.h"
#include <stdlib.h>
#include <string.h>

#include "csg_solids.h"

/* Hilly ground: a hill in the middle, ripples everywhere. */
static double ground(double x, double z) {
    return 6 * exp(-(x * x + z * z) / 150) + 0.6 * sin(0.37 * x) * cos(0.29 * z);
}

/* A torus standing up in the x-y plane around c: major radius R, minor r. */
static strata_geo *torus(strata_context *ctx, const double c[3], double R, double r, int nu, int nv) {
    builder b = builder_new((size_t)nu * nv, (size_t)nu * nv);
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nv; j++) {
            double u = 2 * PI * i / nu, w = 2 * PI * j / nv;
            add_point(&b, c[0] + (R + r * cos(w)) * cos(u), c[1] + (R + r * cos(w)) * sin(u), c[2] + r * sin(w));
        }
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nv; j++) {
            uint32_t q[4] = {(uint32_t)(i * nv + j), (uint32_t)(((i + 1) % nu) * nv + j),
                             (uint32_t)(((i + 1) % nu) * nv + (j + 1) % nv), (uint32_t)(i * nv + (j + 1) % nv)};
            add_face(&b, 4, q);
        }
    return builder_mesh(ctx, &b);
}

static strata_volume *vol(strata_context *ctx, strata_geo *g, double voxel) {
    strata_volume_opts o = {voxel, 0, 0, STRATA_FILL_CLOSED, 0};
    strata_volume *v = NULL;
    CHECK(g != NULL);
    if (!g) return NULL;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, g, &o, &v));
    strata_geo_release(g);
    return v;
}

static strata_geo *mesh_of(strata_context *ctx, const strata_volume *v) {
    strata_to_mesh_opts o = {0, 0, 1, NULL, 0, 0};
    strata_geo *m = NULL;
    if (!v) return NULL;
    CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, &o, &m));
    return m;
}

/* Distance from p to the triangle abc (Ericson, "Real-Time Collision
 * Detection", 5.1.5: the closest point by Voronoi region). */
static double point_triangle(const double p[3], const float *A, const float *B, const float *C) {
    double a[3], ab[3], ac[3], ap[3], q[3];
    for (int j = 0; j < 3; j++) {
        a[j] = A[j]; ab[j] = B[j] - A[j]; ac[j] = C[j] - A[j]; ap[j] = p[j] - A[j];
    }
#define DOT(u, v) ((u)[0] * (v)[0] + (u)[1] * (v)[1] + (u)[2] * (v)[2])
    double d1 = DOT(ab, ap), d2 = DOT(ac, ap), v, w;
    double bp[3], cp[3];
    for (int j = 0; j < 3; j++) { bp[j] = p[j] - B[j]; cp[j] = p[j] - C[j]; }
    double d3 = DOT(ab, bp), d4 = DOT(ac, bp), d5 = DOT(ab, cp), d6 = DOT(ac, cp);
    double va = d3 * d6 - d5 * d4, vb = d5 * d2 - d1 * d6, vc = d1 * d4 - d3 * d2;
    if (d1 <= 0 && d2 <= 0) v = 0, w = 0;
    else if (d3 >= 0 && d4 <= d3) v = 1, w = 0;
    else if (d6 >= 0 && d5 <= d6) v = 0, w = 1;
    else if (vc <= 0 && d1 >= 0 && d3 <= 0) v = d1 / (d1 - d3), w = 0;
    else if (vb <= 0 && d2 >= 0 && d6 <= 0) v = 0, w = d2 / (d2 - d6);
    else if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) w = (d4 - d3) / ((d4 - d3) + (d5 - d6)), v = 1 - w;
    else { double den = 1 / (va + vb + vc); v = vb * den; w = vc * den; }
#undef DOT
    double d = 0;
    for (int j = 0; j < 3; j++) { q[j] = a[j] + v * ab[j] + w * ac[j] - p[j]; d += q[j] * q[j]; }
    return sqrt(d);
}

/* The largest distance from a point of `from` inside lo..hi to the surface
 * of `to` (every face, triangulated as a fan), searched within `reach`
 * metres: triangles are bucketed in cubes of side `reach`, and a point is
 * measured against the 27 cubes around its own (a point farther than reach
 * from every triangle counts as reach). Exact for what it measures, unlike a
 * sampled estimate; points only, which a voxel mesh spaces below a voxel. */
static double surface_gap(const strata_geo *from, const strata_geo *to, const double lo[3], const double hi[3],
                          double reach) {
    const float *P = strata_geo_P(to);
    const uint32_t *fs = strata_geo_face_start(to), *cs = strata_geo_corners(to);
    double bmin[3] = {1e30, 1e30, 1e30};
    for (size_t i = 0; i < to->npoints; i++)
        for (int j = 0; j < 3; j++) bmin[j] = fmin(bmin[j], P[3 * i + j]);
    enum { NB = 1 << 16 };
    /* hashed buckets of triangles (fan triangles as face, corner k) */
    size_t *count = calloc(NB + 1, sizeof *count), ntri = 0;
    for (size_t f = 0; f < to->nfaces; f++) ntri += fs[f + 1] - fs[f] - 2;
    uint64_t *items = malloc(2 * ntri * 27 * sizeof *items + 1);
    size_t nitems = 0;
#define CELL(x, j) ((long)floor(((x) - bmin[j]) / reach))
#define HASH(i, j, k) ((size_t)(((uint64_t)(i) * 73856093u ^ (uint64_t)(j) * 19349663u ^ (uint64_t)(k) * 83492791u) % NB))
    for (int pass = 0; pass < 2; pass++) {
        for (size_t f = 0; f < to->nfaces; f++)
            for (uint32_t k = fs[f] + 1; k + 1 < fs[f + 1]; k++) {
                const float *t[3] = {P + 3 * (size_t)cs[fs[f]], P + 3 * (size_t)cs[k], P + 3 * (size_t)cs[k + 1]};
                long c[3];
                for (int j = 0; j < 3; j++) c[j] = CELL((t[0][j] + t[1][j] + t[2][j]) / 3, j);
                size_t hsh = HASH(c[0], c[1], c[2]);
                if (pass == 0) count[hsh + 1]++;
                else items[count[hsh]++] = (uint64_t)f << 32 | k;
            }
        if (pass == 0)
            for (size_t i = 0; i < NB; i++) count[i + 1] += count[i];
        else
            for (size_t i = NB; i > 0; i--) count[i] = count[i - 1];
        if (pass == 1) count[0] = 0;
    }
    (void)nitems;
    double worst = 0;
    const float *Q = strata_geo_P(from);
    for (size_t i = 0; i < from->npoints; i++) {
        double p[3] = {Q[3 * i], Q[3 * i + 1], Q[3 * i + 2]};
        int in = 1;
        for (int j = 0; j < 3; j++) in = in && p[j] >= lo[j] && p[j] <= hi[j];
        if (!in) continue;
        double best = reach;
        long c[3];
        for (int j = 0; j < 3; j++) c[j] = CELL(p[j], j);
        /* a triangle's centroid lies within reach + its size of any of its
         * points: neighbouring cubes cover triangles smaller than reach */
        for (int dx = -1; dx <= 1; dx++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dz = -1; dz <= 1; dz++) {
                    size_t hsh = HASH(c[0] + dx, c[1] + dy, c[2] + dz);
                    for (size_t it = count[hsh]; it < count[hsh + 1]; it++) {
                        size_t f = (size_t)(items[it] >> 32);
                        uint32_t k = (uint32_t)(items[it] & 0xffffffffu);
                        double d = point_triangle(p, P + 3 * (size_t)cs[fs[f]], P + 3 * (size_t)cs[k],
                                                  P + 3 * (size_t)cs[k + 1]);
                        if (d < best) best = d;
                    }
                }
        if (best > worst) worst = best;
    }
#undef CELL
#undef HASH
    free(count);
    free(items);
    return worst;
}

/* The larger of the two one-sided gaps in lo..hi. */
static double gap_both(const strata_geo *a, const strata_geo *b, const double lo[3], const double hi[3]) {
    return fmax(surface_gap(a, b, lo, hi, 1.0), surface_gap(b, a, lo, hi, 1.0));
}

/* The smooth CSG on the path `path` forces ("full", "sparse"; NULL: the
 * choice strata_volume_csg makes itself), with `threads` threads. */
static strata_volume *csg_on(strata_context *ctx, const char *path, int threads, const strata_volume *a,
                             const strata_volume *b, strata_csg_op op, double r, double *seconds) {
    if (path) setenv("STRATA_SMOOTH_CSG_PATH", path, 1);
    else unsetenv("STRATA_SMOOTH_CSG_PATH");
    int saved = strata_context_threads(ctx);
    strata_context_set_threads(ctx, threads);
    strata_volume *v = NULL;
    double t0 = strata_now();
    if (a && b) CHECK_OK(ctx, strata_volume_csg(ctx, a, b, op, r, &v));
    if (seconds) *seconds = strata_now() - t0;
    strata_context_set_threads(ctx, saved);
    unsetenv("STRATA_SMOOTH_CSG_PATH");
    return v;
}

static uint64_t hash_of(strata_context *ctx, const strata_volume *v) {
    uint64_t h = 0;
    if (v) CHECK_OK(ctx, strata_volume_hash(ctx, v, &h));
    return h;
}

/* The comparison region: the terrain's top and what is cut into it, away
 * from its walls and bottom (their creases are the same in every result and
 * only slow the search). */
static const double REGION_LO[3] = {-22, -4, -16}, REGION_HI[3] = {22, 20, 16};

/* sparse against full for one operation: surfaces, counts, threads.
 * tolerance: the largest gap allowed between the two results' surfaces (m). */
static void compare_paths(strata_context *ctx, const char *name, const strata_volume *a, const strata_volume *b,
                          strata_csg_op op, double r, double h, double tolerance, double count_tolerance) {
    double tf = 0, ts = 0;
    strata_volume *full = csg_on(ctx, "full", 2, a, b, op, r, &tf);
    strata_volume *sparse = csg_on(ctx, "sparse", 2, a, b, op, r, &ts);
    /* the box-shaped local path, held to the same tolerance: where a blend
     * removes a sliver its replaced voxels take the blend's sign too */
    strata_volume *box = csg_on(ctx, "box", 2, a, b, op, r, NULL);
    strata_volume *chosen = csg_on(ctx, NULL, 2, a, b, op, r, NULL);
    strata_volume *one = csg_on(ctx, "sparse", 1, a, b, op, r, NULL);
    strata_volume *exact = csg_on(ctx, NULL, 2, a, b, op, 0, NULL);
    /* strata_volume_csg picks one of the two by itself (at this small size
     * it may take the whole grid: the tube is a large part of the volume) */
    CHECK(hash_of(ctx, chosen) == hash_of(ctx, sparse) || hash_of(ctx, chosen) == hash_of(ctx, full));
    CHECK(hash_of(ctx, one) == hash_of(ctx, sparse));
    /* Counts: outside the blend the sparse result is the exact boolean, voxel
     * for voxel; the full path re-normalises the whole volume, which fills
     * from_mesh's band to every voxel with |d| < 3 h (about 10% more voxels
     * here, 0.4% in bench_csg): the sparse count is held to the exact one. */
    double nf = (double)strata_volume_voxel_count(full), ns = (double)strata_volume_voxel_count(sparse);
    double ne = (double)strata_volume_voxel_count(exact);
    /* (a smooth intersection erodes the thin lenses where the tube just
     * dips into the ground, so there the full count is the one to match) */
    CHECK(fabs(ns - ne) <= count_tolerance * ne || fabs(ns - nf) <= count_tolerance * nf);
    strata_geo *mf = mesh_of(ctx, full), *ms = mesh_of(ctx, sparse), *me = mesh_of(ctx, exact);
    strata_geo *mb = mesh_of(ctx, box);
    double gap = -1, gap_full_exact = -1, gap_sparse_exact = -1, gap_box = -1;
    if (mf && ms && me && mb) {
        gap = gap_both(ms, mf, REGION_LO, REGION_HI);
        gap_box = gap_both(mb, mf, REGION_LO, REGION_HI);
        gap_full_exact = gap_both(mf, me, REGION_LO, REGION_HI);
        gap_sparse_exact = gap_both(ms, me, REGION_LO, REGION_HI);
    }
    CHECK(gap >= 0 && gap <= tolerance);
    CHECK(gap_box >= 0 && gap_box <= tolerance);
    /* the smooth op did something, and the sparse path kept it */
    CHECK(gap_sparse_exact > 0.05 * h);
    printf("%s: full %.2f s, sparse %.2f s; voxels exact %.0f, full %.0f, sparse %.0f (%+.2f%% of full); surface gap sparse-full %.4f "
           "voxel (box-full %.4f, full-exact %.4f, sparse-exact %.4f)\n",
           name, tf, ts, ne, nf, ns, 100 * (ns - nf) / nf, gap / h, gap_box / h, gap_full_exact / h, gap_sparse_exact / h);
    strata_geo_release(mf);
    strata_geo_release(ms);
    strata_geo_release(me);
    strata_geo_release(mb);
    strata_volume *vs[] = {full, sparse, box, chosen, one, exact};
    for (size_t i = 0; i < sizeof vs / sizeof *vs; i++) strata_volume_release(vs[i]);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_threads(ctx, 2);
    const double h = 0.25, r = 0.5; /* a fillet of 2 voxels, as 1 m at 0.5 m */
    strata_volume *land = vol(ctx, terrain(ctx, 48, 36, 96, 72, -6), h);
    /* the tunnel: from beyond the west wall, under the hill, out through the
     * east wall; it breaks the ground on the hill's flanks near both ends */
    const double p[3] = {-30, 0.3, -19}, q[3] = {30, 1.7, 19};
    strata_volume *bore = vol(ctx, tube(ctx, p, q, 2.0, 48), h);
    compare_paths(ctx, "terrain - tunnel", land, bore, STRATA_CSG_SUBTRACT, r, h, 0.1 * h, 0.01);

    /* an arch: a torus standing half in the hill, blended into the tunnelled ground */
    strata_volume *cut = csg_on(ctx, "sparse", 2, land, bore, STRATA_CSG_SUBTRACT, r, NULL);
    const double c[3] = {6, 3.0, -9};
    strata_volume *ring = vol(ctx, torus(ctx, c, 4.0, 0.8, 96, 24), h);
    compare_paths(ctx, "tunnelled terrain + arch", cut, ring, STRATA_CSG_UNION, r, h, 0.1 * h, 0.01);
    compare_paths(ctx, "terrain & tube (intersect)", land, bore, STRATA_CSG_INTERSECT, r, h, 0.1 * h, 0.01);

    /* a blend that touches nothing (the tube far above the ground): the exact boolean */
    const double p2[3] = {-10, 30, 0}, q2[3] = {10, 30, 0};
    strata_volume *sky = vol(ctx, tube(ctx, p2, q2, 1.0, 24), h);
    strata_volume *apart = csg_on(ctx, "sparse", 2, land, sky, STRATA_CSG_UNION, r, NULL);
    strata_volume *exact = csg_on(ctx, NULL, 2, land, sky, STRATA_CSG_UNION, 0, NULL);
    CHECK(apart && exact && hash_of(ctx, apart) == hash_of(ctx, exact));

    strata_volume *vs[] = {land, bore, cut, ring, sky, apart, exact};
    for (size_t i = 0; i < sizeof vs / sizeof *vs; i++) strata_volume_release(vs[i]);
    strata_context_release(ctx);
    return test_finish();
}
