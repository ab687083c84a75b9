-- Attribute maths over the mesh (report chapter 6; runtime/lua/l_attr.c,
-- runtime/geo/attr_ops.c): smoothing over the edges, signed mean curvature,
-- slope and height, the inputs of the mask chain that the Array maths does not
-- cover ("AO to the power 7, smoothed, times clamp(N.y, 0, 1), minus the walls").
local R = require "strata.registry"

R.lua_type["Mesh|Array"] = "strata.Mesh|strata.Array"

R.op {
  kind = "Mesh", name = "smooth_attr",
  summary = "Smooths a float point attribute (or an Array) over the mesh's edges: Jacobi sweeps of the umbrella Laplacian.",
  doc = [[Every iteration moves each point's value towards the mean of its edge
neighbours (the points it shares a polygon side with, each counted once, all
weighted alike: the uniform "umbrella" weights), every point reading the
previous iteration's values (a Jacobi sweep, so the result does not depend on
the point order or the thread count):
`v <- v + strength * (mean of the neighbours - v)`.
Points with no neighbour keep their value. Attributes with 1 to 4 float
components are smoothed per component (a vector is not renormalised).

- With a name: returns a copy of the mesh whose point attribute `out`
  (default: the same name, replaced) holds the smoothed values.
- With an Array (one element per point, e.g. `m:attr "ao" ^ 7`): returns a
  new Array, ready for more maths; with `out` it returns the mesh with the
  point attribute `out` instead.

Int attributes (ids, groups) are refused. About `iterations * strength` sets
the reach: the values spread over roughly `sqrt(iterations * strength)` edges.]],
  args = {
    { "attr", "point_mask", doc = "the float point attribute's name, or a float Array with one element per point" },
  },
  options = {
    { "iterations", "integer", 10, min = 0, max = 100000, doc = "smoothing sweeps (0 returns the values unchanged)" },
    { "strength", "number", 0.5, min = 0, max = 1, doc = "how far one sweep moves a value towards its neighbours' mean (1: all the way)" },
    { "out", "string", doc = "the point attribute to write; default: the attribute given by name (an Array without `out` gives an Array back)" },
  },
  returns = { { "Mesh|Array", "the mesh with the smoothed point attribute, or a new Array when given an Array and no `out`" } },
  example = 'local soft = m:smooth_attr(m:attr "ao" ^ 7, { iterations = 10 })',
}

R.op {
  kind = "Mesh", name = "curvature",
  summary = "Signed mean curvature per point in 1/m (cotangent Laplace-Beltrami, Meyer et al. 2003): + convex, - concave.",
  doc = [[H = |K| / 2 where K is the mean curvature normal of Meyer, Desbrun,
Schröder and Barr ("Discrete Differential-Geometry Operators for Triangulated
2-Manifolds", 2003): cotangent weights over each point's triangles, divided by
its mixed Voronoi area. The sign is that of K . N: **positive where the surface
is convex** (it bulges out along its normal: a hill top, a ridge, the lip of a
ledge, the outside of a sphere, +1/r), **negative where concave** (a crevice, a
gully, the foot of a wall); a plane gives 0 and a cylinder 1/(2r). N is the
point attribute `N` when the mesh has one (flip it and the sign flips), else
area-weighted normals. Polygons are fan-triangulated for the measure.

Points on an open edge (the rim of a terrain tile) get the one-sided estimate
K . N / 2 (the normal part of their half fan), so an open plane is 0 up to its
rim. Degenerate triangles add nothing, and cotangents are clamped to those of
1 and 179 degrees so that slivers cannot dominate. The values scale with
1 / size: threshold them in 1/m, or remap them (`:remap(-0.5, 0.5)`).
`smooth` runs that many `smooth_attr` sweeps (strength 0.5) on the result:
curvature of a noisy mesh is noisy.]],
  options = {
    { "name", "string", "curvature", doc = "the point attribute to write" },
    { "smooth", "integer", 0, min = 0, max = 100000, doc = "smoothing sweeps of the result (as smooth_attr, strength 0.5)" },
  },
  returns = {
    { "Mesh", "the mesh with the point attribute" },
    { "table", "report {min, max, mean, boundary_points}: 1/m, and the points on open edges" },
  },
  example = 'local m, rep = game:curvature { smooth = 2 }\nlocal ledges = m:attr("curvature"):remap(0.05, 0.3)',
}

R.op {
  kind = "Mesh", name = "slope",
  summary = "Per point: the angle in degrees between the normal and +Y (0 flat ground, 90 a wall, 180 a ceiling).",
  doc = [[Uses the point attribute `N` when present, else area-weighted normals. A
point with a zero normal gets 0. `m:slope():attr("slope"):remap(30, 50)` is 0
on walkable ground and 1 on steep rock.]],
  options = {
    { "name", "string", "slope", doc = "the point attribute to write" },
  },
  returns = { { "Mesh", "the mesh with the point attribute (degrees)" } },
  example = 'local walls = m:slope():attr("slope"):remap(50, 70)',
}

R.op {
  kind = "Mesh", name = "height",
  summary = "Per point: P.y remapped to [0, 1] over [min, max] (defaults: the mesh's Y bounds), clamped.",
  doc = [[0 at or below `min`, 1 at or above `max`, linear between. With the
defaults a flat mesh (no height range) gets 0 everywhere; an explicit range
needs max > min.]],
  options = {
    { "name", "string", "height", doc = "the point attribute to write" },
    { "min", "number", unit = "m", default_doc = "the lowest P.y", doc = "the height that maps to 0" },
    { "max", "number", unit = "m", default_doc = "the highest P.y", doc = "the height that maps to 1" },
  },
  returns = { { "Mesh", "the mesh with the point attribute in [0, 1]" } },
  example = 'local snow = m:height { min = 40 }:attr("height")',
}
