-- Primitives and OpenSubdiv subdivision (runtime/lua/l_detail.c, docs/subdivision.md).
local R = require "strata.registry"
local core = require "strata.core"
local MAXDIV = core.limits.prim_max_divisions

R.op {
  kind = "S", name = "box",
  summary = "A closed, outward quad box with point `N` and corner `uv`: a starting shape for rocks.",
  options = {
    { "size", "vec3", 1, gt = 0, unit = "m", doc = "edge lengths {x, y, z} (one number for a cube)" },
    { "center", "vec3", 0, unit = "m", doc = "centre of the box" },
    { "divisions", "vec3", 1, integer = true, min = 1, max = MAXDIV, doc = "quads along each edge {nx, ny, nz}" },
  },
  returns = { { "Mesh", "the box" } },
  example = 'local rock = S.box { size = { 4, 2, 3 }, divisions = 2 }',
}

R.op {
  kind = "S", name = "sphere",
  summary = "A closed quad sphere (a subdivided cube projected onto the sphere) with `N` and `uv`.",
  options = {
    { "radius", "number", 1, gt = 0, unit = "m", doc = "radius" },
    { "center", "vec3", 0, unit = "m", doc = "centre" },
    { "segments", "integer", 8, min = 1, max = MAXDIV, doc = "quads along each edge of the underlying cube" },
  },
  returns = { { "Mesh", "the sphere" } },
  example = 'local boulder = S.sphere { radius = 2, segments = 6 }',
}

R.op {
  kind = "S", name = "torus",
  summary = "A closed quad torus in the XZ plane with `N` and `uv`.",
  options = {
    { "major", "number", 1, gt = 0, unit = "m", doc = "radius of the ring (centre to tube centre)" },
    { "minor", "number", nil, gt = 0, unit = "m", default_doc = "major / 4", doc = "radius of the tube; less than major" },
    { "center", "vec3", 0, unit = "m", doc = "centre" },
    { "segments", "integer", 32, min = 3, max = MAXDIV, doc = "quads around the ring" },
    { "rings", "integer", 16, min = 3, max = MAXDIV, doc = "quads around the tube" },
  },
  check = function(o)
    if o.minor and not (o.minor < o.major) then
      return string.format("minor (%g) must be less than major (%g)", o.minor, o.major)
    end
  end,
  returns = { { "Mesh", "the torus" } },
  example = 'local ring = S.torus { major = 5, minor = 1 }',
}

R.op {
  kind = "Mesh", name = "subdivide",
  summary = "Uniform OpenSubdiv refinement (Catmull-Clark, Loop or bilinear).",
  doc = [[Open borders stay on their lines; face attributes (`source`, `group:*`) are
inherited by every child face; float point attributes (masks) are interpolated;
`uv` is face-varying (linear unless `smooth_uv`). Corners sharper than
`corner_angle` on open borders are kept as corners. The result's size is
estimated first and refused over the memory cap (docs/subdivision.md).]],
  options = {
    { "levels", "integer", 1, min = 0, max = core.limits.subdiv_max_levels,
      doc = "refinement levels (each about 4x the faces); 0 returns the mesh as it is" },
    { "scheme", "string", "catmark", choices = { "catmark", "loop", "bilinear" },
      doc = "catmark (quads, Catmull-Clark), loop (triangles) or bilinear (no smoothing)" },
    { "smooth_uv", "boolean", false, doc = "interpolate `uv` smoothly instead of linearly" },
    { "corner_angle", "number", 30, gt = 0, max = 180, unit = "degrees",
      doc = "border corners turning more than this stay sharp" },
  },
  returns = {
    { "Mesh", "the refined mesh" },
    { "table", "report {faces, points, corners, levels, scheme, estimate_bytes, refine_s, build_s, dropped}" },
  },
  example = 'local fine, report = rock:subdivide { levels = 2 }',
}
