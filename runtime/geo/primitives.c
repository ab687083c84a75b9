/* Closed primitives (runtime/geo/primitives.h): box, quad sphere, torus. */
#include "geo/primitives.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

/* Bytes of a quad mesh of nf faces and np points with point P, N and vertex
 * uv, plus the temporary corner array and the normals' double accumulators. */
static double quad_mesh_bytes(double nf, double np) {
    return nf * (4 + 16 + 32 + 16) + np * (12 + 12 + 24);
}

static strata_status check_finite3(strata_context *ctx, const char *what, const char *name, const float v[3]) {
    for (int j = 0; j < 3; j++)
        if (!isfinite(v[j]))
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: %s must be finite, got (%g, %g, %g)", what, name,
                               (double)v[0], (double)v[1], (double)v[2]);
    return STRATA_OK;
}

static strata_status check_size(strata_context *ctx, const char *what, double nf, double np) {
    double bytes = quad_mesh_bytes(nf, np);
    if (nf * 4 > (double)INT32_MAX || np > (double)INT32_MAX)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "%s: %.4g faces and %.4g points exceed the 31-bit index limit", what,
                           nf, np);
    char who[160];
    snprintf(who, sizeof who, "%s: %.4g faces and %.4g points", what, nf, np);
    return strata_check_memory(ctx, who, bytes, "use fewer divisions");
}

/* Sets quad faces (4 corners each) and the vertex uv; frees nothing. */
static strata_status set_quads(strata_context *ctx, strata_geo *g, size_t nf, const uint32_t *corners,
                               const float *uv) {
    uint32_t *fs = strata_malloc((nf + 1) * sizeof *fs);
    if (!fs) return strata_fail(ctx, STRATA_ERR_NOMEM, "out of memory for %zu faces", nf);
    for (size_t f = 0; f <= nf; f++) fs[f] = (uint32_t)(4 * f);
    strata_status s = strata_geo_set_faces(ctx, g, nf, fs, corners, 4 * nf);
    strata_free(fs);
    if (s) return s;
    float *u = strata_geo_add(ctx, g, STRATA_VERTEX, "uv", STRATA_FLOAT, 2);
    if (!u) return strata_last_status(ctx);
    memcpy(u, uv, nf * 8 * sizeof(float));
    return STRATA_OK;
}

/* ---- the box lattice: the surface points of an (nx+1) x (ny+1) x (nz+1)
 * lattice, numbered layer by layer along Z (full bottom and top layers, a
 * ring of border points in between), row by row along Y, then along X. ---- */

typedef struct lattice {
    size_t n[3];
    size_t full, ring;  /* points of a full XY layer, of a ring layer */
} lattice;

static size_t lattice_points(const lattice *t) {
    return 2 * t->full + (t->n[2] - 1) * t->ring;
}

static uint32_t lattice_index(const lattice *t, size_t i, size_t j, size_t k) {
    size_t nx = t->n[0], ny = t->n[1], nz = t->n[2];
    if (k == 0) return (uint32_t)(j * (nx + 1) + i);
    if (k == nz) return (uint32_t)(t->full + (nz - 1) * t->ring + j * (nx + 1) + i);
    size_t base = t->full + (k - 1) * t->ring, in;
    if (j == 0) in = i;
    else if (j == ny) in = (nx + 1) + 2 * (ny - 1) + i;
    else in = (nx + 1) + 2 * (j - 1) + (i == 0 ? 0 : 1);
    return (uint32_t)(base + in);
}

/* Builds the box of divisions n with lattice coordinates mapped to [-1, 1]
 * per axis: fills g's P (in that unit cube), faces and uv. */
