/* Editing: transform (volume scales by the determinant, mirrors stay outward,
 * normals stay unit and perpendicular, vertex attributes follow reversed
 * corners), curve slices by index and length with wrap-around, face
 * select/delete by group and mask with attributes carried over, group masks,
 * and crop still working on the shared compaction. */
#include "testutil.h"
#include "geo/crop.h"
#include "geo/curve.h"
#include "geo/edit.h"
#include "geo/primitives.h"
#include <string.h>

static strata_transform_opts xf(void) {
    strata_transform_opts o;
    memset(&o, 0, sizeof o);
    o.scale[0] = o.scale[1] = o.scale[2] = 1;
    return o;
}

static void face_normal(const strata_geo *g, size_t f, double n[3]) {
    const float *P = strata_geo_P(g);
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    n[0] = n[1] = n[2] = 0;
    for (uint32_t c = fs[f]; c < fs[f + 1]; c++) { /* Newell's method */
        const float *a = P + 3 * cp[c], *b = P + 3 * cp[c + 1 < fs[f + 1] ? c + 1 : fs[f]];
        n[0] += ((double)a[1] - b[1]) * ((double)a[2] + b[2]);
        n[1] += ((double)a[2] - b[2]) * ((double)a[0] + b[0]);
        n[2] += ((double)a[0] - b[0]) * ((double)a[1] + b[1]);
    }
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; k++) n[k] /= l;
}

/* a box with divisions 2, vertex N = its face's normal, and int vertex "cid" = corner index */
static strata_geo *tagged_box(strata_context *ctx) {
    strata_box_opts bo = {{2, 1, 3}, {0.5f, 0, 0}, {2, 2, 2}};
    strata_geo *b = NULL;
    CHECK_OK(ctx, strata_box(ctx, &bo, &b));
    if (!b) return NULL;
    float *vN = strata_geo_add(ctx, b, STRATA_VERTEX, "N", STRATA_FLOAT, 3);
    int32_t *cid = strata_geo_add(ctx, b, STRATA_VERTEX, "cid", STRATA_INT, 1);
    const uint32_t *fs = strata_geo_face_start(b);
    for (size_t f = 0; f < b->nfaces; f++) {
        double n[3];
        face_normal(b, f, n);
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++)
            for (int k = 0; k < 3; k++) vN[3 * c + k] = (float)n[k];
    }
    for (size_t c = 0; c < b->ncorners; c++) cid[c] = (int32_t)c;
    return b;
}

/* every vertex N is unit and parallel to its (recomputed) face normal; point N unit */
static void check_normals(const strata_geo *g, double tol) {
    const float *vN = strata_geo_find(g, STRATA_VERTEX, "N")->data->data;
    const float *pN = strata_geo_find(g, STRATA_POINT, "N")->data->data;
    const uint32_t *fs = strata_geo_face_start(g);
    int bad = 0, unit = 1;
    for (size_t f = 0; f < g->nfaces; f++) {
        double n[3];
        face_normal(g, f, n);
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            const float *v = vN + 3 * c;
            double d = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
            if (d < 1 - tol) bad++;
        }
    }
    for (size_t i = 0; i < g->npoints; i++) {
        const float *v = pN + 3 * i;
        if (fabs(sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]) - 1) > 1e-5) unit = 0;
    }
    CHECK(bad == 0);
    CHECK(unit);
}

static void closed_and_outward(strata_context *ctx, const strata_geo *g) {
    strata_edge_report r;
    CHECK_OK(ctx, strata_geo_edge_report(ctx, g, &r));
    CHECK(r.open_edges == 0 && r.misoriented_edges == 0 && r.nonmanifold_edges == 0);
}

