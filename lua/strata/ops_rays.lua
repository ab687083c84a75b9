-- Projection, stamping and distances with Embree (runtime/lua/l_rays.c,
-- runtime/ray/stamp.h). Vertical rays (+Y is up); results are the same for
-- any thread count; each call returns a new object and leaves its inputs as
-- they were.
local R = require "strata.registry"

local ATTR_NAME_MAX = 63 -- STRATA_ATTR_NAME_MAX - 1 (runtime/geo/geo.h)

local COMMON = [[Vertical rays through Embree (+Y is up); the result is the same for any
thread count. Returns a new object and leaves its inputs as they were.]]

R.op {
  kind = "S", name = "stamp",
  summary = "Stamps a terrain onto target surfaces (report 3: stamping): points above or below a target move onto it, with an optional smooth blend around the targets' edges.",
  doc = COMMON .. [[


Every terrain point whose vertical line crosses a target moves onto the
nearest crossing (smallest vertical distance; an exact tie goes to the lower
one), within what `mode` allows: `"both"`, `"down"` (only lowers points onto
targets below them) or `"up"` (only raises them).

Points outside every target's footprint but within `blend` metres
(horizontally) of a target's open edge move toward the edge's height there by
`1 - smootherstep(d / blend)` (Perlin's quintic: no step at the edge, no crease
at `blend`); points farther away are untouched, bit for bit. `blend = 0` (the
default) is no blend band.

Other attributes are kept (UVs stay as they were); `N` is recomputed when
present. Warns, naming the recipe line, when targets overlap in Y (the nearest
is used, but targets should not overlap) and when a target does not reach the
terrain in XZ at all or has no faces (it then has no effect; counted in
`missed_targets`).]],
  args = {
    { "terrain", "Mesh", doc = "the terrain to stamp (a mesh; usually S.grid or S.heightmap)" },
    { "targets", "Meshes", doc = "a target surface or a list of them (swept paths, plateaus)" },
  },
  options = {
    { "blend", "number", 0, min = 0, unit = "m", doc = "width of the smooth falloff band outside the targets' open edges (0: none)" },
    { "mode", "string", "both", choices = { "both", "down", "up" },
      doc = "both (onto the nearer target), down (only lower points) or up (only raise them)" },
  },
  returns = {
    { "Mesh", "the stamped terrain" },
    { "table", "report {moved (points moved onto a target), blended (points moved part of the way), overlapping (points over more than one target), missed_targets (targets with no effect)}" },
  },
  example = 'local ground, report = S.stamp(terrain, { track, plateau }, { blend = 6 })',
}

R.op {
  kind = "Geometry", name = "project",
  summary = "Drapes geometry onto a surface: every point moves straight up or down onto the nearest point of the mesh, then `offset` metres in Y (report 3.1.1).",
  doc = COMMON .. [[


Usually called on a curve (a path laid over a terrain before it is swept), but
any geometry works and keeps its kind: a curve gives a curve, points give
points. Each point moves onto the nearest crossing of its vertical line with
`surface` (smallest vertical distance; an exact tie goes to the lower one),
then `offset` metres in Y (negative sinks it: a track below the ground that
`S.stamp` then cuts into a canyon). Other attributes are kept.

Points whose vertical line misses the surface keep their height (the offset is
not applied) and a warning naming the recipe line says "N of M points missed
the surface and kept their height".]],
  args = {
    { "surface", "Mesh", doc = "the mesh to project onto (a terrain)" },
  },
  options = {
    { "offset", "number", 0, unit = "m", doc = "added to Y after projecting (negative is below the surface)" },
  },
  returns = { { "Geometry", "a new geometry of the same kind (a curve for a curve)" } },
  example = 'local track = S.curve(points):smooth { segments = 12 }:project(terrain, { offset = -6 })',
}

R.op {
  kind = "Geometry", name = "distance_to",
  summary = "A copy with a float point attribute: the distance to a mesh as clamp(d / blend, 0, 1), 0 on the surface rising to 1 at `blend` metres.",
  doc = COMMON .. [[


The mask is linear in the distance `d` (0 on the surface, rising linearly to
1 at `blend` metres and beyond), so a ramp or `smooth` downstream sees the
distance itself; points with nothing within reach get 1; never NaN.

- `mode = "vertical"` (default): above or below `other`, the vertical distance
  to it; outside its footprint, the distance to its nearest open edge within
  `blend` horizontally (1 when there is none), which agrees with the vertical
  distance at the edge.
- `mode = "3d"`: the distance to the closest point of `other` (Embree point
  query, Ericson's closest point on a triangle).

The geometry must have finite points. A typical use is a mask that keeps
detail noise off a path: `displace{mask = "track_mask", ...}`.]],
  args = {
    { "other", "Mesh", doc = "the mesh to measure the distance to" },
  },
  options = {
    { "blend", "number", nil, required = true, gt = 0, unit = "m", doc = "the distance at which the mask reaches 1" },
    { "mode", "string", "vertical", choices = { "vertical", "3d" },
      doc = "vertical (up or down to the surface, or to its open edge outside it) or 3d (to the closest point)" },
    { "name", "string", "mask", doc = "the point attribute to write (1 to " .. ATTR_NAME_MAX .. " characters, not P)" },
  },
  check = function(o)
    if #o.name < 1 or #o.name > ATTR_NAME_MAX or o.name == "P" then
      return string.format("option 'name' must be 1 to %d characters and not P, got %q", ATTR_NAME_MAX, o.name)
    end
  end,
  returns = { { "Geometry", "a copy (same kind) with the float point attribute `name`" } },
  example = 'local m = ground:distance_to(track, { blend = 8, mode = "3d", name = "track_mask" })',
}
