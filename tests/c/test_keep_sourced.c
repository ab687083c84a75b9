/* keep_sourced (runtime/ray/keep_sourced.h) on a terrain-like solid built the
 * way recipes build it (strata_grid + strata_extrude: top + walls + bottom):
 * every wall and bottom face goes, every top face stays with a valid
 * "source"; a tunnel ceiling (downward-facing faces) near its source is kept;
 * ties go to the first source; attributes survive compaction; bad input;
 * out of memory; the same result for any thread count. */
#include "testutil.h"
#include "ray/keep_sourced.h"
#include "geo/fuse.h"
#include <stdlib.h>
#include <string.h>

/* A 10 m x 10 m grid of 1 m cells, tilted y = 0.2 x + 0.1 z. */
static strata_geo *terrain(strata_context *ctx) {
    strata_grid_opts o = {{10, 10}, {10, 10}, {0, 0, 0}};
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_grid(ctx, &o, &g));
    if (!g) return NULL;
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < g->npoints; i++) P[3 * i + 1] = 0.2f * P[3 * i] + 0.1f * P[3 * i + 2];
    return g;
}

static strata_geo *solid(strata_context *ctx, const strata_geo *top, float depth) {
    strata_extrude_opts o = {depth};
    strata_geo *s = NULL;
    CHECK_OK(ctx, strata_extrude(ctx, top, &o, &s));
    return s;
}

static const int32_t *face_int(const strata_geo *g, const char *name) {
    const strata_attr *a = strata_geo_find(g, STRATA_FACE, name);
    return a && a->type == STRATA_INT ? a->data->data : NULL;
}

static void test_terrain(strata_context *ctx) {
    strata_geo *grid = terrain(ctx), *s = grid ? solid(ctx, grid, 10) : NULL, *out = NULL;
    if (!s) { strata_geo_release(grid); return; }
    const strata_geo *meshes[1] = {grid};
    strata_source src[1] = {{"terrain", meshes, 1}};
    size_t counts[1] = {0};
    strata_keep_sourced_report r;
    CHECK_OK(ctx, strata_keep_sourced(ctx, s, src, 1, 1.0f, &out, counts, &r));
    if (!out) goto done;
    size_t top = 0;
    const int32_t *in_top = face_int(s, "group:top");
    for (size_t f = 0; f < s->nfaces; f++) top += in_top[f] == 1;
    CHECK(top == grid->nfaces);
    CHECK(out->nfaces == top && r.kept_faces == top && counts[0] == top);
    CHECK(r.deleted_faces == s->nfaces - top);
    /* every kept face was a top face, none a wall or the bottom, and carries source 1 */
    const int32_t *t = face_int(out, "group:top"), *w = face_int(out, "group:walls"), *b = face_int(out, "group:bottom");
    const int32_t *so = face_int(out, "source"), *gt = face_int(out, "group:terrain");
    CHECK(t && w && b && so && gt);
    if (t && w && b && so && gt) {
        int ok = 1;
        for (size_t f = 0; f < out->nfaces; f++) ok &= t[f] == 1 && w[f] == 0 && b[f] == 0 && so[f] == 1 && gt[f] == 1;
        CHECK(ok);
    }
    /* the bottom copies of the points went; the top ones are the grid's, in order, with their uv */
    CHECK(out->npoints == grid->npoints && r.removed_points == grid->npoints);
    CHECK(memcmp(strata_geo_P(out), strata_geo_P(grid), 3 * grid->npoints * sizeof(float)) == 0);
    const strata_attr *uv = strata_geo_find(out, STRATA_POINT, "uv"), *uv0 = strata_geo_find(grid, STRATA_POINT, "uv");
    CHECK(uv && uv0 && memcmp(uv->data->data, uv0->data->data, 2 * grid->npoints * sizeof(float)) == 0);
    strata_edge_report e;
    CHECK_OK(ctx, strata_geo_edge_report(ctx, out, &e));
    CHECK(e.nonmanifold_edges == 0 && e.misoriented_edges == 0 && e.open_edges == 40);
    /* the input is unchanged */
    CHECK(strata_geo_find(s, STRATA_FACE, "source") == NULL);

    /* the default tolerance is twice the mean edge length */
    double mean = 0;
    CHECK_OK(ctx, strata_mesh_edge_lengths(ctx, s, &mean, NULL));
    strata_geo *def = NULL;
    CHECK_OK(ctx, strata_keep_sourced(ctx, s, src, 1, 0.0f, &def, NULL, &r));
    CHECK_NEAR(r.tolerance_m, 2 * mean, 1e-5);
    strata_geo_release(def);

    /* the same result for 1 and 8 threads */
    strata_geo *one = NULL, *many = NULL;
    strata_context_set_threads(ctx, 1);
    CHECK_OK(ctx, strata_keep_sourced(ctx, s, src, 1, 1.0f, &one, NULL, NULL));
    strata_context_set_threads(ctx, 8);
    CHECK_OK(ctx, strata_keep_sourced(ctx, s, src, 1, 1.0f, &many, NULL, NULL));
    strata_context_set_threads(ctx, 0);
    uint64_t ha, hb;
    CHECK(one && many && strata_geo_hash(ctx, one, &ha) == STRATA_OK && strata_geo_hash(ctx, out, &hb) == STRATA_OK && ha == hb);
    CHECK(one && many && strata_geo_hash(ctx, many, &ha) == STRATA_OK && strata_geo_hash(ctx, out, &hb) == STRATA_OK && ha == hb);
    strata_geo_release(one);
    strata_geo_release(many);

    /* an exact tie (the same surface twice) goes to the first source */
    strata_source twice[2] = {{"a", meshes, 1}, {"b", meshes, 1}};
    size_t c2[2] = {0, 0};
    strata_geo *tie = NULL;
    CHECK_OK(ctx, strata_keep_sourced(ctx, s, twice, 2, 1.0f, &tie, c2, NULL));
    CHECK(tie && c2[0] == top && c2[1] == 0);
    if (tie) {
        const int32_t *ga = face_int(tie, "group:a"), *gb = face_int(tie, "group:b");
        CHECK(ga && gb && ga[0] == 1 && gb[0] == 0);
    }
    strata_geo_release(tie);
done:
    strata_geo_release(out);
    strata_geo_release(s);
    strata_geo_release(grid);
}

