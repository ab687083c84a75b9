-- Tiles (issue 13; runtime/geo/tiles.c, runtime/lua/l_tiles.c; SCALE-OUT.md):
-- a level cut along a square grid in X and Z into tiles that meet without
-- cracks, instances split into the same cells, and S.export.tiles writing one
-- file per tile and the manifest tiles.json (docs/formats.md).
local R = require "strata.registry"
local core = require "strata.core"

-- the C results ({geometry...}, {ix, iz, minx, minz, maxx, maxz, ...}) as a
-- list of tile tables; the list also carries size and origin, so the export
-- and points:tiles can cut instances into the same cells
local function shape(field, geos, cells, o)
  local list = { size = o.size, origin = { o.origin[1], o.origin[2] } }
  for i, g in ipairs(geos) do
    local k = 6 * (i - 1)
    list[i] = { [field] = g, ix = cells[k + 1], iz = cells[k + 2],
                min = { cells[k + 3], cells[k + 4] }, max = { cells[k + 5], cells[k + 6] } }
  end
  return list
end

local TILE_DOC = [[Tile `(ix, iz)` is the half-open cell `[x0, x1) x [z0, z1)` with
`x0 = origin[1] + ix * size` and `z0 = origin[2] + iz * size` (at float
precision: the lines are the float nearest those values). The result is a list
of tiles in the order `iz`, then `ix` (rows from -Z to +Z, each from -X to +X);
cells with nothing in them are left out. The list also has the fields `size`
and `origin` (and, from `mesh:tiles`, `report`).]]

