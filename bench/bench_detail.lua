-- bench_detail: the whole detail stage (report chapter 4) on a 35k-triangle
-- input, the report's size: path mask, two levels of loop subdivision (to
-- about 560k triangles), masked three-layer rock displacement. Prints JSON
-- with each step's seconds (median of 5) and throughput.
--   ./build/strata run bench/bench_detail.lua --out /tmp/bd --quiet [--threads 1]
local S = require "strata"
local core = require "strata.core"

-- 132 x 132 cells x 2 triangles = 34,848 triangles over 200 m, a noise terrain
-- with a path across it
local ground = S.grid { size = { 200, 200 }, cells = { 132, 132 } }
  :displace_noise { kind = "fbm", amplitude = 30, frequency = 0.012, octaves = 5, seed = 7 }
local path = S.curve { {-95, 0, -70}, {-10, 0, -35}, {15, 0, 45}, {95, 0, 60} }
  :smooth { segments = 12 }:resample { spacing = 2 }
  :project(ground, { offset = 0.5 })
  :sweep(S.profile.flat { width = 10, segments = 4 })

local layers = {
  { noise = { type = "worley", feature = "f1", frequency = 0.25, seed = 7, fractal = "fbm", octaves = 3,
              warp = { noise = { type = "simplex", frequency = 0.1, seed = 8 }, amplitude = 1.5 } },
    amplitude = 1.2, offset = -0.6 },
  { noise = { type = "perlin", frequency = { 0.08, 0.9, 0.08 }, seed = 9 }, amplitude = 0.36 },
  { noise = { type = "veins", frequency = 0.15, seed = 10, width = 0.06 }, amplitude = 0.48, invert = true },
}

local function detail()
  local t = {}
  local t0 = core.now()
  local m = ground:distance_to(path, { blend = 6, mode = "3d", name = "path_mask" })
  t.mask = core.now() - t0
  local t1 = core.now()
  local dense = m:subdivide { levels = 2, scheme = "loop" }
  t.subdivide = core.now() - t1
  local t2 = core.now()
  local rock = dense:displace { mask = "path_mask", layers = layers }
  t.displace = core.now() - t2
  t.total = core.now() - t0
  return t, dense, rock
end

local runs = {}
local dense, rock
for i = 1, 5 do runs[i], dense, rock = detail() end
local function median(key)
  local v = {}
  for i, r in ipairs(runs) do v[i] = r[key] end
  table.sort(v)
  return v[3]
end
local faces, points = dense:face_count(), dense:point_count()
io.write(string.format(
  '{"bench": "detail", "threads": %d, "input_triangles": %d, "output_triangles": %d, "output_points": %d, ' ..
  '"mask_s": %.4f, "subdivide_s": %.4f, "subdivide_faces_per_s": %.0f, "displace_s": %.4f, ' ..
  '"displace_points_per_s": %.0f, "detail_total_s": %.4f, "hash": "%s"}\n',
  core.threads(), ground:face_count(), faces, points, median "mask", median "subdivide",
  faces / median "subdivide", median "displace", points / median "displace", median "total", rock:hash()))
