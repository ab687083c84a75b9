-- The curve surface: smooth, resample, sweep, length, the built-in profiles,
-- per-point width/tilt through g:set, and errors that name this file and line.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local function line() return debug.getinfo(2, "l").currentline end

-- length and values-not-mutation
local c = S.curve { {0,0,0}, {10,0,0}, {10,0,10} }
T.near(c:length(), 20, 1e-6, "length")
local sq = S.curve { {0,0,0}, {10,0,0}, {10,0,10}, {0,0,10}, closed = true }
T.near(sq:length(), 40, 1e-6, "closed length includes the closing segment")

-- smooth: catmull-rom passes through the points
local sm = c:smooth { method = "catmull-rom", segments = 10 }
T.check(tostring(sm) == "strata.Curve: 21 points, open", tostring(sm))
T.check(#c == 3, "smooth leaves its input alone")
local x, y, z = sm:point(11)
T.check(x == 10 and y == 0 and z == 0, "passes through the middle control point")
local bz = c:smooth { method = "bezier" }
T.check(#bz == 17 and bz:kind() == "curve", "bezier, 8 segments by default")
local bx, _, bzz = bz:point(#bz)
T.check(bx == 10 and bzz == 10, "bezier keeps the end point")
T.check(#sq:smooth {} == 32 and sq:smooth():closed(), "closed stays closed")

-- resample keeps the end point; attributes follow
local wide = c:set("width", S.array { 1, 3, 3 })
local rs = wide:resample { spacing = 1 }
T.check(#rs == 21, "20 m at 1 m spacing: 21 points")
local ex, _, ez = rs:point(21)
T.check(ex == 10 and ez == 10, "end point kept")
T.near(rs:attr("width")[6], 2, 1e-6, "width interpolated by arc length")

-- sweep a flat strip: faces up, u/v, groups, normals
local road = S.curve { {0,0,0}, {0,0,20}, {10,0,40} }:smooth { segments = 8 }:resample { spacing = 2 }
local flat = S.profile.flat { width = 6 }
T.check(tostring(flat) == "strata.Curve: 2 points, open")
local m = road:sweep(flat)
T.check(m:kind() == "mesh" and m:has("uv", "vertex") and m:has("N", "point") and m:has("group:side", "face"))
local N = m:attr "N"
T.check(N:component(2):range() > 0.99, "a strip drawn left to right faces up")
local uv = m:attr "uv"
local vlo, vhi = uv:component(2):range()
T.near(vlo, 0, 0, "v starts at 0")
T.near(vhi, road:length(), 1e-3, "v = arc length in metres")
-- width widens, tilt banks
local lo, hi = m:bounds()
local w2 = S.curve { {0,0,0}, {0,0,10} }:set("width", S.array { 2, 2 }):sweep(flat)
local wlo, whi = w2:bounds()
T.near(whi[1] - wlo[1], 12, 1e-5, "width 2 doubles a 6 m strip")
local tilted = S.curve { {0,0,0}, {0,0,10} }:set("tilt", S.array { 90, 90 }):sweep(flat)
local tlo, thi = tilted:bounds()
T.near(thi[2] - tlo[2], 6, 1e-5, "tilt 90 stands the strip on its side")

-- closed solids
local tube = S.curve { {0,0,0}, {0,2,10}, {5,2,20} }:smooth { segments = 8 }
  :sweep(S.profile.circle { radius = 1, segments = 16 }, { caps = true })
T.check(tube:edges().closed and tube:signed_volume() > 0, "capped tube is a closed solid")
local torus = S.curve { {10,0,0}, {0,0,10}, {-10,0,0}, {0,0,-10}, closed = true }:smooth { segments = 16 }
  :sweep(S.profile.circle {})
T.check(torus:edges().closed and torus:signed_volume() > 0, "torus")
local arch = S.curve { {0,0,0}, {0,0,8} }:sweep(S.profile.arch { width = 10, height = 6, thickness = 1 }, { caps = true })
T.check(arch:edges().closed and not arch:has_nonfinite(), "arch solid")
local bank = S.profile.u { width = 8, bank_height = 2, bank_width = 3 }
local bx1, by1 = bank:point(1)
T.check(#bank == 4 and bx1 == -7 and by1 == 2, "U profile: banks up each side")
T.check(#road:sweep(bank) > 0)

-- errors name this file and line, in the registry's wording
T.raises(function() return m:sweep(flat) end, "strata.Mesh has no method 'sweep' (it is a method of strata.Curve)")
T.raises(function() return m:sweep(flat) end, "test_curve.lua:" .. line() .. ":")
T.raises(function() return road:sweep(m) end, "curve:sweep: argument 1 (profile) must be a strata.Curve, got a strata.Mesh")
T.raises(function() return road:sweep() end, "curve:sweep: argument 1 (profile) is missing")
-- smooth is a Curve method: a mesh has none (a future mesh smooth cannot collide)
T.raises(function() return m:smooth {} end, "strata.Mesh has no method 'smooth' (it is a method of strata.Curve")
T.raises(function() return m:smooth {} end, "test_curve.lua:" .. line() .. ":")
T.raises(function() return c.smooth(m, {}) end, "curve:smooth: expected a strata.Curve to call it on")
T.raises(function() return m:length() end, "strata.Mesh has no method 'length' (it is a method of strata.Curve")
T.raises(function() return c:smooth { method = "spline" } end,
  "curve:smooth: option 'method' must be one of catmull-rom, bezier, got \"spline\"")
T.raises(function() return c:smooth { segs = 4 } end,
  "curve:smooth: unknown option 'segs' (known: method, segments)")
T.raises(function() return c:smooth { segments = 0 } end, "curve:smooth: option 'segments' must be a whole number from 1 to 1024, got 0")
T.raises(function() return c:smooth { segments = 1.5 } end, "curve:smooth: option 'segments' must be a whole number")
T.raises(function() return c:resample {} end, "curve:resample: option 'spacing' is required")
T.raises(function() return c:resample { spacing = -1 } end, "curve:resample: option 'spacing' must be more than 0, got -1")
T.raises(function() return c:resample { spacing = 0 } end, "curve:resample: option 'spacing' must be more than 0, got 0")
T.raises(function() return c:resample { spacing = 0 / 0 } end, "curve:resample: option 'spacing' must be a finite number")
T.raises(function() return c:length(1) end, "curve:length: takes 0 arguments; got 1")
T.raises(function() return road:sweep(flat, { cap = true }) end, "curve:sweep: unknown option 'cap' (did you mean 'caps'?) (known: caps)")
T.raises(function() return road:sweep(flat, { caps = 1 }) end, "curve:sweep: option 'caps' must be true or false, got 1")
T.raises(function() return S.curve { {0,0,0} }:smooth() end, "at least 2 points")
T.raises(function() return S.curve { {0,0,0}, {1,0,0}, {1,0,0} }:sweep(flat) end,
  "sweep: path: points 2 and 3 coincide")
local bow = S.curve { {0,0,0}, {1,1,0}, {1,0,0}, {0,1,0}, closed = true }
T.raises(function() return road:sweep(bow) end, "segments 1 (points 1-2) and 3 (points 3-4) cross")
T.raises(function() return S.profile.circle { radius = 0 } end, "S.profile.circle: option 'radius' must be more than 0, got 0")
T.raises(function() return S.profile.circle { segments = 2 } end, "S.profile.circle: option 'segments' must be a whole number from 3 to 4096, got 2")
T.raises(function() return S.profile.flat { segments = 0 } end, "S.profile.flat: option 'segments' must be a whole number from 1 to 4096, got 0")
T.raises(function() return S.profile.u { bank_height = 0 } end, "S.profile.u: option 'bank_height' must be more than 0, got 0")
T.raises(function() return S.profile.arch { thickness = 5 } end,
  "S.profile.arch: thickness (5) must be less than half the width (5) and the height (6)")
T.raises(function() local _ = S.profile.arch { thickness = 5 } end, "test_curve.lua:" .. line() .. ":")
T.raises(function() return S.profile.arch { segments = 1 } end, "S.profile.arch: option 'segments' must be a whole number from 2 to 4096, got 1")
T.raises(function() return S.profile.flat { width = 1, height = 2 } end, "S.profile.flat: unknown option 'height'")
T.raises(function() return c:set("width", S.array { 1, -1, 1 }):sweep(flat) end, "'width' at point 2 is -1")
-- a released (<close>d) curve is refused by name, not with Lua's "bad argument"
local gone
do
  local tmp <close> = S.curve { {0,0,0}, {1,0,0} }
  gone = tmp
end
T.raises(function() return gone:length() end, "curve:length: the curve has been released")
T.raises(function() return road:sweep(gone) end, "curve:sweep: the profile has been released")
local ok, err = pcall(function() return S.curve { {0,0,0}, {0,0,0} }:length() end)
T.check(not ok and tostring(err):find("test_curve.lua:" .. (line() - 1) .. ":", 1, true) ~= nil, tostring(err))

T.done()
