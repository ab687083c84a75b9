-- The game mesh (report chapter 5; runtime/lua/l_game.c): reduction to a
-- triangle budget and UVs per source, smoothed on the dense mesh and carried
-- to the reduced one.
local R = require "strata.registry"
local core = require "strata.core"

R.op {
  kind = "Mesh", name = "reduce",
  summary = "Reduces a mesh to a triangle budget by quadric error edge collapses, weighted by a per-point importance.",
  doc = [[Give `target` (triangles) or `ratio` (the fraction to keep). Each step
removes a point onto a neighbour (a half-edge collapse), cheapest first. The
cost is the quadric error (Garland & Heckbert 1997: the mean squared distance
of the kept point to the planes of the faces merged so far), or the removed
point's squared distance to the new faces when that is larger, plus
`regularize` times the squared edge length, times the area the two points
stand for, times the larger `weight` of the two. The density grows roughly
with the fourth root of the weight: 10 near a path gives about twice the
triangles per square metre there, 100 about four times (with `regularize`
the weight also acts on flat ground). Surviving points keep their
positions and every point attribute bit for bit; surviving faces keep their
face attributes (`source`, `group:*`); a vertex `uv` is kept per corner
(each corner keeps a uv its point had, on its own side of any seam); other
vertex (corner) attributes are dropped with a warning.

No collapse turns a face by more than about 75 degrees, leaves a face with no
area, makes a new sliver, folds a uv triangle, or breaks the link condition
(so the result stays manifold with the input's topology: no holes closed or
opened). `keep_boundary` keeps every
point on an open edge where it is (a tile's seam: tiles then still meet);
without it boundary points slide along the boundary, and its corners (turns
of more than 45 degrees) stay. `keep_groups` lets a point on a border between
faces of different `source` or `group:*` values, or on a uv seam, move only
along that border, onto a border point, so sources, tunnel mouths, group
outlines and uv charts stay put; corners where three groups meet never move. `max_error` stops before any collapse whose
error passes it (the target may then not be met: the report says so).

A non-manifold input (an edge shared by more than two faces) is refused with
that edge's points. Polygons are triangulated first. The collapses run in
passes on flat arrays (see docs/internals.md); the result does not depend on
the thread count.

`prepass`, the report's two PolyReduce passes: first an unweighted reduction
to that fraction of the faces, then the weighted one to the target.]],
  options = {
    { "target", "integer", min = 1, doc = "triangles to keep (or give ratio); the result has that many or one less (a collapse removes two), more only when no legal collapse is left (the report's target_met is false, with a warning)" },
    { "ratio", "number", gt = 0, max = 1, doc = "fraction of the triangles to keep (when target is not given)" },
    { "weight", "point_mask", doc = "per-point importance >= 0 (a strata.Array or a float point attribute name); the cost is scaled by it (default 1)" },
    { "keep_boundary", "boolean", true, doc = "points on open edges never move or go" },
    { "keep_groups", "boolean", true, doc = "points on a border between different `source` / `group:*` faces only slide along it" },
    { "max_error", "number", 0, min = 0, unit = "m", doc = "no collapse with a larger error (the square root of the quadric error); 0: no limit" },
    { "regularize", "number", 0, min = 0, doc = "adds this times the squared edge length (m^2) to every cost before the weight: evens out triangle sizes, and lets `weight` act on flat ground, where the quadric error alone is 0 (0.01: a 1 m edge costs like 0.1 m of error)" },
    { "prepass", "number", gt = 0, lt = 1, doc = "first an unweighted reduction to this fraction of the faces (the report's cheap 50 % pass)" },
    { "measure", "boolean", true, doc = "measure the Hausdorff distance between input and output (on the points plus one sample per input triangle)" },
  },
  check = function(o)
    if o.target == nil and o.ratio == nil then return "give target (triangles) or ratio (a fraction)" end
    if o.target ~= nil and o.ratio ~= nil then return "give target or ratio, not both" end
  end,
  returns = {
    { "Mesh", "the reduced mesh" },
    { "table", "report {faces_before, faces_after, points_before, points_after, max_error, passes, stopped_by_error, target_met, hausdorff, hausdorff_in_to_out, hausdorff_out_to_in, mean_distance, hausdorff_relative}: metres; hausdorff_relative is a fraction of the input's bounding-box diagonal" },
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
        keep_boundary = o.keep_boundary, keep_groups = o.keep_groups, max_error = o.max_error,
        regularize = o.regularize })
      lo, rep = core._reduce(half, { target = want, weight = w, keep_boundary = o.keep_boundary,
        keep_groups = o.keep_groups, max_error = o.max_error, regularize = o.regularize })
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

local surface = require "strata.ops_surface"
local MODES = { top = 0, shell = 1, source = 2 }

R.op {
  kind = "Mesh", name = "project_uvs",
  summary = "Gives every face UVs from the source surface that owns it: the terrain from above, tunnels and arches from their swept shells.",
  doc = [[`sources` has the form of `mesh:keep_sourced`'s, and each list entry may
add `mode` and `scale`: `{ {"terrain", ground, mode = "top"}, {"tunnel", tubes,
mode = "shell"} }`. A face belongs to the source whose face group
`group:<name>` it is in (keep_sourced makes them); with a single source and no
such group every face is that source's. Each point looks up the closest point
on the source's surfaces once:

- `"top"` (the default): world `(x, -z)` of that closest point, in metres
  times `scale`: the terrain seen from above, taken from the smooth input
  surface, so rock displaced over it keeps the ground's map;
- `"shell"`: the source's `uv` there (a sweep's: u 0..1 around the profile,
  v metres along the path), with u turned into metres across the profile, times
  `scale`, so the texture has the same density on every source;
- `"source"`: the source's `uv` there, as it is. Only for sources whose uv
  are continuous (a terrain's own grid uv): a point takes one closest point,
  so a source's own uv seams (a box's or a sphere's atlas) fold.

The result has a vertex (corner) `uv`: where two sources meet the corners are
split (a seam, never a band of stretched triangles), and a face of a closed
shell whose corners straddle the profile's u = 0 / 1 wrap is unwrapped by a
whole period, so the wrap is a seam too. A detail float `uv_source:<name>` per
source records its u period (0 when it does not wrap) for
`smooth_uvs` and `transfer_uvs`. Faces in no source's group take world
`(x, -z)`. Deterministic for any thread count.]],
  args = {
    { "sources", "table", doc = 'the sources: {{"terrain", mesh, mode = "top"}, {"tunnel", {m1, m2}, mode = "shell"}} or {terrain = mesh, ...}' },
  },
  options = {
    { "scale", "number", 1, gt = 0, doc = "uv units per metre for entries without their own scale (1: uv in metres)" },
  },
  returns = {
    { "Mesh", "the mesh with vertex uv" },
    { "table", "report {faces = {name = count}, unassigned, wrapped, seam_points}" },
  },
  example = 'local m = dense:project_uvs { { "terrain", ground, mode = "top" }, { "tunnel", l.subtract, mode = "shell" } }',
  lua = function(m, sources, o)
    local names, counts, meshes, extras = surface.parse_sources(sources, "mesh:project_uvs")
    local modes, scales, seen = {}, {}, {}
    for i, name in ipairs(names) do
      if seen[name] then core.error(string.format("mesh:project_uvs: source name '%s' is given twice", name)) end
      seen[name] = true
    end
    for i, x in ipairs(extras) do
      for k in pairs(x) do
        if k ~= "mode" and k ~= "scale" then
          core.error(string.format("mesh:project_uvs: source '%s': unknown key '%s' (known: mode, scale)", names[i], k))
        end
      end
      local mode = x.mode or "top"
      if MODES[mode] == nil then
        core.error(string.format('mesh:project_uvs: source \'%s\': mode must be "top", "shell" or "source", got %s',
          names[i], type(mode) == "string" and string.format("%q", mode) or tostring(mode)))
      end
      local sc = x.scale or o.scale
      if type(sc) ~= "number" or not (sc > 0) or sc == math.huge then
        core.error(string.format("mesh:project_uvs: source '%s': scale must be a number > 0, got %s", names[i],
          type(sc) == "string" and string.format("%q", sc) or tostring(sc)))
      end
      modes[i], scales[i] = MODES[mode], sc
    end
    local out, rep, per = core._project_uvs(m, names, counts, meshes, modes, scales)
    rep.faces = {}
    for i, name in ipairs(names) do rep.faces[name] = per[i] end
    return out, rep
  end,
}

R.op {
  kind = "Mesh", name = "smooth_uvs",
  summary = "Relaxes the UVs inside each chart (seams stay split), removing the stretch a projection leaves on slopes, shells and rock.",
  doc = [[Two steps, both per chart (the faces of one source; a seam splits corners).
A point `uv` (a grid's, a loaded file's) is taken as every corner's:

- `conformal = true` first solves a least-squares conformal map (Levy et al.,
  "Least Squares Conformal Maps", 2002) for every connected chart: as
  angle-keeping as the surface allows, so stretch goes to about 1 and the
  folds a closest-point projection makes at a shell's ends or sharp edges
  unfold. Two vertices per chart stay where the projection put them (the
  lowest and highest u + v), so the scale, place and winding stay the
  projection's. Conjugate gradients from the projection, at most
  `conformal_iterations` steps; cheap on an even mesh of tens of thousands of
  triangles, so run it before subdividing (subdivision carries uv).
- then `iterations` Jacobi steps move every free point's uv by `strength`
  towards the mean-value-weighted average of its neighbours' (Floater, "Mean
  value coordinates", 2003, from the 3D angles and edge lengths, so the map
  follows the surface). A point stays where it is when its corners carry
  different uv (a seam), when it is on an open edge, or when faces of
  different sources meet there.

Needs a `uv` (vertex, from `mesh:project_uvs`, or point); the conformal step
needs triangles (`mesh:triangulate()`). The report's `residual` says how far
the conformal solve got (the relative residual; it stops at 1e-7 or after
`conformal_iterations`). The result does not depend on the thread count.]],
  options = {
    { "iterations", "integer", 10, min = 0, max = 100000, doc = "Jacobi smoothing steps" },
    { "strength", "number", 0.5, min = 0, max = 1, doc = "how far each step moves a point towards its neighbours' average" },
    { "conformal", "boolean", false, doc = "first relax each chart to a least-squares conformal map" },
    { "conformal_iterations", "integer", 2000, min = 1, max = 1000000, doc = "conjugate gradient steps at most for the conformal map" },
  },
  returns = {
    { "Mesh", "the mesh with smoothed uv" },
    { "table", "report {charts, cg_iterations, residual} of the conformal step (0s without it)" },
  },
  example = 'local m = m:project_uvs(sources):smooth_uvs { conformal = true, iterations = 0 }',
}

