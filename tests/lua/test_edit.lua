-- Editing from Lua: g:transform (meshes, points, curves; mirrors stay outward),
-- c:slice by index and length (with wrap-around), m:select / m:delete by group
-- and mask, m:group_mask, and bad input worded by the registry (operation,
-- option, value, this file and line).
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local function line() return debug.getinfo(2, "l").currentline end
local function closed(m)
  local e = m:edges()
  return e.open == 0 and e.nonmanifold == 0 and e.misoriented == 0
end

-- transform
local box = S.box { size = { 2, 1, 3 }, divisions = 2 }
local v0 = box:signed_volume()
local moved = box:transform { translate = { 10, 0, 0 } }
local mn, mx = moved:bounds()
T.near(mn[1], 9, 1e-6, "translate moves the bounds")
T.near(mx[1], 11, 1e-6)
T.check(moved:hash() ~= box:hash() and getmetatable(moved).__name == "strata.Mesh", "a new mesh")
local bmn = box:bounds()
T.near(bmn[1], -1, 1e-6, "the input is unchanged")

local s = box:transform { scale = { 2, 3, 0.5 }, rotate = { 10, 20, 30 } }
T.near(s:signed_volume(), v0 * 3, 1e-3, "volume scales by the determinant")
T.check(closed(s), "still closed and consistently oriented")
local N = s:attr("N", "point")
local unit = true
for i = 1, #N do
  local n = N[i]
  unit = unit and math.abs(math.sqrt(n[1] ^ 2 + n[2] ^ 2 + n[3] ^ 2) - 1) < 1e-5
end
T.check(unit, "normals renormalised")

local mirrored = box:transform { scale = { -1, 1, 1 } }
T.near(mirrored:signed_volume(), v0, 1e-3, "a mirror keeps the volume positive")
T.check(closed(mirrored), "a mirror stays consistently oriented")

local r = S.box { size = 1, center = { 1, 0, 0 } }:transform { rotate = { 0, 90, 0 } }
local rmn, rmx = r:bounds()
T.check(rmn[3] == -1.5 and rmx[3] == -0.5 and rmn[1] == -0.5, "rotate Y 90: +X goes to -Z, exactly")
local piv = S.box { size = 2, center = { 1, 1, 1 } }:transform { scale = 2, pivot = { 2, 2, 2 } }
local pmn, pmx = piv:bounds()
T.check(pmn[1] == -2 and pmx[1] == 2 and pmx[2] == 2, "scaling about a corner keeps it")
local ord = S.box { size = 2 }:transform { scale = 2, translate = { 1, 0, 0 }, order = "trs" }
local omn = ord:bounds()
T.check(omn[1] == 0, "trs: the translation is scaled too")

local pts = S.points { { 0, 0, 0 }, { 1, 0, 0 } }:transform { translate = { 0, 2, 0 } }
local _, py = pts:point(2)
T.check(pts:kind() == "points" and py == 2, "points transform")
local loop = S.curve { { 0, 0, 0 }, { 4, 0, 0 }, { 4, 0, 4 }, { 0, 0, 4 }, closed = true }
local lt = loop:transform { scale = 0.5 }
T.check(lt:kind() == "curve" and lt:closed(), "curves stay curves")
T.near(lt:length(), 8, 1e-6, "curve length scales")

