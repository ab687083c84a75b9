/* Editing geometry: transform, curve slices, face selection and group masks
 * (see edit.h). Selection and deletion compact the points with the code crop
 * uses (strata_mesh_keep_faces, crop.h). */
#include "geo/edit.h"
#include "geo/crop.h"
#include "geo/curve.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#define GROUP_PREFIX "group:"

/* ---- transform ---- */

typedef struct affine { double m[3][4]; } affine;

static affine identity(void) {
    affine a;
    memset(&a, 0, sizeof a);
    for (int i = 0; i < 3; i++) a.m[i][i] = 1;
    return a;
}

/* a then b: (b o a) */
static affine then(const affine *a, const affine *b) {
    affine c;
    for (int r = 0; r < 3; r++) {
        for (int k = 0; k < 4; k++) {
            double v = k == 3 ? b->m[r][3] : 0;
            for (int j = 0; j < 3; j++) v += b->m[r][j] * a->m[j][k];
            c.m[r][k] = v;
        }
    }
    return c;
}

/* cos and sin of a angle in degrees, exact at multiples of 90 so that
 * rotate = {0, 90, 0} moves grid points onto grid points (no 6e-17 residue) */
static void cos_sin_deg(double deg, double *c, double *s) {
    double q = deg / 90.0;
    if (q == floor(q) && fabs(q) < 1e15) {
        long k = (long)fmod(q, 4.0);
        if (k < 0) k += 4;
        static const double C[4] = {1, 0, -1, 0}, S[4] = {0, 1, 0, -1};
        *c = C[k];
        *s = S[k];
        return;
    }
    double r = deg * (3.14159265358979323846 / 180.0);
    *c = cos(r);
    *s = sin(r);
}

/* right-handed rotation about one axis (0 = X, 1 = Y, 2 = Z), column vectors */
static affine rotation(int axis, double deg) {
    affine a = identity();
    double c, s;
    cos_sin_deg(deg, &c, &s);
    int i = (axis + 1) % 3, j = (axis + 2) % 3; /* X: (y, z), Y: (z, x), Z: (x, y) */
    a.m[i][i] = c;
    a.m[i][j] = -s;
    a.m[j][i] = s;
    a.m[j][j] = c;
    return a;
}

strata_status strata_transform_matrix(strata_context *ctx, const strata_transform_opts *o, double m[3][4]) {
    const char *order = o->order ? o->order : "srt";
    if (strlen(order) != 3 || !strchr(order, 's') || !strchr(order, 'r') || !strchr(order, 't'))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "transform: order must be the letters s, r and t once each (\"srt\", \"trs\", ...), got \"%s\"",
                           order);
    for (int k = 0; k < 3; k++) {
        double v[4] = {o->translate[k], o->rotate[k], o->scale[k], o->pivot[k]};
        for (int j = 0; j < 4; j++)
            if (!isfinite(v[j])) return strata_fail(ctx, STRATA_ERR_INVALID, "transform: a value is not finite");
        if (o->scale[k] == 0)
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "transform: scale {%g, %g, %g} has a 0 (it would flatten the geometry and leave no "
                               "normal); use a small non-zero factor",
                               o->scale[0], o->scale[1], o->scale[2]);
    }
    affine a = identity(), step;
    for (int k = 0; k < 3; k++) a.m[k][3] = -o->pivot[k];
    for (const char *c = order; *c; c++) {
        if (*c == 's') {
            step = identity();
            for (int k = 0; k < 3; k++) step.m[k][k] = o->scale[k];
            a = then(&a, &step);
        } else if (*c == 'r') {
            for (int axis = 0; axis < 3; axis++) { /* X, then Y, then Z (Houdini's "xyz") */
                if (o->rotate[axis] == 0) continue;
                step = rotation(axis, o->rotate[axis]);
                a = then(&a, &step);
            }
        } else {
            step = identity();
            for (int k = 0; k < 3; k++) step.m[k][3] = o->translate[k];
            a = then(&a, &step);
        }
    }
    step = identity();
    for (int k = 0; k < 3; k++) step.m[k][3] = o->pivot[k];
    a = then(&a, &step);
    memcpy(m, a.m, sizeof a.m);
    return STRATA_OK;
}

static void cross(const double *a, const double *b, double *o) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

