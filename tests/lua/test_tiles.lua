-- Tiles (issue 13): a displaced grid and a level with an overhang (a sphere
-- through the ground) cut into tiles reassemble to the untiled surface: the
-- same area per source, bit-identical twins on every shared border, no open
-- edge inside the level once the tiles are fused, sources and groups kept, no
-- slivers; instances land in exactly one tile; S.export.tiles writes every
-- file and a manifest that parses and lists them; bad options are refused.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local function area3(P, a, b, c)
  local ax, ay, az = P[3 * a - 2], P[3 * a - 1], P[3 * a]
  local ux, uy, uz = P[3 * b - 2] - ax, P[3 * b - 1] - ay, P[3 * b] - az
  local vx, vy, vz = P[3 * c - 2] - ax, P[3 * c - 1] - ay, P[3 * c] - az
  local x, y, z = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
  return 0.5 * math.sqrt(x * x + y * y + z * z)
end

-- {area per face source}, total, smallest triangle
local function areas(m)
  local P = m:attr("P"):totable()
  local src = m:has("source", "face") and m:attr("source", "face"):totable() or nil
  local per, total, smallest = {}, 0, math.huge
  for f = 1, m:face_count() do
    local c = m:face(f)
    local a = 0
    for k = 2, #c - 1 do a = a + area3(P, c[1], c[k], c[k + 1]) end
    local s = src and src[f] or 0
    per[s] = (per[s] or 0) + a
    total = total + a
    if a < smallest then smallest = a end
  end
  return per, total, smallest
end

local function key(P, i) return string.pack("<fff", P[3 * i - 2], P[3 * i - 1], P[3 * i]) end

-- every point of a tile on a line shared with an existing neighbour has the
-- same bits there: returns the points checked and the ones without a twin
local function twins(tiles)
  local sets, by_cell = {}, {}
  for i, t in ipairs(tiles) do
    local P, set = t.mesh:attr("P"):totable(), {}
    for p = 1, #P // 3 do set[key(P, p)] = true end
    sets[i] = { P = P, set = set }
    by_cell[t.ix .. "," .. t.iz] = set
  end
  local checked, missing = 0, 0
  local f32 = function(v) return (string.unpack("<f", string.pack("<f", v))) end
  for i, t in ipairs(tiles) do
    local P = sets[i].P
    for p = 1, #P // 3 do
      local x, z = P[3 * p - 2], P[3 * p]
      local nbs = {
        x == f32(t.max[1]) and by_cell[(t.ix + 1) .. "," .. t.iz], x == f32(t.min[1]) and by_cell[(t.ix - 1) .. "," .. t.iz],
        z == f32(t.max[2]) and by_cell[t.ix .. "," .. (t.iz + 1)], z == f32(t.min[2]) and by_cell[t.ix .. "," .. (t.iz - 1)],
      }
      for k = 1, 4 do
        if nbs[k] then
          checked = checked + 1
          if not nbs[k][key(P, p)] then missing = missing + 1 end
        end
      end
    end
  end
  return checked, missing
end

