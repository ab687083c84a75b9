-- Curves, profiles and sweeps (runtime/lua/l_curve.c, runtime/geo/curve.h).
-- Report 3.1: paths, tunnels and arches are made by sweeping a cross-section
-- (a profile) along a curve.
local R = require "strata.registry"

-- C limits the declarations quote: strata_smooth_opts.segments (curve.h) and
-- the profiles' segment counts (runtime/geo/profile.c)
local SMOOTH_MAX_SEGMENTS = 1024
local PROFILE_MAX_SEGMENTS = 4096

-- what every curve operation checks (strata_curve_check), quoted in each doc
local CURVE_RULES = [[A curve needs 2 points (3 when closed) with finite coordinates. Consecutive
points closer than 1 micrometre are an error naming both points ("points 2 and 3
coincide (zero-length segment 2); remove the duplicate point"), not silently
dropped, since dropping would renumber every later point. Errors carry the
recipe's file:line.]]

-- per-point attributes the sweep reads, which smooth and resample carry along
local WIDTH_TILT = [[**Per-point width and tilt.** Set them as point attributes with the generic
`set` (one number per point); they follow through `smooth` and `resample`,
interpolated linearly. `width` is a scale factor on the profile's x (default 1,
must be positive and finite), not metres: the profile carries the size, so a
`S.profile.flat{width = 8}` swept where the width is 1.5 is 12 m wide there.
`tilt` (degrees, default 0, finite) turns the profile about the path's tangent
by the right-hand rule with the thumb along the direction of travel: positive
tilt lowers the right side and raises the left (banks into a right turn).]]

local PROFILE_PLANE = [[A profile is any curve read in its own plane: x across the path (positive is
the traveller's right), y up; z is ignored.]]

R.op {
  kind = "Curve", name = "length",
  summary = "The curve's length in metres (with the closing segment when the curve is closed).",
  doc = "The length of the polyline through the points as they are (smooth first for the length of the smooth path).\n\n"
    .. CURVE_RULES,
  returns = { { "number", "length in metres" } },
  example = 'S.log("track: %.0f m", track:length())',
}

R.op {
  kind = "Curve", name = "smooth",
  summary = "A new, dense curve following the points smoothly: `segments` pieces per span (centripetal Catmull-Rom or a cubic B-spline).",
  doc = [[`"catmull-rom"` is centripetal (alpha 0.5, Yuksel et al. 2011): it passes
through every point, with no cusps or loops however unevenly the points are
spaced. `"bezier"` treats the points as a control polygon: a uniform cubic
B-spline evaluated as a chain of cubic Bezier segments; smoother (C2), stays
inside the polygon, passes near rather than through interior points. Open
curves keep their end points with either method; closed curves stay closed.
An open curve of n points gives (n - 1) * segments + 1 points, a closed one
n * segments; output point i * segments + 1 is the start of span i + 1.

Point attributes are interpolated linearly within each span (so a `width`
never overshoots the values it was given); int attributes come from the
nearer control point. The input is left as it was.

Only curves have `smooth`: on a mesh it is an error naming strata.Curve
(volumes have their own `v:smooth`).

]] .. CURVE_RULES,
  options = {
    { "method", "string", "catmull-rom", choices = { "catmull-rom", "bezier" },
      doc = "catmull-rom (centripetal: through every point) or bezier (a cubic B-spline: near the interior points, C2)" },
    { "segments", "integer", 8, min = 1, max = SMOOTH_MAX_SEGMENTS, doc = "output segments per input span" },
  },
  returns = { { "Curve", "the smooth curve (a new curve; open or closed as the input)" } },
  example = 'local path = S.curve { {0,0,0}, {20,0,30}, {60,5,40} }:smooth { segments = 16 }',
}

R.op {
  kind = "Curve", name = "resample",
  summary = "A new curve with evenly spaced points, about `spacing` metres apart by arc length.",
  doc = [[The count is the nearest whole number of `spacing`-long pieces (at least 1; at
least 3 points when closed), so the real spacing is `length / count` and an
open curve keeps both end points exactly. Attributes (`width`, `tilt`, masks)
are interpolated linearly by arc length. More than 2^26 output points is an
error. The input is left as it was.

]] .. CURVE_RULES,
  options = {
    { "spacing", "number", nil, required = true, gt = 0, unit = "m", doc = "the distance between points along the curve" },
  },
  returns = { { "Curve", "the resampled curve" } },
  example = 'local path = track:smooth { segments = 12 }:resample { spacing = 2 }',
}

R.op {
  kind = "Curve", name = "sweep",
  summary = "Sweeps a profile along the curve: a triangle mesh with `uv`, `N` and face groups `group:side` and `group:caps`.",
  doc = [[**What a sweep makes.** One ring of profile points per path point, placed in a
rotation-minimising frame (double reflection, Wang et al. 2008): no flips and
no twist the path does not ask for. The first frame's up is world +Y made
perpendicular to the path (+X when the path starts vertically), so a flat
profile lies flat; on a closed path the twist left over after going round is
spread evenly along it so the seam meets. The path's points are used as they
are, so smooth and resample it first. The mesh has:

- triangles (each quad split in two), points shared across seams;
- vertex `uv`: u across the profile 0..1 by its arc length, v along the path
  in metres (caps: the profile's own x, y in metres); point `N`;
- face groups `group:side` and `group:caps` (int face attributes, 0 or 1).

]] .. PROFILE_PLANE .. [[ Its segments must not cross (the error names the two
segments, numbered from 1: segment k joins points k and k + 1) and a closed
profile must enclose some area. The built-in profiles are `S.profile.flat`,
`S.profile.u`, `S.profile.circle` and `S.profile.arch`.

**Orientation.** An open profile drawn left to right faces up (its left-hand
side in the profile plane); a closed profile faces outward whichever way it
winds. A closed profile with `caps = true` on an open path is a closed solid
(caps by ear clipping, so concave profiles such as the arch are fine); a closed
path with a closed profile is a closed ring (a torus for a circle) and `caps`
is ignored, as it is for open profiles. `m:edges().closed` and
`m:signed_volume()` check the result.

]] .. WIDTH_TILT .. [[


**Errors.** A path that turns straight back on itself (a 180 degree corner),
a crossing profile, a non-positive or non-finite `width`, a non-finite `tilt`,
and a path or profile that is not a strata.Curve are errors with the recipe's
file:line. ]] .. CURVE_RULES,
  args = {
    { "profile", "Curve", doc = "the cross-section: a curve in its own plane, x across (right), y up" },
  },
  options = {
    { "caps", "boolean", false, doc = "close the ends of a closed profile swept along an open path (a solid)" },
  },
  returns = { { "Mesh", "the swept surface (triangles, vertex uv, point N, group:side, group:caps)" } },
  example = 'local road = path:sweep(S.profile.u { width = 8, bank_height = 1, bank_width = 2 })',
}

R.op {
  kind = "S.profile", name = "flat",
  summary = "An open, flat strip profile from x = -width/2 (left) to +width/2 (right) at y = 0.",
  doc = PROFILE_PLANE .. [[ Drawn left to right, so a swept strip faces up:
roads, paths and plateaus. `segments` + 1 points.]],
  options = {
    { "width", "number", 10, gt = 0, unit = "m", doc = "width of the strip" },
    { "segments", "integer", 1, min = 1, max = PROFILE_MAX_SEGMENTS, doc = "pieces across the strip" },
  },
  returns = { { "Curve", "the open profile" } },
  example = 'local plateau = path:sweep(S.profile.flat { width = 12, segments = 4 })',
}

R.op {
  kind = "S.profile", name = "u",
  summary = "An open 4-point profile: a flat floor `width` wide with a bank each side rising `bank_height` over `bank_width` outward.",
  doc = PROFILE_PLANE .. [[ Left to right: (-width/2 - bank_width, bank_height),
(-width/2, 0), (width/2, 0), (width/2 + bank_width, bank_height); swept, it
faces up: a sunken track with sloped sides.]],
  options = {
    { "width", "number", 10, gt = 0, unit = "m", doc = "width of the flat floor" },
    { "bank_height", "number", 2, gt = 0, unit = "m", doc = "how high each bank rises above the floor" },
    { "bank_width", "number", 3, gt = 0, unit = "m", doc = "how far each bank reaches outward (horizontally)" },
  },
  returns = { { "Curve", "the open profile" } },
  example = 'local track = path:sweep(S.profile.u { width = 8, bank_height = 1, bank_width = 2 })',
}

R.op {
  kind = "S.profile", name = "circle",
  summary = "A closed circle profile of `segments` points, starting at the bottom so a tube's UV seam is underneath.",
  doc = PROFILE_PLANE .. [[ Counter-clockwise; swept with `caps = true` along an
open path it makes a closed tube (a tunnel to subtract), along a closed path a
torus.]],
  options = {
    { "radius", "number", 1, gt = 0, unit = "m", doc = "radius" },
    { "segments", "integer", 16, min = 3, max = PROFILE_MAX_SEGMENTS, doc = "points around the circle" },
  },
  returns = { { "Curve", "the closed profile" } },
  example = 'local tunnel = path:sweep(S.profile.circle { radius = 4, segments = 24 }, { caps = true })',
}

R.op {
  kind = "S.profile", name = "arch",
  summary = "A closed arch cross-section: the band between an outer half ellipse and an inner one `thickness` smaller.",
  doc = PROFILE_PLANE .. [[ The outer half ellipse is `width` across the feet and
`height` high, feet at y = 0; the inner one is `thickness` smaller, each arc in
`segments` pieces (2 * (segments + 1) points). Swept with `caps = true` it is
a solid arch or tunnel lining. `thickness` must be less than half the width
and less than the height.]],
  options = {
    { "width", "number", 10, gt = 0, unit = "m", doc = "outer width across the feet" },
    { "height", "number", 6, gt = 0, unit = "m", doc = "outer height above the feet" },
    { "thickness", "number", 1, gt = 0, unit = "m", doc = "thickness of the band; less than width / 2 and height" },
    { "segments", "integer", 16, min = 2, max = PROFILE_MAX_SEGMENTS, doc = "pieces along each arc" },
  },
  check = function(o)
    if not (o.thickness < o.width / 2 and o.thickness < o.height) then
      return string.format("thickness (%g) must be less than half the width (%g) and the height (%g)",
        o.thickness, o.width / 2, o.height)
    end
  end,
  returns = { { "Curve", "the closed profile" } },
  example = 'local arch = S.curve { {-40,0,-5}, {-40,0,5} }:sweep(S.profile.arch { width = 22, height = 12, thickness = 3 }, { caps = true })',
}
