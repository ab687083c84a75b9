/* The solids test_csg_sparse.c and bench/bench_csg.c carve: a mesh builder,
 * a terrain solid under a height function and a capped tube. The including
 * file defines ground(x, z), the terrain's height (the test's is small and
 * smooth, the bench's 1 km-like); it needs geo/geo.h, math.h, stdlib.h and
 * string.h first. */
#ifndef STRATA_CSG_SOLIDS_H
#define STRATA_CSG_SOLIDS_H

static double ground(double x, double z);

static const double PI = 3.14159265358979323846;

/* A mesh from points and polygons (fs: face starts); when its signed volume
 * comes out negative (faces inward) it is rebuilt with every face reversed,
 * so the builders below need not get each winding right. */
static strata_geo *polys(strata_context *ctx, const float *P, size_t np, const uint32_t *fs, const uint32_t *cs,
                         size_t nf) {
    for (int flip = 0; flip < 2; flip++) {
        strata_geo *g = strata_geo_new(STRATA_MESH, np);
        memcpy(strata_geo_P_write(g), P, 3 * np * sizeof *P);
        uint32_t *c = malloc(fs[nf] * sizeof *c);
        for (size_t f = 0; f < nf; f++)
            for (uint32_t k = fs[f]; k < fs[f + 1]; k++) c[k] = flip ? cs[fs[f + 1] - 1 - (k - fs[f])] : cs[k];
        strata_status s = strata_geo_set_faces(ctx, g, nf, fs, c, fs[nf]);
        free(c);
        if (s != STRATA_OK) { strata_geo_release(g); return NULL; }
        if (strata_geo_signed_volume(g) > 0) return g;
        strata_geo_release(g);
    }
    return NULL;
}

/* Quads-only builder state. */
typedef struct { float *P; size_t np; uint32_t *fs, *cs; size_t nf, nc; } builder;
static uint32_t add_point(builder *b, double x, double y, double z) {
    b->P[3 * b->np] = (float)x; b->P[3 * b->np + 1] = (float)y; b->P[3 * b->np + 2] = (float)z;
    return (uint32_t)b->np++;
}
static void add_face(builder *b, int n, const uint32_t *v) {
    b->fs[b->nf] = (uint32_t)b->nc;
    for (int i = 0; i < n; i++) b->cs[b->nc++] = v[i];
    b->fs[++b->nf] = (uint32_t)b->nc;
}
static builder builder_new(size_t points, size_t faces) {
    builder b = {malloc(3 * points * sizeof(float)), 0, malloc((faces + 1) * sizeof(uint32_t)),
                 malloc(4 * faces * sizeof(uint32_t)), 0, 0};
    b.fs[0] = 0;
    return b;
}
static strata_geo *builder_mesh(strata_context *ctx, builder *b) {
    strata_geo *g = polys(ctx, b->P, b->np, b->fs, b->cs, b->nf);
    free(b->P); free(b->fs); free(b->cs);
    return g;
}


/* The solid under ground() over [-w/2, w/2] x [-d/2, d/2] down to y = bottom:
 * a top grid of n x m cells, the same grid at the bottom, and walls. */
static strata_geo *terrain(strata_context *ctx, double w, double d, int n, int m, double bottom) {
    builder b = builder_new(2 * (size_t)(n + 1) * (m + 1), 2 * (size_t)n * m + 2 * (size_t)(n + m));
    for (int layer = 0; layer < 2; layer++)
        for (int k = 0; k <= m; k++)
            for (int i = 0; i <= n; i++) {
                double x = -w / 2 + w * i / n, z = -d / 2 + d * k / m;
                add_point(&b, x, layer ? bottom : ground(x, z), z);
            }
#define TOP(i, k) ((uint32_t)((k) * (n + 1) + (i)))
#define BOT(i, k) ((uint32_t)((n + 1) * (m + 1) + (k) * (n + 1) + (i)))
    for (int k = 0; k < m; k++)
        for (int i = 0; i < n; i++) {
            uint32_t t[4] = {TOP(i, k), TOP(i, k + 1), TOP(i + 1, k + 1), TOP(i + 1, k)};
            uint32_t u[4] = {BOT(i, k), BOT(i + 1, k), BOT(i + 1, k + 1), BOT(i, k + 1)};
            add_face(&b, 4, t);
            add_face(&b, 4, u);
        }
    /* walls: the boundary walked once around, each edge joined to the bottom */
    for (int i = 0; i < n; i++) {
        uint32_t s[4] = {TOP(i + 1, 0), BOT(i + 1, 0), BOT(i, 0), TOP(i, 0)};
        uint32_t e[4] = {TOP(i, m), BOT(i, m), BOT(i + 1, m), TOP(i + 1, m)};
        add_face(&b, 4, s);
        add_face(&b, 4, e);
    }
    for (int k = 0; k < m; k++) {
        uint32_t s[4] = {TOP(0, k), BOT(0, k), BOT(0, k + 1), TOP(0, k + 1)};
        uint32_t e[4] = {TOP(n, k + 1), BOT(n, k + 1), BOT(n, k), TOP(n, k)};
        add_face(&b, 4, s);
        add_face(&b, 4, e);
    }
#undef TOP
#undef BOT
    return builder_mesh(ctx, &b);
}

/* A closed cylinder of radius r from p to q: `around` sides, flat caps. */
static strata_geo *tube(strata_context *ctx, const double p[3], const double q[3], double r, int around) {
    double a[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
    double len = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    for (int j = 0; j < 3; j++) a[j] /= len;
    /* u, v: an orthonormal pair across the axis */
    double t[3] = {fabs(a[1]) < 0.9 ? 0 : 1, fabs(a[1]) < 0.9 ? 1 : 0, 0};
    double u[3] = {a[1] * t[2] - a[2] * t[1], a[2] * t[0] - a[0] * t[2], a[0] * t[1] - a[1] * t[0]};
    double ul = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (int j = 0; j < 3; j++) u[j] /= ul;
    double v[3] = {a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2], a[0] * u[1] - a[1] * u[0]};
    builder b = builder_new(2 * (size_t)around + 2, 3 * (size_t)around);
    for (int end = 0; end < 2; end++)
        for (int i = 0; i < around; i++) {
            double c = cos(2 * PI * i / around), s = sin(2 * PI * i / around);
            const double *o = end ? q : p;
            add_point(&b, o[0] + r * (c * u[0] + s * v[0]), o[1] + r * (c * u[1] + s * v[1]),
                      o[2] + r * (c * u[2] + s * v[2]));
        }
    uint32_t cp = add_point(&b, p[0], p[1], p[2]), cq = add_point(&b, q[0], q[1], q[2]);
    for (int i = 0; i < around; i++) {
        uint32_t i1 = (uint32_t)((i + 1) % around), i0 = (uint32_t)i, n = (uint32_t)around;
        uint32_t side[4] = {i0, i1, n + i1, n + i0}, capp[3] = {cp, i1, i0}, capq[3] = {cq, n + i0, n + i1};
        add_face(&b, 4, side);
        add_face(&b, 3, capp);
        add_face(&b, 3, capq);
    }
    return builder_mesh(ctx, &b);
}


#endif
