/*
 * strata geometry data model: one struct serves meshes, point clouds and
 * curves (Houdini's model: points, primitives, vertices, detail).
 *
 *  - points: npoints; the point attribute "P" (float x3) always exists.
 *  - faces (meshes only): polygons with 3 or more corners. Corner c of the mesh
 *    belongs to face f when face_start[f] <= c < face_start[f+1];
 *    corner_point[c] is its point. Corners are Houdini's "vertices".
 *  - curves: the points in order; `closed` says whether the last joins the first.
 *  - attributes: named, typed (float32 or int32, 1-4 components) on points,
 *    vertices (corners), faces or the whole geometry (detail).
 *  - face groups are int face attributes named "group:<name>" (0 or 1).
 *
 * Values, not mutation: every operation returns a new object. Topology and
 * attribute arrays are strata_buffers shared copy-on-write between objects,
 * so a clone is cheap and changing one attribute of the clone copies only it.
 */
#ifndef STRATA_GEO_H
#define STRATA_GEO_H

#include "core/core.h"
#include <string.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum strata_geo_kind { STRATA_MESH = 0, STRATA_POINTS = 1, STRATA_CURVE = 2 } strata_geo_kind;

typedef enum strata_attr_class {
    STRATA_POINT = 0,
    STRATA_VERTEX = 1,
    STRATA_FACE = 2,
    STRATA_DETAIL = 3
} strata_attr_class;

typedef enum strata_attr_type { STRATA_FLOAT = 0, STRATA_INT = 1 } strata_attr_type;

#define STRATA_ATTR_NAME_MAX 64

typedef struct strata_attr {
    char name[STRATA_ATTR_NAME_MAX];
    strata_attr_class cls;
    strata_attr_type type;
    int components;       /* 1..4 */
    strata_buffer *data;  /* count(cls) * components * 4 bytes */
} strata_attr;

typedef struct strata_geo {
    long refcount;
    strata_geo_kind kind;
    int closed;                /* curves */
    size_t npoints;
    size_t nfaces;
    size_t ncorners;
    strata_buffer *face_start;   /* uint32[nfaces + 1], NULL when nfaces == 0 */
    strata_buffer *corner_point; /* uint32[ncorners] */
    size_t nattrs;
    size_t cap_attrs;
    strata_attr *attrs;
} strata_geo;

/* New empty geometry of a kind with npoints points (P zeroed). NULL on OOM. */
strata_geo *strata_geo_new(strata_geo_kind kind, size_t npoints);
strata_geo *strata_geo_retain(strata_geo *g);
void strata_geo_release(strata_geo *g);
/* Shallow copy: shares every buffer (copy-on-write). NULL on OOM. */
strata_geo *strata_geo_clone(const strata_geo *g);

/* Number of elements of an attribute class (detail: 1). */
size_t strata_geo_count(const strata_geo *g, strata_attr_class cls);

/* Sets the faces of a mesh: nfaces faces, face_start (nfaces+1 entries, may be
 * NULL meaning "all triangles"), corner_point (point indices). Copies the arrays.
 * Validates indices < npoints and sizes >= 3. Drops existing vertex/face attributes. */
strata_status strata_geo_set_faces(strata_context *ctx, strata_geo *g, size_t nfaces,
                                   const uint32_t *face_start, const uint32_t *corner_point,
                                   size_t ncorners);
/* Builds a triangle mesh from arrays (P: 3*npoints floats, tris: 3*ntris). */
strata_status strata_mesh_from_triangles(strata_context *ctx, const float *P, size_t npoints,
                                         const uint32_t *tris, size_t ntris, strata_geo **out);

static inline const uint32_t *strata_geo_face_start(const strata_geo *g) {
    return g->face_start ? (const uint32_t *)g->face_start->data : NULL;
}
static inline const uint32_t *strata_geo_corners(const strata_geo *g) {
    return g->corner_point ? (const uint32_t *)g->corner_point->data : NULL;
}
static inline unsigned strata_geo_face_size(const strata_geo *g, size_t f) {
    const uint32_t *s = strata_geo_face_start(g);
    return s[f + 1] - s[f];
}
/* 1 when every face is a triangle. */
int strata_geo_all_triangles(const strata_geo *g);
/* A triangulated copy (fan triangulation of quads / polygons; attributes kept:
 * vertex attributes follow their corners, face attributes are copied to each triangle). */
strata_status strata_geo_triangulate(strata_context *ctx, const strata_geo *g, strata_geo **out);

/* ---- attributes ---- */
/* Finds an attribute (NULL when absent). */
const strata_attr *strata_geo_find(const strata_geo *g, strata_attr_class cls, const char *name);
/* Finds by name in any class (point, vertex, face, detail order). */
const strata_attr *strata_geo_find_any(const strata_geo *g, const char *name);
/* Adds (or replaces, when type/components differ) an attribute and returns its
 * data for writing (unique, zero-filled when new). NULL + error on failure. */
void *strata_geo_add(strata_context *ctx, strata_geo *g, strata_attr_class cls, const char *name,
                     strata_attr_type type, int components);
