-- Layout rays from Lua: stamp (new mesh + report), curve:project, distance_to,
-- option checks and values-not-mutation.
local S = require "strata"
local core = require "strata.core"
local T = dofile "tests/lua/testlib.lua"
local stamp = S.stamp or core.stamp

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

-- option errors name this file
T.raises(function() stamp(terrain, path, { blend = 1, bleed = 2 }) end, "unknown option 'bleed'")
T.raises(function() stamp(terrain, path, { mode = "sideways" }) end, "unknown mode 'sideways'")
T.raises(function() stamp(terrain, { path, 3 }) end, "target 2 must be a strata.Mesh")
T.raises(function() stamp(terrain, path, { blend = -1 }) end, "blend must be >= 0")
T.raises(function() stamp(terrain, path, { blend = 0/0 }) end, "must be finite")
T.raises(function() stamp(terrain, path, { mode = 1 }) end, "test_stamp.lua:", "errors name the recipe line")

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
T.raises(function() c:project(hills, { ofset = 1 }) end, "unknown option 'ofset'")
T.raises(function() c:project(c) end, "strata.Mesh expected")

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
T.raises(function() flat:distance_to(patch, {}) end, "'blend' (metres) is required")
T.raises(function() flat:distance_to(patch, { blend = 1, mode = "2d" }) end, "unknown mode '2d'")

T.done()
