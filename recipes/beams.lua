-- beams: the report's own export test (chapter 7). Beams are copied along a
-- swept curve, aligned to its frame (their up on the path's normal, their
-- length across it), each turned by its point number x 36 degrees, and the
-- result is written to every format strata exports: the instance list,
-- Unreal T3D for UDK and UE5, glTF with GPU instancing, USD, PLY, and tiles.
-- Run: strata run recipes/beams.lua --preview   (outputs in out/beams/)
local S = require "strata"

local P = S.params {
  spacing = 1.5,        -- metres between beams along the path
  roll = 36,            -- degrees each beam turns more than the one before
  width = 4,            -- metres, the swept path's width
  tile = 20,            -- metres per tile
}

local path = S.curve { { -30, 0, -10 }, { -10, 4, 5 }, { 10, 2, -5 }, { 30, 6, 10 } }
  :set("tilt", S.array { 0, 15, -15, 0 })            -- the path banks, so its normal is not +Y
  :smooth { segments = 16 }:resample { spacing = 0.5 }
local surface = path:sweep(S.profile.flat { width = P.width, segments = 4 })

-- the beams lie across the path a little above it: +Y up on the path's
-- normal, +Z along the travel direction, turned n * roll about their up
local beams = path:place { spacing = P.spacing, asset = "Beam", name = "beams", offset = { 0, 0.1, 0 },
                           roll = function(n) return n * P.roll end }
-- a light every 15 m beside the path: another actor class placed by the same machinery
local lights = path:place { spacing = 15, asset = "Lamp", name = "lights", offset = { P.width / 2 + 0.5, 2.5, 0 } }
local all = S.merge_instances { beams, lights }

local assets = S.assets {
  Beam = { up = "+Y", unreal = "/Game/Rail/SM_Beam.SM_Beam", udk = "Rail.Beams.SM_Beam",
           proxy = { shape = "box", size = { 2.4, 0.2, 0.3 }, colour = "#7a5a3a" } },
  Lamp = { class = "PointLight", proxy = { shape = "sphere", size = { 0.4, 0.4 }, colour = "#f2d27a" } },
}
S.export.instances(S.out "scatter.json", all, assets)
S.export.t3d(S.out "beams_udk.t3d", all, assets, { flavour = "udk" })
S.export.t3d(S.out "beams_ue5.t3d", all, assets, { flavour = "ue5" })
S.export.gltf(S.out "beams.glb", { mesh = surface, instances = all, assets = assets })
S.export.usda(S.out "beams.usda", { mesh = surface, instances = all, assets = assets })
all:save(S.out "beams.ply")
surface:save(S.out "path.obj")
S.export.tiles("tiles", surface:tiles { size = P.tile }, { points = all })
S.preview(surface, all:proxies { styles = { Beam = { shape = "box", size = { 2.4, 0.2, 0.3 }, colour = "#7a5a3a" },
                                            Lamp = { shape = "sphere", size = { 0.4, 0.4 }, colour = "#f2d27a" } } },
          { azimuth = 20, elevation = 40 })
S.log("beams: %d beams, %d lights", #beams, #lights)
