/* Tiles (runtime/geo/tiles.h): a displaced grid, the same grid as a triangle
 * soup, and a closed cube of quads cut into tiles: the areas add up (per
 * source face too), every piece lies in its cell, border points have
 * bit-identical twins in the neighbouring tile, linear attributes stay
 * linear, the soup gives the same triangles as the indexed mesh, no
 * slivers; points land in exactly one cell; bad options are refused; out of
 * memory is an error; the same input gives the same tiles. */
#include "testutil.h"
#include "geo/tiles.h"
#include <stdlib.h>
#include <string.h>

static double tri_area(const float *P, uint32_t a, uint32_t b, uint32_t c) {
    double u[3], v[3];
    for (int k = 0; k < 3; k++) { u[k] = (double)P[3 * b + k] - P[3 * a + k]; v[k] = (double)P[3 * c + k] - P[3 * a + k]; }
    double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
    return 0.5 * sqrt(x * x + y * y + z * z);
}

static double mesh_area(const strata_geo *g) {
    const float *P = strata_geo_P(g);
    const uint32_t *cp = strata_geo_corners(g);
    double s = 0;
    for (size_t f = 0; f < g->nfaces; f++) s += tri_area(P, cp[3 * f], cp[3 * f + 1], cp[3 * f + 2]);
    return s;
}

/* A 20 m grid of 16 x 16 cells with a smooth height, point float "h" = x + 2y + 3z,
 * point int "id", vertex float "vx" = x of the corner's point, face int "fid". */
static strata_geo *height_field(strata_context *ctx) {
    strata_grid_opts go = {{20, 20}, {16, 16}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &g));
    if (!g) return NULL;
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < g->npoints; i++) P[3 * i + 1] = (float)(2 * sin(P[3 * i] * 0.3) + cos(P[3 * i + 2] * 0.25));
    float *h = strata_geo_add(ctx, g, STRATA_POINT, "h", STRATA_FLOAT, 1);
    int32_t *id = strata_geo_add(ctx, g, STRATA_POINT, "id", STRATA_INT, 1);
    float *vx = strata_geo_add(ctx, g, STRATA_VERTEX, "vx", STRATA_FLOAT, 1);
    int32_t *fid = strata_geo_add(ctx, g, STRATA_FACE, "fid", STRATA_INT, 1);
    if (!h || !id || !vx || !fid) { strata_geo_release(g); return NULL; }
    P = strata_geo_P_write(g);
    for (size_t i = 0; i < g->npoints; i++) { h[i] = P[3 * i] + 2 * P[3 * i + 1] + 3 * P[3 * i + 2]; id[i] = (int32_t)i; }
    const uint32_t *cp = strata_geo_corners(g);
    for (size_t c = 0; c < g->ncorners; c++) vx[c] = P[3 * cp[c]];
    for (size_t f = 0; f < g->nfaces; f++) fid[f] = (int32_t)f;
    return g;
}

/* The same triangles, each with its own three points (attributes copied). */
static strata_geo *soup_of(strata_context *ctx, const strata_geo *g) {
    const float *P = strata_geo_P(g);
    const uint32_t *cp = strata_geo_corners(g);
    size_t nc = g->ncorners;
    float *sp = malloc(nc * 3 * sizeof *sp);
    uint32_t *idx = malloc(nc * sizeof *idx);
    for (size_t c = 0; c < nc; c++) { memcpy(sp + 3 * c, P + 3 * cp[c], 12); idx[c] = (uint32_t)c; }
    strata_geo *s = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, sp, nc, idx, g->nfaces, &s));
    free(sp);
    free(idx);
    if (!s) return NULL;
    const strata_attr *fa = strata_geo_find(g, STRATA_FACE, "fid");
    int32_t *fid = strata_geo_add(ctx, s, STRATA_FACE, "fid", STRATA_INT, 1);
    if (fid && fa) memcpy(fid, fa->data->data, g->nfaces * 4);
    return s;
}

static const strata_tile *find_tile(const strata_tile *t, size_t n, int64_t ix, int64_t iz) {
    for (size_t i = 0; i < n; i++) if (t[i].ix == ix && t[i].iz == iz) return &t[i];
    return NULL;
}

static int has_twin(const strata_geo *g, const float *p) {
    const float *P = strata_geo_P(g);
    for (size_t i = 0; i < g->npoints; i++) if (memcmp(P + 3 * i, p, 12) == 0) return 1;
    return 0;
}