/* normals (float x3) by nm, renormalised; zero or non-finite results stay as 0 */
static void transform_normals(float *N, size_t n, const double nm[3][3]) {
    for (size_t i = 0; i < n; i++) {
        double v[3] = {N[3 * i], N[3 * i + 1], N[3 * i + 2]}, w[3];
        for (int r = 0; r < 3; r++) w[r] = nm[r][0] * v[0] + nm[r][1] * v[1] + nm[r][2] * v[2];
        double len = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        for (int r = 0; r < 3; r++) N[3 * i + r] = len > 0 && isfinite(len) ? (float)(w[r] / len) : 0.0f;
    }
}

/* reverses the elements [lo + 1, hi) of an array of es-byte elements: the
 * first corner of a face stays first (as Houdini's Reverse SOP) */
static void reverse_tail(unsigned char *d, size_t es, size_t lo, size_t hi) {
    unsigned char tmp[16];
    for (size_t a = lo + 1, b = hi - 1; a < b; a++, b--) {
        memcpy(tmp, d + a * es, es);
        memcpy(d + a * es, d + b * es, es);
        memcpy(d + b * es, tmp, es);
    }
}

strata_status strata_geo_transform(strata_context *ctx, strata_geo *g, const strata_transform_opts *o) {
    double m[3][4];
    strata_status s = strata_transform_matrix(ctx, o, m);
    if (s) return s;
    /* the identity (all defaults) leaves every bit alone, normals included */
    int identity_map = 1;
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 4; k++) identity_map &= m[r][k] == (r == k ? 1.0 : 0.0);
    if (identity_map) return STRATA_OK;
    const double *r0 = m[0], *r1 = m[1], *r2 = m[2];
    double c0[3], c1[3], c2[3]; /* rows of the cofactor matrix: det * inverse transpose */
    cross(r1, r2, c0);
    cross(r2, r0, c1);
    cross(r0, r1, c2);
    double det = r0[0] * c0[0] + r0[1] * c0[1] + r0[2] * c0[2];
    if (!(fabs(det) > 0) || !isfinite(det))
        return strata_fail(ctx, STRATA_ERR_INVALID, "transform: the transform is singular (determinant %g)", det);
    double nm[3][3];
    for (int k = 0; k < 3; k++) {
        nm[0][k] = c0[k] / det;
        nm[1][k] = c1[k] / det;
        nm[2][k] = c2[k] / det;
    }
    float *P = strata_geo_P_write(g);
    if (!P) return strata_fail(ctx, STRATA_ERR_NOMEM, "transform: out of memory for %zu points", g->npoints);
    for (size_t i = 0; i < g->npoints; i++) {
        if ((i & 0xffff) == 0xffff && (s = strata_check_stop(ctx, "transform"))) return s;
        double p[3] = {P[3 * i], P[3 * i + 1], P[3 * i + 2]};
        for (int r = 0; r < 3; r++) {
            float v = (float)(m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3]);
            if (!isfinite(v))
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "transform: point %zu (%g, %g, %g) would leave the float range", i + 1, p[0], p[1],
                                   p[2]);
            P[3 * i + r] = v;
        }
    }
    static const strata_attr_class ncls[2] = {STRATA_POINT, STRATA_VERTEX};
    for (int k = 0; k < 2; k++) {
        const strata_attr *a = strata_geo_find(g, ncls[k], "N");
        if (!a || a->type != STRATA_FLOAT || a->components != 3) continue; /* not a normal: left alone */
        float *N = strata_geo_write(g, ncls[k], "N");
        if (!N) return strata_fail(ctx, STRATA_ERR_NOMEM, "transform: out of memory for normals");
        transform_normals(N, strata_geo_count(g, ncls[k]), nm);
    }
    if (det < 0 && g->nfaces > 0) {
        /* a mirror turns every face inside out: reverse the corners so the
         * faces (and the normals just transformed) point outward again */
        if (strata_buffer_make_unique(&g->corner_point))
            return strata_fail(ctx, STRATA_ERR_NOMEM, "transform: out of memory for %zu corners", g->ncorners);
        const uint32_t *fs = strata_geo_face_start(g);
        unsigned char *cp = g->corner_point->data;
        for (size_t f = 0; f < g->nfaces; f++) reverse_tail(cp, sizeof(uint32_t), fs[f], fs[f + 1]);
        for (size_t i = 0; i < g->nattrs; i++) {
            if (g->attrs[i].cls != STRATA_VERTEX) continue;
            unsigned char *d = strata_geo_write(g, STRATA_VERTEX, g->attrs[i].name);
            if (!d) return strata_fail(ctx, STRATA_ERR_NOMEM, "transform: out of memory for vertex attributes");
            size_t es = (size_t)g->attrs[i].components * 4;
            for (size_t f = 0; f < g->nfaces; f++) reverse_tail(d, es, fs[f], fs[f + 1]);
        }
    }
    return STRATA_OK;
}

