-- Layout rays from Lua: stamp (new mesh + report), curve:project, distance_to,
-- option checks and values-not-mutation.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"
local stamp = S.stamp

local terrain = S.grid { size = {40, 40}, cells = {40, 40} }
local path = S.grid { size = {10, 10}, cells = {5, 5} }
-- lift the path to y = 2 through its P array
local P = path:attr "P"
path = path:set("P", P + {0, 2, 0})

local out, report = stamp(terrain, path, { blend = 4 })
T.check(getmetatable(out).__name == "strata.Mesh", "stamp returns a mesh")
T.check(out ~= terrain and out:hash() ~= terrain:hash(), "a new mesh")
T.check(report.moved > 0 and report.blended > 0 and report.overlapping == 0 and report.missed_targets == 0,
  "report counts")
local lo, hi = out:bounds()
T.near(hi[2], 2, 1e-4, "plateau height")
T.near(lo[2], 0, 0, "far points unchanged")
local _, y0 = terrain:point(1)
T.check(y0 == 0, "the input terrain is unchanged")
T.check(out:has("uv", "point"), "uv kept")

-- a list of targets, and modes
local below = path:set("P", path:attr "P" - {0, 5, 0})   -- y = -3
local o2, r2 = stamp(terrain, { below, path }, { mode = "up" })
local _, hi2 = o2:bounds()
T.near(hi2[2], 2, 1e-4, "mode up uses the target above")
T.check(r2.overlapping == 0, "only the up side is looked at")
local o3, r3 = stamp(terrain, { below, path })
T.check(r3.overlapping > 0, "overlaps counted in both mode")
local o4 = stamp(terrain, path, { mode = "down" })
T.check(o4:hash() == terrain:hash(), "mode down with a target above: unchanged")

-- option errors name this file, in the registry's wording
T.raises(function() stamp(terrain, path, { blend = 1, bleed = 2 }) end,
  "S.stamp: unknown option 'bleed' (did you mean 'blend'?) (known: blend, mode)")
T.raises(function() stamp(terrain, path, { mode = "sideways" }) end,
  "S.stamp: option 'mode' must be one of both, down, up, got \"sideways\"")
T.raises(function() stamp(terrain, { path, 3 }) end, "S.stamp: argument 2 (targets)[2] must be a strata.Mesh, got 3")
T.raises(function() stamp(terrain, S.curve { {0,0,0}, {1,0,0} }) end,
  "S.stamp: argument 2 (targets) must be a strata.Mesh or a list of them")
T.raises(function() stamp(terrain) end, "S.stamp: argument 2 (targets) is missing")
T.raises(function() stamp(path:attr "P", path) end, "S.stamp: argument 1 (terrain) must be a strata.Mesh, got a strata.Array")
T.raises(function() stamp(terrain, path, { blend = -1 }) end, "S.stamp: option 'blend' must be at least 0, got -1")
T.raises(function() stamp(terrain, path, { blend = 0/0 }) end, "S.stamp: option 'blend' must be a finite number")
T.raises(function() stamp(terrain, path, { mode = 1 }) end, "test_stamp.lua:", "errors name the recipe line")
-- an explicit 0 is a value: blend = 0 is the default's no-blend band, not "unset"
local z0, zr = stamp(terrain, path, { blend = 0 })
local d0, dr = stamp(terrain, path)
T.check(z0:hash() == d0:hash() and zr.blended == 0 and dr.blended == 0 and zr.moved == dr.moved,
  "blend = 0 stamps with no blend band")
-- far away target: warning, unchanged
local far = path:set("P", path:attr "P" + {1000, 0, 0})
local o5, r5 = stamp(terrain, far, { blend = 2 })
T.check(r5.missed_targets == 1 and o5:hash() == terrain:hash(), "far target: no effect")

-- project
local hills = S.grid { size = {50, 50}, cells = {25, 25} }
  :displace_noise { kind = "fbm", frequency = 0.03, amplitude = 6, seed = 3 }
