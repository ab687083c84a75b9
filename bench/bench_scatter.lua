-- bench_scatter: the canyon's colour and scatter stages timed inside the real
-- recipe (each AO, light, curvature, smoothing and scatter call), then
--   * BENCH.md's reference task on the canyon's game mesh: a 2 m minimum
--     distance at up to 1 candidate per square metre weighted by
--     clamp(N.y, 0, 1) (Blender 3.4's Poisson scatter: 0.09 s wall, 0.10 s CPU,
--     5.9 k points on its own canyon-200 here);
--   * 100 k instances from three rules (trees > shrubs > grass with avoid) on a
--     200 m x 200 m, 80 000-triangle terrain.
-- Wall and CPU seconds, as JSON, one object per row.
--   ./build/strata run bench/bench_scatter.lua --out /tmp/bs --quiet [--threads 1]
local S = require "strata"
local R = require "strata.registry"
local core = require "strata.core"
local M = R.methods.Mesh
local rows = {}
local stage = { wall = 0, cpu = 0 }
local game_mesh

local function timed(name, f, count)
  return function(...)
    local w0, c0 = core.now(), os.clock()
    local a, b = f(...)
    local wall, cpu = core.now() - w0, os.clock() - c0
    stage.wall, stage.cpu = stage.wall + wall, stage.cpu + cpu
    rows[#rows + 1] = string.format('{"op": "canyon %s", %s, "wall_s": %.4f, "cpu_s": %.4f}', name, count(a, b, ...), wall, cpu)
    return a, b
  end
end
for _, name in ipairs { "ambient_occlusion", "light", "curvature", "smooth_attr" } do
  local f = rawget(M, name)
  M[name] = timed(name, f, function(out, rep, m)
    local extra = rep and rep.rays and string.format(', "rays": %d, "rays_per_s_wall": 0', rep.rays) or ""
    return string.format('"points": %d%s', m:point_count(), extra)
  end)
end
local scatter = S.scatter
S.scatter = timed("scatter", scatter, function(pts, _, m)
  game_mesh = m
  return string.format('"faces": %d, "instances": %d', m:face_count(), pts:point_count())
end)

dofile "recipes/canyon.lua"
-- fill in the AO rate now that the wall time is known
for i, r in ipairs(rows) do
  local rays, wall = r:match '"rays": (%d+), "rays_per_s_wall": 0, "wall_s": ([%d.]+)'
  if rays then rows[i] = r:gsub('"rays_per_s_wall": 0', ('"rays_per_s_wall": %.0f'):format(tonumber(rays) / tonumber(wall))) end
end
rows[#rows + 1] = string.format('{"op": "canyon colour + scatter calls", "wall_s": %.4f, "cpu_s": %.4f, "threads": %d, "aim_wall_s": 1.0}',
  stage.wall, stage.cpu, core.threads())
S.scatter = scatter

local function run(label, mesh, rules, reps)
  local best_w, best_c, pts, rep = math.huge, math.huge
  for _ = 1, reps do
    collectgarbage()
    local w0, c0 = core.now(), os.clock()
    pts, rep = S.scatter(mesh, rules)
    local w, c = core.now() - w0, os.clock() - c0
    if w < best_w then best_w, best_c = w, c end
  end
  local cand = 0
  for _, n in ipairs(rep.order) do cand = cand + rep.rules[n].candidates end
  rows[#rows + 1] = string.format(
    '{"op": "%s", "faces": %d, "rules": %d, "candidates": %d, "instances": %d, "wall_s": %.4f, "cpu_s": %.4f, "instances_per_s_wall": %.0f, "best_of": %d}',
    label, mesh:face_count(), #rules, cand, pts:point_count(), best_w, best_c, pts:point_count() / best_w, reps)
end

-- BENCH.md's task on the canyon's game mesh
local ny = game_mesh:normals():attr("N"):component(2):clamp(0, 1)
run("reference: 2 m Poisson, density clamp(N.y) (Blender 3.4: 0.09 s wall, 0.10 s CPU, 5.9 k points)", game_mesh,
  { { name = "poisson", density = 1, mask = ny, radius = 2 } }, 5)

-- 100 k instances, three rules
local ground = S.grid { size = { 200, 200 }, cells = { 200, 200 } }
  :displace_noise { kind = "fbm", amplitude = 20, frequency = 0.01, octaves = 4, seed = 1 }
run("100k instances, three rules", ground, {
  { name = "trees", density = 0.03, radius = 4, priority = 3, align = "world", asset = { { "Pine", 3 }, { "Fir", 1 } } },
  { name = "shrubs", density = 0.4, radius = 1, priority = 2, avoid = { trees = 2 } },
  { name = "grass", density = 4, radius = 0.2, priority = 1, avoid = { trees = 1, shrubs = 0.6 } },
}, 3)
io.write("[", table.concat(rows, ",\n "), "]\n")
