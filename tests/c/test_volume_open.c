/* Open meshes to volumes: generalised winding numbers (runtime/geo/winding.c)
 * and volume.from_mesh{fill = winding | shell} (runtime/bridge/vdb.cpp). */
#include "testutil.h"
#include "bridge/vdb.h"
#include "geo/geo.h"
#include "geo/winding.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A box lo..hi with n x n quads per side (so the winding hierarchy has
 * several levels), outward; skip_top leaves out the +y side's quads. */
static strata_geo *box_mesh(strata_context *ctx, const double lo[3], const double hi[3], int n, int skip_top) {
    size_t np = 6 * (size_t)(n + 1) * (n + 1), nf = 6 * (size_t)n * n;
    strata_geo *g = strata_geo_new(STRATA_MESH, np);
    float *P = strata_geo_P_write(g);
    uint32_t *fs = malloc((nf + 1) * sizeof *fs), *cs = malloc(4 * nf * sizeof *cs);
    size_t p = 0, f = 0;
    for (int axis = 0; axis < 3; axis++)
        for (int side = 0; side < 2; side++) {
            int u = (axis + 1) % 3, v = (axis + 2) % 3;
            uint32_t base = (uint32_t)p;
            for (int j = 0; j <= n; j++)
                for (int i = 0; i <= n; i++) {
                    double q[3];
                    q[axis] = side ? hi[axis] : lo[axis];
                    q[u] = lo[u] + (hi[u] - lo[u]) * i / n;
                    q[v] = lo[v] + (hi[v] - lo[v]) * j / n;
                    for (int k = 0; k < 3; k++) P[3 * p + k] = (float)q[k];
                    p++;
                }
            if (skip_top && axis == 1 && side == 1) continue;
            for (int j = 0; j < n; j++)
                for (int i = 0; i < n; i++) {
                    uint32_t a = base + (uint32_t)(j * (n + 1) + i), b = a + 1, c = a + (uint32_t)(n + 1) + 1,
                             d = a + (uint32_t)(n + 1);
                    /* u x v = +axis: counter-clockwise from outside on the high side */
                    fs[f] = (uint32_t)(4 * f);
                    if (side) { cs[4 * f] = a; cs[4 * f + 1] = b; cs[4 * f + 2] = c; cs[4 * f + 3] = d; }
                    else { cs[4 * f] = a; cs[4 * f + 1] = d; cs[4 * f + 2] = c; cs[4 * f + 3] = b; }
                    f++;
                }
        }
    fs[f] = (uint32_t)(4 * f);
    strata_status s = strata_geo_set_faces(ctx, g, f, fs, cs, 4 * f);
    free(fs);
    free(cs);
    if (s != STRATA_OK) { strata_geo_release(g); return NULL; }
    return g;
}

static strata_winding *winding_of(strata_context *ctx, const strata_geo *g) {
    strata_geo *t = NULL;
    CHECK_OK(ctx, strata_geo_triangulate(ctx, g, &t));
    strata_winding *w = NULL;
    if (t) CHECK_OK(ctx, strata_winding_build(ctx, strata_geo_P(t), t->npoints, strata_geo_corners(t), t->nfaces, &w));
    strata_geo_release(t);
    return w;
}