/* Appends b's triangles to a's (both triangulated), no attributes. */
static strata_geo *combine(strata_context *ctx, const strata_geo *a, const strata_geo *b) {
    strata_geo *ta = NULL, *tb = NULL, *out = NULL;
    CHECK_OK(ctx, strata_geo_triangulate(ctx, a, &ta));
    CHECK_OK(ctx, strata_geo_triangulate(ctx, b, &tb));
    if (!ta || !tb) goto done;
    size_t np = ta->npoints + tb->npoints, nt = ta->nfaces + tb->nfaces;
    float *P = malloc(3 * np * sizeof *P);
    uint32_t *tri = malloc(3 * nt * sizeof *tri);
    if (P && tri) {
        memcpy(P, strata_geo_P(ta), 3 * ta->npoints * sizeof *P);
        memcpy(P + 3 * ta->npoints, strata_geo_P(tb), 3 * tb->npoints * sizeof *P);
        memcpy(tri, strata_geo_corners(ta), 3 * ta->nfaces * sizeof *tri);
        for (size_t c = 0; c < 3 * tb->nfaces; c++) tri[3 * ta->nfaces + c] = strata_geo_corners(tb)[c] + (uint32_t)ta->npoints;
        CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, np, tri, nt, &out));
    }
    free(P);
    free(tri);
done:
    strata_geo_release(ta);
    strata_geo_release(tb);
    return out;
}

/* A tunnel "ceiling": a box x in [-2, 2], y in [2, 3], z in [-5, 5] above the
 * terrain, part of the mesh and given as the "tunnel" source. Its bottom
 * faces at y = 2 face straight down, 1.6 m or more above the ground: they are
 * kept (tagged tunnel) because they lie on a source, whatever their normal. */
static void test_tunnel_ceiling(strata_context *ctx) {
    strata_geo *grid = terrain(ctx), *s = grid ? solid(ctx, grid, 10) : NULL, *box = test_cube(ctx);
    strata_geo *mesh = NULL, *out = NULL;
    if (!s || !box) goto done;
    float *B = strata_geo_P_write(box);
    for (size_t i = 0; i < box->npoints; i++) {
        B[3 * i] = B[3 * i] * 4 - 2;
        B[3 * i + 1] = B[3 * i + 1] + 2;
        B[3 * i + 2] = B[3 * i + 2] * 10 - 5;
    }
    mesh = combine(ctx, s, box);
    if (!mesh) goto done;
    const strata_geo *tm[1] = {grid}, *bm[1] = {box};
    strata_source src[2] = {{"terrain", tm, 1}, {"tunnel", bm, 1}};
    size_t counts[2];
    strata_keep_sourced_report r;
    CHECK_OK(ctx, strata_keep_sourced(ctx, mesh, src, 2, 0.5f, &out, counts, &r));
    if (!out) goto done;
    CHECK(counts[0] == grid->nfaces && counts[1] == 12);
    CHECK(out->nfaces == grid->nfaces + 12 && r.deleted_faces == s->nfaces - grid->nfaces);
    const float *P = strata_geo_P(out);
    const uint32_t *cp = strata_geo_corners(out);
    const int32_t *so = face_int(out, "source"), *gt = face_int(out, "group:tunnel");
    size_t down = 0;
    int valid = 1, down_ok = 1;
    for (size_t f = 0; f < out->nfaces; f++) {
        valid &= so[f] == 1 || so[f] == 2;
        const float *a = P + 3 * cp[3 * f], *b = P + 3 * cp[3 * f + 1], *c = P + 3 * cp[3 * f + 2];
        double ny = ((double)b[2] - a[2]) * ((double)c[0] - a[0]) - ((double)b[0] - a[0]) * ((double)c[2] - a[2]);
        if (a[1] == 2 && b[1] == 2 && c[1] == 2) {
            down++;
            down_ok &= ny < 0 && so[f] == 2 && gt[f] == 1;
        }
    }
    CHECK(valid);
    CHECK(down == 2 && down_ok);
done:
    strata_geo_release(out);
    strata_geo_release(mesh);
    strata_geo_release(box);
    strata_geo_release(s);
    strata_geo_release(grid);
}