static strata_status lattice_build(strata_context *ctx, const char *what, const size_t n[3], strata_geo **out) {
    lattice t = {{n[0], n[1], n[2]}, (n[0] + 1) * (n[1] + 1), 2 * (n[0] + 1) + 2 * (n[1] - 1)};
    size_t np = lattice_points(&t);
    size_t nf = 2 * (n[0] * n[1] + n[1] * n[2] + n[2] * n[0]);
    strata_geo *g = strata_geo_new(STRATA_MESH, np);
    uint32_t *corners = strata_malloc(nf * 4 * sizeof *corners);
    float *uv = strata_malloc(nf * 8 * sizeof *uv);
    if (!g || !corners || !uv) {
        strata_geo_release(g);
        strata_free(corners);
        strata_free(uv);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for %zu faces", what, nf);
    }
    float *P = strata_geo_P_write(g);
    strata_status s = STRATA_OK;
    for (size_t k = 0; k <= n[2]; k++)
        for (size_t j = 0; j <= n[1]; j++)
            for (size_t i = 0; i <= n[0]; i++) {
                int inside = k > 0 && k < n[2] && j > 0 && j < n[1] && i > 0 && i < n[0];
                if (inside) { i = n[0] - 1; continue; } /* jump to the row's last point */
                uint32_t p = lattice_index(&t, i, j, k);
                size_t ijk[3] = {i, j, k};
                for (int a = 0; a < 3; a++) P[3 * (size_t)p + a] = (float)(2.0 * (double)ijk[a] / (double)n[a] - 1.0);
            }
    /* Six sides. For the side facing +d the in-plane axes are a = d+1,
     * b = d+2 (cyclic: e_a x e_b = e_d); facing -d they swap. A quad
     * (p,q) (p+1,q) (p+1,q+1) (p,q+1) in (a, b) is then counter-clockwise
     * seen from outside, i.e. outward for the right-handed convention. */
    size_t f = 0;
    for (int d = 0; d < 3; d++)
        for (int side = 0; side < 2; side++) {
            int a = side ? (d + 1) % 3 : (d + 2) % 3, b = side ? (d + 2) % 3 : (d + 1) % 3;
            for (size_t q = 0; q < n[b] && !s; q++) {
                /* a stop poll every 64 rows of a side: a fine sphere has millions of quads */
                if (q % 64 == 0) s = strata_check_stop(ctx, what);
                for (size_t p = 0; p < n[a]; p++) {
                    static const int dp[4] = {0, 1, 1, 0}, dq[4] = {0, 0, 1, 1};
                    for (int c = 0; c < 4; c++) {
                        size_t ijk[3];
                        ijk[d] = side ? n[d] : 0;
                        ijk[a] = p + (size_t)dp[c];
                        ijk[b] = q + (size_t)dq[c];
                        corners[4 * f + (size_t)c] = lattice_index(&t, ijk[0], ijk[1], ijk[2]);
                        uv[8 * f + 2 * (size_t)c] = (float)((double)ijk[a] / (double)n[a]);
                        uv[8 * f + 2 * (size_t)c + 1] = (float)((double)ijk[b] / (double)n[b]);
                    }
                    f++;
                }
            }
        }
    if (!s) s = set_quads(ctx, g, nf, corners, uv);
    strata_free(corners);
    strata_free(uv);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

static strata_status check_count(strata_context *ctx, const char *what, const char *name, int v, int lo, int def,
                                 int *out) {
    if (v == 0) v = def;
    if (v < lo || v > STRATA_PRIM_MAX_DIVISIONS)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: %s must be %d to %d, got %d", what, name, lo,
                           STRATA_PRIM_MAX_DIVISIONS, v);
    *out = v;
    return STRATA_OK;
}

static strata_status check_length(strata_context *ctx, const char *what, const char *name, float v, float def,
                                  float *out) {
    if (!isfinite(v) || v < 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: %s must be a finite number of metres > 0, got %g", what, name,
                           (double)v);
    *out = v == 0 ? def : v;
    return STRATA_OK;
}