static void test_transform(strata_context *ctx) {
    strata_geo *box = tagged_box(ctx);
    if (!box) return;
    const double v0 = strata_geo_signed_volume(box);
    CHECK_NEAR(v0, 6, 1e-4);
    float P0[3];
    memcpy(P0, strata_geo_P(box), sizeof P0);

    /* the identity changes no bit (normals are not renormalised) */
    strata_transform_opts o = xf();
    strata_geo *g = strata_geo_clone(box);
    uint64_t h0 = 0, h1 = 1;
    CHECK_OK(ctx, strata_geo_transform(ctx, g, &o));
    CHECK_OK(ctx, strata_geo_hash(ctx, box, &h0));
    CHECK_OK(ctx, strata_geo_hash(ctx, g, &h1));
    CHECK(h0 == h1);
    strata_geo_release(g);

    /* non-uniform scale, rotation, translation: volume x det, normals follow */
    o = xf();
    o.scale[0] = 2, o.scale[1] = 3, o.scale[2] = 0.5;
    o.rotate[0] = 30, o.rotate[1] = 45, o.rotate[2] = 60;
    o.translate[0] = 10, o.translate[1] = -2, o.translate[2] = 5;
    g = strata_geo_clone(box);
    CHECK_OK(ctx, strata_geo_transform(ctx, g, &o));
    CHECK_NEAR(strata_geo_signed_volume(g), v0 * 3, 1e-3);
    closed_and_outward(ctx, g);
    check_normals(g, 1e-5);
    CHECK(memcmp(P0, strata_geo_P(box), sizeof P0) == 0); /* the clone's source is unchanged */
    strata_geo_release(g);

    /* mirror: corners reversed with their vertex attributes, volume stays positive */
    o = xf();
    o.scale[0] = -1;
    o.rotate[1] = 20;
    g = strata_geo_clone(box);
    CHECK_OK(ctx, strata_geo_transform(ctx, g, &o));
    CHECK_NEAR(strata_geo_signed_volume(g), v0, 1e-3);
    closed_and_outward(ctx, g);
    check_normals(g, 1e-5);
    const int32_t *cid = strata_geo_find(g, STRATA_VERTEX, "cid")->data->data;
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g), *cp0 = strata_geo_corners(box);
    int follows = 1, first_kept = 1;
    for (size_t f = 0; f < g->nfaces; f++) {
        if (cid[fs[f]] != (int32_t)fs[f]) first_kept = 0;
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++)
            if (cp[c] != cp0[cid[c]]) follows = 0; /* the corner's attribute moved with its point */
        if (fs[f + 1] - fs[f] == 4 && cid[fs[f] + 1] != (int32_t)fs[f] + 3) follows = 0;
    }
    CHECK(follows);
    CHECK(first_kept);
    /* two mirrors are a rotation: back to the original order */
    strata_transform_opts o2 = xf();
    o2.scale[2] = -1;
    CHECK_OK(ctx, strata_geo_transform(ctx, g, &o2));
    CHECK(memcmp(strata_geo_corners(g), cp0, box->ncorners * 4) == 0);
    CHECK_NEAR(strata_geo_signed_volume(g), v0, 1e-3);
    strata_geo_release(g);

    /* a mirror in all three axes (det -8) */
    o = xf();
    o.scale[0] = o.scale[1] = o.scale[2] = -2;
    g = strata_geo_clone(box);
    CHECK_OK(ctx, strata_geo_transform(ctx, g, &o));
    CHECK_NEAR(strata_geo_signed_volume(g), v0 * 8, 1e-3);
    closed_and_outward(ctx, g);
    check_normals(g, 1e-5);
    strata_geo_release(g);

    /* right-handed, X then Y then Z, exact at 90 degrees */
    double m[3][4];
    o = xf();
    o.rotate[1] = 90;
    CHECK_OK(ctx, strata_transform_matrix(ctx, &o, m));
    CHECK(m[0][0] == 0 && m[2][0] == -1 && m[0][2] == 1); /* +X -> -Z, +Z -> +X */
    o = xf();
    o.rotate[0] = 90, o.rotate[1] = 90; /* +Y -(X)-> +Z -(Y)-> +X */
    CHECK_OK(ctx, strata_transform_matrix(ctx, &o, m));
    CHECK(m[0][1] == 1 && m[1][1] == 0 && m[2][1] == 0);
    o = xf();
    o.rotate[2] = 90; /* +X -> +Y */
    CHECK_OK(ctx, strata_transform_matrix(ctx, &o, m));
    CHECK(m[1][0] == 1 && m[0][0] == 0);

    /* pivot: scaling about (1, 1, 1) keeps that point */
    o = xf();
    o.scale[0] = o.scale[1] = o.scale[2] = 2;
    o.pivot[0] = o.pivot[1] = o.pivot[2] = 1;
    CHECK_OK(ctx, strata_transform_matrix(ctx, &o, m));
    CHECK(m[0][3] == -1 && m[1][3] == -1 && m[2][3] == -1 && m[0][0] == 2);
    /* order: srt translates last, trs scales the translation */
    o = xf();
    o.scale[0] = o.scale[1] = o.scale[2] = 2;
    o.translate[0] = 1;
    CHECK_OK(ctx, strata_transform_matrix(ctx, &o, m));
    CHECK(m[0][3] == 1);
    o.order = "trs";
    CHECK_OK(ctx, strata_transform_matrix(ctx, &o, m));
    CHECK(m[0][3] == 2);
    o.order = "sst";
    CHECK(strata_transform_matrix(ctx, &o, m) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "transform: order") != NULL);
    o = xf();
    o.scale[1] = 0;
    g = strata_geo_clone(box);
    CHECK(strata_geo_transform(ctx, g, &o) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "has a 0") != NULL);
    o = xf();
    o.scale[0] = 1e39; /* finite in double, not in float */
    CHECK(strata_geo_transform(ctx, g, &o) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "float range") != NULL);
    strata_geo_release(g);

    /* curves and points: positions only, kind and closed kept */
    strata_geo *c = strata_geo_new(STRATA_CURVE, 3);
    float *P = strata_geo_P_write(c);
    P[3] = 1, P[7] = 1;
    c->closed = 1;
    o = xf();
    o.translate[1] = 5;
    o.rotate[2] = 90;
    CHECK_OK(ctx, strata_geo_transform(ctx, c, &o));
    P = strata_geo_P_write(c);
    CHECK(c->kind == STRATA_CURVE && c->closed);
    CHECK(P[3] == 0 && P[4] == 6 && P[6] == -1 && P[7] == 5);
    strata_geo_release(c);
    strata_geo_release(box);
}

