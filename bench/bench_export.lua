-- bench_export: instances exported per second to each format (issue 13):
-- about 100 k instances from three rules on an 80 000-triangle terrain, written
-- as scatter.json, UDK and UE5 T3D, glTF with GPU instancing (with and without
-- the terrain), USD, PLY and tiles. Wall and CPU seconds (best of 3) and MB/s, as JSON.
--   ./build/strata run bench/bench_export.lua --out /tmp/be --quiet [--threads 1]
local S = require "strata"
local core = require "strata.core"

local ground = S.grid { size = { 200, 200 }, cells = { 200, 200 } }
  :displace_noise { kind = "fbm", amplitude = 20, frequency = 0.01, octaves = 4, seed = 1 }
local inst = S.scatter(ground, {
  { name = "trees", density = 0.03, radius = 4, priority = 3, align = "world", asset = { { "Pine", 3 }, { "Fir", 1 } } },
  { name = "shrubs", density = 0.4, radius = 1, priority = 2, avoid = { trees = 2 }, asset = "Bush" },
  { name = "grass", density = 4, radius = 0.2, priority = 1, avoid = { trees = 1, shrubs = 0.6 }, asset = { { "Grass", 4 }, { "Stone", 1 } } },
})
local assets = S.assets {
  Pine = { up = "+Y", proxy = { shape = "cone", size = { 3, 9 } } }, Fir = { up = "+Y" }, Bush = { proxy = { shape = "sphere" } },
  Grass = { up = "+Y" }, Stone = { up = "+Z", pivot = -0.05, scale = { 0.5, 1.5 }, proxy = { shape = "box" } },
}
local rows = {}
local function size_of(path)
  local f = io.open(path, "rb")
  if not f then return 0 end
  local n = f:seek "end"
  f:close()
  return n
end
local function run(label, file, fn)
  local best_w, best_c, written = math.huge, math.huge, nil
  for _ = 1, 3 do
    collectgarbage()
    local w0, c0 = core.now(), os.clock()
    written = fn(S.out(file))
    local w, c = core.now() - w0, os.clock() - c0
    if w < best_w then best_w, best_c = w, c end
  end
  local bytes = type(written) == "number" and written or size_of(S.out(file))
  rows[#rows + 1] = string.format('{"format": "%s", "instances": %d, "bytes": %d, "wall_s": %.4f, "cpu_s": %.4f, "instances_per_s": %.0f, "mb_per_s": %.1f}',
    label, #inst, bytes, best_w, best_c, #inst / best_w, bytes / 1e6 / best_w)
end
run("scatter.json", "scatter.json", function(p) S.export.instances(p, inst, assets) end)
run("t3d udk", "udk.t3d", function(p) S.export.t3d(p, inst, assets, { flavour = "udk" }) end)
run("t3d ue5", "ue5.t3d", function(p) S.export.t3d(p, inst, assets, { flavour = "ue5" }) end)
run("glb (instances only)", "inst.glb", function(p) S.export.gltf(p, { instances = inst, assets = assets }) end)
run("glb (terrain + instances)", "level.glb", function(p) S.export.gltf(p, { mesh = ground, instances = inst, assets = assets }) end)
run("usda (instances only)", "inst.usda", function(p) S.export.usda(p, { instances = inst, assets = assets }) end)
run("ply (points:save)", "inst.ply", function(p) inst:save(p) end)
run("tiles (50 m, terrain + instances)", "tiles/", function()
  local manifest = S.export.tiles("tiles", ground:tiles { size = 50 }, { points = inst })
  local bytes = size_of(S.out "tiles/tiles.json")
  for _, t in ipairs(manifest.tiles) do
    for _, f in pairs(t.files) do bytes = bytes + size_of(S.out("tiles/" .. f)) end
  end
  return bytes
end)
io.write("[", table.concat(rows, ",\n "), "]\n")
