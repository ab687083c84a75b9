-- The canyon's rock (report chapter 4): UVs on the even surface, the path
-- masks, subdivision and the masked rock displacement. A part of
-- recipes/canyon.lua (require "canyon.rocks"), the rock artist's file.
local S = require "strata"

local M = {}

-- detail (report chapter 4): the rough surface becomes rock while the paths
-- stay clean. The masks are made on the rough surface and subdivision carries
-- them to the dense one (float point attributes are interpolated); face
-- sources and groups are inherited by every child face.
-- P: the parameters; l: the layout; ground: the stamped terrain; g: the even surface
function M.detail(P, l, ground, g)
  -- UVs per source (report 5.3), on the even surface where the projection is
  -- smooth and the relaxation converges in a few hundred cheap steps; the
  -- subdivision carries them (face-varying: seams stay split) to the dense
  -- surface. The terrain from above, the tunnel and the arch from their shells.
  local sources = { { "terrain", ground, mode = "top" }, { "tunnel", l.subtract, mode = "shell" },
                    { "arch", l.add, mode = "shell" } }
  local relax
  g, relax = g:project_uvs(sources, { scale = P.uv.scale })
    :smooth_uvs { conformal = P.uv.conformal, conformal_iterations = P.uv.even_steps, iterations = 0 }
  S.log("uv: %d charts, conformal map in %d steps", relax.charts, relax.cg_iterations)
  -- 0 on a path, easing to 1 over P.detail.clear metres from it (3D distance,
  -- so the tunnel under the embankment is rock, not path)
  local m = g:distance_to(l.targets[1], { blend = P.detail.clear, mode = "3d", name = "track_mask" })
             :distance_to(l.targets[2], { blend = P.detail.clear, mode = "3d", name = "plateau_mask" })
             :distance_to(l.floor, { blend = 1.5, mode = "3d", name = "floor_mask" })
             :distance_to(l.targets[1], { blend = 10, mode = "3d", name = "near_track" })
  local dense = P.detail.levels > 0 and m:subdivide { levels = P.detail.levels, scheme = "loop", smooth_uv = P.uv.smooth_subdivision } or m
  -- more rock where the ground is steep: 0.3 of it on flat ground, all of it
  -- on walls, ceilings and the arch's underside
  local steep = (1 - dense:attr("N"):component(2):abs()):remap(0.15, 0.6, 0.3, 1)
  -- the tunnel's floor is a path too: clean, with the rock fading in up its walls
  local mask = dense:attr "track_mask" * dense:attr "plateau_mask" * dense:attr "floor_mask" * steep
  local rock, d = dense:displace { mask = mask, layers = {
    -- blobby rock: warped cellular lumps pushed out (report 4.3 "perturbed Worley")
    { noise = { type = "worley", feature = "f1", frequency = 0.25, seed = P.seed, fractal = "fbm", octaves = 3,
                warp = { noise = { type = "simplex", frequency = 0.1, seed = P.seed + 1 }, amplitude = 1.5 } },
      amplitude = P.detail.rock, offset = -0.5 * P.detail.rock },
    -- sediment layers: a higher frequency in Y gives horizontal bands
    { noise = { type = "perlin", frequency = { 0.08, 0.9, 0.08 }, seed = P.seed + 2 }, amplitude = 0.3 * P.detail.rock },
    -- cracks: ridged cellular veins pushed in
    { noise = { type = "veins", frequency = 0.15, seed = P.seed + 3, width = 0.06 }, amplitude = 0.4 * P.detail.rock,
      invert = true },
  } }
  S.log("detail: %s, displacement %.2f to %.2f m", tostring(rock), d.min, d.max)
  return rock
end

return M
