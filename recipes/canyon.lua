-- canyon: the level every stage of strata extends (see docs/guide.md).
-- For now: a noise-displaced terrain, extruded into a solid, turned into a
-- signed distance volume and back into one closed surface.
-- Run: strata run recipes/canyon.lua --preview   (outputs in out/canyon/)
local S = require "strata"

local P = S.params {
  seed = 7,
  size = 200,           -- metres, square level
  cells = 200,          -- grid cells per side
  terrain = {
    amplitude = 30,     -- metres of height variation (fBm peaks reach about a third of it)
    frequency = 0.012,  -- cycles per metre of the first octave
    octaves = 5,
  },
  depth = 20,           -- metres of solid below the lowest terrain point
  voxel = 0.5,          -- metres per voxel of the signed distance volume
}

local terrain = S.stage("layout", function()
  return S.grid { size = { P.size, P.size }, cells = { P.cells, P.cells } }
    :displace_noise { kind = "fbm", amplitude = P.terrain.amplitude, frequency = P.terrain.frequency,
                      octaves = P.terrain.octaves, seed = P.seed }
end)

local ground = S.stage("shape", { terrain }, function(t)
  local solid = t:extrude { depth = P.depth }
  local volume = S.volume.from_mesh(solid, { voxel = P.voxel })
  S.log("volume: %s", tostring(volume))
  return volume:to_mesh {}
end)

S.stage("export", { ground }, function(g)
  g:save(S.out "terrain.glb")
  g:save(S.out "terrain.obj")
  S.preview(g)
  S.log("terrain: %s", tostring(g))
end)