/* Writable data of an existing attribute (copy-on-write). NULL if absent / OOM. */
void *strata_geo_write(strata_geo *g, strata_attr_class cls, const char *name);
/* Attaches a buffer (retained) as an attribute; checks its size. */
strata_status strata_geo_set_buffer(strata_context *ctx, strata_geo *g, strata_attr_class cls,
                                    const char *name, strata_attr_type type, int components,
                                    strata_buffer *buf);
int strata_geo_remove(strata_geo *g, strata_attr_class cls, const char *name);

static inline const float *strata_geo_P(const strata_geo *g) {
    const strata_attr *a = strata_geo_find(g, STRATA_POINT, "P");
    return a ? (const float *)a->data->data : NULL;
}
float *strata_geo_P_write(strata_geo *g);

const char *strata_attr_class_name(strata_attr_class cls);
int strata_attr_class_parse(const char *s, strata_attr_class *out);

/* ---- derived data ---- */
/* Area-weighted point normals into point attribute "N" (float x3). */
strata_status strata_geo_compute_normals(strata_context *ctx, strata_geo *g);
/* The point normals of g: its float x3 "N" when it has one, else normals
 * computed on a copy, which *tmp holds (release it after use; NULL when
 * g's own were used). */
strata_status strata_geo_point_normals(strata_context *ctx, const strata_geo *g, strata_geo **tmp, const float **N);
/* Axis-aligned bounds of P. Empty geometry: min > max. */
void strata_geo_bounds(const strata_geo *g, float min[3], float max[3]);
/* 1 when any P (or any float attribute when all_attrs) is NaN or Inf. */
int strata_geo_has_nonfinite(const strata_geo *g, int all_attrs);
/* Counts edges used by exactly one face (open) and by more than two (non-manifold),
 * and orientation conflicts (an edge used twice in the same direction). */
typedef struct strata_edge_report {
    size_t edges, open_edges, nonmanifold_edges, misoriented_edges;
    uint32_t first_open[2];  /* point indices of one open edge, for messages */
} strata_edge_report;
strata_status strata_geo_edge_report(strata_context *ctx, const strata_geo *g, strata_edge_report *out);
/* The closest point on triangle abc to p, in double (Ericson, "Real-Time
 * Collision Detection", 2005, section 5.1.5: by Voronoi regions). A
 * degenerate triangle gives a. */
void strata_closest_on_triangle_d(const double p[3], const double a[3], const double b[3], const double c[3],
                                  double out[3]);
/* The canonical order of two points by their position bits (x, then y, then
 * z): two triangles sharing an edge - by index, or only by position - agree
 * on it, so a point cut on the edge comes out bit for bit the same in both
 * (tiles and regional carving cut this way). */
static inline int strata_pos_bits_less(const float *a, const float *b) {
    for (int c = 0; c < 3; c++) {
        uint32_t x, y;
        memcpy(&x, a + c, 4);
        memcpy(&y, b + c, 4);
        if (x != y) return x < y;
    }
    return 0;
}
/* |(b - a) x (c - a)|^2 of points a, b, c of P (3 floats each), in double:
 * four times the squared area, for comparing triangles. */
static inline double strata_tri_area2(const float *P, uint32_t a, uint32_t b, uint32_t c) {
    const float *p = P + 3 * (size_t)a, *q = P + 3 * (size_t)b, *r = P + 3 * (size_t)c;
    double u[3], v[3];
    for (int k = 0; k < 3; k++) { u[k] = (double)q[k] - p[k]; v[k] = (double)r[k] - p[k]; }
    double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
    return x * x + y * y + z * z;
}
/* Signed volume of a closed triangle/polygon mesh (divergence theorem). */
double strata_geo_signed_volume(const strata_geo *g);
/* Content hash (XXH64): kind, counts, topology, and every attribute (sorted by
 * class, name), written to *out. Fails (STRATA_ERR_NOMEM, STRATA_ERR_INVALID,
 * message in ctx, *out = 0) instead of returning a hash that could be real. */
strata_status strata_geo_hash(strata_context *ctx, const strata_geo *g, uint64_t *out);

/* ---- operations written here (one file each under runtime/geo/) ---- */
typedef struct strata_grid_opts {
    float size[2];   /* metres in X and Z */
    int cells[2];    /* cells in X and Z */
    float center[3];
} strata_grid_opts;
/* A grid of quads split into triangles in the XZ plane (+Y up), with point "uv"
 * from (0,0) to (1,1) and "N" = +Y. */
strata_status strata_grid(strata_context *ctx, const strata_grid_opts *o, strata_geo **out);

typedef struct strata_extrude_opts {
    float depth;  /* metres below the lowest point of the surface (up: above the highest) */
    int up;       /* 1: the solid lies above the surface (a slab over a tunnel's floor) */
} strata_extrude_opts;
/* Extrudes an open surface (height field style) downward (or, with up,
 * upward) into a closed, consistently oriented solid. Adds face int attribute "group:top", "group:walls",
 * "group:bottom". */
strata_status strata_extrude(strata_context *ctx, const strata_geo *surface,
                             const strata_extrude_opts *o, strata_geo **out);

#ifdef __cplusplus
}
#endif
#endif
