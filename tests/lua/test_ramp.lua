-- Range maps (issue 12): S.ramp and S.color_ramp on Arrays and numbers.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local r = S.ramp { { 0.4, 0 }, { 0.6, 1 }, { 1, 0 } }
T.near(r(0), 0, 1e-12, "below the first key: its value")
T.near(r(0.5), 0.5, 1e-12, "linear between keys")
T.near(r(0.8), 0.5, 1e-12, "on the way down")
T.near(r(2), 0, 1e-12, "above the last key: its value")
local sm = S.ramp { { 0, 0 }, { 1, 1 }, interp = "smooth" }
T.near(sm(0.25), 0.15625, 1e-12, "smoothstep: 3t^2 - 2t^3")
local st = S.ramp { { 1, 0 }, { 0, 5 }, interp = "constant" }
T.near(st(0.5), 5, 1e-12, "constant, keys sorted by x")
local a = S.array { 0, 0.5, 0.8, 2 }
local v = r(a):totable()
T.check(math.abs(v[1]) < 1e-7 and math.abs(v[2] - 0.5) < 1e-7 and math.abs(v[3] - 0.5) < 1e-6 and v[4] == 0,
  "on an Array: the same values as on numbers")
local c = S.color_ramp { { 0, "#000000" }, { 1, { 1, 0.5, 0 } } }
local cd = c(S.array { 0.5 }):totable()
T.check(c(S.array { 0.5 }):components() == 3 and math.abs(cd[1] - 0.5) < 1e-6 and math.abs(cd[2] - 0.25) < 1e-6 and cd[3] == 0,
  "a colour ramp gives RGB")
local ca = S.color_ramp { { 0, "#ff000080" }, { 1, "#00ff00" } }
local srgb = S.color_ramp { { 0, "#808080" } }(S.array { 0 }):totable()
T.check(math.abs(srgb[1] - 0.2158605) < 1e-5, ("a hex colour is sRGB: #80 is %.6f linear"):format(srgb[1]))
T.check(ca(S.array { 0 }):components() == 4 and math.abs(ca(S.array { 1 }):totable()[4] - 1) < 1e-6, "an alpha key makes RGBA, missing alphas are 1")
local g = S.grid { size = { 4, 4 }, cells = { 4, 4 } }
local m = g:set("Cd", c(g:attr("P"):component(1):remap(-2, 2)))
T.check(m:attr("Cd"):components() == 3, "vertex colours from a ramp")
T.raises(function() S.ramp { { 0, 0 }, interp = "cubic" } end, "interp must be", "a bad interp")
T.raises(function() S.color_ramp { { 0, "#zz0000" } } end, "not \"#rrggbb\"", "a bad colour")
T.raises(function() S.ramp {} end, "at least one key", "no keys")
T.raises(function() r(g:attr "P") end, "one component", "a vector array")
T.done()