static strata_geo *line_curve(strata_context *ctx, const double *xyz, size_t n, int closed) {
    strata_geo *g = strata_geo_new(STRATA_CURVE, n);
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < 3 * n; i++) P[i] = (float)xyz[i];
    g->closed = closed;
    float *w = strata_geo_add(ctx, g, STRATA_POINT, "width", STRATA_FLOAT, 1);
    int32_t *id = strata_geo_add(ctx, g, STRATA_POINT, "id", STRATA_INT, 1);
    for (size_t i = 0; i < n; i++) w[i] = (float)i, id[i] = (int32_t)i + 1;
    return g;
}

static void test_slice(strata_context *ctx) {
    const double line[] = {0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0, 4, 0, 0};
    strata_geo *c = line_curve(ctx, line, 5, 0), *s = NULL;
    /* by index: inclusive, attributes copied */
    CHECK_OK(ctx, strata_curve_slice(ctx, c, STRATA_SLICE_INDEX, 2, 4, &s));
    if (s) {
        const float *P = strata_geo_P(s), *w = strata_geo_find(s, STRATA_POINT, "width")->data->data;
        const int32_t *id = strata_geo_find(s, STRATA_POINT, "id")->data->data;
        CHECK(s->npoints == 3 && !s->closed && s->kind == STRATA_CURVE);
        CHECK(P[0] == 1 && P[6] == 3 && w[0] == 1 && w[2] == 3 && id[0] == 2 && id[2] == 4);
        strata_geo_release(s);
    }
    /* by length: interpolated ends */
    CHECK_OK(ctx, strata_curve_slice(ctx, c, STRATA_SLICE_LENGTH, 0.5, 2.25, &s));
    if (s) {
        const float *P = strata_geo_P(s), *w = strata_geo_find(s, STRATA_POINT, "width")->data->data;
        CHECK(s->npoints == 4);
        CHECK(P[0] == 0.5f && P[3] == 1 && P[6] == 2 && P[9] == 2.25f);
        CHECK(w[0] == 0.5f && w[3] == 2.25f);
        double L;
        CHECK_OK(ctx, strata_curve_length(ctx, s, &L));
        CHECK_NEAR(L, 1.75, 1e-6);
        strata_geo_release(s);
    }
    /* ends on points: no duplicate points */
    CHECK_OK(ctx, strata_curve_slice(ctx, c, STRATA_SLICE_LENGTH, 1, 3, &s));
    if (s) {
        CHECK(s->npoints == 3);
        strata_geo_release(s);
    }
    CHECK_OK(ctx, strata_curve_slice(ctx, c, STRATA_SLICE_LENGTH, 0, 4, &s));
    if (s) {
        CHECK(s->npoints == 5 && memcmp(strata_geo_P(s), strata_geo_P(c), 15 * sizeof(float)) == 0);
        strata_geo_release(s);
    }
    /* errors name the point count or the length */
    CHECK(strata_curve_slice(ctx, c, STRATA_SLICE_INDEX, 2, 6, &s) == STRATA_ERR_INVALID && !s);
    CHECK(strstr(strata_last_error(ctx), "outside the curve's 5 points (1 to 5)") != NULL);
    CHECK(strata_curve_slice(ctx, c, STRATA_SLICE_INDEX, 4, 2, &s) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "only a closed curve wraps") != NULL);
    CHECK(strata_curve_slice(ctx, c, STRATA_SLICE_INDEX, 3, 3, &s) == STRATA_ERR_INVALID);
    CHECK(strata_curve_slice(ctx, c, STRATA_SLICE_INDEX, 1.5, 3, &s) == STRATA_ERR_INVALID);
    CHECK(strata_curve_slice(ctx, c, STRATA_SLICE_LENGTH, 1, 4.5, &s) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "outside the curve's length (0 to 4 m)") != NULL);
    CHECK(strata_curve_slice(ctx, c, STRATA_SLICE_LENGTH, 3, 1, &s) == STRATA_ERR_INVALID);
    strata_geo_release(c);

    /* a closed square of side 1 (length 4): wrapping through the seam */
    const double sq[] = {0, 0, 0, 1, 0, 0, 1, 0, 1, 0, 0, 1};
    c = line_curve(ctx, sq, 4, 1);
    CHECK_OK(ctx, strata_curve_slice(ctx, c, STRATA_SLICE_INDEX, 3, 1, &s));
    if (s) {
        const int32_t *id = strata_geo_find(s, STRATA_POINT, "id")->data->data;
        CHECK(s->npoints == 3 && !s->closed && id[0] == 3 && id[1] == 4 && id[2] == 1);
        strata_geo_release(s);
    }
    CHECK_OK(ctx, strata_curve_slice(ctx, c, STRATA_SLICE_LENGTH, 3.5, 0.5, &s));
    if (s) {
        const float *P = strata_geo_P(s), *w = strata_geo_find(s, STRATA_POINT, "width")->data->data;
        CHECK(s->npoints == 3);
        CHECK(P[0] == 0 && P[2] == 0.5f && P[3] == 0 && P[5] == 0 && P[6] == 0.5f && P[8] == 0);
        CHECK_NEAR(w[0], 1.5, 1e-6); /* between point 4 (width 3) and point 1 (width 0) */
        CHECK(w[1] == 0);
        CHECK_NEAR(w[2], 0.5, 1e-6);
        strata_geo_release(s);
    }
    /* the whole loop opened at the seam: the last point is the first again */
    CHECK_OK(ctx, strata_curve_slice(ctx, c, STRATA_SLICE_LENGTH, 0, 4, &s));
    if (s) {
        const float *P = strata_geo_P(s);
        CHECK(s->npoints == 5 && P[12] == 0 && P[14] == 0);
        strata_geo_release(s);
    }
    /* from the last point through the seam, by length, ending on a point */
    CHECK_OK(ctx, strata_curve_slice(ctx, c, STRATA_SLICE_LENGTH, 3, 1, &s));
    if (s) {
        CHECK(s->npoints == 3);
        strata_geo_release(s);
    }
    CHECK(strata_curve_slice(ctx, c, STRATA_SLICE_LENGTH, 2, 2, &s) == STRATA_ERR_INVALID);
    strata_geo_release(c);
}

