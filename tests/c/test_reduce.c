/* Reduction (runtime/geo/reduce.h): the budget is met, the Hausdorff
 * distance stays within a bound the surface's curvature gives, no face turns
 * over, the border and face groups stay put, a weight keeps more triangles
 * where it is high (and without one the density is even), the result is the
 * same for 1 and 2 threads, non-manifold input is refused with its points. */
#include "testutil.h"
#include "geo/reduce.h"
#include "geo/edit.h"
#include "ray/hausdorff.h"
#include <stdlib.h>
#include <string.h>

/* h(x, z) = A sin(k x) sin(k z) on a grid of n x n cells, side L. */
#define AMP 2.0
#define WAVE 0.2
static strata_geo *wavy(strata_context *ctx, int n, double L) {
    strata_grid_opts go = {{(float)L, (float)L}, {n, n}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &g));
    if (!g) return NULL;
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < g->npoints; i++)
        P[3 * i + 1] = (float)(AMP * sin(WAVE * P[3 * i]) * sin(WAVE * P[3 * i + 2]));
    strata_geo_remove(g, STRATA_POINT, "N");
    return g;
}

static double max_edge(const strata_geo *g) {
    const float *P = strata_geo_P(g);
    const uint32_t *cp = strata_geo_corners(g);
    double m = 0;
    for (size_t t = 0; t < g->nfaces; t++)
        for (int k = 0; k < 3; k++) {
            const float *a = P + 3 * (size_t)cp[3 * t + (size_t)k], *b = P + 3 * (size_t)cp[3 * t + (size_t)(k + 1) % 3];
            double d = sqrt(((double)a[0] - b[0]) * ((double)a[0] - b[0]) + ((double)a[1] - b[1]) * ((double)a[1] - b[1]) +
                            ((double)a[2] - b[2]) * ((double)a[2] - b[2]));
            if (d > m) m = d;
        }
    return m;
}

/* Faces of a height field turned over: a normal pointing down (its y
 * component below -0.1 of its length; a vertical sliver, y about 0, is not a
 * flip). */
static size_t faces_down(const strata_geo *g) {
    const float *P = strata_geo_P(g);
    const uint32_t *cp = strata_geo_corners(g);
    size_t n = 0;
    for (size_t t = 0; t < g->nfaces; t++) {
        const float *a = P + 3 * (size_t)cp[3 * t], *b = P + 3 * (size_t)cp[3 * t + 1], *c = P + 3 * (size_t)cp[3 * t + 2];
        double ux = (double)b[0] - a[0], uz = (double)b[2] - a[2], vx = (double)c[0] - a[0], vz = (double)c[2] - a[2];
        double uy = (double)b[1] - a[1], vy = (double)c[1] - a[1];
        double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
        n += ny < -0.1 * sqrt(nx * nx + ny * ny + nz * nz);
    }
    return n;
}

