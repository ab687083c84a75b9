-- Volume CSG and filters from Lua: ordered smooth booleans, offset, smoothing,
-- to_mesh{resolution}; every method returns a new volume; bad options are refused.
local S = require "strata"
local T = dofile "tests/lua/testlib.lua"

-- a box of size sx, sy, sz centred on (cx, cy, cz): a grid at the top, extruded down
local function solid(sx, sy, sz, cx, cy, cz)
  local m = S.grid { size = {sx, sz}, cells = {1, 1}, center = {cx or 0, (cy or 0) + sy / 2, cz or 0} }
    :extrude { depth = sy }
  return S.volume.from_mesh(m, { voxel = 0.1 })
end

local slab = solid(4, 1, 4)
local tube = solid(1, 3, 1)
local hole = slab:subtract(tube)
local soft = slab:subtract(tube, { smooth = 0.2 })
T.check(getmetatable(hole) == getmetatable(slab), "csg returns a volume")
local mh, ms = hole:to_mesh {}, soft:to_mesh {}
T.check(mh:edges().closed and ms:edges().closed, "through-hole meshes are closed")
T.near(mh:signed_volume(), 15, 15 * 0.03, "slab minus tube")
T.check(ms:signed_volume() < mh:signed_volume(), "smooth subtract rounds the rims")
T.check(slab:to_mesh {}:signed_volume() > 15.5, "the input is unchanged")

-- cave with an arch: subtract, then add back with a smooth blend
local block = solid(6, 6, 6)
local cave = block:subtract(solid(4, 4, 4))
local arch = cave:union(solid(1, 5, 1), { smooth = 0.3 })
T.check(arch:to_mesh {}:signed_volume() > cave:to_mesh {}:signed_volume() + 3.9, "arch adds its pillar")
local both = block:intersect(solid(2, 8, 2), { smooth = 0 })
T.near(both:to_mesh {}:signed_volume(), 24, 24 * 0.03, "intersection")
-- an explicit smooth = 0 is the exact boolean, the same as leaving it out
T.check(slab:union(tube, { smooth = 0 }):hash() == slab:union(tube):hash(), "union smooth = 0 is the exact union")
T.check(slab:union(tube, { smooth = 0 }):hash() ~= slab:union(tube, { smooth = 0.2 }):hash(), "smooth > 0 blends")

-- filters
local grown = slab:offset(0.2)
T.check(grown:to_mesh {}:signed_volume() > mh:signed_volume() + 5, "offset grows")
T.check(slab:offset { distance = -0.2 }:to_mesh {}:signed_volume() < 16, "negative offset shrinks")
-- the shorthand: a bare distance is {distance = ...}
T.check(slab:offset(0.2):hash() == slab:offset { distance = 0.2 }:hash(), "v:offset(d) is v:offset{distance = d}")
-- an explicit 0 is a distance: the surface stays where it was
local still = slab:offset(0)
T.check(still:voxel_size() == slab:voxel_size(), "offset 0 keeps the voxel size")
T.near(still:to_mesh {}:signed_volume(), slab:to_mesh {}:signed_volume(), 0.01 * 16, "offset 0 keeps the solid")
T.check(slab:offset { distance = 0 }:hash() == still:hash(), "offset{distance = 0} is offset(0)")
local sm = hole:smooth { method = "gaussian", iterations = 2, width = 1 }
T.check(sm:to_mesh {}:edges().closed, "smoothed mesh closed")
T.check(hole:smooth {}:voxel_count() > 0, "default smoothing (mean curvature)")

