/* Subdivision (runtime/bridge/subdiv.h) and primitives (runtime/geo/primitives.h):
 * catmark on a cube (face counts, closed, shrinks toward a sphere), loop on
 * triangles, loop refuses quads, open borders stay on their line, face
 * attributes inherited exactly, point and corner attributes interpolated,
 * int attributes, the memory cap refused before any work, determinism,
 * interrupts; primitives closed, manifold, outward, with the right Euler
 * characteristic, and bad primitive options. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "bridge/subdiv.h"
#include "geo/primitives.h"
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static int warnings;
static void count_warn(void *user, const char *message) { (void)user; (void)message; warnings++; }

static strata_edge_report edges_of(strata_context *ctx, const strata_geo *g) {
    strata_edge_report e;
    memset(&e, 0, sizeof e);
    CHECK_OK(ctx, strata_geo_edge_report(ctx, g, &e));
    return e;
}

static int closed_manifold(strata_context *ctx, const strata_geo *g) {
    strata_edge_report e = edges_of(ctx, g);
    return e.open_edges == 0 && e.nonmanifold_edges == 0 && e.misoriented_edges == 0;
}

static long euler(strata_context *ctx, const strata_geo *g) {
    strata_edge_report e = edges_of(ctx, g);
    return (long)g->npoints - (long)e.edges + (long)g->nfaces;
}

static int all_size(const strata_geo *g, unsigned n) {
    for (size_t f = 0; f < g->nfaces; f++)
        if (strata_geo_face_size(g, f) != n) return 0;
    return 1;
}

static strata_geo *subdiv(strata_context *ctx, const strata_geo *g, strata_subdiv_scheme s, int levels) {
    strata_subdiv_opts o = {levels, s, 0, 0};
    strata_geo *out = NULL;
    CHECK_OK(ctx, strata_subdivide(ctx, g, &o, &out, NULL));
    return out;
}

static void test_catmark_cube(strata_context *ctx) {
    strata_geo *cube = test_cube(ctx);
    if (!cube) return;
    double prev = strata_geo_signed_volume(cube);
    CHECK_NEAR(prev, 1.0, 1e-6);
    for (int n = 1; n <= 3; n++) {
        strata_geo *r = subdiv(ctx, cube, STRATA_SUBDIV_CATMARK, n);
        if (!r) continue;
        size_t want = 6;
        for (int k = 0; k < n; k++) want *= 4;
        CHECK(r->nfaces == want);
        CHECK(all_size(r, 4));
        CHECK(closed_manifold(ctx, r));
        CHECK(euler(ctx, r) == 2);
        double v = strata_geo_signed_volume(r);
        /* shrinks toward the limit surface (about 0.329 for the unit cube,
         * well inside the cube's inscribed sphere of pi/6) */
        CHECK(v < prev && v > 0.32);
        prev = v;
        /* the input points come first (children of vertices are numbered first) */
        CHECK(r->npoints > 8);
        strata_geo_release(r);
    }
    strata_geo_release(cube);
}

static void test_loop_triangles(strata_context *ctx) {
    strata_geo *cube = test_cube(ctx), *tri = NULL;
    if (!cube) return;
    CHECK_OK(ctx, strata_geo_triangulate(ctx, cube, &tri));
    if (tri) {
        for (int n = 1; n <= 3; n++) {
            strata_geo *r = subdiv(ctx, tri, STRATA_SUBDIV_LOOP, n);
            if (!r) continue;
            size_t want = 12;
            for (int k = 0; k < n; k++) want *= 4;
            CHECK(r->nfaces == want && all_size(r, 3));
            CHECK(closed_manifold(ctx, r));
            CHECK(euler(ctx, r) == 2);
            CHECK(strata_geo_signed_volume(r) > 0 && strata_geo_signed_volume(r) < 1);
            strata_geo_release(r);
        }
    }
    /* loop refuses quads, naming the face */
    strata_subdiv_opts o = {1, STRATA_SUBDIV_LOOP, 0, 0};
    strata_geo *r = NULL;
    CHECK(strata_subdivide(ctx, cube, &o, &r, NULL) == STRATA_ERR_INVALID && r == NULL);
    CHECK(strstr(strata_last_error(ctx), "face 0 has 4 corners") != NULL);
    /* bilinear: quads, points stay on the cube (volume exactly 1) */
    r = subdiv(ctx, tri, STRATA_SUBDIV_BILINEAR, 2);
    if (r) {
        CHECK(r->nfaces == 12 * 3 * 4 && all_size(r, 4));
        CHECK_NEAR(strata_geo_signed_volume(r), 1.0, 1e-5);
        CHECK(closed_manifold(ctx, r));
    }
    strata_geo_release(r);
    strata_geo_release(tri);
    strata_geo_release(cube);
}

