-- Attribute maths over the mesh (issue 12): smooth_attr (names and Arrays),
-- curvature (sphere +1/r and -1/r flipped, plane 0, cylinder 1/(2r), ridge
-- and crevice signs), slope, height, the report's mask chain, bad input.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local function range(a) local lo, hi = a:range(); return lo, hi end
local function mean(t) local s = 0; for _, v in ipairs(t) do s = s + v end; return s / #t end

-- ---------------------------------------------------------------------------
-- smooth_attr
local grid = S.grid { size = { 10, 10 }, cells = { 20, 20 } }
local n = grid:point_count()
local P = grid:attr("P"):totable()
local centre = 0
for i = 1, n do if math.abs(P[3 * i - 2]) < 1e-4 and math.abs(P[3 * i]) < 1e-4 then centre = i end end
T.check(centre > 0, "the grid has a centre point")
local spike = S.array(n, 1):map(function(i) return i == centre and 1 or 0 end)
local m = grid:set("v", spike)

local once = m:smooth_attr("v", { iterations = 1 }):attr("v"):totable()
T.near(once[centre], 0.5, 1e-6, "one sweep at strength 0.5 halves the spike")
local moved = 0
for i = 1, n do if once[i] ~= 0 then moved = moved + 1 end end
T.check(moved >= 5 and moved <= 9, ("one sweep reaches the edge neighbours only (%d points)"):format(moved))
T.check(m:attr("v"):totable()[centre] == 1, "the input mesh is unchanged")

local many = m:smooth_attr("v", { iterations = 40, strength = 1 }):attr("v")
local lo, hi = range(many)
T.check(lo >= 0 and hi <= 0.2 and hi > 0, ("smoothing stays in the input's range and flattens the spike (%g..%g)"):format(lo, hi))

