/* Tests of runtime/bridge/vdb_ops.cpp: exact and smooth CSG of level sets,
 * offset and smoothing filters, and to_mesh{resolution}. Meshes are built
 * here (spheres, boxes) so the test depends on nothing else. */
#include "testutil.h"
#include "bridge/vdb.h"
#include "geo/geo.h"
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

/* UV sphere (shared in testutil): 40 x 80, noise > 0 makes a bumpy rock */
static strata_geo *sphere(strata_context *ctx, const double c[3], double r, double noise) {
    return test_uv_sphere(ctx, c, r, 40, 80, noise);
}

/* Axis-aligned box lo..hi as 6 outward quads. */
static strata_geo *box(strata_context *ctx, double x0, double y0, double z0, double x1, double y1, double z1) {
    strata_geo *g = strata_geo_new(STRATA_MESH, 8);
    float *P = strata_geo_P_write(g);
    for (int i = 0; i < 8; i++) {
        P[3 * i] = (float)((i & 1) ? x1 : x0);
        P[3 * i + 1] = (float)((i & 2) ? y1 : y0);
        P[3 * i + 2] = (float)((i & 4) ? z1 : z0);
    }
    static const uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                         {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    uint32_t fs[7];
    for (int f = 0; f <= 6; f++) fs[f] = (uint32_t)(4 * f);
    if (strata_geo_set_faces(ctx, g, 6, fs, &quads[0][0], 24) != STRATA_OK) { strata_geo_release(g); return NULL; }
    return g;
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

static strata_geo *mesh_of(strata_context *ctx, const strata_volume *v, double resolution) {
    strata_to_mesh_opts o = {0, 0, resolution};
    strata_geo *m = NULL;
    CHECK(v != NULL);
    if (!v) return NULL;
    CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, &o, &m));
    return m;
}

static strata_volume *csg(strata_context *ctx, const strata_volume *a, const strata_volume *b, strata_csg_op op,
                          double r) {
    strata_volume *v = NULL;
    CHECK(a && b);
    if (!a || !b) return NULL;
    CHECK_OK(ctx, strata_volume_csg(ctx, a, b, op, r, &v));
    return v;
}

/* Closed, manifold, consistently oriented; returns V - E + F (unique edges,
 * points used by faces only). */
static long closed_euler(strata_context *ctx, const strata_geo *m) {
    strata_edge_report r;
    CHECK(m != NULL);
    if (!m) return -999;
    CHECK_OK(ctx, strata_geo_edge_report(ctx, m, &r));
    CHECK(m->nfaces > 0);
    CHECK(r.open_edges == 0);
    CHECK(r.nonmanifold_edges == 0);
    CHECK(r.misoriented_edges == 0);
    const uint32_t *cp = strata_geo_corners(m), *fs = strata_geo_face_start(m);
    char *used = calloc(m->npoints ? m->npoints : 1, 1);
    size_t nused = 0;
    for (size_t k = 0; k < fs[m->nfaces]; k++)
        if (!used[cp[k]]) { used[cp[k]] = 1; nused++; }
    free(used);
    return (long)nused - (long)r.edges + (long)m->nfaces;
}

static double area(const strata_geo *m) {
    const float *P = strata_geo_P(m);
    const uint32_t *cp = strata_geo_corners(m), *fs = strata_geo_face_start(m);
    double a = 0;
    for (size_t f = 0; f < m->nfaces; f++) {
        const float *p0 = P + 3 * (size_t)cp[fs[f]];
        for (uint32_t k = fs[f] + 1; k + 1 < fs[f + 1]; k++) {
            const float *p1 = P + 3 * (size_t)cp[k], *p2 = P + 3 * (size_t)cp[k + 1];
            double u[3], w[3];
            for (int j = 0; j < 3; j++) { u[j] = p1[j] - p0[j]; w[j] = p2[j] - p0[j]; }
            double x = u[1] * w[2] - u[2] * w[1], y = u[2] * w[0] - u[0] * w[2], z = u[0] * w[1] - u[1] * w[0];
            a += 0.5 * sqrt(x * x + y * y + z * z);
        }
    }
    return a;
}

static char g_warning[512];
static void keep_warning(void *user, const char *message) {
    (void)user;
    snprintf(g_warning, sizeof g_warning, "%s", message);
}