/* Border twins: every point of a tile on a line shared with an existing
 * neighbour has the same bits there; returns the number of points checked. */
static size_t check_twins(const strata_tile *t, size_t n, size_t *missing) {
    size_t checked = 0;
    *missing = 0;
    for (size_t i = 0; i < n; i++) {
        const float *P = strata_geo_P(t[i].geo);
        for (size_t p = 0; p < t[i].geo->npoints; p++) {
            const float *q = P + 3 * p;
            const strata_tile *nb[4] = {q[0] == (float)t[i].max[0] ? find_tile(t, n, t[i].ix + 1, t[i].iz) : NULL,
                                        q[0] == (float)t[i].min[0] ? find_tile(t, n, t[i].ix - 1, t[i].iz) : NULL,
                                        q[2] == (float)t[i].max[1] ? find_tile(t, n, t[i].ix, t[i].iz + 1) : NULL,
                                        q[2] == (float)t[i].min[1] ? find_tile(t, n, t[i].ix, t[i].iz - 1) : NULL};
            for (int k = 0; k < 4; k++) {
                if (!nb[k]) continue;
                checked++;
                if (!has_twin(nb[k]->geo, q)) (*missing)++;
            }
        }
    }
    return checked;
}

static void test_height_field(strata_context *ctx) {
    strata_geo *g = height_field(ctx);
    if (!g) return;
    strata_tiles_opts o = {3.1, {0.37, -0.21}, 1e-4};
    strata_tile *t = NULL;
    size_t n = 0;
    strata_tiles_report rep;
    CHECK_OK(ctx, strata_mesh_tiles(ctx, g, &o, &t, &n, &rep));
    CHECK(n == 64); /* [-10, 10] over 3.1 m cells from 0.37 (x) and -0.21 (z): 8 columns, 8 rows */
    CHECK(rep.split_faces > 0 && rep.new_points > 0);
    double total = 0, smallest = INFINITY;
    double *per_face = calloc(g->nfaces, sizeof *per_face);
    size_t outside = 0, bad_h = 0, bad_vx = 0, bad_id = 0;
    for (size_t i = 0; i < n; i++) {
        const strata_geo *x = t[i].geo;
        CHECK(i == 0 || t[i - 1].iz < t[i].iz || (t[i - 1].iz == t[i].iz && t[i - 1].ix < t[i].ix));
        CHECK(t[i].max[0] > t[i].min[0] && fabs(t[i].min[0] - (0.37 + 3.1 * (double)t[i].ix)) < 1e-6);
        const float *P = strata_geo_P(x);
        const uint32_t *cp = strata_geo_corners(x);
        const float *h = strata_geo_find(x, STRATA_POINT, "h")->data->data;
        const int32_t *id = strata_geo_find(x, STRATA_POINT, "id")->data->data;
        const float *vx = strata_geo_find(x, STRATA_VERTEX, "vx")->data->data;
        const int32_t *fid = strata_geo_find(x, STRATA_FACE, "fid")->data->data;
        for (size_t p = 0; p < x->npoints; p++) {
            const float *q = P + 3 * p;
            if (q[0] < (float)t[i].min[0] || q[0] > (float)t[i].max[0] || q[2] < (float)t[i].min[1] || q[2] > (float)t[i].max[1]) outside++;
            if (fabs(h[p] - (q[0] + 2.0 * q[1] + 3.0 * q[2])) > 1e-4) bad_h++;
            if (id[p] < 0 || id[p] >= (int32_t)g->npoints) bad_id++;
        }
        for (size_t f = 0; f < x->nfaces; f++) {
            double a = tri_area(P, cp[3 * f], cp[3 * f + 1], cp[3 * f + 2]);
            total += a;
            if (a < smallest) smallest = a;
            per_face[fid[f]] += a;
            for (int j = 0; j < 3; j++) if (fabs(vx[3 * f + j] - P[3 * cp[3 * f + j]]) > 1e-4) bad_vx++;
        }
    }
    CHECK_NEAR(total, mesh_area(g), 1e-6 * mesh_area(g));
    CHECK(outside == 0 && bad_h == 0 && bad_vx == 0 && bad_id == 0);
    CHECK(smallest > 1e-9);
    const float *P = strata_geo_P(g);
    const uint32_t *cp = strata_geo_corners(g);
    size_t bad_face = 0;
    for (size_t f = 0; f < g->nfaces; f++) {
        double a = tri_area(P, cp[3 * f], cp[3 * f + 1], cp[3 * f + 2]);
        if (fabs(per_face[f] - a) > 1e-5 * a) bad_face++;
    }
    CHECK(bad_face == 0);
    free(per_face);
    size_t missing = 0, checked = check_twins(t, n, &missing);
    CHECK(checked > 100 && missing == 0);

    /* the same input again: the same bytes */
    strata_tile *t2 = NULL;
    size_t n2 = 0;
    CHECK_OK(ctx, strata_mesh_tiles(ctx, g, &o, &t2, &n2, NULL));
    int same = n2 == n;
    for (size_t i = 0; same && i < n; i++) {
        uint64_t a = 0, b = 0;
        strata_geo_hash(ctx, t[i].geo, &a);
        strata_geo_hash(ctx, t2[i].geo, &b);
        same = a == b && t[i].ix == t2[i].ix && t[i].iz == t2[i].iz;
    }
    CHECK(same);
    strata_tiles_free(t2, n2);

    /* a soup shares positions, not point numbers: the same triangles, tile by tile */
    strata_geo *s = soup_of(ctx, g);
    strata_tile *ts = NULL;
    size_t ns = 0;
    if (s) CHECK_OK(ctx, strata_mesh_tiles(ctx, s, &o, &ts, &ns, NULL));
    same = ns == n;
    for (size_t i = 0; same && i < n; i++) {
        const strata_geo *a = t[i].geo, *b = ts[i].geo;
        same = a->nfaces == b->nfaces;
        const float *pa = strata_geo_P(a), *pb = strata_geo_P(b);
        const uint32_t *ca = strata_geo_corners(a), *cb = strata_geo_corners(b);
        for (size_t c = 0; same && c < a->ncorners; c++) same = memcmp(pa + 3 * ca[c], pb + 3 * cb[c], 12) == 0;
    }
    CHECK(same);
    checked = check_twins(ts, ns, &missing);
    CHECK(checked > 100 && missing == 0);
    strata_tiles_free(ts, ns);
    strata_geo_release(s);

    /* lines through grid points (origin -10, size 2.5: every 2nd grid line):
     * the points sit on the lines, nothing to snap or split on them */
    strata_tiles_opts on = {2.5, {-10, -10}, 1e-4};
    CHECK_OK(ctx, strata_mesh_tiles(ctx, g, &on, &t2, &n2, &rep));
    CHECK(n2 == 64 && rep.snapped_points == 0 && rep.split_faces == 0);
    total = 0;
    for (size_t i = 0; i < n2; i++) { total += mesh_area(t2[i].geo); CHECK(t2[i].geo->nfaces == 2 * 2 * 2); }
    CHECK_NEAR(total, mesh_area(g), 1e-6 * mesh_area(g));
    strata_tiles_free(t2, n2);

    /* a line 1e-5 m from a grid column: those points move onto it, no sliver */
    strata_tiles_opts near = {2.5, {-10 + 1e-5, -10}, 1e-4};
    CHECK_OK(ctx, strata_mesh_tiles(ctx, g, &near, &t2, &n2, &rep));
    CHECK(rep.snapped_points > 0 && rep.split_faces == 0);
    strata_tiles_free(t2, n2);

    strata_tiles_free(t, n);
    strata_geo_release(g);
}

