-- Surface clean-up after meshing (runtime/lua/l_surface.c; report 3.4
-- "Topology"): mesh:fuse and mesh:keep_sourced. keep_sourced's two source
-- table shapes are normalised here, so its C helper gets flat lists.
local R = require "strata.registry"
local core = require "strata.core"

R.op {
  kind = "Mesh", name = "fuse",
  summary = "Merges points at most `distance` metres apart along short edges and across open seams, never across a gap; returns a new mesh and a report.",
  doc = [[Two points merge when they are at most `distance` apart and either share an
edge (a sliver the mesher left) or both lie on open edges (a split seam, a
triangle soup to weld). Two points inside a surface that share no edge never
merge, however close: across a thin gap that would join surfaces that must stay
apart. A merge that would leave an edge used by more than two faces is undone,
so fusing never adds non-manifold edges. Merges are transitive: a chain of
close points becomes one point. The new point is the mean of the merged
positions; float point attributes are averaged, int ones come from the
lowest-numbered point. Repeated consecutive corners are dropped and faces left
with fewer than 3 distinct points are removed; vertex and face attributes (so
`source` and `group:*`) follow the faces that survive. Unused points are kept.
The input is unchanged, and the result does not depend on the thread count.

Without `distance` the mesh's half median edge length is used. The report
fuses at half the meshing voxel size, which the mesh does not know, so pass
`distance = voxel / 2` after `volume:to_mesh`.]],
  options = {
    { "distance", "number", gt = 0, unit = "m",
      doc = "points at most this far apart may merge, along an edge or across open seams (default: half the median edge length)" },
  },
  returns = {
    { "Mesh", "the fused mesh" },
    { "table", "report {merged, removed_faces, removed_corners, distance}: points merged away, faces and corners removed, the distance used" },
  },
  example = 'local mesh, report = v:to_mesh {}:fuse { distance = voxel / 2 }',
}

local function show(v)
  local k = core.typeof(v)
  if k then return "a strata." .. k end
  if type(v) == "string" then return string.format("%q", v) end
  if type(v) == "table" then return "a table" end
  return tostring(v)
end

-- A plain copy of a table's keys (pairs honours a parameter view's __pairs; a
-- view's __index raises on absent keys, so nothing below reads the view itself).
local function plain(t)
  local c = {}
  for k, v in pairs(t) do c[k] = v end
  return c
end

local who = "mesh:keep_sourced"
local function fail(fmt, ...) core.error(who .. ": " .. string.format(fmt, ...)) end

-- one source's meshes (a mesh or a list of them) appended to meshes; returns the count
local function add_meshes(name, v, meshes)
  if core.typeof(v) == "Mesh" then
    meshes[#meshes + 1] = v
    return 1
  end
  if type(v) ~= "table" or core.typeof(v) then
    fail("source '%s' must be a strata.Mesh or a list of them, got %s%s", name, show(v),
      name == "tolerance" and " (options go in a second table: keep_sourced(sources, {tolerance = m}))" or "")
  end
  local list = plain(v)
  local n = #list
  if n == 0 then fail("source '%s' has an empty mesh list", name) end
  for i = 1, n do
    if core.typeof(list[i]) ~= "Mesh" then fail("source '%s': item %d must be a strata.Mesh, got %s", name, i, show(list[i])) end
    meshes[#meshes + 1] = list[i]
  end
  return n
end

-- The two source table shapes (see keep_sourced's doc) as flat lists: names,
-- meshes per source, the meshes in order, and each list entry's other keys
-- (e.g. project_uvs' mode and scale; {} for the map shape). `op` names the
-- operation in errors.
local function parse_sources(sources, op)
  who = op
  local t = plain(sources)
  local names, counts, meshes, extras = {}, {}, {}, {}
  local n = #t
  if n > 0 then
    -- the ordered list; no other keys (a mixed table is ambiguous)
    for k in pairs(t) do
      if math.type(k) ~= "integer" or k < 1 or k > n then fail("the source list mixes list entries with other keys") end
    end
    for i = 1, n do
      local e = t[i]
      if type(e) ~= "table" or core.typeof(e) then fail("source %d must be a table {name, mesh_or_list}, got %s", i, show(e)) end
      e = plain(e)
      local name, value = e.name, e[1]
      if name == nil then name, value = e[1], e[2] end
      if type(name) ~= "string" then fail('source %d needs a name string first ({"terrain", mesh})', i) end
      names[i] = name
      counts[i] = add_meshes(name, value, meshes)
      local x = {}
      for k, v in pairs(e) do if type(k) == "string" and k ~= "name" then x[k] = v end end
      extras[i] = x
    end
  else
    for k in pairs(t) do
      if type(k) ~= "string" then fail("source names must be strings (or give an ordered list {{name, mesh}, ...})") end
      names[#names + 1] = k
    end
    if #names == 0 then fail("no sources given") end
    table.sort(names)
    for i, name in ipairs(names) do
      counts[i] = add_meshes(name, t[name], meshes)
      extras[i] = {}
    end
  end
  return names, counts, meshes, extras
end

R.op {
  kind = "Mesh", name = "keep_sourced",
  summary = "Gives each face the source surface it lies on and deletes faces that lie on none (the extrusion's walls and bottom).",
  doc = [[A face's source is the one whose surface is nearest to the face's centre, if
that is within `tolerance` metres; only the distance counts, never the normal,
so tunnel ceilings and overhangs that lie on a tunnel or arch source are kept.
An exact tie goes to the earlier source.

`sources` is either an ordered list `{ {"terrain", t}, {"tunnel", {t1, t2}} }`
(entries may also be `{name = "tunnel", t1}`) or a map
`{terrain = t, tunnel = {t1}}`, which is taken in sorted name order (Lua's
table order is never used, so the numbers are the same on every run). A
parameter view from `S.params` works as either. Each source is a mesh or a list
of meshes; names are unique, 1 to 57 characters.

Faces get an int face attribute `source` (the 1-based index into that order;
`report.order` lists it) and a face group `group:<name>` per source. Unused
points are removed. The input is unchanged. Options go in the second table:
`m:keep_sourced{terrain = t, tolerance = 1}` is an error.]],
  args = {
    { "sources", "table", doc = 'the source surfaces: {{"terrain", mesh}, {"tunnel", {m1, m2}}} or {terrain = mesh, ...}' },
  },
  options = {
    { "tolerance", "number", gt = 0, unit = "m",
      doc = "a face farther than this from every source is deleted (default: twice the mean edge length)" },
  },
  returns = {
    { "Mesh", "the kept faces, tagged" },
    { "table", "report {kept, deleted, removed_points, tolerance, counts = {name = faces}, order = {names}}" },
  },
  example = 'local kept, report = mesh:keep_sourced({ { "terrain", ground }, { "tunnel", tubes } }, { tolerance = 1 })',
  lua = function(m, sources, o)
    local names, counts, meshes = parse_sources(sources, "mesh:keep_sourced")
    local out, report, per_source = core._keep_sourced(m, names, counts, meshes, o.tolerance)
    report.counts, report.order = {}, names
    for i, name in ipairs(names) do report.counts[name] = per_source[i] end
    return out, report
  end,
}

return { parse_sources = parse_sources }