/* Two unit spheres 1.2 m apart: the smooth union is closed and manifold and
 * adds a positive volume bounded by a fillet ring around the intersection
 * circle (radius R_c = sqrt(1 - 0.6^2) = 0.8): 2 pi R_c r^2. */
static void test_smooth_union_spheres(strata_context *ctx) {
    const double h = 0.05, r = 0.2;
    double c0[3] = {-0.6, 0, 0}, c1[3] = {0.6, 0, 0};
    strata_volume *a = vol(ctx, sphere(ctx, c0, 1.0, 0), h), *b = vol(ctx, sphere(ctx, c1, 1.0, 0), h);
    strata_volume *exact = csg(ctx, a, b, STRATA_CSG_UNION, 0);
    g_warning[0] = 0;
    strata_volume *smooth = csg(ctx, a, b, STRATA_CSG_UNION, r);
    /* band 3 voxels = 0.15 m < what r = 0.2 needs: widened, and said so */
    CHECK(strstr(g_warning, "smooth radius 0.2 m needs a band of 8 voxels; widened from 3") != NULL);
    if (!strstr(g_warning, "widened")) fprintf(stderr, "warning was: '%s'\n", g_warning);
    CHECK_NEAR(strata_volume_band(smooth), 3, 0);
    strata_geo *me = mesh_of(ctx, exact, 1), *ms = mesh_of(ctx, smooth, 1);
    CHECK(closed_euler(ctx, me) == 2);
    CHECK(closed_euler(ctx, ms) == 2);
    double ve = strata_geo_signed_volume(me), vs = strata_geo_signed_volume(ms);
    /* analytic union: two balls minus the lens, pi (4R + d)(2R - d)^2 / 12 */
    double lens = PI * (4 + 1.2) * (2 - 1.2) * (2 - 1.2) / 12, vu = 2 * 4.0 / 3.0 * PI - lens;
    CHECK_NEAR(ve / vu, 1.0, 0.01);
    double bound = 2 * PI * 0.8 * r * r;
    CHECK(vs > ve + 1e-4);
    CHECK(vs < ve + bound);
    printf("smooth union: exact %.4f, smooth %.4f (+%.4f, bound %.4f)\n", ve, vs, vs - ve, bound);

    /* a tiny radius is nearly the exact surface: widening the inputs and
     * re-normalising the result (fast sweeping) move it by a fraction of a
     * voxel, well within 1% of the volume of two unit spheres at 20 voxels
     * per metre */
    strata_volume *tiny = csg(ctx, a, b, STRATA_CSG_UNION, 1e-4);
    strata_geo *mt = mesh_of(ctx, tiny, 1);
    CHECK_NEAR(strata_geo_signed_volume(mt) / ve, 1.0, 0.01);

    /* determinism: 1 and 2 threads give the same grid */
    int saved = strata_context_threads(ctx);
    strata_context_set_threads(ctx, 1);
    strata_volume *s1 = csg(ctx, a, b, STRATA_CSG_UNION, r), *e1 = csg(ctx, a, b, STRATA_CSG_SUBTRACT, 0);
    strata_context_set_threads(ctx, 2);
    strata_volume *s2 = csg(ctx, a, b, STRATA_CSG_UNION, r), *e2 = csg(ctx, a, b, STRATA_CSG_SUBTRACT, 0);
    strata_context_set_threads(ctx, saved);
    uint64_t ha, hb;
    CHECK(strata_volume_hash(ctx, s1, &ha) == STRATA_OK && strata_volume_hash(ctx, s2, &hb) == STRATA_OK && ha == hb);
    CHECK(strata_volume_hash(ctx, s1, &ha) == STRATA_OK && strata_volume_hash(ctx, smooth, &hb) == STRATA_OK && ha == hb);
    CHECK(strata_volume_hash(ctx, e1, &ha) == STRATA_OK && strata_volume_hash(ctx, e2, &hb) == STRATA_OK && ha == hb);

    /* intersection: the lens, and smooth intersection removes volume */
    strata_volume *li = csg(ctx, a, b, STRATA_CSG_INTERSECT, 0), *ls = csg(ctx, a, b, STRATA_CSG_INTERSECT, 0.1);
    strata_geo *mli = mesh_of(ctx, li, 1), *mls = mesh_of(ctx, ls, 1);
    CHECK_NEAR(strata_geo_signed_volume(mli) / lens, 1.0, 0.05);
    CHECK(closed_euler(ctx, mls) == 2);
    CHECK(strata_geo_signed_volume(mls) < strata_geo_signed_volume(mli));

    /* inputs are values: unchanged by all of the above */
    strata_geo *ma = mesh_of(ctx, a, 1);
    CHECK_NEAR(strata_geo_signed_volume(ma), 4.0 / 3.0 * PI, 0.05);

    strata_geo *gs[] = {me, ms, mt, mli, mls, ma};
    for (size_t i = 0; i < sizeof gs / sizeof *gs; i++) strata_geo_release(gs[i]);
    strata_volume *vs_[] = {a, b, exact, smooth, tiny, s1, s2, e1, e2, li, ls};
    for (size_t i = 0; i < sizeof vs_ / sizeof *vs_; i++) strata_volume_release(vs_[i]);
}

