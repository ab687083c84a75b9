/*
 * Editing geometry without point loops: affine transforms, curve slices, face
 * selection by group or mask, and face groups as point masks (the operations
 * a new recipe writer missed, issue 10). Lua: lua/strata/ops_edit.lua.
 *
 * As everywhere in runtime/geo, inputs are never changed (strata_geo_transform
 * works on a geometry the caller owns alone, normally a fresh clone) and every
 * fallible call returns a strata_status with a message recorded by strata_fail.
 * Messages start with the operation's name ("transform: ", "slice: ",
 * "select: ", "delete: ", "group_mask: ").
 */
#ifndef STRATA_GEO_EDIT_H
#define STRATA_GEO_EDIT_H

#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- transform ---- */
typedef struct strata_transform_opts {
    double translate[3];  /* metres */
    double rotate[3];     /* degrees about X, Y, Z, right-handed, applied X then Y then Z */
    double scale[3];      /* factors; none may be 0; an odd number of negative ones mirrors */
    double pivot[3];      /* scale and rotation happen about this point */
    const char *order;    /* "srt" (Houdini's default) or another order of s, r, t; NULL = "srt" */
} strata_transform_opts;

/* The affine map as m[r][0..2] (linear part) and m[r][3] (translation), so
 * p' = M p for column vectors: p' = Order(p - pivot) + pivot, where Order
 * applies scale, rotation and translation in the order given ("srt": scale,
 * then rotate, then translate). Fails on a bad order string or a scale
 * component of 0. */
strata_status strata_transform_matrix(strata_context *ctx, const strata_transform_opts *o, double m[3][4]);

/* Transforms g in place (its buffers are copied on write, so g is normally a
 * clone the caller just made): P by the map (in double, stored as float);
 * point "N" and vertex "N" (float x3) by the inverse transpose of the linear
 * part, renormalised (zero normals stay zero). When the determinant is
 * negative (a mirror) every face's corners are reversed (the first corner
 * stays first, vertex attributes follow their corners), so an outward closed
 * mesh stays outward and its signed volume positive. Other attributes are
 * unchanged. Fails, leaving g partly transformed, when a point would leave
 * the float range. */
strata_status strata_geo_transform(strata_context *ctx, strata_geo *g, const strata_transform_opts *o);

/* ---- curve slices ---- */
typedef enum strata_slice_by { STRATA_SLICE_INDEX = 0, STRATA_SLICE_LENGTH = 1 } strata_slice_by;

/* An open curve holding the part of curve c from `from` to `to`:
 *  - by index: point numbers from 1 (inclusive at both ends; whole numbers);
 *    point attributes are copied;
 *  - by length: metres of arc length from the first point; the end points are
 *    interpolated on their segments (float point attributes linearly, int ones
 *    from the nearer point) and original points closer than
 *    STRATA_CURVE_MIN_SEGMENT_M to an end are left out (no zero-length segment).
 * Open curves need from < to. On a closed curve from > to goes through the
 * seam (last point to first). The result has at least 2 points; detail
 * attributes are copied. Out-of-range values are errors naming the curve's
 * point count or length. */
strata_status strata_curve_slice(strata_context *ctx, const strata_geo *c, strata_slice_by by, double from,
                                 double to, strata_geo **out);

/* ---- face selection ---- */
typedef struct strata_select_opts {
    const char *const *groups; /* face group names (without "group:"), ngroups of them; a face in any */
    size_t ngroups;            /* 0: no group condition */
    const void *mask;          /* NULL: no mask condition; else mask_n values of mask_type, 1 component */
    strata_attr_type mask_type;
    size_t mask_n;             /* nfaces (per face) or npoints (per point) */
    int per_point;             /* -1: by size (per face when mask_n == nfaces), 0: per face, 1: per point */
    int any_point;             /* per point: a face matches when any (1) / all (0) of its points are > 0.5 */
    int invert;                /* 1: keep the faces that do NOT match (delete) */
} strata_select_opts;

/* Keeps the faces that match every given condition (in one of the groups;
 * mask > 0.5) - or, with invert, the others - and the points they use, in
 * their order; every attribute follows. At least one condition is needed. An
 * unknown group is an error listing the mesh's groups. Group attributes may
 * be int or float (nonzero = in). Keeping no face gives an empty mesh. */
strata_status strata_mesh_select(strata_context *ctx, const strata_geo *mesh, const strata_select_opts *o,
                                 strata_geo **out);

/* A float buffer of npoints values: 1 for points used by a face of group
 * `name` (face attribute "group:<name>", nonzero), 0 elsewhere. */
strata_status strata_mesh_group_mask(strata_context *ctx, const strata_geo *mesh, const char *name,
                                     strata_buffer **out);

/* Writes the mesh's face group names (comma separated, in attribute order, or
 * "none") into buf, truncated to size bytes. For messages. */
void strata_mesh_group_names(const strata_geo *mesh, char *buf, size_t size);

#ifdef __cplusplus
}
#endif
#endif