R.op {
  kind = "Mesh", name = "transfer_uvs",
  summary = "Gives a reduced mesh the UVs of the dense mesh it came from, source by source (the report's double projection).",
  doc = [[Each corner of this mesh takes its uv from `hi`'s faces of the same source
(the `uv_source:<name>` details `project_uvs` leaves name them; without any,
all of `hi` is one source): from the dense triangle nearest to a point just
inside the corner's face, evaluated at the corner. So the UVs do not show the
reduced topology, no reduced triangle straddles a seam between sources, and a
face beside a shell's wrap seam reads its own side of it. A corner on a dense
point (reduction keeps points as they are) takes that point's uv exactly, so
corners of one point on one side of a seam share their uv and stay one vertex
in glTF. The report gives `far`, the corners farther than 1 m from the dense
faces they read, and `max_distance`.]],
  args = { { "hi", "Mesh", doc = "the dense mesh with uv (from project_uvs / smooth_uvs)" } },
  returns = {
    { "Mesh", "this mesh with vertex uv" },
    { "table", "report {faces, far, max_distance}" },
  },
  example = 'local game = lo:transfer_uvs(dense)',
}

R.op {
  kind = "Mesh", name = "uv_quality",
  summary = "UV stretch (median, 95th percentile, max) and flipped UV triangles, overall and per source, stored as detail attributes.",
  doc = [[Stretch is the ratio of the singular values of each triangle's uv -> surface
map (1: no distortion of shape; a uniform scale does not count). Flipped
counts triangles wound against their source's area-weighted majority, and
triangles with zero uv area. Per source (each `uv_source:<name>`, or every
face when there is none). The result carries detail floats
`uv_stretch_median`, `uv_stretch_p95`, `uv_stretch_max` and int `uv_flipped`
(the worst over the sources) for tools downstream, and a face int
`uv_folded`, 1 on the faces counted as flipped (to find or colour them).]],
  returns = {
    { "Mesh", "the mesh with the quality detail attributes" },
    { "table", "report {stretch_median, stretch_p95, stretch_max, flipped, faces, sources = {name = {...}}}" },
  },
  example = 'local m, q = game:uv_quality()\nS.log("uv stretch p95 %.2f, %d flipped", q.stretch_p95, q.flipped)',
}