-- noise on the distance field: per seed, closed, amplitude 0 is the input
local ball = S.volume.from_mesh(S.grid { size = {2, 2}, cells = {1, 1}, center = {0, 1, 0} }:extrude { depth = 2 }, { voxel = 0.1 })
local rock = ball:noise { amplitude = 0.1, frequency = 1.5, octaves = 4, seed = 3 }
T.check(rock:hash() == ball:noise { amplitude = 0.1, frequency = {1.5, 1.5, 1.5}, octaves = 4, seed = 3 }:hash(), "noise is deterministic")
T.check(rock:hash() ~= ball:noise { amplitude = 0.1, frequency = 1.5, octaves = 4, seed = 4 }:hash(), "noise changes with the seed")
T.check(ball:noise { amplitude = 0, seed = 3 }:hash() == ball:hash(), "amplitude 0 is the input")
T.check(rock:to_mesh {}:edges().closed, "noisy rock is closed")
T.raises(function() ball:noise { frequency = 1 } end, "volume:noise: option 'amplitude' is required")
T.raises(function() ball:noise { amplitude = 0.1, ocatves = 2 } end, "unknown option 'ocatves' (did you mean 'octaves'?)")
T.raises(function() ball:noise { amplitude = 0.1, octaves = 40 } end, "option 'octaves' must be a whole number from 1 to 16, got 40")
T.raises(function() ball:noise { amplitude = 0 / 0 } end, "option 'amplitude' must be a finite number, got NaN")
T.raises(function() ball:noise { amplitude = 0.1, gain = 0 } end, "option 'gain' must be more than 0, got 0")
T.raises(function() ball:noise { amplitude = 0.1, seed = 1.5 } end, "option 'seed' must be a whole number")
T.raises(function() ball:noise { amplitude = 0.1, frequency = { 1, 2 } } end, "option 'frequency' must be a number or a list of 3 numbers (got 2)")
T.raises(function() ball:noise() end, "volume:noise: option 'amplitude' is required")

-- to_mesh resolution
local m1, m2 = slab:to_mesh {}, slab:to_mesh { resolution = 2, adaptivity = 0 }
T.check(m2:face_count() > 3.5 * m1:face_count() and m2:face_count() < 4.5 * m1:face_count(), "resolution 2: about 4x the triangles")
T.check(m2:edges().closed, "resolution 2 is closed")

-- bad input
T.raises(function() slab:union(tube, { smooth = -1 }) end, "volume:union: option 'smooth' must be at least 0, got -1")
T.raises(function() slab:union(tube, { smooth = 0 / 0 }) end, "option 'smooth' must be a finite number, got NaN")
T.raises(function() slab:union(tube, { smoth = 1 }) end, "volume:union: unknown option 'smoth' (did you mean 'smooth'?)")
T.raises(function() slab:subtract(S.grid { size = {2, 2}, cells = {1, 1} }) end,
  "volume:subtract: argument 1 (other) must be a strata.Volume, got a strata.Mesh")
T.raises(function() slab:intersect() end, "volume:intersect: argument 1 (other) is missing")
T.raises(function() slab:union(S.volume.from_mesh(S.grid { size = {2, 2}, cells = {1, 1} }:extrude { depth = 1 }, { voxel = 0.2 })) end,
  "different voxel sizes")
T.raises(function() slab:offset("far") end, "volume:offset: option 'distance' must be a number, got \"far\"")
T.raises(function() slab:offset() end, "volume:offset: option 'distance' is required")
T.raises(function() slab:offset { dist = 1 } end, "volume:offset: unknown option 'dist' (known: distance)")
T.raises(function() slab:smooth { method = "median" } end, "option 'method' must be one of mean, gaussian, got \"median\"")
T.raises(function() slab:smooth { iterations = 0 } end, "option 'iterations' must be a whole number from 1 to 1000, got 0")
T.raises(function() slab:smooth { width = 9 } end, "width must be in [1, 3]")
T.raises(function() slab:to_mesh { resolution = 100 } end, "option 'resolution' must be from 0.125 to 16, got 100")
T.raises(function() slab:to_mesh { resolutoin = 2 } end, "unknown option 'resolutoin' (did you mean 'resolution'?)")
T.raises(function() slab:union(tube, { smooth = 1 / 0 }) end, "test_volume_csg.lua:")

T.done()