/* a 4 x 4 grid extruded into a solid with groups, face "fid", point "pid", vertex "vid" */
static strata_geo *solid(strata_context *ctx) {
    strata_grid_opts go = {{4, 4}, {4, 4}, {0, 0, 0}};
    strata_geo *grid = NULL, *s = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &go, &grid));
    strata_extrude_opts eo = {2};
    CHECK_OK(ctx, strata_extrude(ctx, grid, &eo, &s));
    strata_geo_release(grid);
    if (!s) return NULL;
    float *fid = strata_geo_add(ctx, s, STRATA_FACE, "fid", STRATA_FLOAT, 1);
    int32_t *pid = strata_geo_add(ctx, s, STRATA_POINT, "pid", STRATA_INT, 1);
    int32_t *vid = strata_geo_add(ctx, s, STRATA_VERTEX, "vid", STRATA_INT, 1);
    for (size_t f = 0; f < s->nfaces; f++) fid[f] = (float)f;
    for (size_t i = 0; i < s->npoints; i++) pid[i] = (int32_t)i;
    for (size_t c = 0; c < s->ncorners; c++) vid[c] = (int32_t)c;
    return s;
}

static size_t group_count(const strata_geo *g, const char *name) {
    const strata_attr *a = strata_geo_find(g, STRATA_FACE, name);
    size_t n = 0;
    for (size_t f = 0; f < g->nfaces; f++) n += ((const int32_t *)a->data->data)[f] != 0;
    return n;
}