/* An open 2 m x 2 m grid (triangles, point uv): the border points stay on
 * the border lines, the corners stay, and point uv stays the same affine
 * function of P (refinement weights sum to one). */
static void test_boundary(strata_context *ctx) {
    strata_grid_opts go = {{2, 2}, {4, 4}, {0, 0, 0}};
    strata_geo *grid = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &grid));
    if (!grid) return;
    strata_subdiv_scheme schemes[2] = {STRATA_SUBDIV_LOOP, STRATA_SUBDIV_CATMARK};
    for (int s = 0; s < 2; s++) {
        strata_geo *r = subdiv(ctx, grid, schemes[s], 2);
        if (!r) continue;
        strata_edge_report e = edges_of(ctx, r);
        CHECK(e.open_edges == 16 * 4);  /* 16 border edges, each split twice */
        CHECK(e.nonmanifold_edges == 0 && e.misoriented_edges == 0);
        /* every point of an open edge is on the border square */
        const float *P = strata_geo_P(r);
        const uint32_t *fs = strata_geo_face_start(r), *cp = strata_geo_corners(r);
        size_t on_border = 0;
        for (size_t i = 0; i < r->npoints; i++) {
            float x = fabsf(P[3 * i]), z = fabsf(P[3 * i + 2]);
            if (fabsf(x - 1) < 1e-6f || fabsf(z - 1) < 1e-6f) on_border++;
        }
        CHECK(on_border == 16 * 4);
        float mn[3], mx[3];
        strata_geo_bounds(r, mn, mx);
        CHECK_NEAR(mn[0], -1, 1e-6); CHECK_NEAR(mx[0], 1, 1e-6);
        CHECK_NEAR(mn[2], -1, 1e-6); CHECK_NEAR(mx[2], 1, 1e-6);
        CHECK_NEAR(mn[1], 0, 1e-7); CHECK_NEAR(mx[1], 0, 1e-7);
        /* the four corners are still points */
        int corners = 0;
        for (size_t i = 0; i < r->npoints; i++)
            if (fabsf(fabsf(P[3 * i]) - 1) < 1e-6f && fabsf(fabsf(P[3 * i + 2]) - 1) < 1e-6f) corners++;
        CHECK(corners == 4);
        (void)fs; (void)cp;
        const strata_attr *uv = strata_geo_find(r, STRATA_POINT, "uv");
        CHECK(uv != NULL);
        if (uv) {
            const float *t = uv->data->data;
            double worst = 0;
            for (size_t i = 0; i < r->npoints; i++) {
                worst = fmax(worst, fabs(t[2 * i] - (P[3 * i] + 1) / 2));
                worst = fmax(worst, fabs(t[2 * i + 1] - (P[3 * i + 2] + 1) / 2));
            }
            CHECK(worst < 1e-5);
        }
        /* N was on the input: recomputed, still +Y on a flat grid */
        const strata_attr *N = strata_geo_find(r, STRATA_POINT, "N");
        CHECK(N && N->components == 3);
        if (N) {
            const float *n = N->data->data;
            int up = 1;
            for (size_t i = 0; i < r->npoints; i++) up &= fabsf(n[3 * i + 1] - 1) < 1e-5f;
            CHECK(up);
        }
        strata_geo_release(r);
    }
    /* without the extra corners (corner_angle 180), the grid corners that have
     * two triangles are rounded off: the rule above is what keeps them */
    strata_subdiv_opts o180 = {2, STRATA_SUBDIV_LOOP, 0, 180};
    strata_geo *r = NULL;
    CHECK_OK(ctx, strata_subdivide(ctx, grid, &o180, &r, NULL));
    if (r) {
        const float *P = strata_geo_P(r);
        int corners = 0;
        for (size_t i = 0; i < r->npoints; i++)
            if (fabsf(fabsf(P[3 * i]) - 1) < 1e-6f && fabsf(fabsf(P[3 * i + 2]) - 1) < 1e-6f) corners++;
        CHECK(corners == 2);
        strata_geo_release(r);
    }
    o180.corner_angle = 200;
    r = NULL;
    CHECK(strata_subdivide(ctx, grid, &o180, &r, NULL) == STRATA_ERR_INVALID && !r);
    CHECK(strstr(strata_last_error(ctx), "corner angle") != NULL);
    strata_geo_release(grid);
}

/* Face attributes: "source", a group and a float pair, inherited exactly.
 * Bilinear keeps child faces inside their parent, so each child's centroid
 * is on its parent's cube side: that checks the values went to the right faces. */