/* A slab minus a tube through it: a through-hole, genus 1, so V - E + F = 0;
 * exact and smooth. */
/* A small sphere on a big slab: the blend touches a small part of the slab,
 * so only that part is widened, blended and re-normalised (blend_region in
 * vdb_ops.cpp). The result must be one closed surface with no seam where the
 * blended part meets the exact rest, the slab's top must be untouched away
 * from the sphere, and the fillet must add volume within its bound. */
static void test_local_smooth_union(strata_context *ctx) {
    const double h = 0.1, r = 0.4;
    const double c[3] = {0, 1.5, 0};
    strata_volume *slab = vol(ctx, box(ctx, -12, -1, -12, 12, 1, 12), h);
    strata_volume *ball = vol(ctx, sphere(ctx, c, 1.0, 0), h);
    strata_volume *exact = csg(ctx, slab, ball, STRATA_CSG_UNION, 0);
    strata_volume *smooth = csg(ctx, slab, ball, STRATA_CSG_UNION, r);
    strata_geo *me = mesh_of(ctx, exact, 1), *ms = mesh_of(ctx, smooth, 1);
    CHECK(closed_euler(ctx, ms) == 2);
    if (me && ms) {
        double ve = strata_geo_signed_volume(me), vs = strata_geo_signed_volume(ms);
        /* the ring where the sphere meets the slab's top: radius sqrt(1 - 0.5^2) */
        double rc = sqrt(1 - 0.25), bound = 2 * PI * rc * r * r;
        CHECK(vs > ve + 0.05 * bound);
        CHECK(vs < ve + bound);
        /* away from the sphere the top is the slab's own, exactly as the exact union meshes it */
        const float *P = strata_geo_P(ms);
        double worst = 0;
        for (size_t i = 0; i < ms->npoints; i++) {
            double x = P[3 * i], y = P[3 * i + 1], z = P[3 * i + 2];
            if (y > 0.5 && x * x + z * z > 3 * 3 && fabs(x) < 11 && fabs(z) < 11) worst = fmax(worst, fabs(y - 1));
        }
        CHECK(worst < 0.01 * h);
    }
    /* the same bytes for 1 and 2 threads */
    strata_context_set_threads(ctx, 1);
    strata_volume *one = csg(ctx, slab, ball, STRATA_CSG_UNION, r);
    strata_context_set_threads(ctx, 2);
    uint64_t ha, hb;
    CHECK(one && smooth && strata_volume_hash(ctx, one, &ha) == STRATA_OK && strata_volume_hash(ctx, smooth, &hb) == STRATA_OK && ha == hb);
    strata_geo_release(me);
    strata_geo_release(ms);
    strata_volume *vs[] = {slab, ball, exact, smooth, one};
    for (size_t i = 0; i < sizeof vs / sizeof *vs; i++) strata_volume_release(vs[i]);
}

