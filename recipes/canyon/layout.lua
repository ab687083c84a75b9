-- The canyon's layout (report 2.1, 3.1): the terrain, the track and its
-- embankment, the plateau, the tunnel with its floor, and the arch. A part of
-- recipes/canyon.lua (require "canyon.layout"), the layout artist's file: the
-- stage cache re-runs the layout, and what follows it, when this file changes.
local S = require "strata"

local M = {}

-- P: the recipe's parameters
function M.build(P)
  -- the terrain reaches a few metres past the level on every side and is
  -- cropped after meshing, so the level's border is plain ground, not the rim
  -- where the extrusion's walls meet the top (noise is keyed by world position:
  -- the level itself is the same as without the margin)
  local cell = P.size / P.cells
  local margin = math.ceil(4 / cell)
  local terrain = S.grid { size = { P.size + 2 * margin * cell, P.size + 2 * margin * cell },
                           cells = { P.cells + 2 * margin, P.cells + 2 * margin } }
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
  -- the tunnel runs under the embankment, across the track: at the level the
  -- ground had before the embankment raised it, so its ends open out where the
  -- terrain is back to its own height
  local peak = math.floor(0.72 * (n - 1)) + 1
  local px, py, pz = track:point(peak)
  local qx, _, qz = track:point(peak + 1)
  local dx, dz = qx - px, qz - pz
  local len = math.sqrt(dx * dx + dz * dz)
  local sx, sz = -dz / len, dx / len                -- across the track
  local ground_y = py - P.track.embankment
  local tunnel_points = {}
  for k, s in ipairs { -32, -16, 0, 16, 32 } do tunnel_points[k] = { px + sx * s, ground_y, pz + sz * s } end
  local tunnel_line = S.curve(tunnel_points):resample { spacing = 1 }
  local tunnel = tunnel_line:sweep(S.profile.circle { radius = P.tunnel_radius, segments = 24 }, { caps = true })
  -- the tunnel's floor: a flat path through it, P.tunnel_floor metres below its
  -- centre, that the carving keeps (the report's "no smooth terrain on the
  -- bottom of tunnels", fixed); a little longer than the tube
  local floor_points = {}
  for k, s in ipairs { -36, 0, 36 } do floor_points[k] = { px + sx * s, ground_y - P.tunnel_floor, pz + sz * s } end
  local floor = S.curve(floor_points):resample { spacing = 1 }
    :sweep(S.profile.flat { width = 3 * P.tunnel_radius, segments = 6 })
  local arch = S.curve { {-40, 0, -5}, {-40, 0, 5} }:resample { spacing = 1 }
    :project(terrain, { offset = -3 })
    :sweep(S.profile.arch { width = 22, height = 12, thickness = 3, segments = 24 }, { caps = true })
  return { terrain = terrain, targets = { track_surface, plateau }, subtract = { tunnel }, add = { arch }, floor = floor }
end

return M