static void test_face_attrs(strata_context *ctx) {
    strata_geo *cube = test_cube(ctx);
    if (!cube) return;
    int32_t *src = strata_geo_add(ctx, cube, STRATA_FACE, "source", STRATA_INT, 1);
    int32_t *top = strata_geo_add(ctx, cube, STRATA_FACE, "group:top", STRATA_INT, 1);
    float *w = strata_geo_add(ctx, cube, STRATA_FACE, "w", STRATA_FLOAT, 2);
    int32_t *det = strata_geo_add(ctx, cube, STRATA_DETAIL, "seed", STRATA_INT, 1);
    CHECK(src && top && w && det);
    if (!src || !top || !w || !det) { strata_geo_release(cube); return; }
    /* each cube side: its outward axis and sign, from its centroid */
    int axis[6], sign[6];
    const float *P0 = strata_geo_P(cube);
    const uint32_t *fs0 = strata_geo_face_start(cube), *cp0 = strata_geo_corners(cube);
    for (int f = 0; f < 6; f++) {
        double c[3] = {0, 0, 0};
        for (uint32_t k = fs0[f]; k < fs0[f + 1]; k++)
            for (int j = 0; j < 3; j++) c[j] += P0[3 * cp0[k] + j] / 4.0;
        axis[f] = 0;
        for (int j = 0; j < 3; j++) if (fabs(c[j] - 0.5) > fabs(c[axis[f]] - 0.5)) axis[f] = j;
        sign[f] = c[axis[f]] > 0.5;
        src[f] = 100 + f;
        top[f] = axis[f] == 1 && sign[f];
        w[2 * f] = (float)f * 0.5f;
        w[2 * f + 1] = -(float)f;
    }
    det[0] = 42;
    strata_subdiv_scheme schemes[3] = {STRATA_SUBDIV_BILINEAR, STRATA_SUBDIV_CATMARK, STRATA_SUBDIV_LOOP};
    for (int s = 0; s < 3; s++) {
        strata_geo *in = cube, *tri = NULL;
        if (schemes[s] == STRATA_SUBDIV_LOOP) {
            CHECK_OK(ctx, strata_geo_triangulate(ctx, cube, &tri));
            in = tri;
        }
        if (!in) continue;
        strata_geo *r = subdiv(ctx, in, schemes[s], 2);
        if (r) {
            const strata_attr *as = strata_geo_find(r, STRATA_FACE, "source");
            const strata_attr *ag = strata_geo_find(r, STRATA_FACE, "group:top");
            const strata_attr *aw = strata_geo_find(r, STRATA_FACE, "w");
            const strata_attr *ad = strata_geo_find(r, STRATA_DETAIL, "seed");
            CHECK(as && ag && aw && ad && as->type == STRATA_INT && aw->type == STRATA_FLOAT && aw->components == 2);
            if (as && ag && aw && ad) {
                const int32_t *rs = as->data->data, *rg = ag->data->data;
                const float *rw = aw->data->data;
                size_t count[6] = {0}, group = 0;
                int ok = 1, placed = 1;
                const float *P = strata_geo_P(r);
                const uint32_t *fs = strata_geo_face_start(r), *cp = strata_geo_corners(r);
                for (size_t f = 0; f < r->nfaces; f++) {
                    int p = rs[f] - 100;
                    if (p < 0 || p > 5) { ok = 0; continue; }
                    count[p]++;
                    group += (size_t)rg[f];
                    ok &= rg[f] == (axis[p] == 1 && sign[p]);
                    ok &= rw[2 * f] == (float)p * 0.5f && rw[2 * f + 1] == -(float)p;
                    if (schemes[s] == STRATA_SUBDIV_BILINEAR) {
                        double c = 0;
                        for (uint32_t k = fs[f]; k < fs[f + 1]; k++) c += P[3 * cp[k] + axis[p]];
                        c /= (double)(fs[f + 1] - fs[f]);
                        placed &= fabs(c - (sign[p] ? 1.0 : 0.0)) < 1e-6;
                    }
                }
                CHECK(ok && placed);
                size_t per = schemes[s] == STRATA_SUBDIV_LOOP ? 2 * 16 : 16;
                int counts_ok = 1;
                for (int f = 0; f < 6; f++) counts_ok &= count[f] == per;
                CHECK(counts_ok);
                CHECK(group == per);  /* group face count scales by 4^levels */
                CHECK(((const int32_t *)ad->data->data)[0] == 42);
            }
            strata_geo_release(r);
        }
        strata_geo_release(tri);
    }
    strata_geo_release(cube);
}

/* Corner uv on a box: linear per face (0..1 split into quarters at 2 levels);
 * with bilinear, uv is exactly the side's position map. */