static void test_through_hole(strata_context *ctx) {
    const double h = 0.1;
    strata_volume *slab = vol(ctx, box(ctx, -2, -0.5, -2, 2, 0.5, 2), h);
    strata_volume *tube = vol(ctx, box(ctx, -0.5, -1.5, -0.5, 0.5, 1.5, 0.5), h);
    strata_volume *hole = csg(ctx, slab, tube, STRATA_CSG_SUBTRACT, 0);
    strata_volume *soft = csg(ctx, slab, tube, STRATA_CSG_SUBTRACT, 0.2);
    strata_geo *mh = mesh_of(ctx, hole, 1), *ms = mesh_of(ctx, soft, 1);
    CHECK(closed_euler(ctx, mh) == 0);
    CHECK(closed_euler(ctx, ms) == 0);
    CHECK_NEAR(strata_geo_signed_volume(mh), 16 - 1, 15 * 0.02);
    /* the smooth max rounds the hole's rims: less material than the exact cut */
    CHECK(strata_geo_signed_volume(ms) < strata_geo_signed_volume(mh));
    strata_geo_release(mh);
    strata_geo_release(ms);

    /* a cave with an arch: subtract a cavity, then add a pillar back inside
     * it (floor to ceiling) - the cavity's wall becomes a torus: outer
     * sphere-like surface (2) + inner genus-1 surface (0) = 2 */
    strata_volume *block = vol(ctx, box(ctx, -3, -3, -3, 3, 3, 3), h);
    strata_volume *cavity = vol(ctx, box(ctx, -2, -2, -2, 2, 2, 2), h);
    strata_volume *pillar = vol(ctx, box(ctx, -0.5, -2.5, -0.5, 0.5, 2.5, 0.5), h);
    strata_volume *cave = csg(ctx, block, cavity, STRATA_CSG_SUBTRACT, 0);
    strata_volume *arch = csg(ctx, cave, pillar, STRATA_CSG_UNION, 0.3);
    strata_geo *mc = mesh_of(ctx, cave, 1), *ma = mesh_of(ctx, arch, 1);
    CHECK(closed_euler(ctx, mc) == 4); /* two sphere-like surfaces */
    CHECK(closed_euler(ctx, ma) == 2);
    CHECK_NEAR(strata_geo_signed_volume(mc), 216 - 64, 152 * 0.02);
    CHECK(strata_geo_signed_volume(ma) > 216 - 64 + 4 * 0.98);
    /* and union first, subtract after: a block with a bump, tunnel through both */
    strata_volume *bump = vol(ctx, box(ctx, -1, 2, -1, 1, 4, 1), h);
    strata_volume *tunnel = vol(ctx, box(ctx, -0.5, -4, -0.5, 0.5, 5, 0.5), h);
    strata_volume *hill = csg(ctx, block, bump, STRATA_CSG_UNION, 0.3);
    strata_volume *bored = csg(ctx, hill, tunnel, STRATA_CSG_SUBTRACT, 0.2);
    strata_geo *mb = mesh_of(ctx, bored, 1);
    CHECK(closed_euler(ctx, mb) == 0);
    strata_geo_release(mc);
    strata_geo_release(ma);
    strata_geo_release(mb);
    strata_volume *all[] = {slab, tube, hole, soft, block, cavity, pillar, cave, arch, bump, tunnel, hill, bored};
    for (size_t i = 0; i < sizeof all / sizeof *all; i++) strata_volume_release(all[i]);
}