/* ---- curve slices ---- */

static double dist(const float *P, size_t a, size_t b) {
    double d[3] = {(double)P[3 * b] - P[3 * a], (double)P[3 * b + 1] - P[3 * a + 1], (double)P[3 * b + 2] - P[3 * a + 2]};
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

/* Builds the slice from (seg, t) pairs: P in double between seg and its next point. */
static strata_status build_slice(strata_context *ctx, const strata_geo *c, const uint32_t *seg, const double *t,
                                 size_t m, strata_geo **out) {
    strata_status s = STRATA_OK;
    size_t n = c->npoints;
    float *tf = strata_malloc(m * sizeof *tf);
    strata_geo *g = strata_geo_new(STRATA_CURVE, m);
    float *Q = g ? strata_geo_P_write(g) : NULL;
    if (!tf || !Q) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "slice: out of memory for %zu points", m);
        goto done;
    }
    const float *P = strata_geo_P(c);
    for (size_t k = 0; k < m; k++) {
        size_t i0 = seg[k], i1 = i0 + 1 < n ? i0 + 1 : (c->closed ? 0 : i0);
        for (int j = 0; j < 3; j++)
            Q[3 * k + j] = t[k] == 0 ? P[3 * i0 + j] : (float)((1.0 - t[k]) * P[3 * i0 + j] + t[k] * P[3 * i1 + j]);
        tf[k] = (float)t[k];
    }
    g->closed = 0;
    if ((s = strata_curve_copy_attrs(ctx, c, g, seg, tf))) goto done;
    s = strata_curve_check(ctx, g, "slice: the result");
done:
    strata_free(tf);
    if (s) strata_geo_release(g);
    else *out = g;
    return s;
}