strata_status strata_box(strata_context *ctx, const strata_box_opts *o, strata_geo **out) {
    const char *what = "box";
    strata_box_opts def;
    memset(&def, 0, sizeof def);
    if (!o) o = &def;
    float size[3] = {1, 1, 1};
    int div[3] = {1, 1, 1};
    static const char *const sn[3] = {"size x", "size y", "size z"}, *const dn[3] = {"divisions x", "divisions y",
                                                                                       "divisions z"};
    strata_status s;
    for (int j = 0; j < 3; j++) {
        if ((s = check_length(ctx, what, sn[j], o->size[j], 1.0f, &size[j]))) return s;
        if ((s = check_count(ctx, what, dn[j], o->divisions[j], 1, 1, &div[j]))) return s;
    }
    if ((s = check_finite3(ctx, what, "center", o->center))) return s;
    size_t n[3] = {(size_t)div[0], (size_t)div[1], (size_t)div[2]};
    double nf = 2.0 * ((double)n[0] * n[1] + (double)n[1] * n[2] + (double)n[2] * n[0]);
    double np = 2.0 * (n[0] + 1) * (double)(n[1] + 1) + (double)(n[2] - 1) * (2.0 * (n[0] + 1) + 2.0 * (n[1] - 1));
    if ((s = check_size(ctx, what, nf, np))) return s;
    strata_geo *g = NULL;
    if ((s = lattice_build(ctx, what, n, &g))) return s;
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < g->npoints; i++)
        for (int j = 0; j < 3; j++) P[3 * i + j] = o->center[j] + 0.5f * size[j] * P[3 * i + j];
    if ((s = strata_geo_compute_normals(ctx, g))) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

strata_status strata_sphere(strata_context *ctx, const strata_sphere_opts *o, strata_geo **out) {
    const char *what = "sphere";
    strata_sphere_opts def;
    memset(&def, 0, sizeof def);
    if (!o) o = &def;
    float r = 1;
    int seg = 8;
    strata_status s;
    if ((s = check_length(ctx, what, "radius", o->radius, 1.0f, &r))) return s;
    if ((s = check_count(ctx, what, "segments", o->segments, 1, 8, &seg))) return s;
    if ((s = check_finite3(ctx, what, "center", o->center))) return s;
    double m = seg;
    if ((s = check_size(ctx, what, 6 * m * m, 6 * m * m + 2))) return s;
    size_t n[3] = {(size_t)seg, (size_t)seg, (size_t)seg};
    strata_geo *g = NULL;
    if ((s = lattice_build(ctx, what, n, &g))) return s;
    float *P = strata_geo_P_write(g);
    float *N = strata_geo_add(ctx, g, STRATA_POINT, "N", STRATA_FLOAT, 3);
    if (!P || !N) { strata_geo_release(g); return strata_last_status(ctx); }
    for (size_t i = 0; i < g->npoints; i++) {
        /* Equal-angle cube map: a lattice coordinate t in [-1, 1] becomes
         * tan(pi/4 t), so each cube side's cells subtend equal angles along
         * its axes (the "equi-angular cubemap" of Ronchi, Iacono & Paolucci,
         * "The cubed sphere", J. Comput. Phys. 124, 1996). */
        double d[3], len = 0;
        for (int j = 0; j < 3; j++) {
            d[j] = tan(PI / 4 * (double)P[3 * i + j]);
            len += d[j] * d[j];
        }
        len = sqrt(len);
        for (int j = 0; j < 3; j++) {
            N[3 * i + j] = (float)(d[j] / len);
            P[3 * i + j] = (float)((double)o->center[j] + (double)r * d[j] / len);
        }
    }
    *out = g;
    return STRATA_OK;
}

