-- The game mesh (report chapter 5; runtime/lua/l_game.c): reduction to a
-- triangle budget and UVs per source, smoothed on the dense mesh and carried
-- to the reduced one.
local R = require "strata.registry"
local core = require "strata.core"
require "strata.ops_noise" -- the point_mask type (weight)

R.op {
  kind = "Mesh", name = "reduce",
  summary = "Reduces a mesh to a triangle budget by quadric error edge collapses, weighted by a per-point importance.",
  doc = [[Give `target` (triangles) or `ratio` (the fraction to keep). Each step
removes a point onto a neighbour (a half-edge collapse), cheapest first: the
cost is the quadric error (Garland & Heckbert 1997: the mean squared distance
to the planes of the faces merged so far, in square metres) times the larger
`weight` of the two points, so a weight of 10 near a path keeps about
sqrt(10) times more detail there. Surviving points keep their positions and
every point attribute bit for bit; surviving faces keep their face attributes
(`source`, `group:*`); vertex (corner) attributes are dropped with a warning
(carry UVs with `lo:transfer_uvs(hi)`).

No collapse flips a face (turns it by more than 90 degrees), leaves a face
with no area, or breaks the link condition (so the result stays manifold with
the input's topology: no holes closed or opened). `keep_boundary` keeps every
point on an open edge where it is (a level's border, a tile's seam: tiles then
still meet). `keep_groups` lets a point on a border between faces of different
`source` or `group:*` values move only along that border, onto a border
point, so sources, tunnel mouths and group outlines stay put; corners where
three groups meet never move. `max_error` stops before any collapse whose
error passes it (the target may then not be met: the report says so).

A non-manifold input (an edge shared by more than two faces) is refused with
that edge's points. Polygons are triangulated first. The collapses run in
passes on flat arrays (see docs/internals.md); the result does not depend on
the thread count.

`prepass`, the report's two PolyReduce passes: first an unweighted reduction
to that fraction of the faces, then the weighted one to the target.]],
  options = {
    { "target", "integer", min = 1, doc = "triangles to keep (or give ratio)" },
    { "ratio", "number", gt = 0, max = 1, doc = "fraction of the triangles to keep (when target is not given)" },
    { "weight", "point_mask", doc = "per-point importance >= 0 (a strata.Array or a float point attribute name); the cost is scaled by it (default 1)" },
    { "keep_boundary", "boolean", true, doc = "points on open edges never move or go" },
    { "keep_groups", "boolean", true, doc = "points on a border between different `source` / `group:*` faces only slide along it" },
    { "max_error", "number", 0, min = 0, unit = "m", doc = "no collapse with a larger error (the square root of the quadric error); 0: no limit" },
    { "prepass", "number", gt = 0, lt = 1, doc = "first an unweighted reduction to this fraction of the faces (the report's cheap 50 % pass)" },
    { "measure", "boolean", true, doc = "measure the Hausdorff distance between input and output (on the points plus one sample per input triangle)" },
  },
  check = function(o)
    if o.target == nil and o.ratio == nil then return "give target (triangles) or ratio (a fraction)" end
    if o.target ~= nil and o.ratio ~= nil then return "give target or ratio, not both" end
  end,
  returns = {
    { "Mesh", "the reduced mesh" },
    { "table", "report {faces_before, faces_after, points_before, points_after, max_error, passes, stopped_by_error, hausdorff, hausdorff_in_to_out, hausdorff_out_to_in, mean_distance, hausdorff_relative}: metres; hausdorff_relative is a fraction of the input's bounding-box diagonal" },
  },
  example = 'local lo, r = dense:reduce { target = 50000, weight = near_path * 9 + 1 }',
  lua = function(m, o)
    local lo, rep
    if not o.prepass then
      lo, rep = core._reduce(m, o)
    else
      -- the prepass keeps points bit for bit, so an Array weight rides along
      -- as a temporary point attribute and is read back on the smaller mesh
      local faces = m:face_count()
      local want = o.target or math.max(1, math.floor(o.ratio * faces + 0.5))
      local tmp, w, src = "__reduce_weight", o.weight, m
      if core.typeof(w) == "Array" then src, w = m:set(tmp, w), tmp end
      local half, r1 = core._reduce(src, { target = math.max(want, math.floor(o.prepass * faces + 0.5)),
        keep_boundary = o.keep_boundary, keep_groups = o.keep_groups, max_error = o.max_error })
      lo, rep = core._reduce(half, { target = want, weight = w, keep_boundary = o.keep_boundary,
        keep_groups = o.keep_groups, max_error = o.max_error })
      if src ~= m then lo = lo:remove(tmp) end
      rep.faces_before, rep.points_before = r1.faces_before, r1.points_before
      rep.passes = r1.passes + rep.passes
      rep.max_error = math.max(r1.max_error, rep.max_error)
    end
    if o.measure then
      core._hausdorff(m, lo, rep)
      rep.hausdorff_in_to_out, rep.hausdorff_out_to_in = rep.hausdorff_a_to_b, rep.hausdorff_b_to_a
      rep.hausdorff_a_to_b, rep.hausdorff_b_to_a = nil, nil
    end
    return lo, rep
  end,
}