static void test_bad_input(strata_context *ctx) {
    double c[3] = {0, 0, 0};
    strata_volume *a = vol(ctx, sphere(ctx, c, 1.0, 0), 0.1), *b = vol(ctx, sphere(ctx, c, 0.5, 0), 0.05);
    strata_volume *out = (strata_volume *)1;
    CHECK(strata_volume_csg(ctx, a, b, STRATA_CSG_UNION, 0, &out) == STRATA_ERR_INVALID);
    CHECK(out == NULL);
    CHECK(strstr(strata_last_error(ctx), "different voxel sizes (0.1 m and 0.05 m)") != NULL);
    CHECK(strata_volume_csg(ctx, a, a, STRATA_CSG_UNION, -1, &out) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "volume.union: smooth radius must be >= 0 m") != NULL);
    CHECK(strata_volume_csg(ctx, a, a, STRATA_CSG_SUBTRACT, NAN, &out) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "volume.subtract: smooth radius must be a finite") != NULL);
    CHECK(strata_volume_csg(ctx, a, NULL, STRATA_CSG_INTERSECT, 0, &out) == STRATA_ERR_INVALID);
    CHECK(strata_volume_csg(ctx, a, a, (strata_csg_op)7, 0, &out) == STRATA_ERR_INVALID);
    CHECK(strata_volume_csg(ctx, a, a, STRATA_CSG_UNION, 1000, &out) == STRATA_ERR_LIMIT);
    CHECK(strstr(strata_last_error(ctx), "needs a band of") != NULL);
    CHECK(strata_volume_offset(ctx, a, NAN, &out) == STRATA_ERR_INVALID);
    CHECK(strata_volume_offset(ctx, a, INFINITY, &out) == STRATA_ERR_INVALID);
    strata_volume_smooth_opts so = {STRATA_VOLUME_SMOOTH_GAUSSIAN, -1, 1};
    CHECK(strata_volume_smooth(ctx, a, &so, &out) == STRATA_ERR_INVALID);
    so.iterations = 1;
    so.width = 9; /* wider than the 3-voxel band */
    CHECK(strata_volume_smooth(ctx, a, &so, &out) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "width must be in [1, 3]") != NULL);
    so.method = (strata_volume_smooth_method)5;
    so.width = 1;
    CHECK(strata_volume_smooth(ctx, a, &so, &out) == STRATA_ERR_INVALID);
    strata_to_mesh_opts mo = {0, 0, NAN};
    strata_geo *m = NULL;
    CHECK(strata_volume_to_mesh(ctx, a, &mo, &m) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "resolution") != NULL);
    mo.resolution = -2;
    CHECK(strata_volume_to_mesh(ctx, a, &mo, &m) == STRATA_ERR_INVALID);

    /* the memory cap: refused with the estimate, before allocating */
    uint64_t cap = strata_context_memory_cap(ctx);
    /* the cap counts what the process holds already */
    const uint64_t in_use = strata_memory_in_use();
    strata_context_set_memory_cap(ctx, in_use + (4u << 20));
    CHECK(strata_volume_csg(ctx, a, a, STRATA_CSG_UNION, 0.5, &out) == STRATA_ERR_LIMIT);
    CHECK(strstr(strata_last_error(ctx), "an estimated") != NULL);
    CHECK(strstr(strata_last_error(ctx), "in use; the memory cap is") != NULL);
    CHECK(strstr(strata_last_error(ctx), "smaller smooth radius") != NULL);
    CHECK(strata_volume_offset(ctx, a, 0.5, &out) == STRATA_ERR_LIMIT);
    strata_context_set_memory_cap(ctx, in_use + (64u << 20));
    mo.resolution = 16;
    CHECK(strata_volume_to_mesh(ctx, a, &mo, &m) == STRATA_ERR_LIMIT);
    CHECK(strstr(strata_last_error(ctx), "at resolution 16") != NULL);
    strata_context_set_memory_cap(ctx, cap);
    CHECK(out == NULL && m == NULL);
    strata_volume_release(a);
    strata_volume_release(b);
}

