-- Constructors, loading, hashing and random numbers (runtime/lua/l_core.c).
local R = require "strata.registry"

-- a list of faces, each a list of 3 or more 1-based point numbers (copied
-- into plain tables, so a parameter view works too)
R.types.faces = function(_, v)
  if type(v) ~= "table" then return nil, "must be a list of faces, each a list of point numbers" end
  local out = {}
  for f = 1, #v do
    local face = v[f]
    if type(face) ~= "table" then return nil, string.format("face %d must be a list of point numbers", f) end
    local m = #face
    if m < 3 then return nil, string.format("face %d has %d corners (3 or more needed)", f, m) end
    local q = {}
    for k = 1, m do
      local p = math.type(face[k]) and math.tointeger(face[k])
      if not p or p < 1 then
        return nil, string.format("face %d corner %d must be a point number from 1, got %s", f, k, tostring(face[k]))
      end
      q[k] = p
    end
    out[f] = q
  end
  return out
end
R.type_doc.faces = "{{i, j, k...}...}"
R.lua_type.faces = "integer[][]"

R.op {
  kind = "S", name = "grid",
  summary = "A triangulated grid in the XZ plane (+Y up) with point `uv` 0..1 and `N` = +Y.",
  options = {
    { "size", "vec2", 100, gt = 0, unit = "m", doc = "extent {x, z} (one number for a square)" },
    { "cells", "vec2", 100, integer = true, min = 1, max = 65535, doc = "cells {nx, nz} (each split into two triangles)" },
    { "center", "vec3", 0, unit = "m", doc = "centre {x, y, z}" },
  },
  returns = { { "Mesh", "the grid" } },
  example = "local ground = S.grid { size = 200, cells = 200 }",
}

R.op {
  kind = "S", name = "heightmap",
  summary = "A terrain grid with one point per pixel of a grey PNG (8 or 16 bits; 16-bit precision kept).",
  doc = [[Black is `height[1]`, white `height[2]` metres. Image row 0 lies at -Z and
column 0 at -X (a top view). A relative `path` is the recipe's folder's.]],
  options = {
    { "path", "path", required = true, doc = "the grey PNG file" },
    { "size", "vec2", 100, gt = 0, unit = "m", doc = "extent {x, z}" },
    { "height", "vec2", { 0, 10 }, no_scalar = true, unit = "m", doc = "{low, high}: the heights of black and white" },
    { "center", "vec3", 0, unit = "m", doc = "centre {x, y, z}" },
  },
  returns = { { "Mesh", "the terrain" } },
  example = 'local valley = S.heightmap { path = "valley.png", size = 500, height = { 0, 80 } }',
}

R.op {
  kind = "S", name = "mesh",
  summary = "A `strata.Mesh` from Lua tables: points and polygon faces (1-based point numbers).",
  options = {
    { "points", "points", required = true, doc = "the points {{x, y, z}, ...}" },
    { "faces", "faces", required = true, doc = "the faces {{1, 2, 3}, {1, 3, 4, 5}, ...}: 3 or more corners each" },
  },
  returns = { { "Mesh", "the mesh" } },
  example = "local quad = S.mesh { points = { {0,0,0}, {1,0,0}, {1,0,1}, {0,0,1} }, faces = { {1, 2, 3, 4} } }",
}

R.op {
  kind = "S", name = "points",
  summary = "A `strata.Points` from a list of {x, y, z}.",
  array_part = "points",
  options = {
    { "points", "points", doc = "the points, as the table's list part" },
  },
  returns = { { "Points", "the points" } },
  example = "local spots = S.points { {0, 0, 0}, {5, 0, 2} }",
}

R.op {
  kind = "S", name = "curve",
  summary = "A `strata.Curve`: an ordered polyline of 2 or more points (3 or more when closed).",
  doc = [[Consecutive points closer than 1 micrometre are an error when the curve is
used (smooth, resample, sweep), naming both points.]],
  array_part = "points",
  options = {
    { "points", "points", min_count = 2, doc = "the points, as the table's list part" },
    { "closed", "boolean", false, doc = "the last point joins the first" },
  },
  check = function(o)
    if o.closed and #o.points < 3 then
      return string.format("a closed curve needs 3 or more points (got %d)", #o.points)
    end
  end,
  returns = { { "Curve", "the curve" } },
  example = "local path = S.curve { {0, 0, 0}, {20, 0, 30}, {60, 5, 40} }",
}

R.op {
  kind = "S", name = "load",
  summary = "Reads a mesh, points or curves from `.obj`, `.ply` or `.glb` by extension (docs/formats.md).",
  doc = "A relative path is the recipe's folder's; errors name the path tried.",
  args = { { "path", "path", doc = "the file" } },
  returns = { { "Geometry", "a strata.Mesh (or Points / Curve, by what the file holds)" } },
  example = 'local rock = S.load "assets/rock.glb"',
}

R.op {
  kind = "S", name = "load_json",
  summary = "Reads a JSON file (a manifest, scatter.json, a parameter file) into a Lua table.",
  doc = [[Objects become tables, arrays lists (from 1), numbers integers when they
are whole, `null` nil. A relative path is the recipe's folder's; under
`--sandbox` only readable paths are allowed; errors name the file and the
byte offset.]],
  args = { { "path", "path", doc = "the .json file" } },
  returns = { { "table", "the parsed value" } },
  example = 'local inst = S.load_json(S.out "scatter.json").instances',
}

R.op {
  kind = "S", name = "array", raw = true,
  summary = "A new `strata.Array`: `n` elements of `components` floats filled with `fill`, or one from a list of numbers.",
  signature = "S.array(n [, components = 1 [, fill = 0]]) or S.array{numbers...}",
  args = {
    { "n", "any", doc = "element count (a whole number), or a list of numbers (one component each)" },
    { "components", "integer", 1, min = 1, max = 4, doc = "components per element" },
    { "fill", "number", 0, doc = "initial value" },
  },
  returns = { { "Array", "the array" } },
  example = "local mask = S.array(ground:point_count(), 1, 0)",
}

R.op {
  kind = "S", name = "hash", raw = true,
  summary = "Hex content hash (XXH64) of a Lua value: tables by sorted keys, geometry, volumes and arrays by content.",
  doc = [[It hashes the value's type too, so `S.hash(mesh)` differs from `mesh:hash()`
(which hashes the geometry alone). The same value gives the same hash on every
run and thread count. XXH64, checked against the reference implementation's
answers (tests/c/test_core.c); a hash that cannot be computed (out of memory,
a released object) raises an error rather than returning a value that could
collide.]],
  args = { { "value", "any", doc = "what to hash (nil, booleans, numbers, strings, tables, strata objects)" } },
  returns = { { "string", "16 hex digits" } },
  example = "local key = S.hash { P.seed, ground }",
}

R.op {
  kind = "S", name = "rng", raw = true,
  summary = "A float in [0, 1) from the Philox4x32-10 counter RNG: the same arguments give the same number.",
  doc = "Counter-based: each (seed, stream, index) is independent, so results never depend on call order.",
  args = {
    { "seed", "integer", doc = "the recipe's seed" },
    { "stream", "any", doc = "a stream name (a string) or number: one stream per use" },
    { "index", "integer", doc = "the element (point number, instance number...)" },
  },
  returns = { { "number", "in [0, 1)" } },
  example = 'local r = S.rng(P.seed, "tree.scale", i)',
}

R.op {
  kind = "S", name = "threads", raw = true,
  summary = "The thread count of this run (--threads).",
  returns = { { "integer", "threads" } },
  example = "S.log('%d threads', S.threads())",
}
