-- bench_uv: the canyon's game-mesh stages timed inside the real recipe: the
-- UV projection and the conformal relaxation on the even (retopologised)
-- surface, the relaxation on the dense one, the weighted reduction to the
-- budget, the UV transfer and the quality measure. Each call's wall and CPU
-- seconds and its throughput, as JSON, one object per call in order, then
-- the UV stage's total (project + smooth + transfer; the issue's aim: under 1 s).
--   ./build/strata run bench/bench_uv.lua --out /tmp/bu --quiet [--threads 1]
require "strata" -- installs the registry's method tables
local R = require "strata.registry"
local core = require "strata.core"
local M = R.methods.Mesh
local rows, uv_wall, uv_cpu = {}, 0, 0
local UV_OPS = { project_uvs = true, smooth_uvs = true, transfer_uvs = true }

for _, name in ipairs { "reduce", "project_uvs", "smooth_uvs", "transfer_uvs", "uv_quality" } do
  local f = rawget(M, name)
  M[name] = function(m, ...)
    local w0, c0 = core.now(), os.clock()
    local r, extra = f(m, ...)
    local wall, cpu = core.now() - w0, os.clock() - c0
    if UV_OPS[name] then uv_wall, uv_cpu = uv_wall + wall, uv_cpu + cpu end
    rows[#rows + 1] = string.format(
      '{"op": "%s", "faces_in": %d, "faces_out": %d, "wall_s": %.4f, "cpu_s": %.4f, "faces_per_s": %.0f}',
      name, m:face_count(), r:face_count(), wall, cpu, m:face_count() / math.max(wall, 1e-9))
    return r, extra
  end
end

dofile "recipes/canyon.lua"
rows[#rows + 1] = string.format('{"op": "uv_stage_total", "wall_s": %.4f, "cpu_s": %.4f, "threads": %d}',
  uv_wall, uv_cpu, core.threads())
io.write("[", table.concat(rows, ",\n "), "]\n")