static void test_filters(strata_context *ctx) {
    double c[3] = {0, 0, 0};
    strata_volume *v = vol(ctx, sphere(ctx, c, 1.0, 0), 0.05);
    strata_volume *grown = NULL, *shrunk = NULL;
    CHECK_OK(ctx, strata_volume_offset(ctx, v, 0.2, &grown));
    CHECK_OK(ctx, strata_volume_offset(ctx, v, -0.2, &shrunk));
    strata_geo *m0 = mesh_of(ctx, v, 1), *mg = mesh_of(ctx, grown, 1), *msh = mesh_of(ctx, shrunk, 1);
    double v0 = strata_geo_signed_volume(m0);
    CHECK(closed_euler(ctx, mg) == 2);
    CHECK_NEAR(strata_geo_signed_volume(mg) / (4.0 / 3.0 * PI * 1.2 * 1.2 * 1.2), 1.0, 0.03);
    CHECK_NEAR(strata_geo_signed_volume(msh) / (4.0 / 3.0 * PI * 0.8 * 0.8 * 0.8), 1.0, 0.03);
    CHECK(strata_geo_signed_volume(mg) > v0);
    CHECK_NEAR(strata_volume_band(grown), 3, 0);

    /* resolution 2: about 4x the triangles, still closed, same volume */
    strata_geo *m2 = mesh_of(ctx, v, 2);
    double ratio = (double)m2->nfaces / (double)m0->nfaces;
    printf("to_mesh resolution 2: %zu -> %zu triangles (x%.2f)\n", m0->nfaces, m2->nfaces, ratio);
    CHECK(ratio > 3.5 && ratio < 4.5);
    CHECK(closed_euler(ctx, m2) == 2);
    CHECK_NEAR(strata_geo_signed_volume(m2) / v0, 1.0, 0.01);
    strata_to_mesh_opts iso = {0.1, 0, 2};
    strata_geo *mi = NULL;
    CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, &iso, &mi));
    CHECK_NEAR(strata_geo_signed_volume(mi) / (4.0 / 3.0 * PI * 1.1 * 1.1 * 1.1), 1.0, 0.03);

    /* smoothing a bumpy sphere reduces its surface area */
    strata_volume *rock = vol(ctx, sphere(ctx, c, 1.0, 0.08), 0.05);
    strata_volume_smooth_opts mean = {STRATA_VOLUME_SMOOTH_MEAN_CURVATURE, 5, 1};
    strata_volume_smooth_opts gauss = {STRATA_VOLUME_SMOOTH_GAUSSIAN, 3, 2};
    strata_volume *sm = NULL, *sg = NULL;
    CHECK_OK(ctx, strata_volume_smooth(ctx, rock, &mean, &sm));
    CHECK_OK(ctx, strata_volume_smooth(ctx, rock, &gauss, &sg));
    strata_geo *mr = mesh_of(ctx, rock, 1), *mm = mesh_of(ctx, sm, 1), *mgs = mesh_of(ctx, sg, 1);
    printf("smooth: area %.4f -> mean %.4f, gaussian %.4f\n", area(mr), area(mm), area(mgs));
    CHECK(area(mm) < area(mr));
    CHECK(area(mgs) < area(mr));
    CHECK(closed_euler(ctx, mm) == 2);

    /* filters are deterministic across thread counts */
    int saved = strata_context_threads(ctx);
    strata_volume *t1 = NULL, *t2 = NULL;
    strata_context_set_threads(ctx, 1);
    CHECK_OK(ctx, strata_volume_smooth(ctx, rock, &mean, &t1));
    strata_context_set_threads(ctx, 2);
    CHECK_OK(ctx, strata_volume_smooth(ctx, rock, &mean, &t2));
    strata_context_set_threads(ctx, saved);
    uint64_t ha, hb;
    CHECK(strata_volume_hash(ctx, t1, &ha) == STRATA_OK && strata_volume_hash(ctx, t2, &hb) == STRATA_OK && ha == hb);

    strata_geo *gs[] = {m0, mg, msh, m2, mi, mr, mm, mgs};
    for (size_t i = 0; i < sizeof gs / sizeof *gs; i++) strata_geo_release(gs[i]);
    strata_volume *vs[] = {v, grown, shrunk, rock, sm, sg, t1, t2};
    for (size_t i = 0; i < sizeof vs / sizeof *vs; i++) strata_volume_release(vs[i]);
}

/* Noise on the distance field (issue 4): deterministic per seed and for
 * any thread count, changes with the seed, amplitude 0 is the input, the
 * band is widened when the amplitude passes it, and the meshed rock stays
 * closed with the input's band. */