-- a name writes back (or to `out`); an Array gives an Array; Array + out writes the mesh
local kept = m:smooth_attr("v", { out = "v_soft" })
T.check(kept:attr("v"):totable()[centre] == 1 and kept:attr("v_soft"):totable()[centre] < 1, "out keeps the source attribute")
local arr = m:smooth_attr(spike, { iterations = 1 })
T.check(arr:components() == 1 and #arr == n, "an Array in gives an Array out")
T.check(S.hash(arr) == S.hash(m:smooth_attr("v", { iterations = 1 }):attr("v")), "Array and name forms agree")
local written = grid:smooth_attr(spike, { iterations = 1, out = "soft" })
T.check(written:has("soft") and S.hash(written:attr("soft")) == S.hash(arr), "an Array with out writes the mesh")
T.check(S.hash(m:smooth_attr("v", { iterations = 0 }):attr("v")) == S.hash(spike), "0 iterations change nothing")
-- vectors: a constant vector stays, components stay separate
local vec = grid:set("c", S.array(n, 3):map(function() return 1, 2, 3 end))
local vlo, vhi = range(vec:smooth_attr("c"):attr("c"))
T.check(vlo == 1 and vhi == 3, "a constant 3-vector stays constant")
-- quads: neighbours along the polygon sides; an isolated point keeps its value
local quad = S.mesh { points = { { 0, 0, 0 }, { 1, 0, 0 }, { 1, 0, 1 }, { 0, 0, 1 }, { 5, 5, 5 } }, faces = { { 1, 2, 3, 4 } } }
local qv = quad:set("v", S.array(5, 1):map(function(i) return ({ 1, 0, 0, 0, 7 })[i] end)):smooth_attr("v", { iterations = 1, strength = 1 }):attr("v"):totable()
T.near(qv[1], 0, 1e-6, "a quad corner takes the mean of its two side neighbours, not the diagonal")
T.near(qv[3], 0, 1e-6, "the opposite corner is not a neighbour")
T.near(qv[2], 0.5, 1e-6, "a side neighbour gets the mean of its sides")
T.check(qv[5] == 7, "a point without neighbours keeps its value")

-- ---------------------------------------------------------------------------
-- curvature: sign convention and magnitudes
local r = 2
local sphere = S.sphere { radius = r, segments = 16 }
local sm, rep = sphere:curvature()
T.near(rep.mean, 1 / r, 0.005, "sphere: mean curvature +1/r")
T.check(rep.min > 0.9 / r, ("sphere: positive (convex) everywhere (min %g)"):format(rep.min))
local H = sm:attr("curvature"):totable()
local close = 0
for i = 1, #H do if math.abs(H[i] - 1 / r) < 0.05 / r then close = close + 1 end end
T.check(close >= #H - 8, ("sphere: all but the cube's corners within 5%% of 1/r (%d of %d)"):format(close, #H))
local _, flip = sphere:set("N", sphere:attr("N") * -1):curvature()
T.near(flip.mean, -1 / r, 0.005, "flipped normals: -1/r")
local _, computed = sphere:remove("N"):curvature { name = "H" }
T.near(computed.mean, 1 / r, 0.005, "without N: computed outward normals")
local _, big = S.sphere { radius = 10, segments = 16 }:curvature()
T.near(big.mean, 0.1, 0.001, "curvature is in 1/m: radius 10 gives 0.1")

local _, flat = grid:curvature()
T.check(math.abs(flat.min) < 1e-5 and math.abs(flat.max) < 1e-5, ("a plane is 0, rim included (%g..%g)"):format(flat.min, flat.max))
T.check(flat.boundary_points == 80, ("the grid's rim: 80 boundary points (%d)"):format(flat.boundary_points))

-- an open cylinder of radius 1.5 (its seam and ends are open edges)
local R0 = 1.5
local cyl = S.grid { size = { 1, 4 }, cells = { 64, 16 } }
local ang = function(x) return 2 * math.pi * (x + 0.5) end
cyl = cyl:set("P", cyl:attr("P"):map(function(_, x, _, z) return R0 * math.cos(ang(x)), z, R0 * math.sin(ang(x)) end))
         :set("N", cyl:attr("P"):map(function(_, x) return math.cos(ang(x)), 0, math.sin(ang(x)) end))
local _, cr = cyl:curvature()
T.check(math.abs(cr.min - 1 / (2 * R0)) < 0.01 / R0 and math.abs(cr.max - 1 / (2 * R0)) < 0.01 / R0,
  ("cylinder: 1/(2r) everywhere, open edges included (%g..%g, want %g)"):format(cr.min, cr.max, 1 / (2 * R0)))

-- a ridge (y = -a x^2, convex seen from above) and a crevice (y = a x^2)
local function crease(a)
  local g = S.grid { size = { 4, 4 }, cells = { 40, 40 } }
  g = g:set("P", g:attr("P"):map(function(_, x, _, z) return x, -a * x * x, z end)):normals()
  local h = g:curvature():attr("curvature"):totable()
  local p, line = g:attr("P"):totable(), {}
  for i = 1, #h do if math.abs(p[3 * i - 2]) < 1e-4 and math.abs(p[3 * i]) < 1.5 then line[#line + 1] = h[i] end end
  return mean(line)
end
-- y = -a x^2 has curvature 2a across and 0 along: H = a
T.near(crease(0.1), 0.1, 0.002, "a ridge is convex: H = +a")
T.near(crease(-0.1), -0.1, 0.002, "a crevice is concave: H = -a")

-- smooth: fewer extremes on a bumpy surface
local bumpy = S.sphere { radius = 2, segments = 16 }:displace { layers = { { noise = { type = "simplex", frequency = 2 }, amplitude = 0.1 } } }
local _, raw = bumpy:curvature()
local _, soft = bumpy:curvature { smooth = 4 }
T.check(soft.max - soft.min < raw.max - raw.min, ("smooth narrows the range (%g < %g)"):format(soft.max - soft.min, raw.max - raw.min))
local nan = false
for _, v in ipairs(bumpy:curvature():attr("curvature"):totable()) do if v ~= v or math.abs(v) == math.huge then nan = true end end
T.check(not nan, "no NaN or Inf")

-- ---------------------------------------------------------------------------
-- slope and height
local box = S.box { size = 2 }
local slope = box:subdivide { levels = 1, scheme = "bilinear" }:normals():slope():attr("slope")
lo, hi = range(slope)
T.check(lo < 1e-3 and hi > 180 - 1e-3, ("a box: 0 on top, 180 underneath (%g..%g)"):format(lo, hi))
lo, hi = range(grid:slope():attr("slope"))
T.check(lo == 0 and hi == 0, "flat ground: slope 0")
local wall = S.grid { size = { 4, 4 }, cells = { 4, 4 } }:transform { rotate = { 0, 0, 90 } }
lo, hi = range(wall:slope { name = "s" }:attr("s"))
T.near(lo, 90, 1e-3, "a wall: slope 90")
T.near(hi, 90, 1e-3, "a wall: slope 90 everywhere")
T.near(range(grid:remove("N"):slope():attr("slope")), 0, 1e-6, "without N: computed normals")

local hill = grid:set("P", grid:attr("P"):map(function(_, x, _, z) return x, x + 5, z end)) -- y from 0 to 10
local h = hill:height():attr("height")
lo, hi = range(h)
T.check(lo == 0 and hi == 1, ("height: 0 at the bottom, 1 at the top (%g..%g)"):format(lo, hi))
local ht, hp = hill:height { min = 2.5, max = 7.5 }:attr("height"):totable(), hill:attr("P"):totable()
local ok = true
for i = 1, #ht do
  local want = math.min(1, math.max(0, (hp[3 * i - 1] - 2.5) / 5))
  if math.abs(ht[i] - want) > 1e-6 then ok = false end
end
T.check(ok, "height over [min, max], clamped")
lo, hi = range(grid:height():attr("height"))
T.check(lo == 0 and hi == 0, "a flat mesh: height 0")

-- ---------------------------------------------------------------------------
-- the report's mask chain: AO ^ 7, smoothed, times clamp(N.y, 0, 1), minus the walls
local floor = S.grid { size = { 20, 4 }, cells = { 40, 4 } }
local ao = floor:ambient_occlusion { rays = 16 }
local lit = ao:smooth_attr(ao:attr "ao" ^ 7, { iterations = 10 })
local up = ao:attr("N"):component(2):clamp(0, 1)
local walls = ao:slope():attr("slope"):remap(50, 70)
local mask = (lit * up - walls):clamp(0, 1)
lo, hi = range(mask)
T.check(lo == 1 and hi == 1, ("the chain on open flat ground is 1 (%g..%g)"):format(lo, hi))
print("attr hash " .. S.hash(bumpy:curvature { smooth = 2 }:smooth_attr("curvature"):attr("curvature")))

-- ---------------------------------------------------------------------------
-- bad input
T.raises(function() m:smooth_attr("nope") end, "mesh:smooth_attr: the mesh has no point attribute 'nope' (its float point attributes:", "missing name")
-- an int point attribute: the 12 faces' group flags of an extruded quad on a 12-point grid
local ints = S.grid { size = 1, cells = { 3, 2 } }
ints = ints:set("id", S.grid { size = 1, cells = 1 }:extrude { depth = 1 }:attr("group:top"), "point")
T.check(ints:attr("id"):type() == "int", "an int point attribute to refuse")
T.raises(function() ints:smooth_attr("id") end, "attribute 'id' holds integers", "int attribute")
T.raises(function() ints:smooth_attr(ints:attr("id")) end, "the Array holds integers", "int Array")
T.raises(function() box:smooth_attr("uv") end, "attribute 'uv' is a vertex attribute", "a vertex attribute")
T.raises(function() m:smooth_attr(S.array(3, 1)) end, "the Array has 3 values but the mesh has", "wrong length")
T.raises(function() m:smooth_attr(5) end, "mesh:smooth_attr: argument 1 (attr) must be a strata.Array or a point attribute name", "a number")
T.raises(function() m:smooth_attr("v", { strength = 2 }) end, "mesh:smooth_attr: option 'strength' must be from 0 to 1", "strength")
T.raises(function() m:smooth_attr("v", { iterations = -1 }) end, "option 'iterations'", "iterations")
T.raises(function() m:smooth_attr("v", { out = "" }) end, "mesh:smooth_attr: option 'out': attribute name", "empty out")
T.raises(function() m:curvature { name = "" } end, "mesh:curvature: option 'name': attribute name", "empty name")
T.raises(function() S.points { { 0, 0, 0 } }:smooth_attr("P") end, "has no method 'smooth_attr'", "points")
T.raises(function() m.smooth_attr(S.curve { { 0, 0, 0 }, { 1, 0, 0 } }, "P") end, "mesh:smooth_attr: expected a strata.Mesh", "a curve")
T.raises(function() m:curvature { smooth = -1 } end, "mesh:curvature: option 'smooth'", "curvature smooth")
T.raises(function() hill:height { min = 5, max = 5 } end, "mesh:height: max (5) must be more than min (5)", "empty height range")
T.raises(function() hill:height { min = 20 } end, "the mesh's top", "min above the top")
T.done()
