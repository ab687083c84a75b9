-- The operation registry (lua/strata/registry.lua): one parser, one wording,
-- per-kind method tables, declarations checked at start-up.
local S = require "strata"
local R = require "strata.registry"
local T = dofile("tests/lua/testlib.lua")

-- unknown options list the known ones and suggest the nearest
T.raises(function() S.grid { sise = 10 } end, "S.grid: unknown option 'sise' (did you mean 'size'?) (known: cells, center, size)")
T.raises(function() S.grid { zzz = 10 } end, "unknown option 'zzz' (known: cells, center, size)")
-- the recipe's line comes first
T.raises(function() S.grid { cells = 0 } end, "test_registry.lua:")
-- wrong types and ranges: operation, option, rule, value
T.raises(function() S.grid { cells = "ten" } end, "S.grid: option 'cells' must be a number or a list of 2 numbers")
T.raises(function() S.grid { cells = { 10, 0.5 } } end, "S.grid: option 'cells'[2] must be a whole number, got 0.5")
T.raises(function() S.box { size = 0 / 0 } end, "S.box: option 'size' must be a finite number, got NaN")
T.raises(function() S.box():subdivide { levels = 9 } end, "mesh:subdivide: option 'levels' must be a whole number from 0 to 6, got 9")
T.raises(function() S.box():subdivide { scheme = "sqrt3" } end, "must be one of catmark, loop, bilinear, got \"sqrt3\"")
T.raises(function() S.box():subdivide { smooth_uv = 1 } end, "option 'smooth_uv' must be true or false, got 1")
T.raises(function() S.box():subdivide "levels" end, "mesh:subdivide: expected a table of options")
T.raises(function() S.box():subdivide({}, {}) end, "mesh:subdivide: takes 0 arguments and an options table; got 2")
T.raises(function() S.heightmap {} end, "S.heightmap: option 'path' is required")

-- an explicit 0 is a value, not "the default"
local o = R.parse(R.find("S.grid")[1], { center = 0 })
T.check(o.center[1] == 0 and o.center[2] == 0 and o.center[3] == 0, "center = 0 expands to {0, 0, 0}")
local p = R.parse(R.find("S.preview")[1], { azimuth = 0 })
T.check(p.azimuth == 0 and p.elevation == 35, "preview azimuth = 0 stays 0 (the default is 35)")
-- defaults fill absent options; vectors are expanded
local g = R.parse(R.find("S.grid")[1], nil)
T.check(g.size[1] == 100 and g.size[2] == 100 and g.cells[1] == 100, "grid defaults")
T.check(math.type(g.cells[1]) == "integer", "whole numbers reach C as integers")

-- parameter views work wherever a table is expected
local P = S.params { size = { 40, 20 }, cells = 8, pts = { { 0, 0, 0 }, { 1, 0, 0 }, { 2, 0, 1 } } }
local grid = S.grid { size = P.size, cells = P.cells }
T.check(grid:point_count() == 81, "a parameter view as a vector option")
local lo, hi = grid:bounds()
T.near(hi[1] - lo[1], 40, 1e-4, "the view's values are used")
T.check(S.curve(P.pts):point_count() == 3, "a parameter view as a point list")
T.check(S.curve { P.pts[1], P.pts[2] }:point_count() == 2, "views as points")

-- a curve needs 2 points (3 when closed), refused when made
T.raises(function() S.curve { { 0, 0, 0 } } end, "S.curve: option 'points' needs at least 2 points (got 1)")
T.raises(function() S.curve { { 0, 0, 0 }, { 1, 0, 0 }, closed = true } end, "a closed curve needs 3 or more points")

-- per-kind method tables: a missing method names the kind that has it
T.raises(function() S.curve { { 0, 0, 0 }, { 1, 0, 0 } }:subdivide() end,
  "strata.Curve has no method 'subdivide' (it is a method of strata.Mesh)")
T.raises(function() S.box():subdivde() end, "strata.Mesh has no method 'subdivde' (did you mean 'subdivide'?)")
T.raises(function() local m = S.box(); m.subdivide(S.curve { { 0, 0, 0 }, { 1, 0, 0 } }) end,
  "mesh:subdivide: expected a strata.Mesh to call it on")

-- declarations are checked when made
T.raises(function() R.op { kind = "Mesh", name = "subdivide", summary = "again" } end, "mesh:subdivide is declared twice")
T.raises(function() R.op { kind = "Mesh", name = "x_nodoc" } end, "has no summary")
T.raises(function() R.op { kind = "Mesh", name = "x_noopt", summary = "s", options = { { "a", "number", 1 } } } end, "'a' has no doc")
T.raises(function() R.op { kind = "Mesh", name = "x_bad", summary = "s", options = { { "a", "integer", 0.5, doc = "d" } } } end,
  "the default of 'a' must be a whole number")
T.raises(function() R.op { kind = "Nope", name = "x", summary = "s" } end, "unknown kind")

-- every operation is documented: summary, options, returns, an example
local n = 0
for _, op in ipairs(R.list()) do
  n = n + 1
  T.check(op.summary and #op.summary > 10, op.display .. " has a summary")
  T.check(op.example ~= nil, op.display .. " has an example")
  for _, f in ipairs(op.options or {}) do T.check(f.doc and #f.doc > 2, op.display .. ": option " .. f.name .. " has a doc") end
end
T.check(n >= 20, "the registry holds the operations (" .. n .. ")")

-- help and stubs come from the same declarations
local help = R.help("mesh:subdivide")
T.check(help:find("levels", 1, true) and help:find("default 1", 1, true) and help:find("example:", 1, true), "help text")
local stub = R.stubs()
T.check(load(stub) ~= nil, "the stub is valid Lua")
for _, op in ipairs(R.list()) do
  local k = op.kind
  local needle = op.method and ("function " .. k .. ":" .. op.name .. "(") or ("function " .. k .. "." .. op.name .. "(")
  T.check(stub:find(needle, 1, true), "the stub names " .. op.display)
end

T.done()