/* every kept face, corner and point carries the attributes of its original */
static int carried(const strata_geo *src, const strata_geo *g) {
    const float *fid = strata_geo_find(g, STRATA_FACE, "fid")->data->data;
    const int32_t *pid = strata_geo_find(g, STRATA_POINT, "pid")->data->data;
    const int32_t *vid = strata_geo_find(g, STRATA_VERTEX, "vid")->data->data;
    const float *P = strata_geo_P(g), *P0 = strata_geo_P(src);
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    const uint32_t *fs0 = strata_geo_face_start(src), *cp0 = strata_geo_corners(src);
    for (size_t i = 0; i < g->npoints; i++)
        if (memcmp(P + 3 * i, P0 + 3 * pid[i], 12) != 0 || (i && pid[i] <= pid[i - 1])) return 0;
    for (size_t f = 0; f < g->nfaces; f++) {
        size_t f0 = (size_t)fid[f];
        if (fs[f + 1] - fs[f] != fs0[f0 + 1] - fs0[f0]) return 0;
        for (uint32_t c = fs[f], c0 = fs0[f0]; c < fs[f + 1]; c++, c0++)
            if ((uint32_t)vid[c] != c0 || (uint32_t)pid[cp[c]] != cp0[c0]) return 0;
    }
    return 1;
}