static void test_noise(strata_context *ctx) {
    double c[3] = {0, 0, 0};
    strata_volume *v = vol(ctx, sphere(ctx, c, 1.0, 0), 0.05);
    strata_volume_noise_opts o = {0.2, {2, 2, 2}, 5, 0, 0, 7};
    strata_volume *n0 = NULL, *n1 = NULL, *n2 = NULL, *other = NULL, *zero = NULL, *small = NULL;
    g_warning[0] = 0;
    CHECK_OK(ctx, strata_volume_noise(ctx, v, &o, &n0));
    /* 0.2 m is more than the band (3 voxels, 0.15 m): 3 + 0.2 / 0.05 = 7 */
    CHECK(strstr(g_warning, "amplitude 0.2 m needs a band of 7 voxels; widened from 3") != NULL);
    int saved = strata_context_threads(ctx);
    strata_context_set_threads(ctx, 1);
    CHECK_OK(ctx, strata_volume_noise(ctx, v, &o, &n1));
    strata_context_set_threads(ctx, 2);
    CHECK_OK(ctx, strata_volume_noise(ctx, v, &o, &n2));
    strata_context_set_threads(ctx, saved);
    uint64_t ha, hb;
    CHECK(strata_volume_hash(ctx, n1, &ha) == STRATA_OK && strata_volume_hash(ctx, n2, &hb) == STRATA_OK && ha == hb);
    CHECK(strata_volume_hash(ctx, n0, &ha) == STRATA_OK && strata_volume_hash(ctx, n1, &hb) == STRATA_OK && ha == hb);
    CHECK(strata_volume_hash(ctx, n0, &ha) == STRATA_OK && strata_volume_hash(ctx, v, &hb) == STRATA_OK && ha != hb);
    o.seed = 8;
    CHECK_OK(ctx, strata_volume_noise(ctx, v, &o, &other));
    CHECK(strata_volume_hash(ctx, other, &ha) == STRATA_OK && strata_volume_hash(ctx, n0, &hb) == STRATA_OK && ha != hb);
    strata_volume_noise_opts z = {0, {2, 2, 2}, 5, 0, 0, 7};
    CHECK_OK(ctx, strata_volume_noise(ctx, v, &z, &zero));
    CHECK(strata_volume_hash(ctx, zero, &ha) == STRATA_OK && strata_volume_hash(ctx, v, &hb) == STRATA_OK && ha == hb);
    /* an amplitude within the band: widened silently */
    strata_volume_noise_opts s = {0.05, {2, 2, 2}, 3, 0, 0, 7};
    g_warning[0] = 0;
    CHECK_OK(ctx, strata_volume_noise(ctx, v, &s, &small));
    CHECK(g_warning[0] == 0);
    CHECK_NEAR(strata_volume_band(n0), 3, 0);

    strata_geo *m0 = mesh_of(ctx, v, 1), *mn = mesh_of(ctx, n0, 1), *ms = mesh_of(ctx, small, 1);
    CHECK(closed_euler(ctx, mn) == 2);
    CHECK(closed_euler(ctx, ms) == 2);
    /* the surface moved by at most the amplitude: the volume stays between
     * the balls of radius 0.8 and 1.2, and the rock is rougher (more area) */
    double vn = strata_geo_signed_volume(mn);
    CHECK(vn > 4.0 / 3.0 * PI * 0.8 * 0.8 * 0.8 && vn < 4.0 / 3.0 * PI * 1.2 * 1.2 * 1.2);
    CHECK(area(mn) > area(m0));
    printf("noise: volume %.4f -> %.4f, area %.4f -> %.4f\n", strata_geo_signed_volume(m0), vn, area(m0), area(mn));

    /* bad input */
    strata_volume *out = (strata_volume *)1;
    strata_volume_noise_opts bad = {NAN, {1, 1, 1}, 5, 0, 0, 0};
    CHECK(strata_volume_noise(ctx, v, &bad, &out) == STRATA_ERR_INVALID);
    CHECK(out == NULL);
    CHECK(strstr(strata_last_error(ctx), "volume.noise: amplitude must be a finite") != NULL);
    bad.amplitude = 0.1;
    bad.octaves = 17;
    CHECK(strata_volume_noise(ctx, v, &bad, &out) == STRATA_ERR_INVALID);
    bad.octaves = 5;
    bad.frequency[1] = -1;
    CHECK(strata_volume_noise(ctx, v, &bad, &out) == STRATA_ERR_INVALID);
    CHECK(strata_volume_noise(ctx, v, NULL, &out) == STRATA_ERR_INVALID);
    bad.frequency[1] = 1;
    bad.amplitude = 100; /* 2003 voxels of band */
    CHECK(strata_volume_noise(ctx, v, &bad, &out) == STRATA_ERR_LIMIT);

    strata_geo *gs[] = {m0, mn, ms};
    for (size_t i = 0; i < sizeof gs / sizeof *gs; i++) strata_geo_release(gs[i]);
    strata_volume *vs[] = {v, n0, n1, n2, other, zero, small};
    for (size_t i = 0; i < sizeof vs / sizeof *vs; i++) strata_volume_release(vs[i]);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, keep_warning, NULL);
    strata_context_set_note(ctx, keep_warning, NULL); /* band widening is a note */
    test_smooth_union_spheres(ctx);
    test_local_smooth_union(ctx);
    test_through_hole(ctx);
    test_bad_input(ctx);
    test_filters(ctx);
    test_noise(ctx);
    strata_context_release(ctx);
    return test_finish();
}