static void test_winding_numbers(strata_context *ctx) {
    const double lo[3] = {0, 0, 0}, hi[3] = {2, 1, 3};
    strata_geo *closed = box_mesh(ctx, lo, hi, 8, 0);
    strata_winding *w = winding_of(ctx, closed);
    CHECK(w != NULL);
    if (!w) { strata_geo_release(closed); return; }
    /* closed and outward: 1 inside, 0 outside, near and far */
    const double inside[][3] = {{1, 0.5, 1.5}, {0.05, 0.05, 0.05}, {1.95, 0.9, 2.9}, {0.3, 0.5, 2.0}};
    const double outside[][3] = {{-0.05, 0.5, 1.5}, {1, 1.02, 1.5}, {10, 10, 10}, {1, 0.5, -40}};
    for (int i = 0; i < 4; i++) {
        /* order-2 far field at beta = 2: within about 1% (Barill et al. 2018) */
        CHECK_NEAR(strata_winding_at(w, inside[i]), 1.0, 0.015);
        CHECK_NEAR(strata_winding_exact(w, inside[i]), 1.0, 1e-9);
        CHECK_NEAR(strata_winding_at(w, outside[i]), 0.0, 0.015);
        CHECK_NEAR(strata_winding_exact(w, outside[i]), 0.0, 1e-9);
    }
    /* the fast value tracks the exact one everywhere on a line through the box */
    double worst = 0;
    for (int i = 0; i <= 400; i++) {
        double q[3] = {-1 + 4.0 * i / 400, 0.37, 1.1};
        double e = fabs(strata_winding_at(w, q) - strata_winding_exact(w, q));
        if (e > worst) worst = e;
    }
    CHECK(worst < 0.02);
    strata_winding_free(w);
    strata_geo_release(closed);

    /* without its top, the centre of a unit cube sees 5 of 6 equal faces */
    const double clo[3] = {0, 0, 0}, chi[3] = {1, 1, 1};
    strata_geo *open = box_mesh(ctx, clo, chi, 4, 1);
    w = winding_of(ctx, open);
    if (w) {
        const double c[3] = {0.5, 0.5, 0.5};
        CHECK_NEAR(strata_winding_exact(w, c), 5.0 / 6.0, 1e-9);
        CHECK_NEAR(strata_winding_at(w, c), 5.0 / 6.0, 1e-2);
    }
    strata_winding_free(w);
    strata_geo_release(open);

    /* bad input */
    float P[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint32_t bad[3] = {0, 1, 7};
    CHECK(strata_winding_build(ctx, P, 3, bad, 1, &w) == STRATA_ERR_INVALID && w == NULL);
    CHECK(strata_winding_build(ctx, P, 3, bad, 0, &w) == STRATA_ERR_INVALID);
}

static strata_geo *mesh_of(strata_context *ctx, const strata_volume *v) {
    strata_to_mesh_opts o = {0, 0, 1};
    strata_geo *m = NULL;
    CHECK(v != NULL);
    if (v) CHECK_OK(ctx, strata_volume_to_mesh(ctx, v, &o, &m));
    return m;
}

static int is_closed(strata_context *ctx, const strata_geo *m) {
    strata_edge_report r;
    if (!m || strata_geo_edge_report(ctx, m, &r) != STRATA_OK) return 0;
    return r.open_edges == 0 && r.nonmanifold_edges == 0;
}

static void test_fill_winding(strata_context *ctx) {
    /* a 4 x 2 x 3 m box with its top left out: closed refuses it and says
     * which fills would do; winding closes the gap where the top was */
    const double lo[3] = {0, 0, 0}, hi[3] = {4, 2, 3};
    strata_geo *open = box_mesh(ctx, lo, hi, 6, 1);
    strata_volume_opts o = {0.1, 0, 0, STRATA_FILL_CLOSED, 0};
    strata_volume *v = NULL;
    CHECK(strata_volume_from_mesh(ctx, open, &o, &v) == STRATA_ERR_INVALID && v == NULL);
    CHECK(strata_last_error(ctx) && strstr(strata_last_error(ctx), "open edges") &&
          strstr(strata_last_error(ctx), "winding") && strstr(strata_last_error(ctx), "shell"));
    o.fill = STRATA_FILL_WINDING;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, open, &o, &v));
    strata_geo *m = mesh_of(ctx, v);
    CHECK(is_closed(ctx, m));
    if (m) {
        double vol = strata_geo_signed_volume(m);
        CHECK(fabs(vol - 24.0) < 24.0 * 0.03);
        float bmin[3], bmax[3];
        strata_geo_bounds(m, bmin, bmax);
        CHECK_NEAR(bmax[1], 2.0, 0.1);  /* the membrane spans the missing top */
    }
    /* the same bytes for 1 and 2 threads */
    uint64_t h1 = 0, hv1 = 0;
    if (v) CHECK_OK(ctx, strata_volume_hash(ctx, v, &h1));
    strata_context_set_threads(ctx, 1);
    strata_volume *v1 = NULL;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, open, &o, &v1));
    CHECK(v1 && strata_volume_hash(ctx, v1, &hv1) == STRATA_OK && hv1 == h1);
    strata_context_set_threads(ctx, 2);
    strata_volume_release(v1);
    strata_geo_release(m);
    strata_volume_release(v);

    /* on a closed mesh, winding agrees with the closed fill to within a voxel */
    const double c[3] = {2, 1, 1.5};
    strata_geo *closed = test_uv_sphere(ctx, c, 1.2, 24, 48, 0.05);
    strata_volume *vc = NULL, *vw = NULL;
    o.fill = STRATA_FILL_CLOSED;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, closed, &o, &vc));
    o.fill = STRATA_FILL_WINDING;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, closed, &o, &vw));
    strata_geo *mc = mesh_of(ctx, vc), *mw = mesh_of(ctx, vw);
    if (mc && mw) CHECK_NEAR(strata_geo_signed_volume(mw), strata_geo_signed_volume(mc), 0.01 * strata_geo_signed_volume(mc));
    strata_geo_release(mc);
    strata_geo_release(mw);
    strata_volume_release(vc);
    strata_volume_release(vw);
    strata_geo_release(closed);
    strata_geo_release(open);
}