-- slice
local path = S.curve { { 0, 0, 0 }, { 1, 0, 0 }, { 2, 0, 0 }, { 3, 0, 0 }, { 4, 0, 0 } }:set("width", S.array { 0, 1, 2, 3, 4 })
local a = path:slice { from = 2, to = 4 }
T.check(#a == 3 and not a:closed() and a:kind() == "curve", "by index, inclusive")
T.check(a:attr("width")[1] == 1 and a:attr("width")[3] == 3, "attributes copied")
local b = path:slice { from = 0.5, to = 2.5, by = "length" }
T.check(#b == 4, "by length: interpolated ends and the points between")
T.near(b:length(), 2, 1e-6, "by length: the asked length")
T.near(b:attr("width")[1], 0.5, 1e-6, "end attributes interpolated")
local w = loop:slice { from = 3, to = 1 }
T.check(#w == 3 and not w:closed(), "a closed curve wraps through its seam")
local wx, _, wz = w:point(3)
T.check(wx == 0 and wz == 0, "wrap ends on point 1")
local wl = loop:slice { from = 14, to = 2, by = "length" }
T.check(#wl == 3, "wrap by length: end, point 1, end")
T.near(wl:length(), 4, 1e-6, "wrap by length: 16 - 14 + 2 metres")
local full = loop:slice { from = 0, to = loop:length(), by = "length" }
T.check(#full == 5, "the whole loop opened at the seam")

-- select, delete, group_mask
local solid = S.grid { size = { 4, 4 }, cells = { 4, 4 } }:extrude { depth = 2 }
local nf = solid:face_count()
local top = solid:select { group = "top" }
T.check(top:face_count() == 32 and top:point_count() == 25, "select a group: its faces and points")
local rest = solid:delete { group = "top" }
T.check(rest:face_count() == nf - 32, "delete: the others")
T.check(rest:edges().open == 16, "the open box's rim")
local two = solid:select { group = { "top", "bottom" } }
T.check(two:face_count() == 64, "a list of groups")
local fmask = {}
for f = 1, nf do fmask[f] = f <= 5 and 1 or 0 end
local first = solid:set("first", S.array(fmask), "face")
T.check(first:select { where = first:attr("first", "face") }:face_count() == 5, "a per-face mask")
T.check(first:select { where = first:attr("first", "face"), group = "walls" }:face_count() == 0, "group and mask: both")
T.check(first:delete { where = first:attr("first", "face") }:face_count() == nf - 5, "delete by mask")
local tm = solid:group_mask("top")
local on = 0
for i = 1, #tm do on = on + tm[i] end
T.check(#tm == solid:point_count() and on == 25, "group_mask: 1 on the group's points")
T.check(solid:select { where = tm }:face_count() == 32, "a point mask: faces with all points in")
T.check(solid:select { where = tm, points = "any" }:face_count() == nf - 32, "any point: top and walls")
local kept = first:select { group = "top" }
T.check(kept:has("first", "face") and kept:has("uv", "point") == solid:has("uv", "point"), "attributes follow")

-- bad input: the registry's wording, naming this file and line
local l
l = line(); T.raises(function() box:transform { scale = { 1, 0, 1 } } end,
  "test_edit.lua:" .. l .. ": geometry:transform: option 'scale'[2] must not be 0")
T.raises(function() box:transform { rotate = "x" } end, "geometry:transform: option 'rotate' must be a number or a list of 3 numbers")
T.raises(function() box:transform { order = "xyz" } end, "geometry:transform: option 'order' must be one of srt, str, rst, rts, tsr, trs, got \"xyz\"")
T.raises(function() box:transform { translat = 1 } end, "geometry:transform: unknown option 'translat' (did you mean 'translate'?)")
T.raises(function() box:transform { scale = 1e39 } end, "option 'scale' must be a finite number")
l = line(); T.raises(function() path:slice { from = 2, to = 9 } end,
  "test_edit.lua:" .. l .. ": curve:slice: to = 9 is outside the curve's 5 points (1 to 5)")
T.raises(function() path:slice { from = 1, to = 5, by = "length" } end, "curve:slice: to = 5 m is outside the curve's length (0 to 4 m)")
T.raises(function() path:slice { from = 1.5, to = 3 } end, "curve:slice: option 'from' must be a whole point number when by = \"index\", got 1.5")
T.raises(function() path:slice { from = 4, to = 2 } end, "curve:slice: from (4) is after to (2) on an open curve")
T.raises(function() path:slice { from = 2, to = 2 } end, "a slice needs at least 2 points")
T.raises(function() path:slice { to = 2 } end, "curve:slice: option 'from' is required")
T.raises(function() path:slice { from = 1, to = 2, by = "arc" } end, "option 'by' must be one of index, length, got \"arc\"")
T.raises(function() box:slice { from = 1, to = 2 } end, "has no method 'slice' (it is a method of strata.Curve)")
l = line(); T.raises(function() solid:select { group = "roof" } end,
  "test_edit.lua:" .. l .. ": mesh:select: the mesh has no face group 'roof' (its groups: top, walls, bottom)")
T.raises(function() solid:delete { group = { "top", 3 } } end, "mesh:delete: option 'group'[2] must be a group name (a non-empty string), got 3")
T.raises(function() solid:select {} end, "mesh:select: give group, where or both")
T.raises(function() solid:select { group = "top", points = "any" } end, "option 'points' applies to a where mask")
T.raises(function() solid:select { where = S.array { 1, 0, 1 } } end, "mesh:select: the mask has 3 values; the mesh has")
T.raises(function() solid:select { where = first:attr("first", "face"), points = "all" } end, "mesh:select: the mask is read per point")
T.raises(function() solid:select { where = solid:attr("P") } end, "mesh:select: option 'where' must be an Array of single numbers")
T.raises(function() solid:select { where = { 1, 0 } } end, "mesh:select: option 'where' must be a strata.Array")
T.raises(function() solid:group_mask("roof") end, "mesh:group_mask: the mesh has no face group 'roof'")
T.raises(function() solid:group_mask() end, "mesh:group_mask: argument 1 (name) is missing")
T.raises(function() path:select { group = "top" } end, "has no method 'select'")

T.done()