static void test_select(strata_context *ctx) {
    strata_geo *m = solid(ctx), *s = NULL, *d = NULL;
    if (!m) return;
    const size_t ntop = group_count(m, "group:top"), nbot = group_count(m, "group:bottom");
    CHECK(ntop == 32);
    const char *top[] = {"top"}, *tb[] = {"top", "bottom"}, *bad[] = {"top", "roof"};
    strata_select_opts o;
    memset(&o, 0, sizeof o);
    o.groups = top, o.ngroups = 1;
    CHECK_OK(ctx, strata_mesh_select(ctx, m, &o, &s));
    o.invert = 1;
    CHECK_OK(ctx, strata_mesh_select(ctx, m, &o, &d));
    if (s && d) {
        CHECK(s->nfaces == ntop && s->npoints == 25);
        CHECK(d->nfaces == m->nfaces - ntop);
        CHECK(carried(m, s) && carried(m, d));
        CHECK(group_count(s, "group:top") == ntop && group_count(s, "group:walls") == 0);
        strata_edge_report r;
        CHECK_OK(ctx, strata_geo_edge_report(ctx, d, &r));
        CHECK(r.open_edges == 16 && r.misoriented_edges == 0); /* the open box's rim */
    }
    strata_geo_release(s);
    strata_geo_release(d);
    /* a list of groups: a face in any */
    o.groups = tb, o.ngroups = 2, o.invert = 0;
    CHECK_OK(ctx, strata_mesh_select(ctx, m, &o, &s));
    CHECK(s && s->nfaces == ntop + nbot);
    strata_geo_release(s);
    /* an unknown group lists the mesh's groups */
    o.groups = bad;
    CHECK(strata_mesh_select(ctx, m, &o, &s) == STRATA_ERR_INVALID && !s);
    CHECK(strstr(strata_last_error(ctx), "select: the mesh has no face group 'roof' (its groups: top, walls, bottom)") != NULL);

    /* a per-face mask: the first 10 faces */
    float *fm = strata_calloc(m->nfaces, sizeof *fm);
    for (size_t f = 0; f < 10; f++) fm[f] = 1;
    memset(&o, 0, sizeof o);
    o.mask = fm, o.mask_type = STRATA_FLOAT, o.mask_n = m->nfaces, o.per_point = -1;
    CHECK_OK(ctx, strata_mesh_select(ctx, m, &o, &s));
    CHECK(s && s->nfaces == 10 && carried(m, s));
    strata_geo_release(s);
    /* with a group too: both must match (the first 10 faces are top faces) */
    o.groups = top, o.ngroups = 1;
    fm[ntop] = 1; /* a face outside top */
    CHECK_OK(ctx, strata_mesh_select(ctx, m, &o, &s));
    CHECK(s && s->nfaces == 10);
    strata_geo_release(s);
    o.invert = 1;
    CHECK_OK(ctx, strata_mesh_select(ctx, m, &o, &s));
    CHECK(s && s->nfaces == m->nfaces - 10);
    strata_geo_release(s);

    /* a per-point mask: points with y > -0.5 (the top sheet's 25 points) */
    int32_t *pm = strata_calloc(m->npoints, sizeof *pm);
    const float *P = strata_geo_P(m);
    for (size_t i = 0; i < m->npoints; i++) pm[i] = P[3 * i + 1] > -0.5f;
    memset(&o, 0, sizeof o);
    o.mask = pm, o.mask_type = STRATA_INT, o.mask_n = m->npoints, o.per_point = -1;
    CHECK_OK(ctx, strata_mesh_select(ctx, m, &o, &s)); /* all points: just the top */
    CHECK(s && s->nfaces == ntop);
    strata_geo_release(s);
    o.any_point = 1;
    CHECK_OK(ctx, strata_mesh_select(ctx, m, &o, &s)); /* any point: top and walls */
    CHECK(s && s->nfaces == m->nfaces - nbot);
    strata_geo_release(s);
    o.mask_n = 7;
    CHECK(strata_mesh_select(ctx, m, &o, &s) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "has 7 values") != NULL);
    o.mask_n = m->nfaces, o.per_point = 1;
    CHECK(strata_mesh_select(ctx, m, &o, &s) == STRATA_ERR_INVALID);
    CHECK(strstr(strata_last_error(ctx), "read per point") != NULL);
    memset(&o, 0, sizeof o);
    CHECK(strata_mesh_select(ctx, m, &o, &s) == STRATA_ERR_INVALID);
    /* nothing kept: an empty mesh */
    memset(fm, 0, m->nfaces * sizeof *fm);
    o.mask = fm, o.mask_type = STRATA_FLOAT, o.mask_n = m->nfaces, o.per_point = -1;
    CHECK_OK(ctx, strata_mesh_select(ctx, m, &o, &s));
    CHECK(s && s->nfaces == 0 && s->npoints == 0);
    strata_geo_release(s);
    strata_free(fm);
    strata_free(pm);

    /* group masks */
    strata_buffer *b = NULL;
    CHECK_OK(ctx, strata_mesh_group_mask(ctx, m, "top", &b));
    if (b) {
        const float *v = b->data;
        size_t on = 0, right = 1;
        for (size_t i = 0; i < m->npoints; i++) {
            on += v[i] == 1;
            if (v[i] != (P[3 * i + 1] > -0.5f ? 1.0f : 0.0f)) right = 0;
        }
        CHECK(on == 25 && right);
        strata_buffer_release(b);
    }
    CHECK_OK(ctx, strata_mesh_group_mask(ctx, m, "walls", &b));
    if (b) {
        size_t on = 0;
        for (size_t i = 0; i < m->npoints; i++) on += ((const float *)b->data)[i] == 1;
        CHECK(on == 32); /* the walls join the top's and the bottom's rims: 16 points each */
        strata_buffer_release(b);
    }
    CHECK(strata_mesh_group_mask(ctx, m, "roof", &b) == STRATA_ERR_INVALID && !b);
    CHECK(strstr(strata_last_error(ctx), "group_mask: the mesh has no face group 'roof'") != NULL);

    /* crop shares the compaction */
    const float lo[2] = {-2, -2}, hi[2] = {0, 0};
    CHECK_OK(ctx, strata_mesh_crop_xz(ctx, m, lo, hi, &s));
    CHECK(s && s->nfaces > 0 && carried(m, s));
    strata_geo_release(s);
    strata_geo_release(m);
}