strata_status strata_curve_slice(strata_context *ctx, const strata_geo *c, strata_slice_by by, double from,
                                 double to, strata_geo **out) {
    *out = NULL;
    strata_status s = strata_curve_check(ctx, c, "slice");
    if (s) return s;
    if (!isfinite(from) || !isfinite(to)) return strata_fail(ctx, STRATA_ERR_INVALID, "slice: from and to must be finite");
    const size_t n = c->npoints;
    const int closed = c->closed;
    uint32_t *seg = strata_malloc((n + 3) * sizeof *seg);
    double *t = strata_malloc((n + 3) * sizeof *t);
    double *arc = strata_malloc((n + 1) * sizeof *arc);
    size_t m = 0;
    if (!seg || !t || !arc) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "slice: out of memory for %zu points", n);
        goto done;
    }
    if (by == STRATA_SLICE_INDEX) {
        const double v[2] = {from, to};
        const char *nm[2] = {"from", "to"};
        for (int k = 0; k < 2; k++) {
            if (v[k] != floor(v[k])) {
                s = strata_fail(ctx, STRATA_ERR_INVALID, "slice: %s = %g must be a whole point number by index", nm[k], v[k]);
                goto done;
            }
            if (v[k] < 1 || v[k] > (double)n) {
                s = strata_fail(ctx, STRATA_ERR_INVALID, "slice: %s = %g is outside the curve's %zu points (1 to %zu)",
                                nm[k], v[k], n, n);
                goto done;
            }
        }
        size_t a = (size_t)from - 1, b = (size_t)to - 1;
        if (a == b) {
            s = strata_fail(ctx, STRATA_ERR_INVALID, "slice: from and to are both point %zu; a slice needs at least 2 points",
                            a + 1);
            goto done;
        }
        if (a > b && !closed) {
            s = strata_fail(ctx, STRATA_ERR_INVALID,
                            "slice: from (%zu) is after to (%zu) on an open curve; only a closed curve wraps through "
                            "its seam",
                            a + 1, b + 1);
            goto done;
        }
        m = a < b ? b - a + 1 : n - a + b + 1;
        for (size_t k = 0; k < m; k++) {
            seg[k] = (uint32_t)((a + k) % n);
            t[k] = 0;
        }
    } else {
        const float *P = strata_geo_P(c);
        const size_t nseg = closed ? n : n - 1;
        arc[0] = 0;
        for (size_t i = 0; i < nseg; i++) arc[i + 1] = arc[i] + dist(P, i, (i + 1) % n); /* as strata_curve_length */
        const double L = arc[nseg], tol = 1e-9 * (L > 1 ? L : 1);
        double v[2] = {from, to};
        const char *nm[2] = {"from", "to"};
        for (int k = 0; k < 2; k++) {
            if (v[k] < -tol || v[k] > L + tol) {
                s = strata_fail(ctx, STRATA_ERR_INVALID, "slice: %s = %g m is outside the curve's length (0 to %.9g m)",
                                nm[k], v[k], L);
                goto done;
            }
            v[k] = v[k] < 0 ? 0 : v[k] > L ? L : v[k];
        }
        double a0 = v[0], a1 = v[1];
        if (a1 < a0) {
            if (!closed) {
                s = strata_fail(ctx, STRATA_ERR_INVALID,
                                "slice: from (%g m) is after to (%g m) on an open curve; only a closed curve wraps "
                                "through its seam",
                                from, to);
                goto done;
            }
            a1 += L; /* through the seam: the arc is unrolled over a second lap */
        }
        if (a1 - a0 < STRATA_CURVE_MIN_SEGMENT_M) {
            s = strata_fail(ctx, STRATA_ERR_INVALID,
                            "slice: from (%g m) and to (%g m) are too close; a slice needs two distinct points", from, to);
            goto done;
        }
        /* unrolled vertex k (0 .. 2 nseg) is point k % n at arc u(k) */
#define U(k) (arc[(k) % nseg] + (double)((k) / nseg) * L)
        const size_t nun = closed ? 2 * nseg : nseg; /* unrolled segments */
        size_t j = 0;
        while (j + 1 < nun && U(j + 1) <= a0) j++;
        seg[m] = (uint32_t)(j % n);
        t[m++] = (a0 - U(j)) / (U(j + 1) - U(j));
        for (size_t k = j + 1; k < nun && U(k) < a1 - STRATA_CURVE_MIN_SEGMENT_M; k++) {
            if (U(k) <= a0 + STRATA_CURVE_MIN_SEGMENT_M) continue;
            seg[m] = (uint32_t)(k % n);
            t[m++] = 0;
        }
        j = 0;
        while (j + 1 < nun && U(j + 1) < a1) j++;
        seg[m] = (uint32_t)(j % n);
        t[m++] = (a1 - U(j)) / (U(j + 1) - U(j));
#undef U
        for (size_t k = 0; k < m; k++) t[k] = t[k] < 0 ? 0 : t[k] > 1 ? 1 : t[k];
    }
    s = build_slice(ctx, c, seg, t, m, out);
done:
    strata_free(seg);
    strata_free(t);
    strata_free(arc);
    return s;
}

/* ---- face selection ---- */

void strata_mesh_group_names(const strata_geo *mesh, char *buf, size_t size) {
    size_t len = 0, plen = strlen(GROUP_PREFIX);
    if (size == 0) return;
    buf[0] = 0;
    for (size_t i = 0; i < mesh->nattrs; i++) {
        const strata_attr *a = &mesh->attrs[i];
        if (a->cls != STRATA_FACE || strncmp(a->name, GROUP_PREFIX, plen) != 0) continue;
        int w = snprintf(buf + len, size - len, "%s%s", len ? ", " : "", a->name + plen);
        if (w < 0 || (size_t)w >= size - len) break;
        len += (size_t)w;
    }
    if (len == 0) snprintf(buf, size, "none");
}

/* The group's face attribute, or an error naming the mesh's groups. */
static strata_status find_group(strata_context *ctx, const strata_geo *mesh, const char *name, const char *what,
                                const strata_attr **out) {
    char full[STRATA_ATTR_NAME_MAX + 8];
    *out = NULL;
    if (strlen(name) + strlen(GROUP_PREFIX) < STRATA_ATTR_NAME_MAX) {
        snprintf(full, sizeof full, GROUP_PREFIX "%s", name);
        *out = strata_geo_find(mesh, STRATA_FACE, full);
        if (*out && (*out)->components != 1) *out = NULL;
    }
    if (*out) return STRATA_OK;
    char names[512];
    strata_mesh_group_names(mesh, names, sizeof names);
    return strata_fail(ctx, STRATA_ERR_INVALID, "%s: the mesh has no face group '%s' (its groups: %s)", what, name,
                       names);
}

