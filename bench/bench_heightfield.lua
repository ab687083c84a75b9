-- bench_heightfield: the terrain solid as a level set, two ways, on the same
-- input in one run: S.volume.from_heightfield(ground, ...) against
-- S.volume.from_mesh(ground:extrude{...}, ...) (OpenVDB's meshToLevelSet).
-- The input is the canyon-N terrain of BENCH.md (N x N m, 1 m cells, centred,
-- heights h(x, b) with b = -z, no stamping); voxel 0.5, band 3, depth 40.
-- Prints one JSON object: wall and CPU seconds (os.clock: every thread's),
-- active voxels, voxels/s, the grid's memory and the peak resident memory of
-- each step (VmHWM of /proc/self/status, reset before each step through
-- /proc/self/clear_refs; Linux only), and the accuracy figures:
--   vs_openvdb_exact: from_heightfield's distances against OpenVDB's own
--     closest-triangle distances (meshToVolume without its renormalisation
--     pass) at the voxels within 1 voxel of the surface active in both;
--   vs_from_mesh: against from_mesh's final values (renormalised: they move
--     by up to ~0.5 voxel at creases), within 1 voxel and over the whole band.
--   ./build/strata run bench/bench_heightfield.lua --out /tmp/bh --quiet -p size=1000 -p meshes=false [--threads 2]
-- (meshing canyon-1000 twice takes minutes and gigabytes: meshes=false there)
-- Other jobs on the machine change wall times (BENCH.md): compare CPU time too.
local S = require "strata"
local core = require "strata.core"

local P = S.params {
  size = 200,          -- N: the level's side in metres (canyon-200, canyon-1000)
  voxel = 0.5,         -- metres
  band = 3,            -- half-width in voxels
  depth = 40,          -- metres below the lowest ground
  reference = true,    -- also build OpenVDB's unrenormalised distances (the exactness check)
  meshes = true,       -- also mesh both volumes and measure how far apart the surfaces are
}
local N, h = P.size, P.voxel

-- BENCH.md's terrain: h = h_sines + a hill, b = -z
local pi = math.pi
local function h_sines(x, b)
  return 15 * (0.5 * math.sin(2 * pi * x / 97 + 0.4) * math.sin(2 * pi * b / 131 + 1.3)
    + 0.3 * math.sin(2 * pi * (x + 0.6 * b) / 53 + 2.1) + 0.2 * math.sin(2 * pi * (0.3 * x - b) / 29 + 0.7))
end
local function height(x, z)
  local b = -z
  local dx, db, s = x - 0.12 * N, b + 0.08 * N, 0.1 * N
  return h_sines(x, b) + 20 * math.exp(-(dx * dx + db * db) / (2 * s * s))
end

local function status()
  local f = io.open("/proc/self/status")
  if not f then return nil end
  local t = f:read("a")
  f:close()
  return tonumber(t:match("VmHWM:%s*(%d+)")), tonumber(t:match("VmRSS:%s*(%d+)"))
end
local function reset_peak()
  local f = io.open("/proc/self/clear_refs", "w")
  if f then f:write("5"); f:close() end
end

-- runs fn, returning its result and {seconds, cpu_seconds, peak_mb (the
-- process's peak resident memory during fn), rss_before_mb}; memory freed
-- before fn may be reused by it, so peak_mb - rss_before_mb understates
-- what fn needs by up to what was freed
local function measure(fn)
  collectgarbage()
  collectgarbage()
  reset_peak()
  local _, rss0 = status()
  local c0, t0 = os.clock(), core.now()
  local r = fn()
  local t = { seconds = core.now() - t0, cpu_seconds = os.clock() - c0 }
  local hwm = status()
  if hwm then t.peak_mb, t.rss_before_mb = hwm / 1024, rss0 / 1024 end
  return r, t
end

local t0 = core.now()
local ground = S.grid { size = { N, N }, cells = { N, N } }
ground = ground:set("P", ground:attr("P"):map(function(_, x, _, z) return x, height(x, z), z end))
local terrain_seconds = core.now() - t0

local opts = { voxel = h, band = P.band }
-- warm up: OpenVDB's initialisation and the thread pool are made on first
-- use; neither method should pay for them
do
  local small = S.grid { size = { 8, 8 }, cells = { 8, 8 } }
  S.volume.from_heightfield(small, { voxel = 1, depth = 4 })
  S.volume.from_mesh(small:extrude { depth = 4 }, { voxel = 1 })
end
local function entry(v, t)
  t.voxels = v:voxel_count()
  t.voxels_per_s = t.voxels / math.max(t.seconds, 1e-9)
  t.memory_mb = v:memory() / 1048576
  return t
end
-- each method alone in memory (with the ground and, for from_mesh, its
-- extrusion): the heightfield's volume is dropped before from_mesh runs and
-- built again for the comparison
local function heightfield()
  return S.volume.from_heightfield(ground, { voxel = h, band = P.band, depth = P.depth })
end
local hf, th = measure(heightfield)
entry(hf, th)
hf = nil
local solid, te = measure(function() return ground:extrude { depth = P.depth } end)
local fm, tm = measure(function() return S.volume.from_mesh(solid, opts) end)
entry(fm, tm)
tm.extrude_seconds = te.seconds
hf = heightfield()

local function cmp(a, b, near, absolute)
  local c = core._volume_compare(a, b, near, nil, nil, absolute)
  return { compared = c.compared, max_voxels = c.max_difference / h, mean_voxels = c.mean_difference / h,
           only_heightfield = c.only_a, only_reference = c.only_b, sign_differs = c.sign_differs }
end
local accuracy = {
  vs_from_mesh_within_1_voxel = cmp(hf, fm, h),
  vs_from_mesh_band = cmp(hf, fm),
  active_ratio = hf:voxel_count() / fm:voxel_count(),
}
-- the meshes of both, for the surfaces' agreement (mean two-sided distance)
if P.meshes then
  local sm = core._hausdorff(hf:to_mesh {}, fm:to_mesh {})
  accuracy.to_mesh_mean_distance_voxels = sm.mean_distance / h
end
fm = nil
collectgarbage()
if P.reference then
  local ref = core._volume_from_mesh_unrenormalised(solid, h, P.band)
  accuracy.vs_openvdb_exact_within_1_voxel = cmp(hf, ref, h, true)
  ref = nil
  collectgarbage()
end

-- minimal JSON writer (keys sorted: the same text for the same numbers)
local function json(v)
  if type(v) == "table" then
    local keys = {}
    for k in pairs(v) do keys[#keys + 1] = k end
    table.sort(keys)
    local parts = {}
    for _, k in ipairs(keys) do parts[#parts + 1] = string.format("%q: %s", k, json(v[k])) end
    return "{" .. table.concat(parts, ", ") .. "}"
  end
  if math.type(v) == "integer" then return tostring(v) end
  if type(v) == "number" then return string.format("%.6g", v) end
  return string.format("%q", tostring(v))
end

io.write(json {
  bench = "heightfield", scene = "canyon-" .. N, threads = core.threads(), voxel = h, band = P.band, depth = P.depth,
  terrain = { points = ground:point_count(), triangles = ground:face_count(), seconds = terrain_seconds },
  from_heightfield = th,
  from_mesh = tm,
  speedup = { wall = (tm.seconds + te.seconds) / th.seconds, cpu = (tm.cpu_seconds + te.cpu_seconds) / th.cpu_seconds,
              wall_volume_only = tm.seconds / th.seconds },
  accuracy = accuracy,
}, "\n")
