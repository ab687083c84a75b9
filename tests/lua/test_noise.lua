-- The noise library from Lua: S.noise.sample / value / range, specs as tables
-- (types, worley options, fractals, warp, per-axis frequency), mesh:displace
-- with layers, masks (Array or attribute) and directions, and the errors bad
-- input raises.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

local function pt(g, k) return { g:point(k) } end

local grid = S.grid { size = {20, 20}, cells = {40, 40} }
local n = grid:point_count()

-- sample: one float per point, within the documented range, deterministic
local specs = {
  { type = "perlin", frequency = 0.3 },
  { type = "simplex", frequency = {0.2, 0.6, 0.2}, seed = 4 },
  { type = "worley", feature = "f1", frequency = 0.5 },
  { type = "worley", feature = "f2-f1", metric = "manhattan", jitter = 0.7, frequency = 0.5 },
  { type = "worley", feature = "f2", metric = "chebyshev", frequency = 0.5, fractal = "turbulence", octaves = 3 },
  { type = "veins", base = "cellular", width = 0.2, frequency = 0.3 },
  { type = "veins", base = "gradient", width = 0.1, frequency = 0.3, octaves = 3 },
  { type = "perlin", fractal = "fbm", octaves = 5, lacunarity = 2.1, gain = 0.45, frequency = 0.1, offset = {1, 2, 3} },
  { type = "worley", frequency = 0.4, warp = { noise = { type = "simplex", frequency = 0.2, seed = 9 }, amplitude = 2 } },
  { type = "worley", frequency = 0.4, warp = { noise = { type = "perlin", frequency = 0.2,
      warp = { noise = { type = "simplex" }, amplitude = {1, 0, 1} } }, amplitude = {1, 0.5, 1} } },
}
for i, spec in ipairs(specs) do
  local a = S.noise.sample(spec, grid)
  T.check(getmetatable(a).__name == "strata.Array" and #a == n, "sample " .. i .. " gives one value per point")
  local lo, hi = S.noise.range(spec)
  local ok, mn, mx = true, math.huge, -math.huge
  for k = 1, #a do
    local v = a[k]
    if not (v >= lo and v <= hi) then ok = false end
    mn, mx = math.min(mn, v), math.max(mx, v)
  end
  T.check(ok, "sample " .. i .. " within its range")
  T.check(mx > mn, "sample " .. i .. " varies")
  local b = S.noise.sample(spec, grid)
  local same = true
  for k = 1, #a do same = same and a[k] == b[k] end
  T.check(same, "sample " .. i .. " is deterministic")
  local p = pt(grid, 7)
  T.check(S.noise.value(spec, p[1], p[2], p[3]) == a[7], "value equals sample " .. i)
end

-- ranges as documented
local function range(spec) return table.pack(S.noise.range(spec)) end
T.check(range{ type = "perlin" }[1] == -1 and range{ type = "perlin" }[2] == 1, "perlin range")
T.check(range{ type = "simplex", fractal = "turbulence" }[1] == 0, "turbulence range starts at 0")
T.near(range{ type = "worley" }[2], math.sqrt(3), 1e-6, "worley f1 euclidean max")
T.near(range{ type = "worley", feature = "f2-f1" }[2], math.sqrt(4.25), 1e-6, "worley f2-f1 euclidean max")
T.near(range{ type = "worley", metric = "chebyshev" }[2], 1, 1e-6, "worley f1 chebyshev max")
T.check(range{ type = "veins" }[1] == 0 and range{ type = "veins" }[2] == 1, "veins range")

-- seeds and points in other forms
local a1 = S.noise.sample({ type = "simplex", seed = 1 }, grid)
local a2 = S.noise.sample({ type = "simplex", seed = 2 }, grid)
local differ = 0
for k = 1, n do if a1[k] ~= a2[k] then differ = differ + 1 end end
T.check(differ > n / 2, "the seed changes the noise")
local pts = S.noise.sample({ type = "worley" }, { {0.5, 0.5, 0.5}, {1.5, 2.5, -3} })
T.check(#pts == 2 and pts[1] >= 0, "a list of {x, y, z}")
local P = grid:attr("P")
local viaP = S.noise.sample({ type = "perlin", frequency = 0.3 }, P)
local viaG = S.noise.sample({ type = "perlin", frequency = 0.3 }, grid)
T.check(viaP[11] == viaG[11], "a vec3 Array of positions")

-- per-axis frequency: 0 in X and Z gives layers that vary with Y only
local layers = { type = "perlin", frequency = {0, 1.3, 0} }
T.check(S.noise.value(layers, 3, 0.7, 5) == S.noise.value(layers, -40, 0.7, 12), "Y-only frequency")

-- displace along N with layers; input unchanged, normals recomputed
local m, st = grid:displace { layers = {
  { noise = { type = "worley", frequency = 0.3 }, amplitude = 1 },
  { noise = { type = "veins", frequency = 0.2, width = 0.2 }, amplitude = 0.3, invert = true },
} }
T.check(getmetatable(m).__name == "strata.Mesh" and m:point_count() == n, "displace returns a mesh")
T.check(st.min < st.max and st.moved > 0, "displace stats")
T.check(pt(grid, 1)[2] == 0, "the input is unchanged")
T.check(m:has("N", "point"), "normals recomputed")

-- one layer, mask 1: moved by amplitude * noise (+ offset) along +Y exactly
local spec = { type = "perlin", frequency = 0.25, seed = 3 }
local one = grid:displace { layers = { { noise = spec, amplitude = 2, offset = 0.5 } } }
local vals = S.noise.sample(spec, grid)
local exact = true
for k = 1, n, 37 do
  local p, q = pt(grid, k), pt(one, k)
  local want = p[2] + (2 * vals[k] + 0.5)
  if math.abs(q[2] - want) > 1e-5 or q[1] ~= p[1] or q[3] ~= p[3] then exact = false end
end
T.check(exact, "displacement = amplitude * noise + offset along N")

-- invert pushes the other way
local inv = grid:displace { layers = { { noise = spec, amplitude = 2, invert = true } } }
T.near(pt(inv, 5)[2], -2 * vals[5], 1e-5, "invert")

-- a mask: 0 on half the grid leaves those points exactly in place, even under a huge layer
local xs = grid:attr("P")
local keep = {}
for k = 1, n do keep[k] = xs[k][1] < 0 and 0 or 1 end
local marr = S.array(keep)
local d1 = grid:displace { mask = marr, layers = { { noise = spec, amplitude = 1000 }, { noise = { type = "worley" }, amplitude = 5 } } }
local still = true
for k = 1, n do
  if keep[k] == 0 then
    local p, q = pt(grid, k), pt(d1, k)
    if p[1] ~= q[1] or p[2] ~= q[2] or p[3] ~= q[3] then still = false end
  end
end
T.check(still, "mask 0 leaves points in place")
-- the mask as an attribute name, from distance_to: 0 on a path, 1 away from it
local path = S.mesh { points = { {-10, 0, -1}, {10, 0, -1}, {10, 0, 1}, {-10, 0, 1} }, faces = { {1, 2, 3, 4} } }
local masked = grid:distance_to(path, { blend = 3, name = "rock" })
local d2 = masked:displace { mask = "rock", along = {0, 1, 0}, layers = { { noise = spec, amplitude = 2 } } }
local rock = masked:attr("rock")
local ok2 = true
for k = 1, n do
  if rock[k] == 0 and pt(d2, k)[2] ~= pt(masked, k)[2] then ok2 = false end
end
T.check(ok2, "mask attribute: the path stays clean")

-- direction: along {0, 0, 2} moves only Z
local dz = grid:displace { along = {0, 0, 2}, layers = { { noise = spec, amplitude = 1 } } }
T.check(pt(dz, 9)[2] == pt(grid, 9)[2] and pt(dz, 9)[1] == pt(grid, 9)[1], "along a direction")

-- deterministic
T.check(grid:displace { layers = { { noise = spec } } }:hash() == grid:displace { layers = { { noise = spec } } }:hash(),
  "displace is deterministic")

-- errors: the registry's wording, naming where in the spec a field is wrong
T.raises(function() S.noise.sample({ type = "worley", octaves = 40 }, grid) end,
  "S.noise.sample: spec: option 'octaves' must be a whole number from 1 to 16, got 40")
T.raises(function() S.noise.sample({ frequency = 1 }, grid) end, "spec: option 'type' is required")
T.raises(function() S.noise.sample({ type = "fractal" }, grid) end,
  "option 'type' must be one of perlin, simplex, worley, veins, got \"fractal\"")
T.raises(function() S.noise.sample({ type = "perlin", frequncy = 1 }, grid) end,
  "spec: unknown option 'frequncy' (did you mean 'frequency'?) (known: base, feature, fractal, frequency, gain, jitter, "
  .. "lacunarity, metric, octaves, offset, seed, type, warp, width)")
T.raises(function() S.noise.sample({ type = "perlin", feature = "f1" }, grid) end, "option 'feature' applies to type 'worley' only (this is 'perlin')")
T.raises(function() S.noise.sample({ type = "perlin", jitter = 0.5 }, grid) end, "option 'jitter' applies to types 'worley' and 'veins' only")
T.raises(function() S.noise.sample({ type = "worley", feature = "f3" }, grid) end, "option 'feature' must be one of f1, f2, f2-f1")
T.raises(function() S.noise.sample({ type = "worley", metric = "cosine" }, grid) end, "option 'metric' must be one of")
T.raises(function() S.noise.sample({ type = "worley", jitter = 1.5 }, grid) end, "option 'jitter' must be from 0 to 1, got 1.5")
T.raises(function() S.noise.sample({ type = "veins", width = 0 }, grid) end, "option 'width' must be more than 0 and at most 1, got 0")
T.raises(function() S.noise.sample({ type = "perlin", frequency = -1 }, grid) end, "option 'frequency' must be at least 0, got -1")
T.raises(function() S.noise.sample({ type = "perlin", frequency = {1, 2} }, grid) end,
  "option 'frequency' must be a number or a list of 3 numbers (got 2)")
T.raises(function() S.noise.sample({ type = "perlin", frequency = 0 / 0 }, grid) end, "option 'frequency' must be a finite number, got NaN")
T.raises(function() S.noise.sample({ type = "perlin", seed = 1.5 }, grid) end, "option 'seed' must be a whole number, got 1.5")
T.raises(function() S.noise.sample({ type = "perlin", fractal = "none", octaves = 3 }, grid) end, "need fractal = 'fbm' or 'turbulence'")
T.raises(function() S.noise.sample({ type = "perlin", gain = -1 }, grid) end, "option 'gain' must be more than 0 and at most 16, got -1")
T.raises(function() S.noise.sample({ type = "perlin", warp = { amplitude = 1 } }, grid) end, "spec.warp: option 'noise' is required")
T.raises(function() S.noise.sample({ type = "perlin", warp = { noise = { type = "perlin" }, amp = 1 } }, grid) end,
  "spec.warp: unknown option 'amp' (known: amplitude, noise)")
T.raises(function() S.noise.sample({ type = "perlin", warp = { noise = { type = "perlin", octaves = 99 } } }, grid) end,
  "S.noise.sample: spec.warp.noise: option 'octaves' must be a whole number from 1 to 16, got 99")
T.raises(function() S.noise.sample({ type = "perlin", warp = { noise = { type = "perlin" }, amplitude = -1 } }, grid) end,
  "spec.warp: option 'amplitude' must be at least 0, got -1")
local deep = { type = "perlin" }
for _ = 1, 5 do deep = { type = "perlin", warp = { noise = deep } } end
T.raises(function() S.noise.range(deep) end, "warps nest more than 4 deep")
local loop = { type = "perlin" }
loop.warp = { noise = loop }
T.raises(function() S.noise.value(loop, 0, 0, 0) end, "warps nest more than 4 deep")
T.raises(function() S.noise.sample(3, grid) end, "S.noise.sample: argument 1 (spec) must be a noise spec")
T.raises(function() S.noise.sample({ type = "perlin" }, 42) end,
  "S.noise.sample: argument 2 (points) must be a geometry, a vec3 Array or a list of {x, y, z}, got 42")
T.raises(function() S.noise.sample({ type = "perlin" }, { {1, 2, 3}, {1, 2} }) end, "argument 2 (points)[2] must be {x, y, z}")
T.raises(function() S.noise.value({ type = "perlin" }, 1, "a", 3) end, "S.noise.value: argument 3 (y) must be a number, got \"a\"")
T.raises(function() grid:displace {} end, "geometry:displace: option 'layers' is required")
T.raises(function() grid:displace { layers = {} } end, "option 'layers' must list 1 to 64 layers, got 0")
T.raises(function() grid:displace { layers = { { amplitude = 1 } } } end, "option 'layers'[1]: option 'noise' is required")
T.raises(function() grid:displace { layers = { { noise = spec, amplitude = 0 / 0 } } } end,
  "option 'layers'[1]: option 'amplitude' must be a finite number, got NaN")
T.raises(function() grid:displace { layers = { { noise = spec, amp = 1 } } } end,
  "option 'layers'[1]: unknown option 'amp' (known: amplitude, invert, noise, offset)")
T.raises(function() grid:displace { layers = { { noise = { type = "worley", octaves = 0 } } } } end,
  "geometry:displace: option 'layers'[1].noise: option 'octaves' must be a whole number from 1 to 16, got 0")
T.raises(function() grid:displace { layers = { spec, { noise = { type = "worley", warp = { noise = { type = "x" } } } } } } end,
  "option 'layers'[1]: unknown option 'frequency'")
T.raises(function() grid:displace { layers = { { noise = spec }, { noise = { type = "worley", warp = { noise = { type = "x" } } } } } } end,
  "option 'layers'[2].noise.warp.noise: option 'type' must be one of perlin, simplex, worley, veins, got \"x\"")
T.raises(function() grid:displace { layers = { { noise = spec, invert = 1 } } } end, "option 'layers'[1]: option 'invert' must be true or false, got 1")
T.raises(function() grid:displace { mask = S.array { 1, 2 }, layers = { { noise = spec } } } end,
  "geometry:displace: the mask has 2 values but the geometry has " .. n .. " points")
T.raises(function() grid:displace { mask = "nope", layers = { { noise = spec } } } end, "geometry:displace: mask attribute 'nope' not found")
T.raises(function() grid:displace { mask = 3, layers = { { noise = spec } } } end,
  "option 'mask' must be a strata.Array or a point attribute name, got 3")
local nanmask = {}
for k = 1, n do nanmask[k] = 1 end
nanmask[3] = 0 / 0
T.raises(function() grid:displace { mask = S.array(nanmask), layers = { { noise = spec } } } end, "geometry:displace: mask value 3 is not finite")
T.raises(function() grid:displace { along = "up", layers = { { noise = spec } } } end,
  "option 'along' must be \"N\" or a direction {x, y, z}, got \"up\"")
T.raises(function() grid:displace { along = {0, 0, 0}, layers = { { noise = spec } } } end, "option 'along' must not be the zero vector")
T.raises(function() grid:displace { layers = { { noise = spec } }, amplitude = 1 } end, "geometry:displace: unknown option 'amplitude'")
local cloud = S.points { {0, 0, 0}, {1, 1, 1} }
T.raises(function() cloud:displace { layers = { { noise = spec } } } end, "no point normals 'N'")
local moved_cloud = cloud:displace { along = {0, 1, 0}, layers = { { noise = spec } } }
T.check(moved_cloud:point_count() == 2 and getmetatable(moved_cloud).__name == "strata.Points", "points move along a direction and stay points")

-- an explicit 0 is a value, not "the default"
local still0, st0 = grid:displace { layers = { { noise = spec, amplitude = 0 } } }
T.check(st0.moved == 0 and st0.min == 0 and st0.max == 0, "amplitude = 0 moves nothing (the default is 1)")
T.check(pt(still0, 5)[2] == pt(grid, 5)[2], "amplitude = 0: points in place")
local _, st1 = grid:displace { layers = { { noise = spec } } }
T.check(st1.moved > 0, "without amplitude the default 1 moves points")
local offs, sto = grid:displace { layers = { { noise = spec, amplitude = 0, offset = 0.25 } } }
T.check(sto.moved == n, "amplitude 0 with an offset moves every point")
T.near(pt(offs, 3)[2], pt(grid, 3)[2] + 0.25, 1e-6, "amplitude 0 with an offset moves by the offset")
local j0 = S.noise.sample({ type = "worley", jitter = 0, frequency = 0.5 }, grid)
local j1 = S.noise.sample({ type = "worley", frequency = 0.5 }, grid)
local jd = 0
for k = 1, n do if j0[k] ~= j1[k] then jd = jd + 1 end end
T.check(jd > n / 2, "jitter = 0 is a regular lattice, not the default jitter 1")
T.check(S.noise.value({ type = "perlin", frequency = 0 }, 3, 4, 5) == S.noise.value({ type = "perlin", frequency = 0 }, -7, 1, 2),
  "frequency = 0: constant")
T.check(S.noise.value({ type = "simplex", seed = 0 }, 1.3, 2, 3) == S.noise.value({ type = "simplex" }, 1.3, 2, 3), "seed = 0 is the default seed")
local w0 = { type = "worley", warp = { noise = { type = "simplex" }, amplitude = 0 } }
T.check(S.noise.value(w0, 1.3, 2.1, 0.4) == S.noise.value({ type = "worley" }, 1.3, 2.1, 0.4), "warp amplitude = 0 does not move")

-- a parameter view (S.params: a read-only proxy) works as a spec, a layer list and points
local Pv = S.params {
  rock = { type = "worley", feature = "f2-f1", frequency = { 0.3, 0.5, 0.3 }, seed = 5, octaves = 2,
           warp = { noise = { type = "simplex", frequency = 0.2 }, amplitude = { 1, 0, 1 } } },
  layers = { { noise = { type = "perlin", frequency = 0.25, seed = 3 }, amplitude = 2, offset = 0.5 } },
  where = { { 0.5, 0.5, 0.5 }, { 1.5, 2.5, -3 } },
}
local plain_rock = { type = "worley", feature = "f2-f1", frequency = { 0.3, 0.5, 0.3 }, seed = 5, octaves = 2,
                     warp = { noise = { type = "simplex", frequency = 0.2 }, amplitude = { 1, 0, 1 } } }
local va, vb = S.noise.sample(Pv.rock, grid), S.noise.sample(plain_rock, grid)
local vsame = #va == #vb
for k = 1, #va do vsame = vsame and va[k] == vb[k] end
T.check(vsame, "a parameter view as a noise spec gives the plain table's values")
T.check(select(2, S.noise.range(Pv.rock)) == select(2, S.noise.range(plain_rock)), "a parameter view in S.noise.range")
T.check(grid:displace { layers = Pv.layers }:hash() == one:hash(), "a parameter view as the layer list")
T.check(grid:displace { layers = { { noise = Pv.rock } } }:hash() == grid:displace { layers = { { noise = plain_rock } } }:hash(),
  "a parameter view as a layer's noise")
local vp = S.noise.sample({ type = "worley" }, Pv.where)
T.check(#vp == 2 and vp[1] == pts[1] and vp[2] == pts[2], "a parameter view as a list of points")

T.done()