static int attr_on(const strata_attr *a, size_t i) {
    return a->type == STRATA_INT ? ((const int32_t *)a->data->data)[i] != 0 : ((const float *)a->data->data)[i] != 0;
}

static int mask_on(const void *mask, strata_attr_type type, size_t i) {
    return type == STRATA_INT ? ((const int32_t *)mask)[i] > 0.5 : ((const float *)mask)[i] > 0.5f;
}

strata_status strata_mesh_select(strata_context *ctx, const strata_geo *mesh, const strata_select_opts *o,
                                 strata_geo **out) {
    *out = NULL;
    const char *what = o->invert ? "delete" : "select";
    if (mesh->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: needs a mesh", what);
    if (o->ngroups == 0 && !o->mask)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: give a group, a mask (where) or both", what);
    const size_t nf = mesh->nfaces, np = mesh->npoints;
    int per_point = 0;
    if (o->mask) {
        if (o->per_point != 1 && o->mask_n == nf) per_point = 0;
        else if (o->per_point != 0 && o->mask_n == np) per_point = 1;
        else if (o->per_point == 1)
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: the mask is read per point (points is given) but has %zu values; the mesh has %zu "
                               "points",
                               what, o->mask_n, np);
        else
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: the mask has %zu values; the mesh has %zu faces and %zu points (give one value "
                               "per face or one per point)",
                               what, o->mask_n, nf, np);
    }
    const strata_attr *stack[8], **groups = stack;
    if (o->ngroups > 8) {
        groups = strata_malloc(o->ngroups * sizeof *groups);
        if (!groups) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", what);
    }
    strata_status s = STRATA_OK;
    unsigned char *keep = NULL;
    for (size_t k = 0; k < o->ngroups; k++)
        if ((s = find_group(ctx, mesh, o->groups[k], what, &groups[k]))) goto done;
    keep = strata_malloc(nf ? nf : 1);
    if (!keep) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for %zu faces", what, nf);
        goto done;
    }
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    for (size_t f = 0; f < nf; f++) {
        if ((f & 0xffff) == 0xffff && (s = strata_check_stop(ctx, what))) goto done;
        int match = o->ngroups == 0;
        for (size_t k = 0; k < o->ngroups && !match; k++) match = attr_on(groups[k], f);
        if (match && o->mask) {
            if (!per_point) {
                match = mask_on(o->mask, o->mask_type, f);
            } else {
                int any = 0, all = 1;
                for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
                    int on = mask_on(o->mask, o->mask_type, cp[c]);
                    any |= on;
                    all &= on;
                }
                match = o->any_point ? any : all;
            }
        }
        keep[f] = (unsigned char)(o->invert ? !match : match);
    }
    s = strata_mesh_keep_faces(ctx, mesh, keep, what, out);
done:
    strata_free(keep);
    if (groups != stack) strata_free(groups);
    return s;
}

strata_status strata_mesh_group_mask(strata_context *ctx, const strata_geo *mesh, const char *name,
                                     strata_buffer **out) {
    *out = NULL;
    if (mesh->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "group_mask: needs a mesh");
    const strata_attr *grp;
    strata_status s = find_group(ctx, mesh, name, "group_mask", &grp);
    if (s) return s;
    strata_buffer *b = strata_buffer_new((mesh->npoints ? mesh->npoints : 1) * sizeof(float));
    if (!b) return strata_fail(ctx, STRATA_ERR_NOMEM, "group_mask: out of memory for %zu points", mesh->npoints);
    float *m = b->data;
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    for (size_t f = 0; f < mesh->nfaces; f++) {
        if ((f & 0xffff) == 0xffff && (s = strata_check_stop(ctx, "group_mask"))) {
            strata_buffer_release(b);
            return s;
        }
        if (attr_on(grp, f))
            for (uint32_t c = fs[f]; c < fs[f + 1]; c++) m[cp[c]] = 1.0f;
    }
    *out = b;
    return STRATA_OK;
}