static void test_uv(strata_context *ctx) {
    strata_box_opts bo = {{2, 2, 2}, {0, 0, 0}, {1, 1, 1}};
    strata_geo *box = NULL;
    CHECK_OK(ctx, strata_box(ctx, &bo, &box));
    if (!box) return;
    strata_geo *r = subdiv(ctx, box, STRATA_SUBDIV_CATMARK, 2);
    if (r) {
        const strata_attr *uv = strata_geo_find(r, STRATA_VERTEX, "uv");
        CHECK(uv && uv->components == 2);
        if (uv) {
            const float *t = uv->data->data;
            int quarters = 1;
            for (size_t c = 0; c < 2 * r->ncorners; c++) {
                double q = t[c] * 4;
                quarters &= fabs(q - floor(q + 0.5)) < 1e-6 && t[c] >= 0 && t[c] <= 1;
            }
            CHECK(quarters);
        }
        CHECK(closed_manifold(ctx, r));
        strata_geo_release(r);
    }
    r = subdiv(ctx, box, STRATA_SUBDIV_BILINEAR, 3);
    if (r) {
        const strata_attr *uv = strata_geo_find(r, STRATA_VERTEX, "uv");
        const float *P = strata_geo_P(r);
        const uint32_t *fs = strata_geo_face_start(r), *cp = strata_geo_corners(r);
        int checked = 0, ok = 1;
        for (size_t f = 0; uv && f < r->nfaces; f++) {
            /* sides facing +X: a = Y, b = Z (primitives.c), uv = ((y+1)/2, (z+1)/2) */
            int plus_x = 1;
            for (uint32_t k = fs[f]; k < fs[f + 1]; k++) plus_x &= fabsf(P[3 * cp[k]] - 1) < 1e-6f;
            if (!plus_x) continue;
            checked++;
            const float *t = uv->data->data;
            for (uint32_t k = fs[f]; k < fs[f + 1]; k++) {
                ok &= fabs(t[2 * k] - (P[3 * cp[k] + 1] + 1) / 2) < 1e-6;
                ok &= fabs(t[2 * k + 1] - (P[3 * cp[k] + 2] + 1) / 2) < 1e-6;
            }
        }
        CHECK(checked == 64 && ok);
        strata_geo_release(r);
    }
    /* smooth_uv: still inside 0..1, corners of the sides kept */
    strata_subdiv_opts so = {2, STRATA_SUBDIV_CATMARK, 1, 0};
    r = NULL;
    CHECK_OK(ctx, strata_subdivide(ctx, box, &so, &r, NULL));
    if (r) {
        const strata_attr *uv = strata_geo_find(r, STRATA_VERTEX, "uv");
        int inside = uv != NULL;
        for (size_t c = 0; uv && c < 2 * r->ncorners; c++) {
            float v = ((const float *)uv->data->data)[c];
            inside &= v >= -1e-6f && v <= 1 + 1e-6f;
        }
        CHECK(inside);
        strata_geo_release(r);
    }
    strata_geo_release(box);
}

/* Int point attributes: children of input points keep the value (they are
 * numbered first), new points take the minimum of their parents.
 * Int corner attributes are dropped with a warning. */
static void test_int_attrs(strata_context *ctx) {
    strata_geo *cube = test_cube(ctx);
    if (!cube) return;
    int32_t *id = strata_geo_add(ctx, cube, STRATA_POINT, "id", STRATA_INT, 1);
    int32_t *vi = strata_geo_add(ctx, cube, STRATA_VERTEX, "corner_id", STRATA_INT, 1);
    if (!id || !vi) { strata_geo_release(cube); return; }
    for (int i = 0; i < 8; i++) id[i] = 10 + i;
    warnings = 0;
    strata_context_set_warn(ctx, count_warn, NULL);
    strata_subdiv_opts o = {1, STRATA_SUBDIV_CATMARK, 0, 0};
    strata_geo *r = NULL;
    strata_subdiv_report rep;
    CHECK_OK(ctx, strata_subdivide(ctx, cube, &o, &r, &rep));
    strata_context_set_warn(ctx, NULL, NULL);
    CHECK(warnings == 1 && rep.dropped == 1);
    if (r) {
        CHECK(strata_geo_find(r, STRATA_VERTEX, "corner_id") == NULL);
        const strata_attr *a = strata_geo_find(r, STRATA_POINT, "id");
        CHECK(a != NULL);
        CHECK(r->npoints == 8 + 12 + 6);
        if (a) {
            const int32_t *v = a->data->data;
            int first = 1, range = 1, min_seen = 1;
            for (int i = 0; i < 8; i++) first &= v[i] == 10 + i;
            for (size_t i = 8; i < r->npoints; i++) range &= v[i] >= 10 && v[i] <= 16;
            /* point 0 (id 10) touches 3 edges and 3 faces: 6 new points carry 10 */
            int tens = 0;
            for (size_t i = 8; i < r->npoints; i++) tens += v[i] == 10;
            min_seen = tens == 6;
            CHECK(first && range && min_seen);
        }
        /* the points of the input keep their index: point 0 moved toward the centre only */
        const float *P = strata_geo_P(r);
        CHECK(P[0] > 0 && P[0] < 0.5f && P[0] == P[1] && P[1] == P[2]);
        CHECK_NEAR(rep.estimate.faces, 24, 0);
        CHECK_NEAR(rep.estimate.points, 26, 0);
        strata_geo_release(r);
    }
    strata_geo_release(cube);
}