static void test_bad_input(strata_context *ctx) {
    strata_geo *grid = terrain(ctx), *out = NULL;
    if (!grid) return;
    const strata_geo *m[1] = {grid};
    strata_source one[1] = {{"terrain", m, 1}};
    CHECK(strata_keep_sourced(ctx, grid, one, 0, 1.0f, &out, NULL, NULL) == STRATA_ERR_INVALID && !out);
    CHECK(strata_keep_sourced(ctx, grid, one, 1, -1.0f, &out, NULL, NULL) == STRATA_ERR_INVALID);
    CHECK(strata_keep_sourced(ctx, grid, one, 1, NAN, &out, NULL, NULL) == STRATA_ERR_INVALID);
    strata_source dup[2] = {{"a", m, 1}, {"a", m, 1}};
    CHECK(strata_keep_sourced(ctx, grid, dup, 2, 1.0f, &out, NULL, NULL) == STRATA_ERR_INVALID &&
          strstr(strata_last_error(ctx), "given twice") != NULL);
    strata_source noname[1] = {{"", m, 1}};
    CHECK(strata_keep_sourced(ctx, grid, noname, 1, 1.0f, &out, NULL, NULL) == STRATA_ERR_INVALID);
    char longname[80];
    memset(longname, 'x', sizeof longname - 1);
    longname[sizeof longname - 1] = 0;
    strata_source lng[1] = {{longname, m, 1}};
    CHECK(strata_keep_sourced(ctx, grid, lng, 1, 1.0f, &out, NULL, NULL) == STRATA_ERR_INVALID &&
          strstr(strata_last_error(ctx), "too long") != NULL);
    strata_geo *empty = strata_geo_new(STRATA_MESH, 3);
    CHECK(empty && strata_keep_sourced(ctx, empty, one, 1, 1.0f, &out, NULL, NULL) == STRATA_ERR_INVALID);
    strata_geo_release(empty);
    /* a source with no faces matches nothing: everything is deleted, an empty mesh */
    strata_geo *nothing = strata_geo_new(STRATA_MESH, 0);
    const strata_geo *nm[1] = {nothing};
    strata_source none[1] = {{"none", nm, 1}};
    strata_keep_sourced_report r;
    CHECK_OK(ctx, strata_keep_sourced(ctx, grid, none, 1, 1.0f, &out, NULL, &r));
    CHECK(out && out->nfaces == 0 && out->npoints == 0 && r.deleted_faces == grid->nfaces);
    strata_geo_release(out);
    strata_geo_release(nothing);
    strata_geo_release(grid);
}

typedef struct oom_job { strata_geo *mesh; const strata_geo *source; } oom_job;
static strata_status oom_keep(strata_context *ctx, void *user) {
    oom_job *j = user;
    strata_source src[1] = {{"terrain", &j->source, 1}};
    strata_geo *out = NULL;
    strata_status s = strata_keep_sourced(ctx, j->mesh, src, 1, 1.0f, &out, NULL, NULL);
    strata_geo_release(out);
    return s;
}

static void quiet(void *user, const char *message) { (void)user; (void)message; }

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, quiet, NULL);
    test_terrain(ctx);
    test_tunnel_ceiling(ctx);
    test_bad_input(ctx);
    strata_geo *grid = terrain(ctx);
    strata_geo *s = grid ? solid(ctx, grid, 10) : NULL;
    if (s) {
        oom_job j = {s, grid};
        CHECK(test_survives_oom(ctx, 300, oom_keep, &j));
    }
    strata_geo_release(s);
    strata_geo_release(grid);
    strata_context_release(ctx);
    return test_finish();
}