-- all tiles as one mesh (points and faces concatenated; face source and group kept)
local function join(list)
  local pts, faces, src, ball = {}, {}, {}, {}
  for _, m in ipairs(list) do
    local P, base = m:attr("P"):totable(), #pts
    for p = 1, #P // 3 do pts[base + p] = { P[3 * p - 2], P[3 * p - 1], P[3 * p] } end
    local s = m:attr("source", "face"):totable()
    local b = m:attr("group:ball", "face"):totable()
    for f = 1, m:face_count() do
      local c = m:face(f)
      for k = 1, #c do c[k] = c[k] + base end
      faces[#faces + 1] = c
      src[#faces], ball[#faces] = s[f], b[f]
    end
  end
  return S.mesh { points = pts, faces = faces }:set("source", S.array(src), "face"):set("group:ball", S.array(ball), "face")
end

-- the level: noise ground (source 0) and a sphere half buried in it (source 1,
-- group ball): overhangs over the ground and a closed surface across tiles
local ground = S.grid { size = 100, cells = 40 }:displace_noise { amplitude = 8, frequency = 0.03, seed = 2 }
local ball = S.sphere { radius = 12, center = { 5, 4, -3 }, segments = 6 }:triangulate()
local level = join {
  ground:set("source", 0, "face"):set("group:ball", 0, "face"),
  ball:set("source", 1, "face"):set("group:ball", 1, "face"),
}
do
  local P = level:attr "P"
  level = level:set("h", P:component(1) + P:component(2) * 2 + P:component(3) * 3):normals()
end

local OPTS = { size = 17, origin = { 2.5, -1.25 } }
local tiles = level:tiles(OPTS)
local report = tiles.report
-- x lines at 2.5 + 17k, z lines at -1.25 + 17k: 7 columns and 7 rows over [-50, 50]
T.check(#tiles == 49 and report.tiles == 49, ("49 tiles over 100 m at 17 m (%d)"):format(#tiles))
T.check(report.split > 0 and report.new_points > 0, "triangles were cut")
T.check(tiles.size == 17 and tiles.origin[1] == 2.5 and tiles.origin[2] == -1.25, "the list carries size and origin")
local ordered = true
for i = 2, #tiles do
  local a, b = tiles[i - 1], tiles[i]
  if not (a.iz < b.iz or (a.iz == b.iz and a.ix < b.ix)) then ordered = false end
end
T.check(ordered, "tiles in the order iz, then ix")

-- the same area per source; no sliver
local want = areas(level)
local got, smallest = {}, math.huge
local meshes = {}
for i, t in ipairs(tiles) do
  meshes[i] = t.mesh
  local per, _, small = areas(t.mesh)
  for s, a in pairs(per) do got[s] = (got[s] or 0) + a end
  smallest = math.min(smallest, small)
  local lo, hi = t.mesh:bounds()
  T.check(lo[1] >= t.min[1] - 1e-6 and hi[1] <= t.max[1] + 1e-6 and lo[3] >= t.min[2] - 1e-6 and hi[3] <= t.max[2] + 1e-6,
    ("tile %d,%d lies in its cell"):format(t.ix, t.iz))
end
for s = 0, 1 do
  T.check(math.abs(got[s] - want[s]) <= 1e-6 * want[s], ("source %d: area %.9g vs %.9g"):format(s, got[s], want[s]))
end
T.check(smallest > 1e-8, ("no sliver (smallest triangle %g m^2)"):format(smallest))

-- a linear attribute stays linear; normals stay unit
local bad_h, bad_n = 0, 0
for _, t in ipairs(tiles) do
  local P, h, N = t.mesh:attr("P"):totable(), t.mesh:attr("h"):totable(), t.mesh:attr("N"):totable()
  for p = 1, #h do
    if math.abs(h[p] - (P[3 * p - 2] + 2 * P[3 * p - 1] + 3 * P[3 * p])) > 1e-3 then bad_h = bad_h + 1 end
    local l = math.sqrt(N[3 * p - 2] ^ 2 + N[3 * p - 1] ^ 2 + N[3 * p] ^ 2)
    if math.abs(l - 1) > 1e-5 then bad_n = bad_n + 1 end
  end
end
T.check(bad_h == 0, ("point h interpolated linearly (%d off)"):format(bad_h))
T.check(bad_n == 0, ("point N renormalised (%d off)"):format(bad_n))

-- twins on every shared border
local checked, missing = twins(tiles)
T.check(checked > 200 and missing == 0, ("border points with a bit-identical twin: %d checked, %d missing"):format(checked, missing))

-- fused back: open edges only on the level's outer border, the ball closed again
local fused = join(meshes):fuse { distance = 1e-6 }
local open, inner = {}, 0
do
  local count = {}
  for f = 1, fused:face_count() do
    local c = fused:face(f)
    for k = 1, #c do
      local a, b = c[k], c[k % #c + 1]
      local e = a < b and (a .. "," .. b) or (b .. "," .. a)
      count[e] = (count[e] or 0) + 1
    end
  end
  local P = fused:attr("P"):totable()
  local function border(i) return math.abs(math.abs(P[3 * i - 2]) - 50) < 1e-4 or math.abs(math.abs(P[3 * i]) - 50) < 1e-4 end
  for e, n in pairs(count) do
    if n == 1 then
      open[#open + 1] = e
      local a, b = e:match("(%d+),(%d+)")
      if not (border(tonumber(a)) and border(tonumber(b))) then inner = inner + 1 end
    end
  end
end
T.check(#open > 0 and inner == 0, ("fused tiles: %d open edges, %d of them inside the level"):format(#open, inner))
T.check(fused:edges().nonmanifold == 0, "fused tiles: no non-manifold edge")
local fused_ball = fused:select { group = "ball" }
T.check(fused_ball:edges().closed, "the ball is closed again once its tiles are fused")
local sel_area = select(2, areas(fused_ball))
T.check(math.abs(sel_area - want[1]) <= 1e-6 * want[1], "group ball kept on every piece")

-- the same input, the same tiles
local again = level:tiles(OPTS)
local same = #again == #tiles
for i = 1, #tiles do same = same and again[i].mesh:hash() == tiles[i].mesh:hash() end
T.check(same, "the same tiles twice")

-- instances: every one in exactly one tile, name tables on every tile
local inst = S.scatter(ground, { { name = "trees", asset = { "Pine", "Fir" }, density = 0.05, radius = 2 },
                                 { name = "rocks", density = 0.05 } }, { seed = 4 })
local parts = inst:tiles(OPTS)
local n, seen, dup, outside, names_ok = 0, {}, 0, 0, true
local all_assets = table.concat(inst:assets(), ",")
for _, t in ipairs(parts) do
  n = n + #t.points
  local ids, P = t.points:attr("id"):totable(), t.points:attr("P"):totable()
  for k, id in ipairs(ids) do
    if seen[id] then dup = dup + 1 end
    seen[id] = true
    local x, z = P[3 * k - 2], P[3 * k]
    if not (x >= t.min[1] and x < t.max[1] and z >= t.min[2] and z < t.max[2]) then outside = outside + 1 end
  end
  names_ok = names_ok and table.concat(t.points:assets(), ",") == all_assets
end
T.check(#inst > 500 and n == #inst and dup == 0, ("instances: %d in tiles of %d, %d duplicated"):format(n, #inst, dup))
T.check(outside == 0, "each instance lies in its tile's half-open core")
T.check(names_ok, "every tile's instances carry the asset names")

-- a small JSON reader for the manifest (objects, arrays, strings without escapes, numbers)
local function json_decode(s)
  local pos = 1
  local function ws() pos = s:find("[^ \t\r\n]", pos) or #s + 1 end
  local value
  local function str()
    local e = s:find('"', pos + 1, true)
    local v = s:sub(pos + 1, e - 1)
    pos = e + 1
    return v
  end
  local function seq(close, item)
    pos = pos + 1
    ws()
    if s:sub(pos, pos) == close then pos = pos + 1 return end
    while true do
      item()
      ws()
      local d = s:sub(pos, pos)
      pos = pos + 1
      if d == close then return end
      assert(d == ",", "manifest: ',' expected at byte " .. pos)
      ws()
    end
  end
  function value()
    ws()
    local c = s:sub(pos, pos)
    if c == "{" then
      local t = {}
      seq("}", function() local k = str() ws() assert(s:sub(pos, pos) == ":") pos = pos + 1 t[k] = value() end)
      return t
    elseif c == "[" then
      local t = {}
      seq("]", function() t[#t + 1] = value() end)
      return t
    elseif c == '"' then
      return str()
    end
    local num = s:match("^-?%d+%.?%d*[eE]?[-+]?%d*", pos)
    assert(num and #num > 0, "manifest: a value expected at byte " .. pos)
    pos = pos + #num
    return assert(tonumber(num))
  end
  local v = value()
  ws()
  assert(pos > #s, "manifest: text after the value")
  return v
end

local manifest, path = S.export.tiles("tiles", tiles, { points = inst })
local dir = path:match("^(.*)/tiles%.json$")
T.check(dir ~= nil, "the manifest is tiles.json in the folder")
local fh = io.open(path, "rb")
local text = fh and fh:read("a") or ""
if fh then fh:close() end
local ok, m = pcall(json_decode, text)
T.check(ok, "the manifest parses: " .. tostring(not ok and m or ""))
if ok then
  T.check(m.format == "strata.tiles" and m.version == 1 and m.size == 17 and m.origin[1] == 2.5 and m.origin[2] == -1.25,
    "format, version, size and origin")
  T.check(#m.tiles == #manifest.tiles and #m.tiles >= #tiles, ("%d tiles listed"):format(#m.tiles))
  local f32 = function(v) return (string.unpack("<f", string.pack("<f", v))) end
  local by_cell = {}
  for _, t in ipairs(tiles) do by_cell[t.ix .. "," .. t.iz] = t end
  local tri, ins, files_ok, rect_ok = 0, 0, true, true
  for i, e in ipairs(m.tiles) do
    tri, ins = tri + e.triangles, ins + e.instances
    for _, f in pairs(e.files) do
      local h = io.open(dir .. "/" .. f, "rb")
      if h then h:close() else files_ok = false end
    end
    local t = by_cell[e.ix .. "," .. e.iz]
    if t then
      rect_ok = rect_ok and f32(e.min[1]) == t.min[1] and f32(e.min[2]) == t.min[2] and f32(e.max[1]) == t.max[1]
        and f32(e.max[2]) == t.max[2] and e.files.mesh == ("tile_%d_%d.glb"):format(e.ix, e.iz) and e.triangles == t.mesh:face_count()
    end
    T.check(#e.bounds.min == 3 and #e.bounds.max == 3 and e.bounds.min[2] <= e.bounds.max[2], "tile " .. i .. " has 3D bounds")
    T.check((e.instances > 0) == (e.files.instances ~= nil), "tile " .. i .. ": an instances file exactly when it has instances")
  end
  T.check(files_ok, "every file the manifest lists exists")
  T.check(rect_ok, "cells, rectangles (float bits), file names and triangle counts match the tiles")
  T.check(ins == #inst, ("%d instances in the manifest (%d scattered)"):format(ins, #inst))
  local sum = 0
  for _, t in ipairs(tiles) do sum = sum + t.mesh:face_count() end
  T.check(tri == sum, "the manifest counts every tile triangle")
  local back = S.load(dir .. "/" .. m.tiles[1].files.mesh)
  T.check(back:face_count() == m.tiles[1].triangles, "a tile's .glb reads back with its triangles")
  local pb = S.load(dir .. "/" .. m.tiles[1].files.instances)
  T.check(pb:point_count() == m.tiles[1].instances, "a tile's instances read back")
end

-- OBJ and PLY meshes, another name, an absolute folder
local objm = S.export.tiles("tiles_obj", tiles, { format = "obj", name = "part" })
T.check(objm.tiles[1].files.mesh == ("part_%d_%d.obj"):format(objm.tiles[1].ix, objm.tiles[1].iz) and objm.tiles[1].files.instances == nil,
  "format obj, name part, no instances")
local abs = S.out("abs_probe.txt"):match("^(.*)/") .. "/tiles_abs"
if abs:sub(1, 1) == "/" then
  local _, apath = S.export.tiles(abs, level:tiles(OPTS)) -- a call as the last argument: one result
  T.check(apath ~= nil, "mesh:tiles as the last argument of S.export.tiles")
  _, apath = S.export.tiles(abs, tiles, { format = "ply" })
  T.check(apath == abs .. "/tiles.json", "an absolute folder is used as given")
end

-- bad options are refused
T.raises(function() level:tiles {} end, "option 'size' is required", "size is required")
T.raises(function() level:tiles { size = 1, snap = 0.5 } end, "less than a quarter", "snap below size / 4")
T.raises(function() level:tiles { size = 1e-6, snap = 0 } end, "too small for float coordinates", "tiny tiles")
T.raises(function() level:tiles { size = 10, origin = { 0 } } end, "option 'origin'", "origin needs two numbers")
T.raises(function() S.export.tiles("x", { level }, {}) end, "must be the list mesh:tiles returned", "export needs the tiles list")
T.raises(function() S.export.tiles("x", tiles, { format = "fbx" }) end, "option 'format'", "known formats")
T.raises(function() S.export.tiles("../x", tiles) end, "must not contain '..'", "no '..'")
T.done()