R.op {
  kind = "Mesh", name = "tiles",
  summary = "Cuts the mesh along a square grid in X and Z into tiles whose shared borders match bit for bit (no cracks).",
  doc = [[Every triangle that crosses a tile line (`x = origin[1] + k * size` or
`z = origin[2] + k * size`) is split exactly along it, so each tile's border is
straight; overhangs, tunnels and walls are cut like the ground. A point made on
an edge is computed from the edge's two end points taken in a fixed order
(by their position bits), so the two tiles that share the edge get the same
point bit for bit - also where the triangles share only positions, not point
numbers (a UV seam, a triangle soup). Float point attributes are interpolated
along the edge, int ones taken from the nearer end, `N` renormalised; vertex
(corner) attributes the same way; face attributes (`source`, `group:*`) are
copied to every piece; detail attributes go to every tile. Polygons are
triangulated first.

A point closer than `snap` to a line (along the line's axis) is moved onto it
before the cut, so no piece is a sliver thinner than `snap` (at least a few
float steps at the level's coordinates). A triangle lying exactly on a line
(a wall in the plane of the line) goes to the tile on the line's + side.

]] .. TILE_DOC .. [[ Each tile is `{mesh = Mesh, ix = i, iz = j, min = {x, z}, max = {x, z}}`.
The work is linear in the pieces made and does not depend on the thread count;
`S.export.tiles` writes the tiles and their manifest.]],
  options = {
    { "size", "number", required = true, gt = 0, unit = "m", doc = "the tiles' edge length" },
    { "origin", "vec2", { 0, 0 }, unit = "m", doc = "{x, z} of the corner of tile (0, 0)" },
    { "snap", "number", 1e-4, min = 0, unit = "m", doc = "points nearer than this to a line move onto it (no slivers); less than size / 4" },
  },
  check = function(o)
    if not (o.snap < o.size / 4) then
      return string.format("option 'snap' (%g m) must be less than a quarter of 'size' (%g m)", o.snap, o.size)
    end
  end,
  returns = {
    { "table", "the tiles {mesh, ix, iz, min = {x, z}, max = {x, z}} in the order iz, then ix, with fields size, origin and report {tiles, split, new_points, snapped, snap}: tiles made, triangles cut (X pass plus Z pass), points made on cuts, points moved onto a line (per axis), the snap distance used" },
  },
  example = 'local tiles = level:tiles { size = 64 }',
  -- one result, the report a field of it: S.export.tiles(dir, m:tiles{...})
  -- would otherwise take a second result as its options
  lua = function(m, o)
    local geos, cells, report = core._tiles(m, o)
    report.tiles = #geos
    local list = shape("mesh", geos, cells, o)
    list.report = report
    return list
  end,
}

R.op {
  kind = "Points", name = "tiles",
  summary = "Splits instances into the cells of `mesh:tiles`: each point goes to the tile whose half-open core holds its x and z.",
  doc = [[Every point lands in exactly one tile (none is duplicated or lost; a
point on a line goes to the tile on its + side). Point attributes follow their
points, in order; detail attributes (the `asset:<name>` and `rule:<name>`
name tables) are copied to every tile, so each tile's `p:assets()` reads the
same. ]] .. TILE_DOC .. [[ Each tile is `{points = Points, ix = i, iz = j, min = {x, z}, max = {x, z}}`.]],
  options = {
    { "size", "number", required = true, gt = 0, unit = "m", doc = "the tiles' edge length (as mesh:tiles)" },
    { "origin", "vec2", { 0, 0 }, unit = "m", doc = "{x, z} of the corner of tile (0, 0)" },
  },
  returns = { { "table", "the tiles {points, ix, iz, min = {x, z}, max = {x, z}} in the order iz, then ix (with fields size and origin)" } },
  example = 'local parts = instances:tiles { size = 64 }',
  lua = function(p, o)
    local geos, cells = core._points_tiles(p, o)
    return shape("points", geos, cells, o)
  end,
}

-- ---------------------------------------------------------------------------
-- S.export.tiles
-- ---------------------------------------------------------------------------
local NAME_PATTERN = "^[%w_%-%.]+$"

local function num(v) return core._tiles_number(v, "float") end
local function dbl(v) return core._tiles_number(v, "double") end
local function list(t, f) local out = {} for i, v in ipairs(t) do out[i] = (f or num)(v) end return "[" .. table.concat(out, ", ") .. "]" end

-- the manifest text: one tile per line, so a diff shows which tiles changed
local function manifest_text(m)
  local rows = {}
  for i, t in ipairs(m.tiles) do
    local files = {}
    if t.files.mesh then files[#files + 1] = '"mesh": "' .. t.files.mesh .. '"' end
    if t.files.instances then files[#files + 1] = '"instances": "' .. t.files.instances .. '"' end
    rows[i] = string.format('    {"ix": %d, "iz": %d, "min": %s, "max": %s, "bounds": {"min": %s, "max": %s}, '
      .. '"triangles": %d, "instances": %d, "files": {%s}}',
      t.ix, t.iz, list(t.min), list(t.max), list(t.bounds.min), list(t.bounds.max), t.triangles, t.instances,
      table.concat(files, ", "))
  end
  return table.concat({
    "{",
    '  "format": "strata.tiles",',
    '  "version": 1,',
    '  "size": ' .. dbl(m.size) .. ",",
    '  "origin": ' .. list(m.origin, dbl) .. ",",
    '  "tiles": [' .. (#rows > 0 and ("\n" .. table.concat(rows, ",\n") .. "\n  ") or "") .. "]",
    "}",
    "",
  }, "\n")
end

R.op {
  kind = "S.export", name = "tiles",
  summary = "Writes one file per tile (and the tile's instances) into a folder, with the manifest tiles.json.",
  doc = [[`tiles` is the list `mesh:tiles` returned. Each tile's mesh goes to
`<dir>/<name>_<ix>_<iz>.<format>`; with `points`, the instances are cut into
the same cells (`points:tiles`) and each tile's go to
`<dir>/<name>_<ix>_<iz>_instances.ply` (a cell with instances but no mesh
still gets its instances file). `<dir>/tiles.json` lists every tile: its cell,
its core rectangle, the 3D bounds of its mesh and instances, its triangle and
instance counts and its files (names relative to the manifest); the format is
in docs/formats.md ("Tiles manifest"). Numbers are written with '.' whatever
the locale, in the shortest form that reads back to the same float (size and
origin: the same double).

A relative `dir` is a folder of the run's output folder (staged like
`S.out`: the files appear when the whole recipe succeeds); an absolute one is
used as given. What the format cannot store is reported once, for the first
tile (every tile has the same attributes).]],
  args = {
    { "dir", "string", doc = "the folder to write into (relative: inside the run's output folder)" },
    { "tiles", "table", doc = "the tiles from mesh:tiles" },
  },
  options = {
    { "points", "Points", doc = "instances to cut into the same tiles and write per tile (PLY)" },
    { "name", "string", "tile", pattern = NAME_PATTERN, pattern_doc = "letters, digits, '_', '-' and '.'", doc = "the files' name prefix" },
    { "format", "string", "glb", choices = { "glb", "obj", "ply" }, doc = "the meshes' file format" },
  },
  returns = {
    { "table", "the manifest as a Lua table {format, version, size, origin, tiles = {{ix, iz, min, max, bounds = {min, max}, triangles, instances, files = {mesh, instances}}...}}" },
    { "string", "the manifest's path" },
  },
  example = 'S.export.tiles("tiles", level:tiles { size = 64 }, { points = instances })',
  lua = function(dir, tiles, o)
    local who = "S.export.tiles"
    local function fail(fmt, ...) core.error(who .. ": " .. string.format(fmt, ...)) end
    dir = dir:gsub("(.)/+$", "%1")
    if dir == "" then fail("argument 1 (dir) must name a folder") end
    if dir:find("..", 1, true) then fail("argument 1 (dir) must not contain '..', got %q", dir) end
    if type(tiles.size) ~= "number" or type(tiles.origin) ~= "table" then
      fail("argument 2 (tiles) must be the list mesh:tiles returned (it carries size and origin)")
    end
    local cells, keys = {}, {}
    local function cell(ix, iz)
      local k = ix .. "," .. iz
      if not cells[k] then
        cells[k] = { ix = ix, iz = iz }
        keys[#keys + 1] = cells[k]
      end
      return cells[k]
    end
    for i, t in ipairs(tiles) do
      if type(t) ~= "table" or core.typeof(t.mesh) ~= "Mesh" or math.type(t.ix) ~= "integer" or math.type(t.iz) ~= "integer" then
        fail("tile %d must be {mesh = Mesh, ix = integer, iz = integer, ...} as mesh:tiles returns", i)
      end
      local c = cell(t.ix, t.iz)
      if c.mesh then fail("tiles %d and an earlier one are both tile (%d, %d)", i, t.ix, t.iz) end
      c.mesh, c.min, c.max = t.mesh, t.min, t.max
    end
    local with_points = o.points ~= nil
    if with_points then
      for _, t in ipairs(o.points:tiles { size = tiles.size, origin = tiles.origin }) do
        local c = cell(t.ix, t.iz)
        c.points, c.min, c.max = t.points, c.min or t.min, c.max or t.max
      end
    end
    table.sort(keys, function(a, b) if a.iz ~= b.iz then return a.iz < b.iz end return a.ix < b.ix end)

    -- a relative dir is staged with the other outputs (as S.out and mesh:save)
    local absolute = dir:sub(1, 1) == "/"
    if absolute then
      core._tiles_check_write(dir .. "/tiles.json")
      core.mkdirs(dir)
    end
    local function path_of(file)
      local p = dir .. "/" .. file
      if absolute then return p end
      local r, why = R.types.outpath({}, p)
      if not r then fail("%s %s", p, why) end
      return r
    end

    local manifest = { format = "strata.tiles", version = 1, size = tiles.size,
                       origin = { tiles.origin[1], tiles.origin[2] }, tiles = {} }
    local first_mesh, first_points = true, true
    for i, c in ipairs(keys) do
      local base = string.format("%s_%d_%d", o.name, c.ix, c.iz)
      local e = { ix = c.ix, iz = c.iz, min = { c.min[1], c.min[2] }, max = { c.max[1], c.max[2] },
                  triangles = c.mesh and c.mesh:face_count() or 0, instances = c.points and c.points:point_count() or 0,
                  files = {} }
      local lo, hi
      local function grow(g)
        local a, b = g:bounds()
        if not lo then lo, hi = a, b return end
        for k = 1, 3 do lo[k], hi[k] = math.min(lo[k], a[k]), math.max(hi[k], b[k]) end
      end
      if c.mesh then
        e.files.mesh = base .. "." .. o.format
        core._tiles_save(c.mesh, path_of(e.files.mesh), first_mesh)
        first_mesh = false
        grow(c.mesh)
      end
      if c.points then
        e.files.instances = base .. "_instances.ply"
        core._tiles_save(c.points, path_of(e.files.instances), first_points)
        first_points = false
        grow(c.points)
      end
      e.bounds = { min = lo, max = hi }
      manifest.tiles[i] = e
    end
    local path = path_of("tiles.json")
    core._tiles_write_text(path, manifest_text(manifest))
    return manifest, path
  end,
}