static void test_fill_shell(strata_context *ctx) {
    /* a 10 x 10 m sheet, gently bent, as a 0.6 m thick solid */
    strata_grid_opts go = {0};
    go.size[0] = go.size[1] = 10;
    go.cells[0] = go.cells[1] = 20;
    strata_geo *sheet = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &sheet));
    if (!sheet) return;
    float *P = strata_geo_P_write(sheet);
    for (size_t i = 0; i < sheet->npoints; i++) P[3 * i + 1] = 0.05f * P[3 * i] * P[3 * i] / 10;
    strata_volume_opts o = {0.1, 0, 0, STRATA_FILL_SHELL, 0.6};
    strata_volume *v = NULL;
    CHECK_OK(ctx, strata_volume_from_mesh(ctx, sheet, &o, &v));
    strata_geo *m = mesh_of(ctx, v);
    CHECK(is_closed(ctx, m));
    if (m) {
        /* area x thickness plus the rounded rim (half a cylinder of radius 0.3 m
         * along the 40 m border, plus the bend's few percent of extra area) */
        double vol = strata_geo_signed_volume(m);
        double expect = 100 * 0.6 + 40 * 3.14159265 * 0.09 / 2;
        CHECK(vol > expect * 0.95 && vol < expect * 1.08);
        float bmin[3], bmax[3];
        strata_geo_bounds(m, bmin, bmax);
        CHECK_NEAR(bmin[0], -5.3, 0.1);
        CHECK_NEAR(bmin[1], -0.3, 0.1);
    }
    /* thickness belongs to the shell fill, and the estimate grows with it */
    double n1, n2, b;
    CHECK_OK(ctx, strata_volume_estimate(ctx, sheet, &o, &n1, &b));
    o.thickness = 3;
    CHECK_OK(ctx, strata_volume_estimate(ctx, sheet, &o, &n2, &b));
    CHECK(n2 > n1 * 2);
    if (!(n2 > n1 * 2)) fprintf(stderr, "estimates %g %g\n", n1, n2);
    o.fill = STRATA_FILL_WINDING;
    strata_volume *bad = NULL;
    CHECK(strata_volume_from_mesh(ctx, sheet, &o, &bad) == STRATA_ERR_INVALID && bad == NULL);
    o.fill = STRATA_FILL_SHELL;
    o.thickness = NAN;
    CHECK(strata_volume_from_mesh(ctx, sheet, &o, &bad) == STRATA_ERR_INVALID && bad == NULL);
    strata_geo_release(m);
    strata_volume_release(v);
    strata_geo_release(sheet);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_threads(ctx, 2);
    test_winding_numbers(ctx);
    test_fill_winding(ctx);
    test_fill_shell(ctx);
    strata_context_release(ctx);
    return test_finish();
}
