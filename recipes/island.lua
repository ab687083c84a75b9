-- island: a second example level. A noise terrain shaped into an island by a
-- radial falloff written with bulk attribute maths, coloured by height
-- (sand, grass, rock) into the vertex colour "Cd", then made solid through
-- a signed distance volume like the canyon.
-- Run: strata run recipes/island.lua --preview   (outputs in out/island/)
local S = require "strata"

local P = S.params {
  seed = 11,
  size = 160,
  cells = 160,
  height = 40,        -- metres from sea floor to the highest hills
  falloff = 0.45,     -- fraction of the size where the coast begins
  voxel = 0.5,
  colour = { sand = 3, rock = 16 },   -- heights (m) where sand ends and rock starts
}

local terrain = S.stage("layout", function()
  local g = S.grid { size = { P.size, P.size }, cells = { P.cells, P.cells } }
  local hills = g:displace_noise { amplitude = 1, frequency = 0.02, octaves = 6, seed = P.seed }
  -- radial falloff: 1 in the middle, 0 at the coast and beyond (bulk array maths)
  local pos = g:attr "P"
  local r = (pos * { 1, 0, 1 }):length() / (P.size * P.falloff)
  local island = (1 - r:pow(2)):clamp(0, 1)
  local y = (hills:attr "P"):component(2)
  local height = (y * 0.5 + 0.5) * island * P.height - 2
  return g:set("P", pos + height * { 0, 1, 0 }):normals()
end)

local ground = S.stage("shape", { terrain }, function(t)
  local v = S.volume.from_mesh(t:extrude { depth = 6 }, { voxel = P.voxel })
  return v:to_mesh {}
end)

S.stage("colour", { ground }, function(g)
  local y = (g:attr "P"):component(2)
  local sand = y:remap(P.colour.sand, P.colour.sand + 1, 1, 0)     -- 1 below the sand line
  local rock = y:remap(P.colour.rock - 1, P.colour.rock + 1)       -- 1 above the rock line
  local grass = (1 - sand - rock):clamp(0, 1)
  -- linear colours (glTF's COLOR_0 is linear; the preview encodes to sRGB)
  local Cd = sand * { 0.45, 0.37, 0.20 } + grass * { 0.07, 0.16, 0.04 } + rock * { 0.18, 0.17, 0.15 }
  local coloured = g:set("Cd", Cd)
  coloured:save(S.out "island.glb")
  coloured:save(S.out "island.ply")
  S.preview(coloured)
  S.log("island: %s", tostring(coloured))
end)