static void test_budget_and_error(strata_context *ctx) {
    strata_geo *g = wavy(ctx, 100, 60.0), *lo = NULL;
    if (!g) return;
    strata_reduce_opts o = {0};
    o.ratio = 0.1;
    o.keep_boundary = 1;
    strata_reduce_report r;
    CHECK_OK(ctx, strata_mesh_reduce(ctx, g, &o, &lo, &r));
    if (!lo) { strata_geo_release(g); return; }
    const double target = 0.1 * (double)g->nfaces;
    CHECK(fabs((double)lo->nfaces - target) <= 0.01 * target);
    CHECK(r.faces_before == g->nfaces && r.faces_after == lo->nfaces && r.passes > 0);
    CHECK(faces_down(lo) == 0);
    strata_edge_report e;
    CHECK_OK(ctx, strata_geo_edge_report(ctx, lo, &e));
    CHECK(e.nonmanifold_edges == 0 && e.misoriented_edges == 0);
    /* The bound: every output point is an input point, so each output
     * triangle interpolates h linearly between three points of the surface.
     * Linear interpolation of h over a triangle of diameter D misses h by at
     * most (1/2) |Hessian| D^2 (Taylor's theorem from the nearest corner),
     * and |Hessian| <= |h_xx| + |h_xz| <= 2 A k^2 here; a vertical miss bounds
     * the distance both ways. So Hausdorff <= A k^2 D^2. */
    strata_hausdorff_report h;
    CHECK_OK(ctx, strata_mesh_hausdorff(ctx, g, lo, 20000, &h));
    double D = max_edge(lo), bound = AMP * WAVE * WAVE * D * D;
    CHECK(h.hausdorff <= bound);
    CHECK(h.hausdorff < 0.1 * AMP); /* and the bound is not vacuous here */
    if (!(h.hausdorff <= bound) || !(h.hausdorff < 0.1 * AMP))
        fprintf(stderr, "hausdorff %g, bound %g (D = %g)\n", h.hausdorff, bound, D);
    /* the border stays: every input border point is in the output, unmoved */
    const float *P0 = strata_geo_P(g), *P1 = strata_geo_P(lo);
    size_t border = 0, kept = 0;
    for (size_t i = 0; i < g->npoints; i++) {
        const float *p = P0 + 3 * i;
        if (fabs(fabs(p[0]) - 30.0) > 1e-4 && fabs(fabs(p[2]) - 30.0) > 1e-4) continue;
        border++;
        for (size_t j = 0; j < lo->npoints; j++)
            if (memcmp(P1 + 3 * j, p, 3 * sizeof *p) == 0) { kept++; break; }
    }
    CHECK(border == 400 && kept == border);
    /* determinism: 1 and 2 threads give the same bits */
    strata_geo *one = NULL;
    strata_context_set_threads(ctx, 1);
    CHECK_OK(ctx, strata_mesh_reduce(ctx, g, &o, &one, NULL));
    strata_context_set_threads(ctx, 2);
    uint64_t ha = 0, hb = 1;
    CHECK(one && strata_geo_hash(ctx, one, &ha) == STRATA_OK && strata_geo_hash(ctx, lo, &hb) == STRATA_OK && ha == hb);
    strata_context_set_threads(ctx, 0);
    strata_geo_release(one);
    /* max_error stops early and says so */
    strata_geo *capped = NULL;
    strata_reduce_opts oc = o;
    oc.max_error = 1e-4;
    CHECK_OK(ctx, strata_mesh_reduce(ctx, g, &oc, &capped, &r));
    CHECK(capped && capped->nfaces > lo->nfaces && r.stopped_by_error && r.max_error <= 1e-4);
    strata_geo_release(capped);
    strata_geo_release(lo);
    strata_geo_release(g);
}

/* A weight of 10 on the half x < 0 of a flat grid keeps more triangles there;
 * with no weight the two halves keep about as many (the edge-length term
 * makes flat ground reduce evenly). */
static void test_weight(strata_context *ctx) {
    strata_grid_opts go = {{40, 40}, {80, 80}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &g));
    if (!g) return;
    float *w = malloc(g->npoints * sizeof *w);
    const float *P = strata_geo_P(g);
    for (size_t i = 0; i < g->npoints; i++) w[i] = P[3 * i] < 0 ? 10.0f : 1.0f;
    for (int weighted = 0; weighted < 2; weighted++) {
        strata_reduce_opts o = {0};
        o.ratio = 0.1;
        o.keep_boundary = 1;
        o.regularize = 0.01;
        o.weight = weighted ? w : NULL;
        strata_geo *lo = NULL;
        CHECK_OK(ctx, strata_mesh_reduce(ctx, g, &o, &lo, NULL));
        if (!lo) continue;
        const float *Q = strata_geo_P(lo);
        const uint32_t *cp = strata_geo_corners(lo);
        size_t left = 0, right = 0;
        for (size_t t = 0; t < lo->nfaces; t++) {
            double cx = ((double)Q[3 * cp[3 * t]] + Q[3 * cp[3 * t + 1]] + Q[3 * cp[3 * t + 2]]) / 3;
            if (cx < 0) left++; else right++;
        }
        if (weighted) CHECK(left > 2 * right);
        else CHECK(left < 1.15 * right && right < 1.15 * left);
        if (weighted ? !(left > 2 * right) : !(left < 1.15 * right && right < 1.15 * left))
            fprintf(stderr, "weighted %d: %zu faces left, %zu right\n", weighted, left, right);
        strata_geo_release(lo);
    }
    /* a negative weight is refused */
    w[3] = -1;
    strata_reduce_opts o = {0};
    o.ratio = 0.5;
    o.weight = w;
    strata_geo *lo = NULL;
    CHECK(strata_mesh_reduce(ctx, g, &o, &lo, NULL) == STRATA_ERR_INVALID && !lo &&
          strstr(strata_last_error(ctx), "weight of point 4") != NULL);
    free(w);
    strata_geo_release(g);
}