/* out-of-memory sweeps: every allocation failure is reported, nothing leaks */
static strata_geo *oom_src;
static strata_status oom_mirror(strata_context *ctx, void *user) {
    strata_transform_opts o = xf();
    o.scale[1] = -1;
    strata_geo *g = strata_geo_clone(oom_src);
    if (!g) return strata_fail(ctx, STRATA_ERR_NOMEM, "clone");
    strata_status s = strata_geo_transform(ctx, g, &o);
    strata_geo_release(g);
    return s;
}
static strata_status oom_select(strata_context *ctx, void *user) {
    const char *names[] = {"top"};
    strata_select_opts o;
    memset(&o, 0, sizeof o);
    o.groups = names, o.ngroups = 1, o.invert = 1;
    strata_geo *g = NULL;
    strata_status s = strata_mesh_select(ctx, oom_src, &o, &g);
    strata_geo_release(g);
    return s;
}
static strata_status oom_slice(strata_context *ctx, void *user) {
    strata_geo *g = NULL;
    strata_status s = strata_curve_slice(ctx, user, STRATA_SLICE_LENGTH, 0.5, 2.5, &g);
    strata_geo_release(g);
    return s;
}

static void test_oom(strata_context *ctx) {
    oom_src = tagged_box(ctx);
    if (oom_src) CHECK(test_survives_oom(ctx, 200, oom_mirror, NULL));
    strata_geo_release(oom_src);
    oom_src = solid(ctx);
    if (oom_src) CHECK(test_survives_oom(ctx, 200, oom_select, NULL));
    strata_geo_release(oom_src);
    const double line[] = {0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0};
    strata_geo *c = line_curve(ctx, line, 4, 0);
    CHECK(test_survives_oom(ctx, 200, oom_slice, c));
    strata_geo_release(c);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_transform(ctx);
    test_slice(ctx);
    test_select(ctx);
    test_oom(ctx);
    strata_context_release(ctx);
    return test_finish();
}
