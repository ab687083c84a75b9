/*
 * Curves: validation, length, smoothing, resampling, rotation-minimising
 * frames, profiles and sweeps (report 3.1: "target geometry is created by
 * sweeping curves ... the path widens in places").
 *
 * A curve is a strata_geo of kind STRATA_CURVE: ordered points, `closed` when
 * the last point joins the first, and point attributes. Attributes the curve
 * operations read:
 *   - "width" (float, 1 component): a scale factor on the profile's x (across
 *     the path) at that point; default 1. A profile_flat{width = 8} swept along a
 *     path whose width is 1.5 somewhere is 12 m wide there.
 *   - "tilt" (float, 1 component): degrees the profile turns about the path's
 *     tangent, right-hand rule with the thumb along the direction of travel:
 *     positive tilt lowers the right side (banks into a right turn); default 0.
 *
 * Every function returns a new object (owned by the caller, release with
 * strata_geo_release) and leaves its inputs unchanged. Every fallible call
 * returns a strata_status and records a message with strata_fail.
 *
 * Validation (strata_curve_check), applied by every operation here: at least 2
 * points (3 when closed), finite coordinates, and no zero-length segment: two
 * consecutive points closer than STRATA_CURVE_MIN_SEGMENT_M are an error naming
 * both points (numbered from 1), never silently dropped - a duplicated point is
 * usually a mistake in the recipe and dropping it would shift every later index.
 */
#ifndef STRATA_CURVE_H
#define STRATA_CURVE_H

#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Consecutive points closer than this (metres) make a zero-length segment. */
#define STRATA_CURVE_MIN_SEGMENT_M 1e-6

/* Checks that c is a usable curve (see above). `what` names the caller in the
 * message ("sweep: path: points 3 and 4 coincide ..."). */
strata_status strata_curve_check(strata_context *ctx, const strata_geo *c, const char *what);

/* Length in metres of the polyline (with the closing segment when closed). */
strata_status strata_curve_length(strata_context *ctx, const strata_geo *c, double *out_m);

/* Copies every point attribute of src except "P" onto dst (which must have
 * npoints_dst points), interpolated: dst point k gets the value between src
 * points seg[k] and seg[k] + 1 (wrapping to 0 on closed curves) at fraction
 * t[k] in [0, 1]. Float attributes are interpolated linearly, int attributes
 * take the nearer point's value. Detail attributes are copied. */
strata_status strata_curve_copy_attrs(strata_context *ctx, const strata_geo *src, strata_geo *dst,
                                      const uint32_t *seg, const float *t);

typedef enum strata_smooth_method {
    /* Centripetal Catmull-Rom (alpha 0.5): passes through every point; no cusps
     * or self-intersections within a span however unevenly the points are spaced
     * (Yuksel, Schaefer, Keyser, "Parameterization and applications of
     * Catmull-Rom curves", CAD 2011). */
    STRATA_SMOOTH_CATMULL_ROM = 0,
    /* The points are a control polygon: a uniform cubic B-spline, evaluated span
     * by span as a chain of cubic Bezier segments (Boehm's conversion). C2, stays
     * inside the control polygon's convex hull, does not pass through interior
     * points; open curves keep their end points (reflected phantom points). */
    STRATA_SMOOTH_BEZIER = 1
} strata_smooth_method;

typedef struct strata_smooth_opts {
    strata_smooth_method method;
    int segments;  /* output segments per input span; 0 means 8; at most 1024 */
} strata_smooth_opts;

/* A dense polyline following the smooth curve through (Catmull-Rom) or near
 * (Bezier) the points of c. Open: spans * segments + 1 points, closed:
 * spans * segments; the output point at the start of span i is output point
 * i * segments. Point attributes are interpolated linearly within each span
 * (so a width never overshoots the values it was given); int attributes come
 * from the nearer control point. */
strata_status strata_curve_smooth(strata_context *ctx, const strata_geo *c, const strata_smooth_opts *o,
                                  strata_geo **out);

