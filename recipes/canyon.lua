-- canyon: the level every stage of strata extends (see docs/guide.md).
-- Layout (report 2.1, 3.1): a noise terrain, a winding track projected 6 m
-- below it so stamping cuts a canyon, with one stretch raised above the ground
-- into an embankment; a second path stamped as a flat plateau; a tunnel tube
-- and an arch solid, ready for the volume stage. Then the stamped terrain is
-- extruded, turned into a signed distance volume and back into one surface.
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
  track = {
    width = 10,         -- metres of flat floor
    depth = 6,          -- metres below the terrain (the canyon)
    embankment = 5,     -- metres above the terrain on the raised stretch
    bank = 3,           -- height of the banks beside the floor
  },
  plateau = { height = 4, width = 24 },  -- metres above the terrain's mean, path width
  blend = 8,            -- metres over which the terrain eases onto the paths
  depth = 20,           -- metres of solid below the lowest terrain point
  voxel = 0.5,          -- metres per voxel of the signed distance volume
}

local layout = S.stage("layout", function()
  local terrain = S.grid { size = { P.size, P.size }, cells = { P.cells, P.cells } }
    :displace_noise { kind = "fbm", amplitude = P.terrain.amplitude, frequency = P.terrain.frequency,
                      octaves = P.terrain.octaves, seed = P.seed }

  -- the track: a designer's few control points, smoothed, draped onto the
  -- terrain 6 m down, then one stretch lifted above the ground
  local track = S.curve { {-95, 0, -70}, {-55, 0, -20}, {-10, 0, -35}, {25, 0, 5}, {15, 0, 45}, {60, 0, 70}, {95, 0, 60} }
    :set("width", S.array { 1, 1, 1.4, 1, 1, 1.2, 1 })     -- the path widens in places (report 3.1.2)
    :smooth { segments = 12 }:resample { spacing = 2 }
    :project(terrain, { offset = -P.track.depth })
  local n = #track
  local lift = (track:attr "P"):map(function(i, x, y, z)
    -- a smooth bump over 62%..82% of the track: the embankment
    local t = (i - 1) / (n - 1)
    local s = math.max(0, 1 - math.abs(t - 0.72) / 0.1)
    s = s * s * (3 - 2 * s)
    return x, y + s * (P.track.depth + P.track.embankment), z
  end)
  track = track:set("P", lift)
  local track_surface = track:sweep(S.profile.u { width = P.track.width, bank_height = P.track.bank, bank_width = 4 })

  -- the plateau: a path at a fixed height, not projected (report 3.1.1)
  local plateau = S.curve { {-80, P.plateau.height, 40}, {-60, P.plateau.height, 70}, {-30, P.plateau.height, 80} }
    :smooth { segments = 12 }:resample { spacing = 2 }
    :sweep(S.profile.flat { width = P.plateau.width, segments = 4 })

  -- subtraction and addition solids for the volume stage (report 3.3)
  local tunnel = S.curve { {30, 0, -60}, {50, 0, -30}, {70, 0, -5} }
    :smooth { segments = 12 }:resample { spacing = 1 }
    :project(terrain, { offset = -2 })
    :sweep(S.profile.circle { radius = 5, segments = 24 }, { caps = true })
  local arch = S.curve { {-40, 0, -5}, {-40, 0, 5} }:resample { spacing = 1 }
    :project(terrain, { offset = -3 })
    :sweep(S.profile.arch { width = 22, height = 12, thickness = 3, segments = 24 }, { caps = true })
  return { terrain = terrain, targets = { track_surface, plateau }, subtract = { tunnel }, add = { arch } }
end)

local stamped = S.stage("stamp", { layout }, function(l)
  local ground, report = S.stamp(l.terrain, l.targets, { blend = P.blend })
  S.log("stamp: %d points on paths, %d blended", report.moved, report.blended)
  return ground
end)

local surface = S.stage("shape", { stamped }, function(ground)
  local solid = ground:extrude { depth = P.depth }
  local volume = S.volume.from_mesh(solid, { voxel = P.voxel })
  S.log("volume: %s", tostring(volume))
  return volume:to_mesh {}
end)

S.stage("export", { layout, surface }, function(l, g)
  g:save(S.out "terrain.glb")
  g:save(S.out "terrain.obj")
  -- the layout's own geometry, as OBJ (keeps UVs and face groups) for the next stages and for DCC tools
  for i, t in ipairs(l.targets) do t:save(S.out(("inputs/path_%d.obj"):format(i))) end
  l.subtract[1]:save(S.out "inputs/tunnel.obj")
  l.add[1]:save(S.out "inputs/arch.obj")
  S.preview(g)
  S.log("terrain: %s", tostring(g))
end)
