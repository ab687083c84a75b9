-- The canyon's vegetation and props (report chapters 6.2 and 7): the asset
-- table and the scatter rules. A part of recipes/canyon.lua (require
-- "canyon.vegetation"), the vegetation artist's file: editing it re-runs only
-- the scatter and export stages.
local S = require "strata"

local M = {}

-- the asset table (report chapter 7): how each asset sits on the surface and
-- what it is in an engine; every export and the preview's proxies read it.
-- Trees and bushes are modelled Y-up, ivy as a wall prop Z-up; rocks sink a
-- little into the ground.
M.ASSETS = {
  Pine = { up = "+Y", unreal = "/Game/Canyon/Trees/SM_Pine.SM_Pine", udk = "Canyon.Trees.SM_Pine",
           proxy = { shape = "cone", size = { 3.5, 9 }, colour = "#1f3d1c" } },
  Fir = { up = "+Y", unreal = "/Game/Canyon/Trees/SM_Fir.SM_Fir", udk = "Canyon.Trees.SM_Fir",
          proxy = { shape = "cone", size = { 3, 11 }, colour = "#274a26" } },
  Bush = { up = "+Y", unreal = "/Game/Canyon/Shrubs/SM_Bush.SM_Bush", udk = "Canyon.Shrubs.SM_Bush",
           proxy = { shape = "sphere", size = { 1.6, 1.2 }, colour = "#4d6b2a" } },
  Grass = { up = "+Y", unreal = "/Game/Canyon/Grass/SM_Grass.SM_Grass", udk = "Canyon.Grass.SM_Grass",
            proxy = { shape = "cone", size = { 0.25, 0.5 }, colour = "#7a9a3e" } },
  Flowers = { up = "+Y", unreal = "/Game/Canyon/Grass/SM_Flowers.SM_Flowers", udk = "Canyon.Grass.SM_Flowers",
              proxy = { shape = "cone", size = { 0.25, 0.4 }, colour = "#c9b23a" } },
  Boulder = { up = "+Y", pivot = -0.2, scale = { 0.8, 1.2 }, unreal = "/Game/Canyon/Rocks/SM_Boulder.SM_Boulder",
              udk = "Canyon.Rocks.SM_Boulder", proxy = { shape = "box", size = { 1.2, 0.9 }, colour = "#6e675e" } },
  Stone = { up = "+Y", pivot = -0.08, unreal = "/Game/Canyon/Rocks/SM_Stone.SM_Stone", udk = "Canyon.Rocks.SM_Stone",
            proxy = { shape = "box", size = { 0.5, 0.35 }, colour = "#7d766c" } },
  Ivy = { up = "+Z", unreal = "/Game/Canyon/Props/SM_Ivy.SM_Ivy", udk = "Canyon.Props.SM_Ivy",
          proxy = { shape = "sphere", size = { 0.8, 0.8 }, colour = "#35541f" } },
}

-- vegetation and props (report chapter 6.2): the biggest take the best
-- places and push the smaller away; rocks in crevices, ivy only on walls
-- P: the parameters; g: the coloured game mesh with its masks
function M.scatter(P, g)
  local V = P.vegetation
  local inst, r = S.scatter(g, {
    { name = "trees", asset = { { "Pine", 3 }, { "Fir", 2 } }, mask = "tree_mask", ramp = { { 0.2, 0 }, { 0.6, 1 } },
      density = V.trees, radius = V.tree_radius, priority = 5, align = "world", scale = { 0.8, 1.3 } },
    { name = "rocks", asset = { { "Boulder", 1 }, { "Stone", 3 } }, mask = "rock_mask", density = V.rocks,
      radius = V.rock_radius, priority = 4, align = "normal", scale = { 0.5, 1.6 }, avoid = { trees = 2 } },
    { name = "shrubs", asset = "Bush", mask = "shrub_mask", ramp = { { 0.1, 0 }, { 0.5, 1 } }, density = V.shrubs,
      radius = V.shrub_radius, priority = 3, align = 0.3, scale = { 0.6, 1.2 }, avoid = { trees = 3, rocks = 1.2 } },
    { name = "ivy", asset = "Ivy", mask = "ivy_mask", density = V.ivy, radius = V.ivy_radius, priority = 2,
      align = "normal", scale = { 0.7, 1.3 }, avoid = { rocks = 0.8 } },
    { name = "grass", asset = { { "Grass", 4 }, { "Flowers", 1 } }, mask = "grass_mask", density = V.grass,
      radius = V.grass_radius, priority = 1, align = 0.6, scale = { 0.7, 1.2 },
      avoid = { trees = 1.5, shrubs = 1, rocks = 0.7 } },
  }, { seed = V.seed, keep = { "group:tunnel", "group:arch", "sky" } })
  for _, name in ipairs(r.order) do
    local s = r.rules[name]
    S.log("scatter %-6s %6d placed of %6d candidates (%.0f expected; %d too close, %d avoided)", name, s.placed,
          s.candidates, s.expected, s.removed_radius, s.removed_avoid)
  end
  return inst
end

return M