/* A closed cube of quads, cut into 0.3 m tiles: triangulated first, walls on a
 * line go to one side, the area is kept, and every border point has a twin. */
static void test_cube_quads(strata_context *ctx) {
    strata_geo *cube = test_cube(ctx);
    if (!cube) return;
    strata_tiles_opts o = {0.3, {0, 0}, 1e-4}; /* x = 0 and z = 0 are lines: two walls lie on them */
    strata_tile *t = NULL;
    size_t n = 0;
    CHECK_OK(ctx, strata_mesh_tiles(ctx, cube, &o, &t, &n, NULL));
    CHECK(n == 16);
    double total = 0;
    for (size_t i = 0; i < n; i++) {
        total += mesh_area(t[i].geo);
        CHECK(t[i].ix >= 0 && t[i].ix <= 3 && t[i].iz >= 0 && t[i].iz <= 3);
    }
    CHECK_NEAR(total, 6.0, 1e-6);
    size_t missing = 0;
    check_twins(t, n, &missing);
    CHECK(missing == 0);
    strata_tiles_free(t, n);
    strata_geo_release(cube);
}

static void test_points(strata_context *ctx) {
    const size_t n = 2000;
    strata_geo *p = strata_geo_new(STRATA_POINTS, n);
    float *P = strata_geo_P_write(p);
    int32_t *id = strata_geo_add(ctx, p, STRATA_POINT, "id", STRATA_INT, 1);
    int32_t *tab = strata_geo_add(ctx, p, STRATA_DETAIL, "asset:Pine", STRATA_INT, 1);
    for (size_t i = 0; i < n; i++) {
        P[3 * i] = (float)(strata_rng_double(1, 1, i) * 40 - 20);
        P[3 * i + 1] = 0;
        P[3 * i + 2] = (float)(strata_rng_double(1, 2, i) * 40 - 20);
        id[i] = (int32_t)i;
    }
    P[0] = 5; P[2] = 5; /* exactly on a corner of the cells: the + side */
    *tab = 0;
    strata_tiles_opts o = {5, {0, 0}, 0};
    strata_tile *t = NULL;
    size_t nt = 0;
    CHECK_OK(ctx, strata_points_tiles(ctx, p, &o, &t, &nt));
    CHECK(nt == 64);
    size_t total = 0, outside = 0;
    unsigned char *seen = calloc(n, 1);
    int dup = 0, tables = 1;
    for (size_t i = 0; i < nt; i++) {
        const strata_geo *x = t[i].geo;
        CHECK(x->kind == STRATA_POINTS);
        total += x->npoints;
        const float *q = strata_geo_P(x);
        const int32_t *xi = strata_geo_find(x, STRATA_POINT, "id")->data->data;
        tables &= strata_geo_find(x, STRATA_DETAIL, "asset:Pine") != NULL;
        for (size_t k = 0; k < x->npoints; k++) {
            if (!(q[3 * k] >= t[i].min[0] && q[3 * k] < t[i].max[0] && q[3 * k + 2] >= t[i].min[1] && q[3 * k + 2] < t[i].max[1])) outside++;
            if (seen[xi[k]]) dup = 1;
            seen[xi[k]] = 1;
            if (xi[k] == 0) CHECK(t[i].ix == 1 && t[i].iz == 1);
            if (k > 0) CHECK(xi[k] > xi[k - 1]); /* order kept */
        }
    }
    CHECK(total == n && outside == 0 && !dup && tables);
    free(seen);
    strata_tiles_free(t, nt);
    strata_geo_release(p);
}

