-- The Lua surface: userdata types, bulk attribute arrays, values-not-mutation,
-- constructors, hashing and errors that name this file and line.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

-- constructors and tostring
local quad = S.mesh { points = { {0,0,0}, {1,0,0}, {1,0,1}, {0,0,1} }, faces = { {1,4,3,2} } }
T.check(tostring(quad) == "strata.Mesh: 4 points, 1 faces", tostring(quad))
T.check(#quad == 4 and quad:face_count() == 1 and quad:corner_count() == 4)
local tri = quad:triangulate()
T.check(tostring(tri) == "strata.Mesh: 4 points, 2 triangles", tostring(tri))
T.check(tostring(S.points { {0,0,0}, {1,2,3} }) == "strata.Points: 2 points")
local c = S.curve { {0,0,0}, {1,0,0}, {2,1,0}, closed = true }
T.check(tostring(c) == "strata.Curve: 3 points, closed" and c:closed() and c:kind() == "curve")
T.check(getmetatable(quad).__name == "strata.Mesh")
local x, y, z = S.points { {1,2,3} }:point(1)
T.check(x == 1 and y == 2 and z == 3)
T.check(table.concat(quad:face(1), ",") == "1,4,3,2")

-- arrays: bulk arithmetic
local g = S.grid { size = {10, 10}, cells = {4, 4} }
T.check(g:point_count() == 25 and g:face_count() == 32)
local P = g:attr "P"
T.check(tostring(P) == "strata.Array: 25 x float3" and #P == 25 and P:components() == 3)
local h = P:component(1) * 0.5 + 2          -- x / 2 + 2
T.near(h[1], -0.5, 1e-6, "component/mul/add")
T.near((2 - P:component(1))[1], 7, 1e-6, "number on the left")
T.near(((P:component(3)):pow(2))[25], 25, 1e-5, "pow")
T.near(((P:component(1)):clamp(-1, 1))[1], -1, 0, "clamp")
T.near(((P:component(1)):remap(-5, 5))[25], 1, 1e-6, "remap to 0..1")
T.near(((P:component(1)):remap(-5, 5, 10, 20))[1], 10, 1e-6, "remap to 10..20")
T.near(((P:component(1)):min(0))[25], 0, 0, "min")
T.near(((P:component(1)):max(0))[1], 0, 0, "max")
T.near((-P:component(1))[1], 5, 0, "unary minus")
local s = (P:component(1)):sum()
T.near(s, 0, 1e-4, "fixed order sum of a symmetric grid")
local lo, hi = P:component(3):range()
T.check(lo == -5 and hi == 5)
local scaled = P * {1, 0, 2}                 -- per-component vector
T.near(scaled[25][3], 10, 1e-6, "vector broadcast")
T.near((P:length())[1], math.sqrt(50), 1e-5, "length")
local mapped = P:component(1):map(function(i, v) return v * 10 + i end)
T.near(mapped[2], -25 + 2, 1e-5, "map (slow path)")
T.raises(function() return P + S.array(3) end, "arrays differ in length")
T.raises(function() return P[26] end, "out of range")

-- per-element writes copy on write: the mesh keeps its data
local Pc = g:attr "P"
Pc[1] = {100, 0, 0}
T.check(Pc[1][1] == 100 and (g:attr "P")[1][1] == -5, "writing an array leaves the mesh alone")

-- values, not mutation
local h0 = g:hash()
local lifted = g:set("P", P + {0, 3, 0})
T.check(g:hash() == h0, "set returns a new mesh")
T.near((lifted:attr "P")[1][2], 3, 1e-6)
local masked = g:set("mask", P:component(1):remap(-5, 5))
T.check(masked:has("mask") and not g:has("mask"))
T.check(masked:attr("mask", "point") ~= nil)
local attrs = {}
for _, a in ipairs(masked:attributes()) do attrs[a.name] = a.class .. ":" .. a.type .. a.components end
T.check(attrs.mask == "point:float1" and attrs.P == "point:float3" and attrs.uv == "point:float2")
local faced = g:set("weight", S.array(g:face_count(), 1, 0.5))
T.check(faced:attr("weight", "face") ~= nil, "length picks the face class")
T.check(not faced:remove("weight"):has("weight"))
T.raises(function() g:set("bad", S.array(7)) end, "geometry:set: 'bad': 7 elements match no class")
T.raises(function() g:set("P", S.array(25, 3, 0 / 0)) end, "not finite")
T.raises(function() g:remove("P") end, "geometry:remove: 'P' cannot be removed")

-- displacement and extrusion return new closed solids
local hills = g:displace_noise { amplitude = 2, frequency = 0.2, seed = 3 }
T.check(hills:hash() ~= g:hash() and hills:hash() == g:displace_noise { amplitude = 2, frequency = 0.2, seed = 3 }:hash())
T.check(hills:hash() ~= g:displace_noise { amplitude = 2, frequency = 0.2, seed = 4 }:hash(), "seed changes noise")
local solid = hills:extrude { depth = 5 }
local e = solid:edges()
T.check(e.closed and e.open == 0, "extruded solid is closed")
T.check(solid:signed_volume() > 10 * 10 * 5 * 0.9)
T.raises(function() g:displace_noise { octaves = 40 } end, "mesh:displace_noise: option 'octaves' must be a whole number from 1 to 16, got 40")
T.raises(function() g:extrude { depth = -1 } end, "mesh:extrude: option 'depth' must be more than 0, got -1")

-- errors raised in C name this recipe file and line
local ok, err = pcall(function() S.grid { size = {10, 10}, cells = {0, 3} } end)
T.check(not ok and err:find("test_bindings.lua:%d+: S.grid: option 'cells'") ~= nil, err)
T.raises(function() S.mesh { points = { {0,0,0} }, faces = { {1, 2, 3} } } end, "refers to point")
T.raises(function() quad:attr() end, "test_bindings.lua:", "a raw accessor's error names the recipe line")
T.raises(function() quad:attr() end, "geometry:attr: argument 1 (name) must be a string, got no value")

-- content hash of Lua values does not depend on insertion order
local a1, a2 = {}, {}
for i = 1, 50 do a1["k" .. i] = i end
for i = 50, 1, -1 do a2["k" .. i] = i end
T.check(S.hash(a1) == S.hash(a2) and S.hash(a1) ~= S.hash { k1 = 2 })
T.check(S.hash { 1, 2, { x = quad } } == S.hash { 1, 2, { x = quad } })

-- option tables: a misspelt option is an error naming the known ones
T.raises(function() S.grid { sise = {5, 5} } end, "S.grid: unknown option 'sise' (did you mean 'size'?) (known: cells, center, size)")
T.raises(function() g:displace_noise { amplitud = 5 } end, "mesh:displace_noise: unknown option 'amplitud' (did you mean 'amplitude'?)")
T.raises(function() g:extrude { dept = 5 } end, "mesh:extrude: unknown option 'dept'")
T.raises(function() S.curve { {0,0,0}, {1,0,0}, close = true } end, "curve: unknown option 'close'")
T.raises(function() g:save(S.out "x.obj", { asci = true }) end, "geometry:save: unknown option 'asci'")

-- stages pass every result through
local s1, s2 = S.stage("two results", function() return 1, 2 end)
T.check(s1 == 1 and s2 == 2, "a stage returns all its results")

-- vector elements take a number for every component
local V = S.array(2, 3, 0)
V[1] = 5
T.check(V[1][1] == 5 and V[1][3] == 5, "scalar fills a vector element")

-- hostile values from Lua (found in review): never a crash, NaN or a vague message
local deep = {}
local node = deep
for _ = 1, 60 do node.x = {}; node = node.x end
T.check(type(S.hash(deep)) == "string", "deeply nested tables hash without overflowing the stack")
T.raises(function() local d = {}; local n = d; for _ = 1, 80 do n.x = {}; n = n.x end; S.hash(d) end, "nested deeper than 64")
local sneaky = setmetatable({1, 2, 3}, { __len = function() return 50 end })
local sok, m2 = pcall(S.mesh, { points = { {0,0,0}, {1,0,0}, {0,0,1} }, faces = { sneaky } })
T.check((sok and m2:face_count() == 1 and m2:corner_count() == 3) or (not sok and tostring(m2):find("S.mesh:", 1, true) ~= nil),
  "a __len metamethod cannot overrun a face: " .. tostring(m2))
T.raises(function() S.curve { {0,0,0}, {1,0,0}, closed = "yes" } end, "S.curve: option 'closed' must be true or false, got \"yes\"")
T.raises(function() g:displace_noise { gain = 1e39 } end, "option 'gain' must be a finite number")
T.raises(function() g:displace_noise { seed = 1.5 } end, "mesh:displace_noise: option 'seed' must be a whole number")
T.raises(function() g:displace_noise { kind = 3 } end, "mesh:displace_noise: option 'kind' must be a string")
T.raises(function() S.grid { center = {0, 0 / 0, 0} } end, "S.grid: option 'center'[2] must be a finite number, got NaN")
T.raises(function() g:set("w", 1 / 0) end, "geometry:set: argument 2 (value) must be a finite number or a strata.Array, got inf")
T.raises(function() S.array(1 << 32, 4) end, "larger than the memory cap")
T.raises(function() return P * {1, "a", 2} end, "component 2 is a string")

-- counter RNG: same key, same number
T.check(S.rng(1, "trees", 5) == S.rng(1, "trees", 5) and S.rng(1, "trees", 5) ~= S.rng(1, "trees", 6))

-- to-be-closed and released handles
do
  local tmp <close> = S.grid { size = {1, 1}, cells = {1, 1} }
  T.check(tmp:point_count() == 4)
end

-- the geometry methods' declarations (lua/strata/ops_geo.lua)
local core = require "strata.core"
-- an explicit 0 is a value, never "use the default"
local flat = g:displace_noise { amplitude = 0 }
local flo, fhi = flat:bounds()
T.check(flo[2] == 0 and fhi[2] == 0, "amplitude = 0 displaces nothing (not the default 1)")
T.check(flat:has("N", "point"), "displace_noise recomputes normals")
local lifted0 = g:displace_noise { amplitude = 0, offset = 2 }
local llo, lhi = lifted0:bounds()
T.check(llo[2] == 2 and lhi[2] == 2, "offset with amplitude 0 lifts the grid flat")
T.raises(function() g:extrude { depth = 0 } end, "mesh:extrude: option 'depth' must be more than 0, got 0")
local slab = g:extrude {}
local slo = slab:bounds()
T.check(slo[2] == -10, "extrude's default depth is 10")
local quarter = g:crop { min = { 0, 0 }, max = { 5, 5 } }
T.check(quarter:face_count() == 8, "crop at 0 keeps the faces whose centroid is in [0, 5]^2: " .. quarter:face_count())
T.raises(function() g:crop { min = { 0, 0 }, max = { 0, 5 } } end, "mesh:crop: the rectangle is empty")
T.raises(function() g:crop { max = { 1, 1 } } end, "mesh:crop: option 'min' is required")
T.raises(function() g:crop { min = 0, max = { 1, 1 } } end, "mesh:crop: option 'min' must be")
T.check(g:crop { min = { 20, 20 }, max = { 30, 30 } }:face_count() == 0, "no face inside: an empty mesh")
-- set: a number with a class and components; components only with a number
local fc = g:set("c", 0.5, "face", 3)
local fa = fc:attr("c", "face")
T.check(fa ~= nil and #fa == g:face_count() and fa:components() == 3 and fa[1][3] == 0.5, "set a number into face x3")
T.check(g:set("zero", 0):attr("zero")[1] == 0, "set 0 is a value")
T.raises(function() g:set("c", S.array(25), "point", 2) end, "geometry:set: argument 4 (components) is for a number value")
T.raises(function() g:set("c", 1, "corner") end, "geometry:set: argument 3 (class) must be one of point, vertex, face, detail")
T.raises(function() g:set("c", 1, "point", 5) end, "geometry:set: argument 4 (components) must be a whole number from 1 to 4")
T.raises(function() g:set("c", "x") end, "geometry:set: argument 2 (value) must be a strata.Array or a number")
T.raises(function() g:set(nil, 1) end, "geometry:set: argument 1 (name) is missing")
T.raises(function() g:remove("uv", "edge") end, "geometry:remove: argument 2 (class) must be one of")
-- outputs keep their kind: a curve stays a curve, points stay points
local cw = c:set("width", 2)
T.check(cw:kind() == "curve" and tostring(cw) == "strata.Curve: 3 points, closed", tostring(cw))
T.check(S.points { {0,0,0} }:remove("P2"):kind() == "points")
-- mesh-only methods are not on points and curves
T.raises(function() S.points { {0,0,0} }:normals() end, "strata.Points has no method 'normals' (it is a method of strata.Mesh)")
T.raises(function() c:crop { min = { 0, 0 }, max = { 1, 1 } } end, "strata.Curve has no method 'crop'")
-- declared methods without options refuse extra arguments
T.raises(function() quad:normals(1) end, "mesh:normals: takes 0 arguments; got 1")
T.raises(function() quad:hash("x") end, "geometry:hash: takes 0 arguments; got 1")
-- raw accessors check their own arguments in the registry's wording
T.raises(function() quad:point(0) end, "geometry:point: argument 1 (i) must be a whole number from 1 to 4 (the point count), got 0")
T.raises(function() quad:point(5) end, "from 1 to 4")
T.raises(function() quad:point(1.5) end, "geometry:point: argument 1 (i) must be a whole number, got 1.5")
T.raises(function() quad:face("1") end, "geometry:face: argument 1 (i) must be a whole number, got string")
T.raises(function() quad:face(2) end, "geometry:face: argument 1 (i) must be a whole number from 1 to 1 (the face count), got 2")
T.raises(function() quad:attr("P", "corner") end, "geometry:attr: argument 2 (class) must be one of point, vertex, face, detail, got \"corner\"")
T.raises(function() quad:has(3) end, "geometry:has: argument 1 (name) must be a string, got number")
T.raises(function() quad:point_count(1) end, "geometry:point_count: takes 0 arguments; got 1")
T.raises(function() local f = quad.point; f(3) end, "geometry:point: expected a strata.Geometry to call it on")
T.check(quad:attr("P", "point") ~= nil and quad:attr("P", "face") == nil and quad:has("P") and not quad:has("P", "face"))
-- released geometry is refused by name
local gone = S.grid { size = {1, 1}, cells = {1, 1} }
do local _ <close> = gone end
T.raises(function() return gone:point(1) end, "geometry:point: the geometry has been released")
T.raises(function() return gone:triangulate() end, "mesh:triangulate: the mesh has been released")
T.raises(function() return gone:save(S.out "gone.obj") end, "geometry:save: the geometry has been released")
-- save returns the geometry itself and, without --preview, keeps nothing: not the
-- object (it can be collected) and not its geometry (core.saved() is empty)
local weak = setmetatable({}, { __mode = "v" })
do
  local m = S.grid { size = {2, 2}, cells = {2, 2} }
  T.check(m:save(S.out "kept.obj") == m, "save returns self")
  weak[1] = m
end
collectgarbage(); collectgarbage()
T.check(weak[1] == nil, "without --preview a saved mesh is not kept alive")
T.check(#core.saved() == 0, "without --preview save remembers no geometry")
T.raises(function() g:save(S.out "x.obj", { ascii = 1 }) end, "geometry:save: option 'ascii' must be true or false, got 1")
T.raises(function() g:save(42) end, "geometry:save: argument 1 (path) must be a file path (a string), got 42")

-- extra previews: a name that is a plain file name, and at least one mesh
T.raises(function() S.view("../up", S.grid { size = { 1, 1 }, cells = { 1, 1 } }) end, "S.view: the first argument")
T.raises(function() S.view("empty") end, "no mesh to render")
S.view("ok_name", S.grid { size = { 1, 1 }, cells = { 1, 1 } })
T.raises(function() S.view("ok_name", S.grid { size = { 1, 1 }, cells = { 1, 1 } }) end, "already exists")
T.raises(function() S.view("preview", S.grid { size = { 1, 1 }, cells = { 1, 1 } }) end, "main preview")
T.check(S.previewing == false, "no --preview: S.previewing is false")
T.done()