/* Points evenly spaced by arc length, about spacing_m apart: the count is
 * round(length / spacing_m) segments (at least 1; at least 3 points when
 * closed), so the real spacing is length / count and an open curve keeps both
 * end points exactly. Attributes are interpolated linearly by arc length.
 * Refuses more than 2^26 output points. */
strata_status strata_curve_resample(strata_context *ctx, const strata_geo *c, double spacing_m, strata_geo **out);

/* Rotation-minimising frames at every point by the double reflection method
 * (Wang, Juettler, Zheng, Liu, "Computation of rotation minimizing frames",
 * ACM TOG 27(1), 2008). frames gets 9 doubles per point: tangent T, up U,
 * right R = T x U (unit vectors). The tangent at an interior point bisects its
 * two segments. The first up is world +Y made perpendicular to T (+X when T is
 * vertical), so flat profiles lie flat. On closed curves the residual twist
 * after going round is spread evenly by arc length so the seam closes.
 * Errors when the curve turns back on itself (a 180 degree corner). The tilt
 * attribute is not applied here. frames holds 9 * c->npoints doubles. */
strata_status strata_curve_frames(strata_context *ctx, const strata_geo *c, double *frames);

/* ---- profiles: curves in their own plane, x across (right), y up, z ignored ---- */

/* Checks a profile: a valid curve whose segments do not cross (O(n^2) tests;
 * the message names the two crossing segments, numbered from 1: segment k joins
 * points k and k + 1), and a closed profile encloses a non-zero area. */
strata_status strata_profile_check(strata_context *ctx, const strata_geo *profile);

/* A flat strip from x = -width/2 (left) to +width/2 (right), y = 0, in
 * `segments` pieces (0 means 1). Open. */
strata_status strata_profile_flat(strata_context *ctx, double width, int segments, strata_geo **out);
/* A flat floor of `width` with a sloped bank each side rising bank_height over
 * bank_width (horizontal) outward: 4 points, left to right. Open. */
strata_status strata_profile_u(strata_context *ctx, double width, double bank_height, double bank_width,
                               strata_geo **out);
/* A closed circle of `segments` points (>= 3), counter-clockwise, starting at
 * the bottom (so a tube's UV seam is underneath). */
strata_status strata_profile_circle(strata_context *ctx, double radius, int segments, strata_geo **out);
/* A closed arch cross-section: the band between an outer half ellipse (half
 * width width/2, height `height`, feet at y = 0) and an inner one `thickness`
 * smaller, each arc in `segments` pieces; 2 * (segments + 1) points. Sweeps
 * into a solid. 0 < thickness < min(width/2, height). */
strata_status strata_profile_arch(strata_context *ctx, double width, double height, double thickness,
                                  int segments, strata_geo **out);

/* ---- sweep ---- */
typedef struct strata_sweep_opts {
    int caps;  /* close the ends of a closed profile swept along an open path */
} strata_sweep_opts;

/* Sweeps profile along path with rotation-minimising frames
 * (strata_curve_frames), the path's width and tilt applied per point.
 * Result: a triangle mesh, one ring of profile points per path point (points
 * shared across seams, so closed results are watertight), vertex "uv"
 * (u across the profile 0..1 by profile arc length, v along the path = arc
 * length in metres; caps: the profile's own x, y in metres), point "N", and
 * int face groups "group:side" and "group:caps".
 * Orientation: an open profile's faces face its left-hand side seen in the
 * profile plane (a strip drawn left to right faces up); a closed profile's
 * faces face out whichever way it winds. Closed profile + caps + open path =
 * a closed solid (caps by ear clipping); closed path + closed profile = a
 * torus-like closed solid (caps ignored). The path's points are used as they
 * are: smooth or resample it first for a smooth surface. */
strata_status strata_curve_sweep(strata_context *ctx, const strata_geo *path, const strata_geo *profile,
                                 const strata_sweep_opts *o, strata_geo **out);

#ifdef __cplusplus
}
#endif
#endif