/* ~35k triangles (a 130 x 135 grid) */
static strata_geo *big_grid(strata_context *ctx) {
    strata_grid_opts go = {{100, 100}, {130, 135}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &g));
    return g;
}

static void test_memory_cap(strata_context *ctx) {
    strata_geo *g = big_grid(ctx);
    if (!g) return;
    CHECK(g->nfaces == 35100);
    /* the estimate is exact for the counts */
    strata_subdiv_opts o = {2, STRATA_SUBDIV_LOOP, 0, 0};
    strata_subdiv_estimate est;
    CHECK_OK(ctx, strata_subdiv_estimate_size(ctx, g, &o, &est));
    strata_geo *r = NULL;
    CHECK_OK(ctx, strata_subdivide(ctx, g, &o, &r, NULL));
    if (r) {
        CHECK(est.faces == r->nfaces && est.points == r->npoints && est.corners == r->ncorners);
        CHECK(r->nfaces == 35100 * 16);
        strata_geo_release(r);
        r = NULL;
    }
    /* 6 levels would be 144M triangles: refused at once, with the estimate */
    uint64_t cap = strata_context_memory_cap(ctx);
    strata_context_set_memory_cap(ctx, strata_memory_in_use() + (256ull << 20)); /* the cap counts what is in use */
    o.levels = 6;
    double t0 = strata_now();
    strata_status s = strata_subdivide(ctx, g, &o, &r, NULL);
    double dt = strata_now() - t0;
    CHECK(s == STRATA_ERR_LIMIT && r == NULL);
    CHECK(strstr(strata_last_error(ctx), "estimated 1.438e+08 faces") != NULL);
    CHECK(strstr(strata_last_error(ctx), "memory cap") != NULL);
    CHECK(strstr(strata_last_error(ctx), "at most") != NULL);
    CHECK(dt < 0.5); /* nothing was refined */
    strata_context_set_memory_cap(ctx, cap);
    strata_geo_release(g);
}

static void test_determinism_and_errors(strata_context *ctx) {
    strata_sphere_opts so = {1.5f, {1, 2, 3}, 6};
    strata_geo *sph = NULL;
    CHECK_OK(ctx, strata_sphere(ctx, &so, &sph));
    if (!sph) return;
    strata_geo *a = subdiv(ctx, sph, STRATA_SUBDIV_CATMARK, 2), *b = subdiv(ctx, sph, STRATA_SUBDIV_CATMARK, 2);
    uint64_t ha, hb;
    CHECK(a && b && strata_geo_hash(ctx, a, &ha) == STRATA_OK && strata_geo_hash(ctx, b, &hb) == STRATA_OK && ha == hb);
    CHECK(a && strata_geo_hash(ctx, a, &ha) == STRATA_OK && strata_geo_hash(ctx, sph, &hb) == STRATA_OK && ha != hb);
    if (a) {
        CHECK(closed_manifold(ctx, a) && euler(ctx, a) == 2);
        /* N recomputed: radial */
        const strata_attr *N = strata_geo_find(a, STRATA_POINT, "N");
        const float *P = strata_geo_P(a);
        int radial = N != NULL;
        for (size_t i = 0; N && i < a->npoints; i++) {
            const float *n = (const float *)N->data->data + 3 * i;
            double d[3] = {P[3 * i] - 1.0, P[3 * i + 1] - 2.0, P[3 * i + 2] - 3.0};
            double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            radial &= (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / l > 0.99;
        }
        CHECK(radial);
    }
    strata_geo_release(a);
    strata_geo_release(b);
    /* the input is unchanged */
    CHECK(sph->nfaces == 6 * 36);

    strata_geo *r = NULL;
    strata_subdiv_opts bad = {7, STRATA_SUBDIV_CATMARK, 0, 0};
    CHECK(strata_subdivide(ctx, sph, &bad, &r, NULL) == STRATA_ERR_INVALID && !r);
    CHECK(strstr(strata_last_error(ctx), "levels must be 1 to 6, got 7") != NULL);
    bad.levels = -1;
    CHECK(strata_subdivide(ctx, sph, &bad, &r, NULL) == STRATA_ERR_INVALID);
    bad.levels = 0; /* default 1 */
    CHECK_OK(ctx, strata_subdivide(ctx, sph, &bad, &r, NULL));
    CHECK(r && r->nfaces == sph->nfaces * 4);
    strata_geo_release(r);
    r = NULL;
    bad.scheme = (strata_subdiv_scheme)9;
    CHECK(strata_subdivide(ctx, sph, &bad, &r, NULL) == STRATA_ERR_INVALID);
    strata_geo *pts = strata_geo_new(STRATA_POINTS, 3);
    CHECK(strata_subdivide(ctx, pts, NULL, &r, NULL) == STRATA_ERR_INVALID);
    strata_geo_release(pts);
    strata_geo *nan = strata_geo_clone(sph);
    strata_geo_P_write(nan)[4] = NAN;
    CHECK(strata_subdivide(ctx, nan, NULL, &r, NULL) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "NaN") != NULL);
    strata_geo_release(nan);
    strata_subdiv_scheme sc;
    CHECK(strata_subdiv_scheme_parse("loop", &sc) == 0 && sc == STRATA_SUBDIV_LOOP);
    CHECK(strata_subdiv_scheme_parse("catmark", &sc) == 0 && sc == STRATA_SUBDIV_CATMARK);
    CHECK(strata_subdiv_scheme_parse("bilinear", &sc) == 0 && sc == STRATA_SUBDIV_BILINEAR);
    CHECK(strata_subdiv_scheme_parse("sqrt3", &sc) != 0);
    strata_geo_release(sph);
}