local c = S.curve { {-20, 40, -20}, {1, 40, 1}, {20, 40, 10}, {100, 3, 0} }
local draped = c:project(hills, { offset = 1.5 })
T.check(getmetatable(draped).__name == "strata.Curve", "project returns a curve")
local _, y1 = draped:point(2)
local _, yc = c:point(2)
T.check(yc == 40, "the input curve is unchanged")
-- (1, 1) is a grid vertex of hills: find its height
local hy
for i = 1, hills:point_count() do
  local x, y, z = hills:point(i)
  if math.abs(x - 1) < 1e-4 and math.abs(z - 1) < 1e-4 then hy = y end
end
T.near(y1, hy + 1.5, 1e-3, "draped onto the terrain plus offset")
local _, y4 = draped:point(4)
T.check(y4 == 3, "a point outside keeps its height")
-- an explicit offset = 0 is a value: on the surface exactly
local on = c:project(hills, { offset = 0 })
local _, y0b = on:point(2)
T.near(y0b, hy, 1e-3, "offset = 0 drapes onto the surface")
T.check(on:hash() == c:project(hills):hash(), "offset = 0 is the default")
-- any geometry keeps its kind
local pts = c:project(hills, { offset = 1.5 })
T.check(getmetatable(pts).__name == "strata.Curve", "a curve stays a curve")
local cloud = S.points { {1, 40, 1}, {500, 7, 0} }:project(hills, { offset = 2 })
local _, py1 = cloud:point(1)
local _, py2 = cloud:point(2)
T.check(cloud:kind() == "points", "points stay points")
T.near(py1, hy + 2, 1e-3, "points drape too")
T.check(py2 == 7, "a point that misses keeps its height")
T.raises(function() c:project(hills, { ofset = 1 }) end,
  "geometry:project: unknown option 'ofset' (did you mean 'offset'?) (known: offset)")
T.raises(function() c:project(c) end, "geometry:project: argument 1 (surface) must be a strata.Mesh, got a strata.Curve")
T.raises(function() c:project(hills, { offset = 1 / 0 }) end, "geometry:project: option 'offset' must be a finite number")
T.raises(function() c:project(hills, 2) end, "geometry:project: expected a table of options")

-- distance_to
local flat = S.grid { size = {20, 20}, cells = {20, 20} }
local patch = S.grid { size = {6, 6}, cells = {3, 3} }
for _, mode in ipairs { "vertical", "3d" } do
  local m = flat:distance_to(patch, { blend = 4, mode = mode, name = "near" })
  local a = m:attr("near", "point")
  T.check(a ~= nil and #a == flat:point_count(), mode .. ": attribute written")
  local mn, mx = a:range()
  T.near(mn, 0, 1e-6, mode .. ": 0 on the surface")
  T.near(mx, 1, 0, mode .. ": 1 beyond blend")
  T.check(not m:has_nonfinite(), mode .. ": finite")
end
T.check(flat:distance_to(patch, { blend = 2 }):has("mask"), "default name mask")
T.raises(function() flat:distance_to(patch, {}) end, "geometry:distance_to: option 'blend' is required")
T.raises(function() flat:distance_to(patch) end, "geometry:distance_to: option 'blend' is required")
T.raises(function() flat:distance_to(patch, { blend = 0 }) end, "geometry:distance_to: option 'blend' must be more than 0, got 0")
T.raises(function() flat:distance_to(patch, { blend = 1, mode = "2d" }) end,
  "geometry:distance_to: option 'mode' must be one of vertical, 3d, got \"2d\"")
T.raises(function() flat:distance_to(patch, { blend = 1, name = "P" }) end,
  "geometry:distance_to: option 'name' must be 1 to 63 characters and not P")
T.raises(function() flat:distance_to(patch, { blend = 1, name = "" }) end, "option 'name' must be 1 to 63 characters")
T.raises(function() flat:distance_to(patch, { blend = 1, name = string.rep("n", 64) }) end, "option 'name' must be 1 to 63")
T.check(flat:distance_to(patch, { blend = 1, name = string.rep("n", 63) }):has(string.rep("n", 63)), "63 characters fit")
T.raises(function() flat:distance_to(flat:attr "P", { blend = 1 }) end,
  "geometry:distance_to: argument 1 (other) must be a strata.Mesh, got a strata.Array")
local dpts = S.points { {0, 0, 0}, {9, 0, 9} }:distance_to(patch, { blend = 2 })
T.check(dpts:kind() == "points" and dpts:attr("mask")[1] == 0, "points keep their kind and get the mask")

T.done()
