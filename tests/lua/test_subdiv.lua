-- Primitives and subdivision from Lua: S.box / S.sphere / S.torus (closed,
-- outward, N and uv), mesh:subdivide (counts, stats, inherited face
-- attributes, determinism) and bad input naming the option and value.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local function closed(m)
  local e = m:edges()
  return e.open == 0 and e.nonmanifold == 0 and e.misoriented == 0
end
local function euler(m) return m:point_count() - m:edges().edges + m:face_count() end

-- primitives
local box = S.box { size = {2, 3, 4}, center = {0, 1.5, 0}, divisions = {2, 3, 4} }
T.check(getmetatable(box).__name == "strata.Mesh", "box is a mesh")
T.check(box:face_count() == 2 * (2 * 3 + 3 * 4 + 4 * 2), "box faces")
T.check(closed(box) and euler(box) == 2, "box closed, sphere-like")
T.near(box:signed_volume(), 24, 1e-4, "box volume")
T.check(box:has("N", "point") and box:has("uv", "vertex"), "box N and uv")
local cube = S.box { size = 1, divisions = 1 }
T.check(cube:face_count() == 6 and cube:point_count() == 8, "unit box")
local d3 = S.box { divisions = 3 }
T.check(d3:face_count() == 54, "divisions = n for all axes")

local sphere = S.sphere { radius = 2, center = {1, 0, 0}, segments = 8 }
T.check(sphere:face_count() == 6 * 64 and closed(sphere) and euler(sphere) == 2, "sphere closed")
T.check(sphere:signed_volume() > 0, "sphere outward")
T.near(sphere:signed_volume() / (4 / 3 * math.pi * 8), 1, 0.03, "sphere volume")
local default_sphere = S.sphere {}
T.check(default_sphere:face_count() == 6 * 64, "sphere defaults")

local torus = S.torus { major = 3, minor = 1, segments = 24, rings = 12 }
T.check(torus:face_count() == 24 * 12 and closed(torus) and euler(torus) == 0, "torus closed, genus 1")
T.near(torus:signed_volume() / (2 * math.pi ^ 2 * 3), 1, 0.07, "torus volume (polygonal: a little less)")
T.check(torus:has("uv", "vertex") and torus:has("N", "point"), "torus N and uv")

-- subdivide
local smooth, st = cube:subdivide { levels = 2 }
T.check(smooth:face_count() == 6 * 16 and closed(smooth), "catmark default scheme")
T.check(st.faces == 96 and st.points == smooth:point_count() and st.levels == 2 and st.scheme == "catmark", "stats")
T.check(st.estimate_bytes > 0 and st.refine_s >= 0 and st.build_s >= 0 and st.dropped == 0, "stats timings")
T.check(smooth:signed_volume() < 1 and smooth:signed_volume() > 0.32, "shrinks toward the limit surface (0.329)")
T.check(cube:face_count() == 6, "the input is unchanged")
local one = cube:subdivide()
T.check(one:face_count() == 24, "one level by default")

local tri = sphere:triangulate()
local loop = tri:subdivide { levels = 2, scheme = "loop" }
T.check(loop:face_count() == tri:face_count() * 16 and closed(loop), "loop on triangles")
local lin = cube:subdivide { levels = 1, scheme = "bilinear" }
T.near(lin:signed_volume(), 1, 1e-5, "bilinear keeps the shape")
local suv = box:subdivide { levels = 1, smooth_uv = true }
T.check(suv:has("uv", "vertex"), "smooth_uv keeps uv")

-- face attributes are inherited: a per-face number and a 0/1 mark
local n = box:face_count()
local src, grp = {}, {}
for i = 1, n do src[i] = i; grp[i] = (i <= 6) and 1 or 0 end
-- (Lua arrays are float: int face attributes are covered by tests/c/test_subdiv.c)
local tagged = box:set("src", S.array(src), "face"):set("first", S.array(grp), "face")
local sub = tagged:subdivide { levels = 2 }
local s2, g2 = sub:attr("src", "face"), sub:attr("first", "face")
local per, groups = {}, 0
for i = 1, sub:face_count() do
  per[s2[i]] = (per[s2[i]] or 0) + 1
  groups = groups + g2[i]
end
local all16 = true
for i = 1, n do all16 = all16 and per[i] == 16 end
T.check(all16, "every face has 16 children with its source")
T.check(groups == 6 * 16, "group face count scales by 4^levels")

-- deterministic
T.check(box:subdivide { levels = 2 }:hash() == box:subdivide { levels = 2 }:hash(), "same hash twice")

-- bad input
T.raises(function() cube:subdivide { level = 2 } end, "unknown option 'level'")
T.raises(function() cube:subdivide { levels = 7 } end, "option 'levels' must be a whole number from 0 to 6, got 7")
T.raises(function() cube:subdivide { levels = 1.5 } end, "got 1.5")
T.raises(function() cube:subdivide { scheme = "sqrt3" } end, "option 'scheme' must be one of catmark, loop, bilinear, got \"sqrt3\"")
T.raises(function() cube:subdivide { scheme = 3 } end, "option 'scheme' must be a string, got 3")
T.raises(function() cube:subdivide { scheme = "loop" } end, "face 0 has 4 corners")
T.raises(function() cube:subdivide { smooth_uv = 1 } end, "smooth_uv")
T.raises(function() cube:subdivide { corner_angle = 0 } end, "option 'corner_angle' must be more than 0 and at most 180, got 0")
T.check(S.grid { size = {2, 2}, cells = {4, 4} }:subdivide { corner_angle = 90, scheme = "loop" }:face_count() == 32 * 4,
  "corner_angle accepted")
T.raises(function() S.box { size = {1, -2, 1} } end, "option 'size'[2] must be more than 0, got -2")
T.raises(function() S.box { size = 0 } end, "option 'size' must be more than 0, got 0")
T.raises(function() S.box { size = {1, 2} } end, "option 'size' must be a number or a list of 3 numbers (got 2)")
T.raises(function() S.box { divisions = 0 } end, "option 'divisions' must be a whole number from 1 to 65535, got 0")
T.raises(function() S.box { divisions = {1, 2.5, 1} } end, "got 2.5")
T.raises(function() S.box { center = {0, 0 / 0, 0} } end, "option 'center'[2] must be a finite number, got NaN")
T.raises(function() S.box { divisions = 60000 } end, "2.16e+10 faces")
T.raises(function() S.box { sise = 1 } end, "unknown option 'sise'")
T.raises(function() S.sphere { radius = -1 } end, "option 'radius' must be more than 0, got -1")
T.raises(function() S.sphere { segments = 0 } end, "option 'segments' must be a whole number")
T.raises(function() S.torus { major = 1, minor = 2 } end, "minor (2) must be less than major (1)")
T.raises(function() S.torus { rings = 2 } end, "option 'rings' must be a whole number from 3")
T.raises(function() S.torus { minor = 0 } end, "option 'minor' must be more than 0, got 0")

-- levels = 0 is the mesh as it is (Houdini's depth 0), so recipes need no special case
local same, r0 = cube:subdivide { levels = 0 }
T.check(same:hash() == cube:hash() and r0.levels == 0 and r0.faces == cube:face_count(), "levels = 0 returns the mesh unchanged")
T.done()