/* Odd input: a point no face uses (kept, in place), an edge shared by three
 * faces (refined), a zero-length edge (refused by name); int point
 * attributes under Loop (no face points) stay within the input's values. */
static void test_odd_topology(strata_context *ctx) {
    const float P[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 5, 5, 5};
    const uint32_t tet[] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    strata_geo *g = NULL, *r = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 5, tet, 4, &g));
    if (!g) return;
    int32_t *id = strata_geo_add(ctx, g, STRATA_POINT, "id", STRATA_INT, 1);
    for (int i = 0; id && i < 5; i++) id[i] = 7 + i;
    strata_subdiv_opts o = {2, STRATA_SUBDIV_LOOP, 0, 0};
    CHECK_OK(ctx, strata_subdivide(ctx, g, &o, &r, NULL));
    if (r) {
        CHECK(r->nfaces == 64 && closed_manifold(ctx, r));
        const float *Q = strata_geo_P(r);
        CHECK(Q[12] == 5 && Q[13] == 5 && Q[14] == 5);
        const int32_t *v = strata_geo_find(r, STRATA_POINT, "id")->data->data;
        int in_range = 1;
        for (size_t i = 0; i < r->npoints; i++) in_range &= v[i] >= 7 && v[i] <= 11;
        CHECK(in_range && v[4] == 11);
        strata_geo_release(r);
        r = NULL;
    }
    strata_geo_release(g);
    const uint32_t fan[] = {0, 1, 2, 0, 1, 3, 0, 1, 4};
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 5, fan, 3, &g));
    o.scheme = STRATA_SUBDIV_CATMARK;
    CHECK_OK(ctx, strata_subdivide(ctx, g, &o, &r, NULL));
    CHECK(r && r->nfaces == 3 * 3 * 4);
    strata_geo_release(r);
    r = NULL;
    strata_geo_release(g);
    const uint32_t degenerate[] = {0, 1, 1, 0, 1, 3};
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 5, degenerate, 2, &g));
    CHECK(strata_subdivide(ctx, g, &o, &r, NULL) == STRATA_ERR_INVALID && !r);
    CHECK(strstr(strata_last_error(ctx), "face 0 uses point 1 twice in a row") != NULL);
    strata_geo_release(g);
}

static int stop_after_refine(void *user, const char *what, double f) {
    (void)user; (void)what;
    return f > 0.1;
}

static void test_interrupt(strata_context *ctx) {
    strata_geo *cube = test_cube(ctx);
    if (!cube) return;
    strata_context_set_progress(ctx, stop_after_refine, NULL);
    strata_geo *r = NULL;
    strata_subdiv_opts o = {3, STRATA_SUBDIV_CATMARK, 0, 0};
    CHECK(strata_subdivide(ctx, cube, &o, &r, NULL) == STRATA_ERR_INTERRUPTED && r == NULL);
    strata_context_set_progress(ctx, NULL, NULL);
    strata_geo_release(cube);
}

/* ---- stops: test_check_stop (testutil.c) asks for a stop from a second
 * thread 50 ms into a big operation ---- */

typedef struct subdiv_job {
    const strata_geo *g;
    strata_subdiv_opts o;
} subdiv_job;

