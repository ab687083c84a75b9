-- bench_canyon: the real canyon recipe, timed per operation.
-- Wraps S.volume.from_mesh, the volume methods and the detail methods
-- (subdivide, displace, distance_to) with timers, runs recipes/canyon.lua
-- unchanged (its -p overrides apply, e.g. -p voxel=0.25), and prints one JSON
-- object: voxels/s for from_mesh and CSG, triangles/s for to_mesh and
-- subdivide (output faces), points/s for displace and distance_to, and the
-- process's peak resident memory.
-- Run one configuration per process (the peak never goes down):
--   ./build/strata run bench/bench_canyon.lua --out /tmp/bc -p voxel=0.25 --quiet
-- bench/run_canyon.sh runs it at 0.5 m and 0.25 m, 1 and 2 threads.
local S = require "strata"
local core = require "strata.core"

local ops = {}  -- name -> {calls, seconds, items, unit}
local function add(name, unit, seconds, items)
  local o = ops[name] or { calls = 0, seconds = 0, items = 0, unit = unit }
  o.calls, o.seconds, o.items = o.calls + 1, o.seconds + seconds, o.items + items
  ops[name] = o
end

local patched = false
local function patch(volume)
  if patched then return end
  patched = true
  local methods = require("strata.registry").methods.Volume
  for _, name in ipairs { "union", "subtract", "intersect" } do
    local f = methods[name]
    methods[name] = function(a, b, opts)
      local t0 = core.now()
      local r = f(a, b, opts)
      -- a CSG visits the voxels of both inputs and writes the result's
      add("csg", "voxels", core.now() - t0, a:voxel_count() + b:voxel_count())
      return r
    end
  end
  local to_mesh = methods.to_mesh
  methods.to_mesh = function(v, opts)
    local t0 = core.now()
    local m = to_mesh(v, opts)
    add("to_mesh", "triangles", core.now() - t0, m:face_count())
    return m
  end
end

-- the mesh methods live in the registry's Mesh method table (the metatable's __index)
local gm = require("strata.registry").methods.Mesh
local function wrap_geo(name, unit, count)
  local f = rawget(gm, name)
  if not f then return end
  gm[name] = function(g, ...)
    local t0 = core.now()
    local r, extra = f(g, ...)
    add(name, unit, core.now() - t0, count(g, r))
    return r, extra
  end
end
wrap_geo("subdivide", "faces", function(_, r) return r:face_count() end)
wrap_geo("displace", "points", function(g) return g:point_count() end)
wrap_geo("distance_to", "points", function(g) return g:point_count() end)

local from_mesh = S.volume.from_mesh
S.volume.from_mesh = function(mesh, opts)
  local t0 = core.now()
  local v = from_mesh(mesh, opts)
  add("from_mesh", "voxels", core.now() - t0, v:voxel_count())
  if os.getenv("BENCH_VERBOSE") then io.stderr:write(string.format("from_mesh %s: %.3f s, %d voxels\n", tostring(mesh), core.now() - t0, v:voxel_count())) end
  patch(v)
  return v
end

local t0 = core.now()
dofile "recipes/canyon.lua"
local total = core.now() - t0

local names = {}
for k in pairs(ops) do names[#names + 1] = k end
table.sort(names)
local parts = {}
for _, k in ipairs(names) do
  local o = ops[k]
  parts[#parts + 1] = string.format('"%s": {"calls": %d, "seconds": %.4f, "%s": %d, "%s_per_s": %.0f}', k, o.calls,
    o.seconds, o.unit, o.items, o.unit, o.items / math.max(o.seconds, 1e-9))
end
io.write(string.format('{"bench": "volume", "recipe": "canyon", "threads": %d, "seconds_total": %.3f, %s, "peak_memory_mb": %.1f}\n',
  core.threads(), total, table.concat(parts, ", "), core.peak_memory() / 1048576))