static void test_errors(strata_context *ctx) {
    strata_geo *g = height_field(ctx);
    if (!g) return;
    strata_tile *t = NULL;
    size_t n = 0;
    strata_tiles_opts snap = {1, {0, 0}, 0.3};
    CHECK(strata_mesh_tiles(ctx, g, &snap, &t, &n, NULL) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "snap") != NULL);
    strata_tiles_opts tiny = {1e-6, {0, 0}, 0};
    CHECK(strata_mesh_tiles(ctx, g, &tiny, &t, &n, NULL) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "too small") != NULL);
    strata_tiles_opts zero = {0, {0, 0}, 0};
    CHECK(strata_mesh_tiles(ctx, g, &zero, &t, &n, NULL) == STRATA_ERR_INVALID);
    float *P = strata_geo_P_write(g);
    P[4] = NAN;
    strata_tiles_opts ok = {2, {0, 0}, 0};
    CHECK(strata_mesh_tiles(ctx, g, &ok, &t, &n, NULL) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "point 2 is not finite") != NULL);
    CHECK(t == NULL && n == 0);
    strata_geo_release(g);
}

typedef struct oom_case { const strata_geo *g; } oom_case;
static strata_status oom_op(strata_context *ctx, void *user) {
    oom_case *c = user;
    strata_tiles_opts o = {3.1, {0.37, -0.21}, 1e-4};
    strata_tile *t = NULL;
    size_t n = 0;
    strata_status s = strata_mesh_tiles(ctx, c->g, &o, &t, &n, NULL);
    strata_tiles_free(t, n);
    return s;
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_height_field(ctx);
    test_cube_quads(ctx);
    test_points(ctx);
    test_errors(ctx);
    strata_geo *g = height_field(ctx);
    oom_case c = {g};
    CHECK(test_survives_oom(ctx, 5000, oom_op, &c));
    strata_geo_release(g);
    strata_context_release(ctx);
    return test_finish();
}