static strata_status op_subdivide(strata_context *ctx, void *user) {
    subdiv_job *j = user;
    strata_geo *r = NULL;
    strata_status s = strata_subdivide(ctx, j->g, &j->o, &r, NULL);
    strata_geo_release(r);
    return s;
}

/* A stop lands within a second in the refinement and in the attribute
 * levels of a big subdivision (about 2.6M faces out). */
static void test_stop(strata_context *ctx) {
    const double c[3] = {0, 0, 0};
    strata_geo *sphere = test_uv_sphere(ctx, c, 10, 200, 400, 0.02);
    if (!sphere) return;
    subdiv_job j = {sphere, {2, STRATA_SUBDIV_LOOP, 0, 0}};
    test_check_stop(ctx, "subdivide", op_subdivide, &j);
    j.o.scheme = STRATA_SUBDIV_CATMARK;
    test_check_stop(ctx, "subdivide", op_subdivide, &j);
    strata_geo_release(sphere);
}

static int no_degenerate_faces(const strata_geo *g) {
    const float *P = strata_geo_P(g);
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    for (size_t f = 0; f < g->nfaces; f++) {
        double n[3] = {0, 0, 0};
        for (uint32_t k = fs[f]; k < fs[f + 1]; k++) {
            const float *p = P + 3 * cp[k], *q = P + 3 * cp[k + 1 < fs[f + 1] ? k + 1 : fs[f]];
            n[0] += ((double)p[1] - q[1]) * ((double)p[2] + q[2]);
            n[1] += ((double)p[2] - q[2]) * ((double)p[0] + q[0]);
            n[2] += ((double)p[0] - q[0]) * ((double)p[1] + q[1]);
        }
        if (sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) < 1e-9) return 0;
        for (uint32_t k = fs[f]; k < fs[f + 1]; k++)
            for (uint32_t j = fs[f]; j < k; j++)
                if (cp[j] == cp[k]) return 0;
    }
    return 1;
}

static int unit_normals(const strata_geo *g) {
    const strata_attr *N = strata_geo_find(g, STRATA_POINT, "N");
    if (!N || N->components != 3) return 0;
    for (size_t i = 0; i < g->npoints; i++) {
        const float *n = (const float *)N->data->data + 3 * i;
        if (fabs(sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]) - 1) > 1e-5) return 0;
    }
    const strata_attr *uv = strata_geo_find(g, STRATA_VERTEX, "uv");
    return uv && uv->components == 2 && uv->type == STRATA_FLOAT;
}