/* Two face groups (x < 0 and x >= 0): with keep_groups no face straddles the
 * border line x = 0, and the groups keep their faces' sides. */
static void test_groups(strata_context *ctx) {
    strata_geo *g = wavy(ctx, 60, 40.0), *lo = NULL;
    if (!g) return;
    int32_t *grp = strata_geo_add(ctx, g, STRATA_FACE, "group:west", STRATA_INT, 1);
    const float *P = strata_geo_P(g);
    const uint32_t *cp = strata_geo_corners(g);
    for (size_t t = 0; t < g->nfaces; t++) {
        double cx = ((double)P[3 * cp[3 * t]] + P[3 * cp[3 * t + 1]] + P[3 * cp[3 * t + 2]]) / 3;
        grp[t] = cx < 0;
    }
    strata_reduce_opts o = {0};
    o.ratio = 0.1;
    o.keep_boundary = 1;
    o.keep_groups = 1;
    CHECK_OK(ctx, strata_mesh_reduce(ctx, g, &o, &lo, NULL));
    if (lo) {
        const strata_attr *a = strata_geo_find(lo, STRATA_FACE, "group:west");
        CHECK(a != NULL);
        const int32_t *wg = a ? a->data->data : NULL;
        const float *Q = strata_geo_P(lo);
        const uint32_t *lc = strata_geo_corners(lo);
        size_t wrong = 0;
        for (size_t t = 0; wg && t < lo->nfaces; t++)
            for (int k = 0; k < 3; k++) {
                float x = Q[3 * (size_t)lc[3 * t + (size_t)k]];
                if (wg[t] ? x > 1e-5f : x < -1e-5f) wrong++;
            }
        CHECK(wrong == 0);
        CHECK(fabs((double)lo->nfaces - 0.1 * (double)g->nfaces) <= 0.01 * 0.1 * (double)g->nfaces);
    }
    strata_geo_release(lo);
    strata_geo_release(g);
}

/* An edge shared by three faces is refused, naming its points. */
static void test_nonmanifold(strata_context *ctx) {
    const float P[] = {0, 0, 0, 1, 0, 0, 0.5f, 1, 0, 0.5f, -1, 0, 0.5f, 0, 1};
    const uint32_t tris[] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    strata_geo *g = NULL, *lo = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 5, tris, 3, &g));
    if (!g) return;
    strata_reduce_opts o = {0};
    o.ratio = 0.5;
    CHECK(strata_mesh_reduce(ctx, g, &o, &lo, NULL) == STRATA_ERR_INVALID && !lo);
    CHECK(strstr(strata_last_error(ctx), "non-manifold") != NULL && strstr(strata_last_error(ctx), "(0, 0, 0)") != NULL);
    strata_geo_release(g);
}

typedef struct oom_job { strata_geo *g; } oom_job;
static strata_status oom_reduce(strata_context *ctx, void *user) {
    oom_job *j = user;
    strata_reduce_opts o = {0};
    o.ratio = 0.3;
    o.keep_boundary = 1;
    strata_geo *out = NULL;
    strata_status s = strata_mesh_reduce(ctx, j->g, &o, &out, NULL);
    strata_geo_release(out);
    return s;
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_budget_and_error(ctx);
    test_weight(ctx);
    test_groups(ctx);
    test_nonmanifold(ctx);
    oom_job j = {wavy(ctx, 8, 10.0)};
    if (j.g) CHECK(test_survives_oom(ctx, 400, oom_reduce, &j));
    strata_geo_release(j.g);
    strata_context_release(ctx);
    return test_finish();
}
