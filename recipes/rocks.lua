-- rocks: rock assets from primitives (report 4.4: a rock from a box or a
-- torus), each subdivided and displaced by layered 3D noise and written as its
-- own .glb for a game engine's asset library.
-- Run: strata run recipes/rocks.lua --preview   (outputs in out/rocks/)
local S = require "strata"

local P = S.params {
  seed = 11,
  levels = 4,          -- catmark levels (x4 faces each)
  size = 2,            -- metres across a boulder
  roughness = 1,       -- scales every displacement layer
}

-- blobby lumps (warped Worley pushed out), cracks (veins pushed in) and grain
local function rock_layers(seed, scale)
  local a = scale * P.roughness
  return {
    { noise = { type = "worley", feature = "f1", frequency = 1.1 / P.size, seed = seed, fractal = "fbm", octaves = 3,
                warp = { noise = { type = "simplex", frequency = 0.6 / P.size, seed = seed + 1 }, amplitude = 0.2 * P.size } },
      amplitude = 0.18 * a, offset = -0.1 * a },
    { noise = { type = "veins", frequency = 1.5 / P.size, seed = seed + 2, width = 0.07 }, amplitude = 0.04 * a, invert = true },
    { noise = { type = "simplex", frequency = 4 / P.size, seed = seed + 3, fractal = "fbm", octaves = 4 }, amplitude = 0.025 * a },
  }
end

local assets = S.stage("rocks", function()
  local s = P.size
  local boulder = S.box { size = { 1.2 * s, 0.8 * s, s }, divisions = 3, center = { -1.6 * s, 0.4 * s, 0 } }
  -- a slab: flattened, with sediment bands (higher frequency in Y)
  local slab = S.box { size = { 1.4 * s, 0.35 * s, 1.1 * s }, divisions = { 4, 2, 3 }, center = { 0, 0.2 * s, 0 } }
  -- a ring rock from a torus (around +Y)
  local ring = S.torus { major = 0.6 * s, minor = 0.22 * s, segments = 24, rings = 12, center = { 1.6 * s, 0.45 * s, 0 } }
  local function make(mesh, seed, extra)
    local dense = mesh:subdivide { levels = P.levels, scheme = "catmark" }
    local layers = rock_layers(seed, 1)
    if extra then layers[#layers + 1] = extra end
    return (dense:displace { layers = layers })
  end
  return {
    boulder = make(boulder, P.seed),
    slab = make(slab, P.seed + 10, { noise = { type = "perlin", frequency = { 0.3 / s, 6 / s, 0.3 / s }, seed = P.seed + 14 },
                                     amplitude = 0.03 * s * P.roughness }),
    ring = make(ring, P.seed + 20),
  }
end)

S.stage("export", { assets }, function(a)
  for _, name in ipairs { "boulder", "slab", "ring" } do
    a[name]:save(S.out(name .. ".glb"))
    S.log("%-8s %s", name, tostring(a[name]))
  end
  S.preview(a.boulder, a.slab, a.ring, { azimuth = 20, elevation = 25 })
end)