static void test_primitives(strata_context *ctx) {
    strata_box_opts bo = {{2, 3, 4}, {1, -1, 0.5f}, {2, 3, 4}};
    strata_geo *box = NULL;
    CHECK_OK(ctx, strata_box(ctx, &bo, &box));
    if (box) {
        CHECK(box->nfaces == 2 * (2 * 3 + 3 * 4 + 4 * 2) && all_size(box, 4));
        CHECK(closed_manifold(ctx, box) && euler(ctx, box) == 2);
        CHECK_NEAR(strata_geo_signed_volume(box), 24.0, 1e-4);
        CHECK(no_degenerate_faces(box) && unit_normals(box));
        float mn[3], mx[3];
        strata_geo_bounds(box, mn, mx);
        CHECK_NEAR(mn[0], 0, 1e-6); CHECK_NEAR(mx[1], 0.5, 1e-6); CHECK_NEAR(mn[2], -1.5, 1e-6);
    }
    strata_geo_release(box);
    box = NULL;
    strata_box_opts b1 = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}; /* defaults: unit cube, 1 division */
    CHECK_OK(ctx, strata_box(ctx, &b1, &box));
    if (box) {
        CHECK(box->nfaces == 6 && box->npoints == 8 && closed_manifold(ctx, box));
        CHECK_NEAR(strata_geo_signed_volume(box), 1.0, 1e-6);
    }
    strata_geo_release(box);

    int segs[3] = {1, 5, 8};
    for (int i = 0; i < 3; i++) {
        strata_sphere_opts so = {2, {0, 1, 0}, segs[i]};
        strata_geo *s = NULL;
        CHECK_OK(ctx, strata_sphere(ctx, &so, &s));
        if (!s) continue;
        CHECK(s->nfaces == (size_t)(6 * segs[i] * segs[i]) && all_size(s, 4));
        CHECK(closed_manifold(ctx, s) && euler(ctx, s) == 2);
        CHECK(strata_geo_signed_volume(s) > 0 && no_degenerate_faces(s) && unit_normals(s));
        if (segs[i] == 8) CHECK(fabs(strata_geo_signed_volume(s) / (4.0 / 3 * 3.14159265 * 8) - 1) < 0.03);
        strata_geo_release(s);
    }
    strata_torus_opts to = {3, 1, {0, 0, 0}, 48, 24};
    strata_geo *t = NULL;
    CHECK_OK(ctx, strata_torus(ctx, &to, &t));
    if (t) {
        CHECK(t->nfaces == 48 * 24 && all_size(t, 4));
        CHECK(closed_manifold(ctx, t) && euler(ctx, t) == 0);
        double want = 2 * 3.14159265 * 3.14159265 * 3 * 1;
        CHECK(strata_geo_signed_volume(t) > 0 && fabs(strata_geo_signed_volume(t) / want - 1) < 0.02);
        CHECK(no_degenerate_faces(t) && unit_normals(t));
        /* and it subdivides into a closed torus */
        strata_geo *r = subdiv(ctx, t, STRATA_SUBDIV_CATMARK, 1);
        CHECK(r && closed_manifold(ctx, r) && euler(ctx, r) == 0);
        strata_geo_release(r);
    }
    strata_geo_release(t);

    /* bad input, each naming the option */
    strata_geo *g = NULL;
    strata_box_opts bb = {{-1, 1, 1}, {0, 0, 0}, {1, 1, 1}};
    CHECK(strata_box(ctx, &bb, &g) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "size x"));
    bb.size[0] = 1; bb.size[2] = NAN;
    CHECK(strata_box(ctx, &bb, &g) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "size z"));
    bb.size[2] = 1; bb.divisions[1] = 70000;
    CHECK(strata_box(ctx, &bb, &g) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "divisions y"));
    bb.divisions[1] = -2;
    CHECK(strata_box(ctx, &bb, &g) == STRATA_ERR_INVALID);
    bb.divisions[1] = 1; bb.center[0] = INFINITY;
    CHECK(strata_box(ctx, &bb, &g) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "center"));
    strata_box_opts huge = {{1, 1, 1}, {0, 0, 0}, {60000, 60000, 60000}};
    CHECK(strata_box(ctx, &huge, &g) == STRATA_ERR_LIMIT && strstr(strata_last_error(ctx), "faces"));
    strata_sphere_opts sb = {-2, {0, 0, 0}, 4};
    CHECK(strata_sphere(ctx, &sb, &g) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "radius"));
    strata_torus_opts tb = {1, 1, {0, 0, 0}, 8, 8};
    CHECK(strata_torus(ctx, &tb, &g) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "less than the major"));
    tb.minor = 0.5f; tb.rings = 2;
    CHECK(strata_torus(ctx, &tb, &g) == STRATA_ERR_INVALID && strstr(strata_last_error(ctx), "rings"));
    CHECK(g == NULL);
}

static strata_status oom_subdiv(strata_context *ctx, void *user) {
    strata_subdiv_opts o = {1, STRATA_SUBDIV_CATMARK, 0, 0};
    strata_geo *r = NULL;
    strata_status s = strata_subdivide(ctx, (const strata_geo *)user, &o, &r, NULL);
    strata_geo_release(r);
    return s;
}

static strata_status oom_torus(strata_context *ctx, void *user) {
    (void)user;
    strata_torus_opts o = {2, 0.5f, {0, 0, 0}, 8, 6};
    strata_geo *r = NULL;
    strata_status s = strata_torus(ctx, &o, &r);
    strata_geo_release(r);
    return s;
}

static void test_oom(strata_context *ctx) {
    strata_box_opts bo = {{1, 1, 1}, {0, 0, 0}, {2, 2, 2}};
    strata_geo *box = NULL;
    CHECK_OK(ctx, strata_box(ctx, &bo, &box));
    if (!box) return;
    int32_t *src = strata_geo_add(ctx, box, STRATA_FACE, "source", STRATA_INT, 1);
    int32_t *id = strata_geo_add(ctx, box, STRATA_POINT, "id", STRATA_INT, 1);
    CHECK(src && id);
    strata_context_set_warn(ctx, count_warn, NULL);
    CHECK(test_survives_oom(ctx, 400, oom_subdiv, box));
    CHECK(test_survives_oom(ctx, 400, oom_torus, NULL));
    strata_context_set_warn(ctx, NULL, NULL);
    strata_geo_release(box);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_catmark_cube(ctx);
    test_loop_triangles(ctx);
    test_boundary(ctx);
    test_face_attrs(ctx);
    test_uv(ctx);
    test_int_attrs(ctx);
    test_memory_cap(ctx);
    test_determinism_and_errors(ctx);
    test_interrupt(ctx);
    test_stop(ctx);
    test_odd_topology(ctx);
    test_primitives(ctx);
    test_oom(ctx);
    strata_context_release(ctx);
    return test_finish();
}
