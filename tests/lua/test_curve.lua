-- The curve surface: smooth, resample, sweep, length, the built-in profiles,
-- per-point width/tilt through g:set, and errors that name this file and line.
local S = require "strata"
local core = require "strata.core"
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
local flat = core.profile_flat { width = 6 }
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
  :sweep(core.profile_circle { radius = 1, segments = 16 }, { caps = true })
T.check(tube:edges().closed and tube:signed_volume() > 0, "capped tube is a closed solid")
local torus = S.curve { {10,0,0}, {0,0,10}, {-10,0,0}, {0,0,-10}, closed = true }:smooth { segments = 16 }
  :sweep(core.profile_circle {})
T.check(torus:edges().closed and torus:signed_volume() > 0, "torus")
local arch = S.curve { {0,0,0}, {0,0,8} }:sweep(core.profile_arch { width = 10, height = 6, thickness = 1 }, { caps = true })
T.check(arch:edges().closed and not arch:has_nonfinite(), "arch solid")
local bank = core.profile_u { width = 8, bank_height = 2, bank_width = 3 }
local bx1, by1 = bank:point(1)
T.check(#bank == 4 and bx1 == -7 and by1 == 2, "U profile: banks up each side")
T.check(#road:sweep(bank) > 0)

-- errors name this file and line
T.raises(function() return m:sweep(flat) end, "sweep: expected a strata.Curve, got strata.Mesh")
T.raises(function() return m:sweep(flat) end, "test_curve.lua:" .. line() .. ":")
T.raises(function() return road:sweep(m) end, "sweep: profile: expected a strata.Curve, got strata.Mesh")
T.raises(function() return m:smooth {} end, "smooth: expected a strata.Curve")
T.raises(function() return m:length() end, "length: expected a strata.Curve")
T.raises(function() return c:smooth { method = "spline" } end, "unknown method 'spline' (catmull-rom, bezier)")
T.raises(function() return c:smooth { segs = 4 } end, "smooth: unknown option 'segs' (known: method, segments)")
T.raises(function() return c:resample {} end, "resample: 'spacing' (metres) is required")
T.raises(function() return c:resample { spacing = -1 } end, "'spacing' must be a positive number")
T.raises(function() return road:sweep(flat, { cap = true }) end, "sweep: unknown option 'cap' (known: caps)")
T.raises(function() return S.curve { {0,0,0} }:smooth() end, "at least 2 points (got 1)")
T.raises(function() return S.curve { {0,0,0}, {1,0,0}, {1,0,0} }:sweep(flat) end,
  "sweep: path: points 2 and 3 coincide")
local bow = S.curve { {0,0,0}, {1,1,0}, {1,0,0}, {0,1,0}, closed = true }
T.raises(function() return road:sweep(bow) end, "segments 1 (points 1-2) and 3 (points 3-4) cross")
T.raises(function() return core.profile_circle { radius = 0 } end, "'radius' must be a positive number")
T.raises(function() return core.profile_arch { thickness = 5 } end, "profile_arch: thickness 5")
T.raises(function() return core.profile_flat { width = 1, height = 2 } end, "profile_flat: unknown option 'height'")
T.raises(function() return c:set("width", S.array { 1, -1, 1 }):sweep(flat) end, "'width' at point 2 is -1")
local ok, err = pcall(function() return S.curve { {0,0,0}, {0,0,0} }:length() end)
T.check(not ok and tostring(err):find("test_curve.lua:" .. (line() - 1) .. ":", 1, true) ~= nil, tostring(err))

T.done()