strata_status strata_torus(strata_context *ctx, const strata_torus_opts *o, strata_geo **out) {
    const char *what = "torus";
    strata_torus_opts def;
    memset(&def, 0, sizeof def);
    if (!o) o = &def;
    float R = 1, r = 0.25f;
    int ns = 32, nr = 16;
    strata_status s;
    if ((s = check_length(ctx, what, "major radius", o->major, 1.0f, &R))) return s;
    if ((s = check_length(ctx, what, "minor radius", o->minor, R / 4, &r))) return s;
    if (!(r < R))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "torus: minor radius %g must be less than the major radius %g (the tube would cross the axis)",
                           (double)r, (double)R);
    if ((s = check_count(ctx, what, "segments", o->segments, 3, 32, &ns))) return s;
    if ((s = check_count(ctx, what, "rings", o->rings, 3, 16, &nr))) return s;
    if ((s = check_finite3(ctx, what, "center", o->center))) return s;
    size_t nu = (size_t)ns, nv = (size_t)nr, np = nu * nv, nf = np;
    if ((s = check_size(ctx, what, (double)nf, (double)np))) return s;
    strata_geo *g = strata_geo_new(STRATA_MESH, np);
    uint32_t *corners = strata_malloc(nf * 4 * sizeof *corners);
    float *uv = strata_malloc(nf * 8 * sizeof *uv);
    if (!g || !corners || !uv) {
        strata_geo_release(g);
        strata_free(corners);
        strata_free(uv);
        return strata_fail(ctx, STRATA_ERR_NOMEM, "torus: out of memory for %zu faces", nf);
    }
    float *P = strata_geo_P_write(g);
    for (size_t i = 0; i < nu; i++) {
        double u = 2 * PI * (double)i / (double)nu, cu = cos(u), su = sin(u);
        for (size_t j = 0; j < nv; j++) {
            double v = 2 * PI * (double)j / (double)nv, cv = cos(v), sv = sin(v);
            size_t p = i * nv + j;
            double ring = (double)R + (double)r * cv;
            P[3 * p] = (float)(o->center[0] + ring * cu);
            P[3 * p + 1] = (float)(o->center[1] + (double)r * sv);
            P[3 * p + 2] = (float)(o->center[2] + ring * su);
        }
    }
    /* With P(u, v) as above, dP/du x dP/dv points into the tube, so the
     * corners go along v first: (i,j) (i,j+1) (i+1,j+1) (i+1,j) is outward. */
    for (size_t i = 0; i < nu; i++)
        for (size_t j = 0; j < nv; j++) {
            size_t f = i * nv + j, i1 = (i + 1) % nu, j1 = (j + 1) % nv;
            const size_t ci[4] = {i, i, i + 1, i + 1}, cj[4] = {j, j + 1, j + 1, j};
            corners[4 * f + 0] = (uint32_t)(i * nv + j);
            corners[4 * f + 1] = (uint32_t)(i * nv + j1);
            corners[4 * f + 2] = (uint32_t)(i1 * nv + j1);
            corners[4 * f + 3] = (uint32_t)(i1 * nv + j);
            for (int c = 0; c < 4; c++) {
                uv[8 * f + 2 * (size_t)c] = (float)((double)ci[c] / (double)nu);
                uv[8 * f + 2 * (size_t)c + 1] = (float)((double)cj[c] / (double)nv);
            }
        }
    s = set_quads(ctx, g, nf, corners, uv);
    strata_free(corners);
    strata_free(uv);
    float *N = s ? NULL : strata_geo_add(ctx, g, STRATA_POINT, "N", STRATA_FLOAT, 3);
    if (!N) { strata_geo_release(g); return s ? s : strata_last_status(ctx); }
    for (size_t i = 0; i < nu; i++) {
        double u = 2 * PI * (double)i / (double)nu;
        for (size_t j = 0; j < nv; j++) {
            double v = 2 * PI * (double)j / (double)nv;
            size_t p = i * nv + j;
            N[3 * p] = (float)(cos(v) * cos(u));
            N[3 * p + 1] = (float)sin(v);
            N[3 * p + 2] = (float)(cos(v) * sin(u));
        }
    }
    *out = g;
    return STRATA_OK;
}
